//! Rides laps of a circuit with the racing rider and prints, every `EVERY`
//! metres of the race line, the speed against the plan's, throttle,
//! brake, wheel loads, slip and lateral error: where the lap time goes.
//!
//! Run: `cargo run --release -p sim --example race_trace -- [TRACK] [LAPS]`
//! (env: `STEP` integration step in s, `CONTROL` steps per rider command,
//! `EVERY` print spacing in m, `QUIET=1` only the result).

use sim::race::Settings;
use sim::race::setup::Race;

fn env(k: &str, d: f64) -> f64 {
    std::env::var(k)
        .ok()
        .and_then(|x| x.parse().ok())
        .unwrap_or(d)
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let name = a.get(1).cloned().unwrap_or("Sepang".into());
    let laps: u32 = a.get(2).and_then(|x| x.parse().ok()).unwrap_or(1);
    let t0 = std::time::Instant::now();
    let mut race = Race::new(&name, 1).expect("race setup");
    println!(
        "setup {:.2?}, plan {:.2} s, plan top speed {:.1} km/h",
        t0.elapsed(),
        race.rider.plan.time,
        race.rider.plan.v.iter().cloned().fold(0.0, f64::max) * 3.6
    );
    let settings = Settings {
        step: env("STEP", Settings::default().step),
        control_every: env("CONTROL", Settings::default().control_every as f64) as usize,
        ..Settings::default()
    };
    let every = env("EVERY", 100.0);
    let quiet = std::env::var("QUIET").is_ok();
    let plan = race.rider.plan.clone();
    let mut next = 0.0;
    let t1 = std::time::Instant::now();
    let r = race.run(
        laps,
        &settings,
        &mut |s| {
            let c = s.command;
            if quiet || (c.s_line < next && next - c.s_line < 1000.0) {
                return;
            }
            next = (c.s_line / every).floor() * every + every;
            let i = ((c.s_line / (plan.s[1] - plan.s[0])) as usize) % plan.v.len();
            println!(
                "t {:7.2} s {:6.0} v {:5.1} plan {:5.1} thr {:.2} gear {} pF {:5.1} bar FzF {:5.0} FzR {:5.0} slipR {:6.3} n {:5.2}",
                s.time,
                c.s_line,
                s.state.z[0].hypot(s.state.z[1]) * 3.6,
                plan.v[i] * 3.6,
                c.throttle,
                c.gear,
                c.p_brake.0 / 1e5,
                s.loads.tyre_v.fz,
                s.loads.tyre_h.fz,
                s.loads.tyre_h.slip_x,
                c.n_line
            );
        },
        &mut |_| {},
    );
    let el = t1.elapsed();
    match r {
        Ok(f) => println!(
            "laps {:?}, {:.2?} ({:.0}x real time), energy error {:.2e} of gross work",
            f.lap_times,
            el,
            f.time / el.as_secs_f64(),
            ((f.energy.1 - f.energy.0) - f.work).abs() / f.gross_work
        ),
        Err(stop) => println!("{stop} after {el:.2?}"),
    }
}
