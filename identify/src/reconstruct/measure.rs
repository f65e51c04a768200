//! What each sensor the reconstruction uses should read for a nominal
//! state, and how that reading moves with the error state (one row of
//! `H` each): the GPS position, the lean channel and both wheel speeds.
//!
//! A wheel speed is modelled as its axle's velocity along the wheel's
//! rolling direction (the spin axis crossed with the road normal) times
//! the wheel's speed scale, the state that takes up the effective rolling
//! radius and the tyre's mean slip. The axle's velocity follows from the
//! IMU point's with the generated kinematics at the measured swingarm,
//! steering and fork, their rates and the chassis rates: the lever arms
//! are the spec's, not copied here.

use generated::racebike::{self, Model, N_Y, N_Z};
use nalgebra::{Matrix3, SVector, UnitQuaternion, Vector3};

use super::ins::{BL, N, Nominal, SF, SR, TH, V};

/// One scalar measurement's row of `H` and what it should read.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// Predicted reading.
    pub predicted: f64,
    /// Its derivative with respect to the error state.
    pub h: SVector<f64, N>,
}

/// The pose of a sample other than the attitude: joints and their rates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Joints {
    /// Swingarm angle, steering angle, fork stroke (rad, rad, m).
    pub q: [f64; 3],
    /// Their rates.
    pub rate: [f64; 3],
}

/// The model state for `x`'s attitude and `joints` with C1 at rest and
/// the chassis turning at `w` (chassis axes): linear in the velocities,
/// so a point's velocity from it is its velocity relative to C1.
fn relative_state(
    x_q: &UnitQuaternion<f64>,
    joints: &Joints,
    w: &Vector3<f64>,
) -> ([f64; N_Y], [f64; N_Z]) {
    let mut y = [0.0; N_Y];
    runtime::integrate::set_attitude(&mut y, x_q);
    y[7..10].copy_from_slice(&joints.q);
    let mut z = [0.0; N_Z];
    z[3..6].copy_from_slice(w.as_slice());
    z[6..9].copy_from_slice(&joints.rate);
    (y, z)
}

/// Velocities of the IMU point and both axles relative to C1, inertial,
/// and the two wheels' rolling directions.
pub struct Levers {
    /// IMU point.
    pub imu: Vector3<f64>,
    /// Front and rear axle (V1, H1).
    pub axle: [Vector3<f64>; 2],
    /// Front and rear rolling direction.
    pub roll: [Vector3<f64>; 2],
}

/// The lever velocities and rolling directions at attitude `q`.
pub fn levers(m: &Model, q: &UnitQuaternion<f64>, joints: &Joints, w: &Vector3<f64>) -> Levers {
    let (y, z) = relative_state(q, joints, w);
    let v = |f: fn(&Model, &[f64; N_Y], &[f64; N_Z], &mut [f64; 3])| {
        let mut out = [0.0; 3];
        f(m, &y, &z, &mut out);
        Vector3::from(out)
    };
    let axis = |f: fn(&Model, &[f64; N_Y], &mut [[f64; 3]; 3])| {
        let mut a = [[0.0; 3]; 3];
        f(m, &y, &mut a);
        Matrix3::from_fn(|i, j| a[i][j])
    };
    let forward = q * Vector3::x();
    let rolling = |a: Matrix3<f64>| {
        let e = a.column(1).cross(&Vector3::z());
        let e = e / e.norm().max(1e-12);
        if e.dot(&forward) < 0.0 { -e } else { e }
    };
    Levers {
        imu: v(racebike::f_vIMUI),
        axle: [v(racebike::f_vV1I), v(racebike::f_vH1I)],
        roll: [
            rolling(axis(racebike::f_AIV)),
            rolling(axis(racebike::f_AIH)),
        ],
    }
}

/// GPS position (the antenna at the IMU point), axis `k`.
pub fn gps(x: &Nominal, k: usize) -> Row {
    let mut h = SVector::zeros();
    h[k] = 1.0;
    Row {
        predicted: x.p[k],
        h,
    }
}

/// Lean to the road normal plus the lean channel's zero, rad.
pub fn lean(x: &Nominal) -> Row {
    let at = |q: &UnitQuaternion<f64>| {
        let a: Matrix3<f64> = *q.to_rotation_matrix().matrix();
        runtime::bike::lean_angle(&a, &Vector3::z())
    };
    let base = at(&x.q);
    let mut h = SVector::zeros();
    let e = 1e-6;
    for k in 0..3 {
        let mut d = Vector3::zeros();
        d[k] = e;
        h[TH + k] = (at(&(UnitQuaternion::from_scaled_axis(d) * x.q)) - base) / e;
    }
    h[BL] = 1.0;
    Row {
        predicted: base + x.b_lean,
        h,
    }
}

/// Wheel `w`'s speed (0 front, 1 rear), m/s: the scale times the axle's
/// velocity along its rolling direction.
pub fn wheel(m: &Model, x: &Nominal, wheel: usize, joints: &Joints, w_c: &Vector3<f64>) -> Row {
    let along = |q: &UnitQuaternion<f64>| {
        let l = levers(m, q, joints, w_c);
        let v_axle = x.v - l.imu + l.axle[wheel];
        (v_axle.dot(&l.roll[wheel]), l.roll[wheel])
    };
    let (base, roll) = along(&x.q);
    let s = x.scale[wheel];
    let mut h = SVector::zeros();
    for k in 0..3 {
        h[V + k] = s * roll[k];
    }
    // The attitude turns the levers and the rolling direction (the yaw
    // above all: the rolling direction against the velocity).
    let e = 1e-6;
    for k in 0..3 {
        let mut d = Vector3::zeros();
        d[k] = e;
        let (moved, _) = along(&(UnitQuaternion::from_scaled_axis(d) * x.q));
        h[TH + k] = s * (moved - base) / e;
    }
    h[if wheel == 0 { SF } else { SR }] = base;
    Row {
        predicted: s * base,
        h,
    }
}
