//! Quasi-steady lap plan on real circuits: lap times, top speeds and
//! accelerations of a Moto2 bike as Table 5.1 and Fig. 1.1 describe them.

use runtime::bike::Bike;
use runtime::forces::driveline::Driveline;
use runtime::track::{self, Track};
use sim::lapsim::{self, Envelope};

fn envelope() -> Envelope {
    let bike = Bike::default_racebike();
    let f =
        model_spec::paramfile::ParamFile::parse(runtime::bike::FORCES_FILE, "racebike-forces.toml")
            .unwrap();
    // Static geometry of MODEL.md: wheelbase 1.3755 m, CoG 0.595 m high, 48.6 % front.
    Envelope::new(
        &bike,
        &Driveline::from_file(&f).unwrap(),
        sim::race::RiderStyle::default().decel_max,
        1.3755,
        0.595,
        0.486,
    )
}

#[test]
fn envelope_limits_are_those_of_a_moto2_bike() {
    let e = envelope();
    let top = e.top_speed() * 3.6;
    assert!(
        (270.0..305.0).contains(&top),
        "top speed {top} km/h (Table 5.1: 282 km/h)"
    );
    let lean_max = e.lean(e.a_y_max()).to_degrees();
    assert!(
        (50.0..62.0).contains(&lean_max),
        "lean limit {lean_max} deg"
    );
    // Launch is wheelie-limited, braking stoppie/grip-limited near 1.1-1.2 g.
    let a_launch = e.a_accel(15.0, 0.0);
    let a_stop = e.a_brake(30.0, 0.0);
    assert!((7.0..12.0).contains(&a_launch), "launch {a_launch} m/s^2");
    assert!((8.0..=12.0).contains(&a_stop), "braking {a_stop} m/s^2");
    // No longitudinal capacity left at the lean limit.
    assert!(e.a_accel(40.0, e.a_y_max()) <= 0.0);
}

#[test]
fn sepang_lap_plan_is_a_moto2_lap() {
    let e = envelope();
    let path = Track::new(&track::race_line("Sepang").unwrap()).unwrap();
    let lap = lapsim::plan(&e, &path, 2.0);
    // Moto2 laps of Sepang take about 2:04-2:07; a quasi-steady plan without
    // transients is a few per cent quicker.
    assert!(
        (110.0..130.0).contains(&lap.time),
        "lap time {} s",
        lap.time
    );
    let v_max = lap.v.iter().cloned().fold(0.0, f64::max) * 3.6;
    assert!((260.0..305.0).contains(&v_max), "top speed {v_max} km/h");
    let lean_r = lap.lean.iter().cloned().fold(0.0, f64::max).to_degrees();
    let lean_l = lap.lean.iter().cloned().fold(0.0, f64::min).to_degrees();
    assert!(
        lean_r > 50.0 && lean_l < -50.0,
        "lean both ways: {lean_l} .. {lean_r} deg"
    );
    let a_max = lap.a_x.iter().cloned().fold(0.0, f64::max);
    let a_min = lap.a_x.iter().cloned().fold(0.0, f64::min);
    assert!(
        (6.0..12.5).contains(&a_max) && (-12.5..-8.0).contains(&a_min),
        "accelerations {a_min} .. {a_max} m/s^2"
    );
    // The plan is consistent: the time is the integral of ds / v.
    let t: f64 = lap.v.iter().map(|v| 2.0 / v).sum();
    assert!((t - lap.time).abs() < 0.01 * lap.time);
}

#[test]
fn every_shipped_circuit_gets_a_plan() {
    let e = envelope();
    for (name, _) in track::BUILT_IN_LINES {
        let lap = lapsim::plan(
            &e,
            &Track::new(&track::race_line(name).unwrap()).unwrap(),
            2.0,
        );
        let v_max = lap.v.iter().cloned().fold(0.0, f64::max) * 3.6;
        eprintln!(
            "{name}: planned lap {:.2} s, top speed {v_max:.0} km/h",
            lap.time
        );
        assert!(lap.time > 80.0 && lap.time < 150.0 && v_max > 200.0);
    }
}

/// The largest rate of the planned steady lean over the lap, rad/s: the
/// lean's change over +-6 m divided by the time the plan takes for it.
fn planned_lean_rate(lap: &lapsim::Lap) -> (f64, f64) {
    let n = lap.s.len();
    let span = 3;
    let ds = lap.s[1] - lap.s[0];
    (0..n)
        .map(|i| {
            let (a, b) = ((i + n - span) % n, (i + span) % n);
            let dt: f64 = (0..2 * span)
                .map(|k| {
                    let j = (a + k) % n;
                    2.0 * ds / (lap.v[j] + lap.v[(j + 1) % n])
                })
                .sum();
            ((lap.lean[b] - lap.lean[a]).abs() / dt, lap.s[i])
        })
        .fold((0.0, 0.0), |m, x| if x.0 > m.0 { x } else { m })
}

/// Monza's first chicane asks a flick the rider cannot make at the
/// cornering limit's speed; with a lean-rate limit the plan slows there
/// until the planned lean changes no faster than the limit (measured on the
/// plan's own lean and speed, not the limit's formula), and the lap is
/// slower by the time it costs.
#[test]
fn the_lean_rate_limit_slows_the_plan_through_a_chicane() {
    let path = Track::new(&track::race_line("Monza").unwrap()).unwrap();
    let free = lapsim::plan(&envelope(), &path, 2.0);
    let limit = 2.0;
    let held = lapsim::plan(&envelope().with_lean_rate_limit(limit), &path, 2.0);
    let (rate_free, at_free) = planned_lean_rate(&free);
    let (rate_held, at_held) = planned_lean_rate(&held);
    eprintln!(
        "lean rate {rate_free:.2} rad/s at {at_free:.0} m without the limit, {rate_held:.2} at {at_held:.0} m with it; lap {:.2} -> {:.2} s",
        free.time, held.time
    );
    assert!(rate_free > 1.25 * limit, "{rate_free} rad/s");
    // The limit holds on the plan's own speeds to the speed changes within
    // the span (the limit is set at constant speed).
    assert!(rate_held < 1.1 * limit, "{rate_held} rad/s at {at_held} m");
    assert!(held.time > free.time + 0.1 && held.time < free.time + 3.0);
    // The speed the limit gives is the fastest within it, to the scan step.
    let e = envelope().with_lean_rate_limit(limit);
    for (kappa, dk) in [(0.0, 4e-4), (0.01, 2e-3), (-0.02, 5e-3)] {
        let v = e.lean_rate_speed(kappa, dk, 90.0);
        assert!(e.lean_rate(v, kappa, dk) <= limit, "{kappa} {dk}: {v}");
        assert!(
            e.lean_rate(v + 0.25, kappa, dk) > limit,
            "{kappa} {dk}: {v}"
        );
        // Against the closed form at zero curvature: v^3 |kappa'| / g = limit.
        if kappa == 0.0 {
            let exact = (limit * e.g / dk).cbrt();
            assert!((exact - v).abs() <= 0.25, "{v} against {exact}");
        }
    }
}

/// The plan's drive slip is TMsimple's inverse on its rising branch: the
/// tyre model at that slip and the rear's load gives back the force; and
/// the engine's speed with it puts the plan's top speed below the
/// slip-free one (the rider meets the rev limiter there).
#[test]
fn the_plans_drive_slip_inverts_the_tyre_model() {
    let e = envelope();
    for f_x in [50.0, 400.0, 1200.0, 2000.0] {
        let s = e.drive_slip(f_x, 0.0, 0.0);
        let fz = e.rear_share * e.mass * e.g + f_x * e.transfer;
        let back = runtime::forces::tyre::tmsimple(&e.tyre_rear, s, fz);
        assert!(
            (back - f_x).abs() < 1e-9 * f_x,
            "{f_x} N: slip {s}, back {back} N"
        );
        assert!(s > 0.0 && s < 0.2, "{f_x} N: slip {s}");
    }
    // Beyond the tyre's peak: the peak's slip, not a NaN.
    let s = e.drive_slip(1e6, 0.0, 0.0);
    assert!(s.is_finite() && s > 0.05, "{s}");
    // A tyre without slip (a stiffness a million times the real one) lets
    // the engine reach its rev limit at a higher road speed.
    let mut stiff = envelope();
    stiff.tyre_rear.dfx *= 1e6;
    let (top, top_stiff) = (e.top_speed() * 3.6, stiff.top_speed() * 3.6);
    eprintln!("top speed {top:.1} km/h with the drive slip, {top_stiff:.1} without");
    assert!(top < top_stiff - 2.0, "{top} against {top_stiff} km/h");
}
