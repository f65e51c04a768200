//! Regression fits: the confidence bounds against the textbook formulas of
//! a straight-line fit computed by hand, and every form against data made
//! from known coefficients (Appendix B's own), which the bounds must cover.

use identify::fit::{self, Form};

/// Deterministic, zero-mean pseudo-noise in [-1, 1].
fn noise(i: usize) -> f64 {
    let s = (i as u64)
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn straight_line_bounds_equal_the_hand_formulas() {
    let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
    let y = [1.1, 2.9, 5.2, 6.8, 9.1, 11.0];
    let f = fit::fit(Form::Poly(1), &x, &y).unwrap();
    // By hand: slope = Sxy / Sxx, intercept = ybar - slope xbar,
    // se(slope) = s / sqrt(Sxx), se(intercept) = s sqrt(1/n + xbar^2 / Sxx), t(0.975, 4) = 2.776445.
    let n = x.len() as f64;
    let (xb, yb) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|v| (v - xb).powi(2)).sum();
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - xb) * (b - yb)).sum();
    let slope = sxy / sxx;
    let icpt = yb - slope * xb;
    let s = (x
        .iter()
        .zip(&y)
        .map(|(a, b)| (b - icpt - slope * a).powi(2))
        .sum::<f64>()
        / (n - 2.0))
        .sqrt();
    let t = 2.776_445_105_197_8;
    let (se_b, se_a) = (s / sxx.sqrt(), s * (1.0 / n + xb * xb / sxx).sqrt());
    let c = &f.coefficients;
    assert!((c[0] - slope).abs() < 1e-12 && (c[1] - icpt).abs() < 1e-12);
    assert!(
        (f.bounds[0].0 - (slope - t * se_b)).abs() < 1e-9
            && (f.bounds[0].1 - (slope + t * se_b)).abs() < 1e-9
    );
    assert!(
        (f.bounds[1].0 - (icpt - t * se_a)).abs() < 1e-9
            && (f.bounds[1].1 - (icpt + t * se_a)).abs() < 1e-9
    );
    let sst: f64 = y.iter().map(|v| (v - yb).powi(2)).sum();
    assert!((f.r2 - (1.0 - s * s * (n - 2.0) / sst)).abs() < 1e-12);
    // The curve's band by hand: yhat -/+ t s sqrt(1/n + (x0 - xbar)^2 / Sxx),
    // narrowest at xbar, inside and outside the data.
    for x0 in [-2.0, 0.0, xb, 3.7, 8.0] {
        let yhat = icpt + slope * x0;
        let h = t * s * (1.0 / n + (x0 - xb).powi(2) / sxx).sqrt();
        let (lo, hi) = f.band(x0);
        assert!(
            (lo - (yhat - h)).abs() < 1e-9 && (hi - (yhat + h)).abs() < 1e-9,
            "band at {x0}: ({lo}, {hi}) against {} +- {h}",
            yhat
        );
    }
}

/// Appendix B's forms with its own coefficients, lean over +-1 rad or
/// speed 30-85 m/s, and the noise put on them.
fn appendix_b_cases() -> [(Form, Vec<f64>, (f64, f64), f64); 4] {
    [
        (
            Form::ExpPair,
            vec![0.23403, 1.6511, 0.26795],
            (-1.0, 1.0),
            0.01,
        ),
        (
            Form::ExpPair,
            vec![-0.0202, 5.0371, -0.02892],
            (-1.0, 1.0),
            0.05,
        ),
        (
            Form::ExpSaturation,
            vec![0.32, 0.953, -0.0556],
            (30.0, 85.0),
            0.005,
        ),
        (
            Form::Poly(3),
            vec![-3.5106, 0.2424, 7.3654, -0.096583],
            (-1.0, 1.0),
            0.05,
        ),
    ]
}

/// 400 samples of `form` with `truth` over `range`, plus `sigma` times
/// the pseudo-noise.
fn noisy(form: Form, truth: &[f64], (lo, hi): (f64, f64), sigma: f64) -> (Vec<f64>, Vec<f64>) {
    let n = 400;
    let x: Vec<f64> = (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect();
    let y = x
        .iter()
        .enumerate()
        .map(|(i, &v)| form.eval(truth, v) + sigma * noise(i))
        .collect();
    (x, y)
}

#[test]
fn known_coefficients_are_recovered_within_their_bounds() {
    for (form, truth, (lo, hi), sigma) in appendix_b_cases() {
        let (x, y) = noisy(form, &truth, (lo, hi), sigma);
        let f = fit::fit(form, &x, &y).unwrap();
        for (k, (c, (bl, bh))) in truth.iter().zip(&f.bounds).enumerate() {
            assert!(
                bl <= c && c <= bh,
                "{}: coefficient {k} = {c} outside ({bl}, {bh}), fit {:?}",
                form.formula(),
                f.coefficients
            );
        }
        assert!(f.r2 > 0.9, "{}: R^2 {}", form.formula(), f.r2);
        // The curve's band covers the true curve across the range, and is
        // narrower than the noise (it is the curve's uncertainty, not the
        // samples' spread).
        for k in 0..=20 {
            let v = lo + (hi - lo) * k as f64 / 20.0;
            let (bl, bh) = f.band(v);
            let c = form.eval(&truth, v);
            assert!(
                bl <= c && c <= bh && bh - bl < sigma,
                "{}: true {c} at {v} outside the band ({bl}, {bh})",
                form.formula()
            );
        }
        // Noise-free data are fitted exactly.
        let exact: Vec<f64> = x.iter().map(|&v| form.eval(&truth, v)).collect();
        let g = fit::fit(form, &x, &exact).unwrap();
        for (a, b) in g.coefficients.iter().zip(&truth) {
            assert!(
                (a - b).abs() < 1e-6 * b.abs().max(1e-3),
                "{}: {a} vs {b}",
                form.formula()
            );
        }
    }
}

/// The budget's refit from a nearby solution lands where the full fit
/// (grid start, SVD for polynomials) lands on the same moved data: the
/// two paths share only the normal equations' form.
#[test]
fn a_refit_from_a_nearby_solution_is_the_full_fit() {
    for (form, truth, range, sigma) in appendix_b_cases() {
        let (x, y) = noisy(form, &truth, range, sigma);
        let hi = range.1;
        let nominal = fit::fit(form, &x, &y).unwrap();
        // The same samples moved as a source moves them: a few per cent
        // of the curve plus a tilt.
        let moved: Vec<f64> = y
            .iter()
            .zip(&x)
            .map(|(v, xi)| v * 1.03 + 0.002 * xi / hi)
            .collect();
        let full = fit::fit(form, &x, &moved).unwrap();
        let quick = fit::refit(form, &x, &moved, &nominal.coefficients).unwrap();
        for (a, b) in quick.iter().zip(&full.coefficients) {
            assert!(
                (a - b).abs() < 1e-7 * b.abs().max(1e-2),
                "{}: refit {quick:?} vs fit {:?}",
                form.formula(),
                full.coefficients
            );
        }
        // And it moved: a refit that returned its start would pass the
        // comparison only if the data had not changed.
        assert!(
            quick
                .iter()
                .zip(&nominal.coefficients)
                .any(|(a, b)| (a - b).abs() > 1e-4 * b.abs()),
            "{}",
            form.formula()
        );
    }
    assert!(matches!(
        fit::refit(Form::Poly(1), &[1.0, 2.0], &[1.0, 2.0], &[1.0, 0.0]),
        Err(fit::FitError::TooFewSamples { .. })
    ));
    assert!(matches!(
        fit::refit(Form::Poly(1), &[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0], &[1.0]),
        Err(fit::FitError::BadData(_))
    ));
}

#[test]
fn bad_fit_input_is_reported() {
    assert!(matches!(
        fit::fit(Form::ExpPair, &[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]),
        Err(fit::FitError::TooFewSamples {
            need: 4,
            got: 3,
            ..
        })
    ));
    assert!(matches!(
        fit::fit(Form::Poly(1), &[1.0, 2.0], &[1.0]),
        Err(fit::FitError::BadData(_))
    ));
    assert!(matches!(
        fit::fit(Form::Poly(1), &[1.0, f64::NAN, 3.0], &[1.0, 2.0, 3.0]),
        Err(fit::FitError::BadData(_))
    ));
    assert!(matches!(
        fit::fit(Form::Poly(1), &[2.0, 2.0, 2.0], &[1.0, 2.0, 3.0]),
        Err(fit::FitError::Singular(_))
    ));
}

/// A standard normal number from a 64-bit state (xorshift, Box-Muller).
fn gauss(state: &mut u64) -> f64 {
    let mut next = || {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        ((*state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let (a, b) = (next(), next());
    (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

/// The covariance for correlated residuals against the spread of the
/// estimates themselves (an independent path: 300 replicate data sets):
/// a cubic in a slowly swinging lean, with AR(1) noise of correlation 0.95
/// from sample to sample, as the AIM segment's residuals are. The
/// independent-residual covariance understates the slope's spread by a
/// factor of about six; the corrected one matches it within 25 % (15 %
/// low: the Bartlett weights' bias); with
/// white noise the two agree.
#[test]
fn correlated_residuals_widen_the_bounds_to_the_estimates_spread() {
    let n = 3000;
    let x: Vec<f64> = (0..n).map(|i| 0.8 * (i as f64 / 150.0).sin()).collect();
    let truth = [0.01, -0.02, 0.03, 0.5];
    let form = Form::Poly(3);
    for phi in [0.95, 0.0] {
        let mut state = 0x2545_F491_4F6C_DD1D_u64;
        let (mut slopes, mut sd_plain, mut sd_corr) = (Vec::new(), 0.0, 0.0);
        for _ in 0..300 {
            let mut e = 0.0;
            let y: Vec<f64> = x
                .iter()
                .map(|&xi| {
                    e = phi * e + (1.0f64 - phi * phi).sqrt() * 0.01 * gauss(&mut state);
                    form.eval(&truth, xi) + e
                })
                .collect();
            let f = fit::fit(form, &x, &y).unwrap();
            slopes.push(f.coefficients[2]);
            sd_plain += f.covariance[(2, 2)].sqrt() / 300.0;
            sd_corr += f.covariance_correlated[(2, 2)].sqrt() / 300.0;
        }
        let mean = slopes.iter().sum::<f64>() / 300.0;
        let spread = (slopes.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / 299.0).sqrt();
        eprintln!(
            "phi {phi}: spread of the slope {spread:.3e}, independent-residual sd {sd_plain:.3e}, corrected {sd_corr:.3e}"
        );
        assert!(
            (sd_corr / spread - 1.0).abs() < 0.25,
            "{sd_corr} vs {spread}"
        );
        if phi > 0.0 {
            assert!(sd_plain < 0.4 * spread, "{sd_plain} vs {spread}");
        } else {
            assert!(
                (sd_plain / spread - 1.0).abs() < 0.15,
                "{sd_plain} vs {spread}"
            );
        }
    }
}
