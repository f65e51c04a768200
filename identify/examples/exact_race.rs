//! Races the nominal bike with the sensors exact (no noise, quantisation or
//! zero offsets) into a directory, for checks of the identification's own
//! error (the reconstruction, the closure) apart from the sensors'.
//!
//! Run: `cargo run --release -p identify --example exact_race -- TRACK LAPS SEED OUT_DIR`

use sim::race::Settings;
use sim::race::output::{Logging, record_race};
use sim::race::setup::Race;
use telemetry::gps::Reference;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, track, laps, seed, out] = &args[..] else {
        eprintln!("usage: exact_race TRACK LAPS SEED OUT_DIR");
        std::process::exit(2);
    };
    let (laps, seed): (u32, u64) = (laps.parse().expect("laps"), seed.parse().expect("seed"));
    let dir = std::path::Path::new(out);
    std::fs::create_dir_all(dir).expect("output directory");
    let mut race = Race::new(track, seed).expect("race setup");
    let logging = Logging {
        gps: Reference {
            lat: 2.76,
            lon: 101.74,
            alt: 20.0,
        },
        seed,
        sensors: false,
        truth: sim::truth_table::TruthFormat::Npy,
    };
    let rec = record_race(
        &mut race,
        laps,
        &Settings::default(),
        dir,
        &logging,
        &mut |_| {},
        &mut |_| {},
    )
    .expect("recorded");
    println!("{:?}", rec.result);
}
