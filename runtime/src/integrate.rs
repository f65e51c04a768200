//! Forward integration of the equations of motion `M(y) zdot = q(y, z)`,
//! `ydot = f(y, z)` with classical fixed-step RK4, the mass matrix solved by
//! the blocked square-root-free L D L^T of [`crate::mass_solve`] and the
//! quaternion renormalised after each step.

use generated::racebike::{self, Model, N_Y, N_Z};

/// Index in y of the chassis quaternion's first entry (e0), from the
/// generated tables; a spec without a floating root does not compile here.
pub const QUATERNION_AT: usize = match racebike::QUATERNION_AT {
    Some(i) => i,
    None => panic!("the racebike's root must float"),
};
/// The entries of y that hold the chassis quaternion (e0, e1, e2, e3).
pub const QUATERNION: std::ops::Range<usize> = QUATERNION_AT..QUATERNION_AT + 4;

/// The chassis attitude held in `y` (the quaternion need not be normalised).
pub fn attitude_of(y: &[f64; N_Y]) -> nalgebra::UnitQuaternion<f64> {
    let [w, i, j, k] = [0, 1, 2, 3].map(|e| y[QUATERNION_AT + e]);
    nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, i, j, k))
}

/// Writes the chassis attitude `q` into `y`.
pub fn set_attitude(y: &mut [f64; N_Y], q: &nalgebra::UnitQuaternion<f64>) {
    y[QUATERNION].copy_from_slice(&[q.w, q.i, q.j, q.k]);
}

/// A state of the racebike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// Generalized coordinates.
    pub y: [f64; N_Y],
    /// Generalized velocities.
    pub z: [f64; N_Z],
}

impl State {
    /// The chassis attitude, the unit quaternion y[QUATERNION] (e0, e1, e2, e3).
    pub fn attitude(&self) -> nalgebra::UnitQuaternion<f64> {
        attitude_of(&self.y)
    }
}

/// Why a step could not be taken.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StepError {
    /// M(y) was not positive definite (never for a valid model; reported, not panicked).
    #[error("mass matrix not positive definite at t = {t} s")]
    NotPositiveDefinite {
        /// Time.
        t: f64,
    },
    /// The state became NaN or infinite.
    #[error("non-finite state at t = {t} s")]
    NonFinite {
        /// Time.
        t: f64,
    },
}

/// Generalized accelerations with the given extra generalized force
/// (`q_app + q_gyro + q_extra`).
pub fn zdot(m: &Model, s: &State, q_extra: &[f64; N_Z], t: f64) -> Result<[f64; N_Z], StepError> {
    accelerations(m, s, q_extra, Gravity::InForce, t)
}

/// Whether the force handed to the integrator holds gravity already.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gravity {
    /// The force includes `q_grav`.
    InForce,
    /// The force excludes it; the integrator adds the `q_grav` that the
    /// fused generated `dynamics` computes with M anyway (cheaper than a
    /// separate `q_grav` call in every force evaluation).
    Added,
}

fn accelerations(
    m: &Model,
    s: &State,
    q_extra: &[f64; N_Z],
    gravity: Gravity,
    t: f64,
) -> Result<[f64; N_Z], StepError> {
    let mut mm = [[0.0; N_Z]; N_Z];
    let (mut qa, mut qg, mut qw) = ([0.0; N_Z], [0.0; N_Z], [0.0; N_Z]);
    racebike::dynamics(m, &s.y, &s.z, &mut mm, &mut qa, &mut qg, &mut qw);
    let mut q: [f64; N_Z] = std::array::from_fn(|i| qa[i] + qg[i] + q_extra[i]);
    if gravity == Gravity::Added {
        for (qi, w) in q.iter_mut().zip(&qw) {
            *qi += w;
        }
    }
    if !crate::mass_solve::solve(&mm, &mut q) {
        return Err(StepError::NotPositiveDefinite { t });
    }
    Ok(q)
}

fn derivative(
    m: &Model,
    s: &State,
    q_extra: &[f64; N_Z],
    gravity: Gravity,
    t: f64,
) -> Result<State, StepError> {
    let mut yd = [0.0; N_Y];
    racebike::ydot(m, &s.y, &s.z, &mut yd);
    Ok(State {
        y: yd,
        z: accelerations(m, s, q_extra, gravity, t)?,
    })
}

fn axpy(s: &State, h: f64, d: &State) -> State {
    let mut o = *s;
    for i in 0..N_Y {
        o.y[i] += h * d.y[i];
    }
    for i in 0..N_Z {
        o.z[i] += h * d.z[i];
    }
    o
}

/// One RK4 step of size `h` without external forces (free flight).
pub fn rk4_step(m: &Model, s: &State, h: f64, t: f64) -> Result<State, StepError> {
    rk4_step_with(m, s, h, t, &mut |_, _| [0.0; N_Z])
}

/// One RK4 step of size `h` with the generalized forces `q(t, state)`
/// added to `q_app + q_gyro` (gravity, tyres, ... are the caller's).
pub fn rk4_step_with(
    m: &Model,
    s: &State,
    h: f64,
    t: f64,
    q: &mut dyn FnMut(f64, &State) -> [f64; N_Z],
) -> Result<State, StepError> {
    rk4_step_traced(m, s, h, t, q).map(|(next, _)| next)
}

/// [`rk4_step_with`] that also returns the derivative at the start of the
/// step (its first stage): the state's acceleration for logging, free.
pub fn rk4_step_traced(
    m: &Model,
    s: &State,
    h: f64,
    t: f64,
    q: &mut dyn FnMut(f64, &State) -> [f64; N_Z],
) -> Result<(State, State), StepError> {
    rk4_step_gravity(m, s, h, t, Gravity::InForce, q)
}

/// [`rk4_step_traced`] with the force's gravity convention stated
/// (`Gravity::Added`: `q` returns the non-gravitational forces only).
pub fn rk4_step_gravity(
    m: &Model,
    s: &State,
    h: f64,
    t: f64,
    gravity: Gravity,
    q: &mut dyn FnMut(f64, &State) -> [f64; N_Z],
) -> Result<(State, State), StepError> {
    let s2 = |h2: f64, k: &State| axpy(s, h2, k);
    let k1 = derivative(m, s, &q(t, s), gravity, t)?;
    let x2 = s2(h / 2.0, &k1);
    let k2 = derivative(m, &x2, &q(t + h / 2.0, &x2), gravity, t + h / 2.0)?;
    let x3 = s2(h / 2.0, &k2);
    let k3 = derivative(m, &x3, &q(t + h / 2.0, &x3), gravity, t + h / 2.0)?;
    let x4 = s2(h, &k3);
    let k4 = derivative(m, &x4, &q(t + h, &x4), gravity, t + h)?;
    let mut o = *s;
    for i in 0..N_Y {
        o.y[i] += h / 6.0 * (k1.y[i] + 2.0 * k2.y[i] + 2.0 * k3.y[i] + k4.y[i]);
    }
    for i in 0..N_Z {
        o.z[i] += h / 6.0 * (k1.z[i] + 2.0 * k2.z[i] + 2.0 * k3.z[i] + k4.z[i]);
    }
    let n = o.y[QUATERNION].iter().map(|e| e * e).sum::<f64>().sqrt();
    for e in &mut o.y[QUATERNION] {
        *e /= n;
    }
    if o.y.iter().chain(o.z.iter()).any(|v| !v.is_finite()) {
        return Err(StepError::NonFinite { t: t + h });
    }
    Ok((o, k1))
}

/// Kinetic energy `1/2 z^T M z`.
pub fn kinetic_energy(m: &Model, s: &State) -> f64 {
    let mut mm = [[0.0; N_Z]; N_Z];
    racebike::mass_matrix(m, &s.y, &mut mm);
    let mut t = 0.0;
    for i in 0..N_Z {
        for j in 0..N_Z {
            t += s.z[i] * mm[i][j] * s.z[j];
        }
    }
    0.5 * t
}

/// Potential energy of gravity `g sum_b m_b z_b` (z up, zero at z = 0).
pub fn potential_energy(m: &Model, s: &State) -> f64 {
    let g = m.params().g;
    // Body masses and CoG positions from the generated tables, body by body.
    m.body_masses()
        .iter()
        .zip(racebike::COG_POSITIONS)
        .map(|(mass, f)| {
            let mut r = [0.0; 3];
            f(m, &s.y, &mut r);
            mass * g * r[2]
        })
        .sum()
}

/// Linear momentum in inertial axes, `sum_b m_b v_b` = rows 0..3 of `M z`.
pub fn linear_momentum(m: &Model, s: &State) -> [f64; 3] {
    let mut mm = [[0.0; N_Z]; N_Z];
    racebike::mass_matrix(m, &s.y, &mut mm);
    let mut p = [0.0; 3];
    for (i, pi) in p.iter_mut().enumerate() {
        *pi = (0..N_Z).map(|j| mm[i][j] * s.z[j]).sum();
    }
    p
}
