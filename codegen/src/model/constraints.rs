//! The constraints of a spec as flat functions: the holonomic residuals
//! `phi(y)`, the velocity-constraint matrix `B(y)` (every constraint at the
//! velocity level, `B z = 0`) and its velocity term `b(y, z) = dB/dt z`,
//! so that the accelerations satisfy `B zdot + b = 0`.
//!
//! Rows: first the holonomic ones, in spec order (a tyre's contact height,
//! a coincidence's three components), whose velocity rows are the time
//! derivatives of `phi`; then the nonholonomic ones (a rolling tyre's two
//! horizontal no-slip components). The ground is the plane z = 0 with
//! normal +z; a tyre's contact is its toroidal contact point for that
//! normal, undeformed (a knife edge for crown radius 0). A rolling wheel's
//! contact velocity is that of the wheel's material point there, whose
//! normal component equals the rate of the contact height (the contact is
//! the lowest point of the tread, where the tread's tangent is horizontal).

use std::collections::HashMap;

use model_spec::ConstraintKind;

use super::{ModelBuilder, matrix, vector};
use crate::expr::{Graph, Id};
use crate::kinematics::vec3;
use crate::program::FnDef;

/// The constraints' rows: residual and velocity of the holonomic ones, and
/// the velocity of the nonholonomic ones.
struct Rows {
    phi: Vec<Id>,
    holonomic: Vec<Id>,
    nonholonomic: Vec<Id>,
}

impl ModelBuilder<'_> {
    pub(super) fn constraint_definitions(&self, g: &mut Graph, defs: &mut Vec<FnDef>) {
        let spec = self.spec;
        if spec.constraints.is_empty() {
            return;
        }
        let mut rows = Rows {
            phi: vec![],
            holonomic: vec![],
            nonholonomic: vec![],
        };
        let e_z = [g.zero(), g.zero(), g.one()];
        for c in &spec.constraints {
            match c.kind {
                ConstraintKind::Contact { tyre } | ConstraintKind::Rolling { tyre } => {
                    let k = self.contact_kin(g, &spec.tyres[tyre], e_z);
                    rows.phi.push(k.contact0[2]);
                    rows.holonomic.push(k.v0[2]);
                    if matches!(c.kind, ConstraintKind::Rolling { .. }) {
                        rows.nonholonomic.extend([k.v0[0], k.v0[1]]);
                    }
                }
                ConstraintKind::Coincident { a, b, ref axes } => {
                    let (pa, pb) = (&spec.points[a], &spec.points[b]);
                    let (at_a, at_b) = (vec3(g, &pa.at), vec3(g, &pb.at));
                    let ra = self.kin.point_position(g, pa.body, &at_a);
                    let rb = self.kin.point_position(g, pb.body, &at_b);
                    let va = self.kin.point_velocity(g, pa.body, &at_a);
                    let vb = self.kin.point_velocity(g, pb.body, &at_b);
                    for &k in axes {
                        rows.phi.push(g.sub(ra[k], rb[k]));
                        rows.holonomic.push(g.sub(va[k], vb[k]));
                    }
                }
            }
        }
        let all: Vec<Id> = rows
            .holonomic
            .iter()
            .chain(&rows.nonholonomic)
            .copied()
            .collect();
        let jac = g.jacobian(&all, &self.kin.z);
        // b = d(B z)/dt at fixed z: the rows' derivative along ydot.
        let ydot = self.ydot(g);
        let seeds: HashMap<u32, Id> = self
            .kin
            .y
            .iter()
            .zip(&ydot)
            .map(|(&v, &d)| (g.var_index(v).expect("y are variables"), d))
            .collect();
        let bias = g.tangents(&all, &seeds);
        let (row_names, nh) = constraint_rows(spec);
        let names = row_names[..nh].join(", ");
        let names_all = row_names.join(", ");
        let (y, z) = (&self.y_in, &self.z_in);
        defs.push(self.def(
            "constraint_residual".into(),
            format!(
                "Holonomic constraint residuals phi(y), zero when the constraints hold: {names}."
            ),
            "position-level constraints (ground z = 0; coincident points)",
            vec![y.clone()],
            vec![vector("phi", "residuals, m", rows.phi)],
        ));
        defs.push(self.def(
            "constraint_jacobian".into(),
            format!(
                "Velocity-constraint matrix B(y): B z = 0 holds every constraint at the velocity level (holonomic rows are dphi/dt). Rows: {names_all}."
            ),
            "velocity constraints, B = d(constraint velocities)/dz",
            vec![y.clone()],
            vec![matrix("B", "constraint velocities by z, SI", jac.clone())],
        ));
        defs.push(self.def(
            "constraint_bias".into(),
            format!(
                "Velocity term b(y, z) = (dB/dt) z of the acceleration constraints B zdot + b = 0, rows as constraint_jacobian ({names_all})."
            ),
            "acceleration-level constraints, d/dt (B z) = B zdot + b",
            vec![y.clone(), z.clone()],
            vec![vector("b", "velocity terms, m/s^2 or rad/s^2 scale, SI", bias.clone())],
        ));
        // Everything a constrained integrator's right-hand side needs, in
        // one program: the kinematics M, q, B and b share (rotations,
        // contact points and their velocities) are computed once.
        let dynamics = defs
            .iter()
            .find(|d| d.name == "dynamics")
            .expect("the dynamics are defined before the constraints");
        let mut outputs = dynamics.outputs.clone();
        outputs.push(matrix("B", "constraint velocities by z, SI", jac.clone()));
        outputs.push(vector(
            "b",
            "velocity terms, as constraint_bias, SI",
            bias.clone(),
        ));
        defs.push(self.def(
            "constrained_dynamics".into(),
            format!(
                "M, q_app, q_gyro, q_grav, B and b in one pass, sharing all common subexpressions: a constrained right-hand side's every input (rows {names_all})."
            ),
            "Sec. 4.5.6-4.5.7 with the velocity and acceleration constraints",
            vec![y.clone(), z.clone()],
            outputs,
        ));
        self.kane_definitions(g, defs, &jac, &bias);
    }
}

/// Row names of the velocity constraints (holonomic first), e.g. `rear.z`.
pub fn constraint_rows(spec: &model_spec::Spec) -> (Vec<String>, usize) {
    let mut h = Vec::new();
    let mut n = Vec::new();
    for c in &spec.constraints {
        match c.kind {
            ConstraintKind::Contact { .. } => h.push(format!("{}.z", c.name)),
            ConstraintKind::Rolling { .. } => {
                h.push(format!("{}.z", c.name));
                n.extend([format!("{}.x", c.name), format!("{}.y", c.name)]);
            }
            ConstraintKind::Coincident { ref axes, .. } => h.extend(
                axes.iter()
                    .map(|&k| format!("{}.{}", c.name, ["x", "y", "z"][k])),
            ),
        }
    }
    let nh = h.len();
    h.extend(n);
    (h, nh)
}
