//! Drive line: the Moto2 engine's power and rev limit, gearing against the
//! top speed of Table 5.1, engine braking and brake gains.

use runtime::forces::driveline::{Driveline, interpolate};

fn driveline() -> Driveline {
    let f =
        model_spec::paramfile::ParamFile::parse(runtime::bike::FORCES_FILE, "racebike-forces.toml")
            .unwrap();
    Driveline::from_file(&f).unwrap()
}

const RPM: f64 = std::f64::consts::PI / 30.0;

#[test]
fn engine_is_a_140_bhp_moto2_engine() {
    let d = driveline();
    let (peak_p, at) = (2000..15000)
        .map(|r| (d.crank_torque(r as f64 * RPM, 1.0) * r as f64 * RPM, r))
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
    let bhp = peak_p / 745.7;
    assert!((130.0..150.0).contains(&bhp), "peak {bhp} bhp at {at} rpm");
    let peak_t = (2000..15000)
        .map(|r| d.crank_torque(r as f64 * RPM, 1.0))
        .fold(0.0, f64::max);
    assert!((peak_t - 82.0).abs() < 1.0, "Table 5.1: 81.9 N m");
    // Fuel cut above the limiter, engine braking at closed throttle.
    assert_eq!(
        d.crank_torque(15000.0 * RPM, 1.0),
        interpolate(&d.torque_closed, 15000.0 * RPM)
    );
    assert!((d.crank_torque(14800.0 * RPM, 0.0) + 27.0).abs() < 1e-9);
    assert_eq!(d.crank_torque(8000.0 * RPM, 0.5), 0.5 * (70.0 - 16.0));
}

#[test]
fn gearing_reaches_the_table_5_1_top_speed_at_the_limiter() {
    let d = driveline();
    let r_e = 0.325;
    let v_top = d.rev_limit / d.ratios[5] * r_e * 3.6;
    assert!(
        (290.0..310.0).contains(&v_top),
        "top gear at the limiter: {v_top} km/h"
    );
    let v_first = d.rev_limit / d.ratios[0] * r_e * 3.6;
    assert!(
        (120.0..160.0).contains(&v_first),
        "first gear: {v_first} km/h"
    );
    // Best gear rises with speed and never over-revs.
    let mut last = 1;
    for v in (5..81).map(|v| v as f64) {
        let g = d.best_gear(v / r_e);
        assert!(
            g >= last && d.engine_speed(v / r_e, g) <= d.rev_limit + 1e-9,
            "{v} m/s: gear {g} after {last}"
        );
        last = g;
    }
    assert_eq!(last, 6);
}

#[test]
fn brakes_follow_line_pressure() {
    let d = driveline();
    let (f, r) = d.brake_torques(16.0e5, 30.0e5);
    assert!((f - 16.0 * 48.0).abs() < 1e-9 && (r - 30.0 * 5.0).abs() < 1e-9);
    assert_eq!(
        d.brake_torques(-0.4e5, -0.6e5),
        (0.0, 0.0),
        "sensor offsets below zero brake nothing"
    );
}
