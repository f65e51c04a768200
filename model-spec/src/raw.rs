//! The spec file as written: serde structures with a span on every element,
//! before any name is resolved or any value checked.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

/// A scalar entry as written: a parameter name or a bare number (only `0` is
/// accepted for a bare number; anything else needs a named, united parameter).
#[derive(Debug, Deserialize, Clone)]
#[serde(untagged)]
pub enum RawScalar {
    /// Bare number.
    Number(f64),
    /// Parameter name.
    Name(String),
}

/// A vector of scalars.
pub type RawVec = Spanned<Vec<Spanned<RawScalar>>>;

/// `[model]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawModel {
    pub name: Spanned<String>,
    #[serde(default)]
    pub description: String,
    pub gravity: Spanned<RawScalar>,
    /// Kane's independent speeds (names of rates), for a model with
    /// constraints; chosen automatically when absent.
    #[serde(default)]
    pub independent_speeds: Option<Spanned<Vec<Spanned<String>>>>,
}

/// `[[body]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBody {
    pub id: Spanned<String>,
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub source: String,
    /// Reason for accepting principal moments that violate A + B >= C.
    #[serde(default)]
    pub waive_triangle_inequality: Option<String>,
    pub mass: Spanned<RawScalar>,
    pub cog: RawVec,
    pub inertia: Spanned<Vec<RawVec>>,
    /// Rotations from the body axes to the axes the inertia is given in.
    #[serde(default)]
    pub inertia_frame: Vec<Spanned<RawRotation>>,
}

/// One fixed elementary rotation.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRotation {
    pub axis: Spanned<String>,
    pub angle: Spanned<RawScalar>,
}

/// `[[joint]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawJoint {
    pub name: Spanned<String>,
    #[serde(rename = "type")]
    pub kind: Spanned<String>,
    pub parent: Spanned<String>,
    pub child: Spanned<String>,
    #[serde(default)]
    pub origin: Option<Spanned<String>>,
    #[serde(default)]
    pub pre_rotation: Vec<Spanned<RawRotation>>,
    /// Numbers, or parameter names (and zeros) for an axis that the
    /// parameters set.
    #[serde(default)]
    pub axis: Option<RawVec>,
    #[serde(default)]
    pub coordinate: Option<Spanned<String>>,
    #[serde(default)]
    pub rate: Option<Spanned<String>>,
    #[serde(default)]
    pub coordinates: Option<Spanned<Vec<String>>>,
    #[serde(default)]
    pub rates: Option<Spanned<Vec<String>>>,
    #[serde(default, rename = "static")]
    pub static_value: Option<Spanned<RawScalar>>,
    #[serde(default)]
    pub doc: String,
}

/// `[[point]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPoint {
    pub name: Spanned<String>,
    pub body: Spanned<String>,
    pub at: RawVec,
    #[serde(default)]
    pub doc: String,
}

/// `[[tyre]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTyre {
    pub name: Spanned<String>,
    pub wheel: Spanned<String>,
    pub crown_circle_radius: Spanned<RawScalar>,
    pub crown_radius: Spanned<RawScalar>,
    #[serde(default)]
    pub doc: String,
}

/// `[[constraint]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConstraint {
    pub name: Spanned<String>,
    #[serde(rename = "type")]
    pub kind: Spanned<String>,
    /// The tyre of a `contact` or `rolling` constraint.
    #[serde(default)]
    pub tyre: Option<Spanned<String>>,
    /// The two points of a `coincident` constraint.
    #[serde(default)]
    pub points: Option<Spanned<Vec<String>>>,
    /// The inertial axes along which they coincide (default all three;
    /// two for a planar loop, whose third row would be identically zero).
    #[serde(default)]
    pub axes: Option<Spanned<Vec<String>>>,
    #[serde(default)]
    pub doc: String,
}

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpec {
    pub model: RawModel,
    #[serde(default)]
    pub parameters: BTreeMap<Spanned<String>, Spanned<String>>,
    #[serde(default, rename = "body")]
    pub bodies: Vec<Spanned<RawBody>>,
    #[serde(default, rename = "joint")]
    pub joints: Vec<Spanned<RawJoint>>,
    #[serde(default, rename = "point")]
    pub points: Vec<Spanned<RawPoint>>,
    #[serde(default, rename = "tyre")]
    pub tyres: Vec<Spanned<RawTyre>>,
    #[serde(default, rename = "constraint")]
    pub constraints: Vec<Spanned<RawConstraint>>,
}
