//! The analysis rate: the identification's smoothing windows, segment
//! lengths and sample counts are set for 100 Hz (the thesis' logger), so a
//! log at any other rate is put on a 100 Hz grid first, and every window
//! then has the same length in seconds at every log rate. Faster logs are
//! averaged over each 10 ms step (an anti-alias box filter: their extra
//! samples lower the noise instead of aliasing it), slower ones
//! interpolated linearly; counters hold their last value.

use std::borrow::Cow;

use telemetry::Telemetry;
use telemetry::timebase::{Interpolation, grid, interpolation, onto};

/// The rate the identification analyses at, Hz.
pub const ANALYSIS_RATE: f64 = 100.0;

/// `tel` on the analysis rate's grid (unchanged, not copied, when it is
/// already at 100 Hz within 0.1 %), with a note of what was done.
pub fn at_analysis_rate(tel: &Telemetry) -> (Cow<'_, Telemetry>, Option<String>) {
    let Some(t) = tel.column("Time").filter(|t| t.len() >= 2) else {
        return (Cow::Borrowed(tel), None);
    };
    let rate = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
    if (rate / ANALYSIS_RATE - 1.0).abs() < 1e-3 {
        return (Cow::Borrowed(tel), None);
    }
    let g = grid(t[0], t[t.len() - 1], ANALYSIS_RATE);
    let columns = tel
        .names
        .iter()
        .zip(&tel.columns)
        .map(|(name, c)| {
            if name == "Time" {
                return g.clone();
            }
            let how = interpolation(name);
            if rate > ANALYSIS_RATE && how == Interpolation::Linear {
                box_average(t, c, &g, 0.5 / ANALYSIS_RATE)
            } else {
                onto(t, c, &g, how)
            }
        })
        .collect();
    let note = format!(
        "logged at {rate:.1} Hz: {} onto the analysis rate of {ANALYSIS_RATE} Hz",
        if rate > ANALYSIS_RATE {
            "averaged"
        } else {
            "interpolated"
        }
    );
    (
        Cow::Owned(Telemetry {
            names: tel.names.clone(),
            units: tel.units.clone(),
            columns,
        }),
        Some(note),
    )
}

/// The mean of the samples of `v` (at `t`) within `half` of each grid time
/// (at least the nearest sample).
fn box_average(t: &[f64], v: &[f64], grid: &[f64], half: f64) -> Vec<f64> {
    let (mut lo, mut hi) = (0, 0);
    let mut out = Vec::with_capacity(grid.len());
    for &g in grid {
        // The window [g - half, g + half) slides forward over the samples
        // (a few per window: summed afresh, no running sum to drift).
        while hi < t.len() && t[hi] < g + half {
            hi += 1;
        }
        while lo < hi && t[lo] < g - half {
            lo += 1;
        }
        if hi > lo {
            out.push(v[lo..hi].iter().sum::<f64>() / (hi - lo) as f64);
        } else {
            out.push(onto(t, v, &[g], Interpolation::Linear)[0]);
        }
    }
    out
}
