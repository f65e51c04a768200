//! The files of a finished identification: `coefficients.json`, `aim.csv`,
//! every figure as SVG and PNG, and `index.html`, written into a directory
//! that must not hold any of them yet (results are never overwritten).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use identify::Identification;
use identify::representative::Averaging;

use crate::{figures, raster};

/// Why the report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The output directory cannot be created.
    #[error("cannot create {}", path.display())]
    Directory {
        /// The directory.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A file exists already or cannot be created or written.
    #[error(
        "{} already exists or cannot be written (results are never overwritten)",
        path.display()
    )]
    File {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The coefficient table or the per-sample CSV could not be encoded.
    #[error("{}: {source}", path.display())]
    Encode {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A figure could not be rasterised.
    #[error("{name}: {source}")]
    Raster {
        /// The PNG's file name.
        name: String,
        /// What the rasteriser said.
        #[source]
        source: raster::RasterError,
    },
}

/// The columns of `aim.csv`, in order.
pub const AIM_CSV_COLUMNS: [&str; 28] = [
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
];

/// Writes the report files into `out` (coefficients.json, aim.csv, the
/// figures as SVG and PNG, index.html), refusing to overwrite earlier ones;
/// `source` names the telemetry in the report, `warnings` (what makes the
/// identification doubtful) go into coefficients.json and the top of
/// index.html, `parameters` (every parameter of the bike used) into
/// coefficients.json.
pub fn write_report(
    id: &Identification,
    averaging: &Averaging,
    out: &Path,
    source: &str,
    warnings: &[String],
    parameters: &serde_json::Value,
) -> Result<(), ReportError> {
    std::fs::create_dir_all(out).map_err(|e| ReportError::Directory {
        path: out.to_path_buf(),
        source: e,
    })?;
    let file_error = |name: &str| {
        let path = out.join(name);
        move |e| ReportError::File { path, source: e }
    };
    let create = |name: &str| std::fs::File::create_new(out.join(name)).map_err(file_error(name));
    let encode = |name: &str| {
        let path = out.join(name);
        move |e: Box<dyn std::error::Error + Send + Sync>| ReportError::Encode { path, source: e }
    };
    let report = serde_json::json!({
        "warnings": warnings,
        "parameters": parameters,
        "representative_lap": averaging,
        "sensor_zeros": id.sensor_zeros,
        "load_failures": {
            "count": id.load_failures.len(),
            "times_s": id.load_failures,
        },
        "capped_loads": {
            "count": id.capped_loads.len(),
            "times_s": id.capped_loads,
        },
        "fits": id.fits,
        "error_budget": id.budget,
        "reconstruction": id.reconstruction,
        "reconstruction_refused": id.reconstruction_refused,
    });
    let plots = figures::plots(id);
    // The tables are written while the figures are rasterised (a race's
    // aim.csv is megabytes of numbers; rasterising is most of the time).
    let (tables, pngs) = rayon::join(
        || -> Result<(), ReportError> {
            // Buffered: serde_json writes token by token (unbuffered, the
            // 0.4 MB file took 0.15 s of system calls).
            let mut json = std::io::BufWriter::new(create("coefficients.json")?);
            serde_json::to_writer_pretty(&mut json, &report)
                .map_err(|e| encode("coefficients.json")(e.into()))?;
            json.flush().map_err(file_error("coefficients.json"))?;
            write_aim_csv(id, create("aim.csv")?).map_err(|e| encode("aim.csv")(e.into()))
        },
        || raster::png_all(&plots),
    );
    tables?;
    for ((name, svg), png) in plots.iter().zip(pngs) {
        create(name)?
            .write_all(svg.as_bytes())
            .map_err(file_error(name))?;
        let png_name = name.replace(".svg", ".png");
        let png = png.map_err(|source| ReportError::Raster {
            name: png_name.clone(),
            source,
        })?;
        create(&png_name)?
            .write_all(&png)
            .map_err(file_error(&png_name))?;
    }
    create("index.html")?
        .write_all(figures::index_html(id, averaging, &plots, source, warnings).as_bytes())
        .map_err(file_error("index.html"))?;
    Ok(())
}

/// One row per identified sample, the columns of [`AIM_CSV_COLUMNS`].
fn write_aim_csv(id: &Identification, file: std::fs::File) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file));
    w.write_record(AIM_CSV_COLUMNS)?;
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
        w.write_record(&r)?;
    }
    w.flush()?;
    Ok(())
}
