//! Linear stability of straight running: a settled upright state at a given
//! speed and the Jacobians of the full state derivative (all force elements)
//! with respect to the state and the rider's steering torque, by central
//! differences. Used to study the weave, wobble and capsize modes and to
//! design rider feedback (examples `modes` and `lqr`).

use nalgebra::{DMatrix, DVector};

use runtime::bike::{Bike, Road};
use runtime::forces::internal::Inputs;
use runtime::integrate::{State, StepError, rk4_step_with, zdot};

/// The bike upright on a level road at z = 0, rolling straight along x at
/// speed `v` with its wheels spinning freely, near its static pose
/// (C1 0.437 m up, theta_S = -13.3 deg, 20 mm fork compression): a start
/// from which the suspension settles within a second.
pub fn upright(bike: &Bike, v: f64) -> State {
    let mut y = [0.0; 12];
    y[2] = 0.437;
    y[3] = 1.0;
    y[7] = (-13.3f64).to_radians();
    y[9] = 0.02;
    let mut z = [0.0; 11];
    z[0] = v;
    z[9] = v / bike.tyre_v.r0;
    z[10] = v / bike.tyre_h.r0;
    State { y, z }
}

/// Upright straight running at speed `v`: the state after the suspension
/// and tyres have settled for 1.5 s with the speed held; an error when the
/// bike does not settle (loads that tip it over, such as Appendix B's AIM
/// curves applied as aerodynamics).
pub fn straight_running(bike: &Bike, road: &dyn Road, v: f64) -> Result<State, StepError> {
    let mut s = upright(bike, v);
    let u = Inputs::default();
    for k in 0..3000 {
        s = rk4_step_with(&bike.model, &s, 5e-4, k as f64 * 5e-4, &mut |_, st| {
            bike.loads(st, &u, road).q
        })?;
        let f = v / s.z[0];
        s.z[0] = v;
        s.z[9] *= f;
        s.z[10] *= f;
    }
    Ok(s)
}

/// The state derivative (ydot, zdot) with steering and drive torques `u`.
pub fn derivative(bike: &Bike, road: &dyn Road, x: &[f64], u: [f64; 2]) -> DVector<f64> {
    let s = State {
        y: x[..12].try_into().unwrap(),
        z: x[12..].try_into().unwrap(),
    };
    let inp = Inputs {
        steer_torque: u[0],
        drive_torque: u[1],
        ..Default::default()
    };
    let mut yd = [0.0; 12];
    generated::racebike::ydot(&bike.model, &s.y, &s.z, &mut yd);
    let q = bike.loads(&s, &inp, road).q;
    let zd = zdot(&bike.model, &s, &q, 0.0).expect("mass matrix is positive definite");
    DVector::from_iterator(23, yd.iter().chain(zd.iter()).copied())
}

/// Jacobians A = df/dx (23 x 23) and B = df/du (23 x 2; steering, drive
/// torque) at state `s` and torques `u`, by central differences.
pub fn linearise_with(
    bike: &Bike,
    road: &dyn Road,
    s: &State,
    u: [f64; 2],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let x: Vec<f64> = s.y.iter().chain(s.z.iter()).copied().collect();
    let n = x.len();
    let mut a = DMatrix::zeros(n, n);
    for j in 0..n {
        let h = 1e-6 * x[j].abs().max(1.0);
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[j] += h;
        xm[j] -= h;
        a.set_column(
            j,
            &((derivative(bike, road, &xp, u) - derivative(bike, road, &xm, u)) / (2.0 * h)),
        );
    }
    let mut b = DMatrix::zeros(n, 2);
    for k in 0..2 {
        let (mut up, mut um) = (u, u);
        up[k] += 1.0;
        um[k] -= 1.0;
        b.set_column(
            k,
            &((derivative(bike, road, &x, up) - derivative(bike, road, &x, um)) / 2.0),
        );
    }
    (a, b)
}

/// Jacobians A and B = df/dtau (steering torque only) at state `s` without torques.
pub fn linearise(bike: &Bike, road: &dyn Road, s: &State) -> (DMatrix<f64>, DVector<f64>) {
    let (a, b) = linearise_with(bike, road, s, [0.0, 0.0]);
    (a, b.column(0).into_owned())
}

/// Zero-order-hold discretisation `(A_d, B_d)` with period `dt` (series to third order).
pub fn discretise(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let a2 = a * a;
    let ad =
        DMatrix::identity(n, n) + a * dt + &a2 * (dt * dt / 2.0) + &a2 * a * (dt.powi(3) / 6.0);
    let bd = (DMatrix::identity(n, n) * dt + a * (dt * dt / 2.0) + &a2 * (dt.powi(3) / 6.0)) * b;
    (ad, bd)
}

/// Eigenvalues (re, |im|) of A, largest real part first, without the
/// neutral modes (position, heading, spin angles, quaternion norm).
pub fn modes(a: &DMatrix<f64>) -> Vec<(f64, f64)> {
    let mut ev: Vec<(f64, f64)> = a
        .complex_eigenvalues()
        .iter()
        .filter(|e| e.re.abs() > 1e-6 || e.im.abs() > 1e-6)
        .map(|e| (e.re, e.im.abs()))
        .collect();
    ev.sort_by(|p, q| q.0.total_cmp(&p.0));
    ev.dedup_by(|p, q| (p.0 - q.0).abs() < 1e-9 && (p.1 - q.1).abs() < 1e-9);
    ev
}
