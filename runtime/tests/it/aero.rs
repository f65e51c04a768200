//! Aerodynamic force element: air density, upstream flow and flow angles
//! (Eqs. 3.26-3.30), the default coefficient curves' calibration points, the
//! top speed they imply with a Moto2 engine, and the generalized force.

use nalgebra::{Matrix3, Rotation3, Vector3};
use runtime::forces::aero::{self, AeroCoefficients, Air, DefaultAero};

#[test]
fn standard_air_has_the_thesis_density() {
    assert!(
        (Air::standard().density() - 1.225).abs() < 5e-4,
        "Sec. 3.2.2: 1.225 kg/m^3"
    );
    let hot = Air {
        temperature: 308.15,
        pressure: 95_000.0,
        wind: Vector3::zeros(),
    };
    assert!((hot.density() - 95_000.0 / (287.05 * 308.15)).abs() < 1e-12);
}

#[test]
fn upstream_flow_and_angles() {
    let air = Air::standard();
    let level = Matrix3::identity();
    let up = aero::upstream(&level, &Vector3::new(50.0, 0.0, 0.0), &air);
    assert_eq!(up.v_us, Vector3::new(-50.0, 0.0, 0.0));
    assert_eq!((up.v_inf, up.alpha, up.beta), (50.0, 0.0, 0.0));
    // Wind from the left (blowing towards -y): the flow arrives from the left side.
    let windy = Air {
        wind: Vector3::new(0.0, -10.0, 0.0),
        ..air
    };
    let up = aero::upstream(&level, &Vector3::new(50.0, 0.0, 0.0), &windy);
    assert!((up.beta - (-10.0f64).atan2(50.0)).abs() < 1e-15);
    assert!((up.v_inf - 2600f64.sqrt()).abs() < 1e-12);
    // Nose pitched down by 0.05 rad (positive pitch about y): the flow comes from above.
    let pitched = *Rotation3::from_euler_angles(0.0, 0.05, 0.0).matrix();
    let up = aero::upstream(&pitched, &Vector3::new(50.0, 0.0, 0.0), &air);
    assert!((up.alpha - 0.05).abs() < 1e-12, "alpha {}", up.alpha);
    // Eq. 3.28 reconstructs the flow vector from (v_inf, alpha, beta).
    let r = up.v_inf
        * Vector3::new(
            -up.alpha.cos() * up.beta.cos(),
            up.beta.sin(),
            -up.alpha.sin() * up.beta.cos(),
        );
    assert!((r - up.v_us).norm() < 1e-12);
}

#[test]
fn default_drag_area_has_its_calibration_points() {
    let c = AeroCoefficients::Default(DefaultAero::default());
    let cd = |v: f64, phi: f64| aero::coefficients(&c, v, phi).0[0];
    assert!((cd(30.0, 0.0) - 0.50).abs() < 1e-12);
    assert!((cd(82.0, 0.0) - 0.30).abs() < 1e-12);
    assert!(
        cd(82.0, 0.0) < 0.3727,
        "below the thesis's small-lean minimum at top speed"
    );
    assert!(
        (cd(50.0, 1.0) / cd(50.0, 0.0) - aero::cd_b1(1.0) / aero::cd_b1(0.0)).abs() < 1e-12,
        "lean shape of Eq. B.1"
    );
    let cl = aero::coefficients(&c, 60.0, 0.0).0[2];
    assert!((0.05..0.2).contains(&cl), "lift area of order 0.1 m^2");
}

#[test]
fn default_drag_lets_a_moto2_engine_reach_the_table_5_1_top_speed() {
    // 140 bhp at the crank, ~90 % through chain and gearbox, rolling resistance ~1.5 % of the weight.
    let c = AeroCoefficients::Default(DefaultAero::default());
    let rho = Air::standard().density();
    let p_wheel = 140.0 * 745.7 * 0.9;
    let resist = |v: f64| {
        0.5 * rho * aero::coefficients(&c, v, 0.0).0[0] * v * v * v + 0.015 * 224.0 * 9.81 * v
    };
    let (mut lo, mut hi) = (30.0, 120.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if resist(mid) > p_wheel {
            hi = mid
        } else {
            lo = mid
        }
    }
    let v_top = lo * 3.6;
    assert!(
        (270.0..300.0).contains(&v_top),
        "top speed {v_top} km/h (Table 5.1: 282 km/h)"
    );
}

#[test]
fn drag_opposes_motion_and_the_generalized_force_does_its_work() {
    let c = AeroCoefficients::Default(DefaultAero::default());
    let air = Air::standard();
    let a_ic = *Rotation3::from_euler_angles(0.7, 0.02, 0.4).matrix();
    let v = a_ic * Vector3::new(60.0, 0.5, -0.3);
    let n = Vector3::z();
    let l = aero::load(&c, &air, &a_ic, &v, &n, 0.7, 1.3755);
    assert!(l.force_i.dot(&v) < 0.0, "drag takes power out");
    assert!((l.q_dyn - 0.5 * air.density() * v.norm_squared()).abs() < 1e-9);
    let q = aero::generalized(&l);
    let omega_c = Vector3::new(0.3, -0.1, 0.5);
    let z = [
        v.x, v.y, v.z, omega_c.x, omega_c.y, omega_c.z, 0.2, 0.1, 0.05, 180.0, 175.0,
    ];
    let p_q: f64 = q.iter().zip(&z).map(|(a, b)| a * b).sum();
    let p_f = l.force_i.dot(&v) + l.moment_c.dot(&omega_c);
    assert!((p_q - p_f).abs() < 1e-9 * p_f.abs());
    // The patch axes keep the road normal as z and the chassis heading in the x-z plane.
    let a_ip = aero::patch_axes(&a_ic, &n);
    assert!((a_ip.column(2) - n).norm() < 1e-15);
    assert!(a_ip.column(1).dot(&a_ic.column(0)).abs() < 1e-12);
}

/// The load's dynamic pressure from `|w - v|` against the upstream flow
/// rotated into chassis axes (`upstream`, Eq. 3.27), with wind, and the
/// lean from the patch axes' two columns against the whole rotated axis:
/// the shortcuts the hot path takes give the long way's numbers.
#[test]
fn the_load_takes_the_upstream_speed_and_lean_the_long_way_gives() {
    let c = AeroCoefficients::Default(DefaultAero::default());
    let air = Air {
        wind: Vector3::new(3.0, -7.0, 0.4),
        ..Air::standard()
    };
    let n = Vector3::new(0.05, -0.12, 1.0).normalize();
    for (roll, pitch, yaw) in [(0.7, 0.02, 0.4), (-0.9, -0.05, 2.8), (0.1, 0.3, -1.2)] {
        let a_ic = *Rotation3::from_euler_angles(roll, pitch, yaw).matrix();
        let v = a_ic * Vector3::new(55.0, 1.5, -0.3);
        let up = aero::upstream(&a_ic, &v, &air);
        let l = aero::load(&c, &air, &a_ic, &v, &n, 0.3, 1.3755);
        let q_long = 0.5 * air.density() * up.v_inf * up.v_inf;
        assert!(
            (l.q_dyn - q_long).abs() < 1e-12 * q_long,
            "{} {q_long}",
            l.q_dyn
        );
        let e_z = aero::patch_axes(&a_ic, &n).transpose() * a_ic.column(2);
        let lean = runtime::bike::lean_angle(&a_ic, &n);
        assert!((lean - (-e_z.y).atan2(e_z.z)).abs() < 1e-15, "{lean}");
        // And the lean is the roll's, less the road's own tilt (about 0.12 rad here).
        assert!((lean - roll).abs() < 0.2, "{lean} against {roll}");
    }
}

#[test]
fn the_parameter_file_holds_the_defaults() {
    let text =
        std::fs::read_to_string(crate::common::root("model-spec/racebike-forces.toml")).unwrap();
    let f = model_spec::paramfile::ParamFile::parse(&text, "racebike-forces.toml").unwrap();
    assert_eq!(DefaultAero::from_file(&f).unwrap(), DefaultAero::default());
    let air = Air {
        temperature: f.get("air_temperature", "K").unwrap(),
        pressure: f.get("air_pressure", "Pa").unwrap(),
        wind: Vector3::zeros(),
    };
    // The default race's air (Catalunya race day), not the standard atmosphere.
    assert!(air.temperature > Air::standard().temperature);
    assert!((air.density() - 1.1595).abs() < 1e-3, "{}", air.density());
    assert!(
        f.params.iter().all(|p| !p.source.is_empty()),
        "every default states where it comes from"
    );
}
