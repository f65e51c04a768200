//! Forward integration of the equations of motion `M(y) zdot = q(y, z)`,
//! `ydot = f(y, z)` with classical fixed-step RK4, the mass matrix solved by
//! the blocked square-root-free L D L^T of [`crate::mass_solve`] and the
//! quaternion renormalised after each step; and the same step with chosen
//! velocities (the wheel spins, damped by their slip forces faster than RK4
//! can follow at the race's step) integrated by ETDRK4 instead
//! ([`etd_rk4_step_gravity`]).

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
    etd_rk4_step_gravity::<0>(m, s, h, t, gravity, &[], q)
}

/// A velocity whose own rate of decay the step treats exactly: entry
/// `index` of z, whose acceleration falls by `rate` (1/s) per unit of it
/// (`d zdot_i / d z_i ~ -rate`; a wheel's spin damped by its slip force).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stiff {
    /// Entry of z.
    pub index: usize,
    /// Decay rate, 1/s (negative where the velocity runs away, as a spin
    /// beyond its tyre's force peak; the exponential grows then, exactly).
    pub rate: f64,
}

/// The weights of ETDRK4 for one stiff entry at step `h` and decay rate
/// `rate`: `e^x`, `e^(x/2)`, the half step's `(e^(x/2) - 1) / c` and the
/// final weights `h (phi1 - 3 phi2 + 4 phi3)`, `h (2 phi2 - 4 phi3)`,
/// `h (4 phi3 - phi2)` (x = c h, c = -rate; Cox and Matthews 2002).
struct EtdWeights {
    e: f64,
    e2: f64,
    q: f64,
    f1: f64,
    f2: f64,
    f3: f64,
}

impl EtdWeights {
    fn new(rate: f64, h: f64) -> Self {
        let x = -rate * h;
        let (p1, p2, p3) = phi123(x);
        let (p1_half, _, _) = phi123(x / 2.0);
        EtdWeights {
            e: x.exp(),
            e2: (x / 2.0).exp(),
            q: h / 2.0 * p1_half,
            f1: h * (p1 - 3.0 * p2 + 4.0 * p3),
            f2: h * (2.0 * p2 - 4.0 * p3),
            f3: h * (4.0 * p3 - p2),
        }
    }
}

/// phi_1, phi_2, phi_3 at x (phi_k(x) = sum_n x^n / (n + k)!): by their
/// series where the closed forms cancel (|x| < 1), else closed.
fn phi123(x: f64) -> (f64, f64, f64) {
    if x.abs() < 1.0 {
        // 20 terms: x^20 / 20! < 1e-18.
        let (mut p1, mut p2, mut p3) = (0.0, 0.0, 0.0);
        // term = x^n / n!; x^n / (n + k)! = term n! / (n + k)!.
        let mut term = 1.0;
        for n in 0..20 {
            let nf = n as f64;
            p1 += term / (nf + 1.0);
            p2 += term / ((nf + 1.0) * (nf + 2.0));
            p3 += term / ((nf + 1.0) * (nf + 2.0) * (nf + 3.0));
            term *= x / (nf + 1.0);
        }
        (p1, p2, p3)
    } else {
        let e = x.exp();
        let p1 = (e - 1.0) / x;
        let p2 = (e - 1.0 - x) / (x * x);
        let p3 = (e - 1.0 - x - 0.5 * x * x) / (x * x * x);
        (p1, p2, p3)
    }
}

/// One step of RK4 in which the velocities `stiff` follow ETDRK4 instead
/// (Cox and Matthews 2002, exponential time differencing): their linear
/// decay `-rate z_i` is integrated exactly and the rest of their
/// acceleration by the same four stages, so a decay rate far beyond RK4's
/// stability limit (|rate h| < 2.78) is stable and a quasi-steady balance
/// (zdot_i = 0) is kept exactly. Every other entry is classical RK4 to the
/// bit, and so is the whole step when `stiff` is empty. Returns the new
/// state and the first stage (the derivative at `s`).
pub fn etd_rk4_step_gravity<const S: usize>(
    m: &Model,
    s: &State,
    h: f64,
    t: f64,
    gravity: Gravity,
    stiff: &[Stiff; S],
    q: &mut dyn FnMut(f64, &State) -> [f64; N_Z],
) -> Result<(State, State), StepError> {
    let w = stiff.map(|st| EtdWeights::new(st.rate, h));
    // N_i = zdot_i + rate z_i, the part of a stiff entry's acceleration
    // beyond its linear decay.
    let nonlinear = |k: &State, x: &State, st: &Stiff| k.z[st.index] + st.rate * x.z[st.index];
    let s2 = |h2: f64, k: &State| axpy(s, h2, k);
    let k1 = derivative(m, s, &q(t, s), gravity, t)?;
    let mut x2 = s2(h / 2.0, &k1);
    let n1 = stiff.map(|st| nonlinear(&k1, s, &st));
    for ((st, w), n1) in stiff.iter().zip(&w).zip(&n1) {
        x2.z[st.index] = w.e2 * s.z[st.index] + w.q * n1;
    }
    let k2 = derivative(m, &x2, &q(t + h / 2.0, &x2), gravity, t + h / 2.0)?;
    let mut x3 = s2(h / 2.0, &k2);
    let n2 = stiff.map(|st| nonlinear(&k2, &x2, &st));
    for ((st, w), n2) in stiff.iter().zip(&w).zip(&n2) {
        x3.z[st.index] = w.e2 * s.z[st.index] + w.q * n2;
    }
    let k3 = derivative(m, &x3, &q(t + h / 2.0, &x3), gravity, t + h / 2.0)?;
    let mut x4 = s2(h, &k3);
    let n3 = stiff.map(|st| nonlinear(&k3, &x3, &st));
    for (k, (st, w)) in stiff.iter().zip(&w).enumerate() {
        x4.z[st.index] = w.e2 * x2.z[st.index] + w.q * (2.0 * n3[k] - n1[k]);
    }
    let k4 = derivative(m, &x4, &q(t + h, &x4), gravity, t + h)?;
    let mut o = *s;
    for i in 0..N_Y {
        o.y[i] += h / 6.0 * (k1.y[i] + 2.0 * k2.y[i] + 2.0 * k3.y[i] + k4.y[i]);
    }
    for i in 0..N_Z {
        o.z[i] += h / 6.0 * (k1.z[i] + 2.0 * k2.z[i] + 2.0 * k3.z[i] + k4.z[i]);
    }
    for (k, (st, w)) in stiff.iter().zip(&w).enumerate() {
        let n4 = nonlinear(&k4, &x4, st);
        o.z[st.index] = w.e * s.z[st.index] + w.f1 * n1[k] + w.f2 * (n2[k] + n3[k]) + w.f3 * n4;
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

#[cfg(test)]
mod tests {
    use super::phi123;

    #[test]
    fn phi_functions_join_their_series_and_closed_forms() {
        assert_eq!(phi123(0.0), (1.0, 0.5, 1.0 / 6.0));
        // Either side of the switch at |x| = 1 the two forms agree.
        for x in [-1.0f64, 1.0] {
            let e = x.exp();
            let closed = (
                (e - 1.0) / x,
                (e - 1.0 - x) / (x * x),
                (e - 1.0 - x - 0.5 * x * x) / (x * x * x),
            );
            let series = phi123(x * (1.0 - 1e-15));
            for (a, b) in [
                (series.0, closed.0),
                (series.1, closed.1),
                (series.2, closed.2),
            ] {
                assert!((a - b).abs() < 1e-13 * b.abs(), "x {x}: {a} against {b}");
            }
        }
        // Far out on the stiff side: phi_k(x) -> -1/x, 1/x^2 ... as e^x vanishes.
        let (p1, p2, p3) = phi123(-40.0);
        assert!((p1 - 1.0 / 40.0).abs() < 1e-15);
        assert!((p2 - (1.0 / 40.0 - 1.0 / 1600.0)).abs() < 1e-15);
        assert!(p3 > 0.0 && p3 < p2);
    }
}
