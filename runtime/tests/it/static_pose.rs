//! The static-pose sanity figures of MODEL.md: mass, axle positions,
//! wheelbase, trail, front contact height, combined CoG and load split.

use generated::racebike::{self, Model};
use runtime::evaluator::{Compiled, Evaluator};

use crate::common::spec;

#[test]
fn static_pose_matches_the_model_reading() {
    let spec = spec();
    let y = spec.static_pose();
    let e = Compiled::default().evaluate(&y, &[0.0; 11]);
    assert_eq!(e.m[0][0], 224.0);
    let point = |n: &str| e.points.iter().find(|p| p.0 == n).unwrap().1;
    let (h1, v1) = (point("H1"), point("V1"));
    let near =
        |a: f64, b: f64, tol: f64, what: &str| assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
    near(h1[0], -0.5575, 5e-5, "rear axle x");
    near(h1[2], -0.1185, 5e-5, "rear axle z");
    near(v1[0], 0.8180, 5e-5, "front axle x");
    near(v1[2], -0.1456, 5e-5, "front axle z");
    near(v1[0] - h1[0], 1.3755, 5e-5, "axle-to-axle");

    let m = Model::default();
    let yy: [f64; 12] = y.clone().try_into().unwrap();
    let n = [0.0, 0.0, 1.0];
    let (mut h4, mut v4) = ([0.0; 3], [0.0; 3]);
    racebike::f_rH4I(&m, &yy, &n, &[0.0], &mut h4);
    racebike::f_rV4I(&m, &yy, &n, &[0.0], &mut v4);
    near(h4[2], -0.4475, 5e-5, "rear contact plane below C1");
    near(v4[2] - h4[2], 0.0049, 5e-5, "front contact higher");
    // Trail: where the steering axis meets the rear contact plane, ahead of the front contact.
    let mut c2 = [0.0; 3];
    racebike::f_rC2I(&m, &yy, &mut c2);
    let kappa = (-22.0f64).to_radians();
    let (ax, az) = (kappa.sin(), kappa.cos());
    let t = (h4[2] - c2[2]) / az;
    let trail = c2[0] + t * ax - v4[0];
    near(trail, 0.068, 5e-4, "trail");
    // Combined CoG and static load on the front wheel.
    let mass: Vec<f64> = spec.bodies.iter().map(|b| spec.value(b.mass)).collect();
    let total: f64 = mass.iter().sum();
    let cog = |k: usize| {
        e.r_cog
            .iter()
            .zip(&mass)
            .map(|(r, m)| r[k] * m)
            .sum::<f64>()
            / total
    };
    near(
        cog(2) - h4[2],
        0.595,
        1e-3,
        "CoG height above rear contact plane",
    );
    let front = (cog(0) - h4[0]) / (v4[0] - h4[0]);
    near(front, 0.486, 1e-3, "front load share");
    // The wheelbase of Eq. 5.11.
    let lref = ((v4[0] - h4[0]).powi(2) + (v4[2] - h4[2]).powi(2)).sqrt();
    near(lref, 1.3755, 1e-4, "l_ref");
}

#[test]
fn static_geometry_is_computed_from_the_generated_tables() {
    // MODEL.md's figures, which the lap plan used to copy as literals.
    let g = runtime::geometry::StaticGeometry::of(&Model::default());
    let spec = spec();
    assert_eq!(g.mass, spec.total_mass());
    assert!((g.wheelbase - 1.3755).abs() < 1e-4, "{}", g.wheelbase);
    assert!((g.cog_height - 0.595).abs() < 1e-3, "{}", g.cog_height);
    assert!((g.front_share - 0.486).abs() < 1e-3, "{}", g.front_share);
    assert!(
        (g.swingarm_length - 0.570).abs() < 1e-12,
        "{}",
        g.swingarm_length
    );
    // The generated static pose is the spec's.
    assert_eq!(Model::default().static_pose().to_vec(), spec.static_pose());
    // A spec edit moves the geometry with it: a longer swingarm, a longer wheelbase.
    let mut p = generated::racebike::Params::default();
    p.x_S12 -= 0.05;
    let longer = runtime::geometry::StaticGeometry::of(&Model::new(p).unwrap());
    assert!((longer.swingarm_length - 0.620).abs() < 1e-12);
    assert!(
        longer.wheelbase > g.wheelbase + 0.04,
        "{}",
        longer.wheelbase
    );
    assert!(longer.front_share > g.front_share);
}
