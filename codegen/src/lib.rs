//! # codegen
//!
//! The symbolic engine of bike-aim. [`generate`] takes a validated
//! [`model_spec::Spec`] and returns a [`Generated`] model: the expression
//! DAG ([`expr::Graph`]), one lowered [`program::Program`] per function and
//! the shared table of parameter-only constants, from which
//! [`Generated::rust`] emits a standalone Rust file and
//! [`Generated::listing`] the reviewable instruction listing.
//!
//! Pipeline: spec -> [`kinematics`] (recursive, symbolic) -> [`model`]
//! (Jourdain terms as function definitions) -> [`program`] (lowering,
//! hoisting, op counts) -> [`emit`] (quote + prettyplease).
//!
//! What it does not do: parse specs (`model-spec`), evaluate numerically
//! beyond the [`program::Program::eval`] interpreter, or write files.
//!
//! ```
//! let spec = model_spec::parse(include_str!("../../model-spec/racebike.toml"), "racebike.toml").unwrap();
//! let model = codegen::generate(&spec, "model-spec/racebike.toml");
//! let m = model.program("mass_matrix").unwrap();
//! assert!(m.counts.total() < 1200);
//! ```
#![warn(missing_docs)]

pub mod diff;
pub mod emit;
pub mod emit_c;
pub mod expr;
pub mod kinematics;
pub mod linalg;
pub mod model;
pub mod program;
pub mod subst;

use std::fmt::Write as _;

use model_spec::Spec;

use crate::expr::Graph;
use crate::program::{Hoist, Program, lower};

/// A parameter as the generated code sees it.
#[derive(Clone, Debug)]
pub struct ParamInfo {
    /// Field name.
    pub name: String,
    /// Default value (SI).
    pub value: f64,
    /// As written in the spec.
    pub written: String,
    /// SI unit.
    pub si_unit: String,
}

/// A derived parameter: a method of the generated `Params` that computes
/// it from the base fields.
#[derive(Clone, Debug)]
pub struct DerivedInfo {
    /// Method name.
    pub name: String,
    /// Value at the spec's base values (SI).
    pub value: f64,
    /// The definition as written in the spec.
    pub written: String,
    /// SI unit.
    pub si_unit: String,
    /// The definition, its parameters indexed as in the spec.
    pub expr: model_spec::expr::ParamExpr,
}

/// `params[a] == params[b]` must hold for the generated code to be valid.
#[derive(Clone, Debug)]
pub struct Check {
    /// First parameter.
    pub a: String,
    /// Second parameter.
    pub b: String,
    /// Message when violated.
    pub message: String,
}

/// A value of the static pose or a body mass as the generated code computes
/// it: a constant, or a parameter (a field of `Params`).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A fixed number.
    Const(f64),
    /// The named parameter.
    Param(String),
}

/// Facts of the model's structure the runtime needs as tables, so no Rust
/// outside the generated code copies them from the spec.
#[derive(Clone, Debug, PartialEq)]
pub struct Tables {
    /// Index in y of the first quaternion entry, if the root floats.
    pub quaternion_at: Option<usize>,
    /// Tyre contact point names, in spec order.
    pub tyre_names: Vec<String>,
    /// The spec's static pose, per entry of y.
    pub static_pose: Vec<Value>,
    /// Body masses, in body order.
    pub body_masses: Vec<Value>,
    /// Velocities whose block of M is structurally diagonal (each one
    /// uncoupled from the others of the set), ascending; the set is maximal
    /// in index order.
    pub m_diagonal: Vec<usize>,
    /// The other velocities, ascending.
    pub m_rest: Vec<usize>,
    /// Velocity-constraint rows (holonomic first), e.g. `rear.z`.
    pub constraint_rows: Vec<String>,
    /// How many of them are holonomic.
    pub n_holonomic: usize,
    /// Kane's independent speeds (indices into z, ascending) that
    /// `kane_speeds` and `kane_dynamics` take as `u`; empty without them.
    pub kane_independent: Vec<usize>,
}

/// A generated model.
#[derive(Clone, Debug)]
pub struct Generated {
    /// The expression DAG all programs read from.
    pub graph: Graph,
    /// One program per generated function.
    pub programs: Vec<Program>,
    /// The precompute program of the parameter-only constants.
    pub derive: Program,
    /// Base parameters (the fields of `Params`), in spec order.
    pub params: Vec<ParamInfo>,
    /// Derived parameters (methods of `Params`), in spec order.
    pub derived: Vec<DerivedInfo>,
    /// Every parameter's name, indexed as in the spec.
    pub all_param_names: Vec<String>,
    /// Parameter equalities the derivation assumes.
    pub checks: Vec<Check>,
    /// Parameters that must be positive (masses), with messages.
    pub positive: Vec<(String, String)>,
    /// Names of y.
    pub y_names: Vec<String>,
    /// Names of z.
    pub z_names: Vec<String>,
    /// Body ids.
    pub body_ids: Vec<String>,
    /// Named points (not tyre contacts), in spec order.
    pub point_names: Vec<String>,
    /// Structural tables (quaternion index, tyres, static pose, masses, M's blocks).
    pub tables: Tables,
    /// Model name.
    pub model_name: String,
    /// How the spec was named when generating (goes into the header).
    pub source: String,
    /// Model description.
    pub description: String,
}

/// Generates every function of the model described by `spec`; `source`
/// names the spec in the generated header.
pub fn generate(spec: &Spec, source: &str) -> Generated {
    let mut graph = Graph::for_params(&spec.params);
    let builder = model::ModelBuilder::new(&mut graph, spec);
    let defs = builder.definitions(&mut graph);
    let mut hoist = Hoist::default();
    let programs: Vec<Program> = defs
        .into_iter()
        .map(|d| lower(&graph, d, Some(&mut hoist)))
        .collect();
    let derive = hoist.program(&graph);
    let derived = spec
        .params
        .iter()
        .filter_map(|p| {
            Some(DerivedInfo {
                name: p.name.clone(),
                value: p.value,
                written: p.written.clone(),
                si_unit: p.dim.to_string(),
                expr: p.expr.clone()?,
            })
        })
        .collect();
    let params = spec
        .base_params()
        .map(|p| ParamInfo {
            name: p.name.clone(),
            value: p.value,
            written: p.written.clone(),
            si_unit: p.dim.to_string(),
        })
        .collect();
    let checks = builder
        .kin
        .equalities
        .iter()
        .map(|(a, b, msg)| Check {
            a: spec.params[*a].name.clone(),
            b: spec.params[*b].name.clone(),
            message: msg.clone(),
        })
        .collect();
    let positive = spec
        .bodies
        .iter()
        .filter_map(|b| match b.mass {
            model_spec::Scalar::Param(i) => {
                let n = &spec.params[i].name;
                Some((
                    n.clone(),
                    format!("{n} (mass of body {}) must be positive", b.id),
                ))
            }
            model_spec::Scalar::Zero => None,
        })
        .collect();
    let tables = tables(spec, &graph, &programs);
    Generated {
        tables,
        graph,
        programs,
        derive,
        params,
        derived,
        all_param_names: spec.params.iter().map(|p| p.name.clone()).collect(),
        checks,
        positive,
        y_names: spec.coordinate_names(),
        z_names: spec.rate_names(),
        body_ids: spec.bodies.iter().map(|b| b.id.clone()).collect(),
        point_names: spec.points.iter().map(|p| p.name.clone()).collect(),
        model_name: spec.name.clone(),
        source: source.to_string(),
        description: spec.description.clone(),
    }
}

/// The spec's static pose per entry of y (each joint at its `static` value,
/// a floating root at the origin with the identity attitude) and the index
/// of the root's quaternion, if it floats.
pub(crate) fn static_pose(spec: &Spec) -> (Vec<Value>, Option<usize>) {
    let mut quaternion_at = None;
    let mut pose = Vec::new();
    for j in &spec.joints {
        match j.kind {
            model_spec::JointKind::Floating { .. } => {
                quaternion_at = Some(pose.len() + 3);
                let identity = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
                pose.extend(identity.map(Value::Const));
            }
            model_spec::JointKind::Fixed => {}
            _ => pose.push(match j.static_value {
                model_spec::Scalar::Zero => Value::Const(0.0),
                model_spec::Scalar::Param(i) => Value::Param(spec.params[i].name.clone()),
            }),
        }
    }
    (pose, quaternion_at)
}

/// The structural tables of `spec`, M's blocks read off the lowered
/// `mass_matrix` (structural zeros are the graph's zero node).
fn tables(spec: &Spec, graph: &Graph, programs: &[Program]) -> Tables {
    let scalar = |s: model_spec::Scalar| match s {
        model_spec::Scalar::Zero => Value::Const(0.0),
        model_spec::Scalar::Param(i) => Value::Param(spec.params[i].name.clone()),
    };
    let (static_pose, quaternion_at) = static_pose(spec);
    let nz = spec.rate_names().len();
    let m = &programs
        .iter()
        .find(|p| p.def.name == "mass_matrix")
        .expect("every model has a mass matrix")
        .def
        .outputs[0]
        .entries;
    let mut m_diagonal: Vec<usize> = Vec::new();
    for i in 0..nz {
        if m_diagonal.iter().all(|&j| graph.is_zero(m[i * nz + j])) {
            m_diagonal.push(i);
        }
    }
    let m_rest = (0..nz).filter(|i| !m_diagonal.contains(i)).collect();
    let (constraint_rows, n_holonomic) = model::constraint_rows(spec);
    // An independent speed is its own input in `kane_speeds`' z = N u.
    let kane_independent = programs
        .iter()
        .find(|p| p.def.name == "kane_speeds")
        .map_or(vec![], |p| {
            let u = &p.def.inputs[1].vars;
            let z = &p.def.outputs[0].entries;
            (0..nz).filter(|&i| u.contains(&z[i])).collect()
        });
    Tables {
        kane_independent,
        constraint_rows,
        n_holonomic,
        quaternion_at,
        tyre_names: spec.tyres.iter().map(|t| t.name.clone()).collect(),
        static_pose,
        body_masses: spec.bodies.iter().map(|b| scalar(b.mass)).collect(),
        m_diagonal,
        m_rest,
    }
}

impl Generated {
    /// The program called `name`.
    pub fn program(&self, name: &str) -> Option<&Program> {
        self.programs.iter().find(|p| p.def.name == name)
    }

    /// The "generated, do not edit" header of the Rust file.
    pub fn header(&self) -> String {
        let mut s = String::new();
        writeln!(
            s,
            "// Generated by bike-aim codegen from `{}` (model `{}`). Do not edit.",
            self.source, self.model_name
        )
        .unwrap();
        writeln!(
            s,
            "// Regenerate: edit the spec and run `cargo build` (generated/build.rs), or"
        )
        .unwrap();
        writeln!(
            s,
            "//   cargo run --release -p bike-aim -- codegen --spec {} --out DIR",
            self.source
        )
        .unwrap();
        writeln!(s, "// {}", self.description).unwrap();
        writeln!(
            s,
            "// Straight-line code: no branches, loops or allocation in the model functions;"
        )
        .unwrap();
        writeln!(s, "// structural zeros emit nothing; parameter-only terms live in `Model` (computed once).").unwrap();
        writeln!(
            s,
            "// Depends on nothing but `std` (f64::sin, cos, sqrt; the CPU feature check of `isa`)."
        )
        .unwrap();
        s.push('\n');
        s
    }

    /// The Rust source of the whole model.
    pub fn rust(&self) -> String {
        emit::rust_source(self)
    }

    /// The C99 header and source of the whole model (`emit_c`).
    pub fn c(&self) -> emit_c::CFiles {
        emit_c::c_files(self)
    }

    /// Instruction listing of every program (the snapshot-friendly form).
    pub fn listing(&self) -> String {
        let mut s = String::new();
        writeln!(s, "# model `{}` from `{}`", self.model_name, self.source).unwrap();
        for p in std::iter::once(&self.derive).chain(&self.programs) {
            s.push('\n');
            s.push_str(&p.listing(&self.graph));
        }
        s
    }

    /// One line per function: name and operation count.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        for p in std::iter::once(&self.derive).chain(&self.programs) {
            writeln!(s, "{:<16} {}", p.def.name, p.counts).unwrap();
        }
        s
    }
}
