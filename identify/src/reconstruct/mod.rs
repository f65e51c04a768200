//! Trajectory reconstruction before the AIM balance (issue 11; aircraft
//! system identification's "flight-path reconstruction"): an error-state
//! EKF over strapdown navigation of the IMU point ([`ins`]), updated by the
//! GPS position and the lean channel ([`measure`]), with the sensors' zeros
//! as states, and a Rauch-Tung-Striebel smoother over the whole log
//! ([`filter`]).
//!
//! A logger that holds its GPS between fixes (10-20 Hz into a 100 Hz log)
//! repeats them; only a changed fix is a measurement, and a log with fewer
//! than [`MIN_GPS_HZ`] new fixes a second is refused.
//!
//! Why a filter and smoother rather than a batch Gauss-Newton over the
//! laps: it is linear in the log's length, the same equations give the
//! zeros' covariance, and the innovations say per sensor whether the data
//! agree with the noise model.
//!
//! The wheel speeds are not measurements of the filter: the simulated
//! tyres slip by -5 % under braking and +4 to +7 % under drive, which is no
//! white noise; with both wheel speeds as measurements (and their scales
//! as states) the heading was off by 0.6-0.8 deg rms (Sepang, noisy and
//! exact sensors), without them by 0.002 deg (exact) and 0.02 deg (noisy).
//! Their scales (the effective rolling radius with the mean slip) are
//! estimated after the smoother, on steady samples
//! ([`Reconstruction::wheel_scale`]).
//!
//! What it gives the identification ([`Reconstruction::apply`]): the
//! accelerometer, gyro and lean channels with their zeros taken off, and
//! two new channels, `vC1_Fwd` and `vC1_Lat`, C1's horizontal velocity
//! along and across the chassis' heading. Those average over laps like any
//! channel (a heading would not: it grows by a turn per lap), and the data
//! preparation turns the chassis from the GPS course by the sideslip
//! `atan2(vC1_Lat, vC1_Fwd)` and takes the air speed from them, so the
//! lateral balance needs no closure and c_Y is identified.
//!
//! Observability on a race lap: the accelerometer zeros (x, y through the
//! attitude's coupling in the turns, z against gravity and the GPS
//! altitude), the gyro zeros (roll and pitch against the lean channel and
//! gravity's direction, yaw against the GPS track), the lean zero (against
//! the lean the turns need) are all observable; the steering angle's zero is not (it enters no
//! kinematic measurement but to second order) and stays with
//! `identify::zeros`. The GPS antenna is taken at the IMU point, as the
//! logger's fix is.

pub mod filter;
pub mod ins;
pub mod measure;

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;

use generated::racebike::Model;
use telemetry::Telemetry;
use telemetry::gps::Reference;
use telemetry::logger::LoggerSetup;

use crate::smooth::savitzky_golay;
use filter::{Innovations, Sample, Tuning};
use ins::Imu;
use measure::Joints;

/// The shipped tuning: the simulated logger's white noise (racebike-sensors.toml)
/// with room for what the model leaves out.
pub const TUNING: Tuning = Tuning {
    acc: 0.1,
    gyro: 0.2 * std::f64::consts::PI / 180.0,
    gps: [0.5, 1.0],
    lean: 0.2 * std::f64::consts::PI / 180.0,
    walk: [1e-6, 1e-8],
    initial: [2.0, 1.0, 0.02, 0.05, 0.2, 0.01, 0.02],
};

/// One estimated zero or scale with its standard deviation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Estimate {
    /// Value, in the channel's logger unit (scales: a factor).
    pub value: f64,
    /// One standard deviation.
    pub sd: f64,
}

/// What the reconstruction found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reconstruction {
    /// Accelerometer zeros x, y, z, m/s^2.
    pub acc_zero: [Estimate; 3],
    /// Gyro zeros x, y, z, deg/s.
    pub rate_zero: [Estimate; 3],
    /// Lean channel zero, deg.
    pub lean_zero: Estimate,
    /// Wheel speed over the axle's speed along the wheel's rolling
    /// direction (front, rear): the effective rolling radius over the
    /// logger's, and the mean slip, on steady samples (|specific force
    /// along x| below [`STEADY_ACCELERATION`], axle faster than
    /// [`STEADY_SPEED`]); `sd` is the spread of the per-sample ratios.
    pub wheel_scale: [Estimate; 2],
    /// Innovations: GPS x, y, z, lean.
    pub innovations: [Innovations; 4],
    /// Heading of the chassis per sample (unwrapped), rad.
    #[serde(skip)]
    pub heading: Vec<f64>,
    /// C1's horizontal velocity along and across the heading, m/s.
    #[serde(skip)]
    pub v_c1: Vec<[f64; 2]>,
}

/// Why a log cannot be reconstructed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ReconstructError {
    /// A channel is missing.
    #[error("the reconstruction needs channel {0}")]
    Missing(String),
    /// Too few samples.
    #[error("the reconstruction needs at least 100 samples, the log has {0}")]
    TooShort(usize),
    /// The GPS position changes too seldom to hold the heading.
    #[error(
        "the GPS position changes at {hz:.2} Hz (GPS_Latitude, GPS_Longitude, GPS_Altitude), fewer than {MIN_GPS_HZ} new fixes per second: too few to reconstruct the heading"
    )]
    GpsRate {
        /// New fixes per second.
        hz: f64,
    },
    /// The data contradict the noise model (a unit or an axis wrong).
    #[error(
        "the {sensor} innovations are {nis:.1} times their expected size squared: the data contradict the noise model (a wrong unit or axis?)"
    )]
    Inconsistent {
        /// Which sensor.
        sensor: &'static str,
        /// Its mean normalised innovation squared.
        nis: f64,
    },
}

/// The channels the reconstruction reads.
pub const CHANNELS: [&str; 16] = [
    "Time",
    "GPS_Latitude",
    "GPS_Longitude",
    "GPS_Altitude",
    "IMU_AccX",
    "IMU_AccY",
    "IMU_AccZ",
    "IMU_RateX",
    "IMU_RateY",
    "IMU_RateZ",
    "aLean",
    "vWhF",
    "vWhR",
    "aSteer",
    "xSuspF",
    "xSuspR",
];

/// Largest |longitudinal specific force| of a steady sample, m/s^2.
pub const STEADY_ACCELERATION: f64 = 1.0;
/// Least axle speed of a steady sample, m/s.
pub const STEADY_SPEED: f64 = 20.0;

/// Fewest new GPS fixes per second the reconstruction works with.
pub const MIN_GPS_HZ: f64 = 1.0;

/// Mean NIS beyond which a sensor's data are refused.
pub const NIS_LIMIT: f64 = 25.0;

/// Reconstructs the trajectory of `tel` (the logger's units; any rate,
/// uniform time base).
pub fn reconstruct(
    tel: &Telemetry,
    m: &Model,
    setup: &LoggerSetup,
    tuning: &Tuning,
) -> Result<Reconstruction, ReconstructError> {
    if let Some(c) = CHANNELS.iter().find(|c| tel.column(c).is_none()) {
        return Err(ReconstructError::Missing(c.to_string()));
    }
    let col = |n: &str| {
        tel.column(n)
            .ok_or_else(|| ReconstructError::Missing(n.into()))
    };
    let t = col("Time")?;
    let n = t.len();
    if n < 100 {
        return Err(ReconstructError::TooShort(n));
    }
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    let (lat, lon, alt) = (
        col("GPS_Latitude")?,
        col("GPS_Longitude")?,
        col("GPS_Altitude")?,
    );
    let reference = Reference {
        lat: lat[0],
        lon: lon[0],
        alt: 0.0,
    };
    let acc: Vec<&[f64]> = ["IMU_AccX", "IMU_AccY", "IMU_AccZ"]
        .iter()
        .map(|c| col(c))
        .collect::<Result<_, _>>()?;
    let rate: Vec<&[f64]> = ["IMU_RateX", "IMU_RateY", "IMU_RateZ"]
        .iter()
        .map(|c| col(c))
        .collect::<Result<_, _>>()?;
    let lean = col("aLean")?;
    let (v_f, v_r) = (col("vWhF")?, col("vWhR")?);
    let steer: Vec<f64> = col("aSteer")?.iter().map(|d| d.to_radians()).collect();
    let fork: Vec<f64> = col("xSuspF")?.iter().map(|x| x / 1e3).collect();
    let swing: Vec<f64> = col("xSuspR")?
        .iter()
        .map(|x| setup.swingarm_angle(*x))
        .collect();
    let rate_of = |x: &[f64]| savitzky_golay(x, dt, crate::prep::WINDOW_HALF, 3).d1;
    let (rs, rd, rf) = (rate_of(&swing), rate_of(&steer), rate_of(&fork));
    let imu_at = |i: usize| Imu {
        f: Vector3::new(acc[0][i], acc[1][i], acc[2][i]),
        w: Vector3::new(rate[0][i], rate[1][i], rate[2][i]).map(f64::to_radians),
    };
    let samples: Vec<Sample> = (0..n)
        .into_par_iter()
        .map(|i| {
            let (x, y, z) = reference.to_local(lat[i], lon[i], alt[i]);
            // The readings are instants; the step from i to i + 1 takes
            // their mean (a reading held over the step lags by half of it,
            // 0.14 deg of heading at 0.5 rad/s).
            let (a, b) = (imu_at(i), imu_at((i + 1).min(n - 1)));
            let gps_fresh =
                i == 0 || lat[i] != lat[i - 1] || lon[i] != lon[i - 1] || alt[i] != alt[i - 1];
            Sample {
                gps_fresh,
                imu: Imu {
                    f: (a.f + b.f) * 0.5,
                    w: (a.w + b.w) * 0.5,
                },
                dt,
                gps: [x, y, z],
                lean: lean[i].to_radians(),
                wheel: [v_f[i] / 3.6, v_r[i] / 3.6],
                joints: Joints {
                    q: [swing[i], steer[i], fork[i]],
                    rate: [rs[i], rd[i], rf[i]],
                },
            }
        })
        .collect();
    let fixes = samples.iter().filter(|s| s.gps_fresh).count();
    let hz = fixes as f64 / (t[n - 1] - t[0]).max(dt);
    if hz < MIN_GPS_HZ {
        return Err(ReconstructError::GpsRate { hz });
    }
    let g = m.params().g;
    let (states, p, innovations) = filter::smooth(&samples, tuning, g);
    for (k, sensor) in [(0, "GPS east"), (1, "GPS north"), (3, "lean")] {
        if innovations[k].nis > NIS_LIMIT {
            return Err(ReconstructError::Inconsistent {
                sensor,
                nis: innovations[k].nis,
            });
        }
    }
    let last = states[n - 1];
    let sd = |k: usize| p[(k, k)].max(0.0).sqrt();
    let est = |value: f64, k: usize, unit: f64| Estimate {
        value: value * unit,
        sd: sd(k) * unit,
    };
    let deg = 180.0 / std::f64::consts::PI;
    // Per sample: the heading, C1's velocity along and across it, and
    // each wheel's axle speed along its rolling direction on steady samples
    // (little drive or brake slip), for the wheel scales.
    let per_sample: Vec<(f64, [f64; 2], [Option<f64>; 2])> = states
        .par_iter()
        .zip(samples.par_iter())
        .map(|(x, s)| {
            let l = measure::levers(m, &x.q, &s.joints, &(s.imu.w - x.b_g));
            let v = x.v - l.imu;
            let steady = (s.imu.f.x - x.b_a.x).abs() < STEADY_ACCELERATION;
            let ratio = [0, 1].map(|w| {
                let along = (v + l.axle[w]).dot(&l.roll[w]);
                (steady && along > STEADY_SPEED).then(|| s.wheel[w] / along)
            });
            let fwd = x.q * Vector3::x();
            let psi = fwd.y.atan2(fwd.x);
            let (c, si) = (psi.cos(), psi.sin());
            (psi, [v.x * c + v.y * si, -v.x * si + v.y * c], ratio)
        })
        .collect();
    let mut heading: Vec<f64> = per_sample.iter().map(|p| p.0).collect();
    let v_c1: Vec<[f64; 2]> = per_sample.iter().map(|p| p.1).collect();
    let mut ratio = [[0.0f64; 3]; 2];
    for (_, _, r) in &per_sample {
        for w in 0..2 {
            if let Some(r) = r[w] {
                ratio[w][0] += r;
                ratio[w][1] += r * r;
                ratio[w][2] += 1.0;
            }
        }
    }
    crate::prep::unwrap(&mut heading);
    Ok(Reconstruction {
        acc_zero: [0, 1, 2].map(|k| est(last.b_a[k], ins::BA + k, 1.0)),
        rate_zero: [0, 1, 2].map(|k| est(last.b_g[k], ins::BG + k, deg)),
        lean_zero: est(last.b_lean, ins::BL, deg),
        wheel_scale: ratio.map(|[sum, sum2, count]| {
            let c = count.max(1.0);
            let mean = sum / c;
            Estimate {
                value: mean,
                sd: (sum2 / c - mean * mean).max(0.0).sqrt(),
            }
        }),
        innovations,
        heading,
        v_c1,
    })
}

impl Reconstruction {
    /// The standard deviation of `channel`'s estimated zero, in its logger
    /// unit (`None`: not a channel whose zero this estimates).
    pub fn zero_sd(&self, channel: &str) -> Option<f64> {
        Some(match channel {
            "IMU_AccX" => self.acc_zero[0].sd,
            "IMU_AccY" => self.acc_zero[1].sd,
            "IMU_AccZ" => self.acc_zero[2].sd,
            "IMU_RateX" => self.rate_zero[0].sd,
            "IMU_RateY" => self.rate_zero[1].sd,
            "IMU_RateZ" => self.rate_zero[2].sd,
            "aLean" => self.lean_zero.sd,
            _ => return None,
        })
    }

    /// `tel` with the zeros taken off the IMU and lean channels and C1's
    /// horizontal velocity added as `vC1_Fwd`, `vC1_Lat` (m/s); a copy,
    /// the user's data stay as read.
    pub fn apply(&self, tel: &Telemetry) -> Telemetry {
        let mut out = tel.clone();
        let mut shift = |name: &str, by: f64| {
            if let Some(k) = out.names.iter().position(|c| c == name) {
                for v in out.columns[k].iter_mut() {
                    *v -= by;
                }
            }
        };
        for (k, c) in ["IMU_AccX", "IMU_AccY", "IMU_AccZ"].iter().enumerate() {
            shift(c, self.acc_zero[k].value);
        }
        for (k, c) in ["IMU_RateX", "IMU_RateY", "IMU_RateZ"].iter().enumerate() {
            shift(c, self.rate_zero[k].value);
        }
        shift("aLean", self.lean_zero.value);
        for (name, k) in [("vC1_Fwd", 0), ("vC1_Lat", 1)] {
            out.names.push(name.into());
            out.units.push("m/s".into());
            out.columns.push(self.v_c1.iter().map(|v| v[k]).collect());
        }
        out
    }
}
