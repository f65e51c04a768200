//! The `bike-aim` command line: the default job (race the built-in
//! Moto2-like bike 21 laps of the default circuit, then identify the AIM
//! forces from its telemetry), `simulate`, `identify`, `summary`, `codegen`
//! and `eval`; library errors become miette diagnostics here.

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Parser, Subcommand};
use miette::{IntoDiagnostic, Result, WrapErr};

use runtime::evaluator::{Compiled, Evaluator};

use crate::commands::simulate::LogFormat;
use crate::interpreted::Interpreted;

/// bike-aim: model a racebike as a multibody system, derive its equations of
/// motion symbolically and evaluate them.
#[derive(Debug, Parser)]
#[command(name = "bike-aim", version, about)]
pub struct Cli {
    /// What to do; without a command, races the built-in Moto2-like bike for
    /// 21 laps of Catalunya and identifies the AIM forces from its telemetry
    /// (`identify` without a telemetry file).
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// What a logger file holds: columns, units, ranges, rate, duration,
    /// laps, and which channels `identify` would miss.
    Channels {
        /// Telemetry CSV; `-` for standard input.
        file: PathBuf,
    },
    /// Generate the model and print what was generated: functions,
    /// operation counts, M and q_grav at the static pose, named points.
    Summary {
        /// Spec to generate (default: the built-in racebike).
        #[arg(long)]
        spec: Option<PathBuf>,
    },
    /// Write the generated equations as one standalone, dependency-free Rust
    /// file, or as a C99 header and source (`--lang c`).
    Codegen {
        /// The model spec (TOML).
        #[arg(long)]
        spec: PathBuf,
        /// The language: `rust` (`<model>.rs`) or `c` (`<model>.h` and `<model>.c`).
        #[arg(long, value_enum, default_value = "rust")]
        lang: Lang,
        /// Output directory; the file is `<model name>.rs` inside it.
        #[arg(long)]
        out: PathBuf,
        /// Also write the instruction listing `<model name>.listing.txt`.
        #[arg(long)]
        listing: bool,
    },
    /// Race the built-in Moto2-like bike round a circuit and write
    /// telemetry.csv, truth.npy (or truth.csv) and summary.json.
    Simulate {
        /// Built-in circuit (Sepang, Catalunya, Silverstone, Spielberg, Austin,
        /// Shanghai, Suzuka, Hockenheim, Nuerburgring, Budapest, SaoPaulo, Monza,
        /// BrandsHatch, Oschersleben; the rider finishes all 14, README "The
        /// rider on every circuit") or a centre-line CSV.
        #[arg(long, default_value = sim::race::setup::DEFAULT_TRACK)]
        track: String,
        /// The race line to follow: a CSV of `x_m,y_m` points in the centre
        /// line's coordinates (TUMFTM's `racelines/` format), which must lie
        /// inside the track, or `computed` for the minimum-curvature line of
        /// the circuit's centre line. Default: the built-in circuit's (the
        /// computed one where it leaves the track: Austin), or the computed
        /// one for a file.
        #[arg(long)]
        race_line: Option<PathBuf>,
        /// Number of laps.
        #[arg(long, default_value_t = 21)]
        laps: u32,
        /// Seed of the rider's lap-to-lap variation and the sensor noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Integration step in ms, 1-15; the rider commands at every step,
        /// on regulators designed for it. 10 ms (the loggers' tick) by
        /// default; 5 ms takes the truth's energy error from ~1e-6 to
        /// ~1e-7 of the work at ~1.4x the time (README, "Step size").
        #[arg(long, default_value_t = 10.0)]
        step_ms: f64,
        /// Aerodynamic loads: the shipped pure aerodynamics, or Appendix B's
        /// six AIM fits applied literally (they contain the rider's motion,
        /// Sec. 6.5).
        #[arg(long, value_enum, default_value_t = Aero::Default)]
        aero: Aero,
        /// The race's true bike: the nominal one the identification assumes,
        /// or its toleranced parameters drawn for the seed
        /// (`model-spec/racebike-tolerances.toml`; the draw is listed in
        /// summary.json). Nominal by default while the rider cannot ride
        /// every drawn bike (README, "The true bike").
        #[arg(long, value_enum, default_value_t = crate::commands::simulate::Truth::Nominal)]
        truth: crate::commands::simulate::Truth,
        /// The ground truth's file: NumPy `truth.npy` (named float64
        /// fields: `pandas.DataFrame(numpy.load("truth.npy"))`) or
        /// `truth.csv` (MATLAB: `readtable`).
        #[arg(long, value_enum, default_value_t = crate::commands::simulate::TruthFile::Npy)]
        truth_file: crate::commands::simulate::TruthFile,
        /// Telemetry file format: bike-aim CSV, MoTeC i2's CSV export, or
        /// MoTeC `.ld` (with its `.ldx` of lap beacons) to open in MoTeC i2.
        #[arg(long, value_enum, default_value_t = LogFormat::Csv)]
        format: LogFormat,
        /// Output directory (created; existing results are never overwritten).
        /// Default: `runs/<track>-<laps>laps-seed<seed>`, numbered `-2`, `-3`
        /// ... when that exists.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Identify the AIM forces and coefficient curves from race telemetry
    /// (without TELEMETRY: race the default 21 laps first, then identify).
    Identify {
        /// Telemetry CSV (Table 5.1 channel names, optional units row, GPS and
        /// IMU; `,` `;` or tab delimited; UTF-8 or Latin-1); `-` for standard input.
        telemetry: Option<PathBuf>,
        /// Channel map (TOML `[channels]` bike-aim name = "column") for other naming schemes.
        #[arg(long)]
        map: Option<PathBuf>,
        /// The team's bike: a parameter file (`[parameters]` name = "value unit")
        /// overriding any parameter of `model-spec/racebike.toml` (masses, CoG,
        /// inertias, geometry, tyre radii) and of `model-spec/racebike-forces.toml`
        /// (tyres, springs, drive line, logger constants).
        #[arg(long)]
        params: Option<PathBuf>,
        /// Output directory (default: next to the telemetry, `<name>-aim`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write the report even when no sample lies in the final AIM segment
        /// or a drag fit fails (the report says so; the exit status is 0).
        #[arg(long)]
        force: bool,
        /// What the team knows of its bike and sensors: a tolerance file
        /// (`[tolerances]` parameter = { sd, source }, `[sensor_zeros]`
        /// channel = { sd, estimated_sd, source }) for the error budget
        /// (default: `model-spec/racebike-tolerances.toml`).
        #[arg(long)]
        tolerances: Option<PathBuf>,
        /// Leave the error budget out (no total bands; ~0.6 s less on
        /// the default race).
        #[arg(long)]
        no_budget: bool,
        /// How the lateral balance is closed: the trajectory
        /// reconstruction's heading (c_Y identified), or the sideslip
        /// closure (c_Y = 0 assumed, the earlier route, for comparison).
        #[arg(long, value_enum, default_value = "reconstruction")]
        method: Method,
        /// Also run a Monte Carlo of N draws of every budget source at once
        /// (each the lap's second preparation pass, its AIM segment's solve
        /// and the fits again, ~0.05 s per draw per core), to check the
        /// budget's first order against it.
        #[arg(long, value_name = "N", default_value_t = 0)]
        monte_carlo: usize,
    },
    /// Linearise a bicycle spec (floating rear frame, steer joint, two
    /// rolling wheels) about upright straight running: the benchmark's M,
    /// C1, K0, K2, the eigenvalues against speed and the weave and capsize
    /// speeds (Meijaard et al. 2007).
    Linearise {
        /// The spec, e.g. tests/models/whipple.toml.
        #[arg(long)]
        spec: PathBuf,
        /// Speeds LO:HI:STEP in m/s.
        #[arg(long, default_value = "0:10:0.5", value_parser = crate::commands::linearise::parse_speeds)]
        speeds: crate::commands::linearise::Speeds,
        /// The steer joint, when the spec has more than one candidate.
        #[arg(long)]
        steer: Option<String>,
        /// Also write everything as JSON to this (new) file.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Evaluate the model at states read as JSON `[{"y": [...], "z": [...]}, ...]`.
    Eval {
        /// JSON file with the states; standard input when absent or `-`.
        file: Option<PathBuf>,
        /// Evaluate this spec (interpreted) instead of the compiled racebike.
        #[arg(long)]
        spec: Option<PathBuf>,
        /// Also run every generated function (orientations, Jacobians, tyre
        /// contacts, constraint functions, ...) on each state: `functions`
        /// in the output, `skipped` for those whose inputs the state lacks.
        #[arg(long)]
        functions: bool,
        /// Override the spec's base parameters from a parameter file
        /// (`[parameters] m_C = "190 kg"`); derived ones follow.
        #[arg(long)]
        params: Option<PathBuf>,
    },
}

/// The language `codegen` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Lang {
    /// One standalone Rust file.
    Rust,
    /// A C99 header and source.
    C,
}

/// How `identify` closes the lateral balance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Trajectory reconstruction (EKF + RTS smoother): heading, sideslip,
    /// sensor zeros; c_Y identified.
    Reconstruction,
    /// Sideslip closure: c_Y = 0 assumed.
    Closure,
}

/// Aerodynamic coefficients of `simulate`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Aero {
    /// Pure aerodynamics of plausible size (`model-spec/racebike-forces.toml`).
    Default,
    /// The six AIM fits of Appendix B (Eqs. B.1-B.6).
    AppendixB,
}

/// Loads a spec; its warnings (unused parameters) go to stderr with the
/// spec's own excerpt, and the job goes on.
fn load_spec(path: &Path) -> Result<model_spec::Spec> {
    let spec = model_spec::load(path).map_err(miette::Report::new)?;
    if !spec.warnings.is_empty() {
        let label = path.display().to_string();
        let src = std::fs::read_to_string(path).into_diagnostic()?;
        for w in &spec.warnings {
            eprintln!(
                "{:?}",
                miette::Report::new(model_spec::WarningReport::new(w, &label, &src))
            );
        }
    }
    Ok(spec)
}

/// Runs the CLI.
pub fn run(cli: Cli) -> Result<()> {
    // The default job: race the built-in 21 laps, then identify them.
    let default_job = Command::Identify {
        telemetry: None,
        map: None,
        params: None,
        out: None,
        force: false,
        tolerances: None,
        no_budget: false,
        method: Method::Reconstruction,
        monte_carlo: 0,
    };
    match cli.command.unwrap_or(default_job) {
        Command::Channels { file } => crate::commands::channels::run(&file),
        Command::Summary { spec } => summary(spec.as_deref()),
        Command::Codegen {
            spec,
            lang,
            out,
            listing,
        } => codegen(&spec, lang, &out, listing),
        Command::Eval {
            file,
            spec,
            functions,
            params,
        } => eval(
            file.as_deref(),
            spec.as_deref(),
            functions,
            params.as_deref(),
        ),
        Command::Linearise {
            spec,
            speeds,
            steer,
            json,
        } => crate::commands::linearise::run(
            &spec,
            &load_spec(&spec)?,
            speeds,
            steer.as_deref(),
            json.as_deref(),
        ),
        Command::Identify {
            telemetry,
            map,
            params,
            out,
            force,
            tolerances,
            no_budget,
            method,
            monte_carlo,
        } => crate::commands::identify::run(
            telemetry.as_deref(),
            &crate::commands::identify::Options {
                map: map.as_deref(),
                params: params.as_deref(),
                out: out.as_deref(),
                force,
                tolerances: tolerances.as_deref(),
                budget: !no_budget,
                method: match method {
                    Method::Reconstruction => identify::pipeline::Method::Reconstruction,
                    Method::Closure => identify::pipeline::Method::Closure,
                },
                monte_carlo,
            },
        ),
        Command::Simulate {
            track,
            race_line,
            laps,
            seed,
            step_ms,
            aero,
            truth,
            truth_file,
            format,
            out,
        } => {
            let out =
                out.unwrap_or_else(|| crate::commands::simulate::fresh_dir(&track, laps, seed));
            let aero = match aero {
                Aero::Default => None,
                Aero::AppendixB => Some(runtime::forces::aero::AeroCoefficients::AppendixB),
            };
            let race = crate::commands::simulate::RaceSpec {
                track: &track,
                race_line: race_line.as_deref(),
                laps,
                seed,
                step: step_ms * 1e-3,
                aero,
                truth,
                truth_file,
            };
            crate::commands::simulate::simulate(&race, format, &out)
        }
    }
}

fn summary(spec_path: Option<&Path>) -> Result<()> {
    let (spec, label) = match spec_path {
        Some(p) => (load_spec(p)?, p.display().to_string()),
        None => (
            model_spec::parse(generated::RACEBIKE_SPEC, "model-spec/racebike.toml")
                .map_err(|e| miette::Report::new(*e))?,
            "model-spec/racebike.toml (built in)".to_string(),
        ),
    };
    let t0 = Instant::now();
    let model = codegen::generate(&spec, &label);
    let t_gen = t0.elapsed();
    let src = model.rust();
    let t_all = t0.elapsed();
    println!("bike-aim: model `{}` from {}", model.model_name, label);
    println!(
        "  {} bodies, y: {} coordinates, z: {} velocities, {} parameters ({} derived)",
        model.body_ids.len(),
        model.y_names.len(),
        model.z_names.len(),
        model.params.len(),
        model.derived.len()
    );
    for d in &model.derived {
        println!(
            "    {} = {} = {:.6} {}",
            d.name, d.written, d.value, d.si_unit
        );
    }
    println!(
        "  derived in {:.1} ms, emitted {} lines of Rust in {:.1} ms more ({} DAG nodes)",
        t_gen.as_secs_f64() * 1e3,
        src.lines().count(),
        (t_all - t_gen).as_secs_f64() * 1e3,
        model.graph.len()
    );
    println!("\nGenerated functions and their cost after CSE:");
    print!("{}", model.summary());
    let ev = Interpreted::from_generated(model, &spec);
    let y = spec.static_pose();
    let z = vec![0.0; spec.n_z()];
    let e = ev.evaluate(&y, &z);
    println!("\nStatic pose y0 = {:?}", y);
    println!("Mass matrix M(y0) (SI):");
    let names = &ev.model.z_names;
    print!("{:>11}", "");
    for n in names {
        print!("{n:>11}");
    }
    println!();
    for (i, row) in e.m.iter().enumerate() {
        print!("{:>11}", names[i]);
        for v in row {
            print!("{v:>11.4}");
        }
        println!();
    }
    println!("q_grav(y0) = {:.3?}", e.q_grav);
    for (name, r, _) in &e.points {
        println!("r_{name}(y0) = [{:.4}, {:.4}, {:.4}] m", r[0], r[1], r[2]);
    }
    Ok(())
}

fn codegen(spec_path: &Path, lang: Lang, out: &Path, listing: bool) -> Result<()> {
    let spec = load_spec(spec_path)?;
    let model = codegen::generate(&spec, &spec_path.display().to_string());
    std::fs::create_dir_all(out)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot create {}", out.display()))?;
    let mut files = match lang {
        Lang::Rust => vec![(format!("{}.rs", model.model_name), model.rust())],
        Lang::C => {
            let c = model.c();
            vec![
                (format!("{}.h", model.model_name), c.header),
                (format!("{}.c", model.model_name), c.source),
            ]
        }
    };
    if listing {
        files.push((format!("{}.listing.txt", model.model_name), model.listing()));
    }
    // Nothing a user has is overwritten: every file is checked first, so a
    // refusal writes none of them.
    for (name, _) in &files {
        let path = out.join(name);
        if path.exists() {
            return Err(miette::miette!(
                "{} already exists: choose another --out or remove it (codegen never overwrites)",
                path.display()
            ));
        }
    }
    for (name, text) in &files {
        use std::io::Write as _;
        let path = out.join(name);
        std::fs::File::create_new(&path)
            .and_then(|mut f| f.write_all(text.as_bytes()))
            .into_diagnostic()
            .wrap_err_with(|| format!("cannot write {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

fn eval(
    file: Option<&Path>,
    spec_path: Option<&Path>,
    functions: bool,
    params: Option<&Path>,
) -> Result<()> {
    let text = match file {
        Some(p) if p != Path::new("-") => std::fs::read_to_string(p)
            .into_diagnostic()
            .wrap_err_with(|| format!("cannot read {}", p.display()))?,
        _ => {
            let mut s = String::new();
            std::io::stdin()
                .read_to_string(&mut s)
                .into_diagnostic()
                .wrap_err("cannot read standard input")?;
            s
        }
    };
    let out = if functions || params.is_some() {
        // The interpreter runs every generated function, with any parameters.
        let spec = match spec_path {
            Some(p) => load_spec(p)?,
            None => model_spec::parse(generated::RACEBIKE_SPEC, "model-spec/racebike.toml")
                .map_err(|e| miette::Report::new(*e))?,
        };
        let mut ev = Interpreted::new(&spec);
        if let Some(p) = params {
            ev = with_params(ev, &spec, p)?;
        }
        if functions {
            crate::eval::run_functions(&text, &ev).into_diagnostic()?
        } else {
            crate::eval::run(&text, &ev).into_diagnostic()?
        }
    } else {
        let ev: Box<dyn Evaluator> = match spec_path {
            Some(p) => Box::new(Interpreted::new(&load_spec(p)?)),
            None => Box::new(Compiled::default()),
        };
        crate::eval::run(&text, ev.as_ref()).into_diagnostic()?
    };
    println!("{}", serde_json::to_string_pretty(&out).into_diagnostic()?);
    Ok(())
}

/// `ev` with the base parameters of the file at `path` (units as the
/// spec's; a derived or unknown name is an error at its line).
fn with_params(ev: Interpreted, spec: &model_spec::Spec, path: &Path) -> Result<Interpreted> {
    use model_spec::paramfile::ParamFile;
    let text = std::fs::read_to_string(path)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot read {}", path.display()))?;
    let file = ParamFile::parse(&text, &path.display().to_string())
        .map_err(|e| miette::Report::new(*e))?;
    let mut values = Vec::new();
    for p in &file.params {
        let fail = |message: String, label: &str| {
            Err(miette::Report::new(*file.error_at(p, message, label)))
        };
        match spec.params.iter().find(|s| s.name == p.name) {
            None => {
                let help = model_spec::closest(
                    &p.name,
                    spec.base_params().map(|s| s.name.as_str()),
                    "parameter",
                );
                return fail(
                    format!("unknown parameter `{}` of the spec: {help}", p.name),
                    "not in the spec",
                );
            }
            Some(s) if s.is_derived() => {
                return fail(
                    format!(
                        "`{}` is derived in the spec (`{}`): set the parameters it is computed from",
                        s.name, s.written
                    ),
                    "derived, cannot be set",
                );
            }
            Some(s) if s.dim != p.dim => {
                return fail(
                    format!(
                        "`{}` is in {} but the spec's is in {}",
                        p.name, p.dim, s.dim
                    ),
                    "wrong unit",
                );
            }
            Some(_) => values.push((p.name.as_str(), p.value)),
        }
    }
    ev.with_base_values(&values)
        .map_err(|e| miette::miette!("{e}"))
}
