//! The recovery matrix: how far the identification lies from the
//! simulator's truth on races written by `bike-aim simulate` (any circuit,
//! seed, truth drawn or nominal), and how often its bands hold the truth.
//! For each race directory the telemetry is identified as `bike-aim
//! identify` does (the reconstruction route; `METHOD=closure` for the
//! closure route), with the nominal bike and the shipped tolerances only;
//! each reported curve's form is fitted to the coefficients the simulator
//! applied (the truth file, averaged over the same laps) over the same samples,
//! and the two are compared: c_D at zero lean in per cent (Eq. 6.1 at 50
//! m/s), the others as their largest difference over the checkpoints; and
//! at 9 checkpoints per curve over its samples' range, whether the applied
//! curve lies inside the identified one's 95 % band: the regression band
//! for independent residuals, for correlated ones, and the total band of
//! the error budget, with the total band's mean half-width and the rms
//! error at the checkpoints. Per curve it ends with the total band's mean
//! half-width over the rms error over all races.
//!
//! Run: `cargo run --release -p identify --example recovery -- RACE_DIR ...`

use identify::analysis::average_laps;
use identify::fit;
use identify::pipeline::{Curve, Method, identify_log};
use identify::prep::REQUIRED;
use identify::rate::at_analysis_rate;
use model_spec::tolerances::Tolerances;
use runtime::team::{TOLERANCES_FILE, TOLERANCES_LABEL, team_bike};
use telemetry::{ChannelMap, import};

/// A band `[x, lower, fit, upper]` at `x`, linearly between its points.
fn band_at(band: &[[f64; 4]], x: f64) -> (f64, f64) {
    let k = band
        .windows(2)
        .position(|w| x <= w[1][0])
        .unwrap_or(band.len() - 2);
    let (a, b) = (band[k], band[k + 1]);
    let s = ((x - a[0]) / (b[0] - a[0])).clamp(0.0, 1.0);
    (a[1] + s * (b[1] - a[1]), a[3] + s * (b[3] - a[3]))
}

/// Per curve over all races: checkpoints, inside (independent, correlated,
/// total), sum of the total half-widths, sum of squared errors.
#[derive(Default, Clone, Copy)]
struct Tally {
    points: usize,
    inside: [usize; 3],
    half_width: f64,
    error2: f64,
}

fn main() {
    let team = team_bike(None).expect("the shipped bike");
    let tolerances =
        Tolerances::parse(TOLERANCES_FILE, TOLERANCES_LABEL).expect("the shipped tolerances");
    println!("race | truth | laps | curve: error (inside independent/correlated/total of 9) ...");
    let mut tally: Vec<(String, Tally)> = Vec::new();
    for dir in std::env::args().skip(1) {
        let dir = std::path::Path::new(&dir);
        let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_default();
        let truth = if summary.contains("\"truth\": \"nominal\"") {
            "nominal"
        } else {
            "drawn"
        };
        let bytes = std::fs::read(dir.join("telemetry.csv")).expect("telemetry.csv");
        let imported = import(
            &bytes,
            "telemetry.csv",
            &ChannelMap::default(),
            &REQUIRED,
            None,
        )
        .expect("readable telemetry");
        let (tel, _) = at_analysis_rate(&imported.telemetry);
        let started = std::time::Instant::now();
        let method = match std::env::var("METHOD").as_deref() {
            Ok("closure") => Method::Closure,
            _ => Method::Reconstruction,
        };
        let Ok((id, averaging)) = identify_log(&tel, &team, Some(&tolerances), method, 0) else {
            println!("{} | {truth} | no lap to average", dir.display());
            continue;
        };
        let took = started.elapsed();
        if let Some(why) = &id.reconstruction_refused {
            println!("{}: reconstruction refused: {why}", dir.display());
        }
        let table = sim::truth_table::read(dir).expect("the race's truth");
        let applied = |name: &str| {
            average_laps(
                &table.column(name).expect("truth column"),
                &averaging.ranges,
            )
        };
        // The samples with the applied coefficients in place of the
        // identified ones (the truth is at 100 Hz, the analysis rate).
        let columns: Vec<Vec<f64>> = ["c_x", "c_y", "c_z", "c_mx", "c_my", "c_mz"]
            .iter()
            .map(|c| applied(c))
            .collect();
        let truth_samples: Vec<identify::AimSample> = id
            .samples
            .iter()
            .map(|s| {
                let k = ((s.t / 0.01).round() as usize).min(columns[0].len() - 1);
                let mut t = s.clone();
                t.c_force = [columns[0][k], columns[1][k], columns[2][k]];
                t.c_moment = [columns[3][k], columns[4][k], columns[5][k]];
                t
            })
            .collect();
        let mut cells = Vec::new();
        for r in &id.fits {
            let label = format!("{} {}", r.quantity, r.equation);
            let Some(curve) = Curve::of(r) else { continue };
            if r.failed.is_some() || r.band_total.is_empty() {
                cells.push(format!("{label}: no fit"));
                continue;
            }
            let (x, yi) = curve.data(&id.samples);
            let (_, yt) = curve.data(&truth_samples);
            let (Ok(fi), Ok(ft)) = (fit::fit(curve.form, &x, &yi), fit::fit(curve.form, &x, &yt))
            else {
                cells.push(format!("{label}: fit failed"));
                continue;
            };
            let (lo, hi) = x
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let entry = match tally.iter().position(|(n, _)| *n == label) {
                Some(k) => k,
                None => {
                    tally.push((label.clone(), Tally::default()));
                    tally.len() - 1
                }
            };
            let t = &mut tally[entry].1;
            let mut inside = [0usize; 3];
            let (mut half_width, mut error2) = (0.0, 0.0);
            for k in 0..9 {
                let l = lo + (hi - lo) * (0.5 + k as f64) / 9.0;
                let truth = ft.eval(l);
                let within = |(a, b): (f64, f64)| (a..=b).contains(&truth) as usize;
                let (a, b) = band_at(&r.band_total, l);
                let hit = [
                    within(fi.band(l)),
                    within(fi.band_correlated(l)),
                    within((a, b)),
                ];
                for j in 0..3 {
                    inside[j] += hit[j];
                    t.inside[j] += hit[j];
                }
                t.points += 1;
                t.half_width += 0.5 * (b - a);
                t.error2 += (fi.eval(l) - truth).powi(2);
                half_width += 0.5 * (b - a) / 9.0;
                error2 += (fi.eval(l) - truth).powi(2) / 9.0;
            }
            let error = if r.quantity == "c_D" {
                let at = if curve.against.starts_with("speed") {
                    50.0
                } else {
                    0.0
                };
                format!("{:+.2} %", 100.0 * (fi.eval(at) / ft.eval(at) - 1.0))
            } else {
                let worst = identify::budget::checkpoints(&curve)
                    .iter()
                    .map(|&l| (fi.eval(l) - ft.eval(l)).abs())
                    .fold(0.0, f64::max);
                format!("{worst:.4}")
            };
            cells.push(format!(
                "{label}: {error} ({}/{}/{}; total half-width {half_width:.4}, rms error {:.4})",
                inside[0],
                inside[1],
                inside[2],
                error2.sqrt()
            ));
        }
        println!(
            "{} | {truth} | {} | {} | {:.2?}",
            dir.display(),
            averaging.laps_used.len(),
            cells.join(" | "),
            took
        );
    }
    let mut all = Tally::default();
    for (name, t) in &tally {
        let n = t.points.max(1) as f64;
        println!(
            "  {name}: inside {} / {} / {} of {} (independent / correlated / total); total half-width {:.2} times the rms error",
            t.inside[0],
            t.inside[1],
            t.inside[2],
            t.points,
            (t.half_width / n) / (t.error2 / n).sqrt()
        );
        all.points += t.points;
        for j in 0..3 {
            all.inside[j] += t.inside[j];
        }
    }
    println!(
        "all curves: truth inside {} / {} / {} of {} checkpoints (independent / correlated / total band)",
        all.inside[0], all.inside[1], all.inside[2], all.points
    );
}
