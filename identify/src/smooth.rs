//! Zero-phase smoothing differentiation of uniformly sampled channels: the
//! Savitzky-Golay filter (a least-squares polynomial of `order` over a
//! centred window of `2 h + 1` samples, evaluated with its first and second
//! derivatives at the centre; near the ends the window keeps its length
//! and slides inwards, so every sample gets a fit and nothing is dropped).
//! Chosen for the data preparation of Sec. 5.3 because it is exact for
//! polynomials up to its order (no lag, no amplitude loss on the smooth
//! part of the signal), symmetric (zero phase) and cheap (one dot product
//! per sample and output).

use nalgebra::{DMatrix, DVector};

/// Value, first and second derivative of the smoothed channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Smoothed {
    /// Smoothed values.
    pub value: Vec<f64>,
    /// First derivative per second.
    pub d1: Vec<f64>,
    /// Second derivative per second squared.
    pub d2: Vec<f64>,
}

/// Weights giving value, d/dt and d2/dt2 at offset `at` (in samples) from
/// the window's centre, for a window of offsets -h..=h.
fn weights(h: usize, order: usize, at: f64, dt: f64) -> [Vec<f64>; 3] {
    let n = 2 * h + 1;
    let v = DMatrix::from_fn(n, order + 1, |i, k| (i as f64 - h as f64).powi(k as i32));
    // Least squares: coefficients c = (V^T V)^-1 V^T f; the fit's value and
    // derivatives at `at` are linear in f.
    let vt = v.transpose();
    let pinv = (&vt * &v)
        .try_inverse()
        .expect("window longer than the polynomial order")
        * vt;
    let row = |deriv: usize| -> Vec<f64> {
        let mut e = DVector::zeros(order + 1);
        for k in deriv..=order {
            // d^deriv/dx^deriv of x^k at x = at.
            let falling: f64 = (0..deriv).map(|j| (k - j) as f64).product();
            e[k] = falling * at.powi((k - deriv) as i32);
        }
        let w = pinv.transpose() * e;
        let scale = dt.powi(deriv as i32);
        w.iter().map(|x| x / scale).collect()
    };
    [row(0), row(1), row(2)]
}

/// Smooths `x` sampled every `dt` seconds with a window of `2 h + 1`
/// samples and a polynomial of degree `order` (`order >= 2` for a second
/// derivative). Channels shorter than the window are fitted as one window.
pub fn savitzky_golay(x: &[f64], dt: f64, h: usize, order: usize) -> Smoothed {
    let n = x.len();
    let h = h.min(n.saturating_sub(1) / 2);
    let order = order.min(2 * h);
    let width = 2 * h + 1;
    let centre = weights(h, order, 0.0, dt);
    let mut out = Smoothed {
        value: vec![0.0; n],
        d1: vec![0.0; n],
        d2: vec![0.0; n],
    };
    if n == 0 {
        return out;
    }
    // The three dot products of a window in one pass: three independent
    // sums that the processor overlaps (each in the order of a plain
    // sequential sum, so the results are those of three separate ones).
    let apply = |w: &[Vec<f64>; 3], start: usize| -> [f64; 3] {
        let (w0, w1, w2) = (&w[0][..width], &w[1][..width], &w[2][..width]);
        let xs = &x[start..start + width];
        let mut acc = [-0.0f64; 3];
        for k in 0..width {
            acc[0] += w0[k] * xs[k];
            acc[1] += w1[k] * xs[k];
            acc[2] += w2[k] * xs[k];
        }
        acc
    };
    for i in 0..n {
        let (start, w) = if i >= h && i + h < n {
            (i - h, None)
        } else {
            // Ends: the window slides inwards; evaluate off-centre.
            let start = i.saturating_sub(h).min(n - width);
            (
                start,
                Some(weights(h, order, i as f64 - (start + h) as f64, dt)),
            )
        };
        let [value, d1, d2] = apply(w.as_ref().unwrap_or(&centre), start);
        out.value[i] = value;
        out.d1[i] = d1;
        out.d2[i] = d2;
    }
    out
}
