//! One time base for every channel: rows sharing a timestamp merged, time
//! that goes back refused, gaps refused with their line, and irregular or
//! multi-rate samples interpolated onto a uniform grid. Thresholds are in
//! seconds or in sampling steps, never in rows, so a 10 Hz and a 500 Hz log
//! of the same ride are treated alike.

use crate::table::TelemetryError;

/// A step longer than this many median steps ...
pub const GAP_STEPS: f64 = 5.0;
/// ... and longer than this (s) is a gap: interpolating across it would
/// invent the ride.
pub const GAP_MIN_S: f64 = 0.1;
/// Steps within this fraction of the median step count as uniform (the
/// samples are kept as they are).
pub const UNIFORM_TOLERANCE: f64 = 0.01;

/// How a channel is carried between samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// A physical signal: linear.
    Linear,
    /// A counter or an id (lap, track section): the last sample holds.
    Hold,
    /// Rises linearly and resets (the lap time): linear, except across a
    /// reset, where the last sample holds.
    Sawtooth,
}

/// How channel `name` is interpolated.
pub fn interpolation(name: &str) -> Interpolation {
    match name {
        "NLap" | "X2_Pub_LastID" => Interpolation::Hold,
        "NTime" => Interpolation::Sawtooth,
        _ => Interpolation::Linear,
    }
}

/// `v` sampled at `t` (increasing), at the times `grid` (increasing,
/// within `t`'s span; outside it the end values hold).
pub fn onto(t: &[f64], v: &[f64], grid: &[f64], how: Interpolation) -> Vec<f64> {
    if t.is_empty() {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(grid.len());
    let mut j = 0;
    for &g in grid {
        while j + 2 < t.len() && t[j + 1] <= g {
            j += 1;
        }
        if t.len() < 2 || g <= t[j] {
            out.push(v[j.min(v.len() - 1)]);
            continue;
        }
        let (t0, t1, v0, v1) = (t[j], t[j + 1], v[j], v[j + 1]);
        if g >= t1 {
            out.push(v1);
            continue;
        }
        let linear = match how {
            Interpolation::Linear => true,
            Interpolation::Hold => false,
            Interpolation::Sawtooth => v1 >= v0,
        };
        out.push(if linear {
            v0 + (v1 - v0) * (g - t0) / (t1 - t0)
        } else {
            v0
        });
    }
    out
}

/// A uniform grid at `rate` Hz from `t0` to `t1` (inclusive within a
/// millionth of a step): `t0 + k / rate`.
pub fn grid(t0: f64, t1: f64, rate: f64) -> Vec<f64> {
    let n = ((t1 - t0) * rate + 1e-6).floor() as usize + 1;
    (0..n).map(|k| t0 + k as f64 / rate).collect()
}

/// Puts `columns` (channel `names`, time in column `time`; `lines` the file
/// line of each row) on one uniform time base; returns what it did, in
/// words, for the user.
pub(crate) fn regularise(
    names: &[&str],
    columns: &mut [Vec<f64>],
    time: usize,
    lines: &[u64],
    file: &str,
) -> Result<Vec<String>, TelemetryError> {
    let mut notes = Vec::new();
    let t = &columns[time];
    if let Some(i) = t.windows(2).position(|w| w[1] < w[0]) {
        return Err(TelemetryError::Time {
            file: file.into(),
            line: lines[i + 1],
            t: t[i + 1],
            t_prev: t[i],
        });
    }
    // The file lines are copied only when rows are merged.
    let mut lines = std::borrow::Cow::Borrowed(lines);
    let duplicates = t.windows(2).filter(|w| w[1] == w[0]).count();
    if duplicates > 0 {
        merge_duplicates(names, columns, time, lines.to_mut());
        notes.push(format!(
            "{duplicates} rows repeat the time of the row before: merged (values averaged, counters take the last)"
        ));
    }
    let t = &columns[time];
    let steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let Some(step) = median(&steps) else {
        return Ok(notes);
    };
    if let Some(i) = steps
        .iter()
        .position(|&s| s > GAP_STEPS * step && s > GAP_MIN_S)
    {
        return Err(TelemetryError::Gap {
            file: file.into(),
            line: lines[i + 1],
            dt: steps[i],
            t_prev: t[i],
            step,
        });
    }
    let (lo, hi) = steps
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &s| (a.min(s), b.max(s)));
    if hi - step <= UNIFORM_TOLERANCE * step && step - lo <= UNIFORM_TOLERANCE * step {
        return Ok(notes);
    }
    let rate = (1.0 / step).round().max(1.0);
    let g = grid(t[0], t[t.len() - 1], rate);
    let src = columns[time].clone();
    for (k, c) in columns.iter_mut().enumerate() {
        *c = if k == time {
            g.clone()
        } else {
            onto(&src, c, &g, interpolation(names[k]))
        };
    }
    notes.push(format!(
        "time steps from {lo:.4} to {hi:.4} s: resampled onto one uniform base of {rate} Hz"
    ));
    Ok(notes)
}

/// Median of `x` (`None` when empty).
pub(crate) fn median(x: &[f64]) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let mut s = x.to_vec();
    let k = s.len() / 2;
    Some(*s.select_nth_unstable_by(k, f64::total_cmp).1)
}

/// Rows with the time of the row before become one: the mean of a
/// physical channel, the last value of a counter.
fn merge_duplicates(names: &[&str], columns: &mut [Vec<f64>], time: usize, lines: &mut Vec<u64>) {
    let t = columns[time].clone();
    let n = t.len();
    let mut runs = Vec::new();
    let mut a = 0;
    while a < n {
        let mut b = a + 1;
        while b < n && t[b] == t[a] {
            b += 1;
        }
        runs.push((a, b));
        a = b;
    }
    for (k, c) in columns.iter_mut().enumerate() {
        let hold = k != time && interpolation(names[k]) != Interpolation::Linear;
        *c = runs
            .iter()
            .map(|&(a, b)| {
                if hold {
                    c[b - 1]
                } else {
                    c[a..b].iter().sum::<f64>() / (b - a) as f64
                }
            })
            .collect();
    }
    *lines = runs.iter().map(|&(a, _)| lines[a]).collect();
}

/// The times of `t` at which the lap counter `lap` steps (a lap's start).
pub fn lap_steps(t: &[f64], lap: &[f64]) -> Vec<f64> {
    (1..t.len().min(lap.len()))
        .filter(|&i| lap[i] != lap[i - 1])
        .map(|i| t[i])
        .collect()
}

/// Lap number and time into the lap at each time of `t`.
pub fn laps_from_beacons(t: &[f64], beacons: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let t0 = t.first().copied().unwrap_or(0.0);
    let mut lap = Vec::with_capacity(t.len());
    let mut lap_time = Vec::with_capacity(t.len());
    for &x in t {
        let k = beacons.partition_point(|&b| b <= x);
        let start = if k == 0 { t0 } else { beacons[k - 1] };
        lap.push((k + 1) as f64);
        lap_time.push(x - start);
    }
    (lap, lap_time)
}
