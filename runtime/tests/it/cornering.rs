//! Steady cornering: the trim of the full model on a circle leans as
//! Eq. 1.1 (tan phi = a_y / g) plus the toroidal tyres' geometry predict:
//! the contact moves towards the inside of the crown, so the bike leans
//! further by asin(rho sin phi' / (h - rho)) (Cossalter, ch. 4).

use runtime::bike::Bike;
use runtime::trim;

#[test]
fn steady_turns_lean_as_eq_1_1_and_tyre_geometry_predict() {
    let bike = Bike::default_racebike();
    let g = bike.model.params().g;
    // Crown radius weighted by the static load split, CoG height of MODEL.md.
    let p = bike.model.params();
    let rho = 0.514 * p.rho_H + 0.486 * p.rho_V;
    let h = 0.595;
    for (v, r) in [(20.0, 50.0), (30.0, 100.0), (40.0, 150.0)] {
        let t = trim::steady_turn(&bike, v, r).expect("a steady turn exists below the grip limit");
        assert!(t.residual < 1e-8, "trim residual {}", t.residual);
        let speed = t.state.z[0].hypot(t.state.z[1]);
        assert!(
            (t.yaw_rate - speed / r).abs() < 1e-12,
            "steady turn of radius {r}"
        );
        let ideal = (v * v / (g * r)).atan();
        let predicted = ideal + (rho * ideal.sin() / (h - rho)).asin();
        let lean = -t.lean; // a left turn leans left (negative)
        assert!(lean > ideal, "the tyre width adds lean");
        assert!(
            (lean - predicted).abs() < 1.5f64.to_radians(),
            "v {v} R {r}: lean {:.2} deg, predicted {:.2} deg",
            lean.to_degrees(),
            predicted.to_degrees()
        );
        // A rider holds it with a modest steering torque.
        assert!(
            t.inputs.steer_torque.abs() < 40.0,
            "steering torque {}",
            t.inputs.steer_torque
        );
    }
}
