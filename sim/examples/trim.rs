//! Steady-turn trims of the full model (`sim::trim`): lean against
//! Eq. 1.1, steer angle, steering and drive torque.
//!
//! Run: `cargo run --release -p sim --example trim`. Near the grip limit
//! (e.g. 50 m/s on a 200 m radius) the continuation finds no trim.
fn main() {
    let bike = runtime::bike::Bike::default_racebike();
    for (v, r) in [
        (20.0, 50.0),
        (30.0, 100.0),
        (40.0, 150.0),
        (50.0, 200.0),
        (30.0, -60.0),
    ] {
        match sim::trim::steady_turn(&bike, v, r) {
            Some(t) => println!(
                "v {v} R {r}: lean {:.2} deg (Eq. 1.1: {:.2}), steer {:.3} deg, tau {:.2} N m, drive {:.1} N m, residual {:.1e}",
                t.lean.to_degrees(),
                -(v * v / (9.81 * r)).atan().to_degrees(),
                t.state.y[8].to_degrees(),
                t.inputs.steer_torque,
                t.inputs.drive_torque,
                t.residual
            ),
            None => println!("v {v} R {r}: no trim"),
        }
    }
}
