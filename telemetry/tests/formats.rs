//! Logger formats on real files and round trips: the DFR `.ld` (all 29
//! channels as its README gives them, decoded independently with
//! gotzl/ldparser), RaceChrono CSV v3 (preamble, three header rows,
//! repeated names, unix time, duplicated and irregular timestamps), MoTeC
//! and AiM CSV exports, the `.ld` and MoTeC CSV writers, `.ldx` beacons;
//! and one time base (rows merged, irregular rows resampled).

use telemetry::ld::{LdFile, LdHeader, ldx, write_ld};
use telemetry::motec_csv::{Session, write_motec_csv};
use telemetry::{ChannelMap, Format, Telemetry, TelemetryError, import};

const LD: &str = "tests/data/motec_ld_dfr_fsae/output.ld";
const RC: &str = "tests/data/racechrono_tianma/session_20251231_111318_tianma_lap9_v3.csv";

fn fixture(rel: &str) -> Vec<u8> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn map(pairs: &[(&str, &str)]) -> ChannelMap {
    let body: String = pairs
        .iter()
        .map(|(k, v)| format!("{k} = \"{v}\"\n"))
        .collect();
    ChannelMap::from_toml(&format!("[channels]\n{body}"), "map.toml").unwrap()
}

fn range(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

#[test]
fn the_dfr_ld_has_its_29_channels_with_the_readme_values() {
    let bytes = fixture(LD);
    let ld = LdFile::parse(&bytes, "output.ld").unwrap();
    let h = &ld.header;
    assert_eq!(
        (
            h.date.as_str(),
            h.driver.as_str(),
            h.vehicle.as_str(),
            h.venue.as_str()
        ),
        (
            "16/07/2024",
            "Reid Minton",
            "Baller Mobile",
            "Pedestrian Promenade"
        )
    );
    assert_eq!(ld.channels.len(), 29);
    let want: [(&str, &str, u16); 29] = [
        ("Engine RPM", "rpm", 21),
        ("Wheel Speed", "ft/s", 10),
        ("Eng Oil Pres", "V", 10),
        ("Front Brakes Pres", "psi", 10),
        ("Rear Brakes Pres", "psi", 10),
        ("Steered Angle", "deg", 10),
        ("Throttle Pos", "%", 21),
        ("Inlet Air Temp", "C", 1),
        ("Inlet Manifold Pres", "kPa", 21),
        ("Exhaust Lambda", "LA", 21),
        ("Ignition Timing", "deg", 21),
        ("ECU Battery Voltage", "V", 1),
        ("Fuel Open Time", "ms", 21),
        ("Coolant Temp", "C", 1),
        ("Frequency 1", "Hz", 10),
        ("Frequency 2", "Hz", 10),
        ("Frequency 3", "Hz", 10),
        ("Frequency 4", "Hz", 10),
        ("Driven Avg Wheel Speed", "ft/s", 10),
        ("Non-Driven Avg Wheel Speed", "ft/s", 10),
        ("Ignition Compensation", "deg", 10),
        ("Ignition Cut Percentage", "%", 10),
        ("Driven Wheel Speed #2", "ft/s", 10),
        ("Barometer", "kPa", 21),
        ("Analog Input #1", "V", 10),
        ("Analog Input #3", "V", 10),
        ("Analog Input #5", "V", 10),
        ("Analog Input #7", "V", 10),
        ("Analog Input #8", "V", 10),
    ];
    for (c, (name, unit, rate)) in ld.channels.iter().zip(want) {
        assert_eq!(
            (c.name.as_str(), c.unit.as_str(), c.rate),
            (name, unit, rate)
        );
        // ~548 s at every rate.
        let secs = c.count as f64 / c.rate as f64;
        assert!((547.0..549.0).contains(&secs), "{name}: {secs} s");
    }
    // The README's sanity values (decoded with gotzl/ldparser).
    let values = |n: &str| ld.channel(n).unwrap().values(&bytes);
    let rpm = values("Engine RPM");
    let mean = rpm.iter().sum::<f64>() / rpm.len() as f64;
    assert_eq!(range(&rpm), (0.0, 7758.6064453125));
    assert!((mean - 2575.09).abs() < 0.01, "{mean}");
    assert!((range(&values("Wheel Speed")).1 - 43.058).abs() < 1e-3);
    let brake = range(&values("Front Brakes Pres"));
    assert!((brake.0 - 11.496).abs() < 1e-3 && (brake.1 - 309.632).abs() < 1e-3);
    let steer = range(&values("Steered Angle"));
    assert!((steer.0 + 80.707).abs() < 1e-3 && (steer.1 - 88.191).abs() < 1e-3);
}

#[test]
fn an_ld_imports_onto_the_fastest_rate_with_units_converted() {
    let bytes = fixture(LD);
    let m = map(&[("vWhR", "Wheel Speed"), ("nEngine720", "Engine RPM")]);
    let imp = import(
        bytes.clone(),
        "output.ld",
        &m,
        &["Time", "vWhR", "nEngine720"],
        None,
    )
    .unwrap();
    assert_eq!(imp.format, Format::MotecLd);
    let tel = &imp.telemetry;
    let t = tel.column("Time").unwrap();
    // 21 Hz, the engine speed's rate; the wheel speed (10 Hz) interpolated.
    assert!((t[1] - 1.0 / 21.0).abs() < 1e-15);
    assert_eq!(
        tel.column("nEngine720").unwrap()[..100],
        LdFile::parse(&bytes, "x")
            .unwrap()
            .channel("Engine RPM")
            .unwrap()
            .values(&bytes)[..100]
    );
    // At whole seconds the 21 Hz grid meets the 10 Hz samples.
    let v = tel.column("vWhR").unwrap();
    let raw = LdFile::parse(&bytes, "x")
        .unwrap()
        .channel("Wheel Speed")
        .unwrap()
        .values(&bytes);
    for m in [30, 100, 200, 400] {
        assert!(
            (v[21 * m] - raw[10 * m] * 1.09728).abs() < 1e-9,
            "ft/s -> km/h at {m} s"
        );
    }
    assert!(raw.iter().filter(|&&x| x > 10.0).count() > 1000);
    assert!(
        imp.notes
            .iter()
            .any(|n| n.contains("resampled onto one base of 21 Hz")),
        "{:?}",
        imp.notes
    );
    // A car's steering wheel turns beyond a motorcycle's plausible steer.
    let e = import(
        bytes.clone(),
        "output.ld",
        &map(&[("aSteer", "Steered Angle")]),
        &["aSteer"],
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("output.ld: channel Steered Angle: sample ")
            && e.contains("outside the plausible range -45 .. 45 deg"),
        "{e}"
    );
    // A unit that does not convert, and a channel the log lacks.
    let e = import(
        bytes.clone(),
        "output.ld",
        &map(&[("vWhF", "Eng Oil Pres")]),
        &["vWhF"],
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("unit `V` cannot be converted to `km/h`"), "{e}");
    let e = import(
        bytes,
        "output.ld",
        &ChannelMap::default(),
        &["Time", "vWhF", "NLap"],
        None,
    )
    .unwrap_err();
    assert!(
        matches!(e, TelemetryError::MissingChannel { ref missing, .. } if missing.len() == 2),
        "{e}"
    );
}

#[test]
fn a_damaged_ld_gives_an_error_not_a_panic() {
    let bytes = fixture(LD);
    let cases: [(Vec<u8>, &str); 3] = [
        (
            bytes[..bytes.len() - 1000].to_vec(),
            "run past the end of the file",
        ),
        (bytes[..5000].to_vec(), "run past the end of the file"),
        (
            {
                let mut b = bytes.clone();
                b[86] = 30;
                b
            },
            "the header declares 30 channels, the channel list has 29",
        ),
    ];
    for (b, want) in cases {
        let e = LdFile::parse(&b, "bad.ld").unwrap_err().to_string();
        assert!(e.starts_with("bad.ld: ") && e.contains(want), "{e}");
    }
    let mut b = bytes.clone();
    // The first channel block's type word.
    b[4276 + 18] = 9;
    let e = LdFile::parse(&b, "bad.ld").unwrap_err().to_string();
    assert!(
        e.contains("channel `Engine RPM`: unknown sample type 9 of size 4"),
        "{e}"
    );
}

fn racechrono_map() -> ChannelMap {
    map(&[
        ("Time", "timestamp"),
        ("NLap", "lap_number"),
        ("GPS_Latitude", "latitude"),
        ("GPS_Longitude", "longitude"),
        ("aLean", "lean_angle"),
        ("nEngine720", "rpm"),
    ])
}

#[test]
fn racechrono_v3_loads_with_unix_time_merged_rows_and_one_rate() {
    let bytes = fixture(RC);
    let req = [
        "Time",
        "NLap",
        "GPS_Latitude",
        "GPS_Longitude",
        "aLean",
        "nEngine720",
    ];
    let imp = import(bytes, "lap9.csv", &racechrono_map(), &req, None).unwrap();
    assert_eq!(imp.format, Format::RaceChronoV3);
    let tel = &imp.telemetry;
    let t = tel.column("Time").unwrap();
    assert_eq!(t[0], 0.0);
    // 25 Hz GPS, 20 Hz computed, OBD: the union of their times, 89 repeated,
    // put on 50 Hz.
    assert!(
        imp.notes
            .iter()
            .any(|n| n.starts_with("89 rows repeat the time")),
        "{:?}",
        imp.notes
    );
    assert!(
        imp.notes.iter().any(|n| n.contains("50 Hz")),
        "{:?}",
        imp.notes
    );
    assert!(t.windows(2).all(|w| (w[1] - w[0] - 0.02).abs() < 1e-9));
    assert!((t[t.len() - 1] - 84.0).abs() < 2.0, "{}", t[t.len() - 1]);
    let laps: std::collections::BTreeSet<i64> = tel
        .column("NLap")
        .unwrap()
        .iter()
        .map(|&l| l as i64)
        .collect();
    assert_eq!(laps.into_iter().collect::<Vec<_>>(), vec![8, 9, 10]);
    assert!((tel.column("aLean").unwrap()[0] + 18.56046).abs() < 1e-9);
    assert!((tel.column("GPS_Latitude").unwrap()[0] - 31.0781678).abs() < 1e-9);
    assert!(
        imp.meta
            .iter()
            .any(|(k, v)| k == "Track name" && v == "Tianma"),
        "{:?}",
        imp.meta
    );
    // A repeated name is told apart by its source.
    let m = map(&[("Time", "timestamp"), ("vWhF", "speed (100: gps)")]);
    let imp = import(fixture(RC), "lap9.csv", &m, &["Time", "vWhF"], None).unwrap();
    assert!((imp.telemetry.column("vWhF").unwrap()[0] - 33.453 * 3.6).abs() < 1e-9);
    let e = import(
        fixture(RC),
        "lap9.csv",
        &map(&[("vWhF", "speed")]),
        &["vWhF"],
        None,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("missing channel speed (vWhF)"),
        "{e}"
    );
}

fn quantised(n: usize, rate: f64) -> Telemetry {
    // As the simulated logger writes: time accumulated step by step, values
    // quantised to powers of ten, a lap counter, one channel unquantised.
    let mut t = Vec::new();
    let mut x = 0.0;
    for _ in 0..n {
        t.push(x);
        x += 1.0 / rate;
    }
    let q = |v: f64, step: f64| (v / step).round() * step;
    let col = |f: &dyn Fn(f64) -> f64| t.iter().map(|&t| f(t)).collect::<Vec<f64>>();
    Telemetry {
        names: ["Time", "NLap", "vWhF", "aLean", "GPS_Latitude", "IMU_AccZ"]
            .map(String::from)
            .to_vec(),
        units: ["s", "#", "km/h", "deg", "deg", "m/s^2"]
            .map(String::from)
            .to_vec(),
        columns: vec![
            t.clone(),
            col(&|t| 1.0 + (t / 2.0).floor()),
            col(&|t| q(150.0 + 80.0 * (t * 0.7).sin(), 0.01)),
            col(&|t| q(55.0 * (t * 0.3).sin(), 0.01)),
            col(&|t| q(41.57 + 1e-3 * (t * 0.2).sin(), 1e-7)),
            col(&|t| 9.81 + (t * 3.1).sin() / 3.0),
        ],
    }
}

#[test]
fn ld_and_ldx_round_trip() {
    let tel = quantised(1000, 100.0);
    let mut buf = Vec::new();
    let header = LdHeader {
        venue: "Catalunya".into(),
        driver: "simulated".into(),
        ..LdHeader::default()
    };
    let report = write_ld(&mut buf, &tel, &header).unwrap();
    assert_eq!(report.rate, 100);
    assert_eq!(report.float32, vec!["IMU_AccZ".to_string()]);
    let ld = LdFile::parse(&buf, "race.ld").unwrap();
    assert_eq!(ld.header.venue, "Catalunya");
    assert_eq!(ld.channels.len(), 5);
    let names: Vec<&str> = tel.names.iter().map(String::as_str).collect();
    let back = import(buf, "race.ld", &ChannelMap::default(), &names, None)
        .unwrap()
        .telemetry;
    assert_eq!(back.names, tel.names);
    for (k, name) in names.iter().enumerate() {
        let tol = if *name == "IMU_AccZ" { 1e-6 } else { 1e-13 };
        for (a, b) in back.columns[k].iter().zip(&tel.columns[k]) {
            assert!(
                (a - b).abs() <= tol * b.abs().max(1.0),
                "{name}: {a} vs {b}"
            );
        }
        assert_eq!(back.columns[k].len(), tel.columns[k].len());
    }
    // Beacons: written, read back, and the lap counter from them when the
    // log has none.
    let beacons = tel.lap_beacons();
    assert_eq!(beacons.len(), 4);
    let text = ldx::write_beacons(&beacons);
    let read = ldx::beacons(&text, "race.ldx").unwrap();
    assert!(read.iter().zip(beacons).all(|(a, b)| (a - b).abs() < 1e-9));
    let mut no_lap = tel.clone();
    no_lap.names.remove(1);
    no_lap.units.remove(1);
    no_lap.columns.remove(1);
    let mut buf = Vec::new();
    write_ld(&mut buf, &no_lap, &header).unwrap();
    let imp = import(
        buf,
        "race.ld",
        &ChannelMap::default(),
        &["Time", "NLap"],
        Some(&text),
    )
    .unwrap();
    assert_eq!(
        imp.telemetry.column("NLap").unwrap(),
        tel.column("NLap").unwrap()
    );
    assert!(matches!(
        ldx::beacons("<a><b></a>", "x.ldx"),
        Err(TelemetryError::Format { .. })
    ));
}

#[test]
fn motec_csv_round_trips_and_gives_laps_from_its_beacons() {
    let tel = quantised(700, 50.0);
    let mut buf = Vec::new();
    let session = Session {
        venue: "Sepang".into(),
        ..Session::default()
    };
    let beacons = tel.lap_beacons();
    write_motec_csv(&mut buf, &tel, &session, &beacons).unwrap();
    let text = String::from_utf8(buf.clone()).unwrap();
    assert!(
        text.starts_with("\"Format\",\"MoTeC CSV File\"\n\"Venue\",\"Sepang\"\n"),
        "{text:.80}"
    );
    let names: Vec<&str> = tel.names.iter().map(String::as_str).collect();
    let imp = import(
        buf.clone(),
        "race.csv",
        &ChannelMap::default(),
        &names,
        None,
    )
    .unwrap();
    assert_eq!(imp.format, Format::MotecCsv);
    assert_eq!(imp.telemetry, tel);
    assert_eq!(imp.beacons, beacons);
    // Without its lap counter: derived from the beacon markers.
    let mut no_lap = tel.clone();
    no_lap.names.remove(1);
    no_lap.units.remove(1);
    no_lap.columns.remove(1);
    let mut buf = Vec::new();
    write_motec_csv(&mut buf, &no_lap, &session, &beacons).unwrap();
    let imp = import(
        buf,
        "race.csv",
        &ChannelMap::default(),
        &["Time", "NLap"],
        None,
    )
    .unwrap();
    assert_eq!(
        imp.telemetry.column("NLap").unwrap(),
        tel.column("NLap").unwrap()
    );
    assert!(
        imp.notes
            .iter()
            .any(|n| n == "NLap from the 6 beacon markers"),
        "{:?}",
        imp.notes
    );
}

#[test]
fn an_aim_race_studio_export_is_read() {
    let text = "\"Format\",\"AiM CSV File\"\n\"Session\",\"Race\"\n\"Vehicle\",\"R6\"\n\"Racer\",\"A. Rider\"\n\"Sample Rate\",\"20\"\n\"Duration\",\"0.15\"\n\"Segment\",\"Outing\"\n\n\"Time\",\"GPS Speed\",\"LeanAngle\"\n\"s\",\"km/h\",\"deg\"\n\n\"0.000\",\"100.0\",\"-1.5\"\n\"0.050\",\"100.5\",\"-2.5\"\n\"0.100\",\"101.0\",\"-3.5\"\n\"0.150\",\"101.5\",\"-4.5\"\n";
    let m = map(&[("vWhR", "GPS Speed"), ("aLean", "LeanAngle")]);
    let imp = import(
        text.as_bytes().to_vec(),
        "aim.csv",
        &m,
        &["Time", "vWhR", "aLean"],
        None,
    )
    .unwrap();
    assert_eq!(imp.format, Format::AimCsv);
    assert_eq!(
        imp.telemetry.column("aLean").unwrap(),
        &[-1.5, -2.5, -3.5, -4.5]
    );
    assert_eq!(imp.telemetry.column("Time").unwrap()[3], 0.15);
    // Its error lines are the file's: line 13 is the second sample.
    let bad = text.replace("\"100.5\"", "\"fast\"");
    let e = import(
        bad.into_bytes(),
        "aim.csv",
        &m,
        &["Time", "vWhR", "aLean"],
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("aim.csv:13: channel vWhR: `fast` is not a number"),
        "{e}"
    );
}

#[test]
fn repeated_times_merge_and_irregular_times_resample() {
    let req = ["Time", "NLap", "vWhF"];
    let read = |rows: &str| {
        import(
            format!("Time,NLap,vWhF\ns,#,km/h\n{rows}").into_bytes(),
            "t.csv",
            &ChannelMap::default(),
            &req,
            None,
        )
    };
    let imp = read("0,1,100\n0.01,1,101\n0.01,2,103\n0.02,2,104\n").unwrap();
    assert_eq!(
        imp.telemetry.column("vWhF").unwrap(),
        &[100.0, 102.0, 104.0]
    );
    assert_eq!(imp.telemetry.column("NLap").unwrap(), &[1.0, 2.0, 2.0]);
    assert!(
        imp.notes[0].starts_with("1 rows repeat the time"),
        "{:?}",
        imp.notes
    );
    // Steps of 0.01 and 0.03 s: onto the median's 100 Hz, linear between.
    let imp = read("0,1,100\n0.01,1,101\n0.04,1,104\n0.05,1,105\n0.06,1,106\n").unwrap();
    let t = imp.telemetry.column("Time").unwrap();
    assert_eq!(t.len(), 7);
    let v = imp.telemetry.column("vWhF").unwrap();
    assert!(
        v.iter()
            .zip(100..)
            .all(|(a, b)| (a - b as f64).abs() < 1e-9),
        "{v:?}"
    );
    // Unix time counts from the first sample.
    let imp = import(
        b"Time,vWhF\nunix time,km/h\n1767150797.44,1\n1767150797.45,1\n".to_vec(),
        "t.csv",
        &ChannelMap::default(),
        &["Time", "vWhF"],
        None,
    )
    .unwrap();
    let t = imp.telemetry.column("Time").unwrap();
    assert_eq!(t[0], 0.0);
    assert!((t[1] - 0.01).abs() < 1e-6);
}

#[test]
fn the_inventory_reads_every_format() {
    let inv = telemetry::inventory::inventory_of(fixture(LD), "output.ld").unwrap();
    assert_eq!(
        (inv.format, inv.columns.len(), inv.rows),
        (Format::MotecLd, 29, 11507)
    );
    let (duration, rate) = inv.time.unwrap();
    assert!(
        (duration - 548.0).abs() < 1.0 && rate == 21.0,
        "{duration} {rate}"
    );
    let brake = inv
        .columns
        .iter()
        .find(|c| c.name == "Front Brakes Pres")
        .unwrap();
    assert_eq!((brake.unit.as_str(), brake.rate), ("psi", Some(10.0)));
    let inv = telemetry::inventory::inventory_of(fixture(RC), "lap9.csv").unwrap();
    assert_eq!(
        (inv.format, inv.columns.len(), inv.rows, inv.laps),
        (Format::RaceChronoV3, 26, 3850, Some(3))
    );
    assert!(
        inv.columns
            .iter()
            .any(|c| c.name == "speed (calc)" && c.unit == "m/s")
    );
    let (duration, _) = inv.time.unwrap();
    assert!((duration - 84.28).abs() < 0.01, "{duration}");
    let tel = quantised(300, 100.0);
    let mut buf = Vec::new();
    write_motec_csv(&mut buf, &tel, &Session::default(), &tel.lap_beacons()).unwrap();
    let inv = telemetry::inventory::inventory_of(buf, "m.csv").unwrap();
    assert_eq!(
        (inv.format, inv.columns.len(), inv.rows, inv.laps),
        (Format::MotecCsv, 6, 300, Some(2))
    );
    assert_eq!(inv.columns[2].unit, "km/h");
}

/// Damage anywhere in a `.ld` is an error or a file that still reads,
/// never a panic: 2,000 copies of the fixture with random bytes changed in
/// the header and channel blocks (a seeded generator), parsed and imported.
#[test]
fn random_damage_to_an_ld_never_panics() {
    let bytes = fixture(LD);
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let meta_end = 4276 + 29 * 124;
    let mut errors = 0;
    for _ in 0..2000 {
        let mut b = bytes.clone();
        for _ in 0..(1 + next() % 8) {
            let at = (next() as usize) % meta_end;
            b[at] = next() as u8;
        }
        if next() % 10 == 0 {
            b.truncate((next() as usize) % b.len());
        }
        match LdFile::parse(&b, "x.ld") {
            Ok(ld) => {
                for c in &ld.channels {
                    let _ = c.values(&b);
                }
                let names: Vec<&str> = ld
                    .channels
                    .iter()
                    .filter_map(|c| telemetry::channels::find(&c.name).map(|k| k.name))
                    .collect();
                let _ = import(b, "x.ld", &ChannelMap::default(), &names, None);
            }
            Err(e) => {
                assert!(e.to_string().starts_with("x.ld: "), "{e}");
                errors += 1;
            }
        }
    }
    assert!(errors > 100, "the damage is seen: {errors} errors");
}

/// The same for text exports: random bytes changed anywhere in a MoTeC CSV
/// export and in the RaceChrono fixture give errors or telemetry, never a
/// panic.
#[test]
fn random_damage_to_a_text_export_never_panics() {
    let tel = quantised(400, 100.0);
    let mut motec = Vec::new();
    write_motec_csv(&mut motec, &tel, &Session::default(), &tel.lap_beacons()).unwrap();
    let names: Vec<&str> = tel.names.iter().map(String::as_str).collect();
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let pool = b",;\t\"\r\n.-0123456789eE \xb0\xc3abcNaN";
    for (src, map) in [
        (motec, ChannelMap::default()),
        (fixture(RC), racechrono_map()),
    ] {
        let req: Vec<&str> = if src.starts_with(b"This file") {
            vec!["Time", "NLap", "GPS_Latitude", "aLean"]
        } else {
            names.clone()
        };
        for _ in 0..100 {
            let mut b = src.clone();
            for _ in 0..(1 + next() % 6) {
                let at = (next() as usize) % b.len();
                b[at] = pool[(next() as usize) % pool.len()];
            }
            let _ = import(b.clone(), "x.csv", &map, &req, None);
            let _ = telemetry::inventory::inventory_of(b, "x.csv");
        }
    }
}

/// The `.ld` writer checked by an independent reader: the motec-i2 crate
/// reads the header and every channel of a written file to the same
/// values (its own layout code, its own scaling).
#[test]
fn motec_i2_reads_the_written_ld() {
    let tel = quantised(500, 100.0);
    let mut buf = Vec::new();
    let header = LdHeader {
        venue: "Sepang".into(),
        driver: "rider".into(),
        vehicle: "bike".into(),
        ..LdHeader::default()
    };
    write_ld(&mut buf, &tel, &header).unwrap();
    let mut cursor = std::io::Cursor::new(&buf[..]);
    let mut r = motec_i2::LDReader::new(&mut cursor);
    let h = r.read_header().unwrap();
    assert_eq!(
        (h.venue.as_str(), h.driver.as_str(), h.vehicleid.as_str()),
        ("Sepang", "rider", "bike")
    );
    let chans = r.read_channels().unwrap();
    assert_eq!(chans.len(), tel.names.len() - 1, "every channel but Time");
    for c in &chans {
        let k = tel.names.iter().position(|n| *n == c.name).unwrap();
        assert_eq!(
            (c.unit.as_str(), c.sample_rate),
            (tel.units[k].as_str(), 100)
        );
        let got: Vec<f64> = r
            .channel_data(c)
            .unwrap()
            .iter()
            .map(|s| s.decode_f64(c))
            .collect();
        let tol = if c.name == "IMU_AccZ" { 1e-6 } else { 1e-12 };
        for (a, b) in got.iter().zip(&tel.columns[k]) {
            assert!(
                (a - b).abs() <= tol * b.abs().max(1.0),
                "{}: {a} vs {b}",
                c.name
            );
        }
    }
}
