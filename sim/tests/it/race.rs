//! The default race: the racing rider rides the full model for 21 laps of
//! the default circuit (Catalunya). Every lap completes, the telemetry looks like a Moto2 race as
//! the thesis describes it (Table 5.1, Fig. 1.1, Sec. 5.3), each flying lap
//! is within 10 % of the rider's quasi-steady plan and the energy balance
//! over the race closes.

use crate::circuits::{assert_energy_balance, ride};
use sim::race::setup::{Race, RaceLine};

#[test]
fn the_default_21_lap_race_looks_like_a_moto2_race() {
    let mut race = Race::new(sim::race::setup::DEFAULT_TRACK, 1).expect("race setup");
    let (fin, summary) = ride(&mut race, 21).unwrap_or_else(|stop| panic!("{stop}"));
    let sm = &summary;
    assert_eq!(fin.lap_times.len(), 21, "every lap completes");
    // Each flying lap within 10 % of the plan (the rider uses its envelope).
    let plan = race.rider.plan.time;
    for (i, t) in fin.lap_times.iter().enumerate() {
        assert!(
            *t < 1.10 * plan,
            "lap {}: {t} s against the plan's {plan} s",
            i + 1
        );
    }
    // Lean peaks both ways between 50 and 62 deg (Table 5.1).
    assert!(
        (50.0..62.0).contains(&sm.lean_right_deg) && (-62.0..-50.0).contains(&sm.lean_left_deg),
        "lean {} .. {} deg",
        sm.lean_left_deg,
        sm.lean_right_deg
    );
    // Longitudinal acceleration and deceleration peaks of 8-12 m/s^2 (0.5 s windows).
    assert!(
        (8.0..12.0).contains(&sm.accel_max) && (8.0..12.0).contains(&sm.decel_max),
        "accel {} decel {} m/s^2",
        sm.accel_max,
        sm.decel_max
    );
    // Drive slip of a few per cent on the straights.
    assert!(
        (0.02..0.10).contains(&sm.drive_slip_straights),
        "drive slip {}",
        sm.drive_slip_straights
    );
    // Top speed on the longest straight 270-305 km/h (Table 5.1: 282 km/h;
    // Catalunya's main straight ends near 273 km/h; the drag-limited
    // terminal speed is ~297 km/h, but with ~7 % drive slip the engine meets
    // its rev limit in sixth near 280 km/h).
    assert!(
        (270.0..305.0).contains(&sm.top_speed_kmh),
        "top speed {} km/h",
        sm.top_speed_kmh
    );
    // The energy balance: measured 2.4e-8 of the gross work per lap at
    // h = 1 ms, ~1e-7 at h = 5 ms and ~1e-6 at the race's h = 10 ms (the
    // O(h^4) growth plus non-smooth events: tyres leaving the road, end
    // stops).
    assert_energy_balance(&fin, "default race");
    // The events (slides, wheelies) are stamped on the logger's ticks and
    // written as such: at most 6 decimals (no 0.03999999999999915 s).
    assert!(!sm.events.is_empty(), "a race has its slides");
    for e in &sm.events {
        for x in [e.time, e.duration] {
            let text = x.to_string();
            let decimals = text.split('.').nth(1).map_or(0, str::len);
            assert!(decimals <= 6 && x >= 0.0, "{e:?}: {text}");
        }
    }
}

/// A race line given to the set-up (`simulate --race-line FILE`) is the one
/// the rider plans on: the built-in line given as a line plans the default
/// race's lap to the bit, the centre line given as the line a slower one.
#[test]
fn a_given_race_line_is_the_one_the_rider_plans_on() {
    use runtime::track;
    let bike = runtime::bike::Bike::default_racebike;
    let plan = |line: RaceLine| {
        Race::with_bike_on("Catalunya", line, 1, bike())
            .expect("race setup")
            .rider
            .plan
            .time
    };
    let default = plan(RaceLine::Shipped);
    assert_eq!(
        plan(RaceLine::Given(track::race_line("Catalunya").unwrap())),
        default
    );
    let centre = plan(RaceLine::Given(track::load("Catalunya").unwrap()));
    eprintln!("planned lap: race line {default:.2} s, centre line {centre:.2} s");
    assert!(centre > default + 1.0, "{centre} against {default}");
}

/// The race's step against the 1 ms reference with the same control
/// period, on a lap of Shanghai, whose 38 km/h hairpin is the slowest
/// corner of the 14 circuits: at the default 10 ms, the wheel spins
/// integrated exponentially where their slip mode is too fast for RK4
/// (`race::Settings`; rider at 100 Hz); the same step split into classical
/// substeps instead (the integrator before the exponential one); and 5 ms
/// with the rider at 200 Hz on regulators designed for that. Each rides
/// the reference's lap to 0.01-0.02 s (0.05 s allowed). The exponential
/// step's energy balance is 2.2e-5 of the gross work against the split
/// step's 8.7e-7: the balance's work is RK4's four-point quadrature of the
/// stage powers, which the exponential update of the spins does not share
/// (ETDRK4 weighs the stages by phi functions). The mismatch is of fourth
/// order, as an error of the method would not be: forcing the exponential
/// into every step, the balance is 6.4e-9 at 1 ms and 2.9e-6 at 5 ms
/// (h^4: 625x; measured 450x). Against the reference the two 10 ms
/// integrators end a lap as near (end energy 166 against 419 J off here;
/// 117-341 against 59-281 J on Sepang, Austin, Brands Hatch and
/// Hockenheim, both dominated by the rider's timing). The 10 ms step with
/// neither lets the spin mode go unstable where the speed is low or the
/// front loaded, and its balance is far worse.
#[test]
fn ten_ms_steps_ride_the_1_ms_reference_lap() {
    use sim::race::{Finished, Settings};
    let ride = |race: &Race, settings: &Settings| -> (Finished, runtime::integrate::State) {
        let mut r = race.clone();
        let mut last = None;
        let fin = r
            .run(
                1,
                settings,
                &mut |snap| last = Some(*snap.state),
                &mut |_| {},
            )
            .unwrap_or_else(|stop| panic!("{stop}"));
        (fin, last.expect("snapshots"))
    };
    let error = |f: &Finished| ((f.energy.1 - f.energy.0) - f.work).abs() / f.gross_work;
    let race = Race::new("Shanghai", 1).expect("race setup");
    let mut race_5ms = race.clone();
    let five = race_5ms
        .settings_for_step(5e-3)
        .expect("the schedule at 5 ms");
    let fine = |race: &Race, every: usize| {
        ride(
            race,
            &Settings {
                step: 1e-3,
                control_every: every,
                ..Settings::default()
            },
        )
    };
    let ten = Settings::default();
    assert_eq!(ten.step, 10e-3);
    let split = Settings {
        spin_exponential_limit: None,
        ..ten.clone()
    };
    let reference = fine(&race, 10);
    for (what, (got, last), (reference, last_ref), bound) in [
        (
            "10 ms exponential (default)",
            ride(&race, &ten),
            reference.clone(),
            5e-5,
        ),
        ("10 ms split", ride(&race, &split), reference.clone(), 1e-5),
        ("5 ms", ride(&race_5ms, &five), fine(&race_5ms, 5), 1e-5),
    ] {
        let d_energy = (got.energy.1 - reference.energy.1).abs();
        let d_position = (0..3)
            .map(|k| (last.y[k] - last_ref.y[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        eprintln!(
            "{what}: lap {} s (1 ms: {} s), energy error {:.2e} (1 ms: {:.2e}), end energy {d_energy:.0} J and position {d_position:.2} m from the reference's",
            got.lap_times[0],
            reference.lap_times[0],
            error(&got),
            error(&reference)
        );
        assert!(
            (got.lap_times[0] - reference.lap_times[0]).abs() <= 0.05,
            "{what}: lap {} s against the 1 ms reference's {} s",
            got.lap_times[0],
            reference.lap_times[0]
        );
        assert!(
            error(&got) < bound,
            "{what}: energy error {:.2e}",
            error(&got)
        );
        assert!(
            error(&reference) < 1e-8,
            "1 ms: energy error {:.2e}",
            error(&reference)
        );
    }
    // Without the substeps or the exponential the spin mode goes unstable:
    // the energy balance opens by more than ten times, or the race does not
    // even finish (with this round's rider it capsizes at Shanghai's Turn
    // 14, 4,796 m).
    let (split_fin, _) = ride(&race, &split);
    let unsplit = race.clone().run(
        1,
        &Settings {
            spin_limit: f64::INFINITY,
            ..ten
        },
        &mut |_| {},
        &mut |_| {},
    );
    match unsplit {
        Ok(unsplit) => assert!(
            error(&unsplit) > 10.0 * error(&split_fin),
            "unsplit {:.2e} against split {:.2e}",
            error(&unsplit),
            error(&split_fin)
        ),
        Err(stop) => eprintln!("unsplit: {stop}"),
    }
}

/// The schedule's trim at speed `v` and lateral acceleration `a_y`, scaled
/// to `v`, placed on the rider's line at station `s0`, `offset` m to its
/// left: a state to ask the rider's command of.
fn on_line(race: &Race, s0: f64, v: f64, a_y: f64, offset: f64) -> runtime::integrate::State {
    let (position, heading, normal) = race.rider.line.pose(s0);
    let mut x = race.rider.schedule.at(v, a_y).x0;
    let f = v / x[8].hypot(x[9]);
    for k in [8, 9, 10, 17, 18] {
        x[k] *= f;
    }
    x[0] = 0.0;
    let origin = position + normal * offset;
    sim::race::place(
        &x,
        &nalgebra::Vector3::new(origin.x, origin.y, 0.0),
        heading,
    )
}

/// Running wide in a corner the rider rolls off the throttle: the same
/// state on Oschersleben's tightening left-hander placed 1.8 m outside the
/// line and 1.8 m inside (same speed, 5 % under the plan's, so the rider
/// wants drive; the loads are the same on the level road) gets a throttle
/// at least a third lower outside; with the roll-off moved out of reach
/// the two are the same to 2 %. (Oschersleben seed 7 left the outside of
/// this corner at 1,554 m in lap 6 with the throttle opening.)
#[test]
fn running_wide_in_a_corner_rolls_off_the_throttle() {
    use runtime::bike::FlatRoad;
    let race = Race::new("Oschersleben", 7).expect("race setup");
    let line = &race.rider.line;
    // The tightest left-hand point of the line.
    let s0 = (0..(line.length() as usize))
        .map(|k| k as f64)
        .max_by(|a, b| line.curvature(*a).total_cmp(&line.curvature(*b)))
        .unwrap();
    let kappa = line.curvature(s0);
    assert!(kappa > 0.008, "a left-hander, {kappa} 1/m");
    let v = 0.95 * race.rider.target_speed(s0);
    let throttle = |rider: &sim::race::Rider, offset: f64| {
        let s = on_line(&race, s0, v, v * v * kappa, offset);
        let loads = race.bike.loads(&s, &Default::default(), &FlatRoad);
        let mut r = rider.clone();
        let pull = race.bike.front_fx_steer_moment(&s, &loads);
        r.command(1.0, &s, &loads, pull).throttle
    };
    let (outside, inside) = (throttle(&race.rider, -1.8), throttle(&race.rider, 1.8));
    println!("throttle outside {outside:.3}, inside {inside:.3}");
    assert!(inside > 0.05, "the rider wants drive: {inside}");
    assert!(outside < 0.67 * inside, "outside {outside} inside {inside}");
    let mut no_roll_off = race.rider.clone();
    no_roll_off.style.wide_roll_off = f64::INFINITY;
    let (outside, inside) = (throttle(&no_roll_off, -1.8), throttle(&no_roll_off, 1.8));
    assert!(
        (outside - inside).abs() < 0.02 * inside,
        "outside {outside} inside {inside}"
    );
}

/// The stoppie guard eases the front brake at once when the rear goes
/// light and brings it back gradually when the rear lands
/// (`rider_stoppie_return`): the same rider placed on the straight before
/// Sepang's last hairpin, 20 % over the speed it wants there, brakes; with
/// the rear unloaded for 0.3 s its front brake falls below a tenth; 0.1 s
/// after the rear is back it has returned to under 60 % of what a rider
/// reapplying at once (a return time of 1 microsecond) has by then, and
/// after 1.5 s both brake alike to 2 %. (Reapplying at once set up a pitch
/// cycle on drawn bikes into that hairpin, 2.5-10 bar every 0.24 s, and
/// four of them capsized on the turn-in.)
#[test]
fn the_front_brake_comes_back_gradually_after_the_rear_lifts() {
    use runtime::bike::FlatRoad;
    let race = Race::new("Sepang", 1).expect("race setup");
    let line = &race.rider.line;
    // 150 m before the slowest point of the line, on the straight.
    let slowest = (0..(line.length() as usize))
        .map(|k| k as f64)
        .min_by(|a, b| {
            race.rider
                .target_speed(*a)
                .total_cmp(&race.rider.target_speed(*b))
        })
        .unwrap();
    let s0 = (slowest - 150.0).rem_euclid(line.length());
    let v = 1.2 * race.rider.target_speed(s0);
    let s = on_line(&race, s0, v, 0.0, 0.0);
    let loaded = race.bike.loads(&s, &Default::default(), &FlatRoad);
    let mut light = loaded.clone();
    light.tyre_h.fz = 0.0;
    // The front brake over a sequence of 10 ms commands: 1 s loaded, 0.3 s
    // with the rear light, then loaded again for `after` s; its value at
    // the end of each.
    let brake = |return_time: f64, after: f64| -> (f64, f64, f64) {
        let mut r = race.rider.clone();
        r.style.stoppie_return = return_time;
        let mut t = 0.0;
        let mut command = |r: &mut sim::race::Rider, l: &runtime::bike::Loads| {
            t += 0.01;
            let pull = race.bike.front_fx_steer_moment(&s, l);
            r.command(t, &s, l, pull).inputs.brake_front
        };
        let mut before = 0.0;
        for _ in 0..100 {
            before = command(&mut r, &loaded);
        }
        let mut lifted = 0.0;
        for _ in 0..30 {
            lifted = command(&mut r, &light);
        }
        let mut back = 0.0;
        for _ in 0..(after / 0.01).round() as usize {
            back = command(&mut r, &loaded);
        }
        (before, lifted, back)
    };
    let (before, lifted, soon) = brake(0.25, 0.1);
    assert!(before > 500.0, "the rider brakes hard: {before} N m");
    let (_, _, soon_at_once) = brake(1e-6, 0.1);
    let (_, _, late) = brake(0.25, 1.5);
    let (_, _, late_at_once) = brake(1e-6, 1.5);
    println!(
        "front brake {before:.0} N m; rear light {lifted:.0}; 0.1 s back {soon:.0} against {soon_at_once:.0} at once; 1.5 s back {late:.0} against {late_at_once:.0}"
    );
    assert!(lifted < 0.1 * before, "{lifted} of {before}");
    assert!(soon < 0.6 * soon_at_once, "{soon} against {soon_at_once}");
    assert!(
        (late - late_at_once).abs() < 0.02 * late_at_once,
        "{late} against {late_at_once}"
    );
}

/// A lap of Sepang with the generated functions on their AVX build and on
/// their baseline build (`racebike::isa::force_baseline`) is the same lap
/// bit for bit: every snapshot's state and the lap time. The two builds run
/// the same IEEE operations in the same order; a compiler flag that fused
/// or reassociated them (fast-math, FMA contraction) would change the
/// state's last digits within the first steps, and a race is chaotic
/// enough to carry them to the lap time.
#[test]
fn the_avx_and_baseline_builds_ride_the_same_lap() {
    use generated::racebike::isa;
    use sim::race::Settings;
    let race = Race::new("Sepang", 1).expect("race setup");
    let ride = |baseline: bool| {
        isa::force_baseline(baseline);
        let mut r = race.clone();
        let mut states = Vec::new();
        let fin = r
            .run(
                1,
                &Settings::default(),
                &mut |snap| states.push(*snap.state),
                &mut |_| {},
            )
            .unwrap_or_else(|stop| panic!("{stop}"));
        isa::force_baseline(false);
        (fin.lap_times, states)
    };
    let (laps_avx, avx) = ride(false);
    let (laps_base, base) = ride(true);
    assert!(avx.len() > 1000, "{} snapshots", avx.len());
    assert_eq!(avx.len(), base.len());
    for (k, (a, b)) in avx.iter().zip(&base).enumerate() {
        let same =
            a.y.iter()
                .chain(&a.z)
                .zip(b.y.iter().chain(&b.z))
                .all(|(p, q)| p.to_bits() == q.to_bits());
        assert!(same, "snapshot {k}: {a:?} against {b:?}");
    }
    assert_eq!(laps_avx[0].to_bits(), laps_base[0].to_bits());
}
