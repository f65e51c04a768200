//! Sensor zero errors estimated from the data, as a team zeroes sensors on
//! the straights: where the bike runs upright and straight (|lean| < 3
//! deg, course rate below 0.01-0.02 rad/s: [`Straight`]), what some
//! channels must read is known, and the mean of what they read beyond it
//! is their zero. Two are estimated and taken off before the identification:
//!
//! - the steering angle aSteer: a symmetric bike runs straight with zero
//!   mean steer. The simulated one, with exact sensors, reads +0.005 deg on
//!   Sepang's straights and -0.037 deg on Catalunya's: the limit of the
//!   method. Each 0.1 deg of zero turns the front tyre's slip angle by as
//!   much, ~20 N of front lateral force and a few thousandths of c_yaw;
//! - the vertical accelerometer IMU_AccZ: the specific force the chassis
//!   must feel follows from the wheel-speed derivative along the course,
//!   the closure's vertical acceleration and the attitude. Each 0.05 m/s^2
//!   of zero is 12 N of vertical force, 0.013 of c_L at 40 m/s. Only on a
//!   level circuit: crests and dips on the straights read as zero error.
//!
//! Left: the lean angle (the balance lean atan(v psi_dot / g) on the
//! straights differs from the simulated bike's by 0.39 deg with exact
//! sensors, more than the zeros), the lateral accelerometer (its expected
//! reading g sin(lean) carries the lean zero to first order) and the
//! longitudinal one (the wheel-speed derivative gives the chassis's
//! longitudinal specific force only to ~0.1 m/s^2).

use generated::racebike::Model;
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use crate::prep::{Prepared, WINDOW_HALF, unwrap};
use crate::smooth::savitzky_golay;
use telemetry::Telemetry;

/// One estimated zero error.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Estimate {
    /// The zero error in the channel's logger unit (taken off its readings).
    pub value: f64,
    /// Straight-line samples it was estimated on (0: not estimated).
    pub samples: usize,
    /// Why it was not estimated, when it was not.
    pub not_estimated: Option<String>,
}

impl Estimate {
    /// Not estimated, for the reason `why`.
    pub fn skipped_because(why: &str) -> Estimate {
        Estimate::skipped(why.into())
    }

    fn skipped(why: String) -> Estimate {
        Estimate {
            not_estimated: Some(why),
            ..Default::default()
        }
    }

    /// The mean of `sum` over `count` samples, or skipped with too few.
    fn mean(sum: f64, count: usize) -> Estimate {
        if count < MIN_SAMPLES {
            return Estimate::skipped(format!(
                "{count} straight-line samples, fewer than {MIN_SAMPLES}"
            ));
        }
        Estimate {
            value: sum / count as f64,
            samples: count,
            not_estimated: None,
        }
    }
}

/// The zero errors estimated from the data and taken off.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SensorZeros {
    /// Steering angle aSteer, deg.
    pub a_steer: Estimate,
    /// Vertical accelerometer IMU_AccZ, m/s^2.
    pub imu_acc_z: Estimate,
}

/// Fewest straight-line samples (2 s at 100 Hz) for an estimate.
pub const MIN_SAMPLES: usize = 200;

/// Largest rise of the smoothed GPS altitude over the data (8 s windows)
/// for which the circuit counts as level, m.
pub const LEVEL_RISE: f64 = 2.0;

/// Course (unwrapped yaw of the prepared attitude) and attitude per sample.
fn course_and_attitude(prepared: &[Prepared]) -> (Vec<f64>, Vec<UnitQuaternion<f64>>) {
    let attitude: Vec<UnitQuaternion<f64>> = prepared.iter().map(|p| p.state.attitude()).collect();
    let mut course: Vec<f64> = attitude.iter().map(|q| q.euler_angles().2).collect();
    unwrap(&mut course);
    (course, attitude)
}

/// What counts as a straight: upright, not rolling, hardly turning, fast.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Straight {
    /// Largest |lean|, rad.
    pub lean: f64,
    /// Largest |roll rate|, rad/s.
    pub roll_rate: f64,
    /// Largest |course rate|, rad/s.
    pub course_rate: f64,
    /// Least speed, m/s.
    pub speed: f64,
}

/// The steering angle's straights: also not rolling (the ends of corner
/// exits, where the rider steers the bike up, bias the steer), hardly
/// turning and fast (slower, or in gentle curves, the steer of the curve
/// itself reaches hundredths of a degree). Sepang seeds 1-4: estimates
/// within 0.003-0.006 deg of the offsets (0.02-0.044 with the
/// accelerometer's straights).
pub const STEER_STRAIGHT: Straight = Straight {
    lean: 3.0 * std::f64::consts::PI / 180.0,
    roll_rate: 0.05,
    course_rate: 0.01,
    speed: 30.0,
};

/// The vertical accelerometer's straights: wider, for more samples (with
/// the steering angle's the estimate is off by up to 0.016 m/s^2 instead
/// of 0.009).
pub const ACCELEROMETER_STRAIGHT: Straight = Straight {
    lean: 3.0 * std::f64::consts::PI / 180.0,
    roll_rate: f64::INFINITY,
    course_rate: 0.02,
    speed: 20.0,
};

/// Indices of the samples of `prepared` on a straight by `limits`.
pub fn straights(prepared: &[Prepared], course: &[f64], limits: &Straight) -> Vec<usize> {
    let n = prepared.len();
    if n < 3 {
        return Vec::new();
    }
    let dt = (prepared[n - 1].t - prepared[0].t) / (n - 1) as f64;
    (1..n - 1)
        .filter(|&i| {
            let p = &prepared[i];
            let course_rate = (course[i + 1] - course[i - 1]) / (2.0 * dt);
            p.lean.abs() < limits.lean
                && p.state.z[3].abs() < limits.roll_rate
                && course_rate.abs() < limits.course_rate
                && p.v > limits.speed
        })
        .collect()
}

/// The steering angle's zero, deg: the mean aSteer of `tel` over the
/// straights of its preparation `prepared`.
pub fn steering(tel: &Telemetry, prepared: &[Prepared]) -> Estimate {
    let Some(steer) = tel.column("aSteer").filter(|c| c.len() == prepared.len()) else {
        return Estimate::skipped("aSteer missing or of another length".into());
    };
    let (course, _) = course_and_attitude(prepared);
    let on = straights(prepared, &course, &STEER_STRAIGHT);
    Estimate::mean(on.iter().map(|&i| steer[i]).sum(), on.len())
}

/// The vertical accelerometer's zero, m/s^2, on the straights of
/// `prepared` (prepared with the tyres' deflection: the undeformed
/// closure's pitch error under acceleration, ~0.3 deg, would read as
/// 0.03 m/s^2 of zero). A lean error changes the expected reading only in
/// second order (cos 0.3 deg = 1 - 1.4e-5). Not estimated on a circuit
/// whose GPS altitude rises by more than [`LEVEL_RISE`]: Sepang with +-5 m
/// and +-8 m of elevation (three crests per lap, exact sensors) read
/// -0.010 and -0.025 m/s^2 against the level road's estimate, and the GPS
/// altitude (1 m noise) cannot supply the road's curvature to the few
/// hundredths needed.
pub fn accelerometer_z(tel: &Telemetry, prepared: &[Prepared], m: &Model) -> Estimate {
    let n = prepared.len();
    let (Some(f_z), Some(alt)) = (tel.column("IMU_AccZ"), tel.column("GPS_Altitude")) else {
        return Estimate::skipped("IMU_AccZ or GPS_Altitude missing".into());
    };
    if n < 2 * WINDOW_HALF + 1 || f_z.len() != n || alt.len() != n {
        return Estimate::skipped("too few samples".into());
    }
    let dt = (prepared[n - 1].t - prepared[0].t) / (n - 1) as f64;
    let smooth = savitzky_golay(alt, dt, (4.0 / dt).round() as usize, 2).value;
    let (lo, hi) = smooth
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| {
            (a.min(h), b.max(h))
        });
    if hi - lo > LEVEL_RISE {
        return Estimate::skipped(format!(
            "the circuit is not level (the GPS altitude rises by {:.1} m, more than {LEVEL_RISE} m): crests and dips would read as zero error",
            hi - lo
        ));
    }
    let z_c: Vec<f64> = prepared.iter().map(|p| p.state.y[2]).collect();
    let z_ddot = savitzky_golay(&z_c, dt, WINDOW_HALF, 3).d2;
    let (course, attitude) = course_and_attitude(prepared);
    let g = m.params().g;
    let on = straights(prepared, &course, &ACCELEROMETER_STRAIGHT);
    let sum: f64 = on
        .iter()
        .map(|&i| {
            let heading = Vector3::new(course[i].cos(), course[i].sin(), 0.0);
            let a = heading * prepared[i].a + Vector3::new(0.0, 0.0, z_ddot[i] + g);
            f_z[i] - (attitude[i].inverse() * a).z
        })
        .sum();
    Estimate::mean(sum, on.len())
}

/// `tel` with the steering angle's zero taken off aSteer (a copy; `tel`
/// itself is the user's data and stays as read).
pub fn without_steering_zero(tel: &Telemetry, zero: &Estimate) -> Telemetry {
    let mut out = tel.clone();
    if let Some(k) = out.names.iter().position(|n| n == "aSteer") {
        for v in out.columns[k].iter_mut() {
            *v -= zero.value;
        }
    }
    out
}

/// Takes the vertical accelerometer's zero off the prepared C1
/// accelerations (they are linear in the specific force: the zero acts
/// along the chassis z axis).
pub fn take_off_accelerometer_z(prepared: &mut [Prepared], zero: &Estimate) {
    for p in prepared.iter_mut() {
        let d = p.state.attitude() * Vector3::new(0.0, 0.0, zero.value);
        for k in 0..3 {
            p.zdot[k] -= d[k];
        }
    }
}
