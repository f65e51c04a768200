//! What the race logger records at one instant: the channels of Table 5.1,
//! GPS and the IMU (0.1 m above C1, chassis axes), computed from the model
//! state, its acceleration and the rider's controls. Sensor noise,
//! quantisation and offsets are applied on top by the caller
//! (`race::output`). The logger's constants are `telemetry::logger`.

use generated::racebike::{self, Model, N_Y, N_Z};
use nalgebra::{Matrix3, Vector3};

use runtime::bike::{Loads, lean_angle};
use runtime::forces::driveline::Driveline;
use runtime::integrate::State;
use telemetry::logger::LoggerSetup;

/// Rider controls and lap bookkeeping of the instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Controls {
    /// Race time, s.
    pub time: f64,
    /// Time since the lap started, s.
    pub lap_time: f64,
    /// Lap number (1-based).
    pub lap: u32,
    /// Engaged gear (1-6).
    pub gear: usize,
    /// Throttle 0..1.
    pub throttle: f64,
    /// Front brake line pressure, Pa.
    pub p_brake_front: f64,
    /// Rear brake line pressure, Pa.
    pub p_brake_rear: f64,
    /// Track section id.
    pub section: u32,
}

/// One logged sample, in the units of Table 5.1 (and deg, m, m/s^2, deg/s).
pub type Sample = Vec<(&'static str, f64)>;

/// Acceleration of the IMU point (inertial axes) by a central difference of
/// its generated velocity along the state derivative.
fn imu_acceleration(m: &Model, s: &State, ydot: &[f64; N_Y], zdot: &[f64; N_Z]) -> Vector3<f64> {
    let h = 1e-6;
    let at = |sign: f64| {
        let y: [f64; N_Y] = std::array::from_fn(|i| s.y[i] + sign * h * ydot[i]);
        let z: [f64; N_Z] = std::array::from_fn(|i| s.z[i] + sign * h * zdot[i]);
        let mut v = [0.0; 3];
        racebike::f_vIMUI(m, &y, &z, &mut v);
        Vector3::from(v)
    };
    (at(1.0) - at(-1.0)) / (2.0 * h)
}

/// The logger's channels for state `s` with acceleration `zdot`.
pub fn sample(
    m: &Model,
    d: &Driveline,
    setup: &LoggerSetup,
    s: &State,
    zdot: &[f64; N_Z],
    loads: &Loads,
    c: &Controls,
) -> Sample {
    let mut ydot = [0.0; N_Y];
    racebike::ydot(m, &s.y, &s.z, &mut ydot);
    let mut a = [[0.0; 3]; 3];
    racebike::f_AIC(m, &s.y, &mut a);
    let a_ic = Matrix3::from_fn(|i, j| a[i][j]);
    let n = loads.contact_h.axes[2];
    let (h, v) = (&loads.contact_h, &loads.contact_v);
    let rev = std::f64::consts::TAU;
    let engine = d.engine_speed(h.omega, c.gear.clamp(1, 6));
    let crank = d.crank_torque(engine, c.throttle);
    let g = m.params().g;
    // Specific force (what an accelerometer reads) in chassis axes.
    let f = a_ic.transpose() * (imu_acceleration(m, s, &ydot, zdot) - Vector3::new(0.0, 0.0, -g));
    let mut imu_pos = [0.0; 3];
    racebike::f_rIMUI(m, &s.y, &mut imu_pos);
    let (lat, lon, alt) = setup.gps.to_geo(imu_pos[0], imu_pos[1], imu_pos[2]);
    let stroke_r = (s.y[7] - setup.theta_s_ext) * setup.swingarm_length / setup.rear_shock_ratio;
    vec![
        ("Time", c.time),
        ("NTime", c.lap_time),
        ("NLap", c.lap as f64),
        ("vWhF", v.omega * v.r_e * 3.6),
        ("vWhR", h.omega * h.r_e * 3.6),
        ("aLean", lean_angle(&a_ic, &n).to_degrees()),
        ("cWheelFn", v.omega / rev),
        ("cWheelRn", h.omega / rev),
        ("xSuspF", s.y[9] * 1e3),
        ("xSuspR", stroke_r * 1e3),
        ("TPMS_FrontPres", setup.tpms.0 / 1e5),
        ("TPMS_RearPres", setup.tpms.1 / 1e5),
        ("TEng", setup.coolant - 273.15),
        ("nEngine720", engine * 60.0 / rev),
        ("MRiderTrq", crank),
        ("rThrottle1", c.throttle * 100.0),
        ("pBrakeF", c.p_brake_front / 1e5),
        ("pBrakeR", c.p_brake_rear / 1e5),
        ("aSteer", s.y[8].to_degrees()),
        ("X2_Pub_LastID", c.section as f64),
        ("GPS_Latitude", lat),
        ("GPS_Longitude", lon),
        ("GPS_Altitude", alt),
        ("IMU_AccX", f.x),
        ("IMU_AccY", f.y),
        ("IMU_AccZ", f.z),
        ("IMU_RateX", s.z[3].to_degrees()),
        ("IMU_RateY", s.z[4].to_degrees()),
        ("IMU_RateZ", s.z[5].to_degrees()),
    ]
}
