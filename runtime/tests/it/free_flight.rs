//! Free flight: no gravity, no forces, large spin rates. Kinetic energy and
//! linear momentum are invariants of the exact motion; RK4 with a step well
//! below the fastest gyroscopic period must keep them to ~1e-10 over a second.

use generated::racebike::Model;
use runtime::integrate::{State, kinetic_energy, linear_momentum, rk4_step};

#[test]
fn free_flight_conserves_energy_and_momentum() {
    let m = Model::default();
    let mut y = [0.0; 12];
    y[3] = 1.0;
    y[7] = (-12.0f64).to_radians();
    // Tumbling chassis, swinging swingarm, steering and fork in motion, wheels at ~75 km/h.
    let z = [
        30.0, 2.0, -1.0, 2.0, -1.5, 3.0, 1.0, -2.0, 0.3, 100.0, 100.0,
    ];
    let mut s = State { y, z };
    let (t0, p0) = (kinetic_energy(&m, &s), linear_momentum(&m, &s));
    let h = 2e-5;
    let steps = 50_000;
    let mut worst = 0.0f64;
    for k in 0..steps {
        s = rk4_step(&m, &s, h, k as f64 * h).expect("free flight stays finite");
        if k % 1000 == 999 {
            worst = worst.max(((kinetic_energy(&m, &s) - t0) / t0).abs());
        }
    }
    let (t1, p1) = (kinetic_energy(&m, &s), linear_momentum(&m, &s));
    let pn = (p0[0] * p0[0] + p0[1] * p0[1] + p0[2] * p0[2]).sqrt();
    let dp = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2) + (p1[2] - p0[2]).powi(2)).sqrt();
    eprintln!(
        "free flight 1 s: worst relative energy drift {worst:e}, momentum drift {:e}",
        dp / pn
    );
    assert!(
        worst < 1e-10,
        "relative energy drift {worst:e} (T0 = {t0} J, T1 = {t1} J)"
    );
    assert!(dp / pn < 1e-10, "relative momentum drift {:e}", dp / pn);
    // The motion really happened: the joints moved and the chassis turned.
    assert!((s.y[9] - y[9]).abs() > 1e-3 && (s.y[3] - 1.0).abs() > 1e-3);
}
