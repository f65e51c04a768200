//! The tyre loads, longitudinal tyre forces and rider steering torque inside
//! `q_act`, solved per sample so that the AIM forces of Sec. 4.6 follow
//! (the reading of `../shared/MODEL.md`, "AIM identification").
//!
//! The AIM load acts on the chassis only, so the five rows of the internal
//! coordinates (theta_S, delta, s_G, omega_V, omega_H) of
//! `M zdot - q_app - q_gyro = q_known + B u + q_aim` have no AIM part: they
//! are five linear equations in the five unknowns
//! `u = (F_x,H, F_x,V, F_z,H, F_z,V, tau_steer)`. The steering torque acts
//! on the steering row alone, so the other four rows give the four tyre
//! forces and the steering row then the torque. Known: the state, its
//! acceleration, the measured suspension strokes (in the state), drive
//! torque and brake torques. The lateral tyre forces come from the lean and
//! slip angles of the contact kinematics as the tyre model of the simulator
//! forms them (camber + slip angle, Eq. 3.52, saturated; friction ellipse
//! Eqs. 3.53-3.54): per unit load `F_y / F_z = c_lat g(lean, alpha)`, and the
//! ellipse factor `c_lat` depends on `F_x / F_z`, so `c_lat` is found by a
//! secant iteration on the two factors, each pass a 2 x 2 solve (Woodbury
//! update of one 4 x 4 elimination; 3-6 passes along a race lap). The
//! rolling-resistance moment is `-f_rr r_e tanh(omega r_e / v_reg)` per unit
//! load, also linear in `F_z`. The six chassis rows then give `q_aim`.

use generated::racebike::{self, N_Z};
use nalgebra::Vector3;

use crate::bike::Bike;
use crate::forces::internal::{self, I_DELTA, Inputs};
use crate::forces::tyre::{self, Contact, TyreParams, Wheel};
use crate::integrate::State;

/// Rows of the internal coordinates without the steering
/// (theta_S, s_G, omega_V, omega_H): the steering torque acts on the
/// steering row alone, so these four give the four tyre forces and the
/// steering row then gives the torque.
const FORCE_ROWS: [usize; 4] = [6, 8, 9, 10];

/// What the solve found at one sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Solved {
    /// Generalized AIM forces (rows 0..6; the internal rows are zero to round-off).
    pub q_aim: [f64; N_Z],
    /// All non-AIM active forces, q_act.
    pub q_act: [f64; N_Z],
    /// Rear and front longitudinal tyre forces, N.
    pub fx: (f64, f64),
    /// Rear and front lateral tyre forces, N.
    pub fy: (f64, f64),
    /// Rear and front normal loads, N.
    pub fz: (f64, f64),
    /// Rider steering torque, N m.
    pub steer_torque: f64,
    /// Passes of the friction-ellipse iteration.
    pub passes: usize,
    /// Rear and front contact points (with the state's deflection), inertial axes, m.
    pub contacts: (Vector3<f64>, Vector3<f64>),
}

/// The generalized forces of unit forces along the contact axes (x_c,
/// y_c, n) at the contact point: `J_vz^T e` for each axis (what
/// `tyre::generalized` forms for a unit force, three at once).
fn axes_columns(c: &Contact) -> [[f64; N_Z]; 3] {
    // Plain loops: nested `array::from_fn` closures were not inlined here
    // (perf: 1.5 % of the per-sample cost in the closure call alone).
    let mut out = [[0.0; N_Z]; 3];
    for (col, e) in out.iter_mut().zip(&c.axes) {
        for j in 0..N_Z {
            col[j] = c.jacobian[0][j] * e.x + c.jacobian[1][j] * e.y + c.jacobian[2][j] * e.z;
        }
    }
    out
}

/// Lateral force per unit load before the friction ellipse, as the
/// simulator's tyre forms it (`tyre::lateral_force` at unit load).
fn lateral_per_load(p: &TyreParams, c: &Contact) -> f64 {
    let (_, sy) = tyre::slips(c.v_x, c.v_slip.1, c.omega, c.r_e, p.v_reg);
    tyre::lateral_force(p, 1.0, c.lean, sy.atan())
}

/// `A X = B` for N x N A and `R` right-hand sides (the columns of B, given
/// as rows of `b`) by Gaussian elimination with partial pivoting, written
/// out for fixed sizes (nalgebra's generic LU was 40 % of the per-sample
/// cost); `None` when A is singular.
fn solve_n<const N: usize, const R: usize>(
    mut a: [[f64; N]; N],
    mut b: [[f64; N]; R],
) -> Option<[[f64; N]; R]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..N {
        let p = (k..N).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if !(a[p][k].abs() > 1e-13 * scale) {
            return None;
        }
        a.swap(k, p);
        for rhs in b.iter_mut() {
            rhs.swap(k, p);
        }
        let inv = 1.0 / a[k][k];
        for i in k + 1..N {
            let f = a[i][k] * inv;
            for j in k..N {
                a[i][j] -= f * a[k][j];
            }
            for rhs in b.iter_mut() {
                rhs[i] -= f * rhs[k];
            }
        }
    }
    let mut x = [[0.0; N]; R];
    for (xr, rhs) in x.iter_mut().zip(&b) {
        for i in (0..N).rev() {
            let s: f64 = (i + 1..N).map(|j| a[i][j] * xr[j]).sum();
            xr[i] = (rhs[i] - s) / a[i][i];
        }
    }
    Some(x)
}

/// Solves for the tyre forces and the steering torque at state `s` with
/// acceleration `zdot`, drive and brake torques `known` (its steering
/// torque is ignored), on the level road through the origin with normal
/// `normal`. `None` when the five rows are singular (both wheels unloaded
/// and the bike in free flight).
pub fn solve(
    bike: &Bike,
    s: &State,
    zdot: &[f64; N_Z],
    known: &Inputs,
    normal: &Vector3<f64>,
) -> Option<Solved> {
    let m = &bike.model;
    let (y, z) = (&s.y, &s.z);
    let at = Vector3::zeros();
    let ch = tyre::contact(m, y, z, Wheel::Rear, &bike.tyre_h, &at, normal);
    let cv = tyre::contact(m, y, z, Wheel::Front, &bike.tyre_v, &at, normal);
    // Left-hand side: inertia minus the apparent, gyroscopic and known forces.
    let mut mm = [[0.0; N_Z]; N_Z];
    let (mut qa, mut qg, mut qw) = ([0.0; N_Z], [0.0; N_Z], [0.0; N_Z]);
    racebike::dynamics(m, y, z, &mut mm, &mut qa, &mut qg, &mut qw);
    let u0 = Inputs {
        steer_torque: 0.0,
        ..*known
    };
    let qi = internal::generalized(&bike.internal, y, z, &u0);
    let q_known: [f64; N_Z] = std::array::from_fn(|i| qw[i] + qi[i]);
    let mut lhs = [0.0; N_Z];
    for i in 0..N_Z {
        let mut v = -qa[i] - qg[i] - q_known[i];
        for j in 0..N_Z {
            v += mm[i][j] * zdot[j];
        }
        lhs[i] = v;
    }
    let (gh, gv) = (
        lateral_per_load(&bike.tyre_h, &ch),
        lateral_per_load(&bike.tyre_v, &cv),
    );
    // Rolling-resistance moment per unit load, N m / N.
    let (rh, rv) = (
        tyre::rolling_moment(&bike.tyre_h, 1.0, &ch),
        tyre::rolling_moment(&bike.tyre_v, 1.0, &cv),
    );
    // Columns of the unknowns; the normal-load columns are the load's own
    // column plus c_lat g times the unit lateral column, so each pass of the
    // ellipse iteration only re-mixes precomputed columns.
    let (jh, jv) = (axes_columns(&ch), axes_columns(&cv));
    let col_fx = (jh[0], jv[0]);
    let col_fz: ([f64; N_Z], [f64; N_Z]) = (
        std::array::from_fn(|i| jh[2][i] + rh * ch.axle_jacobian[i]),
        std::array::from_fn(|i| jv[2][i] + rv * cv.axle_jacobian[i]),
    );
    let col_fy: ([f64; N_Z], [f64; N_Z]) = (
        std::array::from_fn(|i| gh * jh[1][i]),
        std::array::from_fn(|i| gv * jv[1][i]),
    );
    let b: [f64; 4] = std::array::from_fn(|r| lhs[FORCE_ROWS[r]]);
    let (mut c_lat, mut u, mut passes) = ((1.0, 1.0), [0.0; 4], 0);
    let column = |k: usize, c_lat: (f64, f64), i: usize| match k {
        0 => col_fx.0[i],
        1 => col_fx.1[i],
        2 => col_fz.0[i] + c_lat.0 * col_fy.0[i],
        _ => col_fz.1[i] + c_lat.1 * col_fy.1[i],
    };
    let ellipse = |fx: f64, fz: f64, p: &TyreParams| tyre::ellipse_factor(fx, p.fx_max * fz);
    // Fixed point c = ellipse(u(c)), by the secant method on g(c) = ellipse(u(c)) - c
    // for each wheel (plain iteration contracts by only ~0.5 per pass when
    // the tyres use much of their grip).
    let mut prev: Option<((f64, f64), (f64, f64))> = None;
    // A(c) = A0 + c_H a_H e_2^T + c_V a_V e_3^T: the ellipse factors only
    // scale the lateral parts of the two load columns, a rank-2 update of
    // the matrix at c = 0. One elimination gives z0 = A0^-1 b and
    // Z = A0^-1 [a_H a_V]; then u(c) = z0 - Z w with the 2 x 2
    // (I + C V^T Z) w = C V^T z0 (Woodbury), so a pass costs a 2 x 2 solve.
    let mut base = [[0.0; 4]; 4];
    for (r, row) in base.iter_mut().enumerate() {
        for (k, a) in row.iter_mut().enumerate() {
            *a = column(k, (0.0, 0.0), FORCE_ROWS[r]);
        }
    }
    let a_h: [f64; 4] = std::array::from_fn(|r| col_fy.0[FORCE_ROWS[r]]);
    let a_v: [f64; 4] = std::array::from_fn(|r| col_fy.1[FORCE_ROWS[r]]);
    let woodbury = solve_n(base, [b, a_h, a_v]);
    let at_c = |c: (f64, f64)| -> Option<[f64; 4]> {
        let [z0, z_h, z_v] = woodbury.as_ref()?;
        // (I + C V^T Z) w = C V^T z0, V^T picks rows 2 and 3.
        let m = [
            [1.0 + c.0 * z_h[2], c.0 * z_v[2]],
            [c.1 * z_h[3], 1.0 + c.1 * z_v[3]],
        ];
        let r = [c.0 * z0[2], c.1 * z0[3]];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        if !(det.abs() > 1e-12) {
            return None;
        }
        let w = [
            (r[0] * m[1][1] - m[0][1] * r[1]) / det,
            (m[0][0] * r[1] - m[1][0] * r[0]) / det,
        ];
        Some(std::array::from_fn(|k| {
            z0[k] - z_h[k] * w[0] - z_v[k] * w[1]
        }))
    };
    for pass in 1..=50 {
        passes = pass;
        u = match at_c(c_lat) {
            Some(u) => u,
            // A0 or the 2 x 2 singular (A(c) need not be): solve A(c) directly.
            None => {
                let mut a = base;
                for r in 0..4 {
                    a[r][2] += c_lat.0 * a_h[r];
                    a[r][3] += c_lat.1 * a_v[r];
                }
                solve_n(a, [b])?[0]
            }
        };
        let g = (
            ellipse(u[0], u[2], &bike.tyre_h) - c_lat.0,
            ellipse(u[1], u[3], &bike.tyre_v) - c_lat.1,
        );
        // 1e-10 in the ellipse factor is 1e-10 of the lateral force.
        if g.0.abs().max(g.1.abs()) < 1e-10 {
            break;
        }
        let secant = |c: f64, gc: f64, cp: f64, gp: f64| {
            let d = gc - gp;
            if d.abs() > 1e-14 && (c - cp).abs() > 1e-14 {
                (c - gc * (c - cp) / d).clamp(0.0, 1.0)
            } else {
                (c + gc).clamp(0.0, 1.0)
            }
        };
        let next = match prev {
            Some((cp, gp)) => (
                secant(c_lat.0, g.0, cp.0, gp.0),
                secant(c_lat.1, g.1, cp.1, gp.1),
            ),
            None => (
                (c_lat.0 + g.0).clamp(0.0, 1.0),
                (c_lat.1 + g.1).clamp(0.0, 1.0),
            ),
        };
        prev = Some((c_lat, g));
        c_lat = next;
    }
    let mut q_act = q_known;
    for (k, uk) in u.iter().enumerate() {
        for i in 0..N_Z {
            q_act[i] += uk * column(k, c_lat, i);
        }
    }
    // The steering row: what the tyres leave of it is the rider's torque.
    let steer_torque = lhs[I_DELTA] + q_known[I_DELTA] - q_act[I_DELTA];
    q_act[I_DELTA] += steer_torque;
    let q_aim = std::array::from_fn(|i| lhs[i] + q_known[i] - q_act[i]);
    Some(Solved {
        q_aim,
        q_act,
        fx: (u[0], u[1]),
        fy: (c_lat.0 * gh * u[2], c_lat.1 * gv * u[3]),
        fz: (u[2], u[3]),
        steer_torque,
        passes,
        contacts: (ch.point, cv.point),
    })
}
