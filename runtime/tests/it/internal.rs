//! Suspension, steering, drive and brake elements: spring laws, the power of
//! their generalized forces, and the bike settling at rest near the static
//! pose of Table A.2 with the static load split of MODEL.md.

use runtime::bike::{Bike, FlatRoad};
use runtime::forces::internal::{self, Inputs, Spring};
use runtime::integrate::{State, rk4_step_with};

#[test]
fn spring_has_preload_rate_damping_and_end_stops() {
    let s = Spring {
        preload: 400.0,
        stiffness: 20e3,
        damping: 1500.0,
        travel_min: 0.0,
        travel_max: 0.135,
        stop_stiffness: 4e5,
    };
    assert_eq!(s.force(0.01, 0.0), 400.0 + 200.0);
    assert_eq!(s.force(0.01, 0.2), 600.0 + 300.0);
    assert_eq!(
        s.force(-0.002, 0.0),
        400.0 - 800.0,
        "the top-out stop takes the preload and pulls back beyond full extension"
    );
    assert!(
        (s.force(-1e-12, 0.0) - s.force(1e-12, 0.0)).abs() < 1e-6,
        "continuous at the top-out"
    );
    assert!(
        (s.force(0.14, 0.0) - (400.0 + 20e3 * 0.14 + 4e5 * 0.005)).abs() < 1e-9,
        "bottom-out stop"
    );
}

#[test]
fn internal_generalized_forces_do_the_work_of_the_elements() {
    let bike = Bike::default_racebike();
    let p = &bike.internal;
    let mut y = [0.0; 12];
    y[7] = -0.2;
    y[9] = 0.03;
    let z = [20.0, 0.0, 0.0, 0.1, -0.2, 0.3, 0.5, -0.4, 0.25, 70.0, 65.0];
    let u = Inputs {
        drive_torque: 120.0,
        brake_front: 80.0,
        brake_rear: 30.0,
        steer_torque: 6.0,
    };
    let q = internal::generalized(p, &y, &z, &u);
    let power: f64 = q.iter().zip(&z).map(|(a, b)| a * b).sum();
    let fork = p.fork.force(y[9], z[8]);
    let rear = p.rear.force(y[7] - p.theta_s_ext, z[6]);
    let expected = -fork * z[8] - rear * z[6]
        + (u.steer_torque - p.steer_damping * z[7]) * z[7]
        + u.drive_torque * (z[6] + z[10])
        - u.brake_front * (z[9] / p.brake_omega_reg).tanh() * z[9]
        - u.brake_rear * (z[10] / p.brake_omega_reg).tanh() * z[10];
    assert!((power - expected).abs() < 1e-9 * expected.abs());
    // The chassis and the translation feel none of it directly.
    assert!(q[..6].iter().all(|&x| x == 0.0));
}

#[test]
fn the_bike_settles_at_rest_near_its_static_pose() {
    let bike = Bike::default_racebike();
    let mut y = [0.0; 12];
    y[2] = 0.44;
    y[3] = 1.0;
    y[7] = (-12.0f64).to_radians();
    y[9] = 0.02;
    let mut s = State { y, z: [0.0; 11] };
    let u = Inputs::default();
    for k in 0..6000 {
        s = rk4_step_with(&bike.model, &s, 5e-4, k as f64 * 5e-4, &mut |_, st| {
            bike.loads(st, &u, &FlatRoad).q
        })
        .unwrap();
    }
    let l = bike.loads(&s, &u, &FlatRoad);
    let total = l.tyre_h.fz + l.tyre_v.fz;
    assert!(
        (total - 224.0 * 9.81).abs() < 1.0,
        "the tyres carry the weight: {total} N"
    );
    let front = l.tyre_v.fz / total;
    assert!((front - 0.486).abs() < 0.02, "front share {front}");
    assert!(
        (s.y[7].to_degrees() + 12.0).abs() < 1.5,
        "swingarm at {} deg (Table A.2: -12 deg)",
        s.y[7].to_degrees()
    );
    assert!(
        (0.01..0.04).contains(&s.y[9]),
        "fork sag {} m of 0.135 m",
        s.y[9]
    );
    // Regularised slips let a resting bike creep by millimetres per second while its pitch settles.
    assert!(
        s.z.iter().all(|v| v.abs() < 0.05),
        "at rest after 3 s: {:?}",
        s.z
    );
}
