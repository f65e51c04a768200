//! The recovery matrix: how far the identification lies from the
//! simulator's truth on races written by `bike-aim simulate` (any circuit,
//! seed, truth drawn or nominal). For each race directory the telemetry is
//! identified as `bike-aim identify` does, with the nominal bike only; the
//! same forms are fitted to the coefficients the simulator applied
//! (truth.csv, averaged over the same laps and segments) over the same
//! samples, and the two are compared: c_D at zero lean in per cent, the
//! other curves as their largest difference over -0.8..0.8 rad; and how
//! often the applied curve lies inside the identified one's 95 % band, with
//! independent and with correlated residuals (9 leans per curve over the
//! samples' range).
//!
//! Run: `cargo run --release -p identify --example recovery -- RACE_DIR ...`

use identify::analysis::average_laps;
use identify::fit::{self, Form};
use identify::prep::REQUIRED;
use identify::rate::at_analysis_rate;
use identify::representative::representative_lap;
use runtime::team::team_bike;
use telemetry::{ChannelMap, import};

/// The largest difference of two fitted curves at -0.8, -0.4, 0, 0.4, 0.8 rad.
fn worst(form: Form, a: &[f64], b: &[f64]) -> f64 {
    [-0.8, -0.4, 0.0, 0.4, 0.8]
        .iter()
        .map(|&l| (form.eval(a, l) - form.eval(b, l)).abs())
        .fold(0.0, f64::max)
}

fn main() {
    let team = team_bike(None).expect("the shipped bike");
    let bike = &team.bike;
    let (setup, driveline) =
        identify::prep::logger_and_driveline(&team).expect("logger constants and drive line");
    println!(
        "race | truth | laps | c_D(0) | c_L | c_Y | roll | pitch | yaw (largest difference over -0.8..0.8 rad)"
    );
    let mut all_coverage = [0usize; 3];
    let names = ["c_D", "c_L", "c_Y", "roll", "pitch", "yaw"];
    let mut by_curve = [[0usize; 3]; 6];
    // Per curve: sums of the correlated band's half-width and of the
    // squared actual error at the checkpoints.
    let mut widths = [[0.0f64; 2]; 6];
    for dir in std::env::args().skip(1) {
        let dir = std::path::Path::new(&dir);
        let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_default();
        let truth = if summary.contains("\"truth\": \"nominal\"") {
            "nominal"
        } else if summary.contains("\"truth\": \"drawn") {
            "drawn"
        } else {
            "nominal (before draws)"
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
        let Ok((lap, averaging)) = representative_lap(&tel) else {
            println!("{} | {truth} | no lap to average", dir.display());
            continue;
        };
        let id = identify::identify(&lap, bike, &setup, &driveline).expect("identification");
        let mut rdr = csv::Reader::from_path(dir.join("truth.csv")).expect("truth.csv");
        let h = rdr.headers().expect("header").clone();
        let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.expect("row")).collect();
        let applied = |name: &str| {
            let k = h.iter().position(|c| c == name).expect("truth column");
            let col: Vec<f64> = rows.iter().map(|r| r[k].parse().expect("number")).collect();
            average_laps(&col, &averaging.ranges)
        };
        // Samples of the representative lap at 100 Hz (the analysis rate).
        let seg: Vec<&identify::AimSample> = id.samples.iter().filter(|s| s.aim_segment).collect();
        let x: Vec<f64> = seg.iter().map(|s| s.lean_deg.to_radians()).collect();
        let at = |tr: &[f64]| -> Vec<f64> {
            seg.iter()
                .map(|s| tr[((s.t / 0.01).round() as usize).min(tr.len() - 1)])
                .collect()
        };
        let mut cells = Vec::new();
        // Coverage: is the applied curve inside the identified curve's 95 %
        // band (independent residuals; correlated residuals) at 9 leans
        // over the samples' range?
        let (lo, hi) = x
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let mut coverage = [0usize; 3];
        for (curve, (q, name, form, moment)) in [
            (0, "c_x", Form::ExpPair, false),
            (2, "c_z", Form::Poly(2), false),
            (1, "c_y", Form::Poly(3), false),
            (0, "c_mx", Form::Poly(3), true),
            (1, "c_my", Form::Poly(3), true),
            (2, "c_mz", Form::Poly(1), true),
        ]
        .into_iter()
        .enumerate()
        {
            let yi: Vec<f64> = seg
                .iter()
                .map(|s| if moment { s.c_moment[q] } else { s.c_force[q] })
                .collect();
            let yt = at(&applied(name));
            if let (Ok(fi), Ok(ft)) = (fit::fit(form, &x, &yi), fit::fit(form, &x, &yt)) {
                for k in 0..9 {
                    let l = lo + (hi - lo) * (0.5 + k as f64) / 9.0;
                    let truth = ft.eval(l);
                    let inside = |(a, b): (f64, f64)| (a..=b).contains(&truth);
                    let hit = [
                        1,
                        inside(fi.band(l)) as usize,
                        inside(fi.band_correlated(l)) as usize,
                    ];
                    for j in 0..3 {
                        coverage[j] += hit[j];
                        by_curve[curve][j] += hit[j];
                    }
                    let (a, b) = fi.band_correlated(l);
                    widths[curve][0] += 0.5 * (b - a);
                    widths[curve][1] += (fi.eval(l) - truth).powi(2);
                }
            }
            cells.push(match (fit::fit(form, &x, &yi), fit::fit(form, &x, &yt)) {
                (Ok(fi), Ok(ft)) if name == "c_x" => {
                    let (a, b) = (
                        form.eval(&fi.coefficients, 0.0),
                        form.eval(&ft.coefficients, 0.0),
                    );
                    format!("{:+.2} %", 100.0 * (a / b - 1.0))
                }
                (Ok(fi), Ok(ft)) => {
                    format!("{:.4}", worst(form, &fi.coefficients, &ft.coefficients))
                }
                _ => "fit failed".into(),
            });
        }
        for (all, c) in all_coverage.iter_mut().zip(coverage) {
            *all += c;
        }
        println!(
            "{} | {truth} | {} | {} | {}/{}/{}",
            dir.display(),
            averaging.laps_used.len(),
            cells.join(" | "),
            coverage[1],
            coverage[2],
            coverage[0]
        );
    }
    println!(
        "truth inside the 95 % band at {} of {} checkpoints with independent residuals, {} with correlated ones",
        all_coverage[1], all_coverage[0], all_coverage[2]
    );
    for ((name, c), w) in names.iter().zip(by_curve).zip(widths) {
        let n = c[0].max(1) as f64;
        println!(
            "  {name}: {} / {} / {} (independent / correlated / checkpoints); correlated half-width {:.2} times the rms error",
            c[1],
            c[2],
            c[0],
            (w[0] / n) / (w[1] / n).sqrt()
        );
    }
}
