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
    /// The curve with its total 95 % band, as `band`: the correlated
    /// regression band and every source of the error budget
    /// ([`crate::budget`]); empty without a budget.
    pub band_total: Vec<[f64; 4]>,
    /// The error budget at three leans (0, 0.4, 0.8 rad) or speeds (30,
    /// 50, 70 m/s); empty without a budget.
    pub error_budget: Vec<crate::budget::Checkpoint>,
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
        band_total: Vec::new(),
        error_budget: Vec::new(),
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
    // Only the nonlinear forms can degenerate so: a polynomial is a linear
    // least-squares fit, determined as a curve whenever it converges,
    // however small one of its coefficients (a cubic roll moment's even
    // terms are ~0 on a symmetric bike, and were flagged as failed).
    let determined = matches!(form, Form::Poly(_))
        || f.coefficients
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

/// The samples a curve is fitted over.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Over {
    /// The final AIM segment, against lean (rad).
    Lean,
    /// The final AIM segment at small lean, against speed (m/s).
    Upright,
}

/// Largest |lean| of the samples Eq. 6.1 is fitted over, deg. The thesis
/// takes 20 deg; at that width the lean shape of drag (B.1 of a simulated
/// Sepang race rises 19 % from 0 to 20 deg) enters the speed fit as a
/// trend, because the leaned samples are the slow ones (a joint fit of
/// speed and lean trades the two off for the same reason). The shape is
/// even in lean to first order, so at 5 deg it adds (5/20)^2 of that,
/// ~1 %.
pub const EQ_6_1_LEAN_DEG: f64 = 5.0;

/// One curve the identification fits: a coefficient against lean or speed
/// over its samples, in a form of the thesis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curve {
    /// Coefficient (one of [`COEFFICIENTS`]).
    pub quantity: &'static str,
    /// What it is fitted against, as reported.
    pub against: &'static str,
    /// Equation of the thesis.
    pub equation: &'static str,
    /// The form.
    pub form: Form,
    over: Over,
}

impl Curve {
    const fn lean(quantity: &'static str, equation: &'static str, form: Form) -> Curve {
        Curve {
            quantity,
            against: "lean angle, rad",
            equation,
            form,
            over: Over::Lean,
        }
    }

    /// The samples' x and y this curve is fitted to.
    pub fn data(&self, samples: &[AimSample]) -> (Vec<f64>, Vec<f64>) {
        samples
            .iter()
            .filter(|s| {
                s.aim_segment
                    && (self.over == Over::Lean || s.lean_deg.abs() < EQ_6_1_LEAN_DEG)
            })
            .map(|s| {
                let x = match self.over {
                    Over::Lean => s.lean_deg.to_radians(),
                    Over::Upright => s.v,
                };
                let y = s.coefficient(self.quantity).unwrap_or(f64::NAN);
                (x, y)
            })
            .unzip()
    }

    fn segment(&self) -> String {
        match self.over {
            Over::Lean => format!("final AIM segment: {}", analysis::AIM_SEGMENT),
            Over::Upright => {
                format!("final AIM segment with |lean| < {EQ_6_1_LEAN_DEG} deg")
            }
        }
    }

    /// Fits this curve to `samples`, as reported.
    fn report(&self, samples: &[AimSample]) -> FitReport {
        let (x, y) = self.data(samples);
        fit_report(
            self.quantity,
            self.against,
            self.equation,
            self.form,
            &x,
            &y,
            &self.segment(),
        )
    }

    /// The curve that was fitted for `report` (the stand-in's when it
    /// stands in).
    pub fn of(report: &FitReport) -> Option<Curve> {
        CURVES
            .iter()
            .chain(std::iter::once(&LIFT_STAND_IN))
            .find(|c| c.equation == report.equation && c.quantity == report.quantity)
            .copied()
    }
}

/// The six coefficient fits against lean (Appendix B) and the drag fit
/// against speed (Eq. 6.1), in the order they are reported.
pub const CURVES: [Curve; 7] = [
    Curve::lean("c_D", "B.1", Form::ExpPair),
    Curve::lean("c_Y", "B.2", Form::ExpPair),
    Curve::lean("c_L", "B.3", Form::ExpPair),
    Curve::lean("c_roll", "B.4", Form::Poly(3)),
    Curve::lean("c_pitch", "B.5", Form::Poly(3)),
    Curve::lean("c_yaw", "B.6", Form::Poly(1)),
    Curve {
        quantity: "c_D",
        against: "speed, m/s",
        equation: "6.1",
        form: Form::ExpSaturation,
        over: Over::Upright,
    },
];

/// B.3's stand-in: a quadratic in lean where B.3 is not determined.
pub const LIFT_STAND_IN: Curve = Curve::lean("c_L", "quadratic (B.3 degenerate)", Form::Poly(2));

/// The fits of [`CURVES`] over the final AIM segment (`closure`: the
/// sideslip was closed with c_Y = 0, which is then not reported).
fn fits(samples: &[AimSample], closure: bool) -> Vec<FitReport> {
    use rayon::prelude::*;
    // The fits are independent (the nonlinear ones iterate): in parallel,
    // reported in this order.
    let mut out: Vec<FitReport> = CURVES.par_iter().map(|c| c.report(samples)).collect();
    // B.3 degenerates on a lift that hardly varies with lean or is concave
    // (a ~ -c, b -> 0; a singular Jacobian or bounds far wider than the
    // coefficients): then a quadratic in lean is the reported curve, in
    // B.3's place, saying what it stands in for and why.
    if let Some(i) = out.iter().position(|r| r.equation == "B.3")
        && let Some(why) = out[i].failed.clone()
    {
        let mut quadratic = LIFT_STAND_IN.report(samples);
        quadratic.stand_in = Some(format!("B.3 ({}): {why}", out[i].form));
        out[i] = quadratic;
    }
    // The side force is not identified: the sideslip closure makes it zero
    // at every sample (per_sample). Its fit would be a curve of ~1e-5
    // with a band as narrow, which a reader would take for a measured
    // c_Y = 0; on simulated races the applied c_Y is ~0.016 off it.
    for r in out.iter_mut().filter(|r| closure && r.quantity == "c_Y") {
        r.failed = Some(C_Y_NOT_IDENTIFIED.into());
        r.band.clear();
        r.band_correlated.clear();
    }
    out
}

/// Why c_Y has no curve on the closure route.
pub const C_Y_NOT_IDENTIFIED: &str = "not identified: the closure route (no reconstructed heading) takes the side force as zero at every sample";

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
    let first = prep::prepare(tel, &bike.model, setup, driveline)?;
    // The steering angle's zero from the first pass's straights, taken off
    // before the second pass (the closure and the slip angles use it).
    let mut a_steer = zeros::steering(tel, &first);
    if a_steer.not_estimated.is_none() {
        a_steer.value += shift.a_steer;
    }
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
    })
}

impl Preparation {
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
        budget: None,
        reconstruction: None,
        reconstruction_refused: None,
    };
    Ok((id, prep, solutions))
}

/// [`identify`] with the error budget of `tolerances` ([`crate::budget`]):
/// every curve's total band and budget in its report, and the budget's
/// sources in [`Identification::budget`]. `team` is the bike the
/// identification knows.
pub fn identify_with_budget(
    tel: &Telemetry,
    team: &runtime::team::TeamBike,
    tolerances: &model_spec::tolerances::Tolerances,
) -> Result<Identification, IdentifyError> {
    let (setup, driveline) = prep::logger_and_driveline(team).map_err(IdentifyError::Bike)?;
    let (mut id, prep, solutions) =
        identify_prepared(tel, &team.bike, &setup, &driveline, &ZeroShift::default())?;
    let summary = crate::budget::budget(tel, team, tolerances, &mut id, &prep, &solutions, None);
    id.budget = Some(summary);
    Ok(id)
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
/// (the reconstruction's zeros entering with their own spreads).
pub fn identify_log(
    tel: &Telemetry,
    team: &runtime::team::TeamBike,
    tolerances: Option<&model_spec::tolerances::Tolerances>,
    method: Method,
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
    let (lap, averaging) = crate::representative::representative_lap(corrected.as_ref().unwrap_or(tel))?;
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
            id
        }
        None => identify(&lap, &team.bike, &setup, &driveline)?,
    };
    id.reconstruction = reconstruction;
    id.reconstruction_refused = refused;
    Ok((id, averaging))
}
