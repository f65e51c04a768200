//! Periodic cubic interpolating splines (C2, closed), the smooth spine of a
//! circuit. The cyclic tridiagonal system for the second derivatives is
//! solved with the Sherman-Morrison form of the Thomas algorithm.

/// A closed cubic spline through `(t_i, f_i)`, period `t_N - t_0`.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodicSpline {
    /// Knots t_0 < ... < t_{N-1}, plus the closing knot t_N = t_0 + period.
    t: Vec<f64>,
    /// Values at the knots (f_N = f_0).
    f: Vec<f64>,
    /// Second derivatives at the knots (m_N = m_0).
    m: Vec<f64>,
    /// Interval lookup: entry k is the interval holding `t_0 + k w` with
    /// `w = period / bucket.len()`, so `eval` finds its interval by a short
    /// forward scan instead of a binary search (the race loop evaluates
    /// the race line a dozen times per step).
    bucket: Vec<u32>,
}

/// Solves the cyclic tridiagonal system `a_i x_{i-1} + b_i x_i + c_i x_{i+1} = d_i`
/// (indices modulo n).
fn solve_cyclic(a: &[f64], b: &[f64], c: &[f64], d: &[f64]) -> Vec<f64> {
    let n = d.len();
    // Sherman-Morrison: A = T + u v^T with T tridiagonal.
    let gamma = -b[0];
    let mut bb = b.to_vec();
    bb[0] -= gamma;
    bb[n - 1] -= a[0] * c[n - 1] / gamma;
    let thomas = |rhs: &[f64]| -> Vec<f64> {
        let mut cp = vec![0.0; n];
        let mut dp = vec![0.0; n];
        cp[0] = c[0] / bb[0];
        dp[0] = rhs[0] / bb[0];
        for i in 1..n {
            let den = bb[i] - a[i] * cp[i - 1];
            cp[i] = if i < n - 1 { c[i] / den } else { 0.0 };
            dp[i] = (rhs[i] - a[i] * dp[i - 1]) / den;
        }
        let mut x = vec![0.0; n];
        x[n - 1] = dp[n - 1];
        for i in (0..n - 1).rev() {
            x[i] = dp[i] - cp[i] * x[i + 1];
        }
        x
    };
    let x = thomas(d);
    let mut u = vec![0.0; n];
    u[0] = gamma;
    u[n - 1] = c[n - 1];
    let z = thomas(&u);
    let v0 = 1.0;
    let vn = a[0] / gamma;
    let fact = (x[0] * v0 + x[n - 1] * vn) / (1.0 + z[0] * v0 + z[n - 1] * vn);
    x.iter().zip(&z).map(|(xi, zi)| xi - fact * zi).collect()
}

impl PeriodicSpline {
    /// Interpolates values `f` at knots `t` (strictly increasing) with period `period`.
    pub fn new(t: &[f64], f: &[f64], period: f64) -> Self {
        let n = t.len();
        assert!(
            n >= 3 && f.len() == n,
            "a periodic spline needs at least 3 knots"
        );
        let h: Vec<f64> = (0..n)
            .map(|i| {
                if i + 1 < n {
                    t[i + 1] - t[i]
                } else {
                    t[0] + period - t[n - 1]
                }
            })
            .collect();
        let slope = |i: usize| (f[(i + 1) % n] - f[i]) / h[i];
        let (mut a, mut b, mut c, mut d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let im = (i + n - 1) % n;
            a[i] = h[im];
            b[i] = 2.0 * (h[im] + h[i]);
            c[i] = h[i];
            d[i] = 6.0 * (slope(i) - slope(im));
        }
        let mut m = solve_cyclic(&a, &b, &c, &d);
        let mut tt = t.to_vec();
        tt.push(t[0] + period);
        let mut ff = f.to_vec();
        ff.push(f[0]);
        m.push(m[0]);
        let bucket = (0..n)
            .map(|k| {
                let x = tt[0] + period * k as f64 / n as f64;
                tt.partition_point(|&knot| knot <= x).clamp(1, n) as u32 - 1
            })
            .collect();
        PeriodicSpline {
            t: tt,
            f: ff,
            m,
            bucket,
        }
    }

    /// The period.
    pub fn period(&self) -> f64 {
        self.t[self.t.len() - 1] - self.t[0]
    }

    /// Knots (without the closing one).
    pub fn knots(&self) -> &[f64] {
        &self.t[..self.t.len() - 1]
    }

    /// Value, first and second derivative at `x` (wrapped into the period).
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        let p = self.period();
        // Wrap into the period (rem_euclid is a libm fmod call; a point on
        // the track is almost always inside already).
        let mut u = x - self.t[0];
        if !(0.0..p).contains(&u) {
            u -= (u / p).floor() * p;
        }
        let x = self.t[0] + u;
        let last = self.t.len() - 2;
        let k = ((x - self.t[0]) / p * self.bucket.len() as f64) as usize;
        let mut i = self.bucket[k.min(self.bucket.len() - 1)] as usize;
        while i < last && self.t[i + 1] <= x {
            i += 1;
        }
        let h = self.t[i + 1] - self.t[i];
        let (a, b) = ((self.t[i + 1] - x) / h, (x - self.t[i]) / h);
        let (m0, m1, f0, f1) = (self.m[i], self.m[i + 1], self.f[i], self.f[i + 1]);
        let v = a * f0 + b * f1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let d1 = (f1 - f0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
        let d2 = a * m0 + b * m1;
        (v, d1, d2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_a_periodic_function_to_high_order() {
        let n = 64;
        let p = 2.0 * std::f64::consts::PI;
        // Uneven knots, to exercise the general system.
        let t: Vec<f64> = (0..n)
            .map(|i| p * (i as f64 + 0.3 * ((i * 7 % 5) as f64 / 5.0)) / n as f64)
            .collect();
        let f: Vec<f64> = t.iter().map(|x| x.sin() + 0.5 * (2.0 * x).cos()).collect();
        let s = PeriodicSpline::new(&t, &f, p);
        for k in 0..400 {
            let x = -3.0 + k as f64 * 0.037;
            let (v, d1, d2) = s.eval(x);
            assert!(
                (v - (x.sin() + 0.5 * (2.0 * x).cos())).abs() < 2e-5,
                "value at {x}"
            );
            assert!(
                (d1 - (x.cos() - (2.0 * x).sin())).abs() < 2e-3,
                "slope at {x}"
            );
            assert!(
                (d2 - (-x.sin() - 2.0 * (2.0 * x).cos())).abs() < 5e-2,
                "curvature at {x}"
            );
        }
        // Knot values are exact and the curve closes.
        assert_eq!(s.eval(t[5]).0, f[5]);
        assert!((s.eval(t[0] + p).0 - f[0]).abs() < 1e-12);
    }
}
