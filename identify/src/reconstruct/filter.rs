//! The error-state extended Kalman filter and its smoother over a whole
//! log.
//!
//! Per sample: the sample's measurements update the predicted state one
//! scalar at a time (GPS x, y, z and lean), the summed correction is put
//! into the nominal state, and the IMU's readings carry it to the next
//! sample.
//!
//! The smoother is the Rauch-Tung-Striebel smoother in its
//! Bierman / modified Bryson-Frazier form: the backward pass carries the
//! adjoint `lambda_k = P_{k|k-1}^-1 (x_{k|N} - x_{k|k-1})` through each
//! scalar update, `lambda <- (I - K h)^T lambda + h^T nu / s`, and through
//! the transition, `u_k = Phi_k^T lambda_{k+1}`, and the smoothed state is
//! `x_{k|N} = x_{k|k} + P_{k|k} u_k`: the same states as the textbook
//! form `x_{k|k} + P_{k|k} Phi^T P_{k+1|k}^-1 (x_{k+1|N} - x_{k+1|k})`
//! (a test holds the two together) without forming or factoring
//! `P_{k+1|k}` (an 18 x 18 Cholesky per sample was a third of the
//! smoother's time, and the zeros' small variances make it the
//! ill-conditioned step).
//!
//! The backward pass needs every sample's filtered covariance; a race of
//! 270,000 samples would hold 550 MB of them. The forward pass keeps a
//! checkpoint every [`BLOCK`] samples instead, and the backward pass runs
//! each block's filter again from its checkpoint (the same arithmetic, so
//! the same numbers), the next block on a second thread while the current
//! one is smoothed: twice the filter's work in ~8 MB.

use nalgebra::Vector3;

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
    /// A new fix at this sample: a logger that holds its 10-20 Hz GPS
    /// between fixes repeats it, and a repeated fix is no new measurement.
    pub gps_fresh: bool,
    /// Lean channel, rad.
    pub lean: f64,
    /// Wheel speeds (front, rear), m/s: not measurements of the filter,
    /// for the speed scales estimated after it.
    pub wheel: [f64; 2],
    /// Joints and their rates.
    pub joints: Joints,
}

/// Noise of the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuning {
    /// Accelerometer white noise per sample, m/s^2.
    pub acc: f64,
    /// Gyro white noise per sample, rad/s.
    pub gyro: f64,
    /// GPS noise (horizontal, vertical), m.
    pub gps: [f64; 2],
    /// Lean channel noise, rad.
    pub lean: f64,
    /// Random walk per step of the accelerometer zeros (m/s^2) and the
    /// gyro zeros (rad/s).
    pub walk: [f64; 2],
    /// Initial standard deviations: position (m), velocity (m/s), attitude
    /// (roll and pitch, yaw; rad), accelerometer zeros, gyro zeros, lean
    /// zero (rad).
    pub initial: [f64; 7],
}

/// Innovation statistics of one sensor.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Innovations {
    /// Updates used.
    pub used: usize,
    /// Mean normalised innovation squared (1 when the data agree with the
    /// noise model).
    pub nis: f64,
}

/// Statistics per sensor: GPS x, y, z, lean.
pub type Stats = [Innovations; 4];

/// The filter's state between samples.
#[derive(Clone, Debug)]
struct Filter {
    x: Nominal,
    p: Cov,
}

/// One scalar update as the backward pass needs it: the row's non-zero
/// entries, the gain `K = P h / s` and `nu / s`.
#[derive(Clone, Copy, Debug)]
struct Stage {
    h: [f64; 4],
    support: &'static [usize],
    gain: Err,
    nu_over_s: f64,
}

/// A sample's scalar updates, in the order they were made.
#[derive(Clone, Copy, Debug)]
struct Stages {
    stage: [Stage; 4],
    used: usize,
}

impl Default for Stages {
    fn default() -> Stages {
        let none = Stage {
            h: [0.0; 4],
            support: &[],
            gain: Err::zeros(),
            nu_over_s: 0.0,
        };
        Stages {
            stage: [none; 4],
            used: 0,
        }
    }
}

impl Stages {
    /// `lambda` carried back through the updates, last first:
    /// `lambda <- (I - K h)^T lambda + h^T nu / s`.
    fn adjoint(&self, mut lambda: Err) -> Err {
        for st in self.stage[..self.used].iter().rev() {
            let by = st.nu_over_s - st.gain.dot(&lambda);
            for (&j, h) in st.support.iter().zip(&st.h) {
                lambda[j] += h * by;
            }
        }
        lambda
    }
}

/// Entries of a covariance's upper triangle.
const PACKED: usize = N * (N + 1) / 2;

/// The upper triangle of `p` by columns: 1 KB a kept sample instead of 2.
/// (Single precision moved the smoothed attitude by 1e-8 rad against the
/// textbook smoother's.)
fn pack(p: &Cov) -> [f64; PACKED] {
    let mut out = [0.0; PACKED];
    let mut i = 0;
    for c in 0..N {
        for r in 0..=c {
            out[i] = p[(r, c)];
            i += 1;
        }
    }
    out
}

/// `P u` for `P` packed by [`pack`].
fn packed_times(p: &[f64; PACKED], u: &Err) -> Err {
    let mut out = Err::zeros();
    let mut i = 0;
    for c in 0..N {
        for r in 0..c {
            let v = p[i];
            out[r] += v * u[c];
            out[c] += v * u[r];
            i += 1;
        }
        out[c] += p[i] * u[c];
        i += 1;
    }
    out
}

/// What the smoother needs of sample k: its filtered state and covariance
/// and the next sample's updates.
struct Kept {
    x: Nominal,
    p: [f64; PACKED],
    next: Stages,
}

/// The sample's scalar updates on the predicted state, written into
/// `stages`; the summed correction is put into `f.x` and returned.
fn update(f: &mut Filter, s: &Sample, t: &Tuning, stats: &mut Stats, stages: &mut Stages) -> Err {
    let x0 = f.x;
    let rows: [(Row, f64, f64); 4] = [
        (measure::gps(&x0, 0), s.gps[0], t.gps[0]),
        (measure::gps(&x0, 1), s.gps[1], t.gps[0]),
        (measure::gps(&x0, 2), s.gps[2], t.gps[1]),
        (measure::lean(&x0), s.lean, t.lean),
    ];
    // Sequential scalar updates linearised at the predicted state: the
    // summed correction dx enters each innovation through its row.
    let mut dx = Err::zeros();
    stages.used = 0;
    for (k, &(row, z, sd)) in rows.iter().enumerate() {
        if k < 3 && !s.gps_fresh {
            continue;
        }
        let mut nu = z - row.predicted;
        // P h and h^T P h over h's non-zero entries (one for a GPS row,
        // four for the lean).
        let mut ph = Err::zeros();
        for &j in row.support {
            nu -= row.h[j] * dx[j];
            ph += f.p.column(j) * row.h[j];
        }
        let var = row.support.iter().map(|&j| row.h[j] * ph[j]).sum::<f64>() + sd * sd;
        if !(var > 0.0) || !nu.is_finite() {
            continue;
        }
        stats[k].used += 1;
        stats[k].nis += nu * nu / var;
        let gain = ph / var;
        dx += gain * nu;
        // P - (P h)(P h)^T / s, in place (a temporary matrix per row was a
        // fifth of the filter's time).
        f.p.ger(-1.0, &ph, &gain, 1.0);
        let mut h = [0.0; 4];
        for (v, &j) in h.iter_mut().zip(row.support) {
            *v = row.h[j];
        }
        stages.stage[stages.used] = Stage {
            h,
            support: row.support,
            gain,
            nu_over_s: nu / var,
        };
        stages.used += 1;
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
    };
    let sd = t.initial;
    let mut diag = [0.0; N];
    let blocks: [(usize, usize, f64); 7] = [
        (ins::P, 3, sd[0]),
        (ins::V, 3, sd[1]),
        (ins::TH, 2, sd[2]),
        (ins::TH + 2, 1, sd[3]),
        (ins::BA, 3, sd[4]),
        (ins::BG, 3, sd[5]),
        (ins::BL, 1, sd[6]),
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
/// updates it there, its updates written into `stages`.
fn advance(
    f: &mut Filter,
    s: &Sample,
    next: &Sample,
    t: &Tuning,
    g: f64,
    stats: &mut Stats,
    stages: &mut Stages,
) {
    ins::propagate_cov(&mut f.p, &f.x, &s.imu, s.dt, t.acc, t.gyro, t.walk);
    f.x = ins::propagate(&f.x, &s.imu, g, s.dt);
    update(f, next, t, stats, stages);
}

/// Block `b`'s filter run again from its checkpoint: what the smoother
/// needs of each of its samples, into `kept` (emptied first, its memory
/// reused from block to block).
fn rerun(samples: &[Sample], t: &Tuning, g: f64, start: &Filter, b: usize, kept: &mut Vec<Kept>) {
    let n = samples.len();
    let (from, to) = (b * BLOCK, ((b + 1) * BLOCK).min(n));
    let mut f = start.clone();
    let mut scratch = Stats::default();
    kept.clear();
    for k in from..to {
        kept.push(Kept {
            x: f.x,
            p: pack(&f.p),
            next: Stages::default(),
        });
        if k + 1 < n {
            let next = &mut kept[k - from].next;
            advance(
                &mut f,
                &samples[k],
                &samples[k + 1],
                t,
                g,
                &mut scratch,
                next,
            );
        }
    }
}

/// The smoothed nominal state of every sample, the filter's final
/// covariance (that of the zeros, constant over the log), and the
/// innovation statistics.
///
/// The backward pass over block `b` runs on one thread while block `b - 1`
/// is run again on the other. (Keeping every sample's covariance from the
/// forward pass instead, 2 KB a sample, took twice as long on this
/// machine: the fresh pages of 530 MB cost more than the filter's work.)
pub fn smooth(samples: &[Sample], t: &Tuning, g: f64) -> (Vec<Nominal>, Cov, Stats) {
    let n = samples.len();
    let blocks = n.div_ceil(BLOCK);
    let mut stats = Stats::default();
    let mut f = initial(samples, t);
    let mut stages = Stages::default();
    update(&mut f, &samples[0], t, &mut stats, &mut stages);
    // Forward: checkpoints.
    let mut checkpoints = vec![f.clone()];
    for k in 0..n - 1 {
        advance(
            &mut f,
            &samples[k],
            &samples[k + 1],
            t,
            g,
            &mut stats,
            &mut stages,
        );
        if (k + 1) % BLOCK == 0 {
            checkpoints.push(f.clone());
        }
    }
    let final_p = f.p;
    for s in stats.iter_mut() {
        s.nis /= s.used.max(1) as f64;
    }
    // Backward, block by block from the last. `u` is Phi_k^T
    // lambda_{k+1}, nothing at the log's end.
    let mut out = vec![f.x; n];
    let mut u = Err::zeros();
    let mut buffers = [Vec::with_capacity(BLOCK), Vec::with_capacity(BLOCK)];
    rerun(
        samples,
        t,
        g,
        &checkpoints[blocks - 1],
        blocks - 1,
        &mut buffers[0],
    );
    for b in (0..blocks).rev() {
        let [a, c] = &mut buffers;
        let (kept, next) = if (blocks - 1 - b) % 2 == 0 {
            (a, c)
        } else {
            (c, a)
        };
        let (out, u) = (&mut out, &mut u);
        rayon::join(
            || {
                let from = b * BLOCK;
                for (j, kp) in kept.iter().enumerate().rev() {
                    let k = from + j;
                    if k + 1 < n {
                        let s = &samples[k];
                        let lambda = kp.next.adjoint(*u);
                        *u = ins::transition_transpose_times(&kp.x, &s.imu, s.dt, &lambda);
                    }
                    out[k] = kp.x.corrected(&packed_times(&kp.p, u));
                }
            },
            || {
                if b > 0 {
                    rerun(samples, t, g, &checkpoints[b - 1], b - 1, next);
                }
            },
        );
    }
    (out, final_p, stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// 5,000 samples (two full blocks and a part) of a bike circling at
    /// 30 m/s on an 80 m radius, leaning into it, with the IMU's
    /// readings of that motion plus zeros and GPS with pseudo-noise.
    fn circling() -> Vec<Sample> {
        let (r, v, g, dt): (f64, f64, f64, f64) = (80.0, 30.0, 9.81, 0.01);
        let (rate, lean) = (v / r, (v * v / (g * r)).atan());
        let noise = |i: usize, k: usize| ((i * 7919 + k * 104729) as f64 * 0.618).sin();
        (0..5000)
            .map(|i| {
                let psi = rate * i as f64 * dt;
                let q =
                    UnitQuaternion::from_euler_angles(lean, 0.0, psi + std::f64::consts::FRAC_PI_2);
                let f_inertial = Vector3::new(-psi.cos(), -psi.sin(), 0.0) * (v * rate)
                    + Vector3::new(0.0, 0.0, g);
                let w_inertial = Vector3::new(0.0, 0.0, rate);
                Sample {
                    imu: Imu {
                        f: q.inverse() * f_inertial + Vector3::new(0.05, -0.02, 0.03),
                        w: q.inverse() * w_inertial + Vector3::new(0.002, -0.001, 0.001),
                    },
                    dt,
                    gps: [
                        r * psi.cos() + 0.3 * noise(i, 0),
                        r * psi.sin() + 0.3 * noise(i, 1),
                        0.5 * noise(i, 2),
                    ],
                    gps_fresh: true,
                    lean: lean + 0.003 * noise(i, 3) + 0.002,
                    wheel: [v, v],
                    joints: Joints::default(),
                }
            })
            .collect()
    }

    /// The packed product is the dense one.
    #[test]
    fn the_packed_product_is_the_dense_one() {
        let mut p = Cov::identity();
        for r in 0..N {
            for c in 0..N {
                p[(r, c)] += 0.1 * ((r + c) as f64).cos();
            }
        }
        let u = Err::from_fn(|r, _| (r as f64 * 0.7).sin());
        let (dense, packed) = (p * u, packed_times(&pack(&p), &u));
        assert!((dense - packed).abs().max() < 1e-14 * dense.abs().max());
    }

    /// The smoother against the textbook Rauch-Tung-Striebel form on the
    /// same filter: every sample's filtered state and covariance and the
    /// next predicted covariance kept, and `e_k = P_k|k Phi^T P_k+1|k^-1
    /// (e_k+1 + dx_k+1)` with the inverse by LU. The two share only the
    /// filter; a wrong sign, order or index in the adjoint's recursion
    /// moves the states by the size of the corrections (metres, tenths of
    /// a degree).
    #[test]
    fn the_adjoint_smoother_is_the_rauch_tung_striebel_smoother() {
        let samples = circling();
        let (t, g, n) = (crate::reconstruct::TUNING, 9.81, samples.len());
        let (smoothed, _, stats) = smooth(&samples, &t, g);
        assert!(
            stats.iter().all(|s| s.used == n && s.nis < 5.0),
            "{stats:?}"
        );
        // The textbook form.
        let mut scratch = (Stats::default(), Stages::default());
        let mut f = initial(&samples, &t);
        update(&mut f, &samples[0], &t, &mut scratch.0, &mut scratch.1);
        let mut kept: Vec<(Nominal, Cov, Cov, Err)> = Vec::new();
        for k in 0..n - 1 {
            let (x, p) = (f.x, f.p);
            let s = &samples[k];
            ins::propagate_cov(&mut f.p, &f.x, &s.imu, s.dt, t.acc, t.gyro, t.walk);
            f.x = ins::propagate(&f.x, &s.imu, g, s.dt);
            let p_next = f.p;
            let dx = update(&mut f, &samples[k + 1], &t, &mut scratch.0, &mut scratch.1);
            kept.push((x, p, p_next, dx));
        }
        let mut want = vec![f.x; n];
        let mut e = Err::zeros();
        let mut largest: f64 = 0.0;
        for k in (0..n - 1).rev() {
            let (x, p, p_next, dx) = &kept[k];
            let s = &samples[k];
            let phi = ins::transition(x, &s.imu, s.dt);
            e = p * phi.transpose() * p_next.lu().solve(&(e + dx)).unwrap();
            largest = largest.max(e.fixed_rows::<3>(ins::P).norm());
            want[k] = x.corrected(&e);
        }
        // The smoother moved the states by metres: the comparison means
        // something.
        assert!(largest > 0.3, "largest smoothing {largest} m");
        for k in 0..n {
            let (a, b) = (&smoothed[k], &want[k]);
            let dp = (a.p - b.p).norm();
            let dv = (a.v - b.v).norm();
            let dq = (a.q * b.q.inverse()).angle();
            assert!(
                dp < 1e-6 && dv < 1e-7 && dq < 1e-9,
                "sample {k}: {dp:e} m, {dv:e} m/s, {dq:e} rad"
            );
        }
    }
}
