//! Race tracks (thesis Sec. 3.2.1): a closed, smooth spine curve through a
//! circuit's centre line, parameterised by arc length s, with curvature,
//! half-widths, the accompanying tripod of Eqs. 3.23-3.25 (tangent, horizontal
//! normal, binormal; optionally turned by a banking angle) and the projection
//! of a point onto (s, n).

mod centreline;
mod curvature;
pub mod min_curvature;
mod road;
mod spline;

pub use centreline::{
    BUILT_IN, BUILT_IN_LINES, CROSSOVER_APART_M, CROSSOVER_DEG, Centreline, OPEN_LOOP_M,
    OPEN_LOOP_SPACINGS, SPIKE_DEG, TrackError, check, load, parse, parse_line, race_line,
};
pub use curvature::CurvatureTable;
pub use road::TrackRoad;
pub use spline::PeriodicSpline;

use nalgebra::{Matrix3, Vector3};

/// A closed circuit.
#[derive(Clone, Debug)]
pub struct Track {
    /// Circuit name.
    pub name: String,
    x: PeriodicSpline,
    y: PeriodicSpline,
    w_right: PeriodicSpline,
    w_left: PeriodicSpline,
    elevation: Option<PeriodicSpline>,
    banking: Option<PeriodicSpline>,
}

/// Arc length of one cubic segment between knots `t0` and `t1` (Gauss-Legendre, 5 points).
fn segment_length(x: &PeriodicSpline, y: &PeriodicSpline, t0: f64, t1: f64) -> f64 {
    const G: [(f64, f64); 5] = [
        (0.0, 0.568_888_888_888_888_9),
        (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let (mid, half) = ((t0 + t1) / 2.0, (t1 - t0) / 2.0);
    G.iter()
        .map(|(u, w)| w * x.eval(mid + half * u).1.hypot(y.eval(mid + half * u).1))
        .sum::<f64>()
        * half
}

/// Spacing at which [`Track::check_inside`] samples a race line, m.
pub const LINE_SAMPLE_M: f64 = 0.5;

/// How far a race line may stray beyond an edge before it is refused, m:
/// the TUMFTM widths are smoothed to about a decimetre, and a car's line
/// touches the kerbs (Catalunya's shipped line strays 0.13 m beyond at
/// 4,186 m; Austin's, 1.16 m at Turn 1, is refused).
pub const LINE_TOLERANCE_M: f64 = 0.25;

impl Track {
    /// Builds the spine through the centre-line points, reparameterised so
    /// that the spline parameter is the arc length (|dr/ds| = 1 to ~1e-6).
    pub fn new(c: &Centreline) -> Result<Track, TrackError> {
        let n = c.x.len();
        // Start from chord lengths, then replace each knot spacing by the
        // spline's own arc length; three passes converge.
        let mut t = vec![0.0; n];
        for i in 1..n {
            t[i] = t[i - 1] + (c.x[i] - c.x[i - 1]).hypot(c.y[i] - c.y[i - 1]);
        }
        let mut period = t[n - 1] + (c.x[0] - c.x[n - 1]).hypot(c.y[0] - c.y[n - 1]);
        for _ in 0..3 {
            let (sx, sy) = (
                PeriodicSpline::new(&t, &c.x, period),
                PeriodicSpline::new(&t, &c.y, period),
            );
            let mut s = vec![0.0; n];
            let mut acc = 0.0;
            for i in 0..n {
                let t1 = if i + 1 < n { t[i + 1] } else { period };
                acc += segment_length(&sx, &sy, t[i], t1);
                if i + 1 < n {
                    s[i + 1] = acc;
                }
            }
            t = s;
            period = acc;
        }
        Ok(Track {
            name: c.name.clone(),
            x: PeriodicSpline::new(&t, &c.x, period),
            y: PeriodicSpline::new(&t, &c.y, period),
            w_right: PeriodicSpline::new(&t, &c.w_right, period),
            w_left: PeriodicSpline::new(&t, &c.w_left, period),
            elevation: None,
            banking: None,
        })
    }

    /// Adds an elevation profile z(s) through `(s, z)` samples (m), closed.
    pub fn with_elevation(mut self, samples: &[(f64, f64)]) -> Self {
        let (s, z): (Vec<f64>, Vec<f64>) = samples.iter().copied().unzip();
        self.elevation = Some(PeriodicSpline::new(&s, &z, self.length()));
        self
    }

    /// Adds a banking profile phi_road(s) through `(s, rad)` samples, closed;
    /// banking turns the tripod right-handedly about its tangent, so positive
    /// banking raises the left edge (and tilts the road normal to the right).
    pub fn with_banking(mut self, samples: &[(f64, f64)]) -> Self {
        let (s, b): (Vec<f64>, Vec<f64>) = samples.iter().copied().unzip();
        self.banking = Some(PeriodicSpline::new(&s, &b, self.length()));
        self
    }

    /// Whether the surface is the level plane z = 0 (no elevation, no banking).
    pub fn is_level(&self) -> bool {
        self.elevation.is_none() && self.banking.is_none()
    }

    /// Length of the spine, m.
    pub fn length(&self) -> f64 {
        self.x.period()
    }

    /// Position of the spine at s, inertial axes, m.
    pub fn position(&self, s: f64) -> Vector3<f64> {
        Vector3::new(
            self.x.eval(s).0,
            self.y.eval(s).0,
            self.elevation.as_ref().map_or(0.0, |e| e.eval(s).0),
        )
    }

    /// Signed curvature of the spine in the horizontal plane, 1/m (positive turning left).
    pub fn curvature(&self, s: f64) -> f64 {
        let (_, x1, x2) = self.x.eval(s);
        let (_, y1, y2) = self.y.eval(s);
        let r2 = x1 * x1 + y1 * y1;
        (x1 * y2 - y1 * x2) / (r2 * r2.sqrt())
    }

    /// Heading of the spine tangent, rad (atan2 of dy/ds, dx/ds).
    pub fn heading(&self, s: f64) -> f64 {
        self.y.eval(s).1.atan2(self.x.eval(s).1)
    }

    /// Position, heading and the tripod's left normal `p_e_y` at s in one
    /// pass over the spline (what [`Track::position`], [`Track::heading`]
    /// and [`Track::tripod`]'s second column give separately; the rider
    /// needs all three every control step).
    pub fn pose(&self, s: f64) -> (Vector3<f64>, f64, Vector3<f64>) {
        let (px, dx, _) = self.x.eval(s);
        let (py, dy, _) = self.y.eval(s);
        let z = self.elevation.as_ref().map_or(0.0, |e| e.eval(s).0);
        // Eq. 3.24's normal is horizontal whatever the elevation; only
        // banking turns it.
        let normal = match self.banking {
            None => Vector3::new(-dy, dx, 0.0) / dx.hypot(dy),
            Some(_) => self.tripod(s).column(1).into_owned(),
        };
        (Vector3::new(px, py, z), dy.atan2(dx), normal)
    }

    /// Half-widths (right, left) at s, m.
    pub fn half_widths(&self, s: f64) -> (f64, f64) {
        (self.w_right.eval(s).0, self.w_left.eval(s).0)
    }

    /// Banking angle at s, rad.
    pub fn banking(&self, s: f64) -> f64 {
        self.banking.as_ref().map_or(0.0, |b| b.eval(s).0)
    }

    /// The accompanying tripod `A_Ip` at s: columns are the tangent `p_e_x`
    /// (Eq. 3.23), the horizontal normal `p_e_y = p_e_x x (-I_e_z)`
    /// normalised (Eq. 3.24; it points to the left of the direction of
    /// travel) and the binormal `p_e_z = p_e_x x p_e_y` (Eq. 3.25), turned
    /// about the tangent by the banking angle.
    pub fn tripod(&self, s: f64) -> Matrix3<f64> {
        let t = Vector3::new(
            self.x.eval(s).1,
            self.y.eval(s).1,
            self.elevation.as_ref().map_or(0.0, |e| e.eval(s).1),
        )
        .normalize();
        // Eq. 3.24: t x (-e_z) = (-t_y, t_x, 0), horizontal and to the left.
        let n = Vector3::new(-t.y, t.x, 0.0).normalize();
        let b = t.cross(&n);
        let phi = self.banking(s);
        let (c, sn) = (phi.cos(), phi.sin());
        let n2 = n * c + b * sn;
        let b2 = b * c - n * sn;
        Matrix3::from_columns(&[t, n2, b2])
    }

    /// Point at arc length s and lateral offset n (positive to the left)
    /// measured along the (banked) road surface.
    pub fn point(&self, s: f64, n: f64) -> Vector3<f64> {
        self.position(s) + self.tripod(s).column(1) * n
    }

    /// Checks that race line `line` stays inside this track's edges: its
    /// spline `spline` (`Track::new(line)`), sampled every
    /// [`LINE_SAMPLE_M`], may stray beyond an edge by at most `tolerance`
    /// metres. Where it strays further, the error is the place it strays
    /// most, naming the line's nearest point by file and line.
    pub fn check_inside(
        &self,
        line: &Centreline,
        spline: &Track,
        tolerance: f64,
    ) -> Result<(), TrackError> {
        let mut hint = None;
        let n_samples = (spline.length() / LINE_SAMPLE_M).ceil() as usize;
        // (excess, station on the centre line, side, sample position)
        let mut worst: Option<(f64, f64, &'static str, Vector3<f64>)> = None;
        for k in 0..n_samples {
            let p = spline.position(k as f64 * LINE_SAMPLE_M);
            let (s, n) = self.project(p.x, p.y, hint);
            hint = Some(s);
            let (w_right, w_left) = self.half_widths(s);
            let (by, side) = if n > 0.0 {
                (n - w_left, "left")
            } else {
                (-n - w_right, "right")
            };
            if by > tolerance && worst.is_none_or(|w| by > w.0) {
                worst = Some((by, s, side, p));
            }
        }
        let Some((by, s, side, p)) = worst else {
            return Ok(());
        };
        let d = |i: usize| (line.x[i] - p.x).hypot(line.y[i] - p.y);
        let i = (0..line.x.len())
            .min_by(|&a, &b| d(a).total_cmp(&d(b)))
            .unwrap_or(0);
        Err(TrackError::LineOutside {
            file: line.name.clone(),
            line: line.lines[i],
            point: i + 1,
            s,
            by,
            side,
        })
    }

    /// Projects a horizontal position onto the spine: returns (s, n) with s in
    /// [0, length) and n the signed horizontal lateral offset (positive left;
    /// on a banked track the distance along the surface is n / cos(banking)). With a
    /// `hint` (the previous s) the search follows the track from there (within
    /// ~150 m), so a track that doubles back on itself is not confused.
    pub fn project(&self, x: f64, y: f64, hint: Option<f64>) -> (f64, f64) {
        let knots = self.x.knots();
        let dist2 = |s: f64| (self.x.eval(s).0 - x).powi(2) + (self.y.eval(s).0 - y).powi(2);
        // Start from the hint (a point moving along the track is within a
        // few metres of its last projection: Newton converges in two or
        // three steps), else from the nearest knot.
        let mut s = match hint {
            Some(h) => h,
            None => *knots
                .iter()
                .min_by(|a, b| dist2(**a).total_cmp(&dist2(**b)))
                .unwrap_or(&knots[0]),
        };
        // Newton on g(s) = (r(s) - p) . r'(s) = 0. The offset comes from the
        // last evaluation: a converged step moves s by < 1e-7 m along the
        // tangent, which changes n only at second order (~1e-14 m), so the
        // spine need not be evaluated again at the final s.
        let (mut px, mut dx, mut py, mut dy) = (0.0, 1.0, 0.0, 0.0);
        let mut converged = false;
        for _ in 0..30 {
            let ddx;
            let ddy;
            (px, dx, ddx) = self.x.eval(s);
            (py, dy, ddy) = self.y.eval(s);
            let g = (px - x) * dx + (py - y) * dy;
            let dg = dx * dx + dy * dy + (px - x) * ddx + (py - y) * ddy;
            let step = if dg > 1e-9 { g / dg } else { g };
            let step = step.clamp(-5.0, 5.0);
            s -= step;
            // Newton converges quadratically here: after a step below 1e-7
            // m the station is off by ~1e-14 m (the curvature times the
            // step's square), so no confirming step is taken.
            if step.abs() < 1e-7 {
                converged = true;
                break;
            }
        }
        let s = s.rem_euclid(self.length());
        if !converged {
            (px, dx, _) = self.x.eval(s);
            (py, dy, _) = self.y.eval(s);
        }
        let norm = dx.hypot(dy);
        let n = ((x - px) * -dy + (y - py) * dx) / norm;
        (s, n)
    }
}
