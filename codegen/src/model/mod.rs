//! The equations of motion of a spec as a list of function definitions
//! (thesis Sec. 4.5-4.6): CoG positions and velocities, body angular
//! velocities, the Jacobians of every body, the mass matrix, apparent,
//! gyroscopic and gravity forces, the kinematics `ydot`, named points, tyre
//! contact points and the AIM force extraction.
//!
//! Formulation (Jourdain, Eqs. 3.19-3.22, 4.29-4.36), with body velocities
//! linear in z, `v_b = J_vz z`, `omega_b = J_wz z`:
//! - `M = sum_b J_vz^T m_b J_vz + J_wz^T T_b J_wz`,
//! - `q_app = -sum_b J_vz^T m_b (J_vy ydot) + J_wz^T T_b (J_wy ydot)`,
//! - `q_gyro = -sum_b J_wz^T (omega_b x T_b omega_b)`,
//! - `q_grav = sum_b J_vz^T m_b g`.
//!
//! The translational terms are formed in root axes, where they do not
//! depend on the quaternion (`A_IR^T A_IR = I` exactly, not symbolically);
//! only the coupling block between the root translation and the rest is
//! rotated by `A_IR`. `J_vy ydot` is a directional derivative along the
//! joint rates plus the root rotation term `omega_R x w`, never a full
//! Jacobian. Wheels whose inertia is symmetric about their axle use their
//! carrier frame, so the spin angle does not appear (see [`Spin`]).
//!
//! [`Spin`]: crate::kinematics::Spin

mod constraints;
mod contact;
pub use constraints::constraint_rows;
mod dynamics;
mod kane;

use model_spec::{JointKind, Spec};

use crate::expr::{Graph, Id};
use crate::kinematics::{Kinematics, combine, vec3};
use crate::linalg::V3;
use crate::program::{FnDef, Input, Output, Shape};

/// Unit of each generalized coordinate.
fn y_units(spec: &Spec) -> Vec<&'static str> {
    let mut u = Vec::new();
    for j in &spec.joints {
        match j.kind {
            JointKind::Floating { .. } => u.extend(["m", "m", "m", "-", "-", "-", "-"]),
            JointKind::Revolute { .. } => u.push("rad"),
            JointKind::Prismatic { .. } => u.push("m"),
            JointKind::Fixed => {}
        }
    }
    u
}

fn z_units(spec: &Spec) -> Vec<&'static str> {
    let mut u = Vec::new();
    for j in &spec.joints {
        match j.kind {
            JointKind::Floating { .. } => {
                u.extend(["m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"])
            }
            JointKind::Revolute { .. } => u.push("rad/s"),
            JointKind::Prismatic { .. } => u.push("m/s"),
            JointKind::Fixed => {}
        }
    }
    u
}

fn describe(names: &[String], units: &[&str]) -> String {
    names
        .iter()
        .zip(units)
        .map(|(n, u)| format!("{n} [{u}]"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn vector(name: &str, doc: &str, e: Vec<Id>) -> Output {
    Output {
        name: name.into(),
        doc: doc.into(),
        shape: Shape::Vector(e.len()),
        entries: e,
        symmetric: false,
    }
}

fn matrix(name: &str, doc: &str, rows: Vec<Vec<Id>>) -> Output {
    let (r, c) = (rows.len(), rows.first().map_or(0, |x| x.len()));
    Output {
        name: name.into(),
        doc: doc.into(),
        shape: Shape::Matrix(r, c),
        entries: rows.concat(),
        symmetric: false,
    }
}

/// Everything needed to build the definitions.
pub struct ModelBuilder<'a> {
    /// The spec.
    pub spec: &'a Spec,
    /// Its kinematics.
    pub kin: Kinematics,
    y_in: Input,
    z_in: Input,
}

impl<'a> ModelBuilder<'a> {
    /// Builds the kinematics of `spec` into `g`.
    pub fn new(g: &mut Graph, spec: &'a Spec) -> Self {
        let kin = crate::kinematics::build(g, spec);
        let y_in = Input {
            name: "y".into(),
            doc: format!(
                "generalized coordinates (Eq. 4.10): {}",
                describe(&spec.coordinate_names(), &y_units(spec))
            ),
            vars: kin.y.clone(),
        };
        let z_in = Input {
            name: "z".into(),
            doc: format!(
                "generalized velocities (Eq. 4.11; root velocity in inertial, root angular velocity in root axes): {}",
                describe(&spec.rate_names(), &z_units(spec))
            ),
            vars: kin.z.clone(),
        };
        ModelBuilder {
            spec,
            kin,
            y_in,
            z_in,
        }
    }

    fn def(
        &self,
        name: String,
        summary: String,
        equation: &str,
        inputs: Vec<Input>,
        outputs: Vec<Output>,
    ) -> FnDef {
        FnDef {
            name,
            summary,
            equation: equation.into(),
            inputs,
            outputs,
            group: None,
        }
    }

    /// Inertial CoG velocity of body b.
    fn cog_velocity(&self, g: &mut Graph, b: usize) -> V3 {
        let w = combine(g, &self.kin.bodies[b].jc, &self.kin.z);
        self.kin.to_inertial_velocity(g, &w)
    }

    /// Inertial CoG position of body b.
    fn cog_position(&self, g: &mut Graph, b: usize) -> V3 {
        let cog = self.spec.bodies[b].cog;
        let c = vec3(g, &cog);
        self.kin.point_position(g, b, &c)
    }

    /// All function definitions of the model, in emission order.
    pub fn definitions(&self, g: &mut Graph) -> Vec<FnDef> {
        let mut defs = Vec::new();
        self.body_definitions(g, &mut defs);
        self.dynamics_definitions(g, &mut defs);
        self.point_definitions(g, &mut defs);
        self.constraint_definitions(g, &mut defs);
        defs
    }

    /// Per body: CoG position and velocity, angular velocity, orientation
    /// and the four Jacobians (Secs. 4.5.1-4.5.4).
    fn body_definitions(&self, g: &mut Graph, defs: &mut Vec<FnDef>) {
        let (y, z) = (&self.y_in, &self.z_in);
        let spec = self.spec;
        for (b, body) in spec.bodies.iter().enumerate() {
            let id = &body.id;
            let r = self.cog_position(g, b);
            defs.push(self.def(
                format!("f_r{id}0I"),
                format!(
                    "CoG position of body {id} ({}) in inertial axes.",
                    body.name
                ),
                "Sec. 4.5.1, Eqs. 4.5, 4.14-4.21",
                vec![y.clone()],
                vec![vector("r", "CoG position, inertial axes, m", r.to_vec())],
            ));
            defs.last_mut().unwrap().group = Some("COG_POSITIONS".into());
        }
        for (b, body) in spec.bodies.iter().enumerate() {
            let id = &body.id;
            let a = g.mat_mul(&self.kin.a_ir, &self.kin.bodies[b].a_rb);
            defs.push(self.def(
                format!("f_AI{id}"),
                format!("Orientation A_I{id} of body {id} ({}): its axes to inertial axes (columns are its unit axes).", body.name),
                "Eqs. 3.2, 4.3, 4.18-4.19",
                vec![y.clone()],
                vec![matrix("A", "rotation matrix, body to inertial axes", a.iter().map(|r| r.to_vec()).collect())],
            ));
            defs.last_mut().unwrap().group = Some("BODY_ORIENTATIONS".into());
        }
        for (b, body) in spec.bodies.iter().enumerate() {
            let id = &body.id;
            let v = self.cog_velocity(g, b);
            defs.push(self.def(
                format!("f_v{id}0I"),
                format!(
                    "CoG velocity of body {id} ({}) in inertial axes.",
                    body.name
                ),
                "Sec. 4.5.2, Eqs. 4.9, 4.22",
                vec![y.clone(), z.clone()],
                vec![vector("v", "CoG velocity, inertial axes, m/s", v.to_vec())],
            ));
            defs.last_mut().unwrap().group = Some("COG_VELOCITIES".into());
        }
        for (b, body) in spec.bodies.iter().enumerate() {
            let id = &body.id;
            let w = self.kin.omega_body(g, b);
            defs.push(self.def(
                format!("f_omI{id}{id}"),
                format!(
                    "Angular velocity of body {id} ({}) in its own axes.",
                    body.name
                ),
                "Sec. 4.5.3, Eq. 4.23",
                vec![y.clone(), z.clone()],
                vec![vector(
                    "omega",
                    "angular velocity, body axes, rad/s",
                    w.to_vec(),
                )],
            ));
            defs.last_mut().unwrap().group = Some("BODY_OMEGAS".into());
        }
        for (b, body) in spec.bodies.iter().enumerate() {
            let id = &body.id;
            let v = self.cog_velocity(g, b);
            let w = self.kin.omega_body(g, b);
            let jobs: [(&str, &V3, &Vec<Id>, &str, &str); 4] = [
                (
                    "J_vy",
                    &v,
                    &self.kin.y,
                    "dv/dy, CoG velocity (inertial axes) by y",
                    "Eq. 4.25",
                ),
                (
                    "J_vz",
                    &v,
                    &self.kin.z,
                    "dv/dz, CoG velocity (inertial axes) by z",
                    "Eq. 4.26",
                ),
                (
                    "J_wy",
                    &w,
                    &self.kin.y,
                    "domega/dy, body angular velocity (body axes) by y",
                    "Eq. 4.27",
                ),
                (
                    "J_wz",
                    &w,
                    &self.kin.z,
                    "domega/dz, body angular velocity (body axes) by z",
                    "Eq. 4.28",
                ),
            ];
            for (name, f, vars, doc, eq) in jobs {
                let jac = g.jacobian(f, vars);
                // Velocities are linear in z: J_*z depend on y only.
                let inputs = if name.ends_with('z') {
                    vec![y.clone()]
                } else {
                    vec![y.clone(), z.clone()]
                };
                defs.push(self.def(
                    format!("{name}_{id}"),
                    format!("Jacobian {name} of body {id} ({}).", body.name),
                    &format!("Sec. 4.5.4, {eq}"),
                    inputs,
                    vec![matrix("J", doc, jac)],
                ));
            }
        }
    }

    /// M, q_app, q_gyro, q_grav, the fused dynamics, inverse dynamics,
    /// ydot and the kinetic energy (Secs. 4.5.6-4.5.7).
    fn dynamics_definitions(&self, g: &mut Graph, defs: &mut Vec<FnDef>) {
        let (y, z) = (&self.y_in, &self.z_in);
        let m = self.mass_matrix(g);
        let q_app = self.q_app(g);
        let q_gyro = self.q_gyro(g);
        let q_grav = self.q_grav(g);
        let nz = self.kin.z.len();
        let m_out = || Output {
            name: "M".into(),
            doc: "generalized mass matrix, SI (kg, kg m, kg m^2)".into(),
            shape: Shape::Matrix(nz, nz),
            entries: m.concat(),
            symmetric: true,
        };
        defs.push(self.def(
            "mass_matrix".into(),
            "Generalized mass matrix M(y).".into(),
            "Sec. 4.5.6, Eqs. 3.20, 4.30",
            vec![y.clone()],
            vec![m_out()],
        ));
        defs.push(self.def(
            "q_app".into(),
            "Generalized apparent (centrifugal and Coriolis) forces.".into(),
            "Sec. 4.5.7, Eqs. 3.22, 4.29, 4.34",
            vec![y.clone(), z.clone()],
            vec![vector(
                "q",
                "generalized forces, SI (N, N m)",
                q_app.clone(),
            )],
        ));
        defs.push(self.def(
            "q_gyro".into(),
            "Generalized gyroscopic forces.".into(),
            "Sec. 4.5.7, Eq. 4.35",
            vec![y.clone(), z.clone()],
            vec![vector(
                "q",
                "generalized forces, SI (N, N m)",
                q_gyro.clone(),
            )],
        ));
        defs.push(self.def(
            "q_grav".into(),
            "Gravity part of the generalized active forces (gravity along -z of the inertial frame).".into(),
            "Sec. 4.5.7, Eq. 4.33 (weight forces)",
            vec![y.clone()],
            vec![vector("q", "generalized forces, SI (N, N m)", q_grav.clone())],
        ));
        let (zdot_in, inverse) = self.inverse_dynamics(g, &q_app, &q_gyro, &q_grav);
        let q_grav_out = q_grav.clone();
        defs.push(self.def(
            "dynamics".into(),
            "M, q_app, q_gyro and q_grav in one pass, sharing all common subexpressions.".into(),
            "Sec. 4.5.6-4.5.7, Eqs. 4.30-4.35",
            vec![y.clone(), z.clone()],
            vec![
                m_out(),
                vector("q_app", "apparent forces", q_app),
                vector("q_gyro", "gyroscopic forces", q_gyro),
                vector("q_grav", "gravity forces", q_grav),
            ],
        ));
        defs.push(self.def(
            "inverse_dynamics".into(),
            "Inverse dynamics: the generalized forces M zdot - q_app - q_gyro - q_grav that all non-gravitational active forces must supply for the acceleration zdot, formed body by body (J^T m a + J_w^T T alpha) without the mass matrix; and q_grav itself.".into(),
            "Sec. 4.5.6-4.5.7, Eq. 4.36 solved for the active forces; Sec. 4.6",
            vec![y.clone(), z.clone(), zdot_in],
            vec![
                vector("q", "generalized forces, SI (N, N m)", inverse),
                vector("q_grav", "gravity forces (as in q_grav), SI", q_grav_out),
            ],
        ));
        let ydot = self.ydot(g);
        defs.push(
            self.def(
                "ydot".into(),
                "Kinematics ydot(y, z): rdot = v, pdot = 1/2 L(p)^T omega, joint rates one to one."
                    .into(),
                "Eqs. 3.9-3.10, 4.12",
                vec![y.clone(), z.clone()],
                vec![vector("ydot", "time derivative of y", ydot)],
            ),
        );
        let t = self.kinetic_energy(g);
        defs.push(self.def(
            "kinetic_energy".into(),
            "Kinetic energy, sum over bodies of m v^2 / 2 + omega^T T omega / 2.".into(),
            "Sec. 3.1.4",
            vec![y.clone(), z.clone()],
            vec![vector("T", "kinetic energy, J", vec![t])],
        ));
    }

    /// Named points, tyre contacts and the AIM extraction (Secs. 4.5-4.6).
    fn point_definitions(&self, g: &mut Graph, defs: &mut Vec<FnDef>) {
        let (y, z) = (&self.y_in, &self.z_in);
        let spec = self.spec;
        for p in &spec.points {
            let at = vec3(g, &p.at);
            let r = self.kin.point_position(g, p.body, &at);
            let v = self.kin.point_velocity(g, p.body, &at);
            let bid = &spec.bodies[p.body].id;
            let what = if p.doc.is_empty() {
                String::new()
            } else {
                format!(" ({})", p.doc)
            };
            defs.push(self.def(
                format!("f_r{}I", p.name),
                format!(
                    "Position of point {}{what}, fixed to body {bid}, in inertial axes.",
                    p.name
                ),
                "Eq. 4.5",
                vec![y.clone()],
                vec![vector("r", "position, inertial axes, m", r.to_vec())],
            ));
            defs.last_mut().unwrap().group = Some("POINT_POSITIONS".into());
            defs.push(self.def(
                format!("f_v{}I", p.name),
                format!(
                    "Velocity of point {}{what}, fixed to body {bid}, in inertial axes.",
                    p.name
                ),
                "Eq. 4.9",
                vec![y.clone(), z.clone()],
                vec![vector("v", "velocity, inertial axes, m/s", v.to_vec())],
            ));
            defs.last_mut().unwrap().group = Some("POINT_VELOCITIES".into());
        }
        for t in &spec.tyres {
            defs.extend(self.tyre(g, t));
        }
        if self.kin.floating {
            defs.push(self.aim(g));
        }
    }
}
