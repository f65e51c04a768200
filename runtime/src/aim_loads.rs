//! The tyre loads, longitudinal tyre forces and rider steering torque inside
//! `q_act`, solved per sample so that the AIM forces of Sec. 4.6 follow
//! (the reading of `../shared/MODEL.md`, "AIM identification").
//!
//! The AIM load acts on the chassis only, so the five rows of the internal
//! coordinates (theta_S, delta, s_G, omega_V, omega_H) of
//! `M zdot - q_app - q_gyro = q_known + B u + q_aim` have no AIM part: they
//! are five linear equations in the five unknowns
//! `u = (F_x,H, F_x,V, F_z,H, F_z,V, tau_steer)`, given the state, its
//! acceleration, the measured suspension strokes (in the state), drive
//! torque and brake torques. The lateral tyre forces come from the lean and
//! slip angles of the contact kinematics as the tyre model of the simulator
//! forms them (camber + slip angle, Eq. 3.52, saturated; friction ellipse
//! Eqs. 3.53-3.54): per unit load `F_y / F_z = c_lat g(lean, alpha)`, and the
//! ellipse factor `c_lat` depends on `F_x / F_z`, so the linear solve is
//! repeated until `c_lat` settles (a contraction: a handful of passes). The
//! rolling-resistance moment is `-f_rr r_e tanh(omega r_e / v_reg)` per unit
//! load, also linear in `F_z`. The six chassis rows then give `q_aim`.

use generated::racebike::{self, N_Z};
use nalgebra::Vector3;

use crate::bike::Bike;
use crate::forces::internal::{self, I_DELTA, Inputs};
use crate::forces::tyre::{self, Contact, TyreForces, TyreParams, Wheel};
use crate::integrate::State;

/// Rows of the internal coordinates (theta_S, delta, s_G, omega_V, omega_H).
const INTERNAL: [usize; 5] = [6, 7, 8, 9, 10];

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

/// Lateral force per unit load before the friction ellipse: camber thrust
/// and slip-angle force saturated at `fy_max` (as `tyre::forces` forms it).
fn lateral_per_load(p: &TyreParams, c: &Contact) -> f64 {
    let (_, sy) = tyre::slips(c.v_x, c.v_slip.1, c.omega, c.r_e, p.v_reg);
    p.fy_max * (-(p.k_y * c.lean + p.c_alpha * sy.atan()) / p.fy_max).tanh()
}

/// Rolling-resistance moment per unit load, N m / N.
fn rolling_per_load(p: &TyreParams, c: &Contact) -> f64 {
    -p.f_rr * c.r_e * (c.omega * c.r_e / p.v_reg).tanh()
}

/// `A x = b` for 5 x 5 by Gaussian elimination with partial pivoting,
/// written out for the fixed size (nalgebra's generic LU was 40 % of the
/// per-sample cost); `None` when A is singular.
fn solve5(mut a: [[f64; 5]; 5], mut b: [f64; 5]) -> Option<[f64; 5]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..5 {
        let p = (k..5).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if !(a[p][k].abs() > 1e-13 * scale) {
            return None;
        }
        a.swap(k, p);
        b.swap(k, p);
        let inv = 1.0 / a[k][k];
        for i in k + 1..5 {
            let f = a[i][k] * inv;
            for j in k..5 {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = [0.0; 5];
    for i in (0..5).rev() {
        let s: f64 = (i + 1..5).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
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
    let lhs: [f64; N_Z] = std::array::from_fn(|i| {
        (0..N_Z).map(|j| mm[i][j] * zdot[j]).sum::<f64>() - qa[i] - qg[i] - q_known[i]
    });
    let unit = |c: &Contact, fx: f64, fy: f64, fz: f64, my: f64| {
        tyre::generalized(
            c,
            &TyreForces {
                fx,
                fy,
                fz,
                my,
                slip_x: 0.0,
                slip_angle: 0.0,
            },
        )
    };
    let (gh, gv) = (
        lateral_per_load(&bike.tyre_h, &ch),
        lateral_per_load(&bike.tyre_v, &cv),
    );
    let (rh, rv) = (
        rolling_per_load(&bike.tyre_h, &ch),
        rolling_per_load(&bike.tyre_v, &cv),
    );
    // Columns of the unknowns; the normal-load columns are the load's own
    // column plus c_lat g times the unit lateral column, so each pass of the
    // ellipse iteration only re-mixes precomputed columns.
    let col_fx = (unit(&ch, 1.0, 0.0, 0.0, 0.0), unit(&cv, 1.0, 0.0, 0.0, 0.0));
    let col_fz = (unit(&ch, 0.0, 0.0, 1.0, rh), unit(&cv, 0.0, 0.0, 1.0, rv));
    let col_fy = (unit(&ch, 0.0, gh, 0.0, 0.0), unit(&cv, 0.0, gv, 0.0, 0.0));
    let mut steer = [0.0; N_Z];
    steer[I_DELTA] = 1.0;
    let b: [f64; 5] = std::array::from_fn(|r| lhs[INTERNAL[r]]);
    let (mut c_lat, mut u, mut passes) = ((1.0, 1.0), [0.0; 5], 0);
    let column = |k: usize, c_lat: (f64, f64), i: usize| match k {
        0 => col_fx.0[i],
        1 => col_fx.1[i],
        2 => col_fz.0[i] + c_lat.0 * col_fy.0[i],
        3 => col_fz.1[i] + c_lat.1 * col_fy.1[i],
        _ => steer[i],
    };
    let ellipse = |fx: f64, fz: f64, p: &TyreParams| {
        let fx0 = p.fx_max * fz;
        if fx0 > 0.0 {
            (1.0 - (fx / fx0).powi(2)).max(0.0).sqrt()
        } else {
            0.0
        }
    };
    // Fixed point c = ellipse(u(c)), by the secant method on g(c) = ellipse(u(c)) - c
    // for each wheel (plain iteration contracts by only ~0.5 per pass when
    // the tyres use much of their grip).
    let mut prev: Option<((f64, f64), (f64, f64))> = None;
    // The internal rows of the columns at c_lat = 0 and the lateral parts,
    // so that a pass only adds two scaled columns.
    let base: [[f64; 5]; 5] =
        std::array::from_fn(|r| std::array::from_fn(|k| column(k, (0.0, 0.0), INTERNAL[r])));
    let lat: [(f64, f64); 5] =
        std::array::from_fn(|r| (col_fy.0[INTERNAL[r]], col_fy.1[INTERNAL[r]]));
    for pass in 1..=50 {
        passes = pass;
        let mut a = base;
        for r in 0..5 {
            a[r][2] += c_lat.0 * lat[r].0;
            a[r][3] += c_lat.1 * lat[r].1;
        }
        u = solve5(a, b)?;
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
    let cols: [[f64; N_Z]; 5] =
        std::array::from_fn(|k| std::array::from_fn(|i| column(k, c_lat, i)));
    let mut q_act = q_known;
    for (k, col) in cols.iter().enumerate() {
        for i in 0..N_Z {
            q_act[i] += u[k] * col[i];
        }
    }
    let q_aim = std::array::from_fn(|i| lhs[i] + q_known[i] - q_act[i]);
    Some(Solved {
        q_aim,
        q_act,
        fx: (u[0], u[1]),
        fy: (c_lat.0 * gh * u[2], c_lat.1 * gv * u[3]),
        fz: (u[2], u[3]),
        steer_torque: u[4],
        passes,
        contacts: (ch.point, cv.point),
    })
}
