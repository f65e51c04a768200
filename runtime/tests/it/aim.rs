//! The AIM algebra (Sec. 4.6) along a simulated trajectory without noise:
//! with every non-aerodynamic active force known, q_aim = M zdot - q_act -
//! q_app - q_gyro is the aerodynamic load the simulator applied, to near
//! machine precision, and its coefficients are the applied ones.

use generated::racebike;
use nalgebra::{Matrix3, Vector3};
use runtime::aim;
use runtime::bike::{Bike, FlatRoad, lean_angle};
use runtime::forces::aero;
use runtime::forces::internal::{self, Inputs};
use runtime::forces::tyre;
use runtime::integrate::{rk4_step_with, zdot};

#[test]
fn aim_force_equals_the_applied_aerodynamics_along_a_trajectory() {
    let bike = Bike::default_racebike();
    let mut s = runtime::stability::upright(&bike, 55.0);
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
