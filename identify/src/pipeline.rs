//! AIM identification from race telemetry (thesis Sec. 4.6, chapters 5-6):
//! data preparation (`identify::prep`), per sample the tyre-load solve and
//! `q_aim` (`identify::aim_loads`, `identify::aim`), the AIM forces and
//! moments in road-patch axes and the coefficients of Eq. 4.50, the riding
//! segments (chi and lean groups, the final AIM criteria) and the fits of
//! Eq. 6.1 and Appendix B with their 95 % bounds.

use std::sync::Arc;

use generated::racebike;
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::aim;
use crate::aim_loads;
use crate::analysis::{self, aim_segment};
use crate::curves::fits;
pub use crate::curves::{C_Y_NOT_IDENTIFIED, CURVES, Curve, EQ_6_1_LEAN_DEG, FitReport, STAND_INS};
use crate::memo::Memo;
use crate::prep::{self, Prepared};
use crate::smooth::savitzky_golay;
use crate::zeros::{self, SensorZeros};
use runtime::bike::Bike;
use runtime::forces::aero;
use runtime::forces::driveline::Driveline;
use telemetry::Telemetry;
use telemetry::logger::LoggerSetup;

/// The identified AIM load of one sample.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AimSample {
    /// Time, s.
    pub t: f64,
    /// Lap.
    pub lap: u32,
    /// Distance ridden (path integral of the reference speed), m.
    pub distance: f64,
    /// Reference speed, m/s.
    pub v: f64,
    /// Its derivative, m/s^2.
    pub a: f64,
    /// Lean angle, deg.
    pub lean_deg: f64,
    /// chi = dphi/dv, rad per m/s.
    pub chi: f64,
    /// Chi group (a, b, c) and lean group (1, 2, 3), e.g. "a1".
    pub group: String,
    /// Inside the final AIM segment ([`analysis::AIM_SEGMENT`]).
    pub aim_segment: bool,
    /// AIM force in road-patch axes (x forward, z road normal), N.
    pub force_p: [f64; 3],
    /// AIM moment about C1 in road-patch axes, N m.
    pub moment_p: [f64; 3],
    /// Coefficients c_D (drag positive), c_Y, c_L (lift up) with A_x = 1 m^2.
    pub c_force: [f64; 3],
    /// Coefficients of the moments (roll, pitch, yaw) with l_ref = wheelbase.
    pub c_moment: [f64; 3],
    /// Dynamic pressure, Pa.
    pub q_dyn: f64,
    /// Wheelbase l_ref, m.
    pub wheelbase: f64,
    /// Rear and front normal loads, N.
    pub fz: (f64, f64),
    /// Rear and front longitudinal tyre forces, N.
    pub fx: (f64, f64),
    /// Rider steering torque, N m.
    pub steer_torque: f64,
}

/// The identification.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Identification {
    /// Per-sample AIM loads.
    pub samples: Vec<AimSample>,
    /// The fits.
    pub fits: Vec<FitReport>,
    /// Sensor zero errors estimated from the data and taken off.
    pub sensor_zeros: SensorZeros,
    /// Times (s) of the samples whose tyre-load solve found no loads (left
    /// out of `samples`; reported, never dropped silently).
    pub load_failures: Vec<f64>,
    /// Times (s) of the samples whose first-pass wheel load passed
    /// [`MAX_WHEEL_LOAD_WEIGHTS`] and was capped there to deflect the tyre:
    /// data the bike cannot have made (reported, never capped silently).
    pub capped_loads: Vec<f64>,
    /// What went into the error budget (`None`: no budget was made).
    pub budget: Option<crate::budget::BudgetSummary>,
    /// The trajectory reconstruction the lap was corrected with (`None`:
    /// the closure route).
    pub reconstruction: Option<crate::reconstruct::Reconstruction>,
    /// Why the reconstruction was refused and the closure route taken,
    /// when it was.
    pub reconstruction_refused: Option<String>,
}

/// The six AIM coefficients of Eq. 4.50, in the order of
/// [`AimSample::c_force`] then [`AimSample::c_moment`].
pub const COEFFICIENTS: [&str; 6] = ["c_D", "c_Y", "c_L", "c_roll", "c_pitch", "c_yaw"];

impl Identification {
    /// What makes this identification no result: no sample in the final
    /// AIM segment, or a drag fit (B.1 against lean, Eq. 6.1 against speed)
    /// that failed or is not determined. Empty when it stands.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.samples.iter().any(|s| s.aim_segment) {
            out.push(format!(
                "no sample lies in the final AIM segment ({})",
                analysis::AIM_SEGMENT
            ));
        }
        for f in self.fits.iter().filter(|f| f.quantity == "c_D") {
            if let Some(why) = &f.failed {
                out.push(format!("the c_D fit of Eq. {} failed: {why}", f.equation));
            }
        }
        out
    }
}

impl AimSample {
    /// The coefficient called `name` (one of [`COEFFICIENTS`]).
    pub fn coefficient(&self, name: &str) -> Option<f64> {
        let k = COEFFICIENTS.iter().position(|c| *c == name)?;
        Some(if k < 3 {
            self.c_force[k]
        } else {
            self.c_moment[k - 3]
        })
    }
}

/// Why telemetry cannot be identified.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// The data preparation failed.
    #[error(transparent)]
    Prep(#[from] prep::PrepError),
    /// The bike's logger constants or drive line cannot be read.
    #[error("{0}")]
    Bike(String),
    /// No representative lap can be made.
    #[error(transparent)]
    Averaging(#[from] crate::representative::AveragingError),
}

/// The AIM load of one sample and what it was formed with.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleLoad {
    /// AIM force and moment.
    pub aim: aim::Aim,
    /// Tyre forces and steering torque of the load solve.
    pub loads: aim_loads::Solved,
    /// Dynamic pressure, Pa.
    pub q_dyn: f64,
    /// Wheelbase l_ref (Eq. 5.11), m.
    pub wheelbase: f64,
}

impl SampleLoad {
    /// Coefficients of Eq. 4.50 (forces, moments).
    pub fn coefficients(&self) -> ([f64; 3], [f64; 3]) {
        aim::coefficients(&self.aim, self.q_dyn.max(1e-9), self.wheelbase)
    }
}

/// The prepared sample with the chassis turned by the sideslip angle
/// `beta` about the vertical (heading = course - beta): the velocity keeps
/// the course, the accelerometer's reading turns with the chassis.
fn with_sideslip(p: &Prepared, beta: f64) -> Prepared {
    let turn = nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, -beta);
    let q = turn * p.state.attitude();
    let mut out = p.clone();
    runtime::integrate::set_attitude(&mut out.state.y, &q);
    let a = turn * Vector3::new(p.zdot[0], p.zdot[1], p.zdot[2]);
    out.zdot[..3].copy_from_slice(a.as_slice());
    out
}

/// Where a sample's two iterations start: the sideslip secant and the
/// tyre-load solve's friction-ellipse factors, taken from the previous
/// sample (both change little in 10 ms).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WarmStart {
    /// Sideslip angle, rad.
    pub sideslip: f64,
    /// Friction-ellipse factors (rear, front); `None`: start from (1, 1).
    pub ellipse: Option<(f64, f64)>,
}

/// AIM load of one prepared sample with the sideslip the telemetry does not
/// measure: the GPS gives the course, not the chassis heading, and the
/// lateral tyre forces depend on the slip angles through it. The sideslip
/// angle is solved (secant method) so that the AIM side force vanishes, the
/// one assumption that closes the lateral balance: the identified side
/// force is zero by construction and reported as such, while roll and yaw
/// moments, lift and drag follow from consistent tyre forces.
pub fn per_sample(bike: &Bike, p: &Prepared) -> Option<SampleLoad> {
    per_sample_from(bike, p, WarmStart::default()).map(|(r, _)| r)
}

/// The per-sample AIM load of [`per_sample`] with its iterations started
/// at `start`, and where the next sample's should start.
pub fn per_sample_from(
    bike: &Bike,
    p: &Prepared,
    start: WarmStart,
) -> Option<(SampleLoad, WarmStart)> {
    let mut ellipse = start.ellipse;
    let mut side = |beta: f64| -> Option<(f64, SampleLoad)> {
        let r = per_sample_at_from(bike, &with_sideslip(p, beta), ellipse)?;
        ellipse = Some(r.loads.ellipse);
        Some((r.aim.force_p.y, r))
    };
    // 0.1 N of side force is ~1e-4 of a coefficient at 30 m/s.
    let tolerance = 0.1;
    let guess = start.sideslip;
    let (mut b0, mut b1) = (guess, guess + 0.002);
    let (mut f0, mut r0) = side(b0)?;
    let done = |r: SampleLoad, beta: f64| {
        let next = WarmStart {
            sideslip: beta,
            ellipse: Some(r.loads.ellipse),
        };
        Some((r, next))
    };
    if f0.abs() < tolerance {
        return done(r0, b0);
    }
    for _ in 0..8 {
        let (f1, r1) = side(b1)?;
        if f1.abs() < tolerance || (f1 - f0).abs() < 1e-12 {
            return done(r1, b1);
        }
        let b2 = (b1 - f1 * (b1 - b0) / (f1 - f0)).clamp(-0.2, 0.2);
        (b0, f0, r0) = (b1, f1, r1);
        b1 = b2;
    }
    done(r0, b0)
}

/// AIM load of one prepared sample as prepared: the AIM load, the solved
/// tyre forces, the dynamic pressure and the wheelbase.
pub fn per_sample_at(bike: &Bike, p: &Prepared) -> Option<SampleLoad> {
    per_sample_at_from(bike, p, None)
}

/// [`per_sample_at`] with the friction-ellipse iteration started at
/// `ellipse` (see [`aim_loads::solve_from`]).
pub fn per_sample_at_from(
    bike: &Bike,
    p: &Prepared,
    ellipse: Option<(f64, f64)>,
) -> Option<SampleLoad> {
    let m = &bike.model;
    let up = Vector3::z();
    let solved = aim_loads::solve_from(bike, &p.state, &p.zdot, &p.inputs, &up, ellipse)?;
    let mut a = [[0.0; 3]; 3];
    racebike::f_AIC(m, &p.state.y, &mut a);
    let a_ic = Matrix3::from_fn(|i, j| a[i][j]);
    let a_ip = aero::patch_axes(&a_ic, &up);
    let r = aim::extract(m, &p.state.y, &solved.q_aim, &a_ip);
    // The air's speed past the bike: C1's velocity less the wind (the
    // bike's parameters give it; calm by default).
    let v = Vector3::new(p.state.z[0], p.state.z[1], p.state.z[2]) - bike.air.wind;
    let q_dyn = 0.5 * bike.air.density() * v.norm_squared();
    // Eq. 5.11: the distance of the contact points.
    let wheelbase = (solved.contacts.1 - solved.contacts.0).norm();
    Some(SampleLoad {
        aim: r,
        loads: solved,
        q_dyn,
        wheelbase,
    })
}

/// The prepared samples of a lap with the sensor zeros estimated and taken
/// off, and what every sample's AIM solve needs besides the bike.
#[derive(Clone, Debug)]
pub struct Preparation {
    /// The prepared samples.
    pub prepared: Vec<Prepared>,
    /// The sensor zeros estimated and taken off.
    pub zeros: SensorZeros,
    /// Distance ridden per sample, m.
    pub distance: Vec<f64>,
    /// chi = dphi/dv per sample, rad per m/s.
    pub chi: Vec<f64>,
    /// The sideslip is solved per sample by the closure (no reconstructed
    /// heading in the telemetry): c_Y is then zero by construction.
    pub sideslip_closure: bool,
    /// What the first pass gave the second: the steering zero's estimate
    /// (before any shift), each sample's vertical tyre loads (rear, front;
    /// N, 0 where the load solve failed) and the times of the samples whose
    /// load was capped ([`Identification::capped_loads`]).
    first_pass: (zeros::Estimate, Vec<(f64, f64)>, Vec<f64>),
    /// The second pass's smoothed channels and closure, for the moved
    /// preparations of [`Self::moved`] to take what they share.
    memo: Arc<Memo>,
}

/// Shifts of the estimated sensor zeros (in their logger units), for the
/// error budget: the zero taken off is the estimate plus this, as if the
/// estimate were off by as much. Zero for the identification itself.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ZeroShift {
    /// Steering angle aSteer, deg.
    pub a_steer: f64,
    /// Vertical accelerometer IMU_AccZ, m/s^2.
    pub imu_acc_z: f64,
}

/// Largest wheel load, in weights of the whole bike, that deflects a tyre
/// in the second preparation pass: peaks of a racebike's wheel loads
/// (full braking with downforce, kerbs) stay below two.
pub const MAX_WHEEL_LOAD_WEIGHTS: f64 = 3.0;

/// Prepares `tel` for the AIM solve (`identify::prep`, two passes for the
/// tyres' deflection) and estimates and takes off the steering angle's and
/// the vertical accelerometer's zeros (each off by `shift`).
pub fn preparation(
    tel: &Telemetry,
    bike: &Bike,
    setup: &LoggerSetup,
    driveline: &Driveline,
    shift: &ZeroShift,
) -> Result<Preparation, IdentifyError> {
    // Two passes: the tyres' radial deflection sets where the closure puts
    // the wheels (8 mm at the rear change the longitudinal force inferred
    // from the drive torque by ~2 %), and it follows from the loads, which
    // follow from the prepared data. The second pass uses the first pass's
    // loads through the tyres' radial stiffness.
    let (first, memo) =
        prep::prepare_with(tel, &bike.model, setup, driveline, &|_| (0.0, 0.0), None)?;
    // The steering angle's zero from the first pass's straights, taken off
    // before the second pass (the closure and the slip angles use it).
    let a_steer = zeros::steering(tel, &first);
    let mut ellipse = None;
    // A wheel load is at most MAX_WHEEL_LOAD_WEIGHTS times the bike's
    // weight where it deflects the tyre: data the bike cannot have made
    // (wheel speeds a third of the lean's and yaw rate's) give the first
    // pass loads of ~1 MN, a deflection of metres and no closure at all.
    let most = MAX_WHEEL_LOAD_WEIGHTS * bike.static_geometry().mass * bike.model.params().g;
    let mut capped = Vec::new();
    let loads: Vec<(f64, f64)> = first
        .iter()
        .map(|p| {
            let s =
                aim_loads::solve_from(bike, &p.state, &p.zdot, &p.inputs, &Vector3::z(), ellipse);
            ellipse = s.as_ref().map(|s| s.ellipse);
            s.map_or((0.0, 0.0), |s| {
                if s.fz.0.max(s.fz.1) > most {
                    capped.push(p.t);
                }
                (s.fz.0.clamp(0.0, most), s.fz.1.clamp(0.0, most))
            })
        })
        .collect();
    let first_pass = (a_steer, loads, capped);
    second_pass(tel, bike, setup, driveline, shift, first_pass, &memo)
}

/// The second pass of [`preparation`] from what the first gave:
/// `first_pass`'s steering zero (moved by `shift`) taken off, the tyres
/// deflected by its loads through `bike`'s radial stiffness; what its
/// inputs share with the preparation `reuse` made is taken from it.
fn second_pass(
    tel: &Telemetry,
    bike: &Bike,
    setup: &LoggerSetup,
    driveline: &Driveline,
    shift: &ZeroShift,
    first_pass: (zeros::Estimate, Vec<(f64, f64)>, Vec<f64>),
    reuse: &Memo,
) -> Result<Preparation, IdentifyError> {
    let mut a_steer = first_pass.0.clone();
    if a_steer.not_estimated.is_none() {
        a_steer.value += shift.a_steer;
    }
    let corrected = zeros::without_steering_zero(tel, &a_steer);
    let tel = &corrected;
    let loads = &first_pass.1;
    let deflection = |i: usize| {
        let (h, v) = loads.get(i).copied().unwrap_or((0.0, 0.0));
        (h / bike.tyre_h.c_z, v / bike.tyre_v.c_z)
    };
    let (mut prepared, memo) =
        prep::prepare_with(tel, &bike.model, setup, driveline, &deflection, Some(reuse))?;
    let sideslip_closure = tel.column("vC1_Fwd").is_none() || tel.column("vC1_Lat").is_none();
    // The vertical accelerometer's zero, from the straights (the
    // reconstruction estimates it with the others and has taken it off).
    let mut imu_acc_z = if sideslip_closure {
        zeros::accelerometer_z(tel, &prepared, &bike.model)
    } else {
        zeros::Estimate::skipped_because(
            "estimated by the trajectory reconstruction and taken off before",
        )
    };
    if imu_acc_z.not_estimated.is_none() {
        imu_acc_z.value += shift.imu_acc_z;
    }
    zeros::take_off_accelerometer_z(&mut prepared, &imu_acc_z);
    let zeros = SensorZeros { a_steer, imu_acc_z };
    // The preparation refuses data shorter than one smoothing window.
    let n = prepared.len();
    let dt = (prepared[n - 1].t - prepared[0].t) / (n - 1) as f64;
    let t: Vec<f64> = prepared.iter().map(|p| p.t).collect();
    let v: Vec<f64> = prepared.iter().map(|p| p.v).collect();
    let lean: Vec<f64> = prepared.iter().map(|p| p.lean).collect();
    let distance = analysis::path_integral(&t, &v);
    // chi = (dphi/dt) / (dv/dt) from the smoothed derivatives.
    let dphi = savitzky_golay(&lean, dt, prep::WINDOW_HALF, 3).d1;
    let chi = prepared
        .iter()
        .zip(&dphi)
        .map(|(p, d)| analysis::chi_of(*d, p.a))
        .collect();
    Ok(Preparation {
        prepared,
        zeros,
        distance,
        chi,
        sideslip_closure,
        first_pass,
        memo: Arc::new(memo),
    })
}

impl Preparation {
    /// `tel` (this preparation's lap, or it with a channel's zero moved)
    /// prepared for `bike` (this one's, or a neighbour) with this
    /// preparation's first pass: its steering zero's estimate (moved by
    /// `shift`) and its tyre loads, which deflect `bike`'s tyres through
    /// their own radial stiffness. Half the work of [`preparation`], for
    /// the error budget and the Monte Carlo: a neighbouring bike's first
    /// pass would move the loads by its parameters' own small share (a
    /// 1.5 kg mass: ~0.07 mm of deflection) and the straights the
    /// steering zero is averaged over only at their edges.
    pub fn moved(
        &self,
        tel: &Telemetry,
        bike: &Bike,
        setup: &LoggerSetup,
        driveline: &Driveline,
        shift: &ZeroShift,
    ) -> Result<Preparation, IdentifyError> {
        second_pass(
            tel,
            bike,
            setup,
            driveline,
            shift,
            self.first_pass.clone(),
            &self.memo,
        )
    }

    /// Times (s) of the samples whose first-pass wheel load was capped
    /// ([`Identification::capped_loads`]).
    pub fn capped_loads(&self) -> &[f64] {
        &self.first_pass.2
    }

    /// Whether sample `i` lies in the final AIM segment.
    pub fn in_aim_segment(&self, i: usize) -> bool {
        let p = &self.prepared[i];
        aim_segment(p.a, p.v, self.chi[i])
    }

    /// The AIM sample of prepared sample `i` from its load.
    fn sample(&self, i: usize, load: &SampleLoad) -> AimSample {
        let p = &self.prepared[i];
        let chi = self.chi[i];
        let (cf, cm) = load.coefficients();
        AimSample {
            t: p.t,
            lap: p.lap,
            distance: self.distance[i],
            v: p.v,
            a: p.a,
            lean_deg: p.lean.to_degrees(),
            chi,
            group: format!(
                "{}{}",
                analysis::chi_group(chi),
                analysis::lean_group(p.lean)
            ),
            aim_segment: self.in_aim_segment(i),
            force_p: load.aim.force_p.into(),
            moment_p: load.aim.moment_p.into(),
            c_force: cf,
            c_moment: cm,
            q_dyn: load.q_dyn,
            wheelbase: load.wheelbase,
            fz: load.loads.fz,
            fx: load.loads.fx,
            steer_torque: load.loads.steer_torque,
        }
    }

    /// One sample's AIM load: with the sideslip closure, or at the
    /// prepared (reconstructed) heading.
    fn solve_one(
        &self,
        bike: &Bike,
        p: &Prepared,
        start: WarmStart,
    ) -> Option<(SampleLoad, WarmStart)> {
        if self.sideslip_closure {
            return per_sample_from(bike, p, start);
        }
        let load = per_sample_at_from(bike, p, start.ellipse)?;
        let next = WarmStart {
            sideslip: 0.0,
            ellipse: Some(load.loads.ellipse),
        };
        Some((load, next))
    }

    /// Every sample's AIM load, each solve warm-started from the one
    /// before: the samples, the times of those whose load solve failed,
    /// and each sample's solution (`None` where it failed).
    pub fn solve(&self, bike: &Bike) -> (Vec<AimSample>, Vec<f64>, Vec<Option<WarmStart>>) {
        let n = self.prepared.len();
        let mut samples = Vec::with_capacity(n);
        let mut load_failures = Vec::new();
        let mut solutions = Vec::with_capacity(n);
        let mut start = WarmStart::default();
        for (i, p) in self.prepared.iter().enumerate() {
            let Some((load, next)) = self.solve_one(bike, p, start) else {
                load_failures.push(p.t);
                solutions.push(None);
                continue;
            };
            start = next;
            solutions.push(Some(next));
            samples.push(self.sample(i, &load));
        }
        (samples, load_failures, solutions)
    }

    /// The AIM samples of the final AIM segment with `bike`, each solve
    /// started from `starts` (another bike's solutions, [`Self::solve`]),
    /// in parallel: a neighbouring bike's segment for the error budget.
    pub fn solve_segment(&self, bike: &Bike, starts: &[Option<WarmStart>]) -> Vec<AimSample> {
        use rayon::prelude::*;
        (0..self.prepared.len())
            .into_par_iter()
            .filter(|&i| self.in_aim_segment(i))
            .filter_map(|i| {
                let start = starts.get(i).copied().flatten()?;
                let (load, _) = self.solve_one(bike, &self.prepared[i], start)?;
                Some(self.sample(i, &load))
            })
            .collect()
    }
}

/// Identifies the AIM loads of `tel`.
pub fn identify(
    tel: &Telemetry,
    bike: &Bike,
    setup: &LoggerSetup,
    driveline: &Driveline,
) -> Result<Identification, IdentifyError> {
    Ok(identify_prepared(tel, bike, setup, driveline, &ZeroShift::default())?.0)
}

/// [`identify`] with the estimated zeros shifted by `shift`, and the
/// preparation and every sample's solution, for the error budget.
pub fn identify_prepared(
    tel: &Telemetry,
    bike: &Bike,
    setup: &LoggerSetup,
    driveline: &Driveline,
    shift: &ZeroShift,
) -> Result<(Identification, Preparation, Vec<Option<WarmStart>>), IdentifyError> {
    let prep = preparation(tel, bike, setup, driveline, shift)?;
    let (samples, load_failures, solutions) = prep.solve(bike);
    let fits = fits(&samples, prep.sideslip_closure);
    let id = Identification {
        samples,
        fits,
        sensor_zeros: prep.zeros.clone(),
        load_failures,
        capped_loads: prep.capped_loads().to_vec(),
        budget: None,
        reconstruction: None,
        reconstruction_refused: None,
    };
    Ok((id, prep, solutions))
}

/// How the lateral balance is closed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// The trajectory reconstruction gives the heading and the sensors'
    /// zeros ([`crate::reconstruct`]); c_Y is identified.
    #[default]
    Reconstruction,
    /// The sideslip is solved per sample so that the side force vanishes
    /// (c_Y = 0 assumed, not reported); the accelerometer's vertical zero
    /// from the straights.
    Closure,
}

/// The identification of a whole log at the analysis rate, as `bike-aim
/// identify` runs it: the trajectory reconstruction over the whole log
/// (with [`Method::Reconstruction`]; data it finds inconsistent fall back
/// to the closure, saying why), the representative lap of the corrected
/// channels, the identification and, with `tolerances`, its error budget
/// (the reconstruction's zeros entering with their own spreads) and, with
/// `monte_carlo` > 0 draws, its Monte Carlo.
pub fn identify_log(
    tel: &Telemetry,
    team: &runtime::team::TeamBike,
    tolerances: Option<&model_spec::tolerances::Tolerances>,
    method: Method,
    monte_carlo: usize,
) -> Result<(Identification, crate::representative::Averaging), IdentifyError> {
    let (setup, driveline) = prep::logger_and_driveline(team).map_err(IdentifyError::Bike)?;
    let (corrected, reconstruction, refused) = match method {
        Method::Closure => (None, None, None),
        Method::Reconstruction => {
            match crate::reconstruct::reconstruct(
                tel,
                &team.bike.model,
                &setup,
                &crate::reconstruct::TUNING,
            ) {
                Ok(r) => (Some(r.apply(tel)), Some(r), None),
                Err(e) => (None, None, Some(e.to_string())),
            }
        }
    };
    let (lap, averaging) =
        crate::representative::representative_lap(corrected.as_ref().unwrap_or(tel))?;
    let mut id = match tolerances {
        Some(t) => {
            let (mut id, prep, solutions) =
                identify_prepared(&lap, &team.bike, &setup, &driveline, &ZeroShift::default())?;
            let summary = crate::budget::budget(
                &lap,
                team,
                t,
                &mut id,
                &prep,
                &solutions,
                reconstruction.as_ref(),
            );
            id.budget = Some(summary);
            if monte_carlo > 0 {
                let mc = crate::budget::monte_carlo(
                    &lap,
                    team,
                    &mut id,
                    &prep,
                    &solutions,
                    monte_carlo,
                    1,
                );
                if let Some(b) = id.budget.as_mut() {
                    b.monte_carlo = mc;
                }
            }
            id
        }
        None => identify(&lap, &team.bike, &setup, &driveline)?,
    };
    id.reconstruction = reconstruction;
    id.reconstruction_refused = refused;
    Ok((id, averaging))
}
