//! `bike-aim linearise --spec FILE --speeds LO:HI:STEP`: a bicycle spec's
//! benchmark matrices, its eigenvalues against speed and the speeds where
//! its upright straight running turns stable and unstable again
//! ([`crate::linearise`]); printed, and written as JSON with `--json`.

use std::path::Path;

use miette::{IntoDiagnostic, Result, WrapErr};
use serde::Serialize;

use crate::interpreted::Interpreted;
use crate::linearise::{Benchmark, Layout, benchmark};

/// A speed range `lo:hi:step`, m/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Speeds {
    lo: f64,
    hi: f64,
    step: f64,
}

impl Speeds {
    /// The speeds lo, lo + step, ... up to hi (within a millionth of a step).
    pub fn list(&self) -> Vec<f64> {
        let n = ((self.hi - self.lo) / self.step + 1e-6).floor() as usize;
        (0..=n).map(|k| self.lo + k as f64 * self.step).collect()
    }
}

/// Parses `lo:hi:step` (clap's value parser).
pub fn parse_speeds(s: &str) -> Result<Speeds, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let [lo, hi, step] = parts.as_slice() else {
        return Err(format!("`{s}`: expected LO:HI:STEP in m/s, e.g. 0:10:0.5"));
    };
    let num = |t: &str, what: &str| {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{s}`: {what} `{t}` is not a number"))
    };
    let (lo, hi, step) = (num(lo, "LO")?, num(hi, "HI")?, num(step, "STEP")?);
    if !(step > 0.0) || hi < lo || lo < 0.0 {
        return Err(format!("`{s}`: needs 0 <= LO <= HI and STEP > 0"));
    }
    if (hi - lo) / step > 100_000.0 {
        return Err(format!("`{s}`: more than 100000 speeds"));
    }
    Ok(Speeds { lo, hi, step })
}

#[derive(Serialize)]
struct Row {
    v: f64,
    /// [re, im] pairs, 1/s, sorted by real part.
    eigenvalues: Vec<[f64; 2]>,
}

#[derive(Serialize)]
struct Report<'a> {
    model: &'a str,
    spec: String,
    steer_joint: &'a str,
    convention: &'static str,
    equation: &'static str,
    #[serde(flatten)]
    matrices: &'a Benchmark,
    speeds: Vec<Row>,
    /// Where the largest real part falls below zero (upright running turns
    /// stable: the weave speed) and rises above it (the capsize speed).
    stable_from: Vec<f64>,
    unstable_from: Vec<f64>,
}

fn show(name: &str, a: &[[f64; 2]; 2]) -> String {
    format!(
        "{name:<3}= [[{:>20.14}, {:>20.14}],\n      [{:>20.14}, {:>20.14}]]",
        a[0][0], a[0][1], a[1][0], a[1][1]
    )
}

/// Runs the command.
pub fn run(
    spec_path: &Path,
    spec: &model_spec::Spec,
    speeds: Speeds,
    steer: Option<&str>,
    json: Option<&Path>,
) -> Result<()> {
    if let Some(j) = json
        && j.exists()
    {
        return Err(miette::miette!(
            "{} already exists: choose another --json or remove it (linearise never overwrites)",
            j.display()
        ));
    }
    let layout = Layout::of(spec, steer).into_diagnostic()?;
    let ev = Interpreted::new(spec);
    let b = benchmark(&ev, &layout).into_diagnostic()?;
    let list = speeds.list();
    let rows: Vec<Row> = list
        .iter()
        .map(|&v| Row {
            v,
            eigenvalues: b.eigenvalues(v).into_iter().map(|(r, i)| [r, i]).collect(),
        })
        .collect();
    // The sign changes of the largest real part over the requested range
    // (scanned at a tenth of its step, bisected to 1e-13 m/s).
    let bounds = b.stability_bounds(speeds.lo, speeds.hi, speeds.step / 10.0);
    let stable_from: Vec<f64> = bounds.iter().filter(|b| b.1).map(|b| b.0).collect();
    let unstable_from: Vec<f64> = bounds.iter().filter(|b| !b.1).map(|b| b.0).collect();
    println!(
        "bike-aim: model `{}` linearised about upright straight running (steer joint `{}`)",
        spec.name, layout.steer
    );
    println!("  M q'' + v C1 q' + (g K0 + v^2 K2) q = f,  q = (roll, steer), benchmark signs");
    println!(
        "  (Meijaard et al. 2007: x forward, y right, z down; roll and steer to the right positive)"
    );
    for (n, a) in [("M", &b.m), ("C1", &b.c1), ("K0", &b.k0), ("K2", &b.k2)] {
        println!("{}", show(n, a));
    }
    println!(
        "  form check (K(2) = g K0 + 4 K2, C(2) = 2 C1): {:.1e}",
        b.form_check
    );
    for v in &stable_from {
        println!("  stable from {v:.12} m/s (the weave speed)");
    }
    for v in &unstable_from {
        println!("  unstable again from {v:.12} m/s (the capsize speed)");
    }
    println!("\n{:>8}  eigenvalues [1/s]", "v [m/s]");
    for r in &rows {
        let e: Vec<String> = r
            .eigenvalues
            .iter()
            .map(|[re, im]| {
                if *im == 0.0 {
                    format!("{re:>11.6}")
                } else {
                    format!("{re:>11.6}{im:+.6}i")
                }
            })
            .collect();
        println!("{:>8.3}  {}", r.v, e.join("  "));
    }
    if let Some(j) = json {
        let report = Report {
            model: &spec.name,
            spec: spec_path.display().to_string(),
            steer_joint: &layout.steer,
            convention: "benchmark (Meijaard et al. 2007): x forward, y right, z down; q = (roll, steer), both to the right positive",
            equation: "M q'' + v C1 q' + (g K0 + v^2 K2) q = f",
            matrices: &b,
            speeds: rows,
            stable_from,
            unstable_from,
        };
        let text = serde_json::to_string_pretty(&report).into_diagnostic()?;
        std::fs::File::create_new(j)
            .and_then(|mut f| std::io::Write::write_all(&mut f, text.as_bytes()))
            .into_diagnostic()
            .wrap_err_with(|| format!("cannot write {}", j.display()))?;
        eprintln!("wrote {}", j.display());
    }
    Ok(())
}
