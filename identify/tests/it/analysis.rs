//! Race-data analysis on a synthetic race whose laps are time-warped copies
//! of one known lap: laps split at the top-speed peaks, segments at the
//! speed extrema, a wheelie lap detected, normalised-time averaging that
//! recovers the known lap, chi and its groups.

use identify::analysis;

/// One lap: speed with two distinct maxima (86 and 74 m/s) and two minima
/// over normalised time u in [0, 1); the top speed is at u = 0.
fn lap_speed(u: f64) -> f64 {
    60.0 + 20.0 * (2.0 * std::f64::consts::TAU * u).cos() + 6.0 * (std::f64::consts::TAU * u).cos()
}

#[test]
fn laps_segments_and_averaging_recover_the_base_lap() {
    let dt = 0.01;
    let durations = [100.0, 103.0, 98.5, 101.2, 99.0];
    let (mut t, mut v, mut lap) = (vec![], vec![], vec![]);
    let mut t0 = 0.0;
    for (k, d) in durations.iter().enumerate() {
        let n = (d / dt) as usize;
        for i in 0..n {
            t.push(t0 + i as f64 * dt);
            v.push(lap_speed(i as f64 / n as f64));
            lap.push(k as f64 + 1.0);
        }
        t0 += d;
    }
    // Lap boundaries at the top-speed peaks: the start of each lap (u = 0).
    let peaks = analysis::top_speed_peaks(&v, &lap);
    assert_eq!(peaks.len(), 5);
    // Extrema: per lap the base has maxima at u = 0, 0.5 and minima near 0.19, 0.31, ...
    let ex = analysis::extrema(&v, 5.0);
    let per_lap = ex.len() as f64 / 5.0;
    assert!((3.0..=4.0).contains(&per_lap), "{} extrema", ex.len());
    // Build segments between consecutive extrema, per lap (laps 2-4, whole ones).
    let laps: Vec<Vec<(usize, usize)>> = (1..4)
        .map(|k| {
            let (a, b) = (peaks[k], peaks[k + 1]);
            let inner: Vec<usize> = std::iter::once(a)
                .chain(ex.iter().map(|e| e.0).filter(|&i| i > a + 5 && i + 5 < b))
                .chain(std::iter::once(b))
                .collect();
            inner.windows(2).map(|w| (w[0], w[1])).collect()
        })
        .collect();
    assert!(
        laps.iter().all(|l| l.len() == laps[0].len()),
        "every lap has the same segments"
    );
    let avg = analysis::average_laps(&v, &laps);
    // The average of time-warped copies is the base lap in normalised time.
    let n = avg.len();
    let worst = (0..n)
        .map(|i| (avg[i] - lap_speed(i as f64 / n as f64)).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.5, "representative lap off by {worst} m/s");
    // Path integral of the representative lap: mean speed times duration.
    let s = analysis::path_integral(&t[..1000], &v[..1000]);
    let direct: f64 = v[..1000].windows(2).map(|w| 0.5 * (w[0] + w[1]) * dt).sum();
    assert!((s[999] - direct).abs() < 1e-9);
}

#[test]
fn wheelies_are_detected() {
    let rear: Vec<f64> = (0..500).map(|i| 30.0 + 0.05 * i as f64).collect();
    let mut front = rear.clone();
    assert!(!analysis::has_wheelie(&front, &rear, 0.03, 10));
    // The front wheel lifts: it spins down while the bike accelerates.
    for (i, f) in front.iter_mut().enumerate().skip(200).take(40) {
        *f -= 0.1 * (i - 200) as f64;
    }
    assert!(analysis::has_wheelie(&front, &rear, 0.03, 10));
}

#[test]
fn chi_and_groups_follow_table_5_2() {
    // Lean rises by 0.5 rad while speed rises by 1 m/s: chi = 0.5.
    let dt = 0.01;
    let v: Vec<f64> = (0..100).map(|i| 40.0 + i as f64 * dt * 10.0).collect();
    let phi: Vec<f64> = v.iter().map(|x| 0.5 * (x - 40.0)).collect();
    let c = analysis::chi(&phi, &v, dt);
    assert!(c.iter().all(|x| (x - 0.5).abs() < 1e-9));
    // Below the acceleration floor the ratio keeps the floor's size and the
    // acceleration's sign: a steady lean gives 0, a changing one a large chi.
    assert_eq!(analysis::chi_of(0.0, 1e-5), 0.0);
    assert_eq!(analysis::chi_of(0.2, -1e-5), -0.2 / analysis::CHI_MIN_ACCEL);
    assert_eq!(analysis::chi_of(0.2, 0.5), 0.4);
    assert_eq!(analysis::chi_group(0.1), 'a');
    assert_eq!(analysis::chi_group(-0.5), 'b');
    assert_eq!(analysis::chi_group(2.0), 'c');
    assert_eq!(analysis::lean_group(0.2), 1);
    assert_eq!(analysis::lean_group(-0.6), 2);
    assert_eq!(analysis::lean_group(1.0), 3);
    assert!(analysis::aim_segment(1.0, 35.0, 0.5));
    assert!(!analysis::aim_segment(-1.0, 35.0, 0.5));
    assert!(!analysis::aim_segment(1.0, 25.0, 0.5));
    assert!(!analysis::aim_segment(1.0, 35.0, 1.5));
}
