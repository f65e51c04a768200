//! A circuit as a road surface for the tyre contacts: the patch under a
//! horizontal position is the plane through the track surface point at its
//! projection (s, n), normal to the banked binormal of the tripod.

use std::cell::Cell;

use nalgebra::Vector3;

use super::Track;
use crate::bike::Road;

/// The road surface of a track. Projections start from the last one found,
/// so evaluating along a trajectory is cheap.
#[derive(Debug)]
pub struct TrackRoad<'a> {
    /// The circuit.
    pub track: &'a Track,
    hint: Cell<Option<f64>>,
}

impl<'a> TrackRoad<'a> {
    /// The road of `track`.
    pub fn new(track: &'a Track) -> Self {
        TrackRoad {
            track,
            hint: Cell::new(None),
        }
    }

    /// Track coordinates (s, n) of a horizontal position.
    pub fn locate(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, n) = self.track.project(x, y, self.hint.get());
        self.hint.set(Some(s));
        (s, n)
    }
}

impl Road for TrackRoad<'_> {
    fn patch(&self, x: f64, y: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (s, n) = self.locate(x, y);
        let a = self.track.tripod(s);
        let normal = a.column(2).into_owned();
        // n is the horizontal offset; along the banked surface the lateral
        // axis also climbs, so scale it to reach the point above (x, y).
        let lateral = a.column(1).into_owned();
        let horizontal = lateral.x.hypot(lateral.y);
        (self.track.position(s) + lateral * (n / horizontal), normal)
    }
}
