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

/// The g-g-v envelope of the shipped race: below the full model's
/// steady-turn limit the drive can still accelerate the bike, at it no
/// more than hold the speed, and beyond it, out to the coasting limit,
/// the bike slows; at the coasting limit by the coasting turn's own
/// deceleration (its lean's drag, lift, rolling resistance and slip
/// losses), which a coasting turn trimmed afresh at exactly that lateral
/// acceleration matches to 3 % (the table's 0.25 m/s^2 grid; 0.4 % at 40 and 60 m/s). The point
/// mass alone would slow 30-37 % less there at 20-60 m/s (it leans less,
/// by the tyres' width, and has no slip losses). And on the plan: beyond
/// the steady limit, wherever the plan is not on its braking curve, it
/// does not accelerate.
#[test]
fn the_g_g_v_envelope_coasts_beyond_the_steady_limit() {
    let race = sim::race::setup::Race::new("Sepang", 1).unwrap();
    let (e, bike) = (&race.envelope, &race.bike);
    let mut straight = sim::trim::straight(bike, 10.0).unwrap();
    for v in [20.0, 40.0, 60.0] {
        let a_st = runtime::forces::driveline::interpolate(&e.steady, v);
        let a_co = e.coasting_limit(v);
        assert!(a_co > a_st, "{v} m/s: {a_co} {a_st}");
        assert!(e.a_accel(v, 0.5 * a_st) > 0.0);
        assert!(e.a_accel(v, a_st).abs() < 1e-9, "{}", e.a_accel(v, a_st));
        let mid = e.a_accel(v, 0.5 * (a_st + a_co));
        let at_limit = e.a_accel(v, a_co - 0.1);
        assert!(at_limit < mid && mid < 0.0, "{v} m/s: {mid} {at_limit}");
        straight = sim::trim::straight_from(bike, &straight, v).unwrap();
        let a_y = a_co - 0.1;
        let coast = sim::trim::coasting_turns_from(bike, &straight, &[a_y / (v * v)]);
        let a_x = coast[0].a_x;
        let frac = (a_y - a_st) / (a_co - a_st);
        eprintln!(
            "{v} m/s at {a_y:.2} m/s^2: envelope {at_limit:.3} m/s^2, coasting turn {a_x:.3} times {frac:.3}"
        );
        assert!(
            (at_limit / (frac * a_x) - 1.0).abs() < 0.03,
            "{v} m/s: {at_limit} against {a_x}"
        );
    }
    // The shipped plan's cap keeps it below the steady limit but for a few
    // stations; at 95 % of the coasting limit, uncapped, it corners beyond.
    let mut beyond = 0;
    for name in ["Sepang", "Silverstone"] {
        let race = sim::race::setup::Race::new(name, 1).unwrap();
        let s = &race.rider.schedule;
        let e = race.envelope.clone().with_lateral_limit(
            s.speeds
                .iter()
                .zip(&s.limit)
                .map(|(v, a)| (*v, 0.95 * a))
                .collect(),
        );
        let lap = lapsim::plan(&e, &race.rider.line, 2.0);
        for i in 0..lap.s.len() {
            let a_y = lap.v[i] * lap.v[i] * lap.curvature[i].abs();
            if a_y > runtime::forces::driveline::interpolate(&e.steady, lap.v[i]) + 0.05
                && lap.v_brake[i] > lap.v[i] + 0.01
            {
                beyond += 1;
                assert!(
                    lap.a_x[i] <= 1e-9,
                    "{name} {} m: a_x {} at {a_y} m/s^2",
                    lap.s[i],
                    lap.a_x[i]
                );
            }
        }
    }
    eprintln!("{beyond} stations beyond the steady limit off the braking curve");
    assert!(beyond > 20, "{beyond} stations beyond the steady limit");
}

/// The braking side of the g-g diagram with exponent p: on its boundary
/// `(F_x / F_x0)^p + (a_y / a_y,max)^p = 1`, with `F_x0` the brakes' force
/// upright (grip or stoppie limit), recovered from the deceleration with
/// the drag, lift and rolling resistance of the lean taken out. Below 2
/// the boundary lies inside the friction ellipse.
#[test]
fn the_trail_braking_exponent_shapes_the_braking_side() {
    let v = 8.0;
    for p in [2.0, 1.5, 1.0] {
        let mut e = envelope().with_brake_exponent(p);
        e.decel_max = 100.0;
        let weight = e.mass * e.g;
        let f0 = (e.mu_x * weight).min(e.stoppie * weight);
        let a_lat = e.a_y_max_at(v);
        for u in [0.3, 0.6, 0.9] {
            let a_y = u * a_lat;
            let (force, _) = runtime::forces::aero::coefficients(&e.aero, v, (a_y / e.g).atan());
            let q = 0.5 * e.rho * v * v;
            let normal = weight - q * force[2];
            // The grip the brakes use at this lean (the stoppie limit does
            // not shrink with lift, the grip does).
            let f0_here = (e.mu_x * normal).min(e.stoppie * weight);
            let share = (e.a_brake(v, a_y) * e.mass_eff - q * force[0] - e.f_rr * normal) / f0_here;
            let boundary = share.powf(p) + u.powf(p);
            assert!((boundary - 1.0).abs() < 1e-9, "p {p}, u {u}: {boundary}");
            if p < 2.0 {
                assert!(
                    share * share + u * u < 1.0 - 1e-3,
                    "p {p}, u {u}: inside the ellipse"
                );
            }
            assert!(f0_here <= f0 + 1e-9);
        }
    }
}
