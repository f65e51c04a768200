//! The error budget of the identified curves (issue 11): what the data
//! cannot resolve, carried into a total 95 % band per curve.
//!
//! The identification knows the bike's parameters and its sensors' zeros
//! only to their tolerances (`model-spec/racebike-tolerances.toml`, or a
//! team's own file). Those errors are systematic: the same on every
//! sample, so no regression band built from the residuals can cover them.
//! Each source is moved by one standard deviation and the identification
//! run again (first order, sources independent); its change of a curve at
//! lean (or speed) `x`, `s_i(x)`, enters the total half-width
//!
//! ```text
//! h_total(x) = sqrt(h_reg(x)^2 + sum_i (1.96 s_i(x))^2)
//! ```
//!
//! with `h_reg` the regression half-width for correlated residuals
//! ([`crate::fit::Fit::band_correlated`]).
//!
//! Two routes, by what a source changes:
//! - **segment**: a parameter that only changes the loads (masses, inertias,
//!   tyre and spring characteristics, air): the nominal preparation is kept
//!   and only the final AIM segment's samples are solved again, in
//!   parallel, each from its nominal solution. The tyres' deflection in the
//!   closure stays that of the nominal loads (a 1.5 kg mass change moves it
//!   by ~0.07 mm).
//! - **whole**: a parameter of the kinematic closure (tyre crown radii, a
//!   radial stiffness, any geometry), a logger constant, or a sensor zero:
//!   the lap is prepared again with the perturbed bike or with the
//!   channel's zero moved ([`Preparation::moved`]: the second pass, on the
//!   nominal first pass's tyre loads and steering zero; for aSteer and
//!   IMU_AccZ, whose zeros the identification estimates, the estimate is
//!   moved by the spread left after it; for a zero the trajectory
//!   reconstruction estimated, by its estimate's standard deviation), and
//!   its final AIM segment solved from the nominal solutions.

use rayon::prelude::*;
use serde::Serialize;

use model_spec::tolerances::Tolerances;
use model_spec::units::parse_unit;
use runtime::team::TeamBike;
use telemetry::Telemetry;

use crate::fit;
use crate::pipeline::{
    AimSample, Curve, FitReport, Identification, Preparation, WarmStart, ZeroShift,
};
use crate::prep::logger_and_driveline;
use crate::reconstruct::Reconstruction;

/// Two-sided 95 % factor of a normal error.
const Z_975: f64 = 1.96;

/// One source of the budget.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Source {
    /// Parameter or channel name.
    pub name: String,
    /// "parameter", "sensor zero" or "sensor zero after its estimate".
    pub kind: String,
    /// One standard deviation, SI.
    pub sd: f64,
    /// Its SI unit.
    pub unit: String,
    /// As the tolerance file writes it.
    pub written: String,
    /// Where the figure comes from.
    pub source: String,
    /// "segment" or "whole" (see the module documentation).
    pub route: String,
}

/// One source's part of a checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Contribution {
    /// The source's name ("regression" for the residuals' own band).
    pub source: String,
    /// Change of the curve for +1 standard deviation of the source
    /// (`None` for the regression).
    pub change: Option<f64>,
    /// Its 95 % half-width, 1.96 |change| (the regression's: its own).
    pub half_width: f64,
    /// Its share of the total variance, 0-1.
    pub share: f64,
}

/// The budget of one curve at one lean (or speed).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Checkpoint {
    /// Lean, rad (or speed, m/s).
    pub x: f64,
    /// Outside the range of the samples the curve was fitted to.
    pub extrapolated: bool,
    /// The curve's value.
    pub value: f64,
    /// Regression half-width for correlated residuals.
    pub regression: f64,
    /// Total 95 % half-width.
    pub total: f64,
    /// Every source, largest share first; the regression among them.
    pub contributions: Vec<Contribution>,
    /// The sources' standard deviation of the curve to first order,
    /// `sqrt(sum_i s_i^2)`.
    pub first_order_sd: f64,
    /// The same from a Monte Carlo of every source drawn at once
    /// ([`monte_carlo`]; `None`: not run).
    pub monte_carlo_sd: Option<f64>,
}

/// What went into the budget and what could not.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BudgetSummary {
    /// The tolerance file.
    pub file: String,
    /// The sources, in the file's order.
    pub sources: Vec<Source>,
    /// Sources or curves left out, with why.
    pub left_out: Vec<String>,
    /// The Monte Carlo of the same sources, when one was run.
    pub monte_carlo: Option<MonteCarloSummary>,
}

/// Where the budget is evaluated: lean angles (rad) for the curves against
/// lean, speeds (m/s) for Eq. 6.1.
pub fn checkpoints(curve: &Curve) -> [f64; 3] {
    if curve.against.starts_with("speed") {
        [30.0, 50.0, 70.0]
    } else {
        [0.0, 0.4, 0.8]
    }
}

/// One perturbation: its source and the samples it gives.
struct Moved {
    source: Source,
    samples: Result<Vec<AimSample>, String>,
}

/// The lap with `channel`'s zero moved by `by` (logger unit).
fn with_zero(tel: &Telemetry, channel: &str, by: f64) -> Option<Telemetry> {
    let k = tel.names.iter().position(|n| n == channel)?;
    let mut out = tel.clone();
    for v in out.columns[k].iter_mut() {
        *v += by;
    }
    Some(out)
}

/// Whether `moved` prepares a lap differently from `nominal`: its closure
/// geometry (the tyre contacts at a few poses), its tyres' radial
/// stiffness, its logger constants or its drive line.
fn changes_preparation(nominal: &TeamBike, moved: &TeamBike) -> bool {
    let poses = [
        (0.0, [0.1, 0.0, 0.02]),
        (0.8, [0.15, 0.1, 0.05]),
        (-0.5, [0.05, -0.2, 0.0]),
    ];
    let contacts = |b: &TeamBike| -> Vec<(f64, f64)> {
        poses
            .iter()
            .map(|(lean, joints)| {
                crate::prep::closure(&b.bike.model, *lean, *joints, (0.0, 0.0), (0.0, 0.44))
                    .unwrap_or((f64::NAN, f64::NAN))
            })
            .collect()
    };
    let setup = |b: &TeamBike| logger_and_driveline(b).ok();
    contacts(nominal)
        .iter()
        .zip(contacts(moved))
        .any(|(a, b)| a.0.to_bits() != b.0.to_bits() || a.1.to_bits() != b.1.to_bits())
        || nominal.bike.tyre_h.c_z != moved.bike.tyre_h.c_z
        || nominal.bike.tyre_v.c_z != moved.bike.tyre_v.c_z
        || setup(nominal) != setup(moved)
}

/// The error budget of `nominal` (the identification of `lap` with
/// `team`'s bike, with its preparation `prep` and per-sample `solutions`):
/// every curve's total band and checkpoints written into its report, and
/// what went in.
pub fn budget(
    lap: &Telemetry,
    team: &TeamBike,
    tolerances: &Tolerances,
    nominal: &mut Identification,
    prep: &Preparation,
    solutions: &[Option<WarmStart>],
    reconstruction: Option<&Reconstruction>,
) -> BudgetSummary {
    let mut left_out = Vec::new();
    // The whole route prepares the lap again; its final AIM segment is
    // solved from the nominal solutions, as the segment route's.
    let whole = |tel: &Telemetry, t: &TeamBike, shift: &ZeroShift| {
        let (setup, driveline) = logger_and_driveline(t)?;
        prep.moved(tel, &t.bike, &setup, &driveline, shift)
            .map(|p| p.solve_segment(&t.bike, solutions))
            .map_err(|e| e.to_string())
    };
    // Parameters.
    let mut jobs: Vec<Box<dyn Fn() -> Moved + Sync + '_>> = Vec::new();
    for t in &tolerances.entries {
        let Some(used) = team.used.iter().find(|u| u.name == t.name) else {
            left_out.push(format!("{}: no such parameter", t.name));
            continue;
        };
        let sd = t.sd(used.value);
        let moved = match team.with_value(&t.name, used.value + sd) {
            Ok(m) => m,
            Err(e) => {
                left_out.push(format!("{}: +1 sd makes no bike: {e}", t.name));
                continue;
            }
        };
        let segment_only = !changes_preparation(team, &moved);
        let source = Source {
            name: t.name.clone(),
            kind: "parameter".into(),
            sd,
            unit: used.unit.clone(),
            written: t.written.clone(),
            source: t.source.clone(),
            route: if segment_only { "segment" } else { "whole" }.into(),
        };
        jobs.push(Box::new(move || Moved {
            samples: if segment_only {
                Ok(prep.solve_segment(&moved.bike, solutions))
            } else {
                whole(lap, &moved, &ZeroShift::default())
            },
            source: source.clone(),
        }));
    }
    // Sensor zeros.
    for z in &tolerances.zeros {
        let Some(channel) = telemetry::channels::find(&z.channel) else {
            left_out.push(format!(
                "{}: not a channel the identification reads",
                z.channel
            ));
            continue;
        };
        let scale = parse_unit(channel.unit).map_or(1.0, |(s, _)| s);
        if !lap.names.iter().any(|n| n == &z.channel) {
            left_out.push(format!("{}: not in the telemetry", z.channel));
            continue;
        }
        // A zero the reconstruction estimated was taken off the lap: what
        // is left is its estimate's standard deviation, moved on the lap's
        // channel itself (the identification does not estimate it again).
        let reconstructed = reconstruction.and_then(|r| r.zero_sd(&z.channel));
        let estimated = reconstructed.is_none()
            && match z.channel.as_str() {
                "aSteer" => nominal.sensor_zeros.a_steer.not_estimated.is_none(),
                "IMU_AccZ" => nominal.sensor_zeros.imu_acc_z.not_estimated.is_none(),
                _ => false,
            };
        let (by, sd, kind) = match (reconstructed, estimated, z.estimated_sd) {
            (Some(logger_sd), _, _) => (
                logger_sd,
                logger_sd * scale,
                "sensor zero after the reconstruction's estimate",
            ),
            (None, true, Some(e)) => (e / scale, e, "sensor zero after its estimate"),
            _ => (z.sd / scale, z.sd, "sensor zero"),
        };
        let source = Source {
            name: z.channel.clone(),
            kind: kind.into(),
            sd,
            unit: z.dim.to_string(),
            written: match reconstructed {
                Some(_) => format!(
                    "{by:.2e} {} (estimated; data sheet {})",
                    channel.unit, z.written
                ),
                None => z.written.clone(),
            },
            source: z.source.clone(),
            route: "whole".into(),
        };
        let channel_name = z.channel.clone();
        jobs.push(Box::new(move || {
            let samples = if estimated {
                let shift = match channel_name.as_str() {
                    "aSteer" => ZeroShift {
                        a_steer: by,
                        ..Default::default()
                    },
                    _ => ZeroShift {
                        imu_acc_z: by,
                        ..Default::default()
                    },
                };
                whole(lap, team, &shift)
            } else {
                let tel = with_zero(lap, &channel_name, by).expect("checked above");
                whole(&tel, team, &ZeroShift::default())
            };
            Moved {
                source: source.clone(),
                samples,
            }
        }));
    }
    let moved: Vec<Moved> = jobs.par_iter().map(|j| j()).collect();
    for m in &moved {
        if let Err(e) = &m.samples {
            left_out.push(format!("{}: the identification failed: {e}", m.source.name));
        }
    }
    let samples = &nominal.samples;
    let reports = &mut nominal.fits;
    let per_curve: Vec<(Option<(Vec<[f64; 4]>, Vec<Checkpoint>)>, Vec<String>)> = reports
        .par_iter()
        .map(|r| curve_budget(r, samples, &moved))
        .collect();
    for (r, (b, skipped)) in reports.iter_mut().zip(per_curve) {
        left_out.extend(skipped);
        if let Some((band, points)) = b {
            r.band_total = band;
            r.error_budget = points;
        }
    }
    BudgetSummary {
        file: tolerances.path().to_string(),
        sources: moved.into_iter().map(|m| m.source).collect(),
        left_out,
        monte_carlo: None,
    }
}

/// The total band and the checkpoints of one reported curve; what was
/// left out of it.
fn curve_budget(
    report: &FitReport,
    samples: &[AimSample],
    moved: &[Moved],
) -> (Option<(Vec<[f64; 4]>, Vec<Checkpoint>)>, Vec<String>) {
    let mut left_out = Vec::new();
    let label = format!("{} (Eq. {})", report.quantity, report.equation);
    if report.failed.is_some() || report.band.is_empty() {
        return (None, left_out);
    }
    let Some(curve) = Curve::of(report) else {
        return (None, left_out);
    };
    let Some(nominal) = report.fit.as_ref() else {
        return (None, left_out);
    };
    let (x, y) = curve.data(samples);
    // The nominal curve as the sources' are fitted (from its own
    // solution), so that their differences are the sources' alone.
    let Ok(base) = fit::refit(curve.form, &x, &y, &nominal.coefficients) else {
        left_out.push(format!("{label}: its fit could not be repeated"));
        return (None, left_out);
    };
    let at = |c: &[f64], v: f64| curve.form.eval(c, v);
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    // Each source's fitted curve.
    let fitted: Vec<(&Source, Vec<f64>)> = moved
        .iter()
        .filter_map(|m| {
            let s = m.samples.as_ref().ok()?;
            let (x, y) = curve.data(s);
            match fit::refit(curve.form, &x, &y, &base) {
                Ok(f) => Some((&m.source, f)),
                Err(e) => {
                    left_out.push(format!(
                        "{label}: the fit with {} moved failed: {e}",
                        m.source.name
                    ));
                    None
                }
            }
        })
        .collect();
    let regression = |v: f64| {
        let (a, b) = nominal.band_correlated(v);
        0.5 * (b - a)
    };
    let total = |v: f64| {
        let r = regression(v);
        let s: f64 = fitted
            .iter()
            .map(|(_, f)| (Z_975 * (at(f, v) - at(&base, v))).powi(2))
            .sum();
        (r * r + s).sqrt()
    };
    let band = report
        .band
        .iter()
        .map(|p| {
            let (v, c) = (p[0], nominal.eval(p[0]));
            let h = total(v);
            [v, c - h, c, c + h]
        })
        .collect();
    let points = checkpoints(&curve)
        .iter()
        .map(|&v| {
            let h = total(v);
            let share = |w: f64| if h > 0.0 { (w / h).powi(2) } else { 0.0 };
            let reg = regression(v);
            let mut contributions: Vec<Contribution> = fitted
                .iter()
                .map(|(s, f)| {
                    let change = at(f, v) - at(&base, v);
                    Contribution {
                        source: s.name.clone(),
                        change: Some(change),
                        half_width: Z_975 * change.abs(),
                        share: share(Z_975 * change),
                    }
                })
                .collect();
            contributions.push(Contribution {
                source: "regression".into(),
                change: None,
                half_width: reg,
                share: share(reg),
            });
            contributions.sort_by(|a, b| b.share.total_cmp(&a.share));
            let first_order_sd = contributions
                .iter()
                .filter_map(|k| k.change)
                .map(|c| c * c)
                .sum::<f64>()
                .sqrt();
            Checkpoint {
                x: v,
                extrapolated: v < lo || v > hi,
                value: nominal.eval(v),
                regression: reg,
                total: h,
                contributions,
                first_order_sd,
                monte_carlo_sd: None,
            }
        })
        .collect();
    (Some((band, points)), left_out)
}

/// What the Monte Carlo did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MonteCarloSummary {
    /// Draws asked for.
    pub draws: usize,
    /// Draws whose identification or fits failed (left out).
    pub failed: usize,
    /// Seed of the draws.
    pub seed: u64,
}

/// Standard normal numbers are truncated here, as the simulator's drawn
/// bikes are (`sim::truth`), so that a drawn bike stays a plausible one.
const TRUNCATION: f64 = 2.5;

/// A Monte Carlo of the budget's sources (`nominal.budget`, from
/// [`budget`]): `draws` times every parameter and sensor zero drawn at once
/// from its normal spread (truncated at 2.5 standard deviations), the lap
/// prepared again and its final AIM segment solved from the nominal
/// `solutions`, every reported curve fitted again; each checkpoint's
/// `monte_carlo_sd` is the spread of the curve over the draws. Against the
/// first-order sd it says how far the budget's linearisation holds
/// (interactions, nonlinear fits).
pub fn monte_carlo(
    lap: &Telemetry,
    team: &TeamBike,
    nominal: &mut Identification,
    prep: &Preparation,
    solutions: &[Option<WarmStart>],
    draws: usize,
    seed: u64,
) -> Option<MonteCarloSummary> {
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    let sources = nominal.budget.as_ref()?.sources.clone();
    let fits = &nominal.fits;
    // What each draw gives: per report, per checkpoint, the curve's value.
    let one = |d: usize| -> Option<Vec<Vec<f64>>> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed.wrapping_add(d as u64));
        let mut normal = || loop {
            let z: f64 = StandardNormal.sample(&mut rng);
            if z.abs() <= TRUNCATION {
                break z;
            }
        };
        let mut bike: Option<TeamBike> = None;
        let mut tel = lap.clone();
        let mut shift = ZeroShift::default();
        for s in &sources {
            let z = normal();
            if s.kind == "parameter" {
                let base = bike.as_ref().unwrap_or(team);
                let value = base.used.iter().find(|u| u.name == s.name)?.value;
                bike = Some(base.with_value(&s.name, value + z * s.sd).ok()?);
                continue;
            }
            let channel = telemetry::channels::find(&s.name)?;
            let scale = parse_unit(channel.unit).map_or(1.0, |(f, _)| f);
            let by = z * s.sd / scale;
            match (s.kind.as_str(), s.name.as_str()) {
                ("sensor zero after its estimate", "aSteer") => shift.a_steer = by,
                ("sensor zero after its estimate", _) => shift.imu_acc_z = by,
                _ => tel = with_zero(&tel, &s.name, by)?,
            }
        }
        let moved = bike.as_ref().unwrap_or(team);
        let (setup, driveline) = logger_and_driveline(moved).ok()?;
        let drawn = prep
            .moved(&tel, &moved.bike, &setup, &driveline, &shift)
            .ok()?
            .solve_segment(&moved.bike, solutions);
        fits.iter()
            .map(|r| {
                if r.error_budget.is_empty() {
                    return Some(Vec::new());
                }
                let curve = Curve::of(r)?;
                let (x, y) = curve.data(&drawn);
                let start = &r.fit.as_ref()?.coefficients;
                let f = fit::refit(curve.form, &x, &y, start).ok()?;
                Some(
                    r.error_budget
                        .iter()
                        .map(|c| curve.form.eval(&f, c.x))
                        .collect(),
                )
            })
            .collect::<Option<Vec<Vec<f64>>>>()
    };
    let results: Vec<Option<Vec<Vec<f64>>>> = (0..draws).into_par_iter().map(one).collect();
    let ok: Vec<&Vec<Vec<f64>>> = results.iter().flatten().collect();
    for (r, report) in nominal.fits.iter_mut().enumerate() {
        for (j, c) in report.error_budget.iter_mut().enumerate() {
            let values: Vec<f64> = ok
                .iter()
                .filter_map(|d| d.get(r)?.get(j).copied())
                .collect();
            if values.len() < 2 {
                continue;
            }
            let n = values.len() as f64;
            let mean = values.iter().sum::<f64>() / n;
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
            c.monte_carlo_sd = Some(var.sqrt());
        }
    }
    Some(MonteCarloSummary {
        draws,
        failed: draws - ok.len(),
        seed,
    })
}
