//! # model-spec
//!
//! Reads a bike-aim model spec (TOML) and turns it into a validated, typed
//! [`Spec`]: bodies with mass properties, a tree of joints, named points and
//! tyre contact geometry, every number a named parameter with a unit,
//! converted to SI on load.
//!
//! What this crate does: parsing, unit conversion, name resolution and the
//! physical sanity checks of [`validate`], with diagnostics that name file,
//! line and column ([`SpecError`]), all problems at once.
//!
//! What it does not do: any kinematics or symbolic maths (that is `codegen`).
//!
//! ```
//! let spec = model_spec::parse(include_str!("../racebike.toml"), "racebike.toml").unwrap();
//! assert_eq!(spec.bodies.len(), 6);
//! assert!((spec.total_mass() - 224.0).abs() < 1e-12);
//! ```
#![warn(missing_docs)]

pub mod error;
pub mod expr;
pub mod paramfile;
mod raw;
pub mod spec;
pub mod tolerances;
pub mod units;
mod validate;

/// A help line naming the closest of `candidates` to `name` ("did you mean"), or listing them.
pub use validate::closest;

pub use error::{LoadError, Problem, SpecError, WarningReport};
pub use spec::{
    Axis, Body, Constraint, ConstraintKind, Joint, JointKind, Param, Point, Scalar, Span, Spec,
    Tyre, Warning,
};

/// Parses and validates spec text; `path` is only used in messages.
pub fn parse(src: &str, path: &str) -> Result<Spec, Box<SpecError>> {
    let raw: raw::RawSpec =
        toml::from_str(src).map_err(|e| SpecError::new(path, src, vec![Problem::syntax(&e)]))?;
    validate::validate(&raw).map_err(|problems| SpecError::new(path, src, problems))
}

/// Reads, parses and validates the spec file at `path`.
pub fn load(path: impl AsRef<std::path::Path>) -> Result<Spec, LoadError> {
    let p = path.as_ref();
    let shown = p.display().to_string();
    let src = std::fs::read_to_string(p).map_err(|source| LoadError::Io {
        path: shown.clone(),
        source,
    })?;
    Ok(parse(&src, &shown)?)
}
