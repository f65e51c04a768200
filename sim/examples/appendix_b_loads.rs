//! What Appendix B's six AIM fits do to the bike when applied literally as
//! aerodynamic loads (issue 3 asks for the option and for this answer):
//! per speed, the largest steady-turn lateral acceleration and lean of the
//! full model (`sim::trim`, continuation in 0.25 m/s^2 steps) with the
//! default pure aerodynamics and with Appendix B, and the loads at C1 that
//! Appendix B puts on the bike at 45 deg of lean.
//!
//! Run: `cargo run --release -p sim --example appendix_b_loads`

use runtime::bike::Bike;
use runtime::forces::aero::{self, AeroCoefficients};

fn main() {
    let default = Bike::default_racebike();
    let mut appendix = Bike::default_racebike();
    appendix.aero = AeroCoefficients::AppendixB;
    let rho = default.air.density();
    println!("speed  | default: a_y max, lean | Appendix B: a_y max, lean");
    for v in [20.0, 30.0, 40.0, 50.0, 60.0, 70.0] {
        let limit = |bike: &Bike| {
            let curvatures: Vec<f64> = (1..=60).map(|k| 0.25 * k as f64 / (v * v)).collect();
            let trims = sim::trim::turns(bike, v, &curvatures);
            trims
                .last()
                .map(|t| (v * t.yaw_rate.abs(), t.lean.to_degrees()))
        };
        let show = |x: Option<(f64, f64)>| {
            x.map_or("no straight-running trim".to_string(), |(a, l)| {
                format!("{a:5.2} m/s^2, {l:5.1} deg")
            })
        };
        println!(
            "{v:4.0} m/s | {:26} | {}",
            show(limit(&default)),
            show(limit(&appendix))
        );
    }
    // The loads themselves at 50 m/s and 45 deg of lean (A_x = 1 m^2, l_ref = 1.3755 m).
    let (v, phi) = (50.0, 45f64.to_radians());
    let q = 0.5 * rho * v * v;
    for (name, c) in [("default", &default.aero), ("Appendix B", &appendix.aero)] {
        let (f, m) = aero::coefficients(c, v, phi);
        println!(
            "{name:10} at 50 m/s, 45 deg: drag {:6.0} N, side {:6.0} N, lift {:6.0} N, roll {:6.0} N m, pitch {:6.0} N m, yaw {:6.0} N m",
            q * f[0],
            q * f[1],
            q * f[2],
            q * 1.3755 * m[0],
            q * 1.3755 * m[1],
            q * 1.3755 * m[2]
        );
    }
}
