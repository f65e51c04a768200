//! Tyre contact points on the toroidal tyre (their positions, the
//! velocities of the wheel's material point and their Jacobians) and the
//! AIM force extraction of Sec. 4.6.2.

use model_spec::JointKind;

use super::{ModelBuilder, matrix, vector};
use crate::expr::{Graph, Id};
use crate::kinematics::{scalar, vec3};
use crate::linalg::V3;
use crate::program::{FnDef, Input};

/// The undeformed contact of a tyre and the kinematics around it.
pub(super) struct ContactKin {
    /// Wheel centre, inertial axes.
    pub w: V3,
    /// Wheel-centre velocity.
    pub vw: V3,
    /// Wheel angular velocity, inertial axes.
    pub om: V3,
    /// Spin axis, inertial axes.
    pub a_i: V3,
    /// Centre of the tread's cross-section circle below the wheel centre.
    pub crown: V3,
    /// Crown radius.
    pub rho: Id,
    /// Undeformed contact point.
    pub contact0: V3,
    /// Velocity of the wheel's material point at `contact0`.
    pub v0: V3,
}

impl ModelBuilder<'_> {
    /// The undeformed contact of tyre `t` for the road normal `n3`
    /// (inertial axes) on the toroidal tyre (MODEL.md): from the wheel
    /// centre `r_c` in the wheel plane towards the road, then `rho` along
    /// the normal.
    pub(super) fn contact_kin(&self, g: &mut Graph, t: &model_spec::Tyre, n3: V3) -> ContactKin {
        let spec = self.spec;
        let b = t.wheel;
        let bk = &self.kin.bodies[b];
        let joint = spec.joint_of(b);
        let JointKind::Revolute { .. } = joint.kind else {
            unreachable!("validated")
        };
        let axis = crate::kinematics::JointAxis::of(g, spec, joint);
        let av = axis.nodes(g);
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
        let rn0 = g.v_scale(rho, &n3);
        let contact0 = g.v_sub(&crown, &rn0);
        // Velocity as a material point of the wheel: v_W + omega x (P - W).
        let vw = self.kin.point_velocity(g, b, &zero3);
        let om = self.kin.omega_inertial(g, b);
        let lever0 = g.v_sub(&contact0, &w);
        let x0 = g.cross(&om, &lever0);
        let v0 = g.v_add(&vw, &x0);
        ContactKin {
            w,
            vw,
            om,
            a_i,
            crown,
            rho,
            contact0,
            v0,
        }
    }

    pub(super) fn tyre(&self, g: &mut Graph, t: &model_spec::Tyre) -> Vec<FnDef> {
        let spec = self.spec;
        let b = t.wheel;
        let n: Vec<Id> = ["x", "y", "z"]
            .iter()
            .map(|c| g.new_var(format!("{}_n{c}", t.name)))
            .collect();
        let defl = g.new_var(format!("{}_s", t.name));
        let n3 = [n[0], n[1], n[2]];
        let k = self.contact_kin(g, t, n3);
        let rr = g.sub(k.rho, defl);
        let rn = g.v_scale(rr, &n3);
        let contact = g.v_sub(&k.crown, &rn);
        let lever = g.v_sub(&contact, &k.w);
        let x = g.cross(&k.om, &lever);
        let v = g.v_add(&k.vw, &x);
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
        let jac0 = g.jacobian(&k.v0, &self.kin.z);
        let jom = g.jacobian(&k.om, &self.kin.z);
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
                vector("r0", "undeformed contact point, inertial axes, m", k.contact0.to_vec()),
                vector("v0", "material velocity at r0, inertial axes, m/s", k.v0.to_vec()),
                matrix("J0", "dv0/dz, inertial axes", jac0),
                vector("omega", "wheel angular velocity, inertial axes, rad/s", k.om.to_vec()),
                matrix("J_w", "domega/dz, inertial axes", jom),
                vector("v_c", "wheel-centre velocity, inertial axes, m/s", k.vw.to_vec()),
                vector("axle", "spin axis of the wheel, inertial axes", k.a_i.to_vec()),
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

    pub(super) fn aim(&self, g: &mut Graph) -> FnDef {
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
