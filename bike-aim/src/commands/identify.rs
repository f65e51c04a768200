//! The `bike-aim identify` job: telemetry in (or the default race when none
//! is given), `coefficients.json` and `aim.csv` out.

use std::path::{Path, PathBuf};
use std::time::Instant;

use miette::{IntoDiagnostic, Result, WrapErr, miette};

use identify::fallback;
use identify::prep::{NEEDED_FOR, REQUIRED};
use model_spec::paramfile::ParamFile;
use model_spec::tolerances::Tolerances;
use model_spec::units::{Dim, parse_unit};
use runtime::team::{TOLERANCES_FILE, TOLERANCES_LABEL, TeamBike, TeamError, UsedParam, team_bike};
use telemetry::gates::Severity;
use telemetry::{ChannelMap, TelemetryError};

use super::staged::Staged;

/// How `identify` runs, beside the telemetry.
#[derive(Clone, Copy, Debug, Default)]
pub struct Options<'a> {
    /// Channel map for other naming schemes.
    pub map: Option<&'a Path>,
    /// The team's parameter file.
    pub params: Option<&'a Path>,
    /// Output directory.
    pub out: Option<&'a Path>,
    /// Write the report despite problems.
    pub force: bool,
    /// The team's tolerance file (default: the shipped one).
    pub tolerances: Option<&'a Path>,
    /// Make the error budget.
    pub budget: bool,
    /// How the lateral balance is closed.
    pub method: identify::pipeline::Method,
    /// Monte Carlo draws of the budget's sources (0: none).
    pub monte_carlo: usize,
}

/// Identifies `telemetry` (with an optional channel map, the team's
/// parameter file and its tolerances) into `out`, all or nothing. Fails
/// (nothing written) when the file is implausible, no sample lies in the
/// final AIM segment or a drag fit fails, unless `force`, which writes the
/// report with those problems at its top.
pub fn run(telemetry: Option<&Path>, options: &Options) -> Result<()> {
    let Options {
        map,
        params,
        out,
        force,
        ..
    } = *options;
    if options.monte_carlo > 0 && !options.budget {
        return Err(miette!(
            "--monte-carlo draws the error budget's sources: it cannot go with --no-budget"
        ));
    }
    let (file, out) = paths(telemetry, out)?;
    // The team's parameters and tolerances first: a bad file fails before
    // a race is read.
    let team = team(params)?;
    let tolerances = match options.budget {
        true => Some(tolerances(options.tolerances, &team)?),
        false => None,
    };
    let stage = Staged::new(&out)?;
    let started = Instant::now();
    let name = file.display().to_string();
    let Identified {
        id,
        averaging,
        warnings,
        mut forced,
    } = identified(
        &file,
        &channel_map(map)?,
        &team,
        tolerances.as_ref(),
        options,
        true,
    )?;
    if let Some(p) = params {
        let from = p.display().to_string();
        let changed = team
            .used
            .iter()
            .filter(|u| u.source.starts_with(&from))
            .count();
        println!("  {changed} parameters from {from}");
    }
    let problems = id.problems();
    forced.extend(problems.iter().cloned());
    if !problems.is_empty() && !force {
        return Err(miette!(
            "{name}: {} (nothing written; --force writes the report anyway)",
            problems.join("; ")
        ));
    }
    report::write_report(
        &id,
        &averaging,
        stage.dir(),
        &name,
        &[warnings.clone(), forced.clone()].concat(),
        &parameters_json(&team.used),
    )
    .map_err(|e| miette!("{e}"))?;
    let out = stage.finish()?;
    for w in &warnings {
        println!("WARNING: {w}");
    }
    for p in &forced {
        println!("WARNING (--force): {p}");
    }
    print_result(&id, &averaging, &name, started);
    println!(
        "wrote {}/coefficients.json, aim.csv, index.html and the figures (SVG and PNG)",
        out.display()
    );
    Ok(())
}

/// An identification and what it found doubtful.
pub struct Identified {
    /// The identification.
    pub id: identify::pipeline::Identification,
    /// Its representative lap.
    pub averaging: identify::representative::Averaging,
    /// What makes it doubtful (stand-in channels, gate warnings, a refused
    /// reconstruction).
    pub warnings: Vec<String>,
    /// The gates' errors, when `force` let them through.
    pub forced: Vec<String>,
}

/// Reads a logger file (any format, `-` for standard input) and identifies
/// it as the command does, writing nothing: import with the channel map and
/// stand-ins, the whole-file gates (an implausible file fails unless
/// `force`), the analysis rate, the identification. `print` says what was
/// read on standard output, as the command does.
pub fn identified(
    file: &Path,
    map: &ChannelMap,
    team: &TeamBike,
    tolerances: Option<&Tolerances>,
    options: &Options,
    print: bool,
) -> Result<Identified> {
    // `-` is standard input; any format and encoding a logger writes is read.
    let bytes = super::read_bytes(file)?;
    let ldx = super::ldx_beside(file)?;
    let name = file.display().to_string();
    let (imported, stand_ins) = read_telemetry(bytes, &name, map, ldx.as_deref(), &team.bike)?;
    if print {
        println!("{name}: {}", imported.format.label());
        for note in &imported.notes {
            println!("  {note}");
        }
    }
    let tel = imported.telemetry;
    let (mut warnings, forced) = gate(&tel, &name, stand_ins, options.force)?;
    let (tel, resampled) = identify::rate::at_analysis_rate(&tel);
    if let (true, Some(note)) = (print, resampled) {
        println!("  {note}");
    }
    let (id, averaging) = identify::pipeline::identify_log(
        &tel,
        team,
        tolerances,
        options.method,
        options.monte_carlo,
    )
    .map_err(|e| miette!("{name}: {e}"))?;
    if let Some(why) = &id.reconstruction_refused {
        warnings.push(format!(
            "the trajectory reconstruction was refused ({why}); the closure route was taken (c_Y not identified)"
        ));
    }
    Ok(Identified {
        id,
        averaging,
        warnings,
        forced,
    })
}

/// The identification of a logger file with the built-in bike, without an
/// error budget, as JSON: what coefficients.json holds (fits, sensor zeros,
/// representative lap, reconstruction, warnings, the parameters used), for
/// callers that want the numbers and no files (the Python package). Fails
/// where the command fails without `--force`.
pub fn identify_json(file: &Path, method: identify::pipeline::Method) -> Result<serde_json::Value> {
    let team = team(None)?;
    let options = Options {
        method,
        ..Default::default()
    };
    let Identified {
        id,
        averaging,
        warnings,
        ..
    } = identified(file, &channel_map(None)?, &team, None, &options, false)?;
    let problems = id.problems();
    if !problems.is_empty() {
        return Err(miette!("{}: {}", file.display(), problems.join("; ")));
    }
    Ok(serde_json::json!({
        "warnings": warnings,
        "parameters": parameters_json(&team.used),
        "representative_lap": averaging,
        "sensor_zeros": id.sensor_zeros,
        "load_failures": { "count": id.load_failures.len(), "times_s": id.load_failures },
        "capped_loads": { "count": id.capped_loads.len(), "times_s": id.capped_loads },
        "fits": id.fits,
        "reconstruction": id.reconstruction,
        "reconstruction_refused": id.reconstruction_refused,
    }))
}

/// The telemetry file and the output directory: the given ones, or (no
/// telemetry) the built-in default race, raced first.
fn paths(telemetry: Option<&Path>, out: Option<&Path>) -> Result<(PathBuf, PathBuf)> {
    Ok(match telemetry {
        Some(f) => (
            f.to_path_buf(),
            out.map(Path::to_path_buf).unwrap_or_else(|| {
                let stem = if f == Path::new("-") {
                    PathBuf::from("stdin")
                } else {
                    f.with_extension("")
                };
                crate::commands::simulate::next_free(PathBuf::from(format!(
                    "{}-aim",
                    stem.display()
                )))
            }),
        ),
        None => {
            let track = sim::race::setup::DEFAULT_TRACK;
            let race_dir = crate::commands::simulate::fresh_dir(track, 21, 1);
            let race = crate::commands::simulate::RaceSpec {
                track,
                race_line: None,
                laps: 21,
                seed: 1,
                step: sim::race::Settings::default().step,
                aero: None,
                truth: crate::commands::simulate::Truth::Nominal,
                truth_file: crate::commands::simulate::TruthFile::Npy,
            };
            crate::commands::simulate::simulate(
                &race,
                crate::commands::simulate::LogFormat::Csv,
                &race_dir,
            )?;
            let out = out
                .map(Path::to_path_buf)
                .unwrap_or_else(|| race_dir.join("aim"));
            (race_dir.join("telemetry.csv"), out)
        }
    })
}

/// The channel map of `--map`, or none.
fn channel_map(map: Option<&Path>) -> Result<ChannelMap> {
    match map {
        Some(p) => {
            let t = std::fs::read_to_string(p)
                .into_diagnostic()
                .wrap_err_with(|| format!("cannot read {}", p.display()))?;
            ChannelMap::from_toml(&t, &p.display().to_string()).map_err(|e| miette!("{e}"))
        }
        None => Ok(ChannelMap::default()),
    }
}

/// The whole file's plausibility, before anything is fitted: refuses on an
/// error unless `force`; returns what the report carries at its top (the
/// stand-ins' notes and the gates' warnings), and the errors `force` let
/// through.
fn gate(
    tel: &telemetry::Telemetry,
    name: &str,
    stand_ins: Vec<String>,
    force: bool,
) -> Result<(Vec<String>, Vec<String>)> {
    let findings = telemetry::gates::check(tel);
    let errors: Vec<String> = findings
        .iter()
        .filter(|f| f.severity == Severity::Error)
        .map(|f| f.to_string())
        .collect();
    if !errors.is_empty() && !force {
        return Err(miette!(
            "{name}: implausible telemetry (nothing written; --force identifies anyway):\n{}",
            errors
                .iter()
                .map(|e| format!("  {e}"))
                .collect::<Vec<_>>()
                .join("\n")
        ));
    }
    let warnings = stand_ins
        .into_iter()
        .chain(
            findings
                .iter()
                .filter(|f| f.severity == Severity::Warning)
                .map(|f| f.to_string()),
        )
        .collect();
    let forced = errors.iter().map(|e| format!("implausible: {e}")).collect();
    Ok((warnings, forced))
}

/// The identification as the command prints it: the lap, the samples, the
/// sensor zeros and every fit.
fn print_result(
    id: &identify::Identification,
    averaging: &identify::representative::Averaging,
    name: &str,
    started: Instant,
) {
    println!(
        "representative lap of {} laps ({} left out: {:?}), {} segments; identified {} samples ({} in the final AIM segment) from {name} in {:.2?}",
        averaging.laps_used.len(),
        averaging.laps_left_out.len(),
        averaging.laps_left_out,
        averaging.segments,
        id.samples.len(),
        id.samples.iter().filter(|s| s.aim_segment).count(),
        started.elapsed()
    );
    if !id.load_failures.is_empty() {
        println!(
            "  {} samples left out: the tyre-load solve found no loads (first at t = {:.2} s)",
            id.load_failures.len(),
            id.load_failures[0]
        );
    }
    if !id.capped_loads.is_empty() {
        println!(
            "  {} samples with a wheel load over {} times the bike's weight, capped there to deflect the tyre (first at t = {:.2} s): data the bike cannot have made",
            id.capped_loads.len(),
            identify::pipeline::MAX_WHEEL_LOAD_WEIGHTS,
            id.capped_loads[0]
        );
    }
    match &id.reconstruction {
        Some(r) => {
            let z = |e: &identify::reconstruct::Estimate| format!("{:+.4} +- {:.4}", e.value, e.sd);
            println!(
                "  trajectory reconstruction: zeros IMU_Acc x/y/z {} / {} / {} m/s^2, IMU_Rate x/y/z {} / {} / {} deg/s, aLean {} deg taken off; wheel scales {:.4} / {:.4}; NIS GPS {:.2} / {:.2} / {:.2}, lean {:.2}",
                z(&r.acc_zero[0]),
                z(&r.acc_zero[1]),
                z(&r.acc_zero[2]),
                z(&r.rate_zero[0]),
                z(&r.rate_zero[1]),
                z(&r.rate_zero[2]),
                z(&r.lean_zero),
                r.wheel_scale[0].value,
                r.wheel_scale[1].value,
                r.innovations[0].nis,
                r.innovations[1].nis,
                r.innovations[2].nis,
                r.innovations[3].nis,
            );
        }
        None => println!("  closure route: the sideslip solved per sample with c_Y = 0"),
    }
    let zeros = &id.sensor_zeros;
    for (channel, unit, z) in [
        ("aSteer", "deg", &zeros.a_steer),
        ("IMU_AccZ", "m/s^2", &zeros.imu_acc_z),
    ] {
        match &z.not_estimated {
            None => println!(
                "  {channel} zero {:+.4} {unit} estimated on {} straight-line samples and taken off",
                z.value, z.samples
            ),
            Some(why) => println!("  {channel} zero not estimated: {why}"),
        }
    }
    for fr in &id.fits {
        // Each coefficient's bounds for independent residuals, then for
        // correlated ones (the honest of the two; README, "The true bike and
        // honest bands").
        let coeffs = match &fr.failed {
            Some(why) => vec![format!("no fit: {why}")],
            None => fr
                .coefficient_texts()
                .iter()
                .zip(&fr.bounds_correlated)
                .map(|(t, (lo, hi))| {
                    format!("{}; correlated {lo:.5}, {hi:.5})", t.trim_end_matches(')'))
                })
                .collect(),
        };
        println!(
            "  {:8} vs {:16} Eq. {:4} R^2 {:.3}  {}",
            fr.quantity,
            fr.against,
            fr.equation,
            fr.r2,
            coeffs.join(", ")
        );
        if let Some(why) = &fr.stand_in {
            println!("           stands in for {why}");
        }
        if let Some(line) = budget_line(fr) {
            println!("           {line}");
        }
        if fr.error_budget.iter().any(|c| c.monte_carlo_sd.is_some()) {
            let ratios: Vec<String> = fr
                .error_budget
                .iter()
                .map(|c| match c.monte_carlo_sd {
                    Some(mc) => format!("{:.2} at {}", mc / c.first_order_sd, c.x),
                    None => format!("- at {}", c.x),
                })
                .collect();
            println!(
                "           Monte Carlo sd over first-order sd: {}",
                ratios.join(", ")
            );
        }
    }
    if let Some(b) = &id.budget {
        println!(
            "  error budget: {} sources of {}{}",
            b.sources.len(),
            b.file,
            match b.left_out.len() {
                0 => String::new(),
                n => format!("; {n} left out (coefficients.json, error_budget)"),
            }
        );
    }
}

/// One fit's error budget as the terminal shows it: the total 95 %
/// half-width at each checkpoint with the regression's, and the largest
/// source at the middle one.
fn budget_line(fr: &identify::FitReport) -> Option<String> {
    let mid = fr.error_budget.get(1)?;
    let unit = if fr.against.starts_with("speed") {
        "m/s"
    } else {
        "rad"
    };
    let at: Vec<String> = fr
        .error_budget
        .iter()
        .map(|c| format!("+-{:.4} at {} {unit}", c.total, c.x))
        .collect();
    let top: Vec<String> = mid
        .contributions
        .iter()
        .take(3)
        .map(|c| format!("{} {:.0} %", c.source, 100.0 * c.share))
        .collect();
    Some(format!(
        "total 95 %: {} (regression +-{:.4} at {} {unit}); largest there: {}",
        at.join(", "),
        mid.regression,
        mid.x,
        top.join(", ")
    ))
}

/// The required channels of `bytes`, with stand-ins for those the file
/// lacks and a stand-in exists for (`identify::fallback`; their notes
/// returned for the report); a file lacking channels without one is
/// refused, naming each and what it is needed for.
fn read_telemetry(
    bytes: Vec<u8>,
    name: &str,
    map: &ChannelMap,
    ldx: Option<&str>,
    bike: &runtime::bike::Bike,
) -> Result<(telemetry::Import, Vec<String>)> {
    let missing = match telemetry::import(&bytes, name, map, &REQUIRED, ldx) {
        Ok(imp) => return Ok((imp, Vec::new())),
        Err(TelemetryError::MissingChannel {
            missing, channels, ..
        }) => (missing, channels),
        Err(e) => return Err(miette!("{e}")),
    };
    let stand_in = fallback::covered(&missing.1);
    if stand_in.len() < missing.1.len() {
        return Err(refusal(name, &missing.0, &missing.1, &stand_in));
    }
    let present: Vec<&str> = REQUIRED
        .iter()
        .copied()
        .filter(|c| !stand_in.iter().any(|s| s == c))
        .collect();
    let mut imp =
        telemetry::import(&bytes, name, map, &present, ldx).map_err(|e| miette!("{e}"))?;
    let notes = fallback::fill(&mut imp.telemetry, &stand_in, bike);
    for n in &notes {
        println!("  {n}");
    }
    // In identify's channel order.
    let tel = &imp.telemetry;
    // (A stand-in can fail on a file too short for a GPS track.)
    let order: Vec<usize> = REQUIRED
        .iter()
        .map(|c| {
            tel.names.iter().position(|n| n == c).ok_or_else(|| {
                miette!(
                    "{name}: {c} is missing and its stand-in could not be made (too few samples)"
                )
            })
        })
        .collect::<Result<_>>()?;
    imp.telemetry = telemetry::Telemetry {
        names: order.iter().map(|&i| tel.names[i].clone()).collect(),
        units: order.iter().map(|&i| tel.units[i].clone()).collect(),
        columns: order.iter().map(|&i| tel.columns[i].clone()).collect(),
    };
    Ok((imp, notes))
}

/// Missing channels as the user reads them: each that has no stand-in,
/// with what the identification needs it for.
fn refusal(
    file: &str,
    missing: &[String],
    channels: &[String],
    stand_in: &[String],
) -> miette::Report {
    let lines: Vec<String> = missing
        .iter()
        .zip(channels)
        .filter(|(_, ch)| !stand_in.contains(ch))
        .map(|(text, ch)| {
            let why = NEEDED_FOR
                .iter()
                .find(|(n, _)| n == ch)
                .map_or("", |(_, w)| w);
            format!("  {text}: needed for {why}")
        })
        .collect();
    miette!(
        "{file}: cannot identify: {} of the {} channels the identification needs {} missing with no stand-in (map other names with --map):\n{}{}",
        lines.len(),
        REQUIRED.len(),
        if lines.len() == 1 { "is" } else { "are" },
        lines.join("\n"),
        if stand_in.is_empty() {
            String::new()
        } else {
            format!("\n  ({} would have a stand-in)", stand_in.join(", "))
        }
    )
}

/// The built-in bike with the team's parameter file, if any (errors name
/// its file, line and column).
fn team(params: Option<&Path>) -> Result<TeamBike> {
    let over = match params {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .into_diagnostic()
                .wrap_err_with(|| format!("cannot read {}", p.display()))?;
            Some(
                ParamFile::parse(&text, &p.display().to_string())
                    .map_err(|e| miette::Report::new(*e))?,
            )
        }
        None => None,
    };
    team_bike(over.as_ref()).map_err(|e| match e {
        TeamError::File(e) => miette::Report::new(*e),
        e => miette!("{e}"),
    })
}

/// The tolerance file of `--tolerances` or the shipped one, checked
/// against the bike's parameters and the logger's channels (errors name
/// its file, line and column).
fn tolerances(path: Option<&Path>, team: &TeamBike) -> Result<Tolerances> {
    let parsed = match path {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .into_diagnostic()
                .wrap_err_with(|| format!("cannot read {}", p.display()))?;
            Tolerances::parse(&text, &p.display().to_string())
        }
        None => Tolerances::parse(TOLERANCES_FILE, TOLERANCES_LABEL),
    }
    .map_err(|e| miette::Report::new(*e))?;
    parsed
        .check(&team.dims())
        .map_err(|e| miette::Report::new(*e))?;
    let channels: Vec<(&str, Dim)> = telemetry::channels::all()
        .filter_map(|c| Some((c.name, parse_unit(c.unit).ok()?.1)))
        .collect();
    parsed
        .check_zeros(&channels)
        .map_err(|e| miette::Report::new(*e))?;
    Ok(parsed)
}

/// Every parameter the identification used, for coefficients.json.
fn parameters_json(used: &[UsedParam]) -> serde_json::Value {
    serde_json::Value::Array(
        used.iter()
            .map(|u| {
                serde_json::json!({
                    "name": u.name,
                    "value": u.value,
                    "unit": u.unit,
                    "written": u.written,
                    "source": u.source,
                })
            })
            .collect(),
    )
}
