//! The tyre loads, longitudinal tyre forces and rider steering torque inside
//! `q_act`, solved per sample so that the AIM forces of Sec. 4.6 follow
//! (the project's fixed reading of the thesis, MODEL.md, "AIM identification":
//! forward loads on the tyres from the internal rows of the equations).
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
//! Newton iteration on the two factors, each pass 2 x 2 solves (Woodbury
//! update of one 4 x 4 elimination; 3.8 passes on average along a race lap
//! from (1, 1), fewer warm-started from the previous sample). The
//! rolling-resistance moment is `-f_rr r_e tanh(omega r_e / v_reg)` per unit
//! load, also linear in `F_z`. The six chassis rows then give `q_aim`.

use generated::racebike::{self, N_Z};
use nalgebra::Vector3;

use runtime::bike::Bike;
use runtime::forces::internal::{self, I_DELTA, Inputs};
use runtime::forces::tyre::{self, Contact, TyreParams, Wheel};
use runtime::integrate::State;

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
    /// The friction-ellipse factors found (rear, front): the share of the
    /// lateral force the longitudinal force leaves.
    pub ellipse: (f64, f64),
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
    let mut scale = 0.0f64;
    for row in &a {
        for v in row {
            scale = scale.max(v.abs());
        }
    }
    // Reciprocal pivots: one division per column instead of one per
    // right-hand side and row (the divisions were a fifth of the cost).
    let mut inv = [0.0; N];
    for k in 0..N {
        let mut p = k;
        for i in k + 1..N {
            if a[i][k].abs() > a[p][k].abs() {
                p = i;
            }
        }
        if !(a[p][k].abs() > 1e-13 * scale) {
            return None;
        }
        if p != k {
            a.swap(k, p);
            for rhs in b.iter_mut() {
                rhs.swap(k, p);
            }
        }
        inv[k] = 1.0 / a[k][k];
        for i in k + 1..N {
            let f = a[i][k] * inv[k];
            for j in k + 1..N {
                a[i][j] -= f * a[k][j];
            }
            for rhs in b.iter_mut() {
                rhs[i] -= f * rhs[k];
            }
        }
    }
    for rhs in b.iter_mut() {
        for i in (0..N).rev() {
            let mut s = rhs[i];
            for j in i + 1..N {
                s -= a[i][j] * rhs[j];
            }
            rhs[i] = s * inv[i];
        }
    }
    Some(b)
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
    solve_from(bike, s, zdot, known, normal, None)
}

/// [`solve`] with the friction-ellipse iteration started at the factors
/// `start` (rear, front), e.g. [`Solved::ellipse`] of the previous sample;
/// from (1, 1) without. The result is the same to round-off.
pub fn solve_from(
    bike: &Bike,
    s: &State,
    zdot: &[f64; N_Z],
    known: &Inputs,
    normal: &Vector3<f64>,
    start: Option<(f64, f64)>,
) -> Option<Solved> {
    let m = &bike.model;
    let (y, z) = (&s.y, &s.z);
    let at = Vector3::zeros();
    let ch = tyre::contact(m, y, z, Wheel::Rear, &bike.tyre_h, &at, normal);
    let cv = tyre::contact(m, y, z, Wheel::Front, &bike.tyre_v, &at, normal);
    // Left-hand side: inertia minus the apparent, gyroscopic and known forces.
    // M zdot - q_app - q_gyro - q_grav by the generated inverse dynamics
    // (M is never formed).
    let (mut inverse, mut qw) = ([0.0; N_Z], [0.0; N_Z]);
    racebike::inverse_dynamics(m, y, z, zdot, &mut inverse, &mut qw);
    let u0 = Inputs {
        steer_torque: 0.0,
        ..*known
    };
    let qi = internal::generalized(&bike.internal, y, z, &u0);
    let q_known: [f64; N_Z] = std::array::from_fn(|i| qw[i] + qi[i]);
    let lhs: [f64; N_Z] = std::array::from_fn(|i| inverse[i] - qi[i]);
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
    let column = |k: usize, c_lat: (f64, f64), i: usize| match k {
        0 => col_fx.0[i],
        1 => col_fx.1[i],
        2 => col_fz.0[i] + c_lat.0 * col_fy.0[i],
        _ => col_fz.1[i] + c_lat.1 * col_fy.1[i],
    };
    // A0 = A(c = 0) and the lateral parts a_H, a_V the ellipse factors
    // scale ([`ellipse_fixed_point`]).
    let mut base = [[0.0; 4]; 4];
    for (r, row) in base.iter_mut().enumerate() {
        for (k, a) in row.iter_mut().enumerate() {
            *a = column(k, (0.0, 0.0), FORCE_ROWS[r]);
        }
    }
    let a_h: [f64; 4] = std::array::from_fn(|r| col_fy.0[FORCE_ROWS[r]]);
    let a_v: [f64; 4] = std::array::from_fn(|r| col_fy.1[FORCE_ROWS[r]]);
    let (u, c_lat, passes) = ellipse_fixed_point(bike, &base, &b, &a_h, &a_v, start)?;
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
        ellipse: c_lat,
        contacts: (ch.point, cv.point),
    })
}

/// (I + C V^T Z)^-1 of the Woodbury update, or None when it is singular.
#[inline]
fn small_inverse(z: &[[f64; 4]; 3], c: (f64, f64)) -> Option<[[f64; 2]; 2]> {
    let m = [
        [1.0 + c.0 * z[1][2], c.0 * z[2][2]],
        [c.1 * z[1][3], 1.0 + c.1 * z[2][3]],
    ];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    if !(det.abs() > 1e-12) {
        return None;
    }
    let inv = 1.0 / det;
    Some([
        [m[1][1] * inv, -m[0][1] * inv],
        [-m[1][0] * inv, m[0][0] * inv],
    ])
}

/// A(c)^-1 x from x0 = A0^-1 x through the Woodbury pieces.
#[inline]
fn through(z: &[[f64; 4]; 3], mi: &[[f64; 2]; 2], c: (f64, f64), x: &[f64; 4]) -> [f64; 4] {
    let r = [c.0 * x[2], c.1 * x[3]];
    let w = [
        mi[0][0] * r[0] + mi[0][1] * r[1],
        mi[1][0] * r[0] + mi[1][1] * r[1],
    ];
    std::array::from_fn(|k| x[k] - z[1][k] * w[0] - z[2][k] * w[1])
}

/// Ellipse factor of a tyre and its derivatives by F_x and F_z.
#[inline]
fn ellipse_with_derivatives(fx: f64, fz: f64, p: &TyreParams) -> (f64, f64, f64) {
    let e = tyre::ellipse_factor(fx, p.fx_max * fz);
    if !(e > 1e-9) {
        return (e, 0.0, 0.0);
    }
    let r = fx / (p.fx_max * fz);
    (e, -r / (e * p.fx_max * fz), r * r / (e * fz))
}

/// The unknowns u = (F_x,H, F_x,V, F_z,H, F_z,V) of A(c) u = b and the
/// friction-ellipse factors c at their fixed point c = ellipse(u(c)), with
/// the number of passes. A(c) = A0 + c_H a_H e_2^T + c_V a_V e_3^T: the
/// factors only scale the lateral parts of the two load columns, a rank-2
/// update of A0 = `base`. One elimination gives z0 = A0^-1 b and
/// Z = A0^-1 [a_H a_V]; then A(c)^-1 x = x0 - Z (I + C V^T Z)^-1 C V^T x0
/// (Woodbury, V^T picks rows 2 and 3), so a pass costs 2 x 2 solves; A(c)
/// itself is solved when A0 or the 2 x 2 is singular (A(c) need not be).
///
/// Newton's method on g(c) = ellipse(u(c)) - c, with du/dc_H = -u_2 A(c)^-1
/// a_H and du/dc_V = -u_3 A(c)^-1 a_V (3.8 passes on average from c = 1,
/// fewer from the previous sample's factors; plain iteration contracts by
/// only ~0.5 per pass when the tyres use much of their grip, and it is the
/// fallback when a Newton step does not reduce |g|).
fn ellipse_fixed_point(
    bike: &Bike,
    base: &[[f64; 4]; 4],
    b: &[f64; 4],
    a_h: &[f64; 4],
    a_v: &[f64; 4],
    start: Option<(f64, f64)>,
) -> Option<([f64; 4], (f64, f64), usize)> {
    let (b, a_h, a_v) = (*b, *a_h, *a_v);
    let woodbury = solve_n(*base, [b, a_h, a_v]);
    let direct = |c: (f64, f64)| {
        let mut a = *base;
        for r in 0..4 {
            a[r][2] += c.0 * a_h[r];
            a[r][3] += c.1 * a_v[r];
        }
        a
    };
    let (mut c_lat, mut u, mut passes) = (start.unwrap_or((1.0, 1.0)), [0.0; 4], 0);
    let mut last = f64::INFINITY;
    let mut plain: Option<(f64, f64)> = None;
    for pass in 1..=50 {
        passes = pass;
        let fast = woodbury
            .as_ref()
            .and_then(|z| small_inverse(z, c_lat).map(|mi| (z, mi)));
        let mut derivatives: Option<([f64; 4], [f64; 4])> = None;
        u = match &fast {
            Some((z, mi)) => through(z, mi, c_lat, &z[0]),
            None => match solve_n(direct(c_lat), [b, a_h, a_v]) {
                Some([x, y_h, y_v]) => {
                    derivatives = Some((y_h, y_v));
                    x
                }
                None => return None,
            },
        };
        let (eh, dh_x, dh_z) = ellipse_with_derivatives(u[0], u[2], &bike.tyre_h);
        let (ev, dv_x, dv_z) = ellipse_with_derivatives(u[1], u[3], &bike.tyre_v);
        let g = (eh - c_lat.0, ev - c_lat.1);
        let size = g.0.abs().max(g.1.abs());
        // 1e-13 in the ellipse factor is 1e-13 of the lateral force (Newton
        // converges quadratically: the last pass costs little).
        if size < 1e-13 {
            break;
        }
        if size >= last {
            // The Newton step did not help: go back and iterate plainly.
            if let Some(c) = plain.take() {
                c_lat = c;
                last = f64::INFINITY;
                continue;
            }
        }
        last = size;
        plain = Some((
            (c_lat.0 + g.0).clamp(0.0, 1.0),
            (c_lat.1 + g.1).clamp(0.0, 1.0),
        ));
        let (y_h, y_v) = match &fast {
            Some((z, mi)) => (through(z, mi, c_lat, &z[1]), through(z, mi, c_lat, &z[2])),
            // The direct solve formed them (zero, a plain step, cannot occur).
            None => derivatives.unwrap_or(([0.0; 4], [0.0; 4])),
        };
        // dg/dc = (de/du)(du/dc) - I.
        let de_h = |y: &[f64; 4]| dh_x * y[0] + dh_z * y[2];
        let de_v = |y: &[f64; 4]| dv_x * y[1] + dv_z * y[3];
        let j = [
            [-u[2] * de_h(&y_h) - 1.0, -u[3] * de_h(&y_v)],
            [-u[2] * de_v(&y_h), -u[3] * de_v(&y_v) - 1.0],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        c_lat = if det.abs() > 1e-12 {
            (
                (c_lat.0 - (g.0 * j[1][1] - j[0][1] * g.1) / det).clamp(0.0, 1.0),
                (c_lat.1 - (j[0][0] * g.1 - j[1][0] * g.0) / det).clamp(0.0, 1.0),
            )
        } else {
            plain.take().unwrap_or(c_lat)
        };
    }
    Some((u, c_lat, passes))
}
