//! AIM identification from race telemetry (thesis Sec. 4.6, chapters 5-6):
//! data preparation (`identify::prep`), per sample the tyre-load solve and
//! `q_aim` (`identify::aim_loads`, `identify::aim`), the AIM forces and
//! moments in road-patch axes and the coefficients of Eq. 4.50, the riding
//! segments (chi and lean groups, the final AIM criteria) and the fits of
//! Eq. 6.1 and Appendix B with their 95 % bounds.

use generated::racebike;
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::aim;
use crate::aim_loads;
use crate::analysis::{self, aim_segment};
use crate::fit::{self, Form};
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

/// One fitted curve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitReport {
    /// Quantity fitted (c_D, c_Y, c_L, c_roll, c_pitch, c_yaw).
    pub quantity: String,
    /// Against (lean angle in rad, or speed in m/s).
    pub against: String,
    /// Equation of the thesis.
    pub equation: String,
    /// Formula.
    pub form: String,
    /// Coefficient names and values.
    pub coefficients: Vec<(String, f64)>,
    /// 95 % bounds of each coefficient.
    pub bounds: Vec<(f64, f64)>,
    /// Coefficient of determination.
    pub r2: f64,
    /// Samples used.
    pub samples: usize,
    /// Segment definition.
    pub segment: String,
    /// Why the fit failed, when it did (the data do not determine the form).
    pub failed: Option<String>,
    /// The fitted curve with its 95 % confidence band over the range of
    /// the samples, 41 points `[x, lower, fit, upper]` (see
    /// [`fit::Fit::band`]); empty when the fit failed.
    pub band: Vec<[f64; 4]>,
    /// 95 % bounds of each coefficient with the residuals' correlation
    /// from sample to sample taken in ([`fit::correlated_covariance`]).
    pub bounds_correlated: Vec<(f64, f64)>,
    /// The fitted curve with that covariance's 95 % band, as `band`.
    pub band_correlated: Vec<[f64; 4]>,
    /// The residuals' correlation length it found, samples.
    pub correlation_lags: usize,
    /// When this fit stands in for the thesis's form, which one and why
    /// (B.3 on a lift curve it cannot represent): the reported curve is
    /// this one, the only entry of its coefficient.
    pub stand_in: Option<String>,
}

impl FitReport {
    /// "name = value (lower, upper)" per coefficient, for tables and logs.
    pub fn coefficient_texts(&self) -> Vec<String> {
        self.coefficients
            .iter()
            .zip(&self.bounds)
            .map(|((n, v), (lo, hi))| format!("{n} = {v:.5} ({lo:.5}, {hi:.5})"))
            .collect()
    }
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
    let v = Vector3::new(p.state.z[0], p.state.z[1], p.state.z[2]);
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

/// One fitted curve as reported: coefficients with their 95 % bounds, R^2,
/// the confidence band over the samples' range; `failed` says why when the
/// fit failed or the data do not determine it.
fn fit_report(
    quantity: &str,
    against: &str,
    equation: &str,
    form: Form,
    x: &[f64],
    y: &[f64],
    segment: &str,
) -> FitReport {
    let mut report = FitReport {
        quantity: quantity.into(),
        against: against.into(),
        equation: equation.into(),
        form: form.formula(),
        coefficients: Vec::new(),
        bounds: Vec::new(),
        r2: f64::NAN,
        samples: x.len(),
        segment: segment.into(),
        failed: None,
        band: Vec::new(),
        bounds_correlated: Vec::new(),
        band_correlated: Vec::new(),
        correlation_lags: 0,
        stand_in: None,
    };
    let f = match fit::fit(form, x, y) {
        Ok(f) => f,
        Err(e) => {
            // Reported, not fatal: the other curves still stand.
            report.failed = Some(e.to_string());
            return report;
        }
    };
    let names: Vec<String> = match form {
        Form::ExpPair => vec!["a".into(), "b".into(), "c".into()],
        Form::ExpSaturation => vec!["d".into(), "k".into(), "b".into()],
        Form::Poly(n) => (1..=n + 1).map(|k| format!("p{k}")).collect(),
    };
    report.coefficients = names
        .into_iter()
        .zip(f.coefficients.iter().copied())
        .collect();
    report.bounds = f.bounds.clone();
    report.r2 = f.r2;
    report.samples = f.n;
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let band = |of: &dyn Fn(f64) -> (f64, f64)| -> Vec<[f64; 4]> {
        (0..=40)
            .map(|k| {
                let v = lo + (hi - lo) * k as f64 / 40.0;
                let (l, u) = of(v);
                [v, l, f.eval(v), u]
            })
            .collect()
    };
    report.band = band(&|v| f.band(v));
    report.band_correlated = band(&|v| f.band_correlated(v));
    report.correlation_lags = f.correlation_lags;
    report.bounds_correlated = (0..f.coefficients.len())
        .map(|i| {
            let h = f.t_975 * f.covariance_correlated[(i, i)].max(0.0).sqrt();
            (f.coefficients[i] - h, f.coefficients[i] + h)
        })
        .collect();
    // Determined: every 95 % bound within ten times its coefficient's
    // size (a degenerate B.3 on nearly constant lift converges with
    // bounds of +-1e4 on coefficients of ~3). An undetermined fit keeps
    // its numbers for inspection but is flagged as failed, so no reader
    // of coefficients.json takes it for a result.
    let determined = f
        .coefficients
        .iter()
        .zip(&f.bounds)
        .all(|(c, (lo, hi))| 0.5 * (hi - lo) < 10.0 * c.abs().max(1e-9));
    if !determined {
        report.failed = Some(
            "not determined by the data: a 95 % bound is wider than ten times its coefficient"
                .into(),
        );
        report.band.clear();
        report.band_correlated.clear();
    }
    report
}

/// The six coefficient fits against lean (Appendix B) and the drag fit
/// against speed (Eq. 6.1) over the final AIM segment.
fn fits(samples: &[AimSample]) -> Vec<FitReport> {
    use rayon::prelude::*;
    let seg: Vec<&AimSample> = samples.iter().filter(|s| s.aim_segment).collect();
    let lean: Vec<f64> = seg.iter().map(|s| s.lean_deg.to_radians()).collect();
    let final_seg = format!("final AIM segment: {}", analysis::AIM_SEGMENT);
    let by = |k: usize, moment: bool| -> Vec<f64> {
        seg.iter()
            .map(|s| if moment { s.c_moment[k] } else { s.c_force[k] })
            .collect()
    };
    // Drag against speed at small lean (lean group 1), Eq. 6.1.
    let upright: Vec<&&AimSample> = seg.iter().filter(|s| s.lean_deg.abs() < 20.0).collect();
    let v: Vec<f64> = upright.iter().map(|s| s.v).collect();
    let cd: Vec<f64> = upright.iter().map(|s| s.c_force[0]).collect();
    let lean_fit = |quantity, equation, form, y| FitJob {
        quantity,
        against: "lean angle, rad",
        equation,
        form,
        x: &lean,
        y,
        segment: &final_seg,
    };
    let jobs = [
        lean_fit("c_D", "B.1", Form::ExpPair, by(0, false)),
        lean_fit("c_Y", "B.2", Form::ExpPair, by(1, false)),
        lean_fit("c_L", "B.3", Form::ExpPair, by(2, false)),
        lean_fit("c_roll", "B.4", Form::Poly(3), by(0, true)),
        lean_fit("c_pitch", "B.5", Form::Poly(3), by(1, true)),
        lean_fit("c_yaw", "B.6", Form::Poly(1), by(2, true)),
        FitJob {
            quantity: "c_D",
            against: "speed, m/s",
            equation: "6.1",
            form: Form::ExpSaturation,
            x: &v,
            y: cd,
            segment: "final AIM segment with |lean| < 20 deg",
        },
    ];
    // The fits are independent (the nonlinear ones iterate): in parallel,
    // reported in this order.
    let mut out: Vec<FitReport> = jobs.par_iter().map(FitJob::run).collect();
    // B.3 degenerates on a lift that hardly varies with lean or is concave
    // (a ~ -c, b -> 0; a singular Jacobian or bounds far wider than the
    // coefficients): then a quadratic in lean is the reported curve, in
    // B.3's place, saying what it stands in for and why.
    if let Some(i) = out.iter().position(|r| r.equation == "B.3")
        && let Some(why) = out[i].failed.clone()
    {
        let mut quadratic = lean_fit(
            "c_L",
            "quadratic (B.3 degenerate)",
            Form::Poly(2),
            by(2, false),
        )
        .run();
        quadratic.stand_in = Some(format!("B.3 ({}): {why}", out[i].form));
        out[i] = quadratic;
    }
    out
}

/// One curve to fit: what against what, in which form, over which samples.
struct FitJob<'a> {
    quantity: &'static str,
    against: &'static str,
    equation: &'static str,
    form: Form,
    x: &'a [f64],
    y: Vec<f64>,
    segment: &'a str,
}

impl FitJob<'_> {
    fn run(&self) -> FitReport {
        fit_report(
            self.quantity,
            self.against,
            self.equation,
            self.form,
            self.x,
            &self.y,
            self.segment,
        )
    }
}

/// Identifies the AIM loads of `tel`.
pub fn identify(
    tel: &Telemetry,
    bike: &Bike,
    setup: &LoggerSetup,
    driveline: &Driveline,
) -> Result<Identification, IdentifyError> {
    // Two passes: the tyres' radial deflection sets where the closure puts
    // the wheels (8 mm at the rear change the longitudinal force inferred
    // from the drive torque by ~2 %), and it follows from the loads, which
    // follow from the prepared data. The second pass uses the first pass's
    // loads through the tyres' radial stiffness.
    let first = prep::prepare(tel, &bike.model, setup, driveline)?;
    // The steering angle's zero from the first pass's straights, taken off
    // before the second pass (the closure and the slip angles use it).
    let a_steer = zeros::steering(tel, &first);
    let corrected = zeros::without_steering_zero(tel, &a_steer);
    let tel = &corrected;
    let mut ellipse = None;
    let deflections: Vec<(f64, f64)> = first
        .iter()
        .map(|p| {
            let s =
                aim_loads::solve_from(bike, &p.state, &p.zdot, &p.inputs, &Vector3::z(), ellipse);
            ellipse = s.as_ref().map(|s| s.ellipse);
            s.map_or((0.0, 0.0), |s| {
                (
                    s.fz.0.max(0.0) / bike.tyre_h.c_z,
                    s.fz.1.max(0.0) / bike.tyre_v.c_z,
                )
            })
        })
        .collect();
    let mut prepared = prep::prepare_with(tel, &bike.model, setup, driveline, &|i| deflections[i])?;
    // The vertical accelerometer's zero, from the straights.
    let imu_acc_z = zeros::accelerometer_z(tel, &prepared, &bike.model);
    zeros::take_off_accelerometer_z(&mut prepared, &imu_acc_z);
    let zeros = SensorZeros { a_steer, imu_acc_z };
    // The preparation refuses data shorter than one smoothing window.
    let n = prepared.len();
    let dt = (prepared[n - 1].t - prepared[0].t) / (n - 1) as f64;
    let t: Vec<f64> = prepared.iter().map(|p| p.t).collect();
    let v: Vec<f64> = prepared.iter().map(|p| p.v).collect();
    let lean: Vec<f64> = prepared.iter().map(|p| p.lean).collect();
    let dist = analysis::path_integral(&t, &v);
    // chi = (dphi/dt) / (dv/dt) from the smoothed derivatives.
    let dphi = savitzky_golay(&lean, dt, prep::WINDOW_HALF, 3).d1;
    let mut samples = Vec::with_capacity(n);
    let mut load_failures = Vec::new();
    let mut start = WarmStart::default();
    for (i, p) in prepared.iter().enumerate() {
        let Some((load, next)) = per_sample_from(bike, p, start) else {
            load_failures.push(p.t);
            continue;
        };
        start = next;
        let chi = analysis::chi_of(dphi[i], p.a);
        let (cf, cm) = load.coefficients();
        samples.push(AimSample {
            t: p.t,
            lap: p.lap,
            distance: dist[i],
            v: p.v,
            a: p.a,
            lean_deg: p.lean.to_degrees(),
            chi,
            group: format!(
                "{}{}",
                analysis::chi_group(chi),
                analysis::lean_group(p.lean)
            ),
            aim_segment: aim_segment(p.a, p.v, chi),
            force_p: load.aim.force_p.into(),
            moment_p: load.aim.moment_p.into(),
            c_force: cf,
            c_moment: cm,
            q_dyn: load.q_dyn,
            wheelbase: load.wheelbase,
            fz: load.loads.fz,
            fx: load.loads.fx,
            steer_torque: load.loads.steer_torque,
        });
    }
    let fits = fits(&samples);
    Ok(Identification {
        samples,
        fits,
        sensor_zeros: zeros,
        load_failures,
    })
}
