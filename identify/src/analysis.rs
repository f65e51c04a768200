//! Race-data analysis of thesis Sec. 5.2 and 5.4-5.5: laps split at the
//! top-speed peaks, longitudinal segmentation at local speed extrema,
//! wheelie detection, normalised-time averaging of the laps into a
//! representative lap, the path integral, and the chi = dphi/dv groups,
//! lean groups and final AIM criteria.

/// Indices of the local maxima and minima of `v` that stand out by at
/// least `prominence` from the opposite extrema around them, alternating
/// (max, min, max, ...), in time order. A hysteresis scan: an extremum is
/// confirmed when the signal has moved `prominence` away from it.
pub fn extrema(v: &[f64], prominence: f64) -> Vec<(usize, bool)> {
    let mut out = Vec::new();
    if v.is_empty() {
        return out;
    }
    // Direction unknown at the start: track both a running max and min.
    let (mut imax, mut imin) = (0, 0);
    let mut rising: Option<bool> = None;
    for i in 1..v.len() {
        match rising {
            None => {
                if v[i] > v[imax] {
                    imax = i;
                }
                if v[i] < v[imin] {
                    imin = i;
                }
                if v[imax] - v[i] >= prominence && imax > imin {
                    out.push((imax, true));
                    rising = Some(false);
                    imin = i;
                } else if v[i] - v[imin] >= prominence && imin > imax {
                    out.push((imin, false));
                    rising = Some(true);
                    imax = i;
                }
            }
            Some(true) => {
                if v[i] > v[imax] {
                    imax = i;
                } else if v[imax] - v[i] >= prominence {
                    out.push((imax, true));
                    rising = Some(false);
                    imin = i;
                }
            }
            Some(false) => {
                if v[i] < v[imin] {
                    imin = i;
                } else if v[i] - v[imin] >= prominence {
                    out.push((imin, false));
                    rising = Some(true);
                    imax = i;
                }
            }
        }
    }
    out
}

/// Lap boundaries: the index of the top-speed peak of each lap, with laps
/// delimited by the lap counter `lap` (the peak of lap k is the highest
/// speed while the counter reads k).
pub fn top_speed_peaks(v: &[f64], lap: &[f64]) -> Vec<usize> {
    let mut peaks = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let k = lap[i];
        let mut best = i;
        while i < v.len() && lap[i] == k {
            if v[i] > v[best] {
                best = i;
            }
            i += 1;
        }
        peaks.push(best);
    }
    peaks
}

/// Path length by trapezoidal integration of speed (m/s) over time (s).
pub fn path_integral(t: &[f64], v: &[f64]) -> Vec<f64> {
    let mut s = vec![0.0; t.len()];
    for i in 1..t.len() {
        s[i] = s[i - 1] + 0.5 * (v[i] + v[i - 1]) * (t[i] - t[i - 1]);
    }
    s
}

/// True when the front wheel speed falls more than `ratio` below the rear
/// for longer than `min_samples` consecutive samples while accelerating
/// (the front wheel is off the ground, Sec. 5.2).
pub fn has_wheelie(v_front: &[f64], v_rear: &[f64], ratio: f64, min_samples: usize) -> bool {
    let mut run = 0;
    for (f, r) in v_front.iter().zip(v_rear) {
        if *r > 1.0 && (r - f) / r > ratio {
            run += 1;
            if run >= min_samples {
                return true;
            }
        } else {
            run = 0;
        }
    }
    false
}

fn resample(x: &[f64], n: usize) -> Vec<f64> {
    // Linear interpolation of x (uniform in its normalised time) onto n points.
    (0..n)
        .map(|k| {
            let u = if n > 1 {
                k as f64 * (x.len() - 1) as f64 / (n - 1) as f64
            } else {
                0.0
            };
            let i = (u.floor() as usize).min(x.len().saturating_sub(2));
            let f = u - i as f64;
            if x.len() == 1 {
                x[0]
            } else {
                x[i] * (1.0 - f) + x[i + 1] * f
            }
        })
        .collect()
}

/// Averages segments of several laps in normalised segment time: every lap
/// provides the same number of segments (as index ranges into `channel`);
/// segment k of the representative lap has the mean length of segment k
/// and, at each normalised time, the mean of the laps' values (Figs. 5.4-5.6).
pub fn average_laps(channel: &[f64], laps: &[Vec<(usize, usize)>]) -> Vec<f64> {
    let n_seg = laps[0].len();
    let mut out = Vec::new();
    for k in 0..n_seg {
        let len = (laps.iter().map(|l| (l[k].1 - l[k].0) as f64).sum::<f64>() / laps.len() as f64)
            .round() as usize;
        let mut acc = vec![0.0; len.max(1)];
        for l in laps {
            let (a, b) = l[k];
            for (o, v) in acc
                .iter_mut()
                .zip(resample(&channel[a..b.max(a + 1)], len.max(1)))
            {
                *o += v / laps.len() as f64;
            }
        }
        out.extend(acc);
    }
    out
}

/// The floor on |dv/dt| in chi = dphi/dv, m/s^2: where the speed hardly
/// changes the ratio is taken with this acceleration (keeping its sign), so
/// a steady lean gives 0 and a changing one a large chi, as the ratio does.
pub const CHI_MIN_ACCEL: f64 = 1e-3;

/// chi = dphi/dv (rad per m/s, Eq. 5.12) from the time derivatives of lean
/// (rad/s) and speed (m/s^2), with [`CHI_MIN_ACCEL`] as the floor.
pub fn chi_of(dphi_dt: f64, dv_dt: f64) -> f64 {
    if dv_dt.abs() > CHI_MIN_ACCEL {
        dphi_dt / dv_dt
    } else {
        dphi_dt / CHI_MIN_ACCEL.copysign(dv_dt)
    }
}

/// chi (Eq. 5.12, [`chi_of`]) of lean (rad) and speed (m/s) sampled at
/// step `dt`, by central differences of both against time.
pub fn chi(phi: &[f64], v: &[f64], dt: f64) -> Vec<f64> {
    let n = phi.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let h = (b - a) as f64 * dt;
            chi_of((phi[b] - phi[a]) / h, (v[b] - v[a]) / h)
        })
        .collect()
}

/// Chi group of Table 5.2: 'a' (|chi| < 0.3), 'b' (0.3-1), 'c' (> 1).
pub fn chi_group(chi: f64) -> char {
    match chi.abs() {
        c if c < 0.3 => 'a',
        c if c < 1.0 => 'b',
        _ => 'c',
    }
}

/// Lean group of Sec. 5.4: 1 (|phi| < 20 deg), 2 (20-40 deg), 3 (> 40 deg).
pub fn lean_group(phi: f64) -> u8 {
    match phi.abs().to_degrees() {
        d if d < 20.0 => 1,
        d if d < 40.0 => 2,
        _ => 3,
    }
}

/// The final AIM segment's lowest speed, m/s (Sec. 6.5 / Appendix B).
pub const AIM_SEGMENT_SPEED: f64 = 30.0;
/// The final AIM segment's largest |chi|, rad per m/s.
pub const AIM_SEGMENT_CHI: f64 = 1.3;
/// The criteria of [`aim_segment`] as the report states them.
pub const AIM_SEGMENT: &str = "a > 0, v > 30 m/s, |chi| < 1.3";

/// The final AIM segment criteria of Sec. 6.5 / Appendix B ([`AIM_SEGMENT`]):
/// accelerating, faster than [`AIM_SEGMENT_SPEED`], |chi| below
/// [`AIM_SEGMENT_CHI`].
pub fn aim_segment(a_bike: f64, v_bike: f64, chi: f64) -> bool {
    a_bike > 0.0 && v_bike > AIM_SEGMENT_SPEED && chi.abs() < AIM_SEGMENT_CHI
}
