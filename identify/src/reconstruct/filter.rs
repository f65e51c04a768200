//! The error-state extended Kalman filter and its Rauch-Tung-Striebel
//! smoother over a whole log.
//!
//! Per sample: the sample's measurements update the predicted state one
//! scalar at a time (GPS x, y, z and lean; with [`Tuning::wheels`] also the
//! front and rear wheel speed, each left out and counted beyond
//! [`Tuning::wheel_gate`] standard deviations of its innovation), the
//! summed correction is put into the nominal state, and the IMU's readings
//! carry it to the next sample.
//!
//! The smoother needs every sample's filtered and predicted covariance; a
//! race of 270,000 samples would hold 1.4 GB of them. The forward pass
//! keeps a checkpoint every [`BLOCK`] samples instead, and the backward
//! pass runs each block's filter again from its checkpoint (the same
//! arithmetic, so the same numbers), forms each sample's P_{k+1|k} and its
//! Cholesky factor in parallel, and smooths it: about twice the filter's
//! work in ~20 MB.

use nalgebra::{Cholesky, Vector3};

use generated::racebike::Model;

use super::ins::{self, Cov, Err, Imu, N, Nominal};
use super::measure::{self, Joints, Row};

/// Samples between the forward pass's checkpoints.
pub const BLOCK: usize = 2048;

/// One sample's readings, in SI units and local metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// IMU readings, from this sample to the next.
    pub imu: Imu,
    /// Step to the next sample, s.
    pub dt: f64,
    /// GPS position of the antenna (the IMU point), local m.
    pub gps: [f64; 3],
    /// Lean channel, rad.
    pub lean: f64,
    /// Wheel speeds (front, rear), m/s.
    pub wheel: [f64; 2],
    /// Joints and their rates.
    pub joints: Joints,
}

/// Noise and gates of the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuning {
    /// Update with the wheel speeds too. Off as shipped: the simulated
    /// tyres slip by -5 % under braking and +4 to +7 % under drive, which
    /// is no white noise; with them the heading was off by 0.6-0.8 deg rms
    /// (Sepang, noisy and exact sensors), without them by 0.002 deg (exact)
    /// and 0.020 deg (noisy). The wheels' speed scales are then estimated
    /// after the smoother ([`super::Reconstruction::wheel_scale`]).
    pub wheels: bool,
    /// Accelerometer white noise per sample, m/s^2.
    pub acc: f64,
    /// Gyro white noise per sample, rad/s.
    pub gyro: f64,
    /// GPS noise (horizontal, vertical), m.
    pub gps: [f64; 2],
    /// Lean channel noise, rad.
    pub lean: f64,
    /// Wheel-speed noise as a fraction of the speed (front, rear) plus a
    /// floor, m/s.
    pub wheel: [f64; 3],
    /// Wheel speeds beyond this many standard deviations are left out.
    pub wheel_gate: f64,
    /// Random walk per step of the accelerometer zeros (m/s^2), gyro zeros
    /// (rad/s) and wheel scales.
    pub walk: [f64; 3],
    /// Initial standard deviations: position (m), velocity (m/s), attitude
    /// (roll and pitch, yaw; rad), accelerometer zeros, gyro zeros, lean
    /// zero (rad), wheel scales.
    pub initial: [f64; 8],
}

/// Innovation statistics of one sensor.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Innovations {
    /// Updates used.
    pub used: usize,
    /// Left out by the gate.
    pub gated: usize,
    /// Mean normalised innovation squared of the used ones (1 when the
    /// data agree with the noise model).
    pub nis: f64,
}

/// Statistics per sensor: GPS x, y, z, lean, front wheel, rear wheel.
pub type Stats = [Innovations; 6];

/// The filter's state between samples.
#[derive(Clone, Debug)]
struct Filter {
    x: Nominal,
    p: Cov,
}

/// What the smoother needs of sample k.
struct Kept {
    x: Nominal,
    p: Cov,
    correction_next: Err,
    /// Cholesky factor of P_{k+1|k} (`None` at the log's end or when not
    /// positive definite).
    p_next: Option<Cholesky<f64, nalgebra::Const<N>>>,
}

/// The sample's scalar updates on the predicted state; returns the summed
/// correction (already put into `f.x`).
fn update(m: &Model, f: &mut Filter, s: &Sample, t: &Tuning, stats: &mut Stats) -> Err {
    let x0 = f.x;
    let w_c = s.imu.w - x0.b_g;
    let speed = x0.v.norm();
    let mut rows: Vec<(usize, Row, f64, f64)> = vec![
        (0, measure::gps(&x0, 0), s.gps[0], t.gps[0]),
        (1, measure::gps(&x0, 1), s.gps[1], t.gps[0]),
        (2, measure::gps(&x0, 2), s.gps[2], t.gps[1]),
        (3, measure::lean(&x0), s.lean, t.lean),
    ];
    if t.wheels {
        for w in 0..2 {
            rows.push((
                4 + w,
                measure::wheel(m, &x0, w, &s.joints, &w_c),
                s.wheel[w],
                t.wheel[w] * speed + t.wheel[2],
            ));
        }
    }
    // Sequential scalar updates linearised at the predicted state: the
    // summed correction dx enters each innovation through its row.
    let mut dx = Err::zeros();
    for &(k, row, z, sd) in &rows {
        let gated = k >= 4;
        let nu = z - row.predicted - row.h.dot(&dx);
        // P h over h's non-zero entries (one for a GPS row, four for the
        // lean).
        let mut ph = Err::zeros();
        for (j, &hj) in row.h.iter().enumerate() {
            if hj != 0.0 {
                ph += f.p.column(j) * hj;
            }
        }
        let var = row.h.dot(&ph) + sd * sd;
        if !(var > 0.0) || !nu.is_finite() {
            continue;
        }
        let nis = nu * nu / var;
        if gated && nis > t.wheel_gate * t.wheel_gate {
            stats[k].gated += 1;
            continue;
        }
        stats[k].used += 1;
        stats[k].nis += nis;
        dx += ph * (nu / var);
        // P - (P h)(P h)^T / var: symmetric as written, in place (a
        // temporary 18 x 18 per row was a fifth of the filter's time).
        for c in 0..N {
            let a = ph[c] / var;
            for r in 0..N {
                f.p[(r, c)] -= ph[r] * a;
            }
        }
    }
    f.x = x0.corrected(&dx);
    dx
}

/// The first sample's state: at the first GPS fix, moving along the
/// GPS track at the front wheel's speed, leaning as the lean channel says.
fn initial(samples: &[Sample], t: &Tuning) -> Filter {
    let s0 = &samples[0];
    let k = samples.len().min(50) - 1;
    let d = Vector3::from(samples[k].gps) - Vector3::from(s0.gps);
    let course = d.y.atan2(d.x);
    let speed = s0.wheel[0];
    let x = Nominal {
        p: Vector3::from(s0.gps),
        v: Vector3::new(course.cos(), course.sin(), 0.0) * speed,
        q: nalgebra::UnitQuaternion::from_euler_angles(s0.lean, 0.0, course),
        b_a: Vector3::zeros(),
        b_g: Vector3::zeros(),
        b_lean: 0.0,
        scale: [1.0, 1.0],
    };
    let sd = t.initial;
    let mut diag = [0.0; N];
    let blocks: [(usize, usize, f64); 8] = [
        (ins::P, 3, sd[0]),
        (ins::V, 3, sd[1]),
        (ins::TH, 2, sd[2]),
        (ins::TH + 2, 1, sd[3]),
        (ins::BA, 3, sd[4]),
        (ins::BG, 3, sd[5]),
        (ins::BL, 1, sd[6]),
        (ins::SF, 2, sd[7]),
    ];
    for (at, n, s) in blocks {
        for j in at..at + n {
            diag[j] = s * s;
        }
    }
    Filter {
        x,
        p: Cov::from_diagonal(&nalgebra::SVector::from(diag)),
    }
}

/// Carries the filter from sample k (filtered) to sample k + 1 and
/// updates it there; returns the correction at k + 1.
fn advance(
    m: &Model,
    f: &mut Filter,
    s: &Sample,
    next: &Sample,
    t: &Tuning,
    g: f64,
    stats: &mut Stats,
) -> Err {
    f.p = ins::propagate_cov(&f.p, &f.x, &s.imu, s.dt, t.acc, t.gyro, t.walk);
    f.x = ins::propagate(&f.x, &s.imu, g, s.dt);
    update(m, f, next, t, stats)
}

/// Block `b`'s filter run again from its checkpoint: what the smoother
/// needs of each of its samples.
fn rerun(m: &Model, samples: &[Sample], t: &Tuning, g: f64, start: &Filter, b: usize) -> Vec<Kept> {
    let n = samples.len();
    let (from, to) = (b * BLOCK, ((b + 1) * BLOCK).min(n));
    let mut f = start.clone();
    let mut scratch = Stats::default();
    let mut kept = Vec::with_capacity(to - from);
    for k in from..to {
        let (x, p) = (f.x, f.p);
        let correction_next = if k + 1 < n {
            advance(m, &mut f, &samples[k], &samples[k + 1], t, g, &mut scratch)
        } else {
            Err::zeros()
        };
        kept.push(Kept {
            x,
            p,
            correction_next,
            p_next: None,
        });
    }
    // P_{k+1|k} again (rather than kept: half the memory traffic) and its
    // factor, for every sample at once: the backward recursion left
    // sequential is then two solves and two products per sample.
    use rayon::prelude::*;
    kept.par_iter_mut().enumerate().for_each(|(j, kp)| {
        let k = from + j;
        if k + 1 < n {
            let s = &samples[k];
            let p_next = ins::propagate_cov(&kp.p, &kp.x, &s.imu, s.dt, t.acc, t.gyro, t.walk);
            kp.p_next = Cholesky::new(p_next);
        }
    });
    kept
}

/// The smoothed nominal state of every sample, the filter's final
/// covariance (that of the zeros and scales, constant over the log), and
/// the innovation statistics.
pub fn smooth(m: &Model, samples: &[Sample], t: &Tuning, g: f64) -> (Vec<Nominal>, Cov, Stats) {
    let n = samples.len();
    let mut stats = Stats::default();
    let mut f = initial(samples, t);
    update(m, &mut f, &samples[0], t, &mut stats);
    // Forward: checkpoints.
    let mut checkpoints = vec![f.clone()];
    for k in 0..n - 1 {
        advance(m, &mut f, &samples[k], &samples[k + 1], t, g, &mut stats);
        if (k + 1) % BLOCK == 0 {
            checkpoints.push(f.clone());
        }
    }
    let final_p = f.p;
    for s in stats.iter_mut() {
        s.nis /= s.used.max(1) as f64;
    }
    // Backward, block by block from the last; two blocks' filters are run
    // again at a time, in parallel.
    let mut out = vec![f.x; n];
    let mut e_next = Err::zeros();
    let mut b = checkpoints.len();
    while b > 0 {
        let hi = b - 1;
        let lo = hi.saturating_sub(1);
        let (later, earlier) = if lo < hi {
            rayon::join(
                || rerun(m, samples, t, g, &checkpoints[hi], hi),
                || rerun(m, samples, t, g, &checkpoints[lo], lo),
            )
        } else {
            (rerun(m, samples, t, g, &checkpoints[hi], hi), Vec::new())
        };
        for (block, kept) in [(hi, later), (lo, earlier)] {
            let from = block * BLOCK;
            for (j, kp) in kept.iter().enumerate().rev() {
                let k = from + j;
                // e_k = P Phi^T P_next^-1 (e_{k+1} + correction_{k+1}).
                let e = match &kp.p_next {
                    Some(ch) if k + 1 < n => {
                        let d = e_next + kp.correction_next;
                        let s = &samples[k];
                        kp.p * ins::transition_transpose_times(&kp.x, &s.imu, s.dt, &ch.solve(&d))
                    }
                    _ => Err::zeros(),
                };
                out[k] = kp.x.corrected(&e);
                e_next = e;
            }
        }
        b = lo;
    }
    (out, final_p, stats)
}
