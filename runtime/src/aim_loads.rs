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
use nalgebra::{Matrix5, Vector3, Vector5};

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
    let col_fx = (unit(&ch, 1.0, 0.0, 0.0, 0.0), unit(&cv, 1.0, 0.0, 0.0, 0.0));
    let mut steer = [0.0; N_Z];
    steer[I_DELTA] = 1.0;
    let b = Vector5::from_iterator(INTERNAL.iter().map(|&i| lhs[i]));
    let (mut c_lat, mut u, mut passes) = ((1.0, 1.0), Vector5::zeros(), 0);
    let mut cols: [[f64; N_Z]; 5] = [[0.0; N_Z]; 5];
    for pass in 1..=50 {
        passes = pass;
        cols = [
            col_fx.0,
            col_fx.1,
            unit(&ch, 0.0, c_lat.0 * gh, 1.0, rh),
            unit(&cv, 0.0, c_lat.1 * gv, 1.0, rv),
            steer,
        ];
        let a = Matrix5::from_fn(|r, k| cols[k][INTERNAL[r]]);
        u = a.lu().solve(&b)?;
        let ellipse = |fx: f64, fz: f64, p: &TyreParams| {
            let fx0 = p.fx_max * fz;
            if fx0 > 0.0 {
                (1.0 - (fx / fx0).powi(2)).max(0.0).sqrt()
            } else {
                0.0
            }
        };
        let next = (
            ellipse(u[0], u[2], &bike.tyre_h),
            ellipse(u[1], u[3], &bike.tyre_v),
        );
        let change = (next.0 - c_lat.0).abs().max((next.1 - c_lat.1).abs());
        c_lat = next;
        if change < 1e-12 {
            break;
        }
    }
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
    })
}
