//! Any spec through the instruction interpreter of its lowered programs
//! (`bike-aim eval --spec`): the run-time use of `codegen`, which only the
//! binary may make.

use std::collections::HashMap;

use runtime::evaluator::{Evaluation, Evaluator};

/// Any spec, through the instruction interpreter of its lowered programs.
#[derive(Clone, Debug)]
pub struct Interpreted {
    /// The generated model.
    pub model: codegen::Generated,
    params: Vec<f64>,
    k: Vec<f64>,
    by_name: HashMap<String, usize>,
    quaternion: Option<usize>,
    /// The interpreter's scratch, reused across calls.
    temps: std::cell::RefCell<Vec<f64>>,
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
        model
            .derive
            .eval(&[], &params, &[], &mut Vec::new(), &mut out);
        let by_name = model
            .programs
            .iter()
            .enumerate()
            .map(|(i, p)| (p.def.name.clone(), i))
            .collect();
        let quaternion = model.tables.quaternion_at;
        Interpreted {
            model,
            params,
            k: out.pop().unwrap(),
            by_name,
            quaternion,
            temps: Default::default(),
        }
    }

    /// This model with base parameters set to new SI values (by name), the
    /// parameter-only table recomputed: derived parameters follow, since the
    /// programs read base parameters only. Names that are not base
    /// parameters of the model are returned as the error.
    pub fn with_base_values(&self, values: &[(&str, f64)]) -> Result<Self, String> {
        let mut out = self.clone();
        for (name, v) in values {
            match out.model.params.iter().any(|p| p.name == *name) {
                true => {
                    let i = out
                        .model
                        .all_param_names
                        .iter()
                        .position(|n| n == name)
                        .expect("a base parameter is a parameter");
                    out.params[i] = *v;
                }
                false if out.model.derived.iter().any(|d| d.name == *name) => {
                    return Err(format!(
                        "`{name}` is derived: set the parameters it is computed from"
                    ));
                }
                false => return Err(format!("no parameter `{name}` in the model")),
            }
        }
        let mut k = vec![Vec::new()];
        out.model
            .derive
            .eval(&[], &out.params, &[], &mut Vec::new(), &mut k);
        out.k = k.pop().unwrap();
        Ok(out)
    }

    /// Runs the program `name` in the number type `T` (dual numbers for
    /// exact derivatives); the parameters stay `f64`.
    pub fn run_in<T: codegen::program::Real>(&self, name: &str, inputs: &[&[T]]) -> Vec<Vec<T>> {
        let p = &self.model.programs[self.by_name[name]];
        let mut out = vec![Vec::new(); p.def.outputs.len()];
        p.eval_in(inputs, &self.params, &self.k, &mut Vec::new(), &mut out);
        out
    }

    /// Whether the model has a program called `name`.
    pub fn has(&self, name: &str) -> bool {
        self.by_name.contains_key(name)
    }

    /// Runs the program `name` on the given inputs; returns its outputs.
    pub fn run(&self, name: &str, inputs: &[&[f64]]) -> Vec<Vec<f64>> {
        let p = &self.model.programs[self.by_name[name]];
        let mut out = vec![Vec::new(); p.def.outputs.len()];
        let mut temps = self.temps.take();
        p.eval(inputs, &self.params, &self.k, &mut temps, &mut out);
        self.temps.replace(temps);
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

/// Any spec with constraints through the interpreter, for
/// `runtime::constrained` (the sizes are the model's: `n_y`, `n_z`,
/// `CONSTRAINT_ROWS` and the holonomic ones; others panic).
impl<const NY: usize, const NZ: usize, const NC: usize, const NH: usize>
    runtime::constrained::ConstrainedModel<NY, NZ, NC, NH> for Interpreted
{
    fn quaternion_at(&self) -> Option<usize> {
        self.quaternion
    }

    fn dynamics(&self, y: &[f64; NY], z: &[f64; NZ], m: &mut [[f64; NZ]; NZ], q: &mut [f64; NZ]) {
        let d = self.run("dynamics", &[y, z]);
        for i in 0..NZ {
            m[i].copy_from_slice(&d[0][i * NZ..(i + 1) * NZ]);
            q[i] = d[1][i] + d[2][i] + d[3][i];
        }
    }

    fn ydot(&self, y: &[f64; NY], z: &[f64; NZ], out: &mut [f64; NY]) {
        out.copy_from_slice(&self.run("ydot", &[y, z])[0]);
    }

    fn residual(&self, y: &[f64; NY], out: &mut [f64; NH]) {
        out.copy_from_slice(&self.run("constraint_residual", &[y])[0]);
    }

    fn jacobian(&self, y: &[f64; NY], out: &mut [[f64; NZ]; NC]) {
        let b = self.run("constraint_jacobian", &[y]);
        for (i, row) in out.iter_mut().enumerate() {
            row.copy_from_slice(&b[0][i * NZ..(i + 1) * NZ]);
        }
    }

    fn bias(&self, y: &[f64; NY], z: &[f64; NZ], out: &mut [f64; NC]) {
        out.copy_from_slice(&self.run("constraint_bias", &[y, z])[0]);
    }
}

/// Any spec with constraints through the interpreter, for `runtime::kane`
/// (`NU` the model's `kane_independent`; others panic).
impl<const NY: usize, const NZ: usize, const NU: usize, const NC: usize, const NH: usize>
    runtime::kane::KaneModel<NY, NZ, NU, NC, NH> for Interpreted
{
    fn independent(&self) -> [usize; NU] {
        self.model
            .tables
            .kane_independent
            .as_slice()
            .try_into()
            .expect("NU is the model's number of independent speeds")
    }

    fn kane_dynamics(
        &self,
        y: &[f64; NY],
        u: &[f64; NU],
        q_ext: &[f64; NZ],
        ydot: &mut [f64; NY],
        udot: &mut [f64; NU],
    ) -> f64 {
        let d = self.run("kane_dynamics", &[y, u, q_ext]);
        ydot.copy_from_slice(&d[0]);
        udot.copy_from_slice(&d[1]);
        d[2][0]
    }

    fn kane_speeds(&self, y: &[f64; NY], u: &[f64; NU], z: &mut [f64; NZ]) {
        z.copy_from_slice(&self.run("kane_speeds", &[y, u])[0]);
    }
}
