//! What each sensor the filter uses should read for a nominal state, and
//! how that reading moves with the error state (one row of `H` each): the
//! GPS position and the lean channel; and the lever velocities of the IMU
//! point and both axles with the wheels' rolling directions, from which
//! the wheels' speed scales are estimated after the smoother.
//!
//! The axles' velocities follow from the IMU point's with the generated
//! kinematics at the measured swingarm, steering and fork, their rates and
//! the chassis rates: the lever arms are the spec's, not copied here.

use generated::racebike::{self, Model, N_Y, N_Z};
use nalgebra::{Matrix3, SVector, UnitQuaternion, Vector3};

use super::ins::{BL, N, Nominal, P, TH};

/// One scalar measurement's row of `H` and what it should read.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// Predicted reading.
    pub predicted: f64,
    /// Its derivative with respect to the error state.
    pub h: SVector<f64, N>,
    /// The error states `h` can be non-zero at (the filter's products run
    /// over these alone).
    pub support: &'static [usize],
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
        support: [&[P], &[P + 1], &[P + 2]][k],
    }
}

/// Lean to the road normal plus the lean channel's zero, rad: the lean
/// of [`runtime::bike::lean_angle`] on a level road, `atan2(h_y c_x - h_x
/// c_y, c_z)` with `h` the chassis x axis's horizontal direction and `c`
/// its z axis, and its derivative by the attitude error (each axis turned
/// by `dtheta x`), written out: the filter takes it twice per sample.
pub fn lean(x: &Nominal) -> Row {
    let a: Matrix3<f64> = *x.q.to_rotation_matrix().matrix();
    let base = runtime::bike::lean_angle(&a, &Vector3::z());
    let (ex, c) = (a.column(0).into_owned(), a.column(2).into_owned());
    let r = ex.x.hypot(ex.y).max(1e-12);
    let (hx, hy) = (ex.x / r, ex.y / r);
    let (num, den) = (hy * c.x - hx * c.y, c.z);
    let norm = num * num + den * den;
    let mut h = SVector::zeros();
    for k in 0..3 {
        let mut d = Vector3::zeros();
        d[k] = 1.0;
        let (dc, de) = (d.cross(&c), d.cross(&ex));
        // The horizontal direction turns with the x axis's horizontal
        // part, less its component along itself.
        let along = hx * de.x + hy * de.y;
        let (dhx, dhy) = ((de.x - hx * along) / r, (de.y - hy * along) / r);
        let d_num = dhy * c.x + hy * dc.x - dhx * c.y - hx * dc.y;
        h[TH + k] = (den * d_num - num * dc.z) / norm;
    }
    h[BL] = 1.0;
    Row {
        predicted: base + x.b_lean,
        h,
        support: &[TH, TH + 1, TH + 2, BL],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The written-out lean row against central differences of
    /// `lean_angle` under small rotations, at attitudes from upright to
    /// 60 deg of lean with pitch and any heading.
    #[test]
    fn the_lean_row_is_the_derivative_of_the_lean() {
        let at = |q: &UnitQuaternion<f64>| {
            let a: Matrix3<f64> = *q.to_rotation_matrix().matrix();
            runtime::bike::lean_angle(&a, &Vector3::z())
        };
        for (roll, pitch, yaw) in [
            (0.0, 0.0, 0.0),
            (0.3, -0.05, 1.2),
            (-1.05, 0.08, -2.7),
            (0.9, 0.2, 3.0),
        ] {
            let x = Nominal {
                p: Vector3::zeros(),
                v: Vector3::zeros(),
                q: UnitQuaternion::from_euler_angles(roll, pitch, yaw),
                b_a: Vector3::zeros(),
                b_g: Vector3::zeros(),
                b_lean: 0.01,
            };
            let row = lean(&x);
            assert!((row.predicted - at(&x.q) - 0.01).abs() < 1e-15);
            for k in 0..3 {
                let e = 1e-6;
                let mut d = Vector3::zeros();
                d[k] = e;
                let turned = |s: f64| at(&(UnitQuaternion::from_scaled_axis(d * s) * x.q));
                let fd = (turned(1.0) - turned(-1.0)) / (2.0 * e);
                assert!(
                    (row.h[TH + k] - fd).abs() < 1e-8,
                    "lean {roll}: d/dtheta_{k} {} vs {fd}",
                    row.h[TH + k]
                );
            }
            assert_eq!(row.h[BL], 1.0);
        }
    }
}
