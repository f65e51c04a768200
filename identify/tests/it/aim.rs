//! The AIM algebra (Sec. 4.6) along a simulated trajectory without noise:
//! with every non-aerodynamic active force known, q_aim = M zdot - q_act -
//! q_app - q_gyro is the aerodynamic load the simulator applied, to near
//! machine precision, and its coefficients are the applied ones.

use generated::racebike;
use identify::aim;
use nalgebra::{Matrix3, Vector3};
use runtime::bike::{Bike, FlatRoad, lean_angle};
use runtime::forces::aero;
use runtime::forces::internal::{self, Inputs};
use runtime::forces::tyre;
use runtime::integrate::{rk4_step_with, zdot};

#[test]
fn aim_force_equals_the_applied_aerodynamics_along_a_trajectory() {
    let bike = Bike::default_racebike();
    let mut s = sim::stability::upright(&bike, 55.0);
    // Some throttle and a little steering torque so that every term is at work.
    let u = Inputs {
        drive_torque: 250.0,
        steer_torque: 0.0,
        ..Default::default()
    };
    let m = &bike.model;
    let mut worst = 0.0f64;
    for k in 0..2000 {
        s = rk4_step_with(m, &s, 5e-4, k as f64 * 5e-4, &mut |_, st| {
            bike.loads(st, &u, &FlatRoad).q
        })
        .unwrap();
        if k % 200 != 199 {
            continue;
        }
        let l = bike.loads(&s, &u, &FlatRoad);
        let zd = zdot(m, &s, &l.q, 0.0).unwrap();
        // q_act without the aerodynamics: gravity, tyres, internal elements.
        let mut q_act = [0.0; 11];
        racebike::q_grav(m, &s.y, &mut q_act);
        for (c, f) in [(&l.contact_h, &l.tyre_h), (&l.contact_v, &l.tyre_v)] {
            for (a, b) in q_act.iter_mut().zip(tyre::generalized(c, f)) {
                *a += b;
            }
        }
        for (a, b) in q_act
            .iter_mut()
            .zip(internal::generalized(&bike.internal, &s.y, &s.z, &u))
        {
            *a += b;
        }
        let mut a = [[0.0; 3]; 3];
        racebike::f_AIC(m, &s.y, &mut a);
        let a_ic = Matrix3::from_fn(|i, j| a[i][j]);
        let a_ip = aero::patch_axes(&a_ic, &Vector3::z());
        let r = aim::per_sample(m, &s.y, &s.z, &zd, &q_act, &a_ip);
        let scale = l.aero.force_p.norm();
        worst = worst.max((r.force_p - l.aero.force_p).norm() / scale);
        worst = worst.max((r.moment_c1 - l.aero.moment_c).norm() / scale);
        // The coefficients are the applied ones.
        let l_ref = (l.contact_v.point - l.contact_h.point).norm();
        let (cf, _) = aim::coefficients(&r, l.aero.q_dyn, l_ref);
        let v = (s.z[0].powi(2) + s.z[1].powi(2) + s.z[2].powi(2)).sqrt();
        let (want, _) = aero::coefficients(&bike.aero, v, lean_angle(&a_ic, &Vector3::z()));
        assert!(
            (cf[0] - want[0]).abs() < 1e-9 && (cf[2] - want[2]).abs() < 1e-9,
            "c_D {} vs {}",
            cf[0],
            want[0]
        );
    }
    eprintln!("AIM along the trajectory: worst relative error {worst:e}");
    assert!(worst < 1e-9, "relative AIM error {worst:e}");
}

/// The tyre-load solve inside q_act (MODEL.md's reading) along a lap of the
/// race without noise: from the true state, acceleration, drive and brake
/// torques alone it recovers both normal loads, both longitudinal forces
/// and the rider's steering torque, and the AIM force is the applied
/// aerodynamics, to near machine precision.
#[test]
fn load_solve_recovers_tyre_loads_steering_torque_and_aero_along_the_race() {
    use identify::aim_loads;
    use sim::race::Settings;
    use sim::race::setup::Race;
    let mut race = Race::new("Sepang", 3).expect("race setup");
    let bike = race.bike.clone();
    let (mut worst_load, mut worst_torque, mut worst_aero, mut n) = (0.0f64, 0.0f64, 0.0f64, 0);
    let weight = 250.0 * 9.81;
    race.run(
        1,
        &Settings::default(),
        &mut |s| {
            // Every 0.5 s: braking, cornering, accelerating, the air and the kerbs alike.
            if (s.time * 100.0).round() as u64 % 50 != 0 {
                return;
            }
            let u = s.command.inputs;
            let known = Inputs {
                steer_torque: f64::NAN,
                ..u
            };
            let r = aim_loads::solve(&bike, s.state, &s.zdot, &known, &Vector3::z())
                .expect("the five internal rows are regular");
            let l = s.loads;
            for (got, want) in [
                (r.fz.0, l.tyre_h.fz),
                (r.fz.1, l.tyre_v.fz),
                (r.fx.0, l.tyre_h.fx),
                (r.fx.1, l.tyre_v.fx),
                (r.fy.0, l.tyre_h.fy),
                (r.fy.1, l.tyre_v.fy),
            ] {
                worst_load = worst_load.max((got - want).abs() / weight);
            }
            worst_torque = worst_torque.max((r.steer_torque - u.steer_torque).abs());
            let qa = aero::generalized(&l.aero);
            for i in 0..6 {
                worst_aero = worst_aero.max((r.q_aim[i] - qa[i]).abs() / weight);
            }
            for i in 6..11 {
                assert!(
                    r.q_aim[i].abs() < 1e-9 * weight,
                    "internal row {i} carries no AIM load"
                );
            }
            n += 1;
        },
        &mut |_| {},
    )
    .expect("the lap completes");
    eprintln!(
        "load solve: {n} samples, tyre forces {worst_load:.1e} of the weight, steering torque {worst_torque:.1e} N m, AIM {worst_aero:.1e} of the weight"
    );
    assert!(n > 250, "{n} samples");
    assert!(
        worst_load < 1e-9,
        "tyre forces: worst error {worst_load:e} of the weight"
    );
    assert!(
        worst_torque < 1e-6,
        "steering torque: worst error {worst_torque:e} N m"
    );
    assert!(
        worst_aero < 1e-9,
        "AIM vs applied aero: worst error {worst_aero:e} of the weight"
    );
}
