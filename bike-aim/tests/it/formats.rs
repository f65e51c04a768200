//! The writers' promise: a race written as MoTeC `.ld` (with its `.ldx`)
//! or as MoTeC i2's CSV export identifies to the same coefficients as its
//! native CSV (to 1e-9 of each fit's largest coefficient), read through
//! the same detection a user's file goes through; and `identify` on a file
//! that lacks channels refuses, naming each and what it is needed for.

use identify::prep::REQUIRED;
use identify::representative::representative_lap;
use telemetry::ld::{LdHeader, ldx, write_ld};
use telemetry::motec_csv::{Session, write_motec_csv};
use telemetry::{ChannelMap, Format, import};

/// The RaceChrono fixture the telemetry crate ships for its tests.
const RC: &str =
    "../telemetry/tests/data/racechrono_tianma/session_20251231_111318_tianma_lap9_v3.csv";

/// Coefficients of every fit of an identification of `bytes`.
fn coefficients(bytes: Vec<u8>, file: &str, ldx: Option<&str>, want: Format) -> Vec<Vec<f64>> {
    let race = crate::race::sepang();
    let imp = import(bytes, file, &ChannelMap::default(), &REQUIRED, ldx).unwrap();
    assert_eq!(imp.format, want);
    let (lap, _) = representative_lap(&imp.telemetry).unwrap();
    let id = identify::identify(&lap, &race.bike, &race.rec.setup, &race.rec.driveline).unwrap();
    id.fits
        .iter()
        .map(|f| f.coefficients.iter().map(|c| c.1).collect())
        .collect()
}

#[test]
fn ld_and_motec_csv_identify_as_the_native_csv() {
    let race = crate::race::sepang();
    let native = std::fs::read(race.dir.join("telemetry.csv")).unwrap();
    let names: Vec<&str> = telemetry::channels::all().map(|c| c.name).collect();
    let tel = import(
        native.clone(),
        "telemetry.csv",
        &ChannelMap::default(),
        &names,
        None,
    )
    .unwrap()
    .telemetry;
    let beacons = tel.lap_beacons();
    assert_eq!(beacons.len(), 2, "3 laps, 2 beacons");
    let mut ld = Vec::new();
    let report = write_ld(&mut ld, &tel, &LdHeader::default()).unwrap();
    assert!(report.float32.is_empty(), "{:?}", report.float32);
    let mut motec = Vec::new();
    write_motec_csv(&mut motec, &tel, &Session::default(), &beacons).unwrap();
    let want = coefficients(native, "telemetry.csv", None, Format::BikeAimCsv);
    let text = ldx::write_beacons(&beacons);
    for (got, what) in [
        (
            coefficients(ld, "t.ld", Some(&text), Format::MotecLd),
            ".ld",
        ),
        (
            coefficients(motec, "t.csv", None, Format::MotecCsv),
            "MoTeC CSV",
        ),
    ] {
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            let scale = w.iter().fold(0.0f64, |a, c| a.max(c.abs()));
            for (x, y) in g.iter().zip(w) {
                assert!(
                    (x - y).abs() <= 1e-9 * scale,
                    "{what}: {x} vs {y} (fit {w:?})"
                );
            }
        }
    }
}

#[test]
fn a_racechrono_export_is_refused_with_each_missing_channel_and_its_use() {
    let dir = std::env::temp_dir().join(format!("bike-aim-rc-{}", std::process::id()));
    let out = dir.join("aim");
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(RC);
    let (ok, stdout, err) = crate::cli::bike_aim(
        &[
            "identify",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    assert!(!ok, "{stdout}");
    // (miette wraps lines: join them.)
    let err = err.replace("\n  | ", " ");
    // The channels RaceChrono has are mapped; the 15 it lacks with no
    // stand-in are named (the steering angle has one).
    assert!(
        err.contains("15 of the 24 channels") && err.contains("(aSteer would have a stand-in)"),
        "{err}"
    );
    for (ch, why) in [
        ("vWhF", "the speed"),
        ("xSuspF", "the fork"),
        ("IMU_RateZ", "angular velocity"),
    ] {
        assert!(err.contains(ch) && err.contains(why), "{ch}: {err}");
    }
    assert!(
        !err.contains("GPS_Latitude") && !err.contains("aLean:"),
        "{err}"
    );
    assert!(!out.exists());
}
