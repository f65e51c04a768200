//! Constrained dynamics in minimal speeds (Kane's method): the state is the
//! coordinates `y` and the independent speeds `u` only, the dependent
//! speeds follow from the velocity constraints (`z = N(y) u`, generated
//! `kane_speeds`), and one generated program (`kane_dynamics`) gives a whole
//! right-hand side, ydot and udot, with the constraints' linear algebra
//! folded into it at generation time.
//!
//! Against [`crate::constrained`]'s index reduction (the KKT system solved
//! at every stage, the velocities projected back after each step) the
//! velocity constraints here hold by construction at every stage; only the
//! holonomic residuals `phi(y)` drift, by the integration error, and are
//! corrected after a step where they exceed a tolerance
//! ([`ConstrainedModel::project_positions`]). The constraint forces are not
//! part of the right-hand side; [`KaneModel::constraint_forces`] computes
//! them by the KKT path where they are wanted.

use crate::constrained::{ConstrainedModel, ConstraintError, State};

/// A state in minimal speeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KaneState<const NY: usize, const NU: usize> {
    /// Generalized coordinates.
    pub y: [f64; NY],
    /// Independent speeds ([`KaneModel::independent`] of z).
    pub u: [f64; NU],
}

/// Holonomic residual above which a step's positions are corrected, m
/// (on the Whipple weave at 1 ms steps RK4's drift keeps the residuals
/// below 2.7e-14 m over 3 s, so the correction never runs there;
/// `runtime/tests/it/kane.rs`).
pub const POSITION_TOLERANCE: f64 = 1e-10;

/// A constrained model whose generated code has Kane's elimination:
/// `NU = NZ - NC` independent speeds.
pub trait KaneModel<
    const NY: usize,
    const NZ: usize,
    const NU: usize,
    const NC: usize,
    const NH: usize,
>: ConstrainedModel<NY, NZ, NC, NH>
{
    /// Indices into z of the independent speeds, ascending.
    fn independent(&self) -> [usize; NU];

    /// ydot and udot at (y, u), `q_ext` added to the active forces; returns
    /// the product of the elimination's pivots (+-det B_d, whose sign
    /// changes where the independent speeds stop being independent).
    fn kane_dynamics(
        &self,
        y: &[f64; NY],
        u: &[f64; NU],
        q_ext: &[f64; NZ],
        ydot: &mut [f64; NY],
        udot: &mut [f64; NU],
    ) -> f64;

    /// z = N(y) u.
    fn kane_speeds(&self, y: &[f64; NY], u: &[f64; NU], z: &mut [f64; NZ]);

    /// The state in minimal speeds: the independent entries of `s.z` (the
    /// dependent ones are what the constraints make of them).
    fn minimal(&self, s: &State<NY, NZ>) -> KaneState<NY, NU> {
        KaneState {
            y: s.y,
            u: self.independent().map(|i| s.z[i]),
        }
    }

    /// The full state, z = N(y) u.
    fn full(&self, s: &KaneState<NY, NU>) -> State<NY, NZ> {
        let mut z = [0.0; NZ];
        self.kane_speeds(&s.y, &s.u, &mut z);
        State { y: s.y, z }
    }

    /// The constraint forces at `s` (KKT path), `q_ext` as in the step.
    fn constraint_forces(
        &self,
        s: &KaneState<NY, NU>,
        q_ext: &[f64; NZ],
    ) -> Result<[f64; NC], ConstraintError> {
        Ok(self.derivatives(&self.full(s), q_ext)?.2)
    }

    /// One classical RK4 step of length `h` in (y, u) with `q_ext` held;
    /// then the quaternion normalised and the positions corrected where a
    /// holonomic residual exceeds [`POSITION_TOLERANCE`]. Fails with
    /// [`ConstraintError::IndependentSpeeds`] where det B_d changes sign (or
    /// vanishes) within the step: the motion passes a configuration where
    /// the dependent speeds do not follow from the independent ones.
    fn kane_step(
        &self,
        s: &mut KaneState<NY, NU>,
        h: f64,
        q_ext: &[f64; NZ],
    ) -> Result<(), ConstraintError> {
        let f = |st: &KaneState<NY, NU>| {
            let (mut yd, mut ud) = ([0.0; NY], [0.0; NU]);
            let det = self.kane_dynamics(&st.y, &st.u, q_ext, &mut yd, &mut ud);
            ((yd, ud), det)
        };
        let at = |k: &([f64; NY], [f64; NU]), c: f64| KaneState {
            y: std::array::from_fn(|i| s.y[i] + c * k.0[i]),
            u: std::array::from_fn(|i| s.u[i] + c * k.1[i]),
        };
        let (k1, d1) = f(s);
        let (k2, d2) = f(&at(&k1, h / 2.0));
        let (k3, d3) = f(&at(&k2, h / 2.0));
        let (k4, d4) = f(&at(&k3, h));
        if [d2, d3, d4].iter().any(|d| !(d * d1 > 0.0)) {
            return Err(ConstraintError::IndependentSpeeds);
        }
        for i in 0..NY {
            s.y[i] += h / 6.0 * (k1.0[i] + 2.0 * k2.0[i] + 2.0 * k3.0[i] + k4.0[i]);
        }
        for i in 0..NU {
            s.u[i] += h / 6.0 * (k1.1[i] + 2.0 * k2.1[i] + 2.0 * k3.1[i] + k4.1[i]);
        }
        // A pivot of the elimination through zero (the constraints
        // dependent) shows as a non-finite derivative.
        if !s.y.iter().chain(&s.u).all(|v| v.is_finite()) {
            return Err(ConstraintError::NonFinite);
        }
        self.project_positions(&mut s.y, POSITION_TOLERANCE)
    }
}

/// The Whipple benchmark bicycle's Kane functions.
pub mod whipple {
    use generated::whipple::{self as w, KANE_INDEPENDENT, Model, N_Y, N_Z};

    use crate::constrained::whipple::{N_C, N_H};

    /// Number of independent speeds.
    pub const N_U: usize = KANE_INDEPENDENT.len();

    impl super::KaneModel<N_Y, N_Z, N_U, N_C, N_H> for Model {
        fn independent(&self) -> [usize; N_U] {
            KANE_INDEPENDENT
        }

        fn kane_dynamics(
            &self,
            y: &[f64; N_Y],
            u: &[f64; N_U],
            q_ext: &[f64; N_Z],
            ydot: &mut [f64; N_Y],
            udot: &mut [f64; N_U],
        ) -> f64 {
            let mut det = [0.0];
            w::kane_dynamics(self, y, u, q_ext, ydot, udot, &mut det);
            det[0]
        }

        fn kane_speeds(&self, y: &[f64; N_Y], u: &[f64; N_U], z: &mut [f64; N_Z]) {
            w::kane_speeds(self, y, u, z);
        }
    }
}
