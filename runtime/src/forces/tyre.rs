//! Tyre contact and forces (thesis Sec. 3.4): contact kinematics on a
//! locally flat road patch from the generated toroidal contact functions,
//! radial deflection with stiffness and damping (the tyre can leave the
//! ground), effective rolling radius (Eq. 3.40), slips regularised at
//! standstill (Eqs. 3.43-3.48), longitudinal force by TMsimple
//! (Eqs. 3.50-3.51), lateral force from camber (Eq. 3.52) and slip angle with
//! saturation, combined through the friction ellipse (Eqs. 3.53-3.54).

use generated::racebike::{self, Model, N_Y, N_Z};
use nalgebra::Vector3;

/// Which wheel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wheel {
    /// Rear wheel H, contact H4.
    Rear,
    /// Front wheel V, contact V4.
    Front,
}

/// Tyre parameters (SI, forces normalised by the vertical load where noted).
#[derive(Clone, Debug, PartialEq)]
pub struct TyreParams {
    /// Undeformed radius `r_0 = r_c + rho`, m.
    pub r0: f64,
    /// Radial stiffness, N/m.
    pub c_z: f64,
    /// Radial damping, N s/m.
    pub d_z: f64,
    /// TMsimple initial slope `dF_x` per unit slip, normalised by F_z.
    pub dfx: f64,
    /// TMsimple maximum `F_x,max / F_z`.
    pub fx_max: f64,
    /// TMsimple saturation `F_x,inf / F_z` (<= fx_max).
    pub fx_inf: f64,
    /// Camber stiffness `K_y` (Eq. 3.52), normalised lateral force per rad of lean.
    pub k_y: f64,
    /// Cornering stiffness, normalised lateral force per rad of slip angle.
    pub c_alpha: f64,
    /// Lateral limit `F_y0 / F_z` when acting alone.
    pub fy_max: f64,
    /// Speed below which slips are regularised, m/s.
    ///
    /// It also sets the stiffest mode of the model: near standstill the
    /// slip force damps the wheel spin with `dfx F_z / v_reg` against
    /// `I / r^2`, about 8,000 1/s with the defaults, so explicit RK4 needs
    /// steps below ~0.35 ms there (at racing speed the same mode is ~100 1/s).
    pub v_reg: f64,
    /// Rolling-resistance coefficient (moment -f_rr F_z r_e against the spin).
    pub f_rr: f64,
}

/// TMsimple longitudinal force, Eqs. 3.50-3.51, for slip `s` and the
/// model's parameters at vertical load `fz`.
pub fn tmsimple(p: &TyreParams, s: f64, fz: f64) -> f64 {
    let k = p.fx_max * fz;
    let (b, a) = tmsimple_shape(p);
    k * (b * (1.0 - (-s.abs() / a).exp())).sin() * s.signum()
}

/// TMsimple's shape factors (B, A) per unit load.
fn tmsimple_shape(p: &TyreParams) -> (f64, f64) {
    let b = std::f64::consts::PI - (p.fx_inf / p.fx_max).asin();
    // A = K B / dF_x makes the slope at s = 0 equal dF_x (times F_z).
    (b, p.fx_max * b / p.dfx)
}

/// The slip at which [`tmsimple`] gives force `fx >= 0` at load `fz`, on
/// its rising branch; the slip of the peak for a force at or beyond it.
pub fn tmsimple_slip(p: &TyreParams, fx: f64, fz: f64) -> f64 {
    let (b, a) = tmsimple_shape(p);
    let ratio = (fx.max(0.0) / (p.fx_max * fz)).min(1.0);
    -a * (1.0 - ratio.asin() / b).ln()
}

/// Longitudinal and lateral slip (Eqs. 3.43-3.47) with one denominator:
/// `r_e |omega|` when driving, `|v_x|` when braking (the larger of the two),
/// never below `v_reg` so that nothing divides by zero at standstill.
pub fn slips(vx: f64, vy: f64, omega: f64, re: f64, v_reg: f64) -> (f64, f64) {
    let den = (re * omega.abs()).max(vx.abs()).max(v_reg);
    ((re * omega - vx) / den, vy / den)
}

/// Kinematic state of one tyre contact.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// Radial deflection (penetration of the undeformed tyre into the road), m; <= 0 off the ground.
    pub deflection: f64,
    /// Its rate, m/s.
    pub deflection_rate: f64,
    /// Contact point on the road, inertial axes.
    pub point: Vector3<f64>,
    /// Contact axes: x forward in the road plane, y = n x x, z = road normal.
    pub axes: [Vector3<f64>; 3],
    /// Velocity of the wheel's material point at the contact, in contact axes (x, y), m/s.
    pub v_slip: (f64, f64),
    /// Forward speed of the wheel centre in the road plane, m/s.
    pub v_x: f64,
    /// Spin rate of the wheel about its axle (absolute), rad/s.
    pub omega: f64,
    /// Local lean angle of the wheel plane against the road normal, rad (positive: leaning right).
    pub lean: f64,
    /// Effective rolling radius, Eq. 3.40, m.
    pub r_e: f64,
    /// Velocity Jacobian of the contact material point, 3 x 11.
    pub jacobian: [[f64; N_Z]; 3],
    /// Row of the wheel's angular-velocity Jacobian along its axle (body axes y).
    pub axle_jacobian: [f64; N_Z],
}

/// The fused generated kinematics of one tyre (`tyre_H4`, `tyre_V4`).
type TyreFn = fn(
    &Model,
    &[f64; N_Y],
    &[f64; N_Z],
    &[f64; 3],
    &mut [f64; 3],
    &mut [f64; 3],
    &mut [[f64; N_Z]; 3],
    &mut [f64; 3],
    &mut [[f64; N_Z]; 3],
    &mut [f64; 3],
    &mut [f64; 3],
);

fn kinematics(w: Wheel) -> TyreFn {
    match w {
        Wheel::Rear => racebike::tyre_H4,
        Wheel::Front => racebike::tyre_V4,
    }
}

/// Contact of wheel `w` with the road plane through `road_point` with unit
/// normal `normal` (inertial axes).
pub fn contact(
    m: &Model,
    y: &[f64; N_Y],
    z: &[f64; N_Z],
    w: Wheel,
    p: &TyreParams,
    road_point: &Vector3<f64>,
    normal: &Vector3<f64>,
) -> Contact {
    let n = [normal.x, normal.y, normal.z];
    let (mut r0, mut v0, mut om, mut vc, mut axle) =
        ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
    // The crown's Jacobian is written where the contact's goes (no copy of
    // 3 x 11 per wheel and stage).
    let (mut jacobian, mut jw) = ([[0.0; N_Z]; 3], [[0.0; N_Z]; 3]);
    // One generated pass for the whole wheel (the separate f_rH4I, f_vH4I,
    // J_vz_H4, f_vH1I, f_omIHH, f_AIH, J_wz_H give the same numbers; the
    // fused one shares their trigonometry and rotations).
    (kinematics(w))(
        m,
        y,
        z,
        &n,
        &mut r0,
        &mut v0,
        &mut jacobian,
        &mut om,
        &mut jw,
        &mut vc,
        &mut axle,
    );
    // Penetration of the undeformed contact point below the road plane.
    let deflection = -(Vector3::from(r0) - road_point).dot(normal);
    let s = deflection.max(0.0);
    // The deflected contact moves along the normal by the deflection
    // (r = crown - (rho - s) n): its point, material velocity and Jacobian.
    let point = Vector3::from(r0) + normal * s;
    let omega_i = Vector3::from(om);
    let v = Vector3::from(v0) + omega_i.cross(&(normal * s));
    for k in 0..N_Z {
        let dw = Vector3::new(jw[0][k], jw[1][k], jw[2][k]).cross(&(normal * s));
        for i in 0..3 {
            jacobian[i][k] += dw[i];
        }
    }
    let axle = Vector3::from(axle);
    let x_c = axle.cross(normal).normalize();
    let y_c = normal.cross(&x_c);
    Contact {
        deflection,
        deflection_rate: -v.dot(normal),
        point,
        axes: [x_c, y_c, *normal],
        v_slip: (v.dot(&x_c), v.dot(&y_c)),
        v_x: Vector3::from(vc).dot(&x_c),
        // Absolute spin rate: the angular velocity along the axle.
        omega: omega_i.dot(&axle),
        // Leaning right (positive lean about x) lifts the axle's left end towards the normal.
        lean: axle.dot(normal).clamp(-1.0, 1.0).asin(),
        r_e: p.r0 - s / 3.0,
        jacobian,
        axle_jacobian: std::array::from_fn(|k| (0..3).map(|i| axle[i] * jw[i][k]).sum::<f64>()),
    }
}

/// Tyre forces in contact axes (F_x forward, F_y left, F_z along the normal), N.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TyreForces {
    /// Longitudinal force.
    pub fx: f64,
    /// Lateral force.
    pub fy: f64,
    /// Vertical load (>= 0).
    pub fz: f64,
    /// Rolling-resistance moment on the wheel about its axle, N m.
    pub my: f64,
    /// Longitudinal slip.
    pub slip_x: f64,
    /// Lateral slip angle, rad.
    pub slip_angle: f64,
}

/// Forces of the tyre in the given contact state.
pub fn forces(p: &TyreParams, c: &Contact) -> TyreForces {
    // Radial spring and damper; a tyre off the ground carries nothing and
    // the damper cannot pull the wheel onto the road.
    let fz = if c.deflection > 0.0 {
        (p.c_z * c.deflection + p.d_z * c.deflection_rate).max(0.0)
    } else {
        0.0
    };
    // Longitudinal slip from the centre speed and the spin (Eqs. 3.43/3.45),
    // lateral slip from the sliding velocity of the contact (Eqs. 3.46/3.47).
    let (sx, sy) = slips(c.v_x, c.v_slip.1, c.omega, c.r_e, p.v_reg);
    let slip_angle = sy.atan(); // Eq. 3.48
    let fx0 = p.fx_max * fz;
    let fx = tmsimple(p, sx, fz);
    let my = rolling_moment(p, fz, c);
    let fy0 = lateral_force(p, fz, c.lean, slip_angle);
    let c_lat = ellipse_factor(fx, fx0);
    TyreForces {
        fx,
        fy: c_lat * fy0,
        fz,
        my,
        slip_x: sx,
        slip_angle,
    }
}

/// Rate of the wheel spin's slip-damped mode, 1/s: the slip force's
/// initial slope (`dfx F_z` per unit slip, the steepest point of TMsimple)
/// through the slip's denominator onto the spin inertia `inertia` about
/// the axle, `dfx F_z r_e^2 / (den I)`. Within 10 % below the fastest real
/// eigenvalue of the linearised bike in straight running at 10-80 m/s, the
/// wheel spins' (the two wheels' modes couple through the chassis's surge,
/// which this leaves out; `sim/tests/it/stability.rs`): what sets the
/// largest stable explicit step.
pub fn spin_rate(p: &TyreParams, c: &Contact, f: &TyreForces, inertia: f64) -> f64 {
    let den = (c.r_e * c.omega.abs()).max(c.v_x.abs()).max(p.v_reg);
    p.dfx * f.fz * c.r_e * c.r_e / (den * inertia)
}

/// [`spin_rate`] at the tyre's current slip instead of TMsimple's initial
/// slope: `dF_x/ds (s) r_e^2 / (den I)`, the local decay rate of the spin
/// (lower than [`spin_rate`] as the force saturates; negative beyond the
/// peak, where the spin runs away). What an exponential step of the spin
/// takes as its linear part.
pub fn spin_rate_local(p: &TyreParams, c: &Contact, f: &TyreForces, inertia: f64) -> f64 {
    let (b, a) = tmsimple_shape(p);
    let e = (-f.slip_x.abs() / a).exp();
    spin_rate(p, c, f, inertia) * (b * (1.0 - e)).cos() * e
}

/// Rolling-resistance moment about the axle at load `fz` (Table 3.2's
/// M_y): the load acts ahead of the contact, against the spin, smooth
/// through standstill.
pub fn rolling_moment(p: &TyreParams, fz: f64, c: &Contact) -> f64 {
    -p.f_rr * fz * c.r_e * (c.omega * c.r_e / p.v_reg).tanh()
}

/// Lateral force before the friction ellipse at load `fz`: camber thrust
/// towards the lean side plus slip-angle force against the sliding
/// direction (Eq. 3.52), saturated smoothly at `fy_max fz`.
pub fn lateral_force(p: &TyreParams, fz: f64, lean: f64, slip_angle: f64) -> f64 {
    let fy_lim = p.fy_max * fz;
    let fy_lin = -fz * (p.k_y * lean + p.c_alpha * slip_angle);
    if fy_lim > 0.0 {
        fy_lim * (fy_lin / fy_lim).tanh()
    } else {
        0.0
    }
}

/// Share of the lateral force the friction ellipse leaves beside the
/// longitudinal force `fx` of a tyre whose longitudinal limit is `fx0`
/// (Eqs. 3.53-3.54); zero for an unloaded tyre.
pub fn ellipse_factor(fx: f64, fx0: f64) -> f64 {
    if fx0 > 0.0 {
        (1.0 - (fx / fx0).powi(2)).max(0.0).sqrt()
    } else {
        0.0
    }
}

/// Generalized force of the tyre force acting on the wheel at the contact
/// point and the rolling-resistance moment about the axle,
/// `J_vz^T F + J_wz^T M` (Eq. 4.33).
pub fn generalized(c: &Contact, f: &TyreForces) -> [f64; N_Z] {
    let fv = c.axes[0] * f.fx + c.axes[1] * f.fy + c.axes[2] * f.fz;
    let mut q = [0.0; N_Z];
    for (j, qj) in q.iter_mut().enumerate() {
        *qj = c.jacobian[0][j] * fv.x
            + c.jacobian[1][j] * fv.y
            + c.jacobian[2][j] * fv.z
            + c.axle_jacobian[j] * f.my;
    }
    q
}

impl TyreParams {
    /// Reads the parameters of tyre `id` (`H` or `V`) from a parameter file;
    /// `r0` comes from the multibody spec's crown radii.
    pub fn from_file(
        f: &model_spec::paramfile::ParamFile,
        id: &str,
        r0: f64,
    ) -> Result<TyreParams, Box<model_spec::SpecError>> {
        let g = |n: &str, u: &str| f.get(&format!("tyre_{id}_{n}"), u);
        Ok(TyreParams {
            r0,
            c_z: g("c_z", "N/m")?,
            d_z: g("d_z", "N s/m")?,
            dfx: g("dfx", "1")?,
            fx_max: g("fx_max", "1")?,
            fx_inf: g("fx_inf", "1")?,
            k_y: g("k_y", "1/rad")?,
            c_alpha: g("c_alpha", "1/rad")?,
            fy_max: g("fy_max", "1")?,
            v_reg: g("v_reg", "m/s")?,
            f_rr: g("f_rr", "1")?,
        })
    }
}
