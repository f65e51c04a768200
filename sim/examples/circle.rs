//! Rides the full model around a circle with `sim::rider::CircleRider`
//! (steady-turn trim plus LQR on steering and drive torque) and prints lean,
//! speed, radius and steering torque once a second.
//!
//! Run: `cargo run --release -p sim --example circle -- V R SECONDS [KICK]`
//! (KICK: an initial roll-rate disturbance, rad/s).

use nalgebra::Vector3;
use runtime::bike::{Bike, FlatRoad, lean_angle};
use runtime::integrate::rk4_step_with;
use sim::rider::CircleRider;

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|x| x.parse().expect("numbers"))
        .collect();
    let (v, radius, secs) = (
        a.first().copied().unwrap_or(30.0),
        a.get(1).copied().unwrap_or(100.0),
        a.get(2).copied().unwrap_or(10.0),
    );
    let bike = Bike::default_racebike();
    let rider =
        CircleRider::new(&bike, &FlatRoad, v, radius).expect("a steady turn below the grip limit");
    println!(
        "trim lean {:.2} deg, steer torque {:.2} N m, drive {:.1} N m",
        rider.trim.lean.to_degrees(),
        rider.trim.inputs.steer_torque,
        rider.trim.inputs.drive_torque
    );
    let mut s = rider.trim.state;
    if let Some(kick) = a.get(3) {
        s.z[3] += kick;
        s.z[7] += 2.0 * kick;
        s.z[1] += kick;
    }
    let h = 5e-4;
    for step in 0..(secs / h) as usize {
        let t = step as f64 * h;
        let u = rider.control(&s, t);
        s = match rk4_step_with(&bike.model, &s, h, t, &mut |_, st| {
            bike.loads(st, &u, &FlatRoad).q
        }) {
            Ok(n) => n,
            Err(e) => return println!("{e}"),
        };
        if step % 2000 == 1999 {
            let mut m = [[0.0; 3]; 3];
            generated::racebike::f_AIC(&bike.model, &s.y, &mut m);
            let a_ic = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
            let r_now = (Vector3::new(s.y[0], s.y[1], 0.0) - rider.centre).norm();
            println!(
                "t {:5.2}: lean {:7.2} deg, speed {:6.2} m/s, radius {:7.2} m, steer torque {:6.2}",
                t + h,
                lean_angle(&a_ic, &Vector3::z()).to_degrees(),
                s.z[0].hypot(s.z[1]),
                r_now,
                u.steer_torque
            );
        }
    }
}
