//! The bike's static geometry, computed at start-up from the generated
//! functions at the spec's static pose (never copied from MODEL.md into
//! Rust): mass, wheelbase, CoG height, load split and swingarm length. A
//! spec edit moves them with it.

use generated::racebike::{self, Model};

/// Geometry of the static pose (MODEL.md's sanity figures for the shipped
/// spec: 224 kg, wheelbase 1.3755 m, CoG 0.595 m above the rear contact
/// plane, 48.6 % of the weight on the front, swingarm 0.570 m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticGeometry {
    /// Total mass, kg.
    pub mass: f64,
    /// Wheelbase `l_ref = |r_V4 - r_H4|` (Eq. 5.11), m.
    pub wheelbase: f64,
    /// Combined CoG above the rear tyre's contact plane, m.
    pub cog_height: f64,
    /// Share of the weight on the front wheel (CoG ahead of the rear
    /// contact over the contacts' horizontal distance).
    pub front_share: f64,
    /// Swingarm pivot (C1, the chassis origin) to rear axle (H1), m.
    pub swingarm_length: f64,
}

impl StaticGeometry {
    /// The geometry of `m` at its static pose, on a level road.
    pub fn of(m: &Model) -> StaticGeometry {
        let y = m.static_pose();
        let up = [0.0, 0.0, 1.0];
        let (mut h4, mut v4) = ([0.0; 3], [0.0; 3]);
        racebike::f_rH4I(m, &y, &up, &[0.0], &mut h4);
        racebike::f_rV4I(m, &y, &up, &[0.0], &mut v4);
        let masses = m.body_masses();
        let mass: f64 = masses.iter().sum();
        let mut cog = [0.0; 3];
        for (f, mb) in racebike::COG_POSITIONS.iter().zip(masses) {
            let mut r = [0.0; 3];
            f(m, &y, &mut r);
            for k in 0..3 {
                cog[k] += mb * r[k] / mass;
            }
        }
        let point = |name: &str| {
            let i = racebike::POINT_NAMES
                .iter()
                .position(|n| *n == name)
                .unwrap_or_else(|| panic!("the racebike spec names point {name}"));
            let mut r = [0.0; 3];
            racebike::POINT_POSITIONS[i](m, &y, &mut r);
            r
        };
        let dist = |a: [f64; 3], b: [f64; 3]| {
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        StaticGeometry {
            mass,
            wheelbase: dist(v4, h4),
            cog_height: cog[2] - h4[2],
            front_share: (cog[0] - h4[0]) / (v4[0] - h4[0]),
            swingarm_length: dist(point("H1"), point("C1")),
        }
    }
}
