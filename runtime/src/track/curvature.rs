//! The spine's curvature tabulated on an even grid of stations: what a
//! controller that reads the curvature a dozen times per step (preview,
//! look-ahead windows) needs at the cost of one index and one linear
//! interpolation, instead of two spline evaluations and a square root each
//! (the racing rider's curvature reads were 8 % of a race's run time).

use super::Track;

/// Curvature of a closed spine on an even, periodic grid of stations.
#[derive(Clone, Debug)]
pub struct CurvatureTable {
    /// Curvature at stations `k * ds`, k = 0..n, 1/m.
    kappa: Vec<f64>,
    /// Grid spacing, m (the length divided into whole steps).
    ds: f64,
}

impl CurvatureTable {
    /// Tabulates `track`'s curvature about every `spacing` metres (the
    /// length is divided into whole steps no longer than `spacing`).
    pub fn new(track: &Track, spacing: f64) -> CurvatureTable {
        let l = track.length();
        let n = ((l / spacing).ceil() as usize).max(2);
        let ds = l / n as f64;
        CurvatureTable {
            kappa: (0..n).map(|k| track.curvature(k as f64 * ds)).collect(),
            ds,
        }
    }

    /// Grid spacing, m.
    pub fn spacing(&self) -> f64 {
        self.ds
    }

    /// Curvature at station `s` (any real s, wrapped into the lap), linear
    /// between grid stations, 1/m.
    pub fn at(&self, s: f64) -> f64 {
        let n = self.kappa.len();
        let x = s / self.ds;
        let f = x.floor();
        let i = (f as isize).rem_euclid(n as isize) as usize;
        let w = x - f;
        let j = if i + 1 == n { 0 } else { i + 1 };
        self.kappa[i] + w * (self.kappa[j] - self.kappa[i])
    }
}
