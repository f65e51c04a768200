//! Is straight running of the thesis-parameter bike stabilisable by steering
//! torque alone? Discrete LQR (Riccati iteration) on the linearised model at
//! several speeds; prints the largest closed-loop growth rate.
//!
//! Run: `cargo run --release -p sim --example lqr`.
//!
//! Finding (2026-12-14): yes. Open loop the weave grows at up to +6.8 1/s
//! (examples/modes.rs); full-state feedback on the steering torque alone
//! brings every mode to a non-positive real part from 20 to 80 m/s, so a
//! gain-scheduled state-feedback rider can race the thesis-parameter bike.
//! The weights here are a first guess (the gains are large); a rider model
//! must also limit the torque to what a rider applies (tens of N m).

use nalgebra::DMatrix;
use runtime::bike::{Bike, FlatRoad};
use sim::rider::dlqr;
use sim::stability::{discretise, linearise, modes, straight_running};

fn main() {
    let bike = Bike::default_racebike();
    for v in [20.0, 40.0, 60.0, 80.0] {
        let (a, b) = linearise(
            &bike,
            &FlatRoad,
            &straight_running(&bike, &FlatRoad, v).expect("the bike settles"),
        );
        let b = DMatrix::from_column_slice(23, 1, b.as_slice());
        let (ad, bd) = discretise(&a, &b, 2e-3);
        // Penalise lean (e1), roll rate, yaw rate, steer angle and rate, lateral velocity.
        let mut q = DMatrix::zeros(23, 23);
        for (i, w) in [
            (4, 400.0),
            (15, 10.0),
            (17, 10.0),
            (8, 10.0),
            (19, 1.0),
            (13, 1.0),
        ] {
            q[(i, i)] = w;
        }
        let k = dlqr(&ad, &bd, &q, &DMatrix::from_element(1, 1, 1e-4))
            .expect("Riccati iteration converges");
        let open = modes(&a)[0].0;
        let closed = modes(&(&a - &b * &k))[0].0;
        println!(
            "v {v}: largest growth open loop {open:.3} 1/s, closed loop {closed:.3} 1/s; |K| = {:.1}",
            k.norm()
        );
    }
}
