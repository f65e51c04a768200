//! A loop closure (`type = "coincident"`) on a four-bar linkage
//! (`tests/models/four_bar.toml`) through the interpreter: the closure's
//! residual against the circle-intersection closed form and the reference's
//! point positions, and the constrained motion under gravity keeping its
//! energy and its loop (`runtime::constrained` on `Interpreted`).

use bike_aim::interpreted::Interpreted;
use runtime::constrained::{ConstrainedModel, State};

use crate::common::{close, root};

const L: [f64; 4] = [0.4, 0.1, 0.35, 0.3]; // ground, crank, coupler, rocker

fn four_bar() -> model_spec::Spec {
    model_spec::load(root("tests/models/four_bar.toml")).expect("the four-bar spec is valid")
}

/// (theta_1, theta_2, theta_3) closing the loop for crank angle `t1`, in
/// the plane (x, z) with a rotation by theta about +y taking x to
/// (cos theta, -sin theta): the coupler's end on the rocker's by the
/// intersection of two circles (the upper branch).
fn closed(t1: f64) -> [f64; 3] {
    let [lg, l1, l2, l3] = L;
    let b = (l1 * t1.cos(), -l1 * t1.sin());
    let d = (lg, 0.0);
    let (dx, dz) = (d.0 - b.0, d.1 - b.1);
    let dist = (dx * dx + dz * dz).sqrt();
    let a = (l2 * l2 - l3 * l3 + dist * dist) / (2.0 * dist);
    let h = (l2 * l2 - a * a).sqrt();
    let (mx, mz) = (b.0 + a * dx / dist, b.1 + a * dz / dist);
    let c = (mx - h * dz / dist, mz + h * dx / dist);
    let phi2 = (-(c.1 - b.1)).atan2(c.0 - b.0);
    let t3 = (-(c.1 - d.1)).atan2(c.0 - d.0);
    [t1, phi2 - t1, t3]
}

#[test]
fn the_loop_closes_where_the_circles_meet() {
    let spec = four_bar();
    let ev = Interpreted::new(&spec);
    for k in 0..12 {
        let y = closed(k as f64 * 0.5);
        let phi = &ev.run("constraint_residual", &[&y])[0];
        assert!(phi.iter().all(|e| e.abs() < 1e-15), "{y:?}: {phi:?}");
        // Off the loop: the residual is the gap the reference's points show.
        let off = [y[0], y[1] + 0.1, y[2] - 0.05];
        let phi = &ev.run("constraint_residual", &[&off])[0];
        let i = |n: &str| spec.point_index(n).unwrap();
        let gap = reference::point_position(&spec, &off, i("coupler_end"))
            - reference::point_position(&spec, &off, i("rocker_end"));
        close(phi, &[gap[0], gap[2]], 1e-15, "gap");
        assert!(gap[1].abs() < 1e-15, "planar");
    }
}

fn energy(ev: &Interpreted, s: &State<3, 3>) -> f64 {
    let e = runtime::evaluator::Evaluator::evaluate(ev, &s.y, &s.z);
    let masses = [0.2, 0.5, 0.4, 0.4];
    e.kinetic_energy
        + e.r_cog
            .iter()
            .zip(masses)
            .map(|(r, m)| m * 9.81 * r[2])
            .sum::<f64>()
}

/// Swings the linkage from a crank push for 2 s at step `h`: the largest
/// relative energy error, the crank's travel (rad, both ways), and the
/// final state.
fn swing(ev: &Interpreted, h: f64) -> (f64, f64, State<3, 3>) {
    let mut s = State {
        y: closed(0.3),
        z: [6.0, 0.0, 0.0],
    };
    ConstrainedModel::<3, 3, 2, 2>::project(ev, &mut s).unwrap();
    let e0 = energy(ev, &s);
    let mut worst = 0.0f64;
    let mut turned = 0.0f64;
    for _ in 0..(2.0 / h).round() as usize {
        let before = s.y[0];
        ConstrainedModel::<3, 3, 2, 2>::step(ev, &mut s, h, &[0.0; 3]).unwrap();
        turned += (s.y[0] - before).abs();
        worst = worst.max((energy(ev, &s) - e0).abs() / e0.abs());
    }
    (worst, turned, s)
}

#[test]
fn the_linkage_swings_under_gravity_keeping_its_energy_and_its_loop() {
    let ev = Interpreted::new(&four_bar());
    let (coarse, turned, s) = swing(&ev, 1e-3);
    let (fine, _, _) = swing(&ev, 5e-4);
    // The energy error is RK4's own: it falls as h^4 (measured 2.2e-9 at
    // 1 ms, 16x less at 0.5 ms), the projection adds none of its own.
    assert!(coarse < 1e-8, "energy drift {coarse:e}");
    assert!(
        coarse / fine > 10.0,
        "{coarse:e} -> {fine:e}: not RK4's order"
    );
    assert!(
        turned > 2.0,
        "the linkage swings: the crank travels {turned} rad"
    );
    let phi = &ev.run("constraint_residual", &[&s.y])[0];
    assert!(phi.iter().all(|e| e.abs() < 1e-13), "{phi:?}");
    // The coupler and rocker angles are the closed form's for the crank's.
    close(&s.y, &closed(s.y[0]), 1e-9, "the loop's configuration");
}

/// The swing's start (a crank push, projected) in full and in Kane's
/// minimal speeds.
fn kane_start(ev: &Interpreted) -> (State<3, 3>, runtime::kane::KaneState<3, 1>) {
    let mut s = State {
        y: closed(0.3),
        z: [6.0, 0.0, 0.0],
    };
    ConstrainedModel::<3, 3, 2, 2>::project(ev, &mut s).unwrap();
    let k = runtime::kane::KaneModel::<3, 3, 1, 2, 2>::minimal(ev, &s);
    (s, k)
}

#[test]
fn kanes_form_swings_the_linkage_as_the_projected_one_does() {
    // Kane's elimination of a loop closure: one independent speed, the
    // others from the closure's velocity rows; only the positions can drift.
    use runtime::kane::KaneModel;
    let ev = Interpreted::new(&four_bar());
    assert_eq!(ev.model.tables.kane_independent.len(), 1);
    let (mut s, mut k) = kane_start(&ev);
    let e0 = energy(&ev, &s);
    let (mut worst_e, mut worst_d) = (0.0f64, 0.0f64);
    for _ in 0..2000 {
        ConstrainedModel::<3, 3, 2, 2>::step(&ev, &mut s, 1e-3, &[0.0; 3]).unwrap();
        KaneModel::<3, 3, 1, 2, 2>::kane_step(&ev, &mut k, 1e-3, &[0.0; 3]).unwrap();
        let full = KaneModel::<3, 3, 1, 2, 2>::full(&ev, &k);
        worst_e = worst_e.max((energy(&ev, &full) - e0).abs() / e0.abs());
        let d = full
            .y
            .iter()
            .zip(&s.y)
            .chain(full.z.iter().zip(&s.z))
            .fold(0.0f64, |w, (a, b)| w.max((a - b).abs()));
        worst_d = worst_d.max(d);
    }
    eprintln!("four-bar kane: energy {worst_e:e}, apart {worst_d:e}");
    assert_eq!(
        ev.model.tables.kane_independent,
        vec![0],
        "the spec's crank rate"
    );
    assert!(worst_e < 1e-8, "energy drift {worst_e:e}");
    assert!(worst_d < 1e-6, "the two forms {worst_d:e} apart");
    let phi = &ev.run("constraint_residual", &[&k.y])[0];
    assert!(
        phi.iter()
            .all(|e| e.abs() <= runtime::kane::POSITION_TOLERANCE),
        "{phi:?}"
    );
    close(&k.y, &closed(k.y[0]), 1e-9, "the loop's configuration");
}

#[test]
fn a_partition_the_motion_passes_through_is_an_error_not_a_drift() {
    // The rocker's rate as the independent speed: at the rocker's dead
    // centres the crank turns on while the rocker stops, det B_d goes
    // through zero, and the step says so instead of integrating garbage.
    use runtime::constrained::ConstraintError;
    use runtime::kane::KaneModel;
    let text = std::fs::read_to_string(root("tests/models/four_bar.toml")).unwrap();
    let text = text.replace(
        r#"independent_speeds = ["omega_1"]"#,
        r#"independent_speeds = ["omega_3"]"#,
    );
    let spec = model_spec::parse(&text, "four_bar.toml").unwrap();
    let ev = Interpreted::new(&spec);
    assert_eq!(ev.model.tables.kane_independent, vec![2]);
    let (s, mut k) = kane_start(&ev);
    let e0 = energy(&ev, &s);
    let mut stopped = None;
    for n in 0..2000 {
        match KaneModel::<3, 3, 1, 2, 2>::kane_step(&ev, &mut k, 1e-3, &[0.0; 3]) {
            Ok(()) => {
                let full = KaneModel::<3, 3, 1, 2, 2>::full(&ev, &k);
                let e = (energy(&ev, &full) - e0).abs() / e0.abs();
                assert!(e < 1e-3, "drifting by {e:e} at step {n} without an error");
            }
            Err(e) => {
                stopped = Some((n, e));
                break;
            }
        }
    }
    let (n, e) = stopped.expect("the partition is singular on this motion");
    assert_eq!(e, ConstraintError::IndependentSpeeds);
    eprintln!("stopped at step {n}: {e}");
}
