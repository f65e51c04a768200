//! `bike-aim linearise`: a bicycle's equations of motion linearised about
//! upright straight running at speed v, in the form of the benchmark of
//! Meijaard et al. (2007),
//!
//! ```text
//! M q'' + v C1 q' + (g K0 + v^2 K2) q = f,   q = (roll phi, steer delta),
//! ```
//!
//! and the eigenvalues against speed with the weave and capsize speeds.
//!
//! How. The model is any spec with a floating root (the rear frame), one
//! steer joint, wheels that spin on revolute joints and two tyres that roll
//! without slip (`[[constraint]] type = "rolling"`). For a roll angle,
//! steer angle, their rates, a lean torque, a steer torque and the speed,
//! [`accelerations`] builds the consistent state (pitch and height from the
//! holonomic contact constraints by Newton, the velocities from `B z = 0`
//! and the three independent rates), solves the constrained dynamics of the
//! generated functions and returns (phi'', delta''). Running it in dual
//! numbers (forward mode, through the interpreter of the generated
//! programs: `codegen::program::Real`) gives its exact derivatives, and so
//! `M^-1` (by the torques), `K` and `C` (by the angles and the rates) at
//! v = 0 and v = 1; `K = g K0 + v^2 K2` and `C = v C1` hold for this
//! structure (checked at v = 2). The Newton solve's derivative is exact by
//! the implicit function theorem: the converged real part is corrected once
//! in dual numbers with the exact real Jacobian.
//!
//! Signs: this project's axes are x forward, y left, z up (DIN ISO 8855);
//! the benchmark's x forward, y right, z down. Roll is the same rotation in
//! both; steer about the upward steering axis is minus the benchmark's.
//! The matrices are reported in the benchmark's convention.

use nalgebra::{DMatrix, DVector, Matrix2, Matrix4};
use num_dual::{Dual64, DualNum};
use serde::Serialize;

use crate::interpreted::Interpreted;
use model_spec::{ConstraintKind, JointKind, Spec};

/// Why a spec cannot be linearised this way.
#[derive(Debug, thiserror::Error)]
pub enum LineariseError {
    /// The spec does not have the bicycle's structure.
    #[error("{0}")]
    Structure(String),
    /// A solve failed at the nominal motion.
    #[error("{0}")]
    Numeric(String),
}

/// A dual number the interpreter runs in (a newtype: the interpreter's
/// number trait and num-dual's type are both foreign here).
#[derive(Clone, Copy, Debug)]
struct D(Dual64);

macro_rules! op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for D {
            type Output = D;
            fn $f(self, o: D) -> D {
                D(self.0 $op o.0)
            }
        }
    };
}
op!(Add, add, +);
op!(Sub, sub, -);
op!(Mul, mul, *);
op!(Div, div, /);

impl std::ops::Neg for D {
    type Output = D;
    fn neg(self) -> D {
        D(-self.0)
    }
}

impl codegen::program::Real for D {
    fn from_f64(v: f64) -> Self {
        D(Dual64::from_re(v))
    }
    fn sin(self) -> Self {
        D(self.0.sin())
    }
    fn cos(self) -> Self {
        D(self.0.cos())
    }
    fn sqrt(self) -> Self {
        D(self.0.sqrt())
    }
    fn atan2(self, x: Self) -> Self {
        D(self.0.atan2(x.0))
    }
}

fn re(v: f64) -> Dual64 {
    Dual64::from_re(v)
}

/// Where the bicycle's quantities sit in y and z.
#[derive(Clone, Debug)]
pub struct Layout {
    ny: usize,
    nz: usize,
    /// Index in y of the root quaternion.
    quat: usize,
    /// Index in y of the root's height.
    height: usize,
    /// Index in z of the root's angular velocity (root axes).
    omega: usize,
    /// Steer coordinate in y and its rate in z.
    steer_y: usize,
    steer_z: usize,
    /// Spin rate of the rear wheel in z.
    rear_spin_z: usize,
    /// Rolling radius of the rear wheel (upright), m.
    rear_radius: f64,
    /// Gravity, m/s^2.
    g: f64,
    /// The steer joint's name.
    pub steer: String,
    /// The generated function of the root's attitude, `f_AI<root>`.
    attitude_fn: String,
}

impl Layout {
    /// Reads the bicycle's structure off `spec`: a floating root, two tyres
    /// rolling on wheels that spin on revolute joints, one more revolute
    /// joint (the steer, or the one named `steer`) that carries the front
    /// wheel, fixed joints, and nothing else.
    pub fn of(spec: &Spec, steer: Option<&str>) -> Result<Layout, LineariseError> {
        let bad = |m: String| Err(LineariseError::Structure(m));
        let Some(root) = spec.floating_joint() else {
            return bad("linearise needs a floating root (the rear frame)".into());
        };
        let rolling: Vec<usize> = spec
            .constraints
            .iter()
            .filter_map(|c| match c.kind {
                ConstraintKind::Rolling { tyre } => Some(tyre),
                _ => None,
            })
            .collect();
        if rolling.len() != 2 || spec.constraints.len() != 2 {
            return bad(format!(
                "linearise needs exactly two constraints, both `rolling` (two tyres on the ground); the spec has {} constraint(s), {} rolling",
                spec.constraints.len(),
                rolling.len()
            ));
        }
        let wheel_joints: Vec<usize> = rolling
            .iter()
            .map(|&t| {
                let w = spec.tyres[t].wheel;
                spec.joints
                    .iter()
                    .position(|j| j.child == w)
                    .expect("validated")
            })
            .collect();
        let root_body = root.child;
        let others: Vec<usize> = (0..spec.joints.len())
            .filter(|&j| {
                !matches!(
                    spec.joints[j].kind,
                    JointKind::Floating { .. } | JointKind::Fixed
                ) && !wheel_joints.contains(&j)
            })
            .collect();
        let steer_j = match (steer, others.as_slice()) {
            (Some(n), _) => match spec.joints.iter().position(|j| j.name == n) {
                Some(j) if others.contains(&j) => j,
                _ => {
                    return bad(format!(
                        "no steer joint `{n}` (a revolute joint that is not a wheel's)"
                    ));
                }
            },
            (None, [j]) => *j,
            (None, _) => {
                return bad(format!(
                    "linearise needs exactly one joint besides the root and the wheels (the steer); the spec has {}: {}",
                    others.len(),
                    others
                        .iter()
                        .map(|&j| spec.joints[j].name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
        };
        if others.len() != 1 {
            return bad(format!(
                "linearise handles a floating root, one steer joint and wheel spins; joint `{}` is none of them",
                others
                    .iter()
                    .map(|&j| spec.joints[j].name.as_str())
                    .find(|n| *n != spec.joints[steer_j].name)
                    .unwrap_or("?")
            ));
        }
        if !matches!(spec.joints[steer_j].kind, JointKind::Revolute { .. }) {
            return bad(format!(
                "the steer joint `{}` must be revolute",
                spec.joints[steer_j].name
            ));
        }
        // The rear wheel is the one the steer joint does not carry.
        let steered = |mut b: usize| loop {
            let ji = spec
                .joints
                .iter()
                .position(|x| x.child == b)
                .expect("validated");
            if ji == steer_j {
                return true;
            }
            match spec.joints[ji].parent {
                Some(p) if p != root_body => b = p,
                _ => return false,
            }
        };
        let carried: Vec<bool> = rolling
            .iter()
            .map(|&t| steered(spec.tyres[t].wheel))
            .collect();
        let rear = match carried.as_slice() {
            [false, true] => 0,
            [true, false] => 1,
            _ => {
                return bad(format!(
                    "linearise needs one wheel on the steer joint `{}` and one not",
                    spec.joints[steer_j].name
                ));
            }
        };
        let root_j = spec
            .joints
            .iter()
            .position(|j| matches!(j.kind, JointKind::Floating { .. }))
            .unwrap();
        let (oy_root, oz_root) = spec.offsets(root_j);
        let (steer_y, steer_z) = spec.offsets(steer_j);
        let (_, rear_spin_z) = spec.offsets(wheel_joints[rear]);
        let tyre = &spec.tyres[rolling[rear]];
        Ok(Layout {
            ny: spec.n_y(),
            nz: spec.n_z(),
            quat: oy_root + 3,
            height: oy_root + 2,
            omega: oz_root + 3,
            steer_y,
            steer_z,
            rear_spin_z,
            rear_radius: spec.value(tyre.crown_circle_radius) + spec.value(tyre.crown_radius),
            g: spec.value(spec.gravity),
            steer: spec.joints[steer_j].name.clone(),
            attitude_fn: format!("f_AI{}", spec.bodies[root_body].id),
        })
    }
}

/// y for roll `phi`, pitch `theta` (A = R_x(phi) R_y(theta), no yaw),
/// root height `h`, steer `delta`, everything else 0.
fn pose(l: &Layout, phi: Dual64, theta: Dual64, h: Dual64, delta: Dual64) -> Vec<D> {
    let half = re(0.5);
    let (cp, sp) = ((phi * half).cos(), (phi * half).sin());
    let (ct, st) = ((theta * half).cos(), (theta * half).sin());
    let mut y = vec![D(re(0.0)); l.ny];
    y[l.height] = D(h);
    // q_x(phi) q_y(theta)
    y[l.quat] = D(cp * ct);
    y[l.quat + 1] = D(sp * ct);
    y[l.quat + 2] = D(cp * st);
    y[l.quat + 3] = D(sp * st);
    y[l.steer_y] = D(delta);
    y
}

fn dvec(v: &[D]) -> DVector<Dual64> {
    DVector::from_iterator(v.len(), v.iter().map(|d| d.0))
}

fn lift(v: &[Dual64]) -> Vec<D> {
    v.iter().map(|&x| D(x)).collect()
}

/// (phi'', delta'') for the roll and steer angles and rates `q` (phi,
/// delta, phi', delta'), the lean and steer torques `f` and the speed `v`,
/// in dual numbers.
pub fn accelerations(
    ev: &Interpreted,
    l: &Layout,
    q: [Dual64; 4],
    f: [Dual64; 2],
    v: f64,
) -> Result<[Dual64; 2], LineariseError> {
    let [phi, delta, phid, deltad] = q;
    let residual = |theta: Dual64, h: Dual64| {
        let y = pose(l, phi, theta, h, delta);
        let r = ev.run_in("constraint_residual", &[&y]);
        [r[0][0].0, r[0][1].0]
    };
    // Newton on the real parts, the exact Jacobian by seeding each unknown.
    // Start level, with the lower contact on the ground.
    let start = residual(re(0.0), re(0.0));
    let (mut theta, mut h) = (0.0, -start[0].re.min(start[1].re));
    let mut jac = Matrix2::zeros();
    for it in 0.. {
        let d_theta = residual(Dual64::new(theta, 1.0), re(h));
        let d_h = residual(re(theta), Dual64::new(h, 1.0));
        jac = Matrix2::new(d_theta[0].eps, d_h[0].eps, d_theta[1].eps, d_h[1].eps);
        let phi_re = nalgebra::Vector2::new(d_theta[0].re, d_theta[1].re);
        let step = jac.lu().solve(&phi_re).ok_or_else(|| {
            LineariseError::Numeric("the contact constraints' Jacobian is singular".into())
        })?;
        theta -= step[0];
        h -= step[1];
        if step.norm() < 1e-15 || it > 40 {
            if it > 40 {
                return Err(LineariseError::Numeric(
                    "the contact constraints did not converge (no upright pose with both wheels on the ground)".into(),
                ));
            }
            break;
        }
    }
    // The implicit function theorem's correction in dual numbers.
    let r = residual(re(theta), re(h));
    let inv = jac.try_inverse().expect("checked nonsingular");
    let theta = re(theta) - (r[0] * re(inv[(0, 0)]) + r[1] * re(inv[(0, 1)]));
    let h = re(h) - (r[0] * re(inv[(1, 0)]) + r[1] * re(inv[(1, 1)]));
    let y = pose(l, phi, theta, h, delta);
    // The root's attitude A_IB from the generated orientation function.
    let a_rows = &ev.run_in(&l.attitude_fn, &[&y])[0];
    let a = |i: usize, j: usize| a_rows[3 * i + j].0;
    // Velocities: B z = 0 plus the roll rate, the steer rate and the speed.
    let b_rows = ev.run_in("constraint_jacobian", &[&y]);
    let nz = l.nz;
    let nc = b_rows[0].len() / nz;
    if nc + 3 != nz {
        return Err(LineariseError::Structure(format!(
            "linearise needs {} velocity constraints for {} velocities (three independent speeds), the model has {nc}",
            nz - 3,
            nz
        )));
    }
    let (w1, w3) = (l.omega, l.omega + 2);
    let mut sys = DMatrix::from_element(nz, nz, re(0.0));
    let mut rhs = DVector::from_element(nz, re(0.0));
    for i in 0..nc {
        for j in 0..nz {
            sys[(i, j)] = b_rows[0][i * nz + j].0;
        }
    }
    // phi' cos(phi) = -A_20 omega_z + A_22 omega_x (A' = A [omega]x).
    sys[(nc, w1)] = a(2, 2);
    sys[(nc, w3)] = -a(2, 0);
    rhs[nc] = phid * phi.cos();
    sys[(nc + 1, l.steer_z)] = re(1.0);
    rhs[nc + 1] = deltad;
    sys[(nc + 2, l.rear_spin_z)] = re(1.0);
    rhs[nc + 2] = re(v / l.rear_radius);
    let z = sys.lu().solve(&rhs).ok_or_else(|| {
        LineariseError::Numeric(
            "the velocity constraints are singular at the nominal motion".into(),
        )
    })?;
    let zd: Vec<D> = lift(z.as_slice());
    // Constrained accelerations.
    let d = ev.run_in("dynamics", &[&y, &zd]);
    let m = DMatrix::from_iterator(nz, nz, d[0].iter().map(|x| x.0)).transpose();
    let mut qv = dvec(&d[1]) + dvec(&d[2]) + dvec(&d[3]);
    // The lean torque: a moment T_phi about the inertial x axis on the
    // root, A^T e_x T_phi in root axes; the steer torque on its coordinate.
    for k in 0..3 {
        qv[w1 + k] += a(0, k) * f[0];
    }
    qv[l.steer_z] += f[1];
    let b = DMatrix::from_iterator(nz, nc, b_rows[0].iter().map(|x| x.0)).transpose();
    let bias = dvec(&ev.run_in("constraint_bias", &[&y, &zd])[0]);
    let mut kkt = DMatrix::from_element(nz + nc, nz + nc, re(0.0));
    kkt.view_mut((0, 0), (nz, nz)).copy_from(&m);
    kkt.view_mut((0, nz), (nz, nc)).copy_from(&b.transpose());
    kkt.view_mut((nz, 0), (nc, nz)).copy_from(&b);
    let mut r = DVector::from_element(nz + nc, re(0.0));
    r.rows_mut(0, nz).copy_from(&qv);
    r.rows_mut(nz, nc).copy_from(&(-bias));
    let sol = kkt
        .lu()
        .solve(&r)
        .ok_or_else(|| LineariseError::Numeric("the constrained dynamics are singular".into()))?;
    let zdot = sol.rows(0, nz);
    // phi'' from d/dt (phi' cos phi) = d/dt (-A_20 w_z + A_22 w_x).
    let om = [z[w1], z[w1 + 1], z[w3]];
    let ad20 = a(2, 1) * om[2] - a(2, 2) * om[1];
    let ad22 = -a(2, 0) * om[1] + a(2, 1) * om[0];
    let rate = -ad20 * om[2] - a(2, 0) * zdot[w3] + ad22 * om[0] + a(2, 2) * zdot[w1];
    let phidd = (rate + phid * phid * phi.sin()) / phi.cos();
    Ok([phidd, zdot[l.steer_z]])
}

/// The benchmark's matrices, in its sign convention.
#[derive(Clone, Debug, Serialize)]
pub struct Benchmark {
    /// Mass matrix, rows (roll, steer).
    pub m: [[f64; 2]; 2],
    /// Velocity-proportional damping-like matrix.
    pub c1: [[f64; 2]; 2],
    /// Gravity-proportional stiffness.
    pub k0: [[f64; 2]; 2],
    /// Velocity-squared-proportional stiffness.
    pub k2: [[f64; 2]; 2],
    /// Gravity used, m/s^2.
    pub g: f64,
    /// Largest relative miss of K(2) = g K0 + 4 K2 and C(2) = 2 C1 (the
    /// form's own check).
    pub form_check: f64,
}

/// M^-1, K and C at speed v (this project's signs): the exact Jacobian of
/// [`accelerations`] at the upright straight motion.
fn mck(ev: &Interpreted, l: &Layout, v: f64) -> Result<[Matrix2<f64>; 3], LineariseError> {
    let mut jac = [[0.0; 6]; 2];
    for k in 0..6 {
        let seed = |i: usize| Dual64::new(0.0, if i == k { 1.0 } else { 0.0 });
        let out = accelerations(
            ev,
            l,
            [seed(0), seed(1), seed(2), seed(3)],
            [seed(4), seed(5)],
            v,
        )?;
        jac[0][k] = out[0].eps;
        jac[1][k] = out[1].eps;
    }
    let block = |c: usize| Matrix2::new(jac[0][c], jac[0][c + 1], jac[1][c], jac[1][c + 1]);
    let m = block(4).try_inverse().ok_or_else(|| {
        LineariseError::Numeric("the torques do not move roll and steer independently".into())
    })?;
    Ok([m, -(m * block(0)), -(m * block(2))])
}

/// The benchmark's M, C1, K0 and K2 of the bicycle `ev` (see the module doc).
pub fn benchmark(ev: &Interpreted, l: &Layout) -> Result<Benchmark, LineariseError> {
    let [m, k0g, _] = mck(ev, l, 0.0)?;
    let [_, k1, c1] = mck(ev, l, 1.0)?;
    let [_, k2v, c2v] = mck(ev, l, 2.0)?;
    let k2 = k1 - k0g;
    let miss = |a: Matrix2<f64>, b: Matrix2<f64>| (a - b).abs().max() / b.abs().max().max(1e-300);
    let form_check = miss(k2v, k0g + k2 * 4.0).max(miss(c2v, c1 * 2.0));
    // To the benchmark's signs: steer reversed.
    let t = Matrix2::new(1.0, 0.0, 0.0, -1.0);
    let to = |a: Matrix2<f64>| {
        let b = t * a * t;
        [[b[(0, 0)], b[(0, 1)]], [b[(1, 0)], b[(1, 1)]]]
    };
    Ok(Benchmark {
        m: to(m),
        c1: to(c1),
        k0: to(k0g / l.g),
        k2: to(k2),
        g: l.g,
        form_check,
    })
}

fn m2(a: &[[f64; 2]; 2]) -> Matrix2<f64> {
    Matrix2::new(a[0][0], a[0][1], a[1][0], a[1][1])
}

impl Benchmark {
    /// The eigenvalues of the linearised motion at speed v, sorted by real
    /// part then imaginary part: roots of det(M s^2 + v C1 s + g K0 + v^2 K2).
    pub fn eigenvalues(&self, v: f64) -> Vec<(f64, f64)> {
        let mut e: Vec<(f64, f64)> = self
            .state_matrix(v)
            .complex_eigenvalues()
            .iter()
            .map(|c| (c.re, c.im))
            .collect();
        e.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        e
    }

    /// The state matrix A(v) of x' = A x, x = (phi, delta, phi', delta'),
    /// unforced.
    pub fn state_matrix(&self, v: f64) -> Matrix4<f64> {
        let m = m2(&self.m);
        let minv = m.try_inverse().expect("M is positive definite");
        let k = minv * (m2(&self.k0) * self.g + m2(&self.k2) * (v * v));
        let c = minv * m2(&self.c1) * v;
        let mut a = Matrix4::zeros();
        a[(0, 2)] = 1.0;
        a[(1, 3)] = 1.0;
        for i in 0..2 {
            for j in 0..2 {
                a[(2 + i, j)] = -k[(i, j)];
                a[(2 + i, 2 + j)] = -c[(i, j)];
            }
        }
        a
    }

    /// The largest real part at speed v: the motion is asymptotically
    /// stable where it is negative.
    pub fn growth(&self, v: f64) -> f64 {
        self.eigenvalues(v)
            .iter()
            .map(|e| e.0)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The speeds in (lo, hi) where the largest real part changes sign, by
    /// a scan at `step` and bisection to 1e-13 m/s: falling (the weave
    /// speed, stability begins) and rising (the capsize speed, it ends).
    pub fn stability_bounds(&self, lo: f64, hi: f64, step: f64) -> Vec<(f64, bool)> {
        let mut out = Vec::new();
        let n = ((hi - lo) / step).ceil() as usize;
        let mut a = lo;
        let mut ga = self.growth(a);
        for i in 1..=n {
            let b = (lo + i as f64 * step).min(hi);
            let gb = self.growth(b);
            if (ga < 0.0) != (gb < 0.0) {
                let (mut x0, mut x1) = (a, b);
                while x1 - x0 > 1e-13 {
                    let mid = 0.5 * (x0 + x1);
                    if (self.growth(mid) < 0.0) == (ga < 0.0) {
                        x0 = mid;
                    } else {
                        x1 = mid;
                    }
                }
                out.push((0.5 * (x0 + x1), gb < 0.0));
            }
            a = b;
            ga = gb;
        }
        out
    }
}
