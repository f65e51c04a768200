//! Races the racing rider round circuits x seeds and prints one Markdown
//! table row per race: finished or where it stopped, best lap against its
//! plan, top speed and lean peaks. No files are written (the race alone).
//! The README's sweep table is this example's output.
//!
//! Run: `cargo run --release -p sim --example sweep -- [LAPS] [SEEDS] [TRACKS]`
//! with SEEDS as `1-5` or `1,3`, TRACKS comma-separated (default: all 14),
//! two races at a time (env `THREADS`). Env `DRAWN=1` races each seed's
//! drawn true bike (as `simulate --truth drawn`); `STEP` (s) integrates at
//! that step with the regulators redesigned for it as the control period
//! (the shipped default otherwise).

use std::sync::Mutex;

use runtime::bike::chassis_lean;
use sim::race::Settings;
use sim::race::output::Tally;
use sim::race::setup::Race;

/// One race's outcome as a table row.
fn race(track: &str, seed: u64, laps: u32) -> String {
    let setup = if std::env::var("DRAWN").is_ok() {
        let (team, _) = sim::truth::shipped_drawn_bike(seed).expect("a drawn bike");
        Race::with_bike(track, seed, team.bike)
    } else {
        Race::new(track, seed)
    };
    let mut race = match setup {
        Ok(r) => r,
        Err(e) => return format!("| {track} | {seed} | setup failed: {e} | | | | |"),
    };
    let step = std::env::var("STEP")
        .ok()
        .and_then(|x| x.parse::<f64>().ok())
        .unwrap_or(Settings::default().step);
    let settings = match race.settings_for_step(step) {
        Ok(s) => s,
        Err(e) => return format!("| {track} | {seed} | redesign failed: {e} | | | | |"),
    };
    let plan = race.rider.plan.time;
    let plan_top = race.rider.plan.v.iter().cloned().fold(0.0, f64::max) * 3.6;
    let model = race.bike.model.clone();
    let mut tally = Tally::default();
    let t0 = std::time::Instant::now();
    let r = race.run(
        laps,
        &settings,
        &mut |s| {
            let lean = chassis_lean(&model, &s.state.y, &s.loads.contact_h.axes[2]).to_degrees();
            tally.observe(s, lean);
        },
        &mut |_| {},
    );
    let wall = t0.elapsed().as_secs_f64();
    let sm = &tally.summary;
    let (top, left, right) = (sm.top_speed_kmh, sm.lean_left_deg, sm.lean_right_deg);
    match r {
        Ok(f) => {
            let best = f
                .lap_times
                .iter()
                .skip(1)
                .cloned()
                .fold(f64::INFINITY, f64::min);
            let best = if best.is_finite() {
                best
            } else {
                f.lap_times[0]
            };
            let worst = f.lap_times.iter().skip(1).cloned().fold(0.0, f64::max);
            format!(
                "| {track} | {seed} | {} laps | {best:.2} s ({:+.1} %, worst {:+.1} %) | {plan:.2} s | {top:.1} ({plan_top:.1}) km/h | {left:.1} / {right:.1} | {:.0}x |",
                f.lap_times.len(),
                100.0 * (best / plan - 1.0),
                100.0 * (worst / plan - 1.0),
                f.time / wall
            )
        }
        Err(stop) => format!(
            "| {track} | {seed} | **stopped**: lap {}, {:.0} m, {} | | {plan:.2} s | {top:.1} ({plan_top:.1}) km/h | {left:.1} / {right:.1} | |",
            stop.lap, stop.s, stop.cause
        ),
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let laps: u32 = a.get(1).and_then(|x| x.parse().ok()).unwrap_or(3);
    let seeds: Vec<u64> = match a.get(2) {
        Some(x) if x.contains('-') => {
            let (lo, hi) = x.split_once('-').unwrap();
            (lo.parse().unwrap()..=hi.parse().unwrap()).collect()
        }
        Some(x) => x.split(',').map(|s| s.parse().unwrap()).collect(),
        None => vec![1, 2],
    };
    let tracks: Vec<String> = match a.get(3) {
        Some(x) => x.split(',').map(String::from).collect(),
        None => runtime::track::BUILT_IN
            .iter()
            .map(|(n, _)| n.to_string())
            .collect(),
    };
    let jobs: Vec<(String, u64)> = tracks
        .iter()
        .flat_map(|t| seeds.iter().map(move |&s| (t.clone(), s)))
        .collect();
    let threads: usize = std::env::var("THREADS")
        .ok()
        .and_then(|x| x.parse().ok())
        .unwrap_or(2);
    let next = Mutex::new(0usize);
    let rows = Mutex::new(vec![String::new(); jobs.len()]);
    println!(
        "| circuit | seed | result | best lap (vs plan) | plan | top speed (plan) | lean L / R, deg | speed |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    std::thread::scope(|sc| {
        for _ in 0..threads {
            sc.spawn(|| {
                loop {
                    let i = {
                        let mut n = next.lock().unwrap();
                        *n += 1;
                        *n - 1
                    };
                    let Some((t, s)) = jobs.get(i) else { break };
                    let row = race(t, *s, laps);
                    eprintln!("{row}");
                    rows.lock().unwrap()[i] = row;
                }
            });
        }
    });
    for r in rows.into_inner().unwrap() {
        println!("{r}");
    }
}
