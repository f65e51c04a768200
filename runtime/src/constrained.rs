//! Constrained dynamics of a model whose spec declares constraints (tyres
//! that touch the ground or roll on it, loop closures): the accelerations
//! and constraint forces of
//!
//! ```text
//! M(y) zdot = q(y, z) + B(y)^T lambda,    B(y) zdot + b(y, z) = 0,
//! ```
//!
//! (`B` the generated `constraint_jacobian`, `b` its velocity term
//! `constraint_bias`), by the Schur complement of the KKT system on the
//! Cholesky factor of M; and a fixed-step RK4 whose drift is removed after
//! each step by projection: the positions back onto `phi(y) = 0` (Gauss-
//! Newton along the velocity directions), the velocities onto `B z = 0` in
//! the metric of M (the kinetic energy's own), the quaternion onto the unit
//! sphere. `lambda` are the constraint forces: for a rolling tyre the force
//! of the ground on the wheel at its contact, inertial axes, N.
//!
//! Sizes are const generics, so the compiled models run without allocation
//! (`ConstrainedModel`, implemented for the Whipple benchmark bicycle in
//! [`whipple`]).

/// A model with constraints: `NY` coordinates, `NZ` velocities, `NC`
/// velocity-constraint rows of which the first `NH` are holonomic.
pub trait ConstrainedModel<const NY: usize, const NZ: usize, const NC: usize, const NH: usize> {
    /// Index in y of the root quaternion, if the root floats.
    fn quaternion_at(&self) -> Option<usize>;
    /// M(y), all of it, and q = q_app + q_gyro + q_grav.
    fn dynamics(&self, y: &[f64; NY], z: &[f64; NZ], m: &mut [[f64; NZ]; NZ], q: &mut [f64; NZ]);
    /// ydot(y, z), linear in z.
    fn ydot(&self, y: &[f64; NY], z: &[f64; NZ], out: &mut [f64; NY]);
    /// The holonomic residuals phi(y).
    fn residual(&self, y: &[f64; NY], out: &mut [f64; NH]);
    /// B(y).
    fn jacobian(&self, y: &[f64; NY], out: &mut [[f64; NZ]; NC]);
    /// b(y, z) = (dB/dt) z.
    fn bias(&self, y: &[f64; NY], z: &[f64; NZ], out: &mut [f64; NC]);

    /// The right-hand side at a state: ydot, zdot and the constraint forces;
    /// `q_extra` is added to the active forces (a steer torque, a push).
    fn derivatives(
        &self,
        s: &State<NY, NZ>,
        q_extra: &[f64; NZ],
    ) -> Result<([f64; NY], [f64; NZ], [f64; NC]), ConstraintError> {
        let mut m = [[0.0; NZ]; NZ];
        let mut q = [0.0; NZ];
        let mut b = [[0.0; NZ]; NC];
        let mut bias = [0.0; NC];
        self.constrained_dynamics(&s.y, &s.z, &mut m, &mut q, &mut b, &mut bias);
        for (qi, e) in q.iter_mut().zip(q_extra) {
            *qi += e;
        }
        let (zd, lambda) = accelerations(m, &q, &b, &bias)?;
        let mut yd = [0.0; NY];
        self.ydot(&s.y, &s.z, &mut yd);
        Ok((yd, zd, lambda))
    }

    /// M, q, B and b at once (a right-hand side's inputs); by default by
    /// the separate functions, overridden where the generated code has them
    /// fused.
    fn constrained_dynamics(
        &self,
        y: &[f64; NY],
        z: &[f64; NZ],
        m: &mut [[f64; NZ]; NZ],
        q: &mut [f64; NZ],
        b: &mut [[f64; NZ]; NC],
        bias: &mut [f64; NC],
    ) {
        self.dynamics(y, z, m, q);
        self.jacobian(y, b);
        self.bias(y, z, bias);
    }

    /// M(y) alone (the velocity projection's metric); by default from
    /// [`ConstrainedModel::dynamics`] at zero velocity.
    fn mass_matrix(&self, y: &[f64; NY], m: &mut [[f64; NZ]; NZ]) {
        let mut q = [0.0; NZ];
        self.dynamics(y, &[0.0; NZ], m, &mut q);
    }

    /// Moves the positions `y` onto `phi = 0` where a residual exceeds
    /// `tol`: up to two Gauss-Newton steps along `ydot(y, du)`, `du` the
    /// least-norm velocity correction of the holonomic rows; the quaternion
    /// back onto |p| = 1 in any case.
    fn project_positions(&self, y: &mut [f64; NY], tol: f64) -> Result<(), ConstraintError> {
        let mut b = [[0.0; NZ]; NC];
        for _ in 0..2 {
            let mut phi = [0.0; NH];
            self.residual(y, &mut phi);
            if NH == 0 || phi.iter().all(|p| p.abs() < tol) {
                break;
            }
            self.jacobian(y, &mut b);
            // du = -B_h^T (B_h B_h^T)^-1 phi, B_h the holonomic rows.
            let s_h = Factor::new(gram::<NH, NC, NZ>(&b)).ok_or(ConstraintError::Dependent)?;
            let mut w = phi;
            s_h.forward(&mut w);
            s_h.backward(&mut w);
            let mut du = [0.0; NZ];
            for (row, w) in b.iter().zip(&w) {
                for (d, r) in du.iter_mut().zip(row) {
                    *d -= r * w;
                }
            }
            let mut dy = [0.0; NY];
            self.ydot(y, &du, &mut dy);
            for (y, d) in y.iter_mut().zip(dy) {
                *y += d;
            }
            normalise_quaternion(self.quaternion_at(), y);
        }
        normalise_quaternion(self.quaternion_at(), y);
        Ok(())
    }

    /// Moves `s` back onto the constraints: the positions onto `phi = 0`
    /// ([`ConstrainedModel::project_positions`] to 1e-14), the quaternion
    /// onto |p| = 1, the velocities onto `B z = 0` in the metric of M.
    fn project(&self, s: &mut State<NY, NZ>) -> Result<(), ConstraintError> {
        self.project_positions(&mut s.y, 1e-14)?;
        let mut b = [[0.0; NZ]; NC];
        let mut m = [[0.0; NZ]; NZ];
        self.mass_matrix(&s.y, &mut m);
        self.jacobian(&s.y, &mut b);
        let schur = Schur::new(m, &b)?;
        // z - M^-1 B^T mu with (B M^-1 B^T) mu = B z.
        let mut mu = [0.0; NC];
        for (mu, row) in mu.iter_mut().zip(&b) {
            *mu = dot(row, &s.z);
        }
        schur.s_solve(&mut mu);
        let dz = schur.minv_bt_times(&mu);
        for (z, d) in s.z.iter_mut().zip(dz) {
            *z -= d;
        }
        Ok(())
    }

    /// One classical RK4 step of length `h` with the extra force held, then
    /// the projection; returns the constraint forces at the step's start.
    fn step(
        &self,
        s: &mut State<NY, NZ>,
        h: f64,
        q_extra: &[f64; NZ],
    ) -> Result<[f64; NC], ConstraintError> {
        let at = |s0: &State<NY, NZ>, k: &([f64; NY], [f64; NZ]), f: f64| {
            let mut out = *s0;
            for i in 0..NY {
                out.y[i] += f * k.0[i];
            }
            for i in 0..NZ {
                out.z[i] += f * k.1[i];
            }
            out
        };
        let (y1, z1, lambda) = self.derivatives(s, q_extra)?;
        let k1 = (y1, z1);
        let (y2, z2, _) = self.derivatives(&at(s, &k1, h / 2.0), q_extra)?;
        let k2 = (y2, z2);
        let (y3, z3, _) = self.derivatives(&at(s, &k2, h / 2.0), q_extra)?;
        let k3 = (y3, z3);
        let (y4, z4, _) = self.derivatives(&at(s, &k3, h), q_extra)?;
        for i in 0..NY {
            s.y[i] += h / 6.0 * (k1.0[i] + 2.0 * k2.0[i] + 2.0 * k3.0[i] + y4[i]);
        }
        for i in 0..NZ {
            s.z[i] += h / 6.0 * (k1.1[i] + 2.0 * k2.1[i] + 2.0 * k3.1[i] + z4[i]);
        }
        self.project(s)?;
        if !s.y.iter().chain(&s.z).all(|v| v.is_finite()) {
            return Err(ConstraintError::NonFinite);
        }
        Ok(lambda)
    }
}

/// Why the constrained accelerations cannot be had.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ConstraintError {
    /// M is not positive definite.
    #[error("mass matrix not positive definite")]
    MassMatrix,
    /// The constraints are dependent here (B M^-1 B^T singular): e.g. a
    /// wheel lying flat.
    #[error("constraints are dependent at this state (B M^-1 B^T singular)")]
    Dependent,
    /// Kane's dependent speeds stop following from the independent ones
    /// (the dependent columns of B singular, det B_d through zero): a
    /// motion the chosen partition cannot describe, e.g. a crank-rocker
    /// with the rocker's rate independent at the rocker's dead centre.
    #[error(
        "the independent speeds stop being independent here (det B_d through zero): name others in the spec's `independent_speeds`"
    )]
    IndependentSpeeds,
    /// The state became NaN or infinite.
    #[error("non-finite state")]
    NonFinite,
}

/// The accelerations and constraint forces for M, q (all active forces),
/// B and b: `zdot = M^-1 (q + B^T lambda)` with
/// `(B M^-1 B^T) lambda = -b - B M^-1 q`.
pub fn accelerations<const NZ: usize, const NC: usize>(
    m: [[f64; NZ]; NZ],
    q: &[f64; NZ],
    b: &[[f64; NZ]; NC],
    bias: &[f64; NC],
) -> Result<([f64; NZ], [f64; NC]), ConstraintError> {
    let schur = Schur::new(m, b)?;
    // w = L^-1 q; B M^-1 q = Y^T w.
    let mut w = *q;
    schur.l.forward(&mut w);
    let mut lambda = [0.0; NC];
    for ((l, y), c) in lambda.iter_mut().zip(&schur.yt).zip(bias) {
        *l = -c - dot(y, &w);
    }
    schur.s_solve(&mut lambda);
    // zdot = L^-T (w + Y lambda).
    schur.add_y_times(&lambda, &mut w);
    schur.l.backward(&mut w);
    Ok((w, lambda))
}

/// The factors both the accelerations and the velocity projection need, on
/// fixed-size arrays (nalgebra's generic Cholesky and solves took 1.3 of
/// the 1.8 us of a Whipple right-hand side): M's Cholesky factor `L`
/// (M = L L^T), `Y = L^-1 B^T` (stored by columns, `yt[c]`), and the
/// Cholesky factor of the Schur complement `B M^-1 B^T = Y^T Y`, which
/// therefore needs forward substitutions only. The factors keep the
/// reciprocals of their diagonals, and the NC columns of Y are substituted
/// row by row together: independent chains instead of one serial chain of
/// divisions per column.
struct Schur<const NZ: usize, const NC: usize> {
    l: Factor<NZ>,
    yt: [[f64; NZ]; NC],
    s: Factor<NC>,
}

impl<const NZ: usize, const NC: usize> Schur<NZ, NC> {
    fn new(m: [[f64; NZ]; NZ], b: &[[f64; NZ]; NC]) -> Result<Self, ConstraintError> {
        let l = Factor::new(m).ok_or(ConstraintError::MassMatrix)?;
        let mut yt = *b;
        for i in 0..NZ {
            for y in yt.iter_mut() {
                let mut v = y[i];
                for k in 0..i {
                    v -= l.a[i][k] * y[k];
                }
                y[i] = v * l.inv_diag[i];
            }
        }
        let s = Factor::new(gram::<NC, NC, NZ>(&yt)).ok_or(ConstraintError::Dependent)?;
        Ok(Schur { l, yt, s })
    }

    /// x = (B M^-1 B^T)^-1 x.
    fn s_solve(&self, x: &mut [f64; NC]) {
        self.s.forward(x);
        self.s.backward(x);
    }

    /// x += Y mu.
    fn add_y_times(&self, mu: &[f64; NC], x: &mut [f64; NZ]) {
        for (y, m) in self.yt.iter().zip(mu) {
            for (x, y) in x.iter_mut().zip(y) {
                *x += y * m;
            }
        }
    }

    /// M^-1 B^T mu = L^-T (Y mu).
    fn minv_bt_times(&self, mu: &[f64; NC]) -> [f64; NZ] {
        let mut x = [0.0; NZ];
        self.add_y_times(mu, &mut x);
        self.l.backward(&mut x);
        x
    }
}

fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

/// The lower triangle of `A A^T` for the first `R` of the `M` rows `rows`
/// (what [`Factor`] reads): `B_h B_h^T` of the position step, `Y^T Y` of
/// the Schur complement.
fn gram<const R: usize, const M: usize, const N: usize>(rows: &[[f64; N]; M]) -> [[f64; R]; R] {
    let mut g = [[0.0; R]; R];
    for i in 0..R {
        for j in 0..=i {
            g[i][j] = dot(&rows[i], &rows[j]);
        }
    }
    g
}

/// The lower Cholesky factor L of a symmetric positive definite matrix
/// (A = L L^T) and the reciprocals of its diagonal.
struct Factor<const N: usize> {
    /// L in the lower triangle (the upper one is A's, unread).
    a: [[f64; N]; N],
    inv_diag: [f64; N],
}

impl<const N: usize> Factor<N> {
    /// Factorises A, reading its lower triangle; None where a pivot is not
    /// positive.
    fn new(mut a: [[f64; N]; N]) -> Option<Self> {
        let mut inv_diag = [0.0; N];
        for j in 0..N {
            let mut d = a[j][j];
            for k in 0..j {
                d -= a[j][k] * a[j][k];
            }
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            let r = 1.0 / d.sqrt();
            inv_diag[j] = r;
            for i in j + 1..N {
                let mut v = a[i][j];
                for k in 0..j {
                    v -= a[i][k] * a[j][k];
                }
                a[i][j] = v * r;
            }
        }
        Some(Factor { a, inv_diag })
    }

    /// x = L^-1 x.
    fn forward(&self, x: &mut [f64; N]) {
        for i in 0..N {
            let mut v = x[i];
            for k in 0..i {
                v -= self.a[i][k] * x[k];
            }
            x[i] = v * self.inv_diag[i];
        }
    }

    /// x = L^-T x.
    fn backward(&self, x: &mut [f64; N]) {
        for i in (0..N).rev() {
            let mut v = x[i];
            for k in i + 1..N {
                v -= self.a[k][i] * x[k];
            }
            x[i] = v * self.inv_diag[i];
        }
    }
}

/// A state and its time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<const NY: usize, const NZ: usize> {
    /// Generalized coordinates.
    pub y: [f64; NY],
    /// Generalized velocities.
    pub z: [f64; NZ],
}

fn normalise_quaternion<const NY: usize>(at: Option<usize>, y: &mut [f64; NY]) {
    if let Some(a) = at {
        let n = y[a..a + 4].iter().map(|e| e * e).sum::<f64>().sqrt();
        y[a..a + 4].iter_mut().for_each(|e| *e /= n);
    }
}

/// The Whipple benchmark bicycle's generated functions as a constrained
/// model.
pub mod whipple {
    use generated::whipple::{self as w, Model, N_HOLONOMIC, N_Y, N_Z};

    /// Number of velocity-constraint rows.
    pub const N_C: usize = w::CONSTRAINT_ROWS.len();

    /// Number of holonomic rows.
    pub const N_H: usize = N_HOLONOMIC;

    /// q = q_app + q_gyro + q_grav.
    fn sum(qa: &[f64; N_Z], qg: &[f64; N_Z], qw: &[f64; N_Z]) -> [f64; N_Z] {
        std::array::from_fn(|i| qa[i] + qg[i] + qw[i])
    }

    impl super::ConstrainedModel<N_Y, N_Z, N_C, N_H> for Model {
        fn quaternion_at(&self) -> Option<usize> {
            w::QUATERNION_AT
        }

        fn dynamics(
            &self,
            y: &[f64; N_Y],
            z: &[f64; N_Z],
            m: &mut [[f64; N_Z]; N_Z],
            q: &mut [f64; N_Z],
        ) {
            let (mut qa, mut qg, mut qw) = ([0.0; N_Z], [0.0; N_Z], [0.0; N_Z]);
            // The generated code writes all of M (zeros and the mirrored
            // lower triangle included).
            w::dynamics(self, y, z, m, &mut qa, &mut qg, &mut qw);
            *q = sum(&qa, &qg, &qw);
        }

        fn mass_matrix(&self, y: &[f64; N_Y], m: &mut [[f64; N_Z]; N_Z]) {
            w::mass_matrix(self, y, m);
        }

        fn constrained_dynamics(
            &self,
            y: &[f64; N_Y],
            z: &[f64; N_Z],
            m: &mut [[f64; N_Z]; N_Z],
            q: &mut [f64; N_Z],
            b: &mut [[f64; N_Z]; N_C],
            bias: &mut [f64; N_C],
        ) {
            // One program for all six (1,300 operations against 1,522 for
            // dynamics, constraint_jacobian and constraint_bias apart).
            let (mut qa, mut qg, mut qw) = ([0.0; N_Z], [0.0; N_Z], [0.0; N_Z]);
            w::constrained_dynamics(self, y, z, m, &mut qa, &mut qg, &mut qw, b, bias);
            *q = sum(&qa, &qg, &qw);
        }

        fn ydot(&self, y: &[f64; N_Y], z: &[f64; N_Z], out: &mut [f64; N_Y]) {
            w::ydot(self, y, z, out);
        }

        fn residual(&self, y: &[f64; N_Y], out: &mut [f64; N_H]) {
            w::constraint_residual(self, y, out);
        }

        fn jacobian(&self, y: &[f64; N_Y], out: &mut [[f64; N_Z]; N_C]) {
            w::constraint_jacobian(self, y, out);
        }

        fn bias(&self, y: &[f64; N_Y], z: &[f64; N_Z], out: &mut [f64; N_C]) {
            w::constraint_bias(self, y, z, out);
        }
    }
}
