//! Logged channels from the model state: the accelerometer reads +g at rest
//! and the longitudinal deceleration when coasting, wheel speeds follow the
//! rolling speed, every channel of Table 5.1 is present and plausible.

use runtime::bike::{Bike, FlatRoad};
use runtime::forces::driveline::Driveline;
use runtime::forces::internal::Inputs;
use runtime::integrate::{rk4_step_with, zdot};
use sim::sensors::{self as logger, Controls};
use telemetry::channels;
use telemetry::gps::Reference;
use telemetry::logger::LoggerSetup;

#[test]
fn logged_channels_follow_the_state() {
    let bike = Bike::default_racebike();
    let f =
        model_spec::paramfile::ParamFile::parse(runtime::bike::FORCES_FILE, "racebike-forces.toml")
            .unwrap();
    let d = Driveline::from_file(&f).unwrap();
    let setup = LoggerSetup::from_file(
        &f,
        bike.swingarm_length(),
        Reference {
            lat: 2.7606,
            lon: 101.738,
            alt: 10.0,
        },
    )
    .unwrap();
    let u = Inputs::default();
    for v in [0.0, 50.0] {
        let mut s = sim::stability::upright(&bike, v);
        // At standstill the slip-damped wheel spin is the stiffest mode
        // (dF_x F_z / v_reg against I / r^2: ~8000 1/s), so RK4 needs h < 0.35 ms.
        let h = if v == 0.0 { 1e-4 } else { 5e-4 };
        for k in 0..(3.0 / h) as usize {
            s = rk4_step_with(&bike.model, &s, h, k as f64 * h, &mut |_, st| {
                bike.loads(st, &u, &FlatRoad).q
            })
            .unwrap();
        }
        let l = bike.loads(&s, &u, &FlatRoad);
        let zd = zdot(&bike.model, &s, &l.q, 0.0).unwrap();
        let c = Controls {
            time: 12.5,
            lap_time: 2.5,
            lap: 3,
            gear: 4,
            throttle: 0.0,
            section: 21,
            ..Default::default()
        };
        let sample = logger::sample(&bike.model, &d, &setup, &s, &zd, &l, &c);
        let get = |n: &str| {
            sample
                .iter()
                .find(|(k, _)| *k == n)
                .unwrap_or_else(|| panic!("{n} logged"))
                .1
        };
        for ch in channels::all() {
            let x = get(ch.name);
            assert!(
                (ch.min..=ch.max).contains(&x),
                "{} = {x} outside {}..{}",
                ch.name,
                ch.min,
                ch.max
            );
        }
        let speed = s.z[0];
        assert!(
            (get("vWhF") / 3.6 - speed).abs() < 0.01 * speed.max(1.0),
            "front wheel speed {} km/h at {speed} m/s",
            get("vWhF")
        );
        assert!((get("xSuspF") - s.y[9] * 1e3).abs() < 1e-12);
        // The accelerometer reads the C1 acceleration minus gravity in chassis
        // axes (the IMU's 0.1 m lever adds only rotational terms, ~0 here).
        let mut a = [[0.0; 3]; 3];
        generated::racebike::f_AIC(&bike.model, &s.y, &mut a);
        let a_ic = nalgebra::Matrix3::from_fn(|i, j| a[i][j]);
        let want = a_ic.transpose() * nalgebra::Vector3::new(zd[0], zd[1], zd[2] + 9.81);
        let got = nalgebra::Vector3::new(get("IMU_AccX"), get("IMU_AccY"), get("IMU_AccZ"));
        assert!((got - want).norm() < 0.05, "v {v}: IMU {got:?} vs {want:?}");
        assert!(got.z > 9.0, "gravity dominates the vertical reading");
        if v > 0.0 {
            assert!(got.x < -0.5, "coasting reads a deceleration: {}", got.x);
        }
        assert_eq!(get("NLap"), 3.0);
        // Engine speed follows the rear wheel through the gear.
        let omega_h = get("cWheelRn") * std::f64::consts::TAU;
        assert!(
            (get("nEngine720") - omega_h * d.ratios[3] * 60.0 / std::f64::consts::TAU).abs() < 1e-9
        );
    }
}
