//! Plausibility gates on a whole file, before anything is fitted: the
//! checks a race engineer makes by eye on a new logger's data, made by
//! the tool. Each channel's values were already checked one by one against
//! physical limits at import; these look at the file as a whole, where a
//! wrong unit or a wrong channel shows: wheel speeds against the GPS speed,
//! the wheel revolutions' implied rolling radius, the lean against the lean
//! the GPS path needs, the vertical acceleration against gravity, the yaw
//! rate against the GPS course rate, the lap counter's steps against lap
//! durations and lengths, and channels that never change. Every window is
//! in seconds, so the gates read a 10 Hz and a 500 Hz log alike.

use std::fmt;

use crate::Telemetry;
use crate::gps_track::GpsTrack;
use crate::timebase::median;

/// How bad a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The identification would be garbage: refuse (unless forced).
    Error,
    /// Worth knowing; the identification goes on.
    Warning,
}

/// One gate's finding.
#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    /// Error or warning.
    pub severity: Severity,
    /// The channel it is about.
    pub channel: String,
    /// What is wrong and what it looks like.
    pub message: String,
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.channel, self.message)
    }
}

/// GPS speeds below this (m/s) are not compared (pit lane, GPS noise).
pub const GPS_MIN_SPEED: f64 = 15.0;
/// Wheel speed over GPS speed outside this band is a wrong unit or radius.
pub const WHEEL_GPS_RATIO: (f64, f64) = (0.85, 1.15);
/// Rolling radii (m) a motorcycle tyre can have.
pub const ROLLING_RADIUS: (f64, f64) = (0.2, 0.4);
/// A lap shorter than this (s) means the lap counter is not one.
pub const LAP_MIN_S: f64 = 20.0;
/// A lap's mean speed (m/s) outside this is a wrong counter or GPS.
pub const LAP_SPEED: (f64, f64) = (5.0, 100.0);
/// Standard gravity (m/s^2).
const G: f64 = 9.80665;

/// Channels that may stay constant in a ride (rear brake unused, no
/// steering sensor): a warning, not an error.
const MAY_BE_CONSTANT: [&str; 2] = ["pBrakeR", "aSteer"];
/// Channels that are constant by nature or are counters.
const NOT_CHECKED: [&str; 7] = [
    "Time",
    "NTime",
    "NLap",
    "X2_Pub_LastID",
    "TPMS_FrontPres",
    "TPMS_RearPres",
    "TEng",
];

/// All findings on `tel` (channels in their bike-aim units), errors first.
pub fn check(tel: &Telemetry) -> Vec<Finding> {
    let mut out = Vec::new();
    constants(tel, &mut out);
    let path = GpsTrack::of(tel);
    if let Some(path) = &path {
        wheel_speeds(tel, path, &mut out);
        lean(tel, path, &mut out);
        yaw_rate(tel, path, &mut out);
        laps(tel, path, &mut out);
    }
    wheel_radius(tel, path.as_ref(), &mut out);
    gravity(tel, &mut out);
    out.sort_by_key(|f| f.severity != Severity::Error);
    out
}

fn error(channel: &str, message: String) -> Finding {
    Finding {
        severity: Severity::Error,
        channel: channel.into(),
        message,
    }
}

/// The `q`-quantile of the absolute values of `x`.
fn abs_quantile(x: impl Iterator<Item = f64>, q: f64) -> Option<f64> {
    let mut v: Vec<f64> = x.map(f64::abs).collect();
    if v.is_empty() {
        return None;
    }
    let i = ((v.len() as f64 - 1.0) * q).round() as usize;
    Some(*v.select_nth_unstable_by(i, f64::total_cmp).1)
}

fn constants(tel: &Telemetry, out: &mut Vec<Finding>) {
    for (name, col) in tel.names.iter().zip(&tel.columns) {
        if NOT_CHECKED.contains(&name.as_str()) || col.len() < 2 {
            continue;
        }
        if col.iter().all(|&x| x == col[0]) {
            let unit = tel.units[tel.names.iter().position(|n| n == name).unwrap_or(0)].as_str();
            out.push(Finding {
                severity: if MAY_BE_CONSTANT.contains(&name.as_str()) {
                    Severity::Warning
                } else {
                    Severity::Error
                },
                channel: name.clone(),
                message: format!(
                    "constant at {} {unit} over the whole file: a placeholder or a dead sensor",
                    col[0]
                ),
            });
        }
    }
}

/// The samples of `path` at speed, as (index, index): the track has a
/// value at every sample.
fn fast(path: &GpsTrack) -> impl Iterator<Item = (usize, usize)> + '_ {
    (0..path.speed.len())
        .filter(|&i| path.speed[i] > GPS_MIN_SPEED)
        .map(|i| (i, i))
}

fn wheel_speeds(tel: &Telemetry, path: &GpsTrack, out: &mut Vec<Finding>) {
    for name in ["vWhF", "vWhR"] {
        let Some(v) = tel.column(name) else { continue };
        let ratios: Vec<f64> = fast(path)
            .map(|(j, i)| v[i] / 3.6 / path.speed[j])
            .collect();
        let Some(r) = median(&ratios) else { continue };
        if !(WHEEL_GPS_RATIO.0..=WHEEL_GPS_RATIO.1).contains(&r) {
            let hint = match r {
                r if (r * 3.6 - 1.0).abs() < 0.15 => "m/s under a km/h unit?",
                r if (r / 3.6 - 1.0).abs() < 0.15 => "km/h values under an m/s unit?",
                r if (r * 1.609_344 - 1.0).abs() < 0.1 => "mph under a km/h unit?",
                _ => {
                    "the wrong unit, or a wheel-speed sensor set up with the wrong rolling radius?"
                }
            };
            out.push(error(
                name,
                format!(
                    "reads {r:.3} times the GPS speed (median over {} samples above {GPS_MIN_SPEED} m/s): {hint}",
                    ratios.len()
                ),
            ));
        }
    }
}

/// The rolling radius the wheel revolutions imply: against the GPS speed
/// when there is one (independent of the wheel-speed channels), else
/// against the wheel's own speed channel.
fn wheel_radius(tel: &Telemetry, path: Option<&GpsTrack>, out: &mut Vec<Finding>) {
    for (revs, speed) in [("cWheelFn", "vWhF"), ("cWheelRn", "vWhR")] {
        let Some(n) = tel.column(revs) else { continue };
        let (radii, against): (Vec<f64>, &str) = match (path, tel.column(speed)) {
            (Some(p), _) => (
                fast(p)
                    .map(|(j, i)| p.speed[j] / (std::f64::consts::TAU * n[i]))
                    .collect(),
                "the GPS speed",
            ),
            (None, Some(v)) => (
                n.iter()
                    .zip(v)
                    .filter(|&(_, &v)| v / 3.6 > GPS_MIN_SPEED)
                    .map(|(&n, &v)| v / 3.6 / (std::f64::consts::TAU * n))
                    .collect(),
                speed,
            ),
            (None, None) => continue,
        };
        let Some(r) = median(&radii) else { continue };
        if !(ROLLING_RADIUS.0..=ROLLING_RADIUS.1).contains(&r) {
            out.push(error(
                revs,
                format!(
                    "with {against} implies a rolling radius of {r:.3} m (a tyre has {} to {} m): revolutions in another unit (per minute?) or another wheel?",
                    ROLLING_RADIUS.0, ROLLING_RADIUS.1
                ),
            ));
        }
    }
}

fn lean(tel: &Telemetry, path: &GpsTrack, out: &mut Vec<Finding>) {
    let Some(lean) = tel.column("aLean") else {
        return;
    };
    // The lean a steady turn needs: tan(lean) = v * course rate / g.
    let need = abs_quantile(
        fast(path).map(|(j, _)| {
            (path.speed[j] * path.course_rate[j] / G)
                .atan()
                .to_degrees()
        }),
        0.95,
    );
    let have = abs_quantile(fast(path).map(|(_, i)| lean[i]), 0.95);
    if let (Some(need), Some(have)) = (need, have)
        && need > 15.0
        && !(0.4 * need..=2.5 * need).contains(&have)
    {
        let hint = if have < 0.1 * need {
            "radians under a deg unit?"
        } else {
            "another channel, or the wrong unit?"
        };
        out.push(error(
            "aLean",
            format!(
                "reaches {have:.2} deg (95th percentile at speed) where the GPS path needs {need:.0} deg: {hint}"
            ),
        ));
    }
}

fn yaw_rate(tel: &Telemetry, path: &GpsTrack, out: &mut Vec<Finding>) {
    let Some(rate) = tel.column("IMU_RateZ") else {
        return;
    };
    let need = abs_quantile(
        fast(path).map(|(j, _)| path.course_rate[j].to_degrees()),
        0.95,
    );
    let have = abs_quantile(fast(path).map(|(_, i)| rate[i]), 0.95);
    // The chassis' z rate is the course rate times the cosine of the lean,
    // so well below it at full lean, never far above.
    if let (Some(need), Some(have)) = (need, have)
        && need > 5.0
        && !(0.2 * need..=3.0 * need).contains(&have)
    {
        out.push(error(
            "IMU_RateZ",
            format!(
                "reaches {have:.2} deg/s (95th percentile at speed) where the GPS course turns at {need:.1} deg/s: {}",
                if have < 0.05 * need { "rad/s under a deg/s unit?" } else { "another axis or unit?" }
            ),
        ));
    }
}

fn gravity(tel: &Telemetry, out: &mut Vec<Finding>) {
    let Some(az) = tel.column("IMU_AccZ") else {
        return;
    };
    let mean = az.iter().sum::<f64>() / az.len().max(1) as f64;
    // Over a ride the vertical acceleration averages about g (more in
    // turns: g / cos(lean) at full lean).
    if !(0.7 * G..=1.6 * G).contains(&mean) {
        let hint = if (mean - 1.0).abs() < 0.3 {
            "G under an m/s^2 unit?"
        } else if (mean + G).abs() < 0.3 * G {
            "the axis points down (sign)?"
        } else {
            "another axis or unit?"
        };
        out.push(error(
            "IMU_AccZ",
            format!("averages {mean:.3} m/s^2 over the file where gravity alone gives {G}: {hint}"),
        ));
    }
}

fn laps(tel: &Telemetry, path: &GpsTrack, out: &mut Vec<Finding>) {
    let (Some(t), Some(lap)) = (tel.column("Time"), tel.column("NLap")) else {
        return;
    };
    let steps: Vec<usize> = (1..lap.len()).filter(|&i| lap[i] != lap[i - 1]).collect();
    if steps.len() < 2 {
        return;
    }
    let durations: Vec<f64> = steps.windows(2).map(|w| t[w[1]] - t[w[0]]).collect();
    let lengths: Vec<f64> = steps
        .windows(2)
        .map(|w| path.distance[w[1]] - path.distance[w[0]])
        .collect();
    let (Some(d), Some(l)) = (median(&durations), median(&lengths)) else {
        return;
    };
    let rows = (steps[steps.len() - 1] - steps[0]) as f64 / (steps.len() - 1) as f64;
    if d < LAP_MIN_S {
        out.push(error(
            "NLap",
            format!(
                "steps every {d:.2} s ({rows:.0} rows, {l:.0} m of GPS track) over {} steps: not a lap counter?",
                steps.len()
            ),
        ));
    } else if !(LAP_SPEED.0..=LAP_SPEED.1).contains(&(l / d)) {
        out.push(error(
            "NLap",
            format!(
                "laps of {d:.1} s over {l:.0} m of GPS track ({:.1} m/s): the lap counter and the GPS disagree",
                l / d
            ),
        ));
    }
}
