//! The representative lap of a race (thesis Sec. 5.2, Figs. 5.4-5.6): the
//! race is cut into laps at the top-speed peaks, each lap into
//! longitudinal segments at the local speed extrema; laps whose segment
//! count differs from the usual one, and laps with a wheelie, are left
//! out (and listed); every channel is averaged over the remaining laps in
//! normalised segment time. The identification runs on the result: the
//! lap-to-lap scatter and the sensors' white noise average out.

use rayon::prelude::*;

use crate::analysis::{average_laps, extrema, has_wheelie, top_speed_peaks};
use telemetry::Telemetry;

/// Prominence of the speed extrema that delimit segments, km/h.
pub const SEGMENT_PROMINENCE_KMH: f64 = 15.0;

/// Front wheel this much slower than the rear for 0.2 s is a wheelie: above
/// the drive slip of the straights (up to ~10 %) and the front's braking
/// slip, which would otherwise read as wheelies in every lap.
pub const WHEELIE_RATIO: f64 = 0.2;

/// How the representative lap was made.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Averaging {
    /// Laps (lap-counter value of the lap's first sample) averaged.
    pub laps_used: Vec<u32>,
    /// Laps left out, with why.
    pub laps_left_out: Vec<(u32, String)>,
    /// Segments per lap.
    pub segments: usize,
    /// The averaged laps' segments as sample ranges of the input, to average
    /// other channels (e.g. a simulator's truth) the same way.
    #[serde(skip)]
    pub ranges: Vec<Vec<(usize, usize)>>,
}

/// Why no representative lap can be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum AveragingError {
    /// No complete lap (top-speed peak to top-speed peak) to average.
    #[error("no lap to average: {0}")]
    NoLap(String),
    /// A channel the averaging needs is missing.
    #[error("channel {0} is missing")]
    Missing(String),
}

/// Averages `tel` into a representative lap (time restarting at 0, lap
/// counter 1).
pub fn representative_lap(tel: &Telemetry) -> Result<(Telemetry, Averaging), AveragingError> {
    let col = |n: &str| {
        tel.column(n)
            .ok_or_else(|| AveragingError::Missing(n.into()))
    };
    let (t, v, lap) = (col("Time")?, col("vWhF")?, col("NLap")?);
    let v_rear = col("vWhR").ok();
    let peaks = top_speed_peaks(v, lap);
    if peaks.len() < 2 {
        return Err(AveragingError::NoLap(format!(
            "{} top-speed peak(s); a lap runs from one to the next",
            peaks.len()
        )));
    }
    // Laps from one top-speed peak to the next, with their segments.
    let mut laps: Vec<(u32, Vec<(usize, usize)>)> = Vec::new();
    for w in peaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        let mut cuts = vec![a];
        cuts.extend(
            extrema(&v[a..b], SEGMENT_PROMINENCE_KMH)
                .into_iter()
                .map(|(i, _)| a + i)
                .filter(|&i| i > a + 1 && i + 1 < b),
        );
        cuts.push(b);
        cuts.dedup();
        let segs = cuts.windows(2).map(|c| (c[0], c[1])).collect();
        laps.push((lap[a] as u32, segs));
    }
    // The usual segment count.
    let mut counts: Vec<usize> = laps.iter().map(|l| l.1.len()).collect();
    counts.sort_unstable();
    let usual = counts[counts.len() / 2];
    let mut used = Vec::new();
    let mut left_out = Vec::new();
    let mut kept: Vec<Vec<(usize, usize)>> = Vec::new();
    for (id, segs) in laps {
        if segs.len() != usual {
            left_out.push((id, format!("{} segments, the usual is {usual}", segs.len())));
            continue;
        }
        if let Some(vr) = v_rear {
            let (a, b) = (segs[0].0, segs[segs.len() - 1].1);
            if has_wheelie(&v[a..b], &vr[a..b], WHEELIE_RATIO, 20) {
                left_out.push((
                    id,
                    "wheelie (front wheel 20 % slower than the rear for 0.2 s)".into(),
                ));
                continue;
            }
        }
        used.push(id);
        kept.push(segs);
    }
    if kept.is_empty() {
        let why: Vec<String> = left_out
            .iter()
            .map(|(l, w)| format!("lap {l}: {w}"))
            .collect();
        return Err(AveragingError::NoLap(why.join("; ")));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    // Channel by channel in parallel (each is laps x samples of work).
    let mut columns: Vec<Vec<f64>> = tel
        .names
        .par_iter()
        .zip(&tel.columns)
        .map(|(name, c)| match name.as_str() {
            "Time" | "NTime" | "NLap" => Vec::new(),
            _ => average_laps(c, &kept),
        })
        .collect();
    let n = columns.iter().map(|c| c.len()).max().unwrap_or(0);
    for (name, c) in tel.names.iter().zip(columns.iter_mut()) {
        match name.as_str() {
            "Time" | "NTime" => *c = (0..n).map(|k| k as f64 * dt).collect(),
            "NLap" => *c = vec![1.0; n],
            _ => {}
        }
    }
    Ok((
        Telemetry {
            names: tel.names.clone(),
            units: tel.units.clone(),
            columns,
        },
        Averaging {
            laps_used: used,
            laps_left_out: left_out,
            segments: usual,
            ranges: kept,
        },
    ))
}
