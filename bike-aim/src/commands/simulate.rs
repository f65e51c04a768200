//! The `bike-aim simulate` job: set up the race, ride it with a progress
//! bar, write telemetry, truth and summary, report how the race ended.

use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use miette::{IntoDiagnostic, Result, miette};

use runtime::track;
use sim::race::output::{Logging, record_race};
use sim::race::setup::{Race, RaceLine};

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
        "shanghai" => (31.3389, 121.2197, 5.0),
        "suzuka" => (34.8431, 136.5407, 45.0),
        "hockenheim" => (49.3278, 8.5656, 105.0),
        "nuerburgring" => (50.3356, 6.9475, 620.0),
        "budapest" => (47.5789, 19.2486, 240.0),
        "saopaulo" => (-23.7036, -46.6997, 790.0),
        "monza" => (45.6156, 9.2811, 180.0),
        "brandshatch" => (51.3569, 0.2631, 110.0),
        "oschersleben" => (52.0272, 11.2797, 90.0),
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

/// A failed draw as a diagnostic: a bad tolerance file with its place.
fn truth_report(e: sim::truth::TruthError) -> miette::Report {
    match e {
        sim::truth::TruthError::Tolerances(e) => miette::Report::new(*e),
        sim::truth::TruthError::Bike(runtime::team::TeamError::File(e)) => miette::Report::new(*e),
        e => miette!("{e}"),
    }
}

/// Which bike a race rides.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Truth {
    /// Each toleranced parameter drawn for the seed from
    /// `model-spec/racebike-tolerances.toml` (listed in summary.json); the
    /// identification knows only the nominal values.
    Drawn,
    /// The shipped (nominal) parameters exactly.
    Nominal,
}

/// The file format of the simulated telemetry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    /// bike-aim CSV: `telemetry.csv` (names row, units row).
    Csv,
    /// MoTeC i2's CSV export layout: `telemetry.motec.csv`.
    MotecCsv,
    /// MoTeC `.ld` with its `.ldx` of lap beacons: `telemetry.ld`, `telemetry.ldx`.
    Ld,
}

/// The file format of the race's ground truth (`sim::truth_table`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum TruthFile {
    /// NumPy `truth.npy`: a structured array of named float64 fields
    /// (`pandas.DataFrame(numpy.load("truth.npy"))`).
    #[default]
    Npy,
    /// `truth.csv` with a names row (MATLAB's `readtable`).
    Csv,
}

/// Rewrites the race's `telemetry.csv` in `dir` as `format` (the CSV is
/// replaced); returns the file names written.
fn write_format(dir: &Path, format: LogFormat, track: &str, seed: u64) -> Result<Vec<String>> {
    let csv = dir.join("telemetry.csv");
    if format == LogFormat::Csv {
        return Ok(vec!["telemetry.csv".into()]);
    }
    let text = std::fs::read_to_string(&csv).into_diagnostic()?;
    let names: Vec<&str> = telemetry::channels::all().map(|c| c.name).collect();
    let tel = telemetry::read_csv(
        &text,
        "telemetry.csv",
        &telemetry::ChannelMap::default(),
        &names,
    )
    .map_err(|e| miette!("{e}"))?;
    let beacons = tel.lap_beacons();
    let comment = format!("bike-aim simulate, seed {seed}");
    let vehicle = "bike-aim Moto2 racebike";
    let written = match format {
        LogFormat::Csv => unreachable!("returned above"),
        LogFormat::MotecCsv => {
            let session = telemetry::motec_csv::Session {
                venue: track.into(),
                vehicle: vehicle.into(),
                driver: "simulated rider".into(),
                device: "bike-aim".into(),
                comment,
                ..Default::default()
            };
            let f = std::fs::File::create(dir.join("telemetry.motec.csv")).into_diagnostic()?;
            telemetry::motec_csv::write_motec_csv(
                std::io::BufWriter::new(f),
                &tel,
                &session,
                &beacons,
            )
            .into_diagnostic()?;
            vec!["telemetry.motec.csv".into()]
        }
        LogFormat::Ld => {
            let header = telemetry::ld::LdHeader {
                venue: track.into(),
                vehicle: vehicle.into(),
                driver: "simulated rider".into(),
                session: "Race".into(),
                comment,
                ..Default::default()
            };
            let f = std::fs::File::create(dir.join("telemetry.ld")).into_diagnostic()?;
            let report = telemetry::ld::write_ld(std::io::BufWriter::new(f), &tel, &header)
                .into_diagnostic()?;
            if !report.float32.is_empty() {
                println!(
                    "  stored as float32 (7 digits): {}",
                    report.float32.join(", ")
                );
            }
            std::fs::write(
                dir.join("telemetry.ldx"),
                telemetry::ld::ldx::write_beacons(&beacons),
            )
            .into_diagnostic()?;
            vec!["telemetry.ld".into(), "telemetry.ldx".into()]
        }
    };
    std::fs::remove_file(&csv).into_diagnostic()?;
    Ok(written)
}

/// Shortest and longest integration step `simulate` takes, s.
pub const STEP_RANGE: (f64, f64) = (1e-3, 15e-3);

/// What race to run.
pub struct RaceSpec<'a> {
    /// Built-in circuit or centre-line file.
    pub track: &'a str,
    /// A race-line file to follow instead of the default line.
    pub race_line: Option<&'a Path>,
    /// Laps.
    pub laps: u32,
    /// Seed of the rider's variation, the sensor noise and a drawn bike.
    pub seed: u64,
    /// Integration step, s (the rider commands at every step).
    pub step: f64,
    /// Aerodynamic coefficients other than the shipped ones.
    pub aero: Option<runtime::forces::aero::AeroCoefficients>,
    /// The true bike.
    pub truth: Truth,
    /// The truth file's format.
    pub truth_file: TruthFile,
}

/// Runs the race and writes `telemetry.csv`, the truth file, `summary.json`
/// into `out`, all or nothing: a set-up or write failure leaves no files; a
/// race that stops early (capsize, off track) keeps its telemetry up to the
/// stop, with the cause in summary.json, and the command fails.
pub fn simulate(race: &RaceSpec, format: LogFormat, out: &Path) -> Result<()> {
    let RaceSpec {
        track,
        race_line,
        laps,
        seed,
        step,
        ref aero,
        truth,
        truth_file,
    } = *race;
    let truth_format = match truth_file {
        TruthFile::Npy => sim::truth_table::TruthFormat::Npy,
        TruthFile::Csv => sim::truth_table::TruthFormat::Csv,
    };
    if laps == 0 {
        return Err(miette!("--laps must be at least 1"));
    }
    // RK4's stability limit (|lambda h| < 2.78) for the end stops' ~160
    // rad/s sets the longest step; below 1 ms a race only gets slower.
    if !(STEP_RANGE.0..=STEP_RANGE.1).contains(&step) {
        return Err(miette!(
            "--step-ms {} is outside {}-{} ms: a longer step leaves RK4's stability limit for the suspension's end stops (~160 rad/s), a shorter one gains nothing",
            step * 1e3,
            STEP_RANGE.0 * 1e3,
            STEP_RANGE.1 * 1e3
        ));
    }
    let stage = Staged::new(out)?;
    let summary_path = stage.dir().join("summary.json");
    eprintln!("setting up: trims and regulators of the rider, lap plan on {track} ...");
    let (mut bike, drawn) = match truth {
        Truth::Nominal => (runtime::bike::Bike::default_racebike(), Vec::new()),
        Truth::Drawn => {
            let (team, drawn) = sim::truth::shipped_drawn_bike(seed).map_err(truth_report)?;
            (team.bike, drawn)
        }
    };
    if let Some(a) = aero {
        bike.aero = a.clone();
    }
    let line = match race_line {
        // The keyword, unless a file of that name is there.
        Some(p) if p.as_os_str() == "computed" && !p.exists() => RaceLine::Computed,
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| miette!("cannot read race line {}: {e}", p.display()))?;
            RaceLine::Given(
                track::parse_line(&text, &p.display().to_string()).map_err(|e| miette!("{e}"))?,
            )
        }
        None => RaceLine::Shipped,
    };
    let mut race = Race::with_bike_on(track, line, seed, bike).map_err(|e| miette!("{e}"))?;
    // The rider's regulators designed for the step as its control period.
    let settings = race.settings_for_step(step).map_err(|e| miette!("{e}"))?;
    let planned = race.rider.plan.time;
    let bar = ProgressBar::new((planned * laps as f64 / race.rider.style.pace).ceil() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} s race time  {msg}  [{elapsed}]")
            .expect("valid template"),
    );
    let recorded = record_race(
        &mut race,
        laps,
        &settings,
        stage.dir(),
        &Logging {
            gps: gps_reference(track),
            seed,
            sensors: true,
            truth: truth_format,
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
    // The race's true bike: what the identification is measured against.
    json["truth"] = serde_json::Value::String(
        match truth {
            Truth::Drawn => "drawn within model-spec/racebike-tolerances.toml",
            Truth::Nominal => "nominal",
        }
        .into(),
    );
    json["true_parameters"] = serde_json::to_value(&drawn).into_diagnostic()?;
    // How the truth was integrated: its accuracy depends on it.
    json["step_s"] = settings.step.into();
    json["control_period_s"] = (settings.step * settings.control_every as f64).into();
    if let Some(stop) = &outcome {
        json["stopped"] = serde_json::Value::String(stop.to_string());
    }
    std::fs::write(
        &summary_path,
        serde_json::to_string_pretty(&json).into_diagnostic()?,
    )
    .into_diagnostic()?;
    let files = write_format(stage.dir(), format, track, seed)?;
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
        "wrote {}/{}, {}, summary.json",
        out.display(),
        files.join(", "),
        truth_format.file_name()
    );
    match outcome {
        None => Ok(()),
        Some(stop) => Err(miette!("{stop}")),
    }
}
