//! Aerodynamic force and moment on the racebike (thesis Sec. 3.2.2-3.3,
//! 4.6.3): air density from temperature and pressure, the upstream flow
//! `v_us = -v_bike + v_wind` with its magnitude and flow angles
//! (Eqs. 3.26-3.30), dynamic pressure, and coefficient curves in the
//! road-patch axes acting at C1 (reference area `A_x`, reference length the
//! wheelbase, Eq. 4.50).
//!
//! Default coefficients ([`AeroCoefficients::Default`]) are pure
//! aerodynamics of plausible size: drag with the lean shape of the thesis's
//! drag fit (Eq. B.1, normalised to upright) times a speed factor of the form
//! of Eq. 6.1 (`d + k e^{b v}`), so the upright drag area falls from about
//! 0.50 m^2 at 30 m/s to about 0.30 m^2 at top speed; small, smooth lift,
//! side force and moments. [`AeroCoefficients::AppendixB`] applies the six
//! AIM fits of Appendix B literally (they contain rider motion, Sec. 6.5).

use nalgebra::{Matrix3, Vector3};

/// Specific gas constant of dry air, J/(kg K).
pub const R_AIR: f64 = 287.05;

/// Ambient air.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Air {
    /// Temperature, K.
    pub temperature: f64,
    /// Static pressure, Pa.
    pub pressure: f64,
    /// Wind velocity, inertial axes, m/s.
    pub wind: Vector3<f64>,
}

impl Air {
    /// US Standard Atmosphere at sea level (Sec. 3.2.2): 15 degC, 101325 Pa, no wind.
    pub fn standard() -> Air {
        Air {
            temperature: 288.15,
            pressure: 101_325.0,
            wind: Vector3::zeros(),
        }
    }

    /// Density from the ideal-gas law, kg/m^3.
    pub fn density(&self) -> f64 {
        self.pressure / (R_AIR * self.temperature)
    }
}

/// Upstream flow in chassis axes and its derived quantities (Eqs. 3.26-3.30).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Upstream {
    /// `C_v_us = (u, v, w)`, m/s.
    pub v_us: Vector3<f64>,
    /// Magnitude `v_inf`, m/s.
    pub v_inf: f64,
    /// Angle of attack, rad (Eq. 3.28's sign convention).
    pub alpha: f64,
    /// Sideslip beta = atan(v / sqrt(u^2 + w^2)), rad.
    pub beta: f64,
}

/// Upstream flow for bike velocity `v_bike` (of C1, inertial) and chassis
/// orientation `a_ic`.
pub fn upstream(a_ic: &Matrix3<f64>, v_bike: &Vector3<f64>, air: &Air) -> Upstream {
    let v_us = a_ic.transpose() * (air.wind - v_bike);
    let (u, v, w) = (v_us.x, v_us.y, v_us.z);
    // Eq. 3.28 writes v_us = v_inf (-cos a cos b, sin b, -sin a cos b); Eq. 3.30's
    // alpha = atan(-w/u) has the opposite sign for forward flight (u < 0), so
    // alpha follows Eq. 3.28: positive when the flow comes from above (w < 0).
    Upstream {
        v_us,
        v_inf: v_us.norm(),
        alpha: (-w).atan2(-u),
        beta: v.atan2(u.hypot(w)),
    }
}

/// Which coefficient curves to apply.
#[derive(Clone, Debug, PartialEq)]
pub enum AeroCoefficients {
    /// Pure aerodynamics of plausible size (see the module doc).
    Default(DefaultAero),
    /// The six AIM fits of Appendix B (Eqs. B.1-B.6), lean in rad.
    AppendixB,
}

/// Parameters of the default curves.
#[derive(Clone, Debug, PartialEq)]
pub struct DefaultAero {
    /// Eq. 6.1 saturation `d` of the upright drag area, m^2.
    pub cd_d: f64,
    /// Eq. 6.1 scale `k`, m^2.
    pub cd_k: f64,
    /// Eq. 6.1 sharpness `b`, s/m (negative: drag falls with speed).
    pub cd_b: f64,
    /// Lift area upright, m^2 (positive: along the road normal).
    pub cl0: f64,
    /// Side-force area per rad of lean, m^2.
    pub cy_lean: f64,
    /// Roll-moment coefficient per rad of lean (times A_x l_ref).
    pub cl_roll_lean: f64,
    /// Pitch-moment coefficient upright (times A_x l_ref; negative: nose down).
    pub cm0: f64,
    /// Yaw-moment coefficient per rad of lean (times A_x l_ref).
    pub cn_lean: f64,
}

impl DefaultAero {
    /// Upright drag area of the form of Eq. 6.1 through two points,
    /// `(30 m/s, a30)` and `(82 m/s, a82)`, saturating at `d`.
    fn drag_curve(d: f64, a30: f64, a82: f64) -> (f64, f64) {
        let b = ((a82 - d) / (a30 - d)).ln() / (82.0 - 30.0);
        (b, (a30 - d) / (b * 30.0).exp())
    }

    /// Reads the curves from a parameter file (`aero_*`).
    pub fn from_file(
        f: &model_spec::paramfile::ParamFile,
    ) -> Result<DefaultAero, Box<model_spec::SpecError>> {
        let d = f.get("aero_cd_d", "1")?;
        let (b, k) = Self::drag_curve(
            d,
            f.get("aero_cd_at_30", "1")?,
            f.get("aero_cd_at_82", "1")?,
        );
        Ok(DefaultAero {
            cd_d: d,
            cd_k: k,
            cd_b: b,
            cl0: f.get("aero_cl0", "1")?,
            cy_lean: f.get("aero_cy_lean", "1/rad")?,
            cl_roll_lean: f.get("aero_croll_lean", "1/rad")?,
            cm0: f.get("aero_cm0", "1")?,
            cn_lean: f.get("aero_cn_lean", "1/rad")?,
        })
    }
}

impl Default for DefaultAero {
    /// The values of `model-spec/racebike-forces.toml`: upright drag area
    /// 0.50 m^2 at 30 m/s and 0.30 m^2 at 82 m/s (295 km/h), lift area
    /// 0.10 m^2, side force and moments a few per cent of drag.
    fn default() -> Self {
        let (b, k) = Self::drag_curve(0.29, 0.50, 0.30);
        DefaultAero {
            cd_d: 0.29,
            cd_k: k,
            cd_b: b,
            cl0: 0.10,
            cy_lean: -0.02,
            cl_roll_lean: 0.01,
            cm0: -0.02,
            cn_lean: 0.005,
        }
    }
}

/// Thesis drag fit B.1, `a e^{bx} + c e^{-bx}` (x: lean, rad).
pub fn cd_b1(lean: f64) -> f64 {
    // One exponential: e^{-bx} = 1 / e^{bx} (the hot path calls this four
    // times per RK4 step).
    let e = (1.6511 * lean).exp();
    0.23403 * e + 0.26795 / e
}

/// Force coefficients (c_D, c_Y, c_L) and moment coefficients (roll, pitch,
/// yaw) at speed `v` and lean `phi`, road-patch axes, `A_x = 1 m^2`.
pub fn coefficients(c: &AeroCoefficients, v: f64, phi: f64) -> ([f64; 3], [f64; 3]) {
    match c {
        AeroCoefficients::Default(p) => {
            let upright = p.cd_d + p.cd_k * (p.cd_b * v).exp();
            let cd = upright * cd_b1(phi) / cd_b1(0.0);
            let cos = phi.cos();
            let cl = p.cl0 * cos * cos;
            let cy = p.cy_lean * phi;
            (
                [cd, cy, cl],
                [p.cl_roll_lean * phi, p.cm0 * cos, p.cn_lean * phi],
            )
        }
        AeroCoefficients::AppendixB => {
            let e = |a: f64, b: f64, c: f64| a * (b * phi).exp() + c * (-b * phi).exp();
            let cubic = |p: [f64; 4]| ((p[0] * phi + p[1]) * phi + p[2]) * phi + p[3];
            (
                [
                    cd_b1(phi),
                    e(1.9505e-05, 11.5619, -2.1464e-05),
                    e(-0.0202, 5.0371, -0.02892),
                ],
                [
                    cubic([-3.5106, 0.2424, 7.3654, -0.096583]),
                    cubic([0.20366, 0.7109, -0.087883, -0.30586]),
                    -0.62749 * phi + 0.041773,
                ],
            )
        }
    }
}

/// Aerodynamic force and moment acting at C1.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AeroLoad {
    /// Dynamic pressure of the upstream flow, Pa.
    pub q_dyn: f64,
    /// Force in road-patch axes (x: forward, z: road normal), N. Drag is -x.
    pub force_p: Vector3<f64>,
    /// Moment about C1 in road-patch axes, N m.
    pub moment_p: Vector3<f64>,
    /// Force in inertial axes, N.
    pub force_i: Vector3<f64>,
    /// Moment about C1 in chassis axes, N m.
    pub moment_c: Vector3<f64>,
}

/// The road-patch axes `A_Ip` for a chassis orientation on a road with unit
/// normal `n`: z = n, x = the chassis x axis projected onto the road plane.
pub fn patch_axes(a_ic: &Matrix3<f64>, n: &Vector3<f64>) -> Matrix3<f64> {
    let ex = a_ic.column(0).into_owned();
    let x = (ex - n * ex.dot(n)).normalize();
    let y = n.cross(&x);
    Matrix3::from_columns(&[x, y, *n])
}

/// Aerodynamic load for the given state: chassis orientation, C1 velocity,
/// road normal, lean angle relative to the patch, wheelbase.
pub fn load(
    c: &AeroCoefficients,
    air: &Air,
    a_ic: &Matrix3<f64>,
    v_c1: &Vector3<f64>,
    n: &Vector3<f64>,
    lean: f64,
    l_ref: f64,
) -> AeroLoad {
    load_in_patch(c, air, a_ic, &patch_axes(a_ic, n), v_c1, lean, l_ref)
}

/// [`load`] with the road-patch axes `a_ip` ([`patch_axes`]) given, for a
/// caller that has them already (the lean is measured in them).
pub fn load_in_patch(
    c: &AeroCoefficients,
    air: &Air,
    a_ic: &Matrix3<f64>,
    a_ip: &Matrix3<f64>,
    v_c1: &Vector3<f64>,
    lean: f64,
    l_ref: f64,
) -> AeroLoad {
    // Only the upstream speed enters (the coefficients depend on speed and
    // lean, not on alpha and beta), and a rotation keeps a vector's length:
    // |A_IC^T (w - v)| = |w - v|, without [`upstream`]'s axes and angles.
    let v_inf = (air.wind - v_c1).norm();
    let q_dyn = 0.5 * air.density() * v_inf * v_inf;
    let (cf, cm) = coefficients(c, v_inf, lean);
    let a_x = 1.0;
    let force_p = Vector3::new(-cf[0], cf[1], cf[2]) * q_dyn * a_x;
    let moment_p = Vector3::new(cm[0], cm[1], cm[2]) * q_dyn * a_x * l_ref;
    let force_i = a_ip * force_p;
    let moment_c = a_ic.transpose() * (a_ip * moment_p);
    AeroLoad {
        q_dyn,
        force_p,
        moment_p,
        force_i,
        moment_c,
    }
}

/// Generalized force of a force at C1 (inertial axes) and a moment (chassis
/// axes): C1's velocity is z[0..3] and the chassis rate z[3..6], so
/// `q = [F; M; 0]` (Eqs. 4.40-4.42).
pub fn generalized(l: &AeroLoad) -> [f64; generated::racebike::N_Z] {
    let mut q = [0.0; generated::racebike::N_Z];
    q[..3].copy_from_slice(l.force_i.as_slice());
    q[3..6].copy_from_slice(l.moment_c.as_slice());
    q
}
