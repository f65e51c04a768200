//! Model data preparation (thesis Sec. 5.3, Fig. 5.7): from logged channels
//! to the model's y, z and zdot per sample.
//!
//! - Frame: the road's own. The closure puts both tyres on a level plane,
//!   so the attitude is the chassis's relative to the road and "up" is the
//!   road normal; the accelerometer's specific force then carries gravity's
//!   share along a slope by itself, and no road grade is needed (a race on
//!   Sepang with +-5 m of elevation, grades to 1.7 %, identifies the same
//!   upright drag as the level one: `tests/it/identify.rs`). The vertical
//!   curvature of crests and dips (v^2 kappa, ~0.1 m/s^2 there) is measured
//!   as acceleration like any other; only the accelerometer zero estimate
//!   needs a level circuit (`identify::zeros`). Banking is not covered:
//!   aLean is taken as the lean to the road normal.
//! - Orientation: `A_IC = R_z(psi) R_y(theta) R_x(phi)` (MODEL.md) with the
//!   measured lean aLean as phi, the GPS course (direction of motion) as
//!   psi, and the pitch theta from the kinematic closure.
//! - Kinematic closure: with lean, steer and both suspension strokes
//!   measured, pitch and C1 height are the two unknowns that put both
//!   (undeformed) tyre contacts H4 and V4 on the road; Newton's method on the
//!   generated contact points, warm-started from the previous sample.
//! - Position: the GPS antenna is the IMU point, 0.1 m above C1; C1 follows
//!   with the orientation.
//! - Velocities: C1 moves along the course at the speed the trajectory
//!   reconstruction gives (`vC1_Fwd`, `vC1_Lat`: the chassis then heads
//!   the sideslip away from the course), or without it at the front wheel
//!   speed vWhF (the reference speed of MODEL.md); its vertical speed from
//!   the closure; chassis rates are the IMU's; joint rates and all second
//!   derivatives by zero-phase Savitzky-Golay differentiation
//!   (`identify::smooth`, window 0.25 s, cubic: see [`WINDOW_HALF`]); wheel
//!   spins from cWheelFn/cWheelRn.
//! - Acceleration of C1: from the accelerometer (specific force plus
//!   gravity), moved from the IMU to C1 with the chassis rates and their
//!   derivative; differentiating positions twice would amplify GPS noise a
//!   thousandfold.
//! - Drive and brake torques: crank torque MRiderTrq through the measured
//!   overall ratio (nEngine720 / cWheelRn) with the slipper clutch and the
//!   efficiency; brake line pressures through the brake gains.

use generated::racebike::{self, Model, N_Y, N_Z};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::memo::{Memo, Recall};
use runtime::forces::driveline::Driveline;
use runtime::forces::internal::Inputs;
use runtime::integrate::State;
use telemetry::Telemetry;
use telemetry::gps::Reference;
use telemetry::logger::LoggerSetup;

/// Half-width of the smoothing window, samples (0.25 s windows at 100 Hz):
/// short against the ~1 s of a lean change, long enough to take the
/// sensors' white noise down by ~5x on first and ~40x on second derivatives
/// against plain differences.
pub const WINDOW_HALF: usize = 12;

/// The logger's constants (shock ratio, swingarm extension and length) and
/// the drive line of `team`'s force-element file, as the preparation uses
/// them. The GPS reference is not needed (positions are taken about the
/// first fix), so any will do.
pub fn logger_and_driveline(
    team: &runtime::team::TeamBike,
) -> Result<(LoggerSetup, Driveline), String> {
    let origin = Reference {
        lat: 0.0,
        lon: 0.0,
        alt: 0.0,
    };
    let setup = LoggerSetup::from_file(&team.forces, team.bike.swingarm_length(), origin)
        .map_err(|e| e.to_string())?;
    let driveline = Driveline::from_file(&team.forces).map_err(|e| e.to_string())?;
    Ok((setup, driveline))
}

/// Channels the preparation needs.
pub const REQUIRED: [&str; 24] = [
    "Time",
    "NLap",
    "NTime",
    "vWhF",
    "vWhR",
    "aLean",
    "cWheelFn",
    "cWheelRn",
    "xSuspF",
    "xSuspR",
    "nEngine720",
    "MRiderTrq",
    "pBrakeF",
    "pBrakeR",
    "aSteer",
    "GPS_Latitude",
    "GPS_Longitude",
    "GPS_Altitude",
    "IMU_AccX",
    "IMU_AccY",
    "IMU_AccZ",
    "IMU_RateX",
    "IMU_RateY",
    "IMU_RateZ",
];

/// What each required channel is needed for, as a refusal tells the user.
pub const NEEDED_FOR: [(&str, &str); 24] = [
    ("Time", "the time base of every derivative"),
    ("NLap", "the laps averaged into the representative lap"),
    ("NTime", "the lap times that choose the laps to average"),
    ("vWhF", "the speed (front wheel) and the front tyre's slip"),
    ("vWhR", "the rear tyre's slip"),
    ("aLean", "the chassis' roll"),
    (
        "cWheelFn",
        "the front wheel's spin (gyroscopic and inertia loads)",
    ),
    (
        "cWheelRn",
        "the rear wheel's spin (gyroscopic and inertia loads, drive slip)",
    ),
    ("xSuspF", "the fork's stroke (pitch, wheel loads)"),
    ("xSuspR", "the swingarm's angle (pitch, wheel loads)"),
    (
        "nEngine720",
        "the engine's spin (its gyroscopic and inertia loads)",
    ),
    ("MRiderTrq", "the drive torque at the rear wheel"),
    ("pBrakeF", "the front brake's torque"),
    ("pBrakeR", "the rear brake's torque"),
    ("aSteer", "the front assembly's pose"),
    ("GPS_Latitude", "the trajectory and its course"),
    ("GPS_Longitude", "the trajectory and its course"),
    ("GPS_Altitude", "the road's slope"),
    ("IMU_AccX", "the chassis' acceleration"),
    ("IMU_AccY", "the chassis' acceleration"),
    ("IMU_AccZ", "the chassis' acceleration and the sensor zero"),
    ("IMU_RateX", "the chassis' angular velocity"),
    ("IMU_RateY", "the chassis' angular velocity"),
    ("IMU_RateZ", "the chassis' angular velocity"),
];

/// One prepared sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Prepared {
    /// Time, s.
    pub t: f64,
    /// Lap number.
    pub lap: u32,
    /// Time in the lap, s.
    pub lap_time: f64,
    /// The model state.
    pub state: State,
    /// Its acceleration.
    pub zdot: [f64; N_Z],
    /// Drive and brake torques (steering torque unknown: zero).
    pub inputs: Inputs,
    /// Reference speed vWhF, m/s.
    pub v: f64,
    /// Its time derivative (smoothed), m/s^2.
    pub a: f64,
    /// Lean angle, rad.
    pub lean: f64,
}

impl Prepared {
    /// An exact sample as the identification sees it: a known state, its
    /// acceleration, the drive and brake torques, the steering torque
    /// unknown (zero), the speed of C1 as the reference speed. For checks
    /// that leave the data preparation out (the simulator's truth).
    pub fn exact(
        t: f64,
        lap: u32,
        lap_time: f64,
        state: State,
        zdot: [f64; N_Z],
        inputs: Inputs,
    ) -> Prepared {
        Prepared {
            t,
            lap,
            lap_time,
            v: state.z[0].hypot(state.z[1]),
            state,
            zdot,
            inputs: Inputs {
                steer_torque: 0.0,
                ..inputs
            },
            a: 0.0,
            lean: 0.0,
        }
    }
}

/// Why the data cannot be prepared.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PrepError {
    /// A channel the preparation needs is absent (the reader checks this first).
    #[error("channel {0} is missing")]
    Missing(String),
    /// Fewer samples than one smoothing window: nothing can be differentiated.
    #[error(
        "the telemetry has {samples} samples; the preparation needs at least {needed} (one smoothing window)"
    )]
    TooShort {
        /// Samples given.
        samples: usize,
        /// Samples needed.
        needed: usize,
    },
    /// The closure found no pitch that puts both tyres on the road.
    #[error(
        "sample {row} (t = {t} s): no pitch puts both tyres on the road (kinematic closure failed)"
    )]
    Closure {
        /// Sample index.
        row: usize,
        /// Time, s.
        t: f64,
    },
}

/// The state with C1 at the origin's height `z_c`, Euler angles and joints.
fn posed(z_c: f64, lean: f64, pitch: f64, yaw: f64, joints: [f64; 3]) -> [f64; N_Y] {
    let q = UnitQuaternion::from_euler_angles(lean, pitch, yaw);
    let mut y = [0.0; N_Y];
    y[2] = z_c;
    runtime::integrate::set_attitude(&mut y, &q);
    y[7..10].copy_from_slice(&joints);
    y
}

/// Heights of the undeformed contacts H4 and V4 above the level road.
fn contact_heights(m: &Model, y: &[f64; N_Y]) -> [f64; 2] {
    let n = [0.0, 0.0, 1.0];
    let (mut h, mut v) = ([0.0; 3], [0.0; 3]);
    racebike::f_rH4I(m, y, &n, &[0.0], &mut h);
    racebike::f_rV4I(m, y, &n, &[0.0], &mut v);
    [h[2], v[2]]
}

/// Kinematic closure: pitch and C1 height that put both tyres on the road
/// with radial deflections `deflection` (rear, front; the undeformed
/// contacts then lie that far below the road), from the guess `(pitch, z_c)`.
pub fn closure(
    m: &Model,
    lean: f64,
    joints: [f64; 3],
    deflection: (f64, f64),
    guess: (f64, f64),
) -> Option<(f64, f64)> {
    let (mut th, mut zc) = guess;
    let heights = |zc: f64, th: f64| {
        let r = contact_heights(m, &posed(zc, lean, th, 0.0, joints));
        [r[0] + deflection.0, r[1] + deflection.1]
    };
    for _ in 0..20 {
        let r = heights(zc, th);
        if r[0].abs().max(r[1].abs()) < 1e-12 {
            return Some((th, zc));
        }
        let e = 1e-7;
        let (rt, rz) = (heights(zc, th + e), heights(zc + e, th));
        let j = nalgebra::Matrix2::new(
            (rt[0] - r[0]) / e,
            (rz[0] - r[0]) / e,
            (rt[1] - r[1]) / e,
            (rz[1] - r[1]) / e,
        );
        let d = j.lu().solve(&nalgebra::Vector2::new(-r[0], -r[1]))?;
        th += d[0];
        zc += d[1];
        if !(th.is_finite() && zc.is_finite()) {
            return None;
        }
    }
    let r = heights(zc, th);
    (r[0].abs().max(r[1].abs()) < 1e-9).then_some((th, zc))
}

/// Unwraps an angle sequence (no jumps of more than pi between samples).
pub(crate) fn unwrap(a: &mut [f64]) {
    for i in 1..a.len() {
        let d = a[i] - a[i - 1];
        a[i] -= (d / std::f64::consts::TAU).round() * std::f64::consts::TAU;
    }
}

/// Prepares every sample of `tel` (channels in the logger units of Table 5.1)
/// with undeformed tyres.
pub fn prepare(
    tel: &Telemetry,
    m: &Model,
    setup: &LoggerSetup,
    driveline: &Driveline,
) -> Result<Vec<Prepared>, PrepError> {
    Ok(prepare_with(tel, m, setup, driveline, &|_| (0.0, 0.0), None)?.0)
}

/// [`prepare`] with the tyres' radial deflections (rear, front) of each
/// sample, m: the closure puts the deflected contacts on the road. Its
/// smoothed channels and closure are taken from `reuse` (a neighbouring
/// preparation's) where their inputs are the same, and returned with the
/// prepared samples for the next one ([`crate::memo`]).
pub fn prepare_with(
    tel: &Telemetry,
    m: &Model,
    setup: &LoggerSetup,
    driveline: &Driveline,
    deflection: &dyn Fn(usize) -> (f64, f64),
    reuse: Option<&Memo>,
) -> Result<(Vec<Prepared>, Memo), PrepError> {
    let mut recall = Recall::new(reuse);
    let col = |n: &str| {
        tel.column(n)
            .map(|c| c.to_vec())
            .ok_or_else(|| PrepError::Missing(n.into()))
    };
    let t = col("Time")?;
    let n = t.len();
    if n < 2 * WINDOW_HALF + 1 {
        return Err(PrepError::TooShort {
            samples: n,
            needed: 2 * WINDOW_HALF + 1,
        });
    }
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    let deg = |x: Vec<f64>| x.iter().map(|v| v.to_radians()).collect::<Vec<_>>();
    let lean = deg(col("aLean")?);
    let steer = deg(col("aSteer")?);
    let s_g: Vec<f64> = col("xSuspF")?.iter().map(|x| x / 1e3).collect();
    let theta_s: Vec<f64> = col("xSuspR")?
        .iter()
        .map(|x| setup.swingarm_angle(*x))
        .collect();
    let v: Vec<f64> = col("vWhF")?.iter().map(|x| x / 3.6).collect();
    let spin = |name: &str| -> Result<Vec<f64>, PrepError> {
        Ok(col(name)?
            .iter()
            .map(|x| x * std::f64::consts::TAU)
            .collect())
    };
    let (om_v, om_h) = (spin("cWheelFn")?, spin("cWheelRn")?);
    // GPS to local metres about the first fix; the course from the smoothed track.
    let (lat, lon) = (col("GPS_Latitude")?, col("GPS_Longitude")?);
    let reference = Reference {
        lat: lat[0],
        lon: lon[0],
        alt: 0.0,
    };
    let (gx, gy): (Vec<f64>, Vec<f64>) = lat
        .iter()
        .zip(&lon)
        .map(|(a, b)| {
            let p = reference.to_local(*a, *b, 0.0);
            (p.0, p.1)
        })
        .unzip();
    let (sx, sy) = (
        recall.smoothed(&gx, dt, 4 * WINDOW_HALF, 2),
        recall.smoothed(&gy, dt, 4 * WINDOW_HALF, 2),
    );
    let mut course: Vec<f64> = (0..n).map(|i| sy.out.d1[i].atan2(sx.out.d1[i])).collect();
    unwrap(&mut course);
    // C1's horizontal velocity along and across the heading, when the
    // trajectory reconstruction gave it (`identify::reconstruct`): the
    // chassis is turned from the course by the sideslip, and C1 moves at
    // that speed along the course. Without it the speed is the front
    // wheel's and the sideslip is left to the AIM solve's closure.
    let reconstructed = match (tel.column("vC1_Fwd"), tel.column("vC1_Lat")) {
        (Some(f), Some(l)) => Some((f, l)),
        _ => None,
    };
    let rates: Vec<Vec<f64>> = ["IMU_RateX", "IMU_RateY", "IMU_RateZ"]
        .iter()
        .map(|c| col(c).map(deg))
        .collect::<Result<_, _>>()?;
    let acc: Vec<Vec<f64>> = ["IMU_AccX", "IMU_AccY", "IMU_AccZ"]
        .iter()
        .map(|c| col(c))
        .collect::<Result<_, _>>()?;
    // Joint angles, wheel spins and chassis rates, smoothed (the same
    // window for all).
    let mut sg = |x: &[f64]| recall.smoothed(x, dt, WINDOW_HALF, 3);
    let smoothed: Vec<_> = [&theta_s, &steer, &s_g, &v, &om_v, &om_h]
        .into_iter()
        .chain(&rates)
        .map(|x| sg(x))
        .collect();
    let [ts, td, tg, sv, sw_v, sw_h, rx, ry, rz] =
        [0, 1, 2, 3, 4, 5, 6, 7, 8].map(|k| &smoothed[k].out);
    let srates = [rx, ry, rz];
    // Closure per sample, warm-started.
    let p = m.params();
    let r_imu = Vector3::new(0.0, 0.0, p.z_C1IMU);
    let input: Vec<f64> = (0..n)
        .flat_map(|i| {
            let d = deflection(i);
            [lean[i], theta_s[i], steer[i], s_g[i], d.0, d.1]
        })
        .collect();
    let solved = recall.closure(m, input, || {
        let mut guess = (0.0, 0.44);
        let mut pitch = vec![0.0; n];
        let mut z_c = vec![0.0; n];
        for i in 0..n {
            let joints = [theta_s[i], steer[i], s_g[i]];
            let d = deflection(i);
            let (th, zc) = closure(m, lean[i], joints, d, guess)
                .or_else(|| closure(m, lean[i], joints, d, (0.0, 0.44)))
                .ok_or(PrepError::Closure { row: i, t: t[i] })?;
            pitch[i] = th;
            z_c[i] = zc;
            guess = (th, zc);
        }
        Ok((pitch, z_c))
    })?;
    let (pitch, z_c) = (&solved.pitch, &solved.z_c);
    let sz = recall.smoothed(z_c, dt, WINDOW_HALF, 3);
    let sz = &sz.out;
    let (laps, lap_t) = (col("NLap")?, col("NTime")?);
    let crank = col("MRiderTrq")?;
    let engine = col("nEngine720")?;
    let (pf, pr) = (col("pBrakeF")?, col("pBrakeR")?);
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        // Coordinates as measured; only their derivatives are smoothed.
        let joints = [theta_s[i], steer[i], s_g[i]];
        let (speed, sideslip) = match reconstructed {
            Some((f, l)) => (f[i].hypot(l[i]), l[i].atan2(f[i])),
            None => (v[i], 0.0),
        };
        let mut y = posed(z_c[i], lean[i], pitch[i], course[i] - sideslip, joints);
        let mut a = [[0.0; 3]; 3];
        racebike::f_AIC(m, &y, &mut a);
        let a_ic = Matrix3::from_fn(|r, c| a[r][c]);
        let lever = a_ic * r_imu;
        y[0] = gx[i] - lever.x;
        y[1] = gy[i] - lever.y;
        let w_c = Vector3::new(rates[0][i], rates[1][i], rates[2][i]);
        let wd_c = Vector3::new(srates[0].d1[i], srates[1].d1[i], srates[2].d1[i]);
        let (w_i, wd_i) = (a_ic * w_c, a_ic * wd_c);
        let heading = Vector3::new(course[i].cos(), course[i].sin(), 0.0);
        let vel = heading * speed + Vector3::new(0.0, 0.0, sz.d1[i]);
        let mut z = [0.0; N_Z];
        z[..3].copy_from_slice(vel.as_slice());
        z[3..6].copy_from_slice(w_c.as_slice());
        (z[6], z[7], z[8]) = (ts.d1[i], td.d1[i], tg.d1[i]);
        (z[9], z[10]) = (om_v[i], om_h[i]);
        // Acceleration of C1 from the accelerometer at the IMU point.
        let f = Vector3::new(acc[0][i], acc[1][i], acc[2][i]);
        let a_imu = a_ic * f + Vector3::new(0.0, 0.0, -p.g);
        let a_c1 = a_imu - wd_i.cross(&lever) - w_i.cross(&w_i.cross(&lever));
        let mut zd = [0.0; N_Z];
        zd[..3].copy_from_slice(a_c1.as_slice());
        zd[3..6].copy_from_slice(wd_c.as_slice());
        (zd[6], zd[7], zd[8]) = (ts.d2[i], td.d2[i], tg.d2[i]);
        (zd[9], zd[10]) = (sw_v.d1[i], sw_h.d1[i]);
        // Drive torque: crank torque through the measured overall ratio.
        let n_eng = engine[i] * std::f64::consts::TAU / 60.0;
        let ratio = if om_h[i].abs() > 1.0 {
            n_eng / om_h[i]
        } else {
            0.0
        };
        let drive = crank[i].max(-driveline.slipper_torque) * ratio * driveline.efficiency;
        let (bf, br) = driveline.brake_torques(pf[i] * 1e5, pr[i] * 1e5);
        out.push(Prepared {
            t: t[i],
            lap: laps[i] as u32,
            lap_time: lap_t[i],
            state: State { y, z },
            zdot: zd,
            inputs: Inputs {
                drive_torque: drive,
                brake_front: bf,
                brake_rear: br,
                steer_torque: 0.0,
            },
            v: sv.value[i],
            a: sv.d1[i],
            lean: lean[i],
        });
    }
    Ok((out, recall.own))
}
