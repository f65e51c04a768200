//! AIM forces per sample (thesis Sec. 4.6):
//! `q_aim = M zdot - q_act - q_app - q_gyro` with the generated functions, the force and moment at C1
//! extracted in inertial, chassis and road-patch axes (Eqs. 4.40-4.49) and
//! the dimensionless coefficients of Eq. 4.50 (`A_x = 1 m^2`, `l_ref` the
//! wheelbase).

use generated::racebike::{self, Model, N_Y, N_Z};
use nalgebra::{Matrix3, Vector3};

/// The AIM load of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aim {
    /// Generalized AIM forces.
    pub q_aim: [f64; N_Z],
    /// Force in inertial axes, N.
    pub force_i: Vector3<f64>,
    /// Moment about C1 in chassis axes, N m.
    pub moment_c1: Vector3<f64>,
    /// Force in road-patch axes (x along the motion, z along the road normal), N.
    pub force_p: Vector3<f64>,
    /// Moment about C1 in road-patch axes, N m.
    pub moment_p: Vector3<f64>,
}

/// `q_aim` from the state, its acceleration and the known active forces
/// (gravity, tyres, suspension, drive, brakes, steering), then the
/// extraction of Sec. 4.6.2 with the patch axes `a_ip`.
pub fn per_sample(
    m: &Model,
    y: &[f64; N_Y],
    z: &[f64; N_Z],
    zdot: &[f64; N_Z],
    q_act: &[f64; N_Z],
    a_ip: &Matrix3<f64>,
) -> Aim {
    let mut mm = [[0.0; N_Z]; N_Z];
    let (mut qa, mut qg) = ([0.0; N_Z], [0.0; N_Z]);
    racebike::mass_matrix(m, y, &mut mm);
    racebike::q_app(m, y, z, &mut qa);
    racebike::q_gyro(m, y, z, &mut qg);
    let mut q_aim = [0.0; N_Z];
    for i in 0..N_Z {
        let inertia: f64 = (0..N_Z).map(|j| mm[i][j] * zdot[j]).sum();
        q_aim[i] = inertia - q_act[i] - qa[i] - qg[i];
    }
    extract(m, y, &q_aim, a_ip)
}

/// The AIM force and moment of Sec. 4.6.2 from generalized AIM forces
/// already formed (e.g. by `identify::aim_loads::solve`), in inertial,
/// chassis and road-patch (`a_ip`) axes.
pub fn extract(m: &Model, y: &[f64; N_Y], q_aim: &[f64; N_Z], a_ip: &Matrix3<f64>) -> Aim {
    let q_aim = *q_aim;
    let rows: [f64; 9] = std::array::from_fn(|k| a_ip[(k / 3, k % 3)]);
    let (mut fi, mut m1, mut m0, mut fp, mut mp) =
        ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
    racebike::aim_forces(
        m, y, &q_aim, &rows, &mut fi, &mut m1, &mut m0, &mut fp, &mut mp,
    );
    Aim {
        q_aim,
        force_i: fi.into(),
        moment_c1: m1.into(),
        force_p: fp.into(),
        moment_p: mp.into(),
    }
}

/// Coefficients of Eq. 4.50: forces over `q_dyn A_x`, moments over
/// `q_dyn A_x l_ref`, with `A_x = 1 m^2`. Drag is reported positive against
/// the motion: `c_D = -F_x / (q A_x)`.
pub fn coefficients(a: &Aim, q_dyn: f64, l_ref: f64) -> ([f64; 3], [f64; 3]) {
    let f = a.force_p / q_dyn;
    let mo = a.moment_p / (q_dyn * l_ref);
    ([-f.x, f.y, f.z], [mo.x, mo.y, mo.z])
}
