//! What the sideslip closure costs the identification: the telemetry gives
//! the course (GPS), not the chassis heading, and `identify` closes the
//! lateral balance by choosing the sideslip so that the AIM side force
//! vanishes (c_Y = 0 by assumption). Along one lap of Sepang, on the true
//! trajectory (no sensors, no preparation), every sample leaned more than
//! 0.5 rad above 30 m/s is identified (a) with the true heading and (b)
//! with the sideslip solved; printed are the mean coefficient errors
//! against what the simulator applied, the heading correction the closure
//! makes and the sensitivity of c_Y to the heading.
//!
//! Run: `cargo run --release -p identify --example sideslip_cost`

use identify::pipeline::{WarmStart, per_sample_at, per_sample_from};
use identify::prep::Prepared;
use sim::race::Settings;
use sim::race::setup::Race;

/// A true sample and the coefficients the simulator applied at it.
struct Applied {
    sample: Prepared,
    force: [f64; 3],
    moment: [f64; 3],
    lean: f64,
}

fn main() {
    let mut race = Race::new("Sepang", 2).expect("race setup");
    let mut lap: Vec<Applied> = Vec::new();
    race.run(
        1,
        &Settings::default(),
        &mut |s| {
            let a = s.loads.aero;
            let l = (s.loads.contact_v.point - s.loads.contact_h.point).norm();
            let m = a.moment_p / (a.q_dyn * l);
            lap.push(Applied {
                sample: Prepared::exact(
                    s.time,
                    s.lap,
                    s.lap_time,
                    *s.state,
                    s.zdot,
                    s.command.inputs,
                ),
                force: [
                    -a.force_p.x / a.q_dyn,
                    a.force_p.y / a.q_dyn,
                    a.force_p.z / a.q_dyn,
                ],
                moment: [m.x, m.y, m.z],
                lean: s.loads.contact_h.lean,
            });
        },
        &mut |_| {},
    )
    .expect("the lap completes");
    let bike = &race.bike;
    let (mut err, mut heading, mut n) = ([[0.0f64; 6]; 2], 0.0, 0);
    for x in lap.iter().step_by(5) {
        if x.sample.v < 30.0 || x.lean.abs() < 0.5 {
            continue;
        }
        let (Some(exact), Some((closed, start))) = (
            per_sample_at(bike, &x.sample),
            per_sample_from(bike, &x.sample, WarmStart::default()),
        ) else {
            continue;
        };
        for (e, load) in err.iter_mut().zip([exact, closed]) {
            let (f, m) = load.coefficients();
            for q in 0..3 {
                e[q] += (f[q] - x.force[q]).abs();
                e[3 + q] += (m[q] - x.moment[q]).abs();
            }
        }
        heading += start.sideslip.abs();
        n += 1;
    }
    let mean = |e: &[f64; 6]| e.map(|v| format!("{:.5}", v / n as f64)).join("  ");
    println!(
        "{n} samples, |lean| > 0.5 rad, v > 30 m/s: mean |error| of c_D c_Y c_L roll pitch yaw"
    );
    println!("  true heading          : {}", mean(&err[0]));
    println!("  sideslip closure      : {}", mean(&err[1]));
    let dh = (heading / n as f64).to_degrees();
    println!(
        "  heading correction {dh:.4} deg on average; c_Y moves {:.3} per degree of heading",
        err[1][1] / n as f64 / dh
    );
}
