//! The pipeline is not racebike-specific: a cart-pendulum spec goes through
//! the same generator and its mass matrix and gravity forces equal the
//! textbook closed forms; editing a parameter of the racebike spec changes
//! the generated code and the results as it should.

use bike_aim::interpreted::Interpreted;
use proptest::prelude::*;
use runtime::evaluator::Evaluator;

use crate::common::{close, root, spec};

fn cart_pendulum() -> model_spec::Spec {
    model_spec::load(root("tests/models/cart_pendulum.toml")).expect("cart-pendulum spec is valid")
}

proptest! {
    #[test]
    fn cart_pendulum_mass_matrix_is_the_textbook_one(x in -2.0..2.0f64, th in -6.0..6.0f64, xd in -3.0..3.0f64, thd in -8.0..8.0f64) {
        let ev = Interpreted::new(&cart_pendulum());
        let e = ev.evaluate(&[x, th], &[xd, thd]);
        let (mc, mp, l, ip, g) = (2.5, 0.8, 0.4, 0.012, 9.81);
        let m = [[mc + mp, -mp * l * th.cos()], [-mp * l * th.cos(), mp * l * l + ip]];
        close(&e.m.concat(), &m.concat(), 1e-14, "M");
        close(&e.q_grav, &[0.0, -mp * g * l * th.sin()], 1e-13, "q_grav");
        // Lagrange: q_app = -dM/dt zdot-free terms: the cart row gets -m l sin(theta) thetadot^2.
        close(&e.q_app, &[-mp * l * th.sin() * thd * thd, 0.0], 1e-13, "q_app");
        let bob = e.points[0].1;
        close(&bob, &[x - l * th.sin(), 0.0, -l * th.cos()], 1e-14, "bob");
    }
}

#[test]
fn editing_the_chassis_mass_changes_code_and_results() {
    let text = generated::RACEBIKE_SPEC.replace("m_C = \"180 kg\"", "m_C = \"200 kg\"");
    assert_ne!(text, generated::RACEBIKE_SPEC);
    let heavy = model_spec::parse(&text, "heavier.toml").unwrap();
    let base = spec();
    let y = base.static_pose();
    let z = vec![0.0; 11];
    let e = Interpreted::new(&heavy).evaluate(&y, &z);
    assert_eq!(e.m[0][0], 244.0);
    let e0 = Interpreted::new(&base).evaluate(&y, &z);
    // Gravity on the heave row scales with the total mass.
    close(&[e.q_grav[2]], &[-244.0 * 9.81], 1e-14, "q_grav heave");
    assert!(
        (e.m[4][4] - e0.m[4][4]).abs() > 1.0,
        "pitch inertia must grow with the chassis mass"
    );
    let code = codegen::generate(&heavy, "heavier.toml").rust();
    assert!(
        code.contains("m_C: 200f64"),
        "the default parameter in the generated code follows the spec"
    );
    assert!(!codegen::generate(&base, "x").rust().contains("m_C: 200f64"));
}

#[test]
fn editing_the_swingarm_length_moves_the_rear_axle() {
    let text = generated::RACEBIKE_SPEC.replace("x_S12 = \"-0.570 m\"", "x_S12 = \"-600 mm\"");
    let long = model_spec::parse(&text, "long.toml").unwrap();
    let y = long.static_pose();
    let e = Interpreted::new(&long).evaluate(&y, &[0.0; 11]);
    let h1 = e.points.iter().find(|p| p.0 == "H1").unwrap().1;
    let a = (-12.0f64).to_radians();
    close(&h1, &[-0.6 * a.cos(), 0.0, 0.6 * a.sin()], 1e-15, "H1");
}
