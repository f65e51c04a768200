//! Steady cornering: the trim of the full model on a circle leans as
//! Eq. 1.1 (tan phi = a_y / g) plus the toroidal tyres' geometry predict:
//! the contact moves towards the inside of the crown, so the bike leans
//! further by asin(rho sin phi' / (h - rho)) (Cossalter, ch. 4).

use runtime::bike::Bike;
use sim::trim;

#[test]
fn steady_turns_lean_as_eq_1_1_and_tyre_geometry_predict() {
    let bike = Bike::default_racebike();
    let g = bike.model.params().g;
    // Crown radius weighted by the static load split, CoG height of MODEL.md.
    let p = bike.model.params();
    let rho = 0.514 * p.rho_H + 0.486 * p.rho_V;
    let h = 0.595;
    for (v, r) in [(20.0, 50.0), (30.0, 100.0), (40.0, 150.0)] {
        let t = trim::steady_turn(&bike, v, r).expect("a steady turn exists below the grip limit");
        assert!(t.residual < 1e-8, "trim residual {}", t.residual);
        let speed = t.state.z[0].hypot(t.state.z[1]);
        assert!(
            (t.yaw_rate - speed / r).abs() < 1e-12,
            "steady turn of radius {r}"
        );
        let ideal = (v * v / (g * r)).atan();
        let predicted = ideal + (rho * ideal.sin() / (h - rho)).asin();
        let lean = -t.lean; // a left turn leans left (negative)
        assert!(lean > ideal, "the tyre width adds lean");
        assert!(
            (lean - predicted).abs() < 1.5f64.to_radians(),
            "v {v} R {r}: lean {:.2} deg, predicted {:.2} deg",
            lean.to_degrees(),
            predicted.to_degrees()
        );
        // A rider holds it with a modest steering torque.
        assert!(
            t.inputs.steer_torque.abs() < 40.0,
            "steering torque {}",
            t.inputs.steer_torque
        );
    }
}

#[test]
fn the_rider_holds_a_circle_and_recovers_from_a_kick() {
    use nalgebra::Vector3;
    use runtime::bike::{FlatRoad, lean_angle};
    use runtime::integrate::rk4_step_with;
    use sim::rider::CircleRider;
    let bike = Bike::default_racebike();
    let (v, r) = (30.0, 100.0);
    let rider = CircleRider::new(&bike, &FlatRoad, v, r).expect("trim and regulator");
    let mut s = rider.trim.state;
    // A kick of roll rate, steer rate and sideslip velocity.
    s.z[3] += 0.3;
    s.z[7] += 0.6;
    s.z[1] += 0.3;
    let h = 5e-4;
    let (mut worst_lean, mut worst_radius, mut worst_torque) = (0.0f64, 0.0f64, 0.0f64);
    for step in 0..(15.0 / h) as usize {
        let t = step as f64 * h;
        let u = rider.control(&s, t);
        s = rk4_step_with(&bike.model, &s, h, t, &mut |_, st| {
            bike.loads(st, &u, &FlatRoad).q
        })
        .expect("the rider keeps the bike finite");
        worst_torque = worst_torque.max(u.steer_torque.abs());
        if t > 5.0 {
            // After the kick has died out: on the circle at the trim lean.
            let mut m = [[0.0; 3]; 3];
            generated::racebike::f_AIC(&bike.model, &s.y, &mut m);
            let a_ic = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
            worst_lean = worst_lean.max((lean_angle(&a_ic, &Vector3::z()) - rider.trim.lean).abs());
            worst_radius = worst_radius
                .max(((Vector3::new(s.y[0], s.y[1], 0.0) - rider.centre).norm() - r).abs());
        }
    }
    assert!(
        worst_lean < 0.5f64.to_radians(),
        "lean error {} deg",
        worst_lean.to_degrees()
    );
    assert!(worst_radius < 0.5, "radius error {worst_radius} m");
    assert!(
        worst_torque < 80.0,
        "steering torque within a rider's strength: {worst_torque} N m"
    );
    // 15 s at 0.3 rad/s of yaw: more than two thirds of the circle, at 50 deg of lean.
    assert!(rider.trim.lean.to_degrees() < -45.0);
}

/// Coasting (drive off) quasi-steady trims against two independent paths,
/// at 10, 40 and 70 m/s and lateral accelerations up to 15 m/s^2:
/// straight, the deceleration is what drag, rolling resistance and the
/// wheels' spin inertia give in closed form (to 0.5 %: the closed form
/// leaves out the tyres' slip losses, 0.4 % at 10 m/s, 1e-4 above 50); in a
/// turn, the state integrated for 0.02 s with its inputs held slows at the
/// trim's rate (to 0.5 %; 0.06-0.37 % measured) and keeps its lean (the
/// trim is the motion, not just a root). And the coasting turn's lateral
/// limit lies above the steady turn's, by more at speed (the steady rear
/// spends its friction ellipse on the drive that holds the speed against
/// the lean-dependent drag).
#[test]
fn coasting_turns_slow_as_drag_says_and_outcorner_steady_ones_at_speed() {
    use nalgebra::Vector3;
    use runtime::bike::{FlatRoad, chassis_lean};
    use runtime::integrate::{State, rk4_step_with};
    let bike = Bike::default_racebike();
    let p = bike.model.params();
    let mass: f64 = bike.model.body_masses().iter().sum();
    let (rh, rv) = (p.r_H(), p.r_V());
    let mass_eff = mass + p.Theta_Hyy / (rh * rh) + p.Theta_Vyy / (rv * rv);
    let speed = |s: &State| s.z[0].hypot(s.z[1]);
    let mut straight = trim::straight(&bike, 10.0).unwrap();
    for (v, lateral) in [
        (10.0, [5.0, 15.0]),
        (40.0, [10.0, 14.0]),
        (70.0, [6.0, 14.0]),
    ] {
        straight = trim::straight_from(&bike, &straight, v).unwrap();
        let c = &trim::coasting_turns_from(&bike, &straight, &[0.0])[0];
        assert!(c.residual < 1e-8, "residual {}", c.residual);
        assert_eq!(c.inputs.drive_torque, 0.0);
        let l = bike.loads(&c.state, &c.inputs, &FlatRoad);
        let resist = -l.aero.force_p.x + bike.tyre_h.f_rr * (l.tyre_h.fz + l.tyre_v.fz);
        let closed = -resist / mass_eff;
        assert!(
            (c.a_x - closed).abs() < 5e-3 * closed.abs(),
            "{v} m/s: coasting deceleration {} against drag and rolling resistance {closed}",
            c.a_x
        );
        for a_y in lateral {
            let turn = trim::coasting_turns_from(&bike, &straight, &[a_y / (v * v)])
                .pop()
                .unwrap_or_else(|| panic!("a coasting turn at {v} m/s, {a_y} m/s^2"));
            assert!(
                turn.a_x < c.a_x,
                "the lean adds drag: {} < {}",
                turn.a_x,
                c.a_x
            );
            let mut s = turn.state;
            let h = 5e-4;
            for step in 0..40 {
                s = rk4_step_with(&bike.model, &s, h, step as f64 * h, &mut |_, st| {
                    bike.loads(st, &turn.inputs, &FlatRoad).q
                })
                .unwrap();
            }
            let a_sim = (speed(&s) - speed(&turn.state)) / 0.02;
            assert!(
                (a_sim - turn.a_x).abs() < 5e-3 * turn.a_x.abs(),
                "{v} m/s, {a_y} m/s^2: simulated {a_sim} m/s^2 against the trim's {}",
                turn.a_x
            );
            let lean = chassis_lean(&bike.model, &s.y, &Vector3::z());
            assert!(
                (lean - turn.lean).abs() < 0.1f64.to_radians(),
                "{v} m/s, {a_y} m/s^2: lean {} against the trim's {}",
                lean.to_degrees(),
                turn.lean.to_degrees()
            );
        }
    }
    // Lateral limits, steady and coasting, at 20 and 60 m/s.
    let mut st = trim::straight(&bike, 20.0).unwrap();
    let mut gain = Vec::new();
    for v in [20.0, 60.0] {
        st = trim::straight_from(&bike, &st, v).unwrap();
        let probe: Vec<f64> = (1..=80).map(|j| j as f64 * 0.25 / (v * v)).collect();
        let steady = trim::turns_from(&bike, &st, &probe).len() as f64 * 0.25;
        let coasting = trim::coasting_turns_from(&bike, &st, &probe).len() as f64 * 0.25;
        gain.push(coasting / steady);
    }
    // 15.0 against 13.5 m/s^2 at 20 m/s, 14.75 against 8.75 at 60.
    assert!(
        gain[0] > 1.0 && gain[0] < 1.2 && gain[1] > 1.5,
        "limit gains {gain:?}"
    );
}

/// The kept-Jacobian continuation (`trim::turns_from`: secant predictor,
/// the last Jacobian reused) finds the same steady turns as Newton afresh
/// from the previous trim at every step (`trim::newton_turns_from`), the
/// route it replaced: every trim both reach agrees to 1e-8 in every unknown
/// the trim holds, at 20 and 60 m/s both ways, up to the 0.25 m/s^2 grid
/// of the schedule's limit probe; and it reaches at least as far.
#[test]
fn the_kept_jacobian_continuation_finds_newtons_trims() {
    let bike = Bike::default_racebike();
    let mut straight = trim::straight(&bike, 10.0).expect("straight running");
    for v in [20.0, 40.0, 60.0] {
        straight = trim::straight_from(&bike, &straight, v).expect("straight running");
        if v == 40.0 {
            continue;
        }
        for sign in [1.0, -1.0] {
            let ks: Vec<f64> = (1..=60).map(|j| sign * j as f64 * 0.25 / (v * v)).collect();
            let kept = trim::turns_from(&bike, &straight, &ks);
            let newton = trim::newton_turns_from(&bike, &straight, &ks);
            eprintln!(
                "{v} m/s, sign {sign}: kept {} trims, Newton {}",
                kept.len(),
                newton.len()
            );
            assert!(newton.len() > 20 && kept.len() >= newton.len());
            for (a, b) in kept.iter().zip(&newton) {
                let d = a
                    .state
                    .y
                    .iter()
                    .zip(&b.state.y)
                    .chain(a.state.z.iter().zip(&b.state.z))
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
                    .max((a.inputs.steer_torque - b.inputs.steer_torque).abs() * 1e-2)
                    .max((a.inputs.drive_torque - b.inputs.drive_torque).abs() * 1e-3);
                assert!(
                    d < 1e-8,
                    "{v} m/s, lean {:.1} deg: {d:e}",
                    b.lean.to_degrees()
                );
            }
        }
    }
}

/// A braking turn (`trim::braking_from`): the coasting turn at 30 m/s and
/// 6 m/s^2 with 400 N m on the front brake is an equilibrium of the
/// equations (residual below 1e-8) that slows by the brake's force on the
/// effective mass more than the coasting turn (Newton: the brake torque
/// over its lever from the front axle to the contact point on the leaned
/// toroidal tyre, on the mass with the wheels' inertia, within 2 %);
/// ridden open loop from it for 0.2 s at 1 ms steps with its own steering
/// torque the lean holds (within 0.5 deg), and with the coasting turn's
/// torque instead (what the rider's schedule holds under braking) the
/// bike stands up by several times that. The difference is the front
/// brake's pull at the bars (`Bike::front_fx_steer_moment`, within 12 %,
/// an independent path: the moment of one force about the steering axis
/// against the equilibrium of the whole model), and the coasting torque
/// held against that pull, as the rider does, keeps the lean within a
/// tenth of the drift without.
#[test]
fn a_braking_turn_needs_its_own_steering_torque() {
    use runtime::bike::{FlatRoad, chassis_lean};
    use runtime::integrate::rk4_step_with;
    let bike = Bike::default_racebike();
    let p = bike.model.params();
    let (v, a_y, brake) = (30.0, 6.0, 400.0);
    let mut straight = trim::straight(&bike, 10.0).unwrap();
    straight = trim::straight_from(&bike, &straight, v).unwrap();
    let kappa = a_y / (v * v);
    let coasting = trim::coasting_turns_from(&bike, &straight, &[kappa])
        .pop()
        .expect("a coasting turn");
    let braking = trim::braking_from(&bike, &coasting, kappa, brake).expect("a braking turn");
    assert!(braking.residual < 1e-8, "residual {}", braking.residual);
    assert_eq!(braking.inputs.brake_front, brake);
    let mass: f64 = bike.model.body_masses().iter().sum();
    let (rh, rv) = (p.r_H(), p.r_V());
    let mass_eff = mass + p.Theta_Hyy / (rh * rh) + p.Theta_Vyy / (rv * rv);
    let extra = coasting.a_x - braking.a_x;
    // The brake torque acts on the road through the lever from the front
    // axle to the contact point: on the toroidal tyre at 36 deg of lean
    // the contact lies inboard on the crown, 0.273 m from the axle against
    // the 0.294 m rolling radius (so the front force, 1,453 N, is 7 % more
    // than the torque over the rolling radius).
    let l = bike.loads(&braking.state, &braking.inputs, &FlatRoad);
    let c = &l.contact_v;
    let mut centre = [0.0; 3];
    generated::racebike::f_rV1I(&bike.model, &braking.state.y, &mut centre);
    let axle = c.axes[1] * c.lean.cos() + c.axes[2] * c.lean.sin();
    let d = c.point - nalgebra::Vector3::from(centre);
    let lever = (d - axle * d.dot(&axle)).norm();
    assert!(lever < 0.95 * rv, "lever {lever} m, rolling radius {rv} m");
    let newton = brake / (lever * mass_eff);
    assert!(
        (extra / newton - 1.0).abs() < 0.02,
        "the brake slows the turn by {extra} m/s^2, Newton says {newton}"
    );
    let lean_after = |steer: f64| {
        let inputs = runtime::forces::internal::Inputs {
            steer_torque: steer,
            ..braking.inputs
        };
        let mut s = braking.state;
        for k in 0..200 {
            s = rk4_step_with(&bike.model, &s, 1e-3, k as f64 * 1e-3, &mut |_, st| {
                bike.loads(st, &inputs, &FlatRoad).q
            })
            .unwrap();
        }
        chassis_lean(&bike.model, &s.y, &nalgebra::Vector3::z())
    };
    let lean0 = chassis_lean(&bike.model, &braking.state.y, &nalgebra::Vector3::z());
    let own = lean_after(braking.inputs.steer_torque) - lean0;
    let coasting_torque = lean_after(coasting.inputs.steer_torque) - lean0;
    println!(
        "lean {:.2} deg; steering torque {:.1} N m braking, {:.1} coasting; after 0.2 s the lean moved {:.3} deg with its own, {:.3} deg with the coasting torque",
        lean0.to_degrees(),
        braking.inputs.steer_torque,
        coasting.inputs.steer_torque,
        own.to_degrees(),
        coasting_torque.to_degrees()
    );
    assert!(own.abs() < 0.5f64.to_radians(), "{}", own.to_degrees());
    assert!(
        coasting_torque.abs() > 4.0 * own.abs().max(0.1f64.to_radians()),
        "{} against {}",
        coasting_torque.to_degrees(),
        own.to_degrees()
    );
    // What the braking turn asks beyond the coasting one is the front
    // brake's pull at the bars: the moment of the front longitudinal force
    // about the steering axis (+60.5 N m against the -56.0 N m the torque
    // changes by; nothing at the coasting turn, whose front rolls free).
    let pull = bike.front_fx_steer_moment(&braking.state, &l);
    let coasting_loads = bike.loads(&coasting.state, &coasting.inputs, &FlatRoad);
    let coasting_pull = bike.front_fx_steer_moment(&coasting.state, &coasting_loads);
    let asked = braking.inputs.steer_torque - coasting.inputs.steer_torque;
    println!(
        "bar pull {pull:.1} N m braking, {coasting_pull:.2} coasting; the torque asked {asked:.1}"
    );
    assert!(coasting_pull.abs() < 1.0, "{coasting_pull}");
    assert!(
        (pull / -asked - 1.0).abs() < 0.12,
        "pull {pull} N m against {asked}"
    );
    // Held against (the rider's `rider_bar_hold`), the coasting torque
    // keeps the braking turn's lean within a tenth of the drift without.
    let held = lean_after(coasting.inputs.steer_torque - pull) - lean0;
    println!(
        "held against the pull, the lean moved {:.3} deg",
        held.to_degrees()
    );
    assert!(
        held.abs() < 0.1 * coasting_torque.abs(),
        "{} against {}",
        held.to_degrees(),
        coasting_torque.to_degrees()
    );
}
