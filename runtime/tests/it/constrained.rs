//! The Whipple bicycle's generated constraint functions and the constrained
//! integrator (`runtime::constrained`): the contact heights against the
//! reference's wheel frames, the velocity rows and their velocity term
//! against finite differences, and a rolling bicycle that keeps its
//! energy (rolling without slip does no work) and its constraints.

use generated::whipple::{self as w, Model, N_Y, N_Z};
use proptest::prelude::*;
use runtime::constrained::whipple::{N_C, N_H};
use runtime::constrained::{ConstrainedModel, State};

use crate::common::close;

fn spec() -> model_spec::Spec {
    model_spec::parse(generated::WHIPPLE_SPEC, "tests/models/whipple.toml").unwrap()
}

/// A state of the bicycle: any attitude, steer and wheel angles, rates.
fn state() -> impl Strategy<Value = ([f64; N_Y], [f64; N_Z])> {
    (
        prop::array::uniform4(-1.0..1.0f64),
        prop::array::uniform3(-1.5..1.5f64),
        prop::array::uniform9(-3.0..3.0f64),
    )
        .prop_filter("quaternion away from zero", |(q, ..)| {
            q.iter().map(|e| e * e).sum::<f64>() > 0.05
        })
        .prop_map(|(q, j, z)| {
            let n = q.iter().map(|e| e * e).sum::<f64>().sqrt();
            let mut y = [0.0; N_Y];
            y[0] = 1.5;
            y[1] = -0.4;
            y[2] = 0.3;
            for k in 0..4 {
                y[3 + k] = q[k] / n;
            }
            y[7..10].copy_from_slice(&j);
            (y, z)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn constrained_dynamics_is_the_separate_functions_in_one_pass((y, z) in state()) {
        let m = Model::default();
        let (mut mm, mut qa, mut qg, mut qw) = ([[0.0; N_Z]; N_Z], [0.0; N_Z], [0.0; N_Z], [0.0; N_Z]);
        let (mut b, mut bias) = ([[0.0; N_Z]; N_C], [0.0; N_C]);
        w::constrained_dynamics(&m, &y, &z, &mut mm, &mut qa, &mut qg, &mut qw, &mut b, &mut bias);
        let (mut mm2, mut qa2, mut qg2, mut qw2) = ([[0.0; N_Z]; N_Z], [0.0; N_Z], [0.0; N_Z], [0.0; N_Z]);
        let (mut b2, mut bias2) = ([[0.0; N_Z]; N_C], [0.0; N_C]);
        w::dynamics(&m, &y, &z, &mut mm2, &mut qa2, &mut qg2, &mut qw2);
        w::constraint_jacobian(&m, &y, &mut b2);
        w::constraint_bias(&m, &y, &z, &mut bias2);
        close(mm.as_flattened(), mm2.as_flattened(), 1e-14, "M");
        close(&qa, &qa2, 1e-14, "q_app");
        close(&qg, &qg2, 1e-14, "q_gyro");
        close(&qw, &qw2, 1e-14, "q_grav");
        close(b.as_flattened(), b2.as_flattened(), 1e-14, "B");
        close(&bias, &bias2, 1e-13, "b");
    }

    #[test]
    fn contact_heights_are_those_of_the_reference_wheels((y, _z) in state()) {
        // A knife-edge wheel of radius r with centre c and axle a touches
        // z = 0 with its lowest point, at height c_z - r sqrt(1 - a_z^2).
        let spec = spec();
        let frames = reference::frames(&spec, &y);
        let m = Model::default();
        let mut phi = [0.0; N_H];
        w::constraint_residual(&m, &y, &mut phi);
        for (k, (body, r)) in [("R", 0.3), ("F", 0.35)].iter().enumerate() {
            let f = frames[spec.body_index(body).unwrap()];
            let axle = f.a * nalgebra::Vector3::y();
            let lowest = f.r[2] - r * (1.0 - axle[2] * axle[2]).sqrt();
            close(&[phi[k]], &[lowest], 1e-14, body);
        }
    }

    #[test]
    fn velocity_rows_and_their_velocity_term_are_the_time_derivatives((y, z) in state()) {
        let m = Model::default();
        let mut yd = [0.0; N_Y];
        w::ydot(&m, &y, &z, &mut yd);
        let along = |e: f64| {
            let mut out = y;
            for i in 0..N_Y {
                out[i] += e * yd[i];
            }
            out
        };
        let h = 1e-6;
        // Holonomic rows: B_h z = dphi/dt.
        let (mut pp, mut pm) = ([0.0; N_H], [0.0; N_H]);
        w::constraint_residual(&m, &along(h), &mut pp);
        w::constraint_residual(&m, &along(-h), &mut pm);
        let mut b = [[0.0; N_Z]; N_C];
        w::constraint_jacobian(&m, &y, &mut b);
        for k in 0..N_H {
            let bz: f64 = (0..N_Z).map(|j| b[k][j] * z[j]).sum();
            close(&[bz], &[(pp[k] - pm[k]) / (2.0 * h)], 1e-7, "dphi/dt");
        }
        // The velocity term: b = d/dt (B z) at fixed z.
        let (mut bp, mut bm) = ([[0.0; N_Z]; N_C], [[0.0; N_Z]; N_C]);
        w::constraint_jacobian(&m, &along(h), &mut bp);
        w::constraint_jacobian(&m, &along(-h), &mut bm);
        let mut bias = [0.0; N_C];
        w::constraint_bias(&m, &y, &z, &mut bias);
        for k in 0..N_C {
            let d: f64 = (0..N_Z).map(|j| (bp[k][j] - bm[k][j]) * z[j]).sum::<f64>() / (2.0 * h);
            close(&[bias[k]], &[d], 1e-6, "b");
        }
    }
}

/// Kinetic plus potential energy.
pub fn energy(m: &Model, s: &State<N_Y, N_Z>) -> f64 {
    let mut t = [0.0; 1];
    w::kinetic_energy(m, &s.y, &s.z, &mut t);
    let masses = m.body_masses();
    let g = m.params().g;
    let v: f64 = w::COG_POSITIONS
        .iter()
        .zip(masses)
        .map(|(f, mass)| {
            let mut r = [0.0; 3];
            f(m, &s.y, &mut r);
            mass * g * r[2]
        })
        .sum();
    t[0] + v
}

/// Upright and straight ahead at `v`, the rear wheel centre at rR, with a
/// roll rate `roll_rate`, projected onto the constraints.
pub fn rolling_start(m: &Model, v: f64, roll_rate: f64) -> State<N_Y, N_Z> {
    let mut y = [0.0; N_Y];
    y[2] = 0.3;
    y[3] = 1.0;
    let mut z = [0.0; N_Z];
    z[0] = v;
    z[3] = roll_rate;
    z[6] = v / 0.3;
    z[8] = v / 0.35;
    let mut s = State { y, z };
    m.project(&mut s).unwrap();
    s
}

#[test]
fn a_rolling_bicycle_keeps_its_energy_and_its_constraints() {
    // 5 m/s is inside the benchmark's stable range (4.29-6.02 m/s): a push
    // in roll dies out in a weave; the wheels roll without slip, which does
    // no work, and nothing else acts but gravity.
    let m = Model::default();
    let mut s = rolling_start(&m, 5.0, 0.5);
    let e0 = energy(&m, &s);
    let h = 1e-3;
    let mut worst = 0.0f64;
    let mut lambda = [0.0; N_C];
    for k in 0..4000 {
        lambda = m.step(&mut s, h, &[0.0; N_Z]).unwrap();
        if k % 100 == 99 {
            worst = worst.max((energy(&m, &s) - e0).abs() / e0);
        }
    }
    // Measured: 5e-14.
    assert!(worst < 1e-11, "energy drift {worst:e}");
    let mut phi = [0.0; N_H];
    w::constraint_residual(&m, &s.y, &mut phi);
    let mut b = [[0.0; N_Z]; N_C];
    w::constraint_jacobian(&m, &s.y, &mut b);
    let bz: Vec<f64> = b
        .iter()
        .map(|r| r.iter().zip(&s.z).map(|(a, b)| a * b).sum())
        .collect();
    assert!(
        phi.iter().chain(&bz).all(|e| e.abs() < 1e-12),
        "{phi:?} {bz:?}"
    );
    // The weave has died out: upright again, still rolling at ~5 m/s.
    let roll = s.z[3].abs();
    assert!(roll < 0.05, "roll rate {roll} after 4 s");
    // The ground carries the weight: the vertical contact forces sum to it.
    let weight = m.body_masses().iter().sum::<f64>() * m.params().g;
    let rows = w::CONSTRAINT_ROWS;
    let vertical: f64 = rows
        .iter()
        .zip(lambda)
        .filter(|(r, _)| r.ends_with(".z"))
        .map(|(_, l)| l)
        .sum();
    // Measured: 922.107 N against 922.140 N (the weave's last vertical motion).
    assert!(
        (vertical - weight).abs() < 0.001 * weight,
        "{vertical} vs {weight}"
    );
}
