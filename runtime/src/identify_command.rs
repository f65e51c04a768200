//! The `bike-aim identify` job: telemetry in (or the default race when none
//! is given), `coefficients.json` and `aim.csv` out.

use std::path::{Path, PathBuf};
use std::time::Instant;

use miette::{IntoDiagnostic, Result, WrapErr, miette};
use model_spec::paramfile::ParamFile;

use crate::bike::{Bike, FORCES_FILE};
use crate::forces::driveline::Driveline;
use crate::gps::Reference;
use crate::identify::{self, Identification};
use crate::logger::LoggerSetup;
use crate::prep::REQUIRED;
use crate::representative::{Averaging, representative_lap};
use crate::telemetry::{ChannelMap, read_csv};

/// Identifies `telemetry` (with an optional channel map) into `out`.
pub fn run(telemetry: Option<&Path>, map: Option<&Path>, out: Option<&Path>) -> Result<()> {
    let (file, out) = match telemetry {
        Some(f) => (
            f.to_path_buf(),
            out.map(Path::to_path_buf).unwrap_or_else(|| {
                crate::race::command::next_free(PathBuf::from(format!(
                    "{}-aim",
                    f.with_extension("").display()
                )))
            }),
        ),
        None => {
            // The built-in default: race it first.
            let track = crate::race::setup::DEFAULT_TRACK;
            let race_dir = crate::race::command::fresh_dir(track, 21, 1);
            crate::race::command::simulate(track, 21, 1, None, &race_dir)?;
            let out = out
                .map(Path::to_path_buf)
                .unwrap_or_else(|| race_dir.join("aim"));
            (race_dir.join("telemetry.csv"), out)
        }
    };
    let started = Instant::now();
    let text = std::fs::read_to_string(&file)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot read {}", file.display()))?;
    let channel_map = match map {
        Some(p) => {
            let t = std::fs::read_to_string(p)
                .into_diagnostic()
                .wrap_err_with(|| format!("cannot read {}", p.display()))?;
            ChannelMap::from_toml(&t, &p.display().to_string()).map_err(|e| miette!("{e}"))?
        }
        None => ChannelMap::default(),
    };
    let tel = read_csv(&text, &file.display().to_string(), &channel_map, &REQUIRED)
        .map_err(|e| miette!("{e}"))?;
    let bike = Bike::default_racebike();
    let f = ParamFile::parse(FORCES_FILE, "model-spec/racebike-forces.toml")
        .map_err(|e| miette::Report::new(*e))?;
    // The preparation uses the logger's constants (shock ratio, swingarm
    // extension and length); its GPS reference is not needed (positions are
    // taken about the first fix), so any will do.
    let setup = LoggerSetup::from_file(
        &f,
        &bike.model,
        Reference {
            lat: 0.0,
            lon: 0.0,
            alt: 0.0,
        },
    )
    .map_err(|e| miette!("{e}"))?;
    let driveline = Driveline::from_file(&f).map_err(|e| miette!("{e}"))?;
    let (lap, averaging) =
        representative_lap(&tel).map_err(|e| miette!("{}: {e}", file.display()))?;
    let id = identify::identify(&lap, &bike, &setup, &driveline).map_err(|e| miette!("{e}"))?;
    write_report(&id, &averaging, &out, &file.display().to_string())?;
    println!(
        "representative lap of {} laps ({} left out: {:?}), {} segments; identified {} samples ({} in the final AIM segment) from {} in {:.2?}",
        averaging.laps_used.len(),
        averaging.laps_left_out.len(),
        averaging.laps_left_out,
        averaging.segments,
        id.samples.len(),
        id.samples.iter().filter(|s| s.aim_segment).count(),
        file.display(),
        started.elapsed()
    );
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
        let coeffs = match &fr.failed {
            Some(why) => vec![format!("no fit: {why}")],
            None => fr.coefficient_texts(),
        };
        println!(
            "  {:8} vs {:16} Eq. {:4} R^2 {:.3}  {}",
            fr.quantity,
            fr.against,
            fr.equation,
            fr.r2,
            coeffs.join(", ")
        );
    }
    println!(
        "wrote {}/coefficients.json, aim.csv, index.html and the figures (SVG and PNG)",
        out.display()
    );
    Ok(())
}

/// Writes the report files into `out` (coefficients.json, aim.csv, the
/// figures as SVG and PNG, index.html), refusing to overwrite earlier ones;
/// `source` names the telemetry in the report.
pub fn write_report(
    id: &Identification,
    averaging: &Averaging,
    out: &Path,
    source: &str,
) -> Result<()> {
    std::fs::create_dir_all(out)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot create {}", out.display()))?;
    let create = |name: &str| {
        std::fs::File::create_new(out.join(name))
            .into_diagnostic()
            .wrap_err_with(|| {
                format!(
                    "{} already exists or cannot be created (results are never overwritten)",
                    out.join(name).display()
                )
            })
    };
    let report = serde_json::json!({
        "representative_lap": averaging,
        "sensor_zeros": id.sensor_zeros,
        "fits": id.fits,
    });
    serde_json::to_writer_pretty(create("coefficients.json")?, &report).into_diagnostic()?;
    let mut w = csv::Writer::from_writer(std::io::BufWriter::new(create("aim.csv")?));
    w.write_record([
        "t",
        "lap",
        "distance",
        "v",
        "a",
        "lean_deg",
        "chi",
        "group",
        "aim_segment",
        "Fx_p",
        "Fy_p",
        "Fz_p",
        "Mx_p",
        "My_p",
        "Mz_p",
        "c_D",
        "c_Y",
        "c_L",
        "c_roll",
        "c_pitch",
        "c_yaw",
        "q_dyn",
        "wheelbase",
        "Fz_H",
        "Fz_V",
        "Fx_H",
        "Fx_V",
        "T_steer",
    ])
    .into_diagnostic()?;
    for s in &id.samples {
        let mut r: Vec<String> = vec![
            s.t.to_string(),
            s.lap.to_string(),
            s.distance.to_string(),
            s.v.to_string(),
            s.a.to_string(),
            s.lean_deg.to_string(),
            s.chi.to_string(),
            s.group.clone(),
            (s.aim_segment as u8).to_string(),
        ];
        r.extend(
            s.force_p
                .iter()
                .chain(&s.moment_p)
                .chain(&s.c_force)
                .chain(&s.c_moment)
                .chain(&[
                    s.q_dyn,
                    s.wheelbase,
                    s.fz.0,
                    s.fz.1,
                    s.fx.0,
                    s.fx.1,
                    s.steer_torque,
                ])
                .map(|v| v.to_string()),
        );
        w.write_record(&r).into_diagnostic()?;
    }
    w.flush().into_diagnostic()?;
    let plots = crate::report::plots(id);
    // The PNGs rasterised on both cores (a figure of a few thousand dots
    // takes ~0.1 s); written after, in order, so a failure names its file.
    let pngs: Vec<Result<Vec<u8>, String>> = std::thread::scope(|scope| {
        let half = plots.len().div_ceil(2);
        let workers: Vec<_> = plots
            .chunks(half.max(1))
            .map(|chunk| {
                scope.spawn(move || {
                    chunk
                        .iter()
                        .map(|(_, svg)| crate::raster::png(svg))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("rasteriser thread"))
            .collect()
    });
    for ((name, svg), png) in plots.iter().zip(pngs) {
        use std::io::Write as _;
        create(name)?.write_all(svg.as_bytes()).into_diagnostic()?;
        let png_name = name.replace(".svg", ".png");
        let png = png.map_err(|e| miette::miette!("{png_name}: {e}"))?;
        create(&png_name)?.write_all(&png).into_diagnostic()?;
    }
    use std::io::Write as _;
    create("index.html")?
        .write_all(crate::report::index_html(id, averaging, &plots, source).as_bytes())
        .into_diagnostic()?;
    Ok(())
}
