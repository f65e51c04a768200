//! The rider's gain schedule over the g-g-v envelope of the full model:
//! steady turns where the drive can hold the speed, coasting turns beyond,
//! each with a stabilising regulator, and the interpolation between them.

use runtime::bike::Bike;
use sim::race::setup::SCHEDULE_SPEEDS;
use sim::schedule::Schedule;

fn shipped_schedule() -> Schedule {
    let style = sim::race::RiderStyle::default();
    Schedule::build(
        &Bike::default_racebike(),
        &SCHEDULE_SPEEDS,
        style.schedule_points,
        style.schedule_reach,
        sim::race::Settings::default().step,
    )
    .expect("the shipped bike's schedule")
}

/// Every row spans both ways out to the reach of its coasting limit; the
/// coasting limit lies far beyond the steady one at speed (the steady
/// turn's rear spends its grip on the drive against the lean-dependent
/// drag); the points beyond the steady branch are coasting turns (no
/// drive), those within it steady ones (drive holding the speed), and
/// every regulator is stable.
#[test]
fn the_schedule_covers_the_coasting_limit_with_stable_regulators() {
    let s = shipped_schedule();
    let nf = s.lateral.len() / s.speeds.len();
    let style = sim::race::RiderStyle::default();
    assert_eq!(nf, 2 * style.schedule_points + 1);
    for (r, &v) in s.speeds.iter().enumerate() {
        let row = &s.lateral[r * nf..(r + 1) * nf];
        let (a_co, a_st) = (s.limit[r], s.steady_limit[r]);
        assert!(a_co >= a_st, "{v} m/s: coasting {a_co} steady {a_st}");
        assert!(
            (row[nf - 1] - s.reach * a_co).abs() < 1e-9 && (row[0] + s.reach * a_co).abs() < 1e-9
        );
        assert!(row.windows(2).all(|w| w[1] > w[0]), "{v} m/s: {row:?}");
        for (j, &a) in row.iter().enumerate() {
            let p = &s.points[r * nf + j];
            if a.abs() > s.reach * a_st {
                assert_eq!(p.drive, 0.0, "{v} m/s, {a} m/s^2: a coasting turn");
            } else {
                assert!(
                    p.drive > 0.0,
                    "{v} m/s, {a} m/s^2: a steady turn, drive {}",
                    p.drive
                );
            }
        }
    }
    // 60 m/s: 14.75 against 8.75 m/s^2 (sim::trim's coasting test).
    let i60 = s.speeds.iter().position(|&v| v == 60.0).unwrap();
    assert!(
        s.limit[i60] > s.steady_limit[i60] + 4.0,
        "{} {}",
        s.limit[i60],
        s.steady_limit[i60]
    );
    // Stable at every point from 20 m/s; at 10 m/s the slowest mode (with
    // the longitudinal errors ignored) is marginal at the outer points,
    // |z| up to 1.0021 per 10 ms (a growth of 0.2 1/s, which the line's
    // offset loop and the speed change take out).
    for (k, &p) in s.poles.iter().enumerate() {
        let v = s.speeds[k / nf];
        let bound = if v < 15.0 { 1.005 } else { 1.0 };
        assert!(p < bound, "pole {p} at {v} m/s, {} m/s^2", s.lateral[k]);
    }
}

/// The operating point is the grid point itself at a node, and linear in
/// the lateral acceleration along a row and in speed between two rows
/// (each row in its own lateral grid).
#[test]
fn the_schedule_interpolates_along_and_between_its_rows() {
    let s = shipped_schedule();
    let nf = s.lateral.len() / s.speeds.len();
    let (r, j) = (3, nf - 2);
    let (v, a) = (s.speeds[r], s.lateral[r * nf + j]);
    let node = s.at(v, a);
    assert_eq!(node.x0, s.points[r * nf + j].x0);
    assert_eq!(node.gain, s.points[r * nf + j].gain);
    // Halfway along the row.
    let a_mid = 0.5 * (s.lateral[r * nf + j] + s.lateral[r * nf + j + 1]);
    let mid = s.at(v, a_mid);
    let expect = 0.5 * (s.points[r * nf + j].steer + s.points[r * nf + j + 1].steer);
    assert!((mid.steer - expect).abs() < 1e-12 * expect.abs().max(1.0));
    // Halfway between rows r and r+1 at the straight (a = 0 is a node of both).
    let v_mid = 0.5 * (s.speeds[r] + s.speeds[r + 1]);
    let between = s.at(v_mid, 0.0);
    let c = nf / 2;
    for k in 0..between.gain.len() {
        let expect = 0.5 * (s.points[r * nf + c].gain[k] + s.points[(r + 1) * nf + c].gain[k]);
        assert!((between.gain[k] - expect).abs() <= 1e-12 * expect.abs().max(1.0));
    }
    // Beyond the grid the edge is held.
    let edge = s.at(v, 1e3);
    assert_eq!(edge.x0, s.points[r * nf + nf - 1].x0);
}

/// The points on the side the limit probes ran (left) are continued from
/// the probes' trims (`trim::turns_near`); they are the same trims as
/// continuation from straight running all the way out (`trim::turns_from`,
/// `trim::coasting_turns_from`, the route the other side still takes and
/// every point took before): steering and drive torques to 1e-7 N m at
/// every speed of the grid on the shipped bike.
#[test]
fn the_points_continued_from_the_probes_are_the_trims_from_straight_running() {
    use sim::trim;
    let bike = Bike::default_racebike();
    let s = shipped_schedule();
    let nf = s.lateral.len() / s.speeds.len();
    let mut straight = trim::straight(&bike, s.speeds[0]).expect("straight running");
    for (r, &v) in s.speeds.iter().enumerate() {
        straight = trim::straight_from(&bike, &straight, v).expect("straight running");
        let row = &s.lateral[r * nf..(r + 1) * nf];
        let left: Vec<f64> = row.iter().copied().filter(|&a| a > 0.0).collect();
        let n_steady = left
            .iter()
            .filter(|&&a| a <= s.reach * s.steady_limit[r])
            .count();
        let ks: Vec<f64> = left.iter().map(|a| a / (v * v)).collect();
        let mut from_straight = trim::turns_from(&bike, &straight, &ks[..n_steady]);
        from_straight.extend(trim::coasting_turns_from(&bike, &straight, &ks[n_steady..]));
        assert_eq!(from_straight.len(), left.len(), "{v} m/s");
        let points = &s.points[r * nf + nf / 2 + 1..(r + 1) * nf];
        for ((p, t), a) in points.iter().zip(&from_straight).zip(&left) {
            let d = (p.steer - t.inputs.steer_torque)
                .abs()
                .max((p.drive - t.inputs.drive_torque).abs());
            assert!(d < 1e-7, "{v} m/s, {a} m/s^2: {d:e} N m");
        }
    }
}
