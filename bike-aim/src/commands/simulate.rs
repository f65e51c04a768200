//! The `bike-aim simulate` job: set up the race, ride it with a progress
//! bar, write telemetry, truth and summary, report how the race ended.

use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use miette::{IntoDiagnostic, Result, miette};

use sim::race::output::{Logging, record_race};
use sim::race::setup::Race;

use super::staged::Staged;
use telemetry::gps::Reference;

/// Approximate geographic position of the shipped circuits' local origins
/// (the TUMFTM files are in local metres; the reference is the circuit's
/// location, good to a few hundred metres, which only shifts the GPS track).
pub fn gps_reference(track: &str) -> Reference {
    let (lat, lon, alt) = match track.to_ascii_lowercase().as_str() {
        "sepang" => (2.7608, 101.7382, 20.0),
        "catalunya" => (41.5700, 2.2611, 120.0),
        "silverstone" => (52.0786, -1.0169, 150.0),
        "spielberg" => (47.2197, 14.7647, 680.0),
        "austin" => (30.1328, -97.6411, 150.0),
        _ => (0.0, 0.0, 0.0),
    };
    Reference { lat, lon, alt }
}

/// The default output directory of a race: `runs/<track>-<laps>laps-seed<seed>`,
/// or the first of `-2`, `-3`, ... that does not exist yet.
pub fn fresh_dir(track: &str, laps: u32, seed: u64) -> PathBuf {
    let stem: String = Path::new(track)
        .file_stem()
        .map_or("track".into(), |s| s.to_string_lossy().to_lowercase());
    next_free(Path::new("runs").join(format!("{stem}-{laps}laps-seed{seed}")))
}

/// `base`, or the first of `base-2`, `base-3`, ... that does not exist yet.
pub fn next_free(base: PathBuf) -> PathBuf {
    let mut dir = base.clone();
    let mut k = 2;
    while dir.exists() {
        dir = PathBuf::from(format!("{}-{k}", base.display()));
        k += 1;
    }
    dir
}

/// Runs the race and writes `telemetry.csv`, `truth.csv`, `summary.json`
/// into `out`, all or nothing: a set-up or write failure leaves no files; a
/// race that stops early (capsize, off track) keeps its telemetry up to the
/// stop, with the cause in summary.json, and the command fails.
pub fn simulate(
    track: &str,
    laps: u32,
    seed: u64,
    aero: Option<runtime::forces::aero::AeroCoefficients>,
    out: &Path,
) -> Result<()> {
    if laps == 0 {
        return Err(miette!("--laps must be at least 1"));
    }
    let stage = Staged::new(out)?;
    let summary_path = stage.dir().join("summary.json");
    eprintln!("setting up: trims and regulators of the rider, lap plan on {track} ...");
    let mut race = Race::with_aero(track, seed, aero).map_err(|e| miette!("{e}"))?;
    let planned = race.rider.plan.time;
    let bar = ProgressBar::new((planned * laps as f64 / race.rider.style.pace).ceil() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} s race time  {msg}  [{elapsed}]")
            .expect("valid template"),
    );
    let recorded = record_race(
        &mut race,
        laps,
        stage.dir(),
        &Logging {
            gps: gps_reference(track),
            seed,
            sensors: true,
        },
        &mut |_| {},
        &mut |t| {
            if (t * 100.0).round() as u64 % 100 == 0 {
                bar.set_position(t as u64);
            }
        },
    )
    .map_err(|e| miette!("writing {}: {e}", out.display()))?;
    bar.finish_and_clear();
    let result = recorded.result;
    let mut summary = recorded.summary;
    summary.track = track.to_string();
    summary.planned_lap_time = planned;
    let outcome = match &result {
        Ok(fin) => {
            summary.lap_times = fin.lap_times.clone();
            summary.race_time = fin.time;
            summary.distance = fin.distance;
            summary.energy_change = fin.energy.1 - fin.energy.0;
            summary.work = fin.work;
            summary.gross_work = fin.gross_work;
            None
        }
        Err(stop) => Some(stop.clone()),
    };
    let mut json = serde_json::to_value(&summary).into_diagnostic()?;
    if let Some(stop) = &outcome {
        json["stopped"] = serde_json::Value::String(stop.to_string());
    }
    std::fs::write(
        &summary_path,
        serde_json::to_string_pretty(&json).into_diagnostic()?,
    )
    .into_diagnostic()?;
    stage.finish()?;
    println!(
        "{} laps of {track} (plan {planned:.2} s per lap):",
        summary.lap_times.len()
    );
    for (i, t) in summary.lap_times.iter().enumerate() {
        println!("  lap {:2}: {t:8.3} s", i + 1);
    }
    println!(
        "top speed {:.1} km/h, lean {:.1} / {:.1} deg, accel {:.1} / decel {:.1} m/s^2, drive slip on straights {:.3}",
        summary.top_speed_kmh,
        summary.lean_left_deg,
        summary.lean_right_deg,
        summary.accel_max,
        summary.decel_max,
        summary.drive_slip_straights
    );
    println!(
        "wrote {}/telemetry.csv, truth.csv, summary.json",
        out.display()
    );
    match outcome {
        None => Ok(()),
        Some(stop) => Err(miette!("{stop}")),
    }
}
