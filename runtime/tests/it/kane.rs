//! Kane's minimal-speed form of the Whipple bicycle (generated
//! `kane_speeds`, `kane_dynamics`; `runtime::kane`) against the independent
//! KKT path of `runtime::constrained` (the full M, q, B, b and a Schur
//! solve): the same velocities and accelerations at states of riding, and
//! the same motion integrated, with the energy kept.

use generated::whipple::{self as w, KANE_INDEPENDENT, Model, N_Y, N_Z};
use proptest::prelude::*;
use runtime::constrained::whipple::{N_C, N_H};
use runtime::constrained::{ConstrainedModel, State};
use runtime::kane::whipple::N_U;
use runtime::kane::{KaneModel, KaneState, POSITION_TOLERANCE};

use crate::common::close;
use crate::constrained::{energy, rolling_start};

/// Hamilton product of unit quaternions (scalar first).
fn mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// A state of riding: any heading, roll within 50 deg, pitch within 10
/// deg, steer within 1 rad, any wheel angles and independent speeds; the
/// extra forces as a rider's and a push's.
fn riding() -> impl Strategy<Value = ([f64; N_Y], [f64; N_U], [f64; N_Z])> {
    (
        (-3.1..3.1f64, -0.87..0.87f64, -0.17..0.17f64),
        prop::array::uniform3(-1.0..1.0f64),
        prop::array::uniform3(-8.0..8.0f64),
        prop::array::uniform9(-20.0..20.0f64),
    )
        .prop_map(|((yaw, roll, pitch), joints, u, q_ext)| {
            let half = |a: f64, k: usize| {
                let mut q = [(a / 2.0).cos(), 0.0, 0.0, 0.0];
                q[k] = (a / 2.0).sin();
                q
            };
            let q = mul(mul(half(yaw, 3), half(roll, 1)), half(pitch, 2));
            let mut y = [0.0; N_Y];
            (y[0], y[1], y[2]) = (3.0, -1.2, 0.3);
            y[3..7].copy_from_slice(&q);
            y[7..10].copy_from_slice(&joints);
            (y, u, q_ext)
        })
}

#[test]
fn the_generator_chooses_the_benchmarks_independent_speeds() {
    // Complete pivoting on B at the static pose picks the classical choice:
    // roll rate, rear wheel rate, steer rate.
    let names: Vec<&str> = KANE_INDEPENDENT.iter().map(|&i| w::Z_NAMES[i]).collect();
    assert_eq!(names, ["omega_x", "thetadot_R", "deltadot"]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn kane_is_the_kkt_solution_in_minimal_speeds((y, u, q_ext) in riding()) {
        let m = Model::default();
        let mut z = [0.0; N_Z];
        w::kane_speeds(&m, &y, &u, &mut z);
        // The independent speeds are u; all velocity constraints hold.
        for (k, &i) in KANE_INDEPENDENT.iter().enumerate() {
            prop_assert_eq!(z[i], u[k]);
        }
        let mut b = [[0.0; N_Z]; N_C];
        w::constraint_jacobian(&m, &y, &mut b);
        let scale = z.iter().fold(1.0f64, |s, v| s.max(v.abs()));
        for row in &b {
            let bz: f64 = row.iter().zip(&z).map(|(a, b)| a * b).sum();
            prop_assert!(bz.abs() < 1e-11 * scale, "B z = {bz:e}, z {z:?}");
        }
        // The accelerations of the KKT system at the same velocities.
        let (yd_kkt, zd_kkt, _) = m.derivatives(&State { y, z }, &q_ext).unwrap();
        let (mut yd, mut ud) = ([0.0; N_Y], [0.0; N_U]);
        m.kane_dynamics(&y, &u, &q_ext, &mut yd, &mut ud);
        close(&yd, &yd_kkt, 1e-13, "ydot");
        let zd_i: Vec<f64> = KANE_INDEPENDENT.iter().map(|&i| zd_kkt[i]).collect();
        close(&ud, &zd_i, 1e-9, "udot");
    }
}

#[test]
fn minimal_and_projected_integration_ride_the_same_weave() {
    // 5 m/s with a push in roll (inside the benchmark's stable range): both
    // integrators at 1 ms for 3 s, from the same state.
    let m = Model::default();
    let s0 = rolling_start(&m, 5.0, 0.5);
    let e0 = energy(&m, &s0);
    let (mut full, mut min) = (s0, m.minimal(&s0));
    let h = 1e-3;
    let (mut worst_e, mut worst_phi, mut worst_d) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..3000 {
        m.step(&mut full, h, &[0.0; N_Z]).unwrap();
        m.kane_step(&mut min, h, &[0.0; N_Z]).unwrap();
        let back = m.full(&min);
        let d = back
            .y
            .iter()
            .zip(&full.y)
            .chain(back.z.iter().zip(&full.z))
            .fold(0.0f64, |w, (a, b)| w.max((a - b).abs()));
        worst_d = worst_d.max(d);
        let mut phi = [0.0; N_H];
        w::constraint_residual(&m, &min.y, &mut phi);
        worst_phi = phi.iter().fold(worst_phi, |w, p| w.max(p.abs()));
        if k % 100 == 99 {
            worst_e = worst_e.max((energy(&m, &back) - e0).abs() / e0);
        }
    }
    // Measured: 5.7e-12 apart, energy to 1.3e-13, residuals 2.7e-14 (the
    // position correction never needed).
    assert!(worst_d < 1e-9, "states apart by {worst_d:e}");
    assert!(worst_e < 1e-11, "energy drift {worst_e:e}");
    assert!(
        worst_phi <= POSITION_TOLERANCE,
        "holonomic residual {worst_phi:e}"
    );
    // The weave is decaying: the roll rate well below the push's 0.5 rad/s.
    let roll_rate = m.full(&min).z[3].abs();
    assert!(roll_rate < 0.2, "roll rate {roll_rate} after 3 s");
}

#[test]
fn a_steer_torque_moves_both_paths_alike() {
    // A 2 N m steer torque for 0.5 s from 5 m/s upright, the extra force
    // entering Kane's equations through N^T q_ext.
    let m = Model::default();
    let s0 = rolling_start(&m, 5.0, 0.0);
    let (mut full, mut min): (State<N_Y, N_Z>, KaneState<N_Y, N_U>) = (s0, m.minimal(&s0));
    let mut q = [0.0; N_Z];
    q[7] = 2.0;
    for _ in 0..500 {
        m.step(&mut full, 1e-3, &q).unwrap();
        m.kane_step(&mut min, 1e-3, &q).unwrap();
    }
    let back = m.full(&min);
    close(&back.z, &full.z, 1e-8, "z after the torque");
    // The torque did something: the bicycle rolls and steers.
    assert!(
        back.z[3].abs() > 0.05 && back.z[7].abs() > 0.05,
        "{:?}",
        back.z
    );
    // The constraint forces of the minimal state are the full path's.
    let lambda = m.constraint_forces(&min, &q).unwrap();
    let (_, _, lambda_full) = m.derivatives(&full, &q).unwrap();
    close(&lambda, &lambda_full, 1e-7, "constraint forces");
}
