//! Criterion benchmark of the trajectory reconstruction (EKF and RTS
//! smoother, `identify::reconstruct`) on one simulated Sepang lap with the
//! shipped sensor noise and zeros, against the data preparation of the same
//! samples (`identify::prep::prepare`, which every identification runs) in
//! the same run. The target is 200,000 samples per second per core.
//!
//! Run: `cargo bench -p identify --bench reconstruct`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use identify::prep::{REQUIRED, logger_and_driveline, prepare};
use identify::reconstruct::{TUNING, reconstruct};
use runtime::team::team_bike;
use sim::race::Settings;
use sim::race::output::{Logging, record_race};
use sim::race::setup::Race;
use telemetry::gps::Reference;
use telemetry::{ChannelMap, read_csv};

fn bench_reconstruct(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("bike-aim-bench-recon-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut race = Race::new("Sepang", 1).expect("race setup");
    let logging = Logging {
        gps: Reference {
            lat: 2.76,
            lon: 101.74,
            alt: 20.0,
        },
        seed: 1,
        sensors: true,
        truth: sim::truth_table::TruthFormat::Npy,
    };
    record_race(
        &mut race,
        1,
        &Settings::default(),
        &dir,
        &logging,
        &mut |_| {},
        &mut |_| {},
    )
    .expect("recorded");
    let text = std::fs::read_to_string(dir.join("telemetry.csv")).unwrap();
    let tel = read_csv(&text, "telemetry.csv", &ChannelMap::default(), &REQUIRED).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let team = team_bike(None).unwrap();
    let (setup, driveline) = logger_and_driveline(&team).unwrap();
    let n = tel.column("Time").unwrap().len();
    let mut g = c.benchmark_group("reconstruct");
    g.throughput(criterion::Throughput::Elements(n as u64));
    g.sample_size(10);
    g.bench_function("ekf_rts_one_lap", |b| {
        b.iter(|| reconstruct(black_box(&tel), &team.bike.model, &setup, &TUNING).unwrap())
    });
    g.bench_function("baseline_data_preparation_one_lap", |b| {
        b.iter(|| prepare(black_box(&tel), &team.bike.model, &setup, &driveline).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench_reconstruct);
criterion_main!(benches);
