//! Strapdown navigation of the IMU point and its error-state dynamics: the
//! nominal state integrated from the measured specific force and angular
//! rate, and the linear error model the filter propagates the covariance
//! with.
//!
//! Error state (16): position and velocity of the IMU point (inertial, m
//! and m/s), attitude error `dtheta` (a small rotation in inertial axes:
//! `A_true = (I + [dtheta]x) A`), accelerometer zeros (3, chassis axes,
//! m/s^2), gyro zeros (3, rad/s) and the lean channel's zero (rad). The
//! wheels' speed scales are no states: the wheel speeds are no
//! measurements of the filter (see [`super`]).
//!
//! ```text
//! d(dp)/dt     = dv
//! d(dv)/dt     = -[A f]x dtheta - A db_a
//! d(dtheta)/dt = -A db_g
//! ```
//!
//! with `f` the specific force with the zero estimate taken off. The earth's
//! rotation (0.004 deg/s) is left out: over a race its vertical part reads
//! as a gyro zero.

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

/// Size of the error state.
pub const N: usize = 16;
/// Offsets of the error state's blocks.
pub const P: usize = 0;
/// Velocity.
pub const V: usize = 3;
/// Attitude.
pub const TH: usize = 6;
/// Accelerometer zeros.
pub const BA: usize = 9;
/// Gyro zeros.
pub const BG: usize = 12;
/// Lean zero.
pub const BL: usize = 15;

/// Covariance of the error state.
pub type Cov = SMatrix<f64, N, N>;
/// An error state.
pub type Err = SVector<f64, N>;

/// The nominal state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nominal {
    /// Position of the IMU point, inertial, m.
    pub p: Vector3<f64>,
    /// Its velocity, m/s.
    pub v: Vector3<f64>,
    /// Chassis attitude (chassis to inertial axes, `A_IC`).
    pub q: UnitQuaternion<f64>,
    /// Accelerometer zeros, chassis axes, m/s^2.
    pub b_a: Vector3<f64>,
    /// Gyro zeros, rad/s.
    pub b_g: Vector3<f64>,
    /// Lean zero, rad.
    pub b_lean: f64,
}

impl Nominal {
    /// The nominal state moved by the error state `dx` (its reset).
    pub fn corrected(&self, dx: &Err) -> Nominal {
        let rot = Vector3::new(dx[TH], dx[TH + 1], dx[TH + 2]);
        Nominal {
            p: self.p + dx.fixed_rows::<3>(P),
            v: self.v + dx.fixed_rows::<3>(V),
            q: UnitQuaternion::from_scaled_axis(rot) * self.q,
            b_a: self.b_a + dx.fixed_rows::<3>(BA),
            b_g: self.b_g + dx.fixed_rows::<3>(BG),
            b_lean: self.b_lean + dx[BL],
        }
    }
}

/// One step of the IMU's readings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Imu {
    /// Specific force, chassis axes, m/s^2.
    pub f: Vector3<f64>,
    /// Angular rate, chassis axes, rad/s.
    pub w: Vector3<f64>,
}

/// The nominal state `dt` later, driven by `imu` (zeros taken off).
pub fn propagate(x: &Nominal, imu: &Imu, g: f64, dt: f64) -> Nominal {
    let f = imu.f - x.b_a;
    let w = imu.w - x.b_g;
    // The attitude at mid-step (what a slerp halfway to the step's end
    // gives, without its arccosine) turns the specific force; the step's
    // end is the second half more.
    let half = UnitQuaternion::from_scaled_axis(w * (0.5 * dt));
    let q_mid = x.q * half;
    let q1 = q_mid * half;
    let a_mid = q_mid * f + Vector3::new(0.0, 0.0, -g);
    Nominal {
        p: x.p + x.v * dt + 0.5 * a_mid * dt * dt,
        v: x.v + a_mid * dt,
        q: q1,
        ..*x
    }
}

/// `m v` for a 3 x 3 `m` stored by rows.
#[inline(always)]
fn mul3(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    let row = |r: &[f64; 3]| r[0] * v[0] + r[1] * v[1] + r[2] * v[2];
    [row(&m[0]), row(&m[1]), row(&m[2])]
}

/// Rows P, V, TH of `A` (the only ones with non-zero entries) times a
/// column `c` of 16: `[c_V; skew c_TH - A_IC c_BA; -A_IC c_BG]` with
/// `skew = -[A_IC f]x`.
#[inline(always)]
fn a_times(a_ic: &[[f64; 3]; 3], skew: &[[f64; 3]; 3], c: &[f64]) -> [f64; 9] {
    let at = |k: usize| [c[k], c[k + 1], c[k + 2]];
    let (s_th, a_ba, a_bg) = (mul3(skew, at(TH)), mul3(a_ic, at(BA)), mul3(a_ic, at(BG)));
    [
        c[V],
        c[V + 1],
        c[V + 2],
        s_th[0] - a_ba[0],
        s_th[1] - a_ba[1],
        s_th[2] - a_ba[2],
        -a_bg[0],
        -a_bg[1],
        -a_bg[2],
    ]
}

/// The covariance `dt` later, in place: `Phi P Phi^T + Q` with `Phi = I + A dt`,
/// formed from `A`'s few non-zero blocks: only the rows of position,
/// velocity and attitude have any, so `A P` is 9 x 16 and `A P A^T` 9 x 9
/// (a dense product is 12 times the work). Written on plain arrays: the
/// filter calls it twice per sample, and nalgebra's views of 3 x 16
/// blocks took twice as long. `q_acc` and `q_gyro` are the white noise of
/// one sample (m/s^2, rad/s), `q_bias` the random walk per step of the
/// accelerometer and gyro zeros (their units).
pub fn propagate_cov(
    p: &mut Cov,
    x: &Nominal,
    imu: &Imu,
    dt: f64,
    q_acc: f64,
    q_gyro: f64,
    q_bias: [f64; 2],
) {
    let a: Matrix3<f64> = *x.q.to_rotation_matrix().matrix();
    let skew = -(a * (imu.f - x.b_a)).cross_matrix();
    let rows = |m: &Matrix3<f64>| {
        let r = |i: usize| [m[(i, 0)], m[(i, 1)], m[(i, 2)]];
        [r(0), r(1), r(2)]
    };
    let (a_ic, skew) = (rows(&a), rows(&skew));
    // P is stored by columns: column c is ps[c * N..(c + 1) * N].
    let ps = p.as_slice();
    // A P by columns (9 x 16).
    let mut ap = [[0.0; 9]; N];
    for (c, col) in ap.iter_mut().enumerate() {
        *col = a_times(&a_ic, &skew, &ps[c * N..(c + 1) * N]);
    }
    // A P A^T = A (A P)^T (P symmetric): its column r is A times row r of
    // A P.
    let mut apa = [[0.0; 9]; 9];
    let mut row = [0.0; N];
    for (r, col) in apa.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = ap[c][r];
        }
        *col = a_times(&a_ic, &skew, &row);
    }
    let os = p.as_mut_slice();
    for c in 0..N {
        for r in 0..9 {
            let v = ap[c][r] * dt;
            // (r, c) and its mirror (c, r).
            os[c * N + r] += v;
            os[r * N + c] += v;
        }
    }
    for c in 0..9 {
        for r in 0..9 {
            os[c * N + r] += apa[c][r] * dt * dt;
        }
    }
    for k in 0..3 {
        p[(V + k, V + k)] += (q_acc * dt).powi(2);
        p[(TH + k, TH + k)] += (q_gyro * dt).powi(2);
        p[(BA + k, BA + k)] += q_bias[0].powi(2);
        p[(BG + k, BG + k)] += q_bias[1].powi(2);
    }
}

/// `Phi^T u` with `Phi = I + A dt`, from `A`'s blocks (the smoother's
/// backward step).
pub fn transition_transpose_times(x: &Nominal, imu: &Imu, dt: f64, u: &Err) -> Err {
    let a_ic: Matrix3<f64> = *x.q.to_rotation_matrix().matrix();
    let fi = a_ic * (imu.f - x.b_a);
    let block = |k: usize| Vector3::new(u[k], u[k + 1], u[k + 2]);
    let (u_p, u_v, u_th) = (block(P), block(V), block(TH));
    let mut out = *u;
    // Rows of A: P <- V (I); V <- TH (-[f]x), V <- BA (-A_IC); TH <- BG (-A_IC).
    let to_v = u_p;
    let to_th = fi.cross_matrix() * u_v;
    let to_ba = -(a_ic.transpose() * u_v);
    let to_bg = -(a_ic.transpose() * u_th);
    for k in 0..3 {
        out[V + k] += dt * to_v[k];
        out[TH + k] += dt * to_th[k];
        out[BA + k] += dt * to_ba[k];
        out[BG + k] += dt * to_bg[k];
    }
    out
}

/// The transition `Phi = I + A dt` as a dense matrix: the tests'
/// reference for the sparse products above (the filter never forms it).
#[cfg(test)]
pub(crate) fn transition(x: &Nominal, imu: &Imu, dt: f64) -> Cov {
    let a_ic: Matrix3<f64> = *x.q.to_rotation_matrix().matrix();
    let fi = a_ic * (imu.f - x.b_a);
    let mut phi = Cov::identity();
    for k in 0..3 {
        phi[(P + k, V + k)] = dt;
    }
    phi.fixed_view_mut::<3, 3>(V, TH)
        .copy_from(&(-fi.cross_matrix() * dt));
    phi.fixed_view_mut::<3, 3>(V, BA).copy_from(&(-a_ic * dt));
    phi.fixed_view_mut::<3, 3>(TH, BG).copy_from(&(-a_ic * dt));
    phi
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> (Nominal, Imu) {
        let x = Nominal {
            p: Vector3::new(10.0, -5.0, 1.0),
            v: Vector3::new(40.0, 12.0, 0.3),
            q: UnitQuaternion::from_euler_angles(0.7, -0.05, 0.4),
            b_a: Vector3::new(0.05, -0.03, 0.02),
            b_g: Vector3::new(0.003, -0.002, 0.004),
            b_lean: 0.0,
        };
        let imu = Imu {
            f: Vector3::new(-3.0, 7.5, 12.0),
            w: Vector3::new(0.4, 0.1, 0.6),
        };
        (x, imu)
    }

    /// The error-state transition against the nonlinear propagation of a
    /// perturbed state, state by state: a wrong sign or block would be off
    /// by the size of the perturbation's effect, 100 times the tolerance.
    #[test]
    fn the_transition_is_the_derivative_of_the_propagation() {
        let (x, imu) = state();
        let dt = 0.01;
        let g = 9.81;
        let phi = transition(&x, &imu, dt);
        let base = propagate(&x, &imu, g, dt);
        for k in 0..15 {
            let e = 1e-6;
            let mut dx = Err::zeros();
            dx[k] = e;
            let moved = propagate(&x.corrected(&dx), &imu, g, dt);
            // Error between the two propagated states, in the error
            // state's terms.
            let d_rot = (moved.q * base.q.inverse()).scaled_axis();
            let got = [
                moved.p - base.p,
                moved.v - base.v,
                d_rot,
                moved.b_a - base.b_a,
                moved.b_g - base.b_g,
            ];
            for (b, blk) in got.iter().enumerate() {
                for r in 0..3 {
                    let want = phi[(3 * b + r, k)] * e;
                    let have = blk[r];
                    // The first-order transition leaves O(dt^2) terms out.
                    assert!(
                        (have - want).abs() < 2e-3 * e + 0.02 * want.abs(),
                        "d(state {}) / d(error {k}): {have:e} vs {want:e}",
                        3 * b + r
                    );
                }
            }
        }
    }

    /// `Phi^T u` from the blocks equals the dense product.
    #[test]
    fn the_transposed_transition_product_is_the_dense_one() {
        let (x, imu) = state();
        let u = Err::from_fn(|r, _| (r as f64 * 0.37).sin());
        let dense = transition(&x, &imu, 0.01).transpose() * u;
        let sparse = transition_transpose_times(&x, &imu, 0.01, &u);
        assert!((dense - sparse).abs().max() < 1e-15);
    }

    /// The sparse covariance propagation equals the dense Phi P Phi^T.
    #[test]
    fn the_sparse_propagation_is_the_dense_one() {
        let (x, imu) = state();
        let mut p = Cov::identity() * 0.1;
        for r in 0..N {
            for c in 0..N {
                p[(r, c)] +=
                    0.01 * ((r * 7 + c * 3) % 5) as f64 + 0.01 * ((c * 7 + r * 3) % 5) as f64;
            }
        }
        let dt = 0.01;
        let phi = transition(&x, &imu, dt);
        let dense = phi * p * phi.transpose();
        let mut sparse = p;
        propagate_cov(&mut sparse, &x, &imu, dt, 0.0, 0.0, [0.0; 2]);
        assert!(
            (dense - sparse).abs().max() < 1e-13,
            "{}",
            (dense - sparse).abs().max()
        );
    }
}
