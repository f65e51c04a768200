//! Evaluating every model quantity at one state: the compiled racebike
//! ([`Compiled`], the generated code) or any spec through the instruction
//! interpreter ([`Interpreted`], for `bike-aim eval --spec`). Both produce
//! an [`Evaluation`], which is what `bike-aim eval` prints.

use std::collections::HashMap;

use generated::racebike;
use serde_json::{Map, Value, json};

/// Every quantity of one state.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// Generalized coordinates.
    pub y: Vec<f64>,
    /// Generalized velocities.
    pub z: Vec<f64>,
    /// Mass matrix, row-major rows.
    pub m: Vec<Vec<f64>>,
    /// Apparent forces.
    pub q_app: Vec<f64>,
    /// Gyroscopic forces.
    pub q_gyro: Vec<f64>,
    /// Gravity forces.
    pub q_grav: Vec<f64>,
    /// Body ids, in spec order.
    pub bodies: Vec<String>,
    /// CoG positions (inertial axes), per body.
    pub r_cog: Vec<[f64; 3]>,
    /// CoG velocities (inertial axes), per body.
    pub v_cog: Vec<[f64; 3]>,
    /// Angular velocities in each body's own axes.
    pub omega: Vec<[f64; 3]>,
    /// Named points: name, position and velocity (inertial axes).
    pub points: Vec<(String, [f64; 3], [f64; 3])>,
    /// Kinetic energy from the body velocities, J.
    pub kinetic_energy: f64,
    /// Time derivative of y.
    pub ydot: Vec<f64>,
}

impl Evaluation {
    /// The JSON object `bike-aim eval` prints for this state.
    pub fn to_json(&self) -> Value {
        let by_body = |v: &[[f64; 3]]| -> Value {
            let mut m = Map::new();
            for (id, x) in self.bodies.iter().zip(v) {
                m.insert(id.clone(), json!(x));
            }
            Value::Object(m)
        };
        let mut o = Map::new();
        o.insert("y".into(), json!(self.y));
        o.insert("z".into(), json!(self.z));
        o.insert("M".into(), json!(self.m));
        o.insert("q_app".into(), json!(self.q_app));
        o.insert("q_gyro".into(), json!(self.q_gyro));
        o.insert("q_grav".into(), json!(self.q_grav));
        o.insert("r_cog".into(), by_body(&self.r_cog));
        o.insert("v_cog".into(), by_body(&self.v_cog));
        o.insert("omega".into(), by_body(&self.omega));
        let mut pts = Map::new();
        for (name, r, v) in &self.points {
            if name == "H1" || name == "V1" {
                o.insert(format!("r_{name}"), json!(r));
                o.insert(format!("v_{name}"), json!(v));
            }
            pts.insert(name.clone(), json!({ "r": r, "v": v }));
        }
        o.insert("points".into(), Value::Object(pts));
        o.insert("T".into(), json!(self.kinetic_energy));
        o.insert("ydot".into(), json!(self.ydot));
        Value::Object(o)
    }
}

/// Something that evaluates a model at a state.
pub trait Evaluator {
    /// Length of y.
    fn n_y(&self) -> usize;
    /// Length of z.
    fn n_z(&self) -> usize;
    /// Index in y of the first quaternion entry, if the root floats.
    fn quaternion_at(&self) -> Option<usize>;
    /// Evaluates everything at (y, z); lengths are the caller's to check.
    fn evaluate(&self, y: &[f64], z: &[f64]) -> Evaluation;
}

/// The racebike through its compiled generated code.
#[derive(Clone, Debug, Default)]
pub struct Compiled {
    /// Parameters and their precomputed terms.
    pub model: racebike::Model,
}

impl Evaluator for Compiled {
    fn n_y(&self) -> usize {
        racebike::N_Y
    }

    fn n_z(&self) -> usize {
        racebike::N_Z
    }

    fn quaternion_at(&self) -> Option<usize> {
        Some(3)
    }

    fn evaluate(&self, y: &[f64], z: &[f64]) -> Evaluation {
        let m = &self.model;
        let y: [f64; racebike::N_Y] = y.try_into().expect("caller checks the length of y");
        let z: [f64; racebike::N_Z] = z.try_into().expect("caller checks the length of z");
        let mut mm = [[0.0; racebike::N_Z]; racebike::N_Z];
        let (mut qa, mut qg, mut qw) = (
            [0.0; racebike::N_Z],
            [0.0; racebike::N_Z],
            [0.0; racebike::N_Z],
        );
        racebike::dynamics(m, &y, &z, &mut mm, &mut qa, &mut qg, &mut qw);
        let three = |f: &dyn Fn(&mut [f64; 3])| {
            let mut o = [0.0; 3];
            f(&mut o);
            o
        };
        let r_cog = racebike::COG_POSITIONS
            .iter()
            .map(|f| three(&|o| f(m, &y, o)))
            .collect();
        let v_cog = racebike::COG_VELOCITIES
            .iter()
            .map(|f| three(&|o| f(m, &y, &z, o)))
            .collect();
        let omega = racebike::BODY_OMEGAS
            .iter()
            .map(|f| three(&|o| f(m, &y, &z, o)))
            .collect();
        let points = racebike::POINT_NAMES
            .iter()
            .zip(
                racebike::POINT_POSITIONS
                    .iter()
                    .zip(racebike::POINT_VELOCITIES.iter()),
            )
            .map(|(n, (fr, fv))| {
                (
                    n.to_string(),
                    three(&|o| fr(m, &y, o)),
                    three(&|o| fv(m, &y, &z, o)),
                )
            })
            .collect();
        let mut t = [0.0];
        racebike::kinetic_energy(m, &y, &z, &mut t);
        let mut yd = [0.0; racebike::N_Y];
        racebike::ydot(m, &y, &z, &mut yd);
        Evaluation {
            y: y.to_vec(),
            z: z.to_vec(),
            m: mm.iter().map(|r| r.to_vec()).collect(),
            q_app: qa.to_vec(),
            q_gyro: qg.to_vec(),
            q_grav: qw.to_vec(),
            bodies: racebike::BODIES.iter().map(|s| s.to_string()).collect(),
            r_cog,
            v_cog,
            omega,
            points,
            kinetic_energy: t[0],
            ydot: yd.to_vec(),
        }
    }
}

/// Any spec, through the instruction interpreter of its lowered programs.
#[derive(Clone, Debug)]
pub struct Interpreted {
    /// The generated model.
    pub model: codegen::Generated,
    params: Vec<f64>,
    k: Vec<f64>,
    by_name: HashMap<String, usize>,
    quaternion: Option<usize>,
}

impl Interpreted {
    /// Generates `spec` and precomputes its parameter-only table.
    pub fn new(spec: &model_spec::Spec) -> Self {
        Self::from_generated(codegen::generate(spec, "(interpreted)"), spec)
    }

    /// Wraps a model already generated from `spec`.
    pub fn from_generated(model: codegen::Generated, spec: &model_spec::Spec) -> Self {
        let params: Vec<f64> = spec.params.iter().map(|p| p.value).collect();
        let mut out = vec![Vec::new()];
        model.derive.eval(&[], &params, &[], &mut out);
        let by_name = model
            .programs
            .iter()
            .enumerate()
            .map(|(i, p)| (p.def.name.clone(), i))
            .collect();
        let quaternion = spec.floating_joint().map(|_| 3);
        Interpreted {
            model,
            params,
            k: out.pop().unwrap(),
            by_name,
            quaternion,
        }
    }

    /// Runs the program `name` on the given inputs; returns its outputs.
    pub fn run(&self, name: &str, inputs: &[&[f64]]) -> Vec<Vec<f64>> {
        let p = &self.model.programs[self.by_name[name]];
        let mut out = vec![Vec::new(); p.def.outputs.len()];
        p.eval(inputs, &self.params, &self.k, &mut out);
        out
    }

    fn group(&self, group: &str, inputs: &[&[f64]]) -> Vec<[f64; 3]> {
        self.model
            .programs
            .iter()
            .filter(|p| p.def.group.as_deref() == Some(group))
            .map(|p| {
                let o = self.run(&p.def.name, inputs);
                [o[0][0], o[0][1], o[0][2]]
            })
            .collect()
    }
}

impl Evaluator for Interpreted {
    fn n_y(&self) -> usize {
        self.model.y_names.len()
    }

    fn n_z(&self) -> usize {
        self.model.z_names.len()
    }

    fn quaternion_at(&self) -> Option<usize> {
        self.quaternion
    }

    fn evaluate(&self, y: &[f64], z: &[f64]) -> Evaluation {
        let d = self.run("dynamics", &[y, z]);
        let nz = z.len();
        let pos = self.group("POINT_POSITIONS", &[y]);
        let vel = self.group("POINT_VELOCITIES", &[y, z]);
        Evaluation {
            y: y.to_vec(),
            z: z.to_vec(),
            m: d[0].chunks(nz).map(|r| r.to_vec()).collect(),
            q_app: d[1].clone(),
            q_gyro: d[2].clone(),
            q_grav: d[3].clone(),
            bodies: self.model.body_ids.clone(),
            r_cog: self.group("COG_POSITIONS", &[y]),
            v_cog: self.group("COG_VELOCITIES", &[y, z]),
            omega: self.group("BODY_OMEGAS", &[y, z]),
            points: self
                .model
                .point_names
                .iter()
                .cloned()
                .zip(pos.into_iter().zip(vel))
                .map(|(n, (r, v))| (n, r, v))
                .collect(),
            kinetic_energy: self.run("kinetic_energy", &[y, z])[0][0],
            ydot: self.run("ydot", &[y, z])[0].clone(),
        }
    }
}
