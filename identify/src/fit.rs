//! Regression fits of the AIM coefficient curves (thesis Sec. 6.2-6.5,
//! Appendix B) with the statistics MATLAB's `fit` reports: coefficients,
//! 95 % confidence bounds from the t distribution and the covariance
//! `s^2 (J^T J)^-1` at the solution, and R^2.
//!
//! Forms: `a e^{bx} + c e^{-bx}` (Eqs. B.1-B.3), `d + k e^{bx}` (Eq. 6.1),
//! polynomials (Eqs. B.4-B.6). Nonlinear forms start from a grid over the
//! exponent with the linear coefficients solved exactly (variable
//! projection), then Levenberg-Marquardt refines all coefficients.

use nalgebra::{DMatrix, DVector};
use statrs::distribution::{ContinuousCDF, StudentsT};
use thiserror::Error;

/// Most coefficients of a form (cubic polynomials have four; higher
/// polynomials are not used by the thesis).
const MAX_P: usize = 8;

/// A regression form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// `a e^{bx} + c e^{-bx}`, coefficients (a, b, c).
    ExpPair,
    /// `d + k e^{bx}`, coefficients (d, k, b).
    ExpSaturation,
    /// `p1 x^n + ... + p_{n+1}`, coefficients highest power first (MATLAB `polyn`).
    Poly(usize),
}

impl Form {
    /// Number of coefficients.
    pub fn n_coefficients(&self) -> usize {
        match *self {
            Form::ExpPair | Form::ExpSaturation => 3,
            Form::Poly(n) => n + 1,
        }
    }

    /// The form evaluated at x.
    pub fn eval(&self, c: &[f64], x: f64) -> f64 {
        match *self {
            Form::ExpPair => c[0] * (c[1] * x).exp() + c[2] * (-c[1] * x).exp(),
            Form::ExpSaturation => c[0] + c[1] * (c[2] * x).exp(),
            Form::Poly(_) => c.iter().fold(0.0, |acc, p| acc * x + p),
        }
    }

    /// Gradient of the form with respect to its coefficients at x, written
    /// into the first `n_coefficients()` entries of `g`.
    fn gradient(&self, c: &[f64], x: f64, g: &mut [f64; MAX_P]) {
        match *self {
            Form::ExpPair => {
                let (e, f) = ((c[1] * x).exp(), (-c[1] * x).exp());
                g[..3].copy_from_slice(&[e, x * (c[0] * e - c[2] * f), f]);
            }
            Form::ExpSaturation => {
                let e = (c[2] * x).exp();
                g[..3].copy_from_slice(&[1.0, e, c[1] * x * e]);
            }
            Form::Poly(n) => {
                for k in 0..=n {
                    g[k] = x.powi((n - k) as i32);
                }
            }
        }
    }

    /// The form's value and its gradient at x (into `g`), sharing the
    /// exponentials: the fits' normal equations take both at every sample
    /// of every iteration, and `e^{-bx}` is `1 / e^{bx}`.
    fn value_and_gradient(&self, c: &[f64], x: f64, g: &mut [f64; MAX_P]) -> f64 {
        match *self {
            Form::ExpPair => {
                let e = (c[1] * x).exp();
                let f = 1.0 / e;
                g[..3].copy_from_slice(&[e, x * (c[0] * e - c[2] * f), f]);
                c[0] * e + c[2] * f
            }
            Form::ExpSaturation => {
                let e = (c[2] * x).exp();
                g[..3].copy_from_slice(&[1.0, e, c[1] * x * e]);
                c[0] + c[1] * e
            }
            Form::Poly(_) => {
                self.gradient(c, x, g);
                self.eval(c, x)
            }
        }
    }

    /// Formula text, for reports.
    pub fn formula(&self) -> String {
        match *self {
            Form::ExpPair => "a*exp(b*x) + c*exp(-b*x)".into(),
            Form::ExpSaturation => "d + k*exp(b*x)".into(),
            Form::Poly(n) => (0..=n)
                .map(|k| match n - k {
                    0 => format!("p{}", k + 1),
                    1 => format!("p{}*x", k + 1),
                    e => format!("p{}*x^{e}", k + 1),
                })
                .collect::<Vec<_>>()
                .join(" + "),
        }
    }
}

/// A fitted curve with its statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// The form.
    pub form: Form,
    /// Coefficients.
    pub coefficients: Vec<f64>,
    /// 95 % confidence bounds (lower, upper) of each coefficient.
    pub bounds: Vec<(f64, f64)>,
    /// Coefficient of determination.
    pub r2: f64,
    /// Root-mean-square error of the residuals (s, with n - p degrees of freedom).
    pub rmse: f64,
    /// Number of samples.
    pub n: usize,
    /// Covariance of the coefficients, `s^2 (J^T J)^-1`.
    pub covariance: DMatrix<f64>,
    /// The t quantile of the 95 % bounds (0.975, n - p degrees of freedom).
    pub t_975: f64,
    /// Covariance of the coefficients for residuals correlated from
    /// sample to sample ([`correlated_covariance`]); `covariance` assumes
    /// them independent.
    pub covariance_correlated: DMatrix<f64>,
    /// The lags of residual correlation it takes in (samples).
    pub correlation_lags: usize,
}

impl Fit {
    /// The fitted curve at `x`.
    pub fn eval(&self, x: f64) -> f64 {
        self.form.eval(&self.coefficients, x)
    }

    /// 95 % confidence band of the fitted curve at `x`, (lower, upper):
    /// `f(x) -/+ t sqrt(g^T C g)` with `g` the gradient of the form by its
    /// coefficients and `C` their covariance, what MATLAB's
    /// `predint(fit, x, 0.95, 'functional', 'off')` gives. It says where
    /// the curve lies if the residuals are independent; it does not cover
    /// errors common to all samples (sensor offsets, model assumptions).
    pub fn band(&self, x: f64) -> (f64, f64) {
        self.band_of(&self.covariance, x)
    }

    /// The 95 % band of [`Fit::band`] with the covariance for correlated
    /// residuals: wider by about the square root of the residuals'
    /// correlation length in samples.
    pub fn band_correlated(&self, x: f64) -> (f64, f64) {
        self.band_of(&self.covariance_correlated, x)
    }

    fn band_of(&self, cov: &DMatrix<f64>, x: f64) -> (f64, f64) {
        let p = self.coefficients.len();
        let mut g = [0.0; MAX_P];
        self.form.gradient(&self.coefficients, x, &mut g);
        let mut var = 0.0;
        for i in 0..p {
            for j in 0..p {
                var += g[i] * cov[(i, j)] * g[j];
            }
        }
        let (f, h) = (self.eval(x), self.t_975 * var.max(0.0).sqrt());
        (f - h, f + h)
    }
}

/// Why a fit failed.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum FitError {
    /// Fewer samples than coefficients + 1.
    #[error("{form} needs at least {need} samples, got {got}")]
    TooFewSamples {
        /// Formula.
        form: String,
        /// Needed.
        need: usize,
        /// Given.
        got: usize,
    },
    /// x and y differ in length, or contain non-finite values.
    #[error("fit data: {0}")]
    BadData(String),
    /// The normal equations are singular (e.g. all x equal).
    #[error("{0}: the data do not determine every coefficient (singular Jacobian)")]
    Singular(String),
}

fn linear_solve(j: &DMatrix<f64>, r: &DVector<f64>) -> Option<DVector<f64>> {
    // Least squares through SVD: robust for ill-conditioned exponentials.
    j.clone().svd(true, true).solve(r, 1e-12).ok()
}

fn sse(form: Form, c: &[f64], x: &[f64], y: &[f64]) -> f64 {
    x.iter()
        .zip(y)
        .map(|(xi, yi)| (yi - form.eval(c, *xi)).powi(2))
        .sum()
}

/// Normal equations at c: J^T J (p x p), J^T r and the sum of squared
/// residuals, accumulated sample by sample (no n x p Jacobian is formed:
/// a race's AIM segment has ~10^5 samples).
fn normal(form: Form, c: &[f64], x: &[f64], y: &[f64]) -> (DMatrix<f64>, DVector<f64>, f64) {
    let p = form.n_coefficients();
    let (mut jtj, mut jtr, mut e) = (DMatrix::zeros(p, p), DVector::zeros(p), 0.0);
    let mut g = [0.0; MAX_P];
    for (xi, yi) in x.iter().zip(y) {
        let r = yi - form.value_and_gradient(c, *xi, &mut g);
        e += r * r;
        for a in 0..p {
            jtr[a] += g[a] * r;
            for b in 0..=a {
                jtj[(a, b)] += g[a] * g[b];
            }
        }
    }
    for a in 0..p {
        for b in 0..a {
            jtj[(b, a)] = jtj[(a, b)];
        }
    }
    (jtj, jtr, e)
}

/// Starting coefficients for the nonlinear forms: best exponent on a grid,
/// linear coefficients solved exactly for each.
fn start(form: Form, x: &[f64], y: &[f64]) -> Vec<f64> {
    // The start only has to land in the right basin: a few thousand evenly
    // strided samples do, at a fraction of the cost.
    let stride = (x.len() / 4000).max(1);
    let x: Vec<f64> = x.iter().step_by(stride).copied().collect();
    let y: Vec<f64> = y.iter().step_by(stride).copied().collect();
    let (x, y) = (&x[..], &y[..]);
    let span = x.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-9);
    let yv = DVector::from_column_slice(y);
    let mut best = (f64::INFINITY, vec![0.0; 3]);
    for k in -60..=60 {
        let b = k as f64 * 0.25 / span;
        let cols: [Box<dyn Fn(f64) -> f64>; 2] = match form {
            Form::ExpPair => [
                Box::new(move |x| (b * x).exp()),
                Box::new(move |x| (-b * x).exp()),
            ],
            _ => [Box::new(|_| 1.0), Box::new(move |x| (b * x).exp())],
        };
        let a = DMatrix::from_fn(x.len(), 2, |i, j| cols[j](x[i]));
        let Some(sol) = linear_solve(&a, &yv) else {
            continue;
        };
        let c = match form {
            Form::ExpPair => vec![sol[0], b, sol[1]],
            _ => vec![sol[0], sol[1], b],
        };
        let e = sse(form, &c, x, y);
        if e < best.0 {
            best = (e, c);
        }
    }
    best.1
}

/// The dot product of two equally long slices, in four interleaved sums
/// (the processor overlaps them; a race's fits take thousands of these).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for j in 0..4 {
            acc[j] += x[j] * y[j];
        }
    }
    acc[0] + acc[1] + acc[2] + acc[3] + tail
}

/// Levenberg-Marquardt on the normal equations from `c`.
fn levenberg_marquardt(form: Form, mut c: Vec<f64>, x: &[f64], y: &[f64]) -> Vec<f64> {
    let mut lambda = 1e-3;
    let (mut jtj, mut g, mut e) = normal(form, &c, x, y);
    for _ in 0..200 {
        let damped = &jtj + DMatrix::from_diagonal(&jtj.diagonal()) * lambda;
        let Some(step) = damped.lu().solve(&g) else {
            break;
        };
        // A step below the coefficients' last digits: at the minimum,
        // rounding rejects every trial, and raising the damping to 1e12 on
        // them took 15-20 more passes over the data.
        if step
            .iter()
            .zip(&c)
            .all(|(d, a)| d.abs() <= 1e-10 * a.abs().max(1e-12))
        {
            break;
        }
        let trial: Vec<f64> = c.iter().zip(step.iter()).map(|(a, d)| a + d).collect();
        let (jtj_t, g_t, e_trial) = normal(form, &trial, x, y);
        if e_trial < e {
            let done = (e - e_trial) <= 1e-15 * e.max(1e-300);
            (c, jtj, g, e) = (trial, jtj_t, g_t, e_trial);
            lambda = (lambda * 0.3).max(1e-12);
            if done {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e12 {
                break;
            }
        }
    }
    c
}

/// `a e^{bx} + c e^{-bx}` is the same curve as `c e^{(-b)x} + a e^{bx}`:
/// the one with b >= 0 is reported, as Appendix B does.
fn normalise(form: Form, c: &mut Vec<f64>) {
    if form == Form::ExpPair && c[1] < 0.0 {
        *c = vec![c[2], -c[1], c[0]];
    }
}

/// The coefficients of `form` fitted to (x, y) from `start`, a solution
/// of nearby data (the nominal fit's), without the statistics: the error
/// budget's and the Monte Carlo's fits of the same samples moved by a
/// source. A polynomial is one exact Gauss-Newton step on the normal
/// equations (they are linear in it); a nonlinear form is refined by the
/// same Levenberg-Marquardt as [`fit`], which then starts in the right
/// basin without [`fit`]'s grid over the exponent. [`fit`]'s statistics
/// (the residuals' autocorrelation sums above all) were most of the
/// budget's time and a change of the curve does not need them.
pub fn refit(form: Form, x: &[f64], y: &[f64], start: &[f64]) -> Result<Vec<f64>, FitError> {
    if start.len() != form.n_coefficients() {
        return Err(FitError::BadData(format!(
            "{} start coefficients for {}",
            start.len(),
            form.formula()
        )));
    }
    check(form, x, y)?;
    let mut c = match form {
        Form::Poly(_) => {
            let (jtj, jtr, _) = normal(form, start, x, y);
            let step = jtj
                .cholesky()
                .ok_or_else(|| FitError::Singular(form.formula()))?
                .solve(&jtr);
            start.iter().zip(step.iter()).map(|(a, d)| a + d).collect()
        }
        _ => levenberg_marquardt(form, start.to_vec(), x, y),
    };
    normalise(form, &mut c);
    if c.iter().any(|v| !v.is_finite()) {
        return Err(FitError::Singular(form.formula()));
    }
    Ok(c)
}

/// Equally long, finite data with more samples than `form` has
/// coefficients.
fn check(form: Form, x: &[f64], y: &[f64]) -> Result<(), FitError> {
    let p = form.n_coefficients();
    if x.len() != y.len() {
        return Err(FitError::BadData(format!(
            "{} x values but {} y values",
            x.len(),
            y.len()
        )));
    }
    if let Some(i) = x
        .iter()
        .zip(y)
        .position(|(a, b)| !a.is_finite() || !b.is_finite())
    {
        return Err(FitError::BadData(format!("sample {i} is not finite")));
    }
    if x.len() < p + 1 {
        return Err(FitError::TooFewSamples {
            form: form.formula(),
            need: p + 1,
            got: x.len(),
        });
    }
    Ok(())
}

/// Fits `form` to (x, y).
pub fn fit(form: Form, x: &[f64], y: &[f64]) -> Result<Fit, FitError> {
    check(form, x, y)?;
    let (n, p) = (x.len(), form.n_coefficients());
    let mut c = match form {
        Form::Poly(_) => {
            let mut g = [0.0; MAX_P];
            let design = DMatrix::from_fn(n, p, |i, j| {
                form.gradient(&[], x[i], &mut g);
                g[j]
            });
            linear_solve(&design, &DVector::from_column_slice(y))
                .ok_or_else(|| FitError::Singular(form.formula()))?
                .iter()
                .copied()
                .collect()
        }
        _ => start(form, x, y),
    };
    if !matches!(form, Form::Poly(_)) {
        c = levenberg_marquardt(form, c, x, y);
    }
    normalise(form, &mut c);
    let (jtj, _, e) = normal(form, &c, x, y);
    let dof = (n - p) as f64;
    let s2 = e / dof;
    let jtj_inverse = jtj
        .try_inverse()
        .ok_or_else(|| FitError::Singular(form.formula()))?;
    let cov = &jtj_inverse * s2;
    let t = StudentsT::new(0.0, 1.0, dof)
        .expect("dof > 0")
        .inverse_cdf(0.975);
    // A form that degenerates on the data (e.g. a e^{bx} + c e^{-bx} with
    // b -> 0 and a ~ -c on a nearly linear curve) has no finite covariance:
    // say so instead of reporting NaN bounds.
    if (0..p).any(|i| !(cov[(i, i)].is_finite() && cov[(i, i)] >= 0.0)) {
        return Err(FitError::Singular(form.formula()));
    }
    // Nor has it one when the data fix only a combination of its
    // coefficients: with b ~ 3e-12, a e^{bx} + c e^{-bx} is the line
    // (a + c) + (a - c) b x for any a ~ -c ~ 1e9, whose variances come out
    // finite and tiny next to the coefficients (they passed the bound
    // check) but whose correlations are -1 to twelve digits, or 0/0 where
    // b's variance rounds to zero. (A polynomial is linear least squares:
    // its coefficients' correlation is the design's, never a degeneracy.)
    if !matches!(form, Form::Poly(_)) && !separately_determined(&cov) {
        return Err(FitError::Singular(form.formula()));
    }
    let bounds = (0..p)
        .map(|i| (c[i] - t * cov[(i, i)].sqrt(), c[i] + t * cov[(i, i)].sqrt()))
        .collect();
    let mean = y.iter().sum::<f64>() / n as f64;
    let sst: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    let (covariance_correlated, correlation_lags) =
        correlated_covariance(form, &c, x, y, &jtj_inverse);
    Ok(Fit {
        form,
        coefficients: c,
        bounds,
        r2: 1.0 - e / sst,
        rmse: s2.sqrt(),
        n,
        covariance: cov,
        t_975: t,
        covariance_correlated,
        correlation_lags,
    })
}

/// Whether every coefficient of covariance `cov` is determined apart from
/// the others: positive variances and no pair correlated beyond
/// [`MAX_CORRELATION`].
fn separately_determined(cov: &DMatrix<f64>) -> bool {
    let p = cov.nrows();
    (0..p).all(|i| cov[(i, i)] > 0.0)
        && (0..p).all(|i| {
            (0..i).all(|j| {
                let r = cov[(i, j)] / (cov[(i, i)] * cov[(j, j)]).sqrt();
                r.is_finite() && r.abs() <= MAX_CORRELATION
            })
        })
}

/// Largest correlation of two coefficient estimates of a determined
/// nonlinear fit. Measured on the fits of eight simulated races with drawn
/// bikes: the degenerate exponential forms come out at 1 - 2e-11 and
/// closer (and fail the bound check too), or with a variance of zero; the
/// determined ones at most 1 - 4e-9 (a e^{bx} + c e^{-bx} on a small,
/// nearly odd side force, a ~ -c with b ~ 0.1: 2 a sinh(b x), whose
/// product a b is fixed better than either), most below 0.999.
pub const MAX_CORRELATION: f64 = 1.0 - 1e-10;

/// The coefficients' covariance when the residuals are correlated from
/// sample to sample (samples in time order), as Morelli and Klein correct
/// the bounds of aircraft parameter estimates: `A S A` with `A = (J^T
/// J)^-1` and `S = sum_i sum_j J_i R(i - j) J_j^T`, `R` the residuals'
/// autocovariance; scaled by n / (n - p) as `s^2` is. The lags run to the
/// first where the residual autocorrelation is no longer positive (the
/// correlation length), at most n / 3, with Bartlett weights 1 - k / (L +
/// 1), which keep `S` positive semi-definite (Newey-West). With independent
/// residuals it is the sandwich form of `s^2 (J^T J)^-1`. Returns the
/// covariance and the lags L.
pub fn correlated_covariance(
    form: Form,
    c: &[f64],
    x: &[f64],
    y: &[f64],
    jtj_inverse: &DMatrix<f64>,
) -> (DMatrix<f64>, usize) {
    let (n, p) = (x.len(), form.n_coefficients());
    let r: Vec<f64> = x
        .iter()
        .zip(y)
        .map(|(xi, yi)| yi - form.eval(c, *xi))
        .collect();
    // u_a(i) = r_i J_ia, one column per coefficient:
    // S = M_0 + sum_{k >= 1} w_k (M_k + M_k^T), M_k = sum_i u(i) u(i+k)^T.
    let mut g = [0.0; MAX_P];
    let mut u = vec![vec![0.0; n]; p];
    for (i, (xi, ri)) in x.iter().zip(&r).enumerate() {
        form.gradient(c, *xi, &mut g);
        for a in 0..p {
            u[a][i] = ri * g[a];
        }
    }
    let max_lag = n / 3;
    let lags = (1..=max_lag)
        .find(|&k| dot(&r[..n - k], &r[k..]) <= 0.0)
        .map_or(max_lag, |k| k - 1);
    let mut s = DMatrix::<f64>::zeros(p, p);
    for k in 0..=lags {
        let w = if k == 0 {
            0.5
        } else {
            1.0 - k as f64 / (lags + 1) as f64
        };
        for a in 0..p {
            for b in a..p {
                let m = dot(&u[a][..n - k], &u[b][k..]) + dot(&u[b][..n - k], &u[a][k..]);
                s[(a, b)] += w * m;
                if b != a {
                    s[(b, a)] += w * m;
                }
            }
        }
    }
    let cov = jtj_inverse * s * jtj_inverse * (n as f64 / (n - p) as f64);
    (cov, lags)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A degenerate B.3 like the one a simulated race's lift gave without
    /// its steering channel (a line by cancellation, a ~ -c ~ 1.9e9,
    /// b ~ 3e-12): its variances are finite and its bounds inside ten
    /// times each coefficient, so only the correlations show that the data
    /// fix a + c and (a - c) b alone. A determined B.3 of the same
    /// samples' size passes.
    #[test]
    fn a_line_by_cancellation_is_not_separately_determined() {
        let n = 5412;
        let x: Vec<f64> = (0..n)
            .map(|i| -0.92 + 1.84 * i as f64 / (n - 1) as f64)
            .collect();
        let covariance = |c: &[f64], y: &[f64]| {
            let (jtj, _, e) = normal(Form::ExpPair, c, &x, y);
            jtj.try_inverse().map(|inv| inv * (e / (n - 3) as f64))
        };
        let wiggle = |i: usize| 0.02 * ((i as f64) * 0.7).sin();
        // The race's fit (a ~ 1.9e9) took b's variance to zero; a ~ 1e5
        // is the same line, 0.0946 - 0.011 x, with every variance finite.
        let degenerate = [-1e5 + 0.0473, 5.5e-8, 1e5 + 0.0473];
        let data = |c: &[f64]| -> Vec<f64> {
            x.iter()
                .enumerate()
                .map(|(i, xi)| Form::ExpPair.eval(c, *xi) + wiggle(i))
                .collect()
        };
        let cov =
            covariance(&degenerate, &data(&degenerate)).expect("the degenerate fit's covariance");
        // What the bound check saw: every half-width well inside ten times
        // its coefficient.
        for (i, c) in degenerate.iter().enumerate() {
            assert!(cov[(i, i)] < (10.0 * c / 1.96).powi(2), "{i}: {cov}");
        }
        assert!(!separately_determined(&cov), "{cov}");
        let shaped = [0.17, 2.0, 0.2];
        let cov = covariance(&shaped, &data(&shaped)).expect("a determined fit's covariance");
        assert!(separately_determined(&cov), "{cov}");
    }
}
