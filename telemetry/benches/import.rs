//! Import speed of a race's telemetry, in bytes per second: bike-aim's CSV
//! (the 24 channels identify reads of 29, as `identify` reads a file)
//! against the bare csv crate splitting the same text into records (the
//! floor of any reader built on it), and MoTeC `.ld` against the motec-i2
//! crate decoding the same file. The race: 29 channels at 100 Hz for 20
//! minutes, quantised as the simulated logger writes them. The bytes are
//! borrowed, as `identify` imports them. Between iterations glibc hands the
//! columns' pages back to the kernel, so each import pays the page faults a
//! one-shot command pays; run the binary with
//! `GLIBC_TUNABLES=glibc.malloc.mmap_threshold=268435456:glibc.malloc.trim_threshold=1073741824:glibc.malloc.arena_max=1`
//! for the readers' speed on a kept heap (README, "Logger files").

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use telemetry::ld::{LdHeader, write_ld};
use telemetry::{ChannelMap, Telemetry, import};

/// 20 minutes at 100 Hz of every channel, values like a race's.
fn race() -> Telemetry {
    let n = 120_000;
    let chans: Vec<&telemetry::channels::Channel> = telemetry::channels::all().collect();
    let mut columns = Vec::new();
    for (k, c) in chans.iter().enumerate() {
        let span = (c.max - c.min).min(1e4);
        let mid = if c.name == "GPS_Latitude" {
            41.57
        } else if c.name == "GPS_Longitude" {
            2.26
        } else {
            c.min + 0.5 * span
        };
        let step = if c.name.starts_with("GPS_L") {
            1e-7
        } else {
            0.01
        };
        let amp = if c.name.starts_with("GPS_L") {
            1e-3
        } else {
            0.3 * span
        };
        let col: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 * 0.01;
                match c.name {
                    "Time" | "NTime" => i as f64 / 100.0,
                    "NLap" => (1 + i / 10_000) as f64,
                    _ => {
                        ((mid + amp * (t * (0.3 + 0.05 * k as f64)).sin()) / step).round()
                            / (1.0 / step).round()
                    }
                }
            })
            .collect();
        columns.push(col);
    }
    Telemetry {
        names: chans.iter().map(|c| c.name.to_string()).collect(),
        units: chans.iter().map(|c| c.unit.to_string()).collect(),
        columns,
    }
}

/// The channels `identify` reads (`identify::prep::REQUIRED`; a telemetry
/// bench may not depend on the identification).
const REQUIRED: [&str; 24] = [
    "Time",
    "NLap",
    "NTime",
    "vWhF",
    "vWhR",
    "aLean",
    "cWheelFn",
    "cWheelRn",
    "xSuspF",
    "xSuspR",
    "nEngine720",
    "MRiderTrq",
    "pBrakeF",
    "pBrakeR",
    "aSteer",
    "GPS_Latitude",
    "GPS_Longitude",
    "GPS_Altitude",
    "IMU_AccX",
    "IMU_AccY",
    "IMU_AccZ",
    "IMU_RateX",
    "IMU_RateY",
    "IMU_RateZ",
];

fn bench(c: &mut Criterion) {
    let tel = race();
    let mut csv = Vec::new();
    tel.write_csv(&mut csv).unwrap();
    let mut ld = Vec::new();
    write_ld(&mut ld, &tel, &LdHeader::default()).unwrap();
    let map = ChannelMap::default();

    let mut g = c.benchmark_group("csv");
    g.sample_size(10)
        .throughput(Throughput::Bytes(csv.len() as u64));
    g.bench_function("bike-aim import (24 of 29 channels)", |b| {
        b.iter(|| import(black_box(&csv[..]), "race.csv", &map, &REQUIRED, None).unwrap())
    });
    g.bench_function("baseline: csv crate records only", |b| {
        b.iter(|| {
            let mut r = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(black_box(&csv[..]));
            let mut rec = csv::ByteRecord::new();
            let mut fields = 0;
            while r.read_byte_record(&mut rec).unwrap() {
                fields += rec.len();
            }
            fields
        })
    });
    g.finish();

    let mut g = c.benchmark_group("ld");
    g.sample_size(10)
        .throughput(Throughput::Bytes(ld.len() as u64));
    g.bench_function("bike-aim import (24 of 29 channels)", |b| {
        b.iter(|| import(black_box(&ld[..]), "race.ld", &map, &REQUIRED, None).unwrap())
    });
    g.bench_function("baseline: motec-i2 decode of the same channels", |b| {
        b.iter(|| {
            let mut cursor = std::io::Cursor::new(black_box(&ld[..]));
            let mut r = motec_i2::LDReader::new(&mut cursor);
            let chans = r.read_channels().unwrap();
            chans
                .iter()
                .filter(|c| REQUIRED.contains(&c.name.as_str()))
                .map(|c| {
                    r.channel_data(c)
                        .unwrap()
                        .iter()
                        .map(|s| s.decode_f64(c))
                        .sum::<f64>()
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
