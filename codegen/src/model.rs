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

use model_spec::{JointKind, Spec};

use crate::expr::{Graph, Id};
use crate::kinematics::{Kinematics, combine, scalar, vec3};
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
        defs
    }

    fn mass_weighted_columns(&self, g: &mut Graph) -> Vec<V3> {
        let nz = self.kin.z.len();
        (0..nz)
            .map(|j| {
                let mut acc = g.v_zero();
                for bk in &self.kin.bodies {
                    if !g.v_is_zero(&bk.jc[j]) {
                        let t = g.v_scale(bk.mass, &bk.jc[j]);
                        acc = g.v_add(&acc, &t);
                    }
                }
                acc
            })
            .collect()
    }

    fn total_mass(&self, g: &mut Graph) -> Id {
        let ms: Vec<Id> = self.kin.bodies.iter().map(|b| b.mass).collect();
        g.sum(ms)
    }

    /// Number of leading z entries that are the root translation.
    fn n_trans(&self) -> usize {
        if self.kin.floating { 3 } else { 0 }
    }

    fn mass_matrix(&self, g: &mut Graph) -> Vec<Vec<Id>> {
        let nz = self.kin.z.len();
        let nt = self.n_trans();
        let zero = g.zero();
        let mut m = vec![vec![zero; nz]; nz];
        let m_tot = self.total_mass(g);
        let mj = self.mass_weighted_columns(g);
        // T_b J_w columns, shared between rows.
        let tj: Vec<Vec<V3>> = self
            .kin
            .bodies
            .iter()
            .map(|bk| bk.jw_w.iter().map(|c| g.mat_vec(&bk.inertia, c)).collect())
            .collect();
        for i in 0..nz {
            for j in i..nz {
                let e = if i < nt {
                    if j < nt {
                        if i == j { m_tot } else { zero }
                    } else {
                        let row = self.kin.a_ir[i];
                        g.dot(&row, &mj[j])
                    }
                } else {
                    let mut terms = Vec::new();
                    for (b, bk) in self.kin.bodies.iter().enumerate() {
                        let d = g.dot(&bk.jc[i], &bk.jc[j]);
                        if !g.is_zero(d) {
                            terms.push(g.mul(bk.mass, d));
                        }
                        let r = g.dot(&bk.jw_w[i], &tj[b][j]);
                        terms.push(r);
                    }
                    g.sum(terms)
                };
                m[i][j] = e;
                m[j][i] = e;
            }
        }
        m
    }

    /// `M zdot - q_app - q_gyro - q_grav` with `zdot` a new input, the
    /// inertia term body by body: with the CoG acceleration columns
    /// `a_b = sum_j J_c,b[j] zdot_j` and `alpha_b = sum_j J_w,b[j] zdot_j`,
    /// row i is `sum_b m_b J_c,b[i] . (a_b + a_0) + J_w,b[i] . T_b alpha_b`
    /// (`a_0` the root's translational acceleration in root axes); the
    /// root-translation rows are `m zdot_i + A_IR[i] . sum_b m_b a_b`. The
    /// same numbers as [`Self::mass_matrix`] times zdot, at about a third
    /// of the operations: M itself is never formed.
    fn inverse_dynamics(
        &self,
        g: &mut Graph,
        q_app: &[Id],
        q_gyro: &[Id],
        q_grav: &[Id],
    ) -> (Input, Vec<Id>) {
        let nz = self.kin.z.len();
        let nt = self.n_trans();
        let zdot: Vec<Id> = (0..nz).map(|i| g.new_var(format!("zdot{i}"))).collect();
        let input = Input {
            name: "zdot".into(),
            doc: "time derivative of z, SI (same order and axes as z)".into(),
            vars: zdot.clone(),
        };
        // Root acceleration in root axes: A_IR^T zdot[0..3].
        let mut a0 = g.v_zero();
        for j in 0..nt {
            let row = self.kin.a_ir[j];
            let t = g.v_scale(zdot[j], &row);
            a0 = g.v_add(&a0, &t);
        }
        let per_body: Vec<(V3, V3, V3)> = self
            .kin
            .bodies
            .iter()
            .map(|bk| {
                let a = combine(g, &bk.jc, &zdot);
                let alpha = combine(g, &bk.jw_w, &zdot);
                let t_alpha = g.mat_vec(&bk.inertia, &alpha);
                let total = g.v_add(&a, &a0);
                (a, total, t_alpha)
            })
            .collect();
        let m_tot = self.total_mass(g);
        let mut m_a = g.v_zero();
        for (bk, (a, _, _)) in self.kin.bodies.iter().zip(&per_body) {
            let t = g.v_scale(bk.mass, a);
            m_a = g.v_add(&m_a, &t);
        }
        let q = (0..nz)
            .map(|i| {
                let inertia = if i < nt {
                    let own = g.mul(m_tot, zdot[i]);
                    let row = self.kin.a_ir[i];
                    let rest = g.dot(&row, &m_a);
                    g.add(own, rest)
                } else {
                    let mut terms = Vec::new();
                    for (bk, (_, total, t_alpha)) in self.kin.bodies.iter().zip(&per_body) {
                        if !g.v_is_zero(&bk.jc[i]) {
                            let d = g.dot(&bk.jc[i], total);
                            terms.push(g.mul(bk.mass, d));
                        }
                        terms.push(g.dot(&bk.jw_w[i], t_alpha));
                    }
                    g.sum(terms)
                };
                let forces = g.sum([q_app[i], q_gyro[i], q_grav[i]]);
                g.sub(inertia, forces)
            })
            .collect();
        (input, q)
    }

    /// Angular velocity in the working frame of the rotational terms.
    fn omega_work(&self, g: &mut Graph, b: usize) -> V3 {
        combine(g, &self.kin.bodies[b].jw_w, &self.kin.z)
    }

    fn q_gyro(&self, g: &mut Graph) -> Vec<Id> {
        let nz = self.kin.z.len();
        let mut h: Vec<V3> = Vec::new();
        for b in 0..self.kin.bodies.len() {
            let w = self.omega_work(g, b);
            let tw = g.mat_vec(&self.kin.bodies[b].inertia, &w);
            h.push(g.cross(&w, &tw));
        }
        (0..nz)
            .map(|j| {
                let terms: Vec<Id> = self
                    .kin
                    .bodies
                    .iter()
                    .zip(&h)
                    .map(|(bk, hb)| g.dot(&bk.jw_w[j], hb))
                    .collect();
                let s = g.sum(terms);
                g.neg(s)
            })
            .collect()
    }

    fn q_grav(&self, g: &mut Graph) -> Vec<Id> {
        let nz = self.kin.z.len();
        let nt = self.n_trans();
        let grav = scalar(g, self.spec.gravity);
        let ng = g.neg(grav);
        // g in root axes: A_IR^T (0, 0, -g).
        let a = &self.kin.a_ir;
        let g_r = [g.mul(ng, a[2][0]), g.mul(ng, a[2][1]), g.mul(ng, a[2][2])];
        let m_tot = self.total_mass(g);
        let mj = self.mass_weighted_columns(g);
        (0..nz)
            .map(|j| {
                if j < nt {
                    if j == 2 { g.mul(ng, m_tot) } else { g.zero() }
                } else {
                    g.dot(&mj[j], &g_r)
                }
            })
            .collect()
    }

    fn q_app(&self, g: &mut Graph) -> Vec<Id> {
        let nz = self.kin.z.len();
        let nt = self.n_trans();
        let seeds = self.kin.joint_seeds(g);
        let mut acc_terms: Vec<(V3, V3)> = Vec::new(); // (m a_b, T alpha_b)
        for (b, bk) in self.kin.bodies.iter().enumerate() {
            // Apparent CoG acceleration in root axes: omega_R x w + D(w).
            let w = combine(g, &bk.jc, &self.kin.z);
            let dw = g.tangents(&w, &seeds);
            let dw = [dw[0], dw[1], dw[2]];
            let rot = g.cross(&self.kin.omega_r, &w);
            let a = g.v_add(&rot, &dw);
            let ma = g.v_scale(bk.mass, &a);
            // Apparent angular acceleration in the working frame.
            let om = self.omega_work(g, b);
            let dom = g.tangents(&om, &seeds);
            let mut alpha = [dom[0], dom[1], dom[2]];
            if let Some(sp) = &bk.spin {
                // W is the carrier frame: J_wz^T T J_wy ydot = J_w^T T (D(omega_W) - thetadot a x omega_W).
                let ax = g.v_const(sp.axis);
                let axw = g.cross(&ax, &om);
                let corr = g.v_scale(self.kin.z[sp.col], &axw);
                alpha = g.v_sub(&alpha, &corr);
            }
            let ta = g.mat_vec(&bk.inertia, &alpha);
            acc_terms.push((ma, ta));
        }
        let mut total_ma = g.v_zero();
        for (ma, _) in &acc_terms {
            total_ma = g.v_add(&total_ma, ma);
        }
        let total_ma_i = g.mat_vec(&self.kin.a_ir, &total_ma);
        (0..nz)
            .map(|j| {
                let s = if j < nt {
                    total_ma_i[j]
                } else {
                    let mut terms = Vec::new();
                    for (bk, (ma, ta)) in self.kin.bodies.iter().zip(&acc_terms) {
                        terms.push(g.dot(&bk.jc[j], ma));
                        terms.push(g.dot(&bk.jw_w[j], ta));
                    }
                    g.sum(terms)
                };
                g.neg(s)
            })
            .collect()
    }

    fn ydot(&self, g: &mut Graph) -> Vec<Id> {
        let (y, z) = (&self.kin.y, &self.kin.z);
        let mut out = Vec::new();
        let mut oz = 0;
        if self.kin.floating {
            out.extend_from_slice(&z[0..3]);
            // pdot = 1/2 L(p)^T omega, L as thesis Eq. 3.9.
            let [e0, e1, e2, e3] = [y[3], y[4], y[5], y[6]];
            let n = |g: &mut Graph, x: Id| g.neg(x);
            let l = [
                [n(g, e1), e0, e3, n(g, e2)],
                [n(g, e2), n(g, e3), e0, e1],
                [n(g, e3), e2, n(g, e1), e0],
            ];
            let half = g.constant(0.5);
            for c in 0..4 {
                let col = [l[0][c], l[1][c], l[2][c]];
                let d = g.dot(&col, &[z[3], z[4], z[5]]);
                out.push(g.mul(half, d));
            }
            oz = 6;
        }
        out.extend_from_slice(&z[oz..]);
        out
    }

    fn kinetic_energy(&self, g: &mut Graph) -> Id {
        let mut terms = Vec::new();
        for b in 0..self.kin.bodies.len() {
            let v = self.cog_velocity(g, b);
            let v2 = g.dot(&v, &v);
            let bk = &self.kin.bodies[b];
            let mv2 = g.mul(bk.mass, v2);
            let w = self.kin.omega_body(g, b);
            let tw = g.mat_vec(&bk.inertia, &w);
            let wtw = g.dot(&w, &tw);
            terms.push(g.add(mv2, wtw));
        }
        let s = g.sum(terms);
        let half = g.constant(0.5);
        g.mul(half, s)
    }

    fn tyre(&self, g: &mut Graph, t: &model_spec::Tyre) -> Vec<FnDef> {
        let spec = self.spec;
        let b = t.wheel;
        let bk = &self.kin.bodies[b];
        let JointKind::Revolute { axis } = spec.joint_of(b).kind else {
            unreachable!("validated")
        };
        let n: Vec<Id> = ["x", "y", "z"]
            .iter()
            .map(|c| g.new_var(format!("{}_n{c}", t.name)))
            .collect();
        let defl = g.new_var(format!("{}_s", t.name));
        let n3 = [n[0], n[1], n[2]];
        let av = g.v_const(axis);
        // Spin axis in inertial axes; the body axes' own axis is the joint axis.
        let a_r = g.mat_vec(&bk.a_rb, &av);
        let a_i = g.mat_vec(&self.kin.a_ir, &a_r);
        let zero3 = g.v_zero();
        let w = self.kin.point_position(g, b, &zero3);
        // d = normalize(n - (n.a) a): in-plane direction towards the road normal.
        let na = g.dot(&n3, &a_i);
        let na_a = g.v_scale(na, &a_i);
        let tv = g.v_sub(&n3, &na_a);
        let tt = g.dot(&tv, &tv);
        let len = g.sqrt(tt);
        let d = [g.div(tv[0], len), g.div(tv[1], len), g.div(tv[2], len)];
        let rc = scalar(g, t.crown_circle_radius);
        let rho = scalar(g, t.crown_radius);
        let rcd = g.v_scale(rc, &d);
        let crown = g.v_sub(&w, &rcd);
        let rr = g.sub(rho, defl);
        let rn = g.v_scale(rr, &n3);
        let contact = g.v_sub(&crown, &rn);
        // Velocity as a material point of the wheel: v_W + omega x (P - W).
        let vw = self.kin.point_velocity(g, b, &zero3);
        let om = self.kin.omega_inertial(g, b);
        let lever = g.v_sub(&contact, &w);
        let x = g.cross(&om, &lever);
        let v = g.v_add(&vw, &x);
        let jac = g.jacobian(&v, &self.kin.z);
        let (y, z) = (&self.y_in, &self.z_in);
        let n_in = Input {
            name: "n".into(),
            doc: "unit road normal at the contact, inertial axes".into(),
            vars: n,
        };
        let s_in = Input {
            name: "s".into(),
            doc: "radial tyre deflection (0 = undeformed), m".into(),
            vars: vec![defl],
        };
        // Everything the tyre force element needs, in one pass (shared
        // trigonometry and rotations): the undeformed contact, its material
        // velocity and Jacobian, the wheel's inertial angular velocity and
        // its Jacobian, the centre velocity and the axle. The deflected
        // contact is r0 + s n, its velocity v0 + omega x (s n).
        let rn0 = g.v_scale(rho, &n3);
        let contact0 = g.v_sub(&crown, &rn0);
        let lever0 = g.v_sub(&contact0, &w);
        let x0 = g.cross(&om, &lever0);
        let v0 = g.v_add(&vw, &x0);
        let jac0 = g.jacobian(&v0, &self.kin.z);
        let jom = g.jacobian(&om, &self.kin.z);
        let name = &t.name;
        let wid = &spec.bodies[b].id;
        let fused = self.def(
            format!("tyre_{name}"),
            format!(
                "Kinematics of tyre {name} on wheel {wid} for the force element, in one pass: undeformed contact point r0, velocity v0 of the wheel's material point there and its Jacobian J0 = dv0/dz, the wheel's inertial angular velocity omega and J_w = domega/dz, the centre velocity v_c and the axle (the wheel's spin axis). The contact deflected by s is r0 + s n with velocity v0 + omega x (s n)."
            ),
            "Sec. 3.4.1, 4.4 (MODEL.md tyre contact geometry), Eqs. 3.11, 4.26",
            vec![y.clone(), z.clone(), n_in.clone()],
            vec![
                vector("r0", "undeformed contact point, inertial axes, m", contact0.to_vec()),
                vector("v0", "material velocity at r0, inertial axes, m/s", v0.to_vec()),
                matrix("J0", "dv0/dz, inertial axes", jac0),
                vector("omega", "wheel angular velocity, inertial axes, rad/s", om.to_vec()),
                matrix("J_w", "domega/dz, inertial axes", jom),
                vector("v_c", "wheel-centre velocity, inertial axes, m/s", vw.to_vec()),
                vector("axle", "spin axis of the wheel, inertial axes", a_i.to_vec()),
            ],
        );
        vec![
            fused,
            self.def(
                format!("f_r{name}I"),
                format!("Contact point {name} of the toroidal tyre on wheel {wid}, inertial axes."),
                "Sec. 3.4.1, 4.4, 5.3 (MODEL.md tyre contact geometry)",
                vec![y.clone(), n_in.clone(), s_in.clone()],
                vec![vector(
                    "r",
                    "contact point, inertial axes, m",
                    contact.to_vec(),
                )],
            ),
            self.def(
                format!("f_v{name}I"),
                format!(
                    "Velocity of the wheel-{wid} material point at contact {name}, inertial axes."
                ),
                "Eq. 3.11 on the wheel body",
                vec![y.clone(), z.clone(), n_in.clone(), s_in.clone()],
                vec![vector("v", "velocity, inertial axes, m/s", v.to_vec())],
            ),
            self.def(
                format!("J_vz_{name}"),
                format!(
                    "Velocity Jacobian dv/dz of the wheel-{wid} material point at contact {name}."
                ),
                "Eq. 4.26 for the contact point, used by Eq. 4.33 for tyre forces",
                vec![y.clone(), n_in, s_in],
                vec![matrix("J", "dv/dz, inertial axes", jac)],
            ),
        ]
    }

    fn aim(&self, g: &mut Graph) -> FnDef {
        let nz = self.kin.z.len();
        let q: Vec<Id> = (0..nz).map(|i| g.new_var(format!("q_aim{i}"))).collect();
        let a_ip: Vec<Id> = (0..9)
            .map(|i| g.new_var(format!("A_Ip{}{}", i / 3, i % 3)))
            .collect();
        let f_i = [q[0], q[1], q[2]];
        let m_c = [q[3], q[4], q[5]];
        // Moment about the chassis CoG, Eq. 4.46: M_C0 = M_C1 + r_C0C1 x F_C.
        let root = self.spec.joints[0].child;
        let cog = {
            let c = self.spec.bodies[root].cog;
            vec3(g, &c)
        };
        let r_c0c1 = [g.neg(cog[0]), g.neg(cog[1]), g.neg(cog[2])];
        let f_c = g.mat_t_vec(&self.kin.a_ir, &f_i);
        let x = g.cross(&r_c0c1, &f_c);
        let m_c0 = g.v_add(&m_c, &x);
        let a_ip_m = [
            [a_ip[0], a_ip[1], a_ip[2]],
            [a_ip[3], a_ip[4], a_ip[5]],
            [a_ip[6], a_ip[7], a_ip[8]],
        ];
        let f_p = g.mat_t_vec(&a_ip_m, &f_i);
        let m_i = g.mat_vec(&self.kin.a_ir, &m_c);
        let m_p = g.mat_t_vec(&a_ip_m, &m_i);
        let rid = &self.spec.bodies[root].id;
        self.def(
            "aim_forces".into(),
            format!("AIM force and moment (acting at the root origin of body {rid}) from the generalized AIM forces q_aim = M zdot - q_act - q_app - q_gyro."),
            "Sec. 4.6.2, Eqs. 4.40-4.49 (force at C1: q_aim[0..3] is the force in inertial axes, q_aim[3..6] the moment about C1 in chassis axes)",
            vec![
                self.y_in.clone(),
                Input { name: "q_aim".into(), doc: "generalized AIM forces, SI".into(), vars: q },
                Input { name: "A_Ip".into(), doc: "road-patch axes to inertial axes, row-major (Sec. 3.2.1)".into(), vars: a_ip },
            ],
            vec![
                vector("F_I", "AIM force, inertial axes, N", f_i.to_vec()),
                vector("M_C1", "AIM moment about C1, chassis axes, N m", m_c.to_vec()),
                vector("M_C0", "AIM moment about the chassis CoG C0, chassis axes, N m (Eq. 4.46)", m_c0.to_vec()),
                vector("F_p", "AIM force in road-patch axes (D, Y, L), N", f_p.to_vec()),
                vector("M_p", "AIM moment about C1 in road-patch axes, N m", m_p.to_vec()),
            ],
        )
    }
}
