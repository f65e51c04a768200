//! Evaluating every model quantity at one state: the [`Evaluator`] trait and
//! the compiled racebike ([`Compiled`], the generated code). The `bike-aim`
//! binary adds any spec through the instruction interpreter; both produce an
//! [`Evaluation`], which is what `bike-aim eval` prints.

use generated::racebike;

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
        racebike::QUATERNION_AT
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
