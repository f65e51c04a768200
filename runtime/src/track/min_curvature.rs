//! A race line for a circuit given as a centre line alone: the
//! minimum-curvature line within the track's widths less a safety margin,
//! as TUMFTM's global race-trajectory optimisation computes it (Heilmeier
//! et al. 2019, "Minimum curvature trajectory planning and control for an
//! autonomous race car"): the line's points are the centre line's moved
//! along its normals by offsets alpha_i, the curvature is linear in the
//! offsets once the reference's tangents are held fixed, and the sum of
//! squared curvatures over the lap is a quadratic program in alpha with
//! box bounds (the widths). Like TUMFTM's `iqp` variant, the program is
//! solved again about its own solution a few times, so the linearisation
//! does not bias the line where it moves far from the centre.
//!
//! The quadratic program is solved exactly by a primal active-set method
//! whose every step solves the free offsets' cyclic pentadiagonal system
//! (a banded Cholesky factor plus a rank-4 Sherman-Morrison-Woodbury
//! correction for the lap's closure): O(n) a step, 0.1-0.45 s a circuit.
//! (ADMM, OSQP's splitting, had not converged after 20,000 iterations:
//! the offsets along straights are nearly free, and it crept there at
//! 1e-4 m an iteration.) Checked against the TUMFTM race lines shipped in
//! `runtime/data/racelines/` (`tests/it/track.rs`; the example
//! `min_curvature` prints the comparison for all 14 circuits).

use super::{Centreline, Track, TrackError};

/// The distance the line keeps from either edge by default, m: where
/// TUMFTM's own race lines run (their offsets' 5th percentile from the
/// nearer edge is 0.75 m on every shipped circuit); for a motorcycle it
/// keeps the contact patches that far inside while the rider's body
/// leans out over the kerb.
pub const MARGIN_M: f64 = 0.75;

/// The reference's point spacing, m (TUMFTM's optimisation step).
pub const STEP_M: f64 = 3.0;

/// How many times the program is linearised about its last solution.
const PASSES: usize = 3;

/// A symmetric cyclic pentadiagonal matrix: `d[k][i]` is entry
/// (i, i + k mod n) for k = 0, 1, 2.
struct Cyclic5 {
    d: [Vec<f64>; 3],
}

impl Cyclic5 {
    fn n(&self) -> usize {
        self.d[0].len()
    }

    fn mul(&self, x: &[f64]) -> Vec<f64> {
        let n = self.n();
        let mut y: Vec<f64> = (0..n).map(|i| self.d[0][i] * x[i]).collect();
        for k in 1..3 {
            for i in 0..n {
                let j = (i + k) % n;
                y[i] += self.d[k][i] * x[j];
                y[j] += self.d[k][i] * x[i];
            }
        }
        y
    }
}

/// The exact solver of `M x = b` for `M = H + rho I` (cyclic
/// pentadiagonal, positive definite).
struct Factor {
    /// Banded Cholesky factor of the non-cyclic part: `l[k][i]` is
    /// L(i, i - k).
    l: [Vec<f64>; 3],
    /// The closure's indices and its 4 x 4 coupling.
    corner: [usize; 4],
    e: nalgebra::Matrix4<f64>,
    /// B^-1 P (n x 4) and (I + E P^T B^-1 P)^-1.
    z: Vec<[f64; 4]>,
    g_inv: nalgebra::Matrix4<f64>,
}

impl Factor {
    fn new(m: &Cyclic5) -> Option<Factor> {
        let n = m.n();
        // The banded part B: the couplings of i and j with |i - j| <= 2.
        let band = |i: usize, k: usize| if i + k < n { m.d[k][i] } else { 0.0 };
        let mut l = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for i in 0..n {
            if i >= 2 {
                l[2][i] = band(i - 2, 2) / l[0][i - 2];
            }
            if i >= 1 {
                let back = if i >= 2 { l[2][i] * l[1][i - 1] } else { 0.0 };
                l[1][i] = (band(i - 1, 1) - back) / l[0][i - 1];
            }
            let pivot = band(i, 0) - l[2][i] * l[2][i] - l[1][i] * l[1][i];
            if !(pivot > 0.0) {
                return None;
            }
            l[0][i] = pivot.sqrt();
        }
        // The lap's closure: the couplings that wrap around, between the
        // first two and the last two points.
        let corner = [0, 1, n - 2, n - 1];
        let mut e = nalgebra::Matrix4::zeros();
        for (a, &i) in corner.iter().enumerate() {
            for k in 1..3 {
                let j = (i + k) % n;
                if i + k >= n
                    && let Some(b) = corner.iter().position(|&c| c == j)
                {
                    e[(a, b)] += m.d[k][i];
                    e[(b, a)] += m.d[k][i];
                }
            }
        }
        let mut f = Factor {
            l,
            corner,
            e,
            z: vec![[0.0; 4]; n],
            g_inv: nalgebra::Matrix4::identity(),
        };
        for a in 0..4 {
            let mut unit = vec![0.0; n];
            unit[corner[a]] = 1.0;
            let col = f.banded_solve(&unit);
            for i in 0..n {
                f.z[i][a] = col[i];
            }
        }
        let ptz = nalgebra::Matrix4::from_fn(|a, b| f.z[corner[a]][b]);
        f.g_inv = (nalgebra::Matrix4::identity() + e * ptz).try_inverse()?;
        Some(f)
    }

    fn banded_solve(&self, b: &[f64]) -> Vec<f64> {
        let n = b.len();
        let l = &self.l;
        let mut y = vec![0.0; n];
        for i in 0..n {
            let mut s = b[i];
            if i >= 1 {
                s -= l[1][i] * y[i - 1];
            }
            if i >= 2 {
                s -= l[2][i] * y[i - 2];
            }
            y[i] = s / l[0][i];
        }
        for i in (0..n).rev() {
            let mut s = y[i];
            if i + 1 < n {
                s -= l[1][i + 1] * y[i + 1];
            }
            if i + 2 < n {
                s -= l[2][i + 2] * y[i + 2];
            }
            y[i] = s / l[0][i];
        }
        y
    }

    /// x = M^-1 b (Sherman-Morrison-Woodbury over the closure).
    fn solve(&self, b: &[f64]) -> Vec<f64> {
        let mut y = self.banded_solve(b);
        let pty = nalgebra::Vector4::from_fn(|a, _| y[self.corner[a]]);
        let w = self.g_inv * (self.e * pty);
        for (yi, zi) in y.iter_mut().zip(&self.z) {
            *yi -= zi[0] * w[0] + zi[1] * w[1] + zi[2] * w[2] + zi[3] * w[3];
        }
        y
    }
}

/// The solve of `H p = -r` over the free offsets (`held[i] == 0`), the
/// held ones' steps zero: the free rows of H, the held rows and columns
/// made the identity (still cyclic pentadiagonal).
fn free_step(h: &Cyclic5, r: &[f64], held: &[i8], ridge: f64) -> Option<Vec<f64>> {
    let n = r.len();
    let mut m = Cyclic5 { d: h.d.clone() };
    let mut b = vec![0.0; n];
    for i in 0..n {
        if held[i] != 0 {
            m.d[0][i] = 1.0;
        } else {
            m.d[0][i] += ridge;
            b[i] = -r[i];
        }
        for k in 1..3 {
            if held[i] != 0 || held[(i + k) % n] != 0 {
                m.d[k][i] = 0.0;
            }
        }
    }
    Some(Factor::new(&m)?.solve(&b))
}

/// min 1/2 x^T H x + g^T x subject to lo <= x <= hi, by the primal
/// active-set method (Nocedal & Wright, Algorithm 16.3) from `start`
/// (clamped into the box) with the bounds it touches held: each
/// iteration steps to the minimum over the free offsets or to the first
/// bound in the way (then held), and when no step is left releases the
/// held bounds whose multipliers have the wrong sign. Exact at the end
/// (the KKT conditions hold to rounding): a lap of 1,800 offsets ends in
/// 100-1,500 iterations. `None` if it has not ended in 20,000.
fn box_qp(h: &Cyclic5, g: &[f64], lo: &[f64], hi: &[f64], start: &[f64]) -> Option<Vec<f64>> {
    let n = g.len();
    let scale = h.d[0].iter().sum::<f64>() / n as f64;
    // A tiny ridge: the free offsets of a long straight are nearly
    // undetermined by curvature alone.
    let ridge = 1e-12 * scale;
    let mut x: Vec<f64> = (0..n).map(|i| start[i].clamp(lo[i], hi[i])).collect();
    // Which bound each offset is held at (-1 lower, 1 upper, 0 free).
    let mut held: Vec<i8> = (0..n)
        .map(|i| match x[i] {
            v if v <= lo[i] => -1,
            v if v >= hi[i] => 1,
            _ => 0,
        })
        .collect();
    for _ in 0..20_000 {
        let grad: Vec<f64> = h.mul(&x).iter().zip(g).map(|(a, b)| a + b).collect();
        // At the minimum over the free offsets when their gradient is
        // rounding (the step itself is noise there: H's free block is
        // nearly singular along straights).
        let free_grad = (0..n)
            .filter(|&i| held[i] == 0)
            .fold(0.0f64, |m, i| m.max(grad[i].abs()));
        let p = match free_grad < 1e-9 * scale {
            true => vec![0.0; n],
            false => free_step(h, &grad, &held, ridge)?,
        };
        let largest = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if largest < 1e-10 {
            // At the minimum over the free offsets: every held bound whose
            // multiplier pulls into the box is released.
            let mut released = false;
            for i in 0..n {
                if held[i] != 0 && grad[i] * f64::from(-held[i]) < -1e-12 * scale {
                    held[i] = 0;
                    released = true;
                }
            }
            if !released {
                return Some(x);
            }
            continue;
        }
        // The longest step up to 1 that stays in the box.
        let mut t = 1.0f64;
        let mut block = None;
        for i in 0..n {
            if held[i] != 0 || p[i] == 0.0 {
                continue;
            }
            let room = if p[i] > 0.0 {
                hi[i] - x[i]
            } else {
                lo[i] - x[i]
            };
            let ti = room / p[i];
            if ti < t {
                t = ti.max(0.0);
                block = Some(i);
            }
        }
        for i in 0..n {
            x[i] += t * p[i];
        }
        if let Some(i) = block {
            held[i] = if p[i] > 0.0 { 1 } else { -1 };
            x[i] = if p[i] > 0.0 { hi[i] } else { lo[i] };
        }
    }
    None
}

/// A closed path's points moved along their normals: curvature's
/// linearisation about the path `(x, y)` (uniformly spaced by `ds`): the
/// curvature of each point as `k0 + sum_j K_ij alpha_j` over its
/// neighbours j = i-1, i, i+1.
struct Linearised {
    /// The left unit normal of each point.
    normal: Vec<[f64; 2]>,
    /// Curvature at alpha = 0, 1/m.
    k0: Vec<f64>,
    /// K_i,i-1, K_i,i, K_i,i+1.
    k: Vec<[f64; 3]>,
}

fn linearise(x: &[f64], y: &[f64], ds: f64) -> Linearised {
    let n = x.len();
    let at = |i: isize| ((i + n as isize) % n as isize) as usize;
    let mut normal = Vec::with_capacity(n);
    let mut tangent = Vec::with_capacity(n);
    for i in 0..n as isize {
        let (a, b) = (at(i - 1), at(i + 1));
        let (tx, ty) = (x[b] - x[a], y[b] - y[a]);
        let len = tx.hypot(ty);
        tangent.push([tx / len, ty / len]);
        normal.push([-ty / len, tx / len]);
    }
    let cross = |t: [f64; 2], v: [f64; 2]| t[0] * v[1] - t[1] * v[0];
    let mut k0 = Vec::with_capacity(n);
    let mut k = Vec::with_capacity(n);
    for i in 0..n as isize {
        let (a, c, b) = (at(i - 1), at(i), at(i + 1));
        let t = tangent[c];
        let second = [
            (x[a] - 2.0 * x[c] + x[b]) / (ds * ds),
            (y[a] - 2.0 * y[c] + y[b]) / (ds * ds),
        ];
        k0.push(cross(t, second));
        k.push([
            cross(t, normal[a]) / (ds * ds),
            -2.0 * cross(t, normal[c]) / (ds * ds),
            cross(t, normal[b]) / (ds * ds),
        ]);
    }
    Linearised { normal, k0, k }
}

/// The path `(x, y)` resampled at `n` points equally spaced by arc length
/// (through a periodic spline); the spacing.
fn resample(x: &[f64], y: &[f64], n: usize) -> Result<(Vec<f64>, Vec<f64>, f64), TrackError> {
    let path = Centreline {
        name: "race line".into(),
        x: x.to_vec(),
        y: y.to_vec(),
        w_right: vec![0.0; x.len()],
        w_left: vec![0.0; x.len()],
        lines: vec![0; x.len()],
    };
    let spine = Track::new(&path)?;
    let ds = spine.length() / n as f64;
    let (xs, ys) = (0..n)
        .map(|i| {
            let p = spine.position(i as f64 * ds);
            (p.x, p.y)
        })
        .unzip();
    Ok((xs, ys, ds))
}

/// The minimum-curvature race line of `centre` keeping `margin` (m) from
/// both edges, as a closed path of points about [`STEP_M`] apart
/// (half-widths NaN, as a race-line file's). Where the track is narrower
/// than twice the margin the line is held to its middle.
pub fn race_line(centre: &Centreline, margin: f64) -> Result<Centreline, TrackError> {
    let track = Track::new(centre)?;
    let n = (track.length() / STEP_M).round().max(8.0) as usize;
    let (mut x, mut y): (Vec<f64>, Vec<f64>) = (0..n)
        .map(|i| {
            let p = track.position(i as f64 * track.length() / n as f64);
            (p.x, p.y)
        })
        .unzip();
    for _ in 0..PASSES {
        // Each pass linearises about the last line, resampled evenly (the
        // second differences need even spacing), and bounds its offsets by
        // where it lies on the track: its lateral place n_c at the centre
        // line's s (the angle between the two normals neglected).
        let (xs, ys, ds) = resample(&x, &y, n)?;
        let lin = linearise(&xs, &ys, ds);
        let mut hint = None;
        let (lo, hi): (Vec<f64>, Vec<f64>) = (0..n)
            .map(|i| {
                let (s, n_c) = track.project(xs[i], ys[i], hint);
                hint = Some(s);
                let (wr, wl) = track.half_widths(s);
                let (lo, hi) = (-(wr - margin) - n_c, (wl - margin) - n_c);
                if lo <= hi {
                    (lo, hi)
                } else {
                    let mid = (wl - wr) / 2.0 - n_c;
                    (mid, mid)
                }
            })
            .unzip();
        // sum_i (k0_i + K_i alpha)^2 ds: H = K^T K ds, g = K^T k0 ds.
        let mut h = Cyclic5 {
            d: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
        };
        let mut g = vec![0.0; n];
        for i in 0..n {
            let idx = [(i + n - 1) % n, i, (i + 1) % n];
            for a in 0..3 {
                g[idx[a]] += lin.k[i][a] * lin.k0[i] * ds;
                // Entry (idx[a], idx[a] + k): the upper triangle.
                for b in a..3 {
                    h.d[b - a][idx[a]] += lin.k[i][a] * lin.k[i][b] * ds;
                }
            }
        }
        let alpha =
            box_qp(&h, &g, &lo, &hi, &vec![0.0; n]).ok_or_else(|| TrackError::RaceLine {
                name: centre.name.clone(),
                why: "the minimum-curvature program did not settle".into(),
            })?;
        x = (0..n)
            .map(|i| xs[i] + alpha[i] * lin.normal[i][0])
            .collect();
        y = (0..n)
            .map(|i| ys[i] + alpha[i] * lin.normal[i][1])
            .collect();
    }
    // The last pass's bounds neglect the angle between the line's normals
    // and the centre line's (up to 0.3 m off at Austin): each point is put
    // back inside the widths less the margin, along the centre's normal.
    let mut hint = None;
    for i in 0..n {
        let (s, n_c) = track.project(x[i], y[i], hint);
        hint = Some(s);
        let (wr, wl) = track.half_widths(s);
        let inside = match -(wr - margin) <= wl - margin {
            true => n_c.clamp(-(wr - margin), wl - margin),
            false => (wl - wr) / 2.0,
        };
        if inside != n_c {
            let p = track.point(s, inside);
            (x[i], y[i]) = (p.x, p.y);
        }
    }
    Ok(Centreline {
        name: format!(
            "{} (minimum-curvature line, margin {margin} m)",
            centre.name
        ),
        w_right: vec![f64::NAN; n],
        w_left: vec![f64::NAN; n],
        lines: vec![0; n],
        x,
        y,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random-ish cyclic pentadiagonal positive definite matrix.
    fn matrix(n: usize) -> Cyclic5 {
        let v = |i: usize, k: usize| ((i * 31 + k * 17) as f64 * 0.37).sin();
        let mut d = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for i in 0..n {
            d[1][i] = 0.3 * v(i, 1);
            d[2][i] = 0.2 * v(i, 2);
        }
        for i in 0..n {
            d[0][i] = 1.5 + v(i, 0).abs();
        }
        Cyclic5 { d }
    }

    #[test]
    fn the_cyclic_solve_inverts_the_product() {
        for n in [5, 6, 9, 40] {
            let m = matrix(n);
            let f = Factor::new(&m).unwrap();
            let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).cos()).collect();
            let back = f.solve(&m.mul(&x));
            for (a, b) in x.iter().zip(&back) {
                assert!((a - b).abs() < 1e-12, "n {n}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn the_box_qp_meets_its_optimality_conditions() {
        let n = 60;
        let m = matrix(n);
        let g: Vec<f64> = (0..n).map(|i| 3.0 * (i as f64 * 0.3).sin()).collect();
        let (lo, hi) = (vec![-0.5; n], vec![0.8; n]);
        let x = box_qp(&m, &g, &lo, &hi, &vec![0.0; n]).unwrap();
        // KKT: the gradient vanishes where a bound is not active and
        // points out of the box where one is.
        let grad: Vec<f64> = m.mul(&x).iter().zip(&g).map(|(a, b)| a + b).collect();
        let mut active = 0;
        for i in 0..n {
            assert!(x[i] >= lo[i] - 1e-9 && x[i] <= hi[i] + 1e-9);
            if (x[i] - lo[i]).abs() < 1e-7 {
                assert!(grad[i] > -1e-5, "{i}: {}", grad[i]);
                active += 1;
            } else if (x[i] - hi[i]).abs() < 1e-7 {
                assert!(grad[i] < 1e-5, "{i}: {}", grad[i]);
                active += 1;
            } else {
                assert!(grad[i].abs() < 1e-5, "{i}: {}", grad[i]);
            }
        }
        assert!(active > 5 && active < n - 5, "{active} bounds active");
    }
}
