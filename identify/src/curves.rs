//! The curves the identification fits to the AIM samples (thesis Eq. 6.1
//! and Appendix B): which coefficient against lean or speed over which
//! samples ([`Curve`], [`CURVES`]), the stand-ins where Appendix B's
//! exponential pairs are not determined ([`STAND_INS`]), and each fit as
//! reported ([`FitReport`]: coefficients with their bounds for independent
//! and correlated residuals, the bands, and the error budget's total band).

use serde::Serialize;

use crate::analysis;
use crate::fit::{self, Form};
use crate::pipeline::AimSample;

/// One fitted curve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitReport {
    /// Quantity fitted (c_D, c_Y, c_L, c_roll, c_pitch, c_yaw).
    pub quantity: String,
    /// Against (lean angle in rad, or speed in m/s).
    pub against: String,
    /// Equation of the thesis.
    pub equation: String,
    /// Formula.
    pub form: String,
    /// Coefficient names and values.
    pub coefficients: Vec<(String, f64)>,
    /// 95 % bounds of each coefficient.
    pub bounds: Vec<(f64, f64)>,
    /// Coefficient of determination.
    pub r2: f64,
    /// Samples used.
    pub samples: usize,
    /// Segment definition.
    pub segment: String,
    /// Why the fit failed, when it did (the data do not determine the form).
    pub failed: Option<String>,
    /// The fitted curve with its 95 % confidence band over the range of
    /// the samples, 41 points `[x, lower, fit, upper]` (see
    /// [`fit::Fit::band`]); empty when the fit failed.
    pub band: Vec<[f64; 4]>,
    /// 95 % bounds of each coefficient with the residuals' correlation
    /// from sample to sample taken in ([`fit::correlated_covariance`]).
    pub bounds_correlated: Vec<(f64, f64)>,
    /// The fitted curve with that covariance's 95 % band, as `band`.
    pub band_correlated: Vec<[f64; 4]>,
    /// The residuals' correlation length it found, samples.
    pub correlation_lags: usize,
    /// When this fit stands in for the thesis's form, which one and why
    /// (B.3 on a lift curve it cannot represent): the reported curve is
    /// this one, the only entry of its coefficient.
    pub stand_in: Option<String>,
    /// The curve with its total 95 % band, as `band`: the correlated
    /// regression band and every source of the error budget
    /// ([`crate::budget`]); empty without a budget.
    pub band_total: Vec<[f64; 4]>,
    /// The error budget at three leans (0, 0.4, 0.8 rad) or speeds (30,
    /// 50, 70 m/s); empty without a budget.
    pub error_budget: Vec<crate::budget::Checkpoint>,
    /// The fit itself (its covariances), for the budget's refits.
    #[serde(skip)]
    pub fit: Option<fit::Fit>,
}

impl FitReport {
    /// "name = value (lower, upper)" per coefficient, for tables and logs.
    pub fn coefficient_texts(&self) -> Vec<String> {
        self.coefficients
            .iter()
            .zip(&self.bounds)
            .map(|((n, v), (lo, hi))| format!("{n} = {v:.5} ({lo:.5}, {hi:.5})"))
            .collect()
    }
}

/// One fitted curve as reported: coefficients with their 95 % bounds, R^2,
/// the confidence band over the samples' range; `failed` says why when the
/// fit failed or the data do not determine it.
pub(crate) fn fit_report(
    quantity: &str,
    against: &str,
    equation: &str,
    form: Form,
    x: &[f64],
    y: &[f64],
    segment: &str,
) -> FitReport {
    let mut report = FitReport {
        quantity: quantity.into(),
        against: against.into(),
        equation: equation.into(),
        form: form.formula(),
        coefficients: Vec::new(),
        bounds: Vec::new(),
        r2: f64::NAN,
        samples: x.len(),
        segment: segment.into(),
        failed: None,
        band: Vec::new(),
        bounds_correlated: Vec::new(),
        band_correlated: Vec::new(),
        correlation_lags: 0,
        stand_in: None,
        band_total: Vec::new(),
        error_budget: Vec::new(),
        fit: None,
    };
    let f = match fit::fit(form, x, y) {
        Ok(f) => f,
        Err(e) => {
            // Reported, not fatal: the other curves still stand.
            report.failed = Some(e.to_string());
            return report;
        }
    };
    let names: Vec<String> = match form {
        Form::ExpPair => vec!["a".into(), "b".into(), "c".into()],
        Form::ExpSaturation => vec!["d".into(), "k".into(), "b".into()],
        Form::Poly(n) => (1..=n + 1).map(|k| format!("p{k}")).collect(),
    };
    report.coefficients = names
        .into_iter()
        .zip(f.coefficients.iter().copied())
        .collect();
    report.bounds = f.bounds.clone();
    report.r2 = f.r2;
    report.samples = f.n;
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let band = |of: &dyn Fn(f64) -> (f64, f64)| -> Vec<[f64; 4]> {
        (0..=40)
            .map(|k| {
                let v = lo + (hi - lo) * k as f64 / 40.0;
                let (l, u) = of(v);
                [v, l, f.eval(v), u]
            })
            .collect()
    };
    report.band = band(&|v| f.band(v));
    report.band_correlated = band(&|v| f.band_correlated(v));
    report.correlation_lags = f.correlation_lags;
    report.bounds_correlated = (0..f.coefficients.len())
        .map(|i| {
            let h = f.t_975 * f.covariance_correlated[(i, i)].max(0.0).sqrt();
            (f.coefficients[i] - h, f.coefficients[i] + h)
        })
        .collect();
    // Determined: every 95 % bound within ten times its coefficient's
    // size (a degenerate B.3 on nearly constant lift converges with
    // bounds of +-1e4 on coefficients of ~3). An undetermined fit keeps
    // its numbers for inspection but is flagged as failed, so no reader
    // of coefficients.json takes it for a result.
    // Only the nonlinear forms can degenerate so: a polynomial is a linear
    // least-squares fit, determined as a curve whenever it converges,
    // however small one of its coefficients (a cubic roll moment's even
    // terms are ~0 on a symmetric bike, and were flagged as failed).
    let determined = matches!(form, Form::Poly(_))
        || f.coefficients
            .iter()
            .zip(&f.bounds)
            .all(|(c, (lo, hi))| 0.5 * (hi - lo) < 10.0 * c.abs().max(1e-9));
    if !determined {
        report.failed = Some(
            "not determined by the data: a 95 % bound is wider than ten times its coefficient"
                .into(),
        );
        report.band.clear();
        report.band_correlated.clear();
    }
    report.fit = Some(f);
    report
}

/// The samples a curve is fitted over.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Over {
    /// The final AIM segment, against lean (rad).
    Lean,
    /// The final AIM segment at small lean, against speed (m/s).
    Upright,
}

/// Largest |lean| of the samples Eq. 6.1 is fitted over, deg. The thesis
/// takes 20 deg; at that width the lean shape of drag (B.1 of a simulated
/// Sepang race rises 19 % from 0 to 20 deg) enters the speed fit as a
/// trend, because the leaned samples are the slow ones (a joint fit of
/// speed and lean trades the two off for the same reason). The shape is
/// even in lean to first order, so at 5 deg it adds (5/20)^2 of that,
/// ~1 %.
pub const EQ_6_1_LEAN_DEG: f64 = 5.0;

/// One curve the identification fits: a coefficient against lean or speed
/// over its samples, in a form of the thesis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curve {
    /// Coefficient (one of [`COEFFICIENTS`]).
    pub quantity: &'static str,
    /// What it is fitted against, as reported.
    pub against: &'static str,
    /// Equation of the thesis.
    pub equation: &'static str,
    /// The form.
    pub form: Form,
    over: Over,
}

impl Curve {
    const fn lean(quantity: &'static str, equation: &'static str, form: Form) -> Curve {
        Curve {
            quantity,
            against: "lean angle, rad",
            equation,
            form,
            over: Over::Lean,
        }
    }

    /// The samples' x and y this curve is fitted to.
    pub fn data(&self, samples: &[AimSample]) -> (Vec<f64>, Vec<f64>) {
        samples
            .iter()
            .filter(|s| {
                s.aim_segment && (self.over == Over::Lean || s.lean_deg.abs() < EQ_6_1_LEAN_DEG)
            })
            .map(|s| {
                let x = match self.over {
                    Over::Lean => s.lean_deg.to_radians(),
                    Over::Upright => s.v,
                };
                let y = s.coefficient(self.quantity).unwrap_or(f64::NAN);
                (x, y)
            })
            .unzip()
    }

    fn segment(&self) -> String {
        match self.over {
            Over::Lean => format!("final AIM segment: {}", analysis::AIM_SEGMENT),
            Over::Upright => {
                format!("final AIM segment with |lean| < {EQ_6_1_LEAN_DEG} deg")
            }
        }
    }

    /// Fits this curve to `samples`, as reported.
    fn report(&self, samples: &[AimSample]) -> FitReport {
        let (x, y) = self.data(samples);
        fit_report(
            self.quantity,
            self.against,
            self.equation,
            self.form,
            &x,
            &y,
            &self.segment(),
        )
    }

    /// The curve that was fitted for `report` (the stand-in's when it
    /// stands in).
    pub fn of(report: &FitReport) -> Option<Curve> {
        CURVES
            .iter()
            .chain(STAND_INS.iter().map(|(_, c)| c))
            .find(|c| c.equation == report.equation && c.quantity == report.quantity)
            .copied()
    }
}

/// The six coefficient fits against lean (Appendix B) and the drag fit
/// against speed (Eq. 6.1), in the order they are reported.
pub const CURVES: [Curve; 7] = [
    Curve::lean("c_D", "B.1", Form::ExpPair),
    Curve::lean("c_Y", "B.2", Form::ExpPair),
    Curve::lean("c_L", "B.3", Form::ExpPair),
    Curve::lean("c_roll", "B.4", Form::Poly(3)),
    Curve::lean("c_pitch", "B.5", Form::Poly(3)),
    Curve::lean("c_yaw", "B.6", Form::Poly(1)),
    Curve {
        quantity: "c_D",
        against: "speed, m/s",
        equation: "6.1",
        form: Form::ExpSaturation,
        over: Over::Upright,
    },
];

/// The stand-ins for Appendix B's exponential pairs where the data do not
/// determine them (the equation each replaces): a quadratic for lift (B.3
/// cannot represent a concave or nearly constant lift), a cubic for the
/// side force (B.2 degenerates on a side force that is nearly odd and
/// small in lean: on 14 of 24 simulated races).
pub const STAND_INS: [(&str, Curve); 2] = [
    (
        "B.2",
        Curve::lean("c_Y", "cubic (B.2 degenerate)", Form::Poly(3)),
    ),
    (
        "B.3",
        Curve::lean("c_L", "quadratic (B.3 degenerate)", Form::Poly(2)),
    ),
];

/// The fits of [`CURVES`] over the final AIM segment (`closure`: the
/// sideslip was closed with c_Y = 0, which is then not reported).
pub(crate) fn fits(samples: &[AimSample], closure: bool) -> Vec<FitReport> {
    use rayon::prelude::*;
    // The fits are independent (the nonlinear ones iterate): in parallel,
    // reported in this order.
    let mut out: Vec<FitReport> = CURVES.par_iter().map(|c| c.report(samples)).collect();
    // B.3 degenerates on a lift that hardly varies with lean or is concave,
    // B.2 on a small, nearly odd side force (a ~ -c, b -> 0; a singular
    // Jacobian or bounds far wider than the coefficients): then the
    // stand-in is the reported curve, in its place, saying what it stands
    // in for and why.
    for (replaces, curve) in &STAND_INS {
        if let Some(i) = out.iter().position(|r| r.equation == *replaces)
            && let Some(why) = out[i].failed.clone()
        {
            let mut stand_in = curve.report(samples);
            stand_in.stand_in = Some(format!("{replaces} ({}): {why}", out[i].form));
            out[i] = stand_in;
        }
    }
    // On the closure route the side force is not identified: the closure
    // makes it zero at every sample (per_sample). Its fit would be a curve of ~1e-5
    // with a band as narrow, which a reader would take for a measured
    // c_Y = 0; on simulated races the applied c_Y is ~0.016 off it.
    for r in out.iter_mut().filter(|r| closure && r.quantity == "c_Y") {
        r.failed = Some(C_Y_NOT_IDENTIFIED.into());
        r.band.clear();
        r.band_correlated.clear();
    }
    out
}

/// Why c_Y has no curve on the closure route.
pub const C_Y_NOT_IDENTIFIED: &str = "not identified: the closure route (no reconstructed heading) takes the side force as zero at every sample";
