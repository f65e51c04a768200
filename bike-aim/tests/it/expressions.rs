//! Parameter expressions, axes and inertia frames set by parameters (issue
//! 14, item 1), each against an independent route: the generated programs
//! expand a derived parameter into the graph of its base parameters, the
//! reference composes the chain with nalgebra from the values model-spec
//! evaluates; the racebike's derived trail against the trail its kinematics
//! put on the road.

use bike_aim::interpreted::Interpreted;
use proptest::prelude::*;
use runtime::evaluator::Evaluator;

use crate::common::{close, root};

fn expressions() -> model_spec::Spec {
    model_spec::load(root("tests/models/expressions.toml")).expect("the expressions spec is valid")
}

fn value(spec: &model_spec::Spec, name: &str) -> f64 {
    spec.params[spec.param_index(name).unwrap()].value
}

/// M, the forces and the points of the interpreted programs against the
/// reference at (y, z).
fn matches_reference(ev: &Interpreted, spec: &model_spec::Spec, y: &[f64], z: &[f64]) {
    let e = ev.evaluate(y, z);
    let d = reference::dynamics(spec, y, z);
    let n = spec.n_z();
    let m_ref: Vec<f64> = (0..n * n).map(|k| d.m[(k / n, k % n)]).collect();
    close(&e.m.concat(), &m_ref, 1e-13, "M");
    close(&e.q_app, d.q_app.as_slice(), 1e-12, "q_app");
    close(&e.q_gyro, d.q_gyro.as_slice(), 1e-12, "q_gyro");
    close(&e.q_grav, d.q_grav.as_slice(), 1e-13, "q_grav");
    for (i, (name, r, _)) in e.points.iter().enumerate() {
        let r_ref = reference::point_position(spec, y, i);
        close(r, r_ref.as_slice(), 1e-14, name);
    }
}

#[test]
fn derived_values_are_evaluated_in_si() {
    let spec = expressions();
    let lambda = 18f64.to_radians();
    assert_eq!(value(&spec, "minus_l_arm"), -0.4);
    assert_eq!(value(&spec, "head_x"), 1.02 + 0.08 * lambda.cos());
    assert_eq!(value(&spec, "rail_slope"), 0.1f64.atan2(1.0));
    assert_eq!(
        value(&spec, "I_arm_xx"),
        0.8 * 0.4f64.powi(2) / 12.0 + 0.012
    );
    let p = &spec.params[spec.param_index("tilt").unwrap()];
    assert!(p.is_derived());
    assert_eq!(p.dim, model_spec::units::Dim::ANGLE);
    assert!(spec.warnings.is_empty(), "{:?}", spec.warnings);
    // The axes: unit vectors of the directions the parameters give.
    let rail = spec.joint_axis(&spec.joints[0]);
    close(
        &rail,
        &[1.0 / 1.01f64.sqrt(), 0.0, 0.1 / 1.01f64.sqrt()],
        1e-15,
        "rail",
    );
    let head = spec.joint_axis(&spec.joints[1]);
    close(
        &head,
        &[lambda.sin(), 0.0, lambda.cos()],
        1e-15,
        "head axis",
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn expressions_spec_matches_the_reference(
        x in -2.0..2.0f64, d in -6.0..6.0f64, ph in -6.0..6.0f64,
        xd in -3.0..3.0f64, dd in -8.0..8.0f64, phd in -8.0..8.0f64,
    ) {
        let spec = expressions();
        matches_reference(&Interpreted::new(&spec), &spec, &[x, d, ph], &[xd, dd, phd]);
    }
}

#[test]
fn derived_parameters_follow_a_changed_base_parameter() {
    // The programs are generated once; only base values change, as the
    // generated `Params` of a compiled model would. The reference gets a
    // spec whose base values are edited and re-derived by model-spec.
    let spec = expressions();
    let ev = Interpreted::new(&spec)
        .with_base_values(&[("lambda", 0.5), ("l_arm", 0.55), ("rail_rise", -0.3)])
        .unwrap();
    let mut edited = spec.clone();
    for (n, v) in [("lambda", 0.5), ("l_arm", 0.55), ("rail_rise", -0.3)] {
        let i = edited.param_index(n).unwrap();
        edited.params[i].value = v;
    }
    edited.rederive();
    assert_eq!(value(&edited, "minus_l_arm"), -0.55);
    let (y, z) = ([0.3, -0.7, 1.9], [0.4, 2.0, -1.5]);
    matches_reference(&ev, &edited, &y, &z);
    // ... and the results did change with the base values.
    let before = Interpreted::new(&spec).evaluate(&y, &z);
    assert!((ev.evaluate(&y, &z).m[1][1] - before.m[1][1]).abs() > 1e-3);
    let err = Interpreted::new(&spec)
        .with_base_values(&[("head_x", 1.0)])
        .unwrap_err();
    assert!(err.contains("derived"), "{err}");
}

#[test]
fn an_inertia_frame_turns_the_tensor_into_body_axes() {
    // A body on a world revolute joint about (1, 0, 1)/sqrt(2) with its
    // tensor diag(I1, I1, I3) given in axes turned by beta about y: in body
    // axes T_xx = c^2 I1 + s^2 I3, T_zz = s^2 I1 + c^2 I3 and
    // T_xz = s c (I3 - I1), so M = (T_xx + 2 T_xz + T_zz)/2, the closed
    // form (the sign of T_xz tells A T A^T from A^T T A).
    let src = r#"
[model]
name = "turned"
gravity = "g"
[parameters]
g = "9.81 m/s^2"
m = "2 kg"
I_xx = "0.3 kg m^2"
I_zz = "0.1 kg m^2"
beta = "25 deg"
[[body]]
id = "B"
mass = "m"
cog = [0, 0, 0]
inertia = [["I_xx", 0, 0], [0, "I_xx", 0], [0, 0, "I_zz"]]
inertia_frame = [{ axis = "y", angle = "beta" }]
[[joint]]
name = "pin"
type = "revolute"
parent = "world"
child = "B"
axis = [1, 0, 1]
coordinate = "q"
rate = "qd"
"#;
    let spec = model_spec::parse(src, "turned.toml").unwrap();
    let e = Interpreted::new(&spec).evaluate(&[0.7], &[0.0]);
    let b = 25f64.to_radians();
    let (s, c, i1, i3) = (b.sin(), b.cos(), 0.3, 0.1);
    close(
        &[e.m[0][0]],
        &[(i1 + i3 + 2.0 * s * c * (i3 - i1)) / 2.0],
        1e-15,
        "M",
    );
}

#[test]
fn unused_base_parameters_are_warned_about_with_their_place() {
    let text = std::fs::read_to_string(root("tests/models/expressions.toml"))
        .unwrap()
        .replace(
            "g = \"9.81 m/s^2\"",
            "g = \"9.81 m/s^2\"\nforgotten = \"3 m\"",
        );
    let spec = model_spec::parse(&text, "expressions.toml").unwrap();
    assert_eq!(spec.warnings.len(), 1);
    let w = &spec.warnings[0];
    assert_eq!(&text[w.span.clone()], "forgotten");
    let line = model_spec::WarningReport::one_line(w, "expressions.toml", &text);
    assert_eq!(
        line,
        "expressions.toml:14:1: parameter `forgotten` is not used by the model"
    );
    // The shipped racebike has none.
    assert!(crate::common::spec().warnings.is_empty());
}

/// The racebike's trail as its kinematics put it on the road: the front
/// contact of the upright unloaded tyre (its lowest point, `r_V` below the
/// axle along the chassis z) against the steering axis' intersection with
/// that road plane, at zero fork travel and steer, the chassis level.
fn kinematic_trail(spec: &model_spec::Spec) -> f64 {
    let mut y = spec.static_pose();
    y[spec
        .coordinate_names()
        .iter()
        .position(|n| n == "s_G")
        .unwrap()] = 0.0;
    let point = |name: &str| {
        let i = spec.point_index(name).unwrap();
        reference::point_position(spec, &y, i)
    };
    let (c2, v1) = (point("C2"), point("V1"));
    let r_v = value(spec, "r_V");
    let road_z = v1[2] - r_v;
    let kappa = value(spec, "kappa");
    // The steering axis through C2: e_z(L) = R_y(kappa) e_z in chassis axes.
    let (dx, dz) = (kappa.sin(), kappa.cos());
    let t = (road_z - c2[2]) / dz;
    let axis_at_road = c2[0] + t * dx;
    axis_at_road - v1[0]
}

#[test]
fn the_racebike_trail_is_the_trail_on_the_road() {
    let spec = crate::common::spec();
    let trail = value(&spec, "trail_F");
    close(&[trail], &[kinematic_trail(&spec)], 1e-14, "trail");
    assert!((trail - 0.0661).abs() < 1e-4, "{trail}");
    // The compiled model's derived methods agree with model-spec.
    let p = generated::racebike::Params::default();
    assert_eq!(p.r_H(), 0.215 + 0.114);
    assert_eq!(p.trail_F(), trail);
    assert_eq!(
        generated::racebike::Params::DERIVED_NAMES,
        ["r_H", "r_V", "epsilon_F", "trail_F"]
    );
}

#[test]
fn more_rake_at_the_same_trail_is_an_edit_of_the_spec_alone() {
    // What the spec's comment suggests: trail given, fork offset derived.
    let text = generated::RACEBIKE_SPEC
        .replace(
            "x_G13 = \"0.050 m\"",
            "x_G13 = \"r_V*sin(epsilon_F) - trail_F*cos(epsilon_F)\"",
        )
        .replace(
            "trail_F = \"(r_V*sin(epsilon_F) - x_G13)/cos(epsilon_F)\"",
            "trail_F = \"80 mm\"",
        );
    for rake in ["-22 deg", "-25 deg", "-19.5 deg"] {
        let edited = text.replace("kappa = \"-22 deg\"", &format!("kappa = \"{rake}\""));
        let spec = model_spec::parse(&edited, "raked.toml").unwrap();
        close(&[kinematic_trail(&spec)], &[0.08], 1e-14, rake);
        assert!(spec.warnings.is_empty(), "{rake}: {:?}", spec.warnings);
    }
}
