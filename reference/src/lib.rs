//! An independent numeric route to every model quantity, straight from the
//! parsed spec, with nalgebra: the joint chain is composed numerically
//! (nalgebra's own axis-angle rotations), velocities are time derivatives
//! of positions taken with dual numbers along `ydot(y, z)`, Jacobians are
//! formed column by column, and the Jourdain sums of Eqs. 3.20-3.22 are
//! evaluated literally. It shares no code with the symbolic generator; tests
//! compare the two, and the benchmarks use it as the plain numeric baseline.

pub mod testing;

use model_spec::{Axis, JointKind, Spec};
use nalgebra::{DMatrix, DVector, Matrix3, RealField, Rotation3, Unit, Vector3};
use num_dual::{Dual64, HyperDual64};

/// Orientation (body to inertial) and origin (inertial) of one body.
#[derive(Clone, Copy, Debug)]
pub struct Frame<T: RealField + Copy> {
    /// `A_Ib`.
    pub a: Matrix3<T>,
    /// Origin position, inertial axes.
    pub r: Vector3<T>,
}

fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

fn v3<T: RealField + Copy>(spec: &Spec, v: &[model_spec::Scalar; 3]) -> Vector3<T> {
    let a = spec.vec3(v);
    Vector3::new(c(a[0]), c(a[1]), c(a[2]))
}

fn axis_vec<T: RealField + Copy>(a: Axis) -> Vector3<T> {
    match a {
        Axis::X => Vector3::x(),
        Axis::Y => Vector3::y(),
        Axis::Z => Vector3::z(),
    }
}

/// `A_IC(p)` of thesis Eq. 4.3 (valid off the unit sphere as the thesis writes it).
pub fn quaternion_matrix<T: RealField + Copy>(p: [T; 4]) -> Matrix3<T> {
    let [e0, e1, e2, e3] = p;
    let two: T = c(2.0);
    Matrix3::new(
        e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3,
        two * (e1 * e2 - e0 * e3),
        two * (e0 * e2 + e1 * e3),
        two * (e0 * e3 + e1 * e2),
        e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3,
        two * (e2 * e3 - e0 * e1),
        two * (e1 * e3 - e0 * e2),
        two * (e0 * e1 + e2 * e3),
        e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3,
    )
}

/// The product of fixed elementary rotations, by nalgebra's axis-angle.
fn rotations<T: RealField + Copy>(spec: &Spec, list: &[(Axis, model_spec::Scalar)]) -> Matrix3<T> {
    let mut r = Matrix3::identity();
    for (ax, ang) in list {
        let e = Rotation3::from_axis_angle(
            &Unit::new_unchecked(axis_vec::<T>(*ax)),
            c(spec.value(*ang)),
        );
        r *= e.matrix();
    }
    r
}

/// The rotation by `angle` about the unit axis `a`, Rodrigues' formula
/// written out: nalgebra's `from_axis_angle` returns the identity when the
/// angle compares equal to zero, which a dual number 0 + eps does, and
/// would drop the derivative there.
fn axis_angle<T: RealField + Copy>(a: &Vector3<T>, angle: T) -> Matrix3<T> {
    let (s, co) = (angle.sin(), angle.cos());
    let k = a.cross_matrix();
    Matrix3::identity() * co + k * s + a * a.transpose() * (T::one() - co)
}

/// Composes the joint chain: every body's frame at coordinates `y`.
pub fn frames<T: RealField + Copy>(spec: &Spec, y: &[T]) -> Vec<Frame<T>> {
    let mut out: Vec<Option<Frame<T>>> = vec![None; spec.bodies.len()];
    for &ji in &spec.tree_order {
        let j = &spec.joints[ji];
        let (oy, _) = spec.offsets(ji);
        let parent = match j.parent {
            Some(p) => out[p].expect("parents first"),
            None => Frame {
                a: Matrix3::identity(),
                r: Vector3::zeros(),
            },
        };
        let pre = rotations::<T>(spec, &j.pre_rotation);
        let origin = parent.r + parent.a * v3::<T>(spec, &j.origin);
        let f = match &j.kind {
            JointKind::Floating { .. } => Frame {
                a: quaternion_matrix([y[oy + 3], y[oy + 4], y[oy + 5], y[oy + 6]]),
                r: Vector3::new(y[oy], y[oy + 1], y[oy + 2]),
            },
            JointKind::Revolute { .. } => {
                let axis = spec.joint_axis(j);
                let ax = Vector3::new(c(axis[0]), c(axis[1]), c(axis[2]));
                Frame {
                    a: parent.a * pre * axis_angle(&ax, y[oy]),
                    r: origin,
                }
            }
            JointKind::Fixed => Frame {
                a: parent.a * pre,
                r: origin,
            },
            JointKind::Prismatic { .. } => {
                let axis = spec.joint_axis(j);
                let ax: Vector3<T> = Vector3::new(c(axis[0]), c(axis[1]), c(axis[2]));
                Frame {
                    a: parent.a * pre,
                    r: origin + parent.a * pre * ax * y[oy],
                }
            }
        };
        out[j.child] = Some(f);
    }
    out.into_iter()
        .map(|f| f.expect("tree covers all bodies"))
        .collect()
}

/// CoG positions in inertial axes.
pub fn cog_positions<T: RealField + Copy>(spec: &Spec, y: &[T]) -> Vec<Vector3<T>> {
    frames(spec, y)
        .iter()
        .zip(&spec.bodies)
        .map(|(f, b)| f.r + f.a * v3::<T>(spec, &b.cog))
        .collect()
}

/// Position of named point `i` in inertial axes.
pub fn point_position<T: RealField + Copy>(spec: &Spec, y: &[T], i: usize) -> Vector3<T> {
    let p = &spec.points[i];
    let f = frames(spec, y)[p.body];
    f.r + f.a * v3::<T>(spec, &p.at)
}

/// `ydot(y, z)`: the quaternion rate from `omega = 2 L(p) pdot` (Eq. 3.10),
/// as `pdot = 1/2 L^T omega`; everything else one to one.
pub fn ydot<T: RealField + Copy>(spec: &Spec, y: &[T], z: &[T]) -> Vec<T> {
    let mut out = Vec::with_capacity(y.len());
    let mut iz = 0;
    let mut iy = 0;
    for j in &spec.joints {
        match j.kind {
            JointKind::Floating { .. } => {
                out.extend_from_slice(&z[iz..iz + 3]);
                let (e0, e1, e2, e3) = (y[iy + 3], y[iy + 4], y[iy + 5], y[iy + 6]);
                #[rustfmt::skip]
                let l = nalgebra::Matrix3x4::new(
                    -e1, e0, e3, -e2,
                    -e2, -e3, e0, e1,
                    -e3, e2, -e1, e0,
                );
                let w = Vector3::new(z[iz + 3], z[iz + 4], z[iz + 5]);
                let pd = l.transpose() * w * c::<T>(0.5);
                out.extend(pd.iter().copied());
                iz += 6;
                iy += 7;
            }
            JointKind::Fixed => {}
            _ => {
                out.push(z[iz]);
                iz += 1;
                iy += 1;
            }
        }
    }
    out
}

fn vee<T: RealField + Copy>(s: &Matrix3<T>) -> Vector3<T> {
    Vector3::new(s[(2, 1)], s[(0, 2)], s[(1, 0)])
}

/// `y + eps ydot(y, z)`: coordinates carrying their time derivative, so that
/// any function of them returns its rate in the dual part.
fn along_ydot(spec: &Spec, y: &[f64], z: &[f64]) -> Vec<Dual64> {
    let yd = ydot(spec, y, z);
    y.iter()
        .zip(&yd)
        .map(|(a, b)| Dual64::new(*a, *b))
        .collect()
}

/// Body velocities by differentiating the composed positions along `ydot`:
/// CoG velocities (inertial axes) and angular velocities (body axes, from
/// `[omega]x = A^T Adot`).
pub fn velocities(spec: &Spec, y: &[f64], z: &[f64]) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let fr = frames(spec, &along_ydot(spec, y, z));
    let mut v = Vec::new();
    let mut w = Vec::new();
    for (f, b) in fr.iter().zip(&spec.bodies) {
        let cog = f.r + f.a * v3::<Dual64>(spec, &b.cog);
        v.push(cog.map(|e| e.eps));
        let a = f.a.map(|e| e.re);
        let adot = f.a.map(|e| e.eps);
        w.push(vee(&(a.transpose() * adot)));
    }
    (v, w)
}

/// Velocity of named point `i` (inertial axes).
pub fn point_velocity(spec: &Spec, y: &[f64], z: &[f64], i: usize) -> Vector3<f64> {
    point_position(spec, &along_ydot(spec, y, z), i).map(|e| e.eps)
}

/// Inertia tensor of body b about its CoG, in its body axes (a tensor
/// given in an inertia frame F is turned by `A_BF`).
pub fn inertia(spec: &Spec, b: usize) -> Matrix3<f64> {
    let body = &spec.bodies[b];
    let t = Matrix3::from_fn(|i, j| spec.value(body.inertia[i][j]));
    let a = rotations::<f64>(spec, &body.inertia_frame);
    a * t * a.transpose()
}

/// Per body, the Jacobians `J_vz` (3 x n_z, inertial axes) and `J_wz`
/// (3 x n_z, body axes), column by column from unit velocity vectors.
pub fn jacobians_z(spec: &Spec, y: &[f64]) -> Vec<(DMatrix<f64>, DMatrix<f64>)> {
    let nz = spec.n_z();
    let nb = spec.bodies.len();
    let mut out = vec![(DMatrix::zeros(3, nz), DMatrix::zeros(3, nz)); nb];
    for j in 0..nz {
        let mut e = vec![0.0; nz];
        e[j] = 1.0;
        let (v, w) = velocities(spec, y, &e);
        for b in 0..nb {
            out[b].0.set_column(j, &v[b]);
            out[b].1.set_column(j, &w[b]);
        }
    }
    out
}

/// Per body, the Jacobians `J_vy` and `J_wy` (3 x n_y) at (y, z), exactly,
/// with hyper-dual numbers: eps1 carries the time derivative along
/// `ydot(y, z)`, eps2 the perturbation of `y_k` (which also moves `ydot`).
pub fn jacobians_y(spec: &Spec, y: &[f64], z: &[f64]) -> Vec<(DMatrix<f64>, DMatrix<f64>)> {
    let ny = y.len();
    let nb = spec.bodies.len();
    let mut out = vec![(DMatrix::zeros(3, ny), DMatrix::zeros(3, ny)); nb];
    let zh: Vec<HyperDual64> = z.iter().map(|&x| HyperDual64::from_re(x)).collect();
    for k in 0..ny {
        let y2: Vec<HyperDual64> = y
            .iter()
            .enumerate()
            .map(|(i, &x)| HyperDual64::new(x, 0.0, if i == k { 1.0 } else { 0.0 }, 0.0))
            .collect();
        let yd = ydot(spec, &y2, &zh);
        let e1 = HyperDual64::new(0.0, 1.0, 0.0, 0.0);
        let yh: Vec<HyperDual64> = y2.iter().zip(&yd).map(|(a, b)| *a + e1 * *b).collect();
        let fr = frames(spec, &yh);
        for (b, (f, body)) in fr.iter().zip(&spec.bodies).enumerate() {
            let cog = f.r + f.a * v3::<HyperDual64>(spec, &body.cog);
            out[b].0.set_column(k, &cog.map(|e| e.eps1eps2));
            let (a, a2) = (f.a.map(|e| e.re), f.a.map(|e| e.eps2));
            let (ad, ad2) = (f.a.map(|e| e.eps1), f.a.map(|e| e.eps1eps2));
            out[b]
                .1
                .set_column(k, &vee(&(a2.transpose() * ad + a.transpose() * ad2)));
        }
    }
    out
}

/// The Jourdain terms of Eqs. 3.20-3.22 evaluated literally.
#[derive(Clone, Debug)]
pub struct Dynamics {
    /// Mass matrix.
    pub m: DMatrix<f64>,
    /// Apparent forces.
    pub q_app: DVector<f64>,
    /// Gyroscopic forces.
    pub q_gyro: DVector<f64>,
    /// Gravity forces.
    pub q_grav: DVector<f64>,
}

/// Evaluates M, q_app, q_gyro and q_grav numerically.
pub fn dynamics(spec: &Spec, y: &[f64], z: &[f64]) -> Dynamics {
    let nz = spec.n_z();
    let jz = jacobians_z(spec, y);
    let jy = jacobians_y(spec, y, z);
    let yd = DVector::from_vec(ydot(spec, y, z));
    let zv = DVector::from_column_slice(z);
    let g = Vector3::new(0.0, 0.0, -spec.value(spec.gravity));
    let mut m = DMatrix::zeros(nz, nz);
    let mut q_app = DVector::zeros(nz);
    let mut q_gyro = DVector::zeros(nz);
    let mut q_grav = DVector::zeros(nz);
    for (b, body) in spec.bodies.iter().enumerate() {
        let mass = spec.value(body.mass);
        let tb = inertia(spec, b);
        let t = DMatrix::from_fn(3, 3, |i, j| tb[(i, j)]);
        let (jv, jw) = &jz[b];
        let (jvy, jwy) = &jy[b];
        m += jv.transpose() * jv * mass + jw.transpose() * &t * jw;
        q_app -= jv.transpose() * (jvy * &yd) * mass + jw.transpose() * (&t * (jwy * &yd));
        let w = jw * &zv;
        let tw = &t * &w;
        let h = Vector3::new(w[0], w[1], w[2]).cross(&Vector3::new(tw[0], tw[1], tw[2]));
        q_gyro -= jw.transpose() * DVector::from_column_slice(h.as_slice());
        q_grav += jv.transpose() * DVector::from_column_slice((g * mass).as_slice());
    }
    Dynamics {
        m,
        q_app,
        q_gyro,
        q_grav,
    }
}
