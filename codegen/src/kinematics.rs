//! Symbolic kinematics of a spec's joint tree, by recursion from the root
//! (thesis Eqs. 3.1-3.13, 4.5-4.9): for every body its orientation and
//! origin in root axes and the columns of its velocity Jacobians with respect
//! to z. Recursion gives velocities linear in z directly, far smaller than
//! differentiating positions; the runtime tests check them against an
//! independent numeric composition.
//!
//! "Root axes" R are the axes of the floating root body (the chassis C),
//! or the inertial axes when the root is fixed to the world. Quantities are
//! kept in R because the quaternion then enters only through `A_IR`.

use model_spec::{Axis, JointKind, Scalar, Spec};

use crate::expr::{Graph, Id};
use crate::linalg::{M3, V3, transpose};

/// A body whose inertia is invariant under its own joint rotation (a wheel):
/// its rotational terms are formed in the carrier frame W, before the spin.
#[derive(Clone, Debug)]
pub struct Spin {
    /// z column of the spin rate.
    pub col: usize,
    /// Spin axis in W.
    pub axis: [f64; 3],
}

/// Symbolic kinematics of one body.
#[derive(Clone, Debug)]
pub struct BodyKin {
    /// Body axes to root axes.
    pub a_rb: M3,
    /// Origin from the root origin, root axes.
    pub r: V3,
    /// Angular-velocity Jacobian columns in root axes (one per z).
    pub jw_r: Vec<V3>,
    /// Angular-velocity Jacobian columns in body axes.
    pub jw_b: Vec<V3>,
    /// Origin-velocity Jacobian columns in root axes, without the floating
    /// root's own translation (which is z[0..3] in inertial axes).
    pub jv: Vec<V3>,
    /// CoG offset from the origin, root axes.
    pub cog_r: V3,
    /// CoG-velocity Jacobian columns in root axes.
    pub jc: Vec<V3>,
    /// Angular-velocity columns in the working frame W of the rotational
    /// terms: the body axes, or for a [`Spin`] body its carrier frame.
    pub jw_w: Vec<V3>,
    /// Set when W is the carrier frame.
    pub spin: Option<Spin>,
    /// Mass.
    pub mass: Id,
    /// Inertia tensor about the CoG in W (equal to the body-axes tensor).
    pub inertia: M3,
}

/// Symbolic kinematics of the whole tree.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// Generalized coordinate variables.
    pub y: Vec<Id>,
    /// Generalized velocity variables.
    pub z: Vec<Id>,
    /// True when the root is a floating joint.
    pub floating: bool,
    /// Root axes to inertial axes (`A_IC(p)` for the racebike).
    pub a_ir: M3,
    /// Root origin in inertial axes.
    pub r0: V3,
    /// Root origin velocity, inertial axes.
    pub v0: V3,
    /// Root angular velocity, root axes.
    pub omega_r: V3,
    /// Per body, spec order.
    pub bodies: Vec<BodyKin>,
    /// (coordinate, rate) variable pairs of the non-floating joints.
    pub joint_rates: Vec<(Id, Id)>,
    /// Assumptions on parameter values the derivation relies on
    /// (pairs of parameters that must be equal, with the reason).
    pub equalities: Vec<(usize, usize, String)>,
}

/// The graph node of a spec scalar (a structural zero or a parameter).
pub fn scalar(g: &mut Graph, s: Scalar) -> Id {
    match s {
        Scalar::Zero => g.zero(),
        Scalar::Param(i) => g.param(i),
    }
}

/// The graph nodes of a spec vector.
pub fn vec3(g: &mut Graph, v: &[Scalar; 3]) -> V3 {
    [scalar(g, v[0]), scalar(g, v[1]), scalar(g, v[2])]
}

fn axis_index(a: Axis) -> usize {
    match a {
        Axis::X => 0,
        Axis::Y => 1,
        Axis::Z => 2,
    }
}

/// A joint axis in the graph: literal (unit), or set by parameters.
#[derive(Clone, Copy, Debug)]
pub enum JointAxis {
    /// A literal unit vector.
    Fixed([f64; 3]),
    /// A unit vector of parameter-only nodes (the spec's direction, normalised).
    Sym(V3),
}

impl JointAxis {
    /// The axis of `joint` (revolute or prismatic).
    pub fn of(g: &mut Graph, spec: &Spec, joint: &model_spec::Joint) -> JointAxis {
        match &joint.axis_params {
            Some(v) => {
                let v = vec3(g, v);
                JointAxis::Sym(g.v_normalize(&v))
            }
            None => JointAxis::Fixed(spec.joint_axis(joint)),
        }
    }

    /// The axis as nodes.
    pub fn nodes(self, g: &mut Graph) -> V3 {
        match self {
            JointAxis::Fixed(a) => g.v_const(a),
            JointAxis::Sym(v) => v,
        }
    }

    /// The rotation by (cos c, sin s) about it.
    pub fn rotation(self, g: &mut Graph, c: Id, s: Id) -> M3 {
        match self {
            JointAxis::Fixed(a) => g.axis_rotation(a, c, s),
            JointAxis::Sym(v) => g.axis_rotation_sym(v, c, s),
        }
    }
}

/// The product of fixed elementary rotations (a pre-rotation, an inertia frame).
pub fn rotations(g: &mut Graph, list: &[(Axis, Scalar)]) -> M3 {
    let mut r = g.m_identity();
    for (ax, ang) in list {
        let a = scalar(g, *ang);
        let (ca, sa) = (g.cos(a), g.sin(a));
        let e = g.elementary_rotation(axis_index(*ax), ca, sa);
        r = g.mat_mul(&r, &e);
    }
    r
}

/// Linear combination `sum_j cols[j] z_j`.
pub fn combine(g: &mut Graph, cols: &[V3], z: &[Id]) -> V3 {
    let mut acc = g.v_zero();
    for (c, &zj) in cols.iter().zip(z) {
        if !g.v_is_zero(c) {
            let t = g.v_scale(zj, c);
            acc = g.v_add(&acc, &t);
        }
    }
    acc
}

/// Whether a body can use the carrier-frame form: a leaf on a revolute
/// joint about a coordinate axis, CoG on the axis, and an inertia tensor
/// that commutes with rotations about it. Returns the parameter pair that
/// must stay equal.
fn spin_invariant(spec: &Spec, b: usize) -> Option<(usize, Option<(usize, usize)>)> {
    let j = spec.joint_of(b);
    let JointKind::Revolute { axis } = j.kind else {
        return None;
    };
    // An axis or an inertia frame the parameters set: no structural claim.
    if j.axis_params.is_some() || !spec.bodies[b].inertia_frame.is_empty() {
        return None;
    }
    let k = (0..3).find(|&k| axis[k] == 1.0)?;
    if spec.joints.iter().any(|jj| jj.parent == Some(b)) || spec.points.iter().any(|p| p.body == b)
    {
        return None;
    }
    let body = &spec.bodies[b];
    if body.cog.iter().any(|c| *c != Scalar::Zero) {
        return None;
    }
    let (u, v) = match k {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let t = &body.inertia;
    let zero = |s: Scalar| s == Scalar::Zero;
    if !(zero(t[k][u])
        && zero(t[k][v])
        && zero(t[u][v])
        && zero(t[u][k])
        && zero(t[v][k])
        && zero(t[v][u]))
    {
        return None;
    }
    match (t[u][u], t[v][v]) {
        (a, c) if a == c => Some((k, None)),
        (Scalar::Param(a), Scalar::Param(c)) if spec.params[a].value == spec.params[c].value => {
            Some((k, Some((a, c))))
        }
        _ => None,
    }
}

/// Builds the symbolic kinematics of `spec`, creating the y and z variables.
pub fn build(g: &mut Graph, spec: &Spec) -> Kinematics {
    let y: Vec<Id> = spec
        .coordinate_names()
        .into_iter()
        .map(|n| g.new_var(n))
        .collect();
    let z: Vec<Id> = spec
        .rate_names()
        .into_iter()
        .map(|n| g.new_var(n))
        .collect();
    let nz = z.len();
    let floating = spec.floating_joint().is_some();
    let zero3 = g.v_zero();
    let (a_ir, r0, v0, omega_r) = if floating {
        (
            g.quaternion_matrix([y[3], y[4], y[5], y[6]]),
            [y[0], y[1], y[2]],
            [z[0], z[1], z[2]],
            [z[3], z[4], z[5]],
        )
    } else {
        (g.m_identity(), zero3, zero3, zero3)
    };
    let mut bodies: Vec<Option<BodyKin>> = vec![None; spec.bodies.len()];
    let mut joint_rates = Vec::new();
    let mut equalities = Vec::new();
    for &ji in &spec.tree_order {
        let joint = &spec.joints[ji];
        let (oy, oz) = spec.offsets(ji);
        let c = joint.child;
        let body = &spec.bodies[c];
        let mass = scalar(g, body.mass);
        let mut inertia = [
            vec3(g, &body.inertia[0]),
            vec3(g, &body.inertia[1]),
            vec3(g, &body.inertia[2]),
        ];
        if !body.inertia_frame.is_empty() {
            // Given in rotated axes F: in body axes A T A^T, A = A_BF.
            let a = rotations(g, &body.inertia_frame);
            let at = g.mat_mul(&a, &inertia);
            inertia = g.mat_mul(&at, &transpose(&a));
        }
        let cog_b = vec3(g, &body.cog);
        let mut bk = match &joint.kind {
            JointKind::Floating { .. } => floating_root(g, oz, nz, zero3, mass, inertia),
            kind => {
                // A fixed joint has no coordinate (nor a place in y and z).
                let moving = !matches!(kind, JointKind::Fixed);
                let q = if moving { y[oy] } else { g.zero() };
                if moving {
                    joint_rates.push((q, z[oz]));
                }
                let parent = match joint.parent {
                    Some(p) => bodies[p].clone().expect("tree order: parent first"),
                    None => {
                        let ident = g.m_identity();
                        BodyKin {
                            a_rb: ident,
                            r: zero3,
                            jw_r: vec![zero3; nz],
                            jw_b: vec![zero3; nz],
                            jv: vec![zero3; nz],
                            cog_r: zero3,
                            jc: vec![],
                            jw_w: vec![],
                            spin: None,
                            mass,
                            inertia,
                        }
                    }
                };
                // Fixed pre-rotation P (parent axes -> pre-rotated axes).
                let pre = rotations(g, &joint.pre_rotation);
                let origin = vec3(g, &joint.origin);
                let o_r = g.mat_vec(&parent.a_rb, &origin);
                let a_rw = g.mat_mul(&parent.a_rb, &pre);
                let pre_t = transpose(&pre);
                let jw_w_inherited: Vec<V3> =
                    parent.jw_b.iter().map(|c| g.mat_vec(&pre_t, c)).collect();
                let link = Link {
                    parent,
                    pre,
                    origin,
                    o_r,
                    a_rw,
                    jw_w_inherited,
                    q,
                    oz,
                    zero3,
                    mass,
                    inertia,
                };
                match kind {
                    JointKind::Revolute { .. } => {
                        let axis = JointAxis::of(g, spec, joint);
                        revolute_child(g, spec, c, axis, link, &mut equalities)
                    }
                    JointKind::Prismatic { .. } => {
                        let axis = JointAxis::of(g, spec, joint);
                        prismatic_child(g, axis, link)
                    }
                    JointKind::Fixed => fixed_child(g, link),
                    JointKind::Floating { .. } => unreachable!(),
                }
            }
        };
        // CoG lever and CoG velocity columns.
        bk.cog_r = g.mat_vec(&bk.a_rb, &cog_b);
        bk.jc = (0..nz)
            .map(|j| {
                let x = g.cross(&bk.jw_r[j], &bk.cog_r);
                g.v_add(&bk.jv[j], &x)
            })
            .collect();
        bodies[c] = Some(bk);
    }
    Kinematics {
        y,
        z,
        floating,
        a_ir,
        r0,
        v0,
        omega_r,
        bodies: bodies
            .into_iter()
            .map(|b| b.expect("every body is in the tree"))
            .collect(),
        joint_rates,
        equalities,
    }
}

/// What a revolute or prismatic child takes from its parent through the
/// joint frame (parent axes turned by the fixed pre-rotation).
struct Link {
    parent: BodyKin,
    pre: M3,
    origin: V3,
    o_r: V3,
    a_rw: M3,
    jw_w_inherited: Vec<V3>,
    q: Id,
    oz: usize,
    zero3: V3,
    mass: Id,
    inertia: [V3; 3],
}

/// The root body of a floating joint: its frame is the root frame, its
/// angular velocity the three chassis rates.
fn floating_root(
    g: &mut Graph,
    oz: usize,
    nz: usize,
    zero3: V3,
    mass: Id,
    inertia: [V3; 3],
) -> BodyKin {
    let mut jw = vec![zero3; nz];
    for i in 0..3 {
        let mut e = [0.0; 3];
        e[i] = 1.0;
        jw[oz + 3 + i] = g.v_const(e);
    }
    let ident = g.m_identity();
    BodyKin {
        a_rb: ident,
        r: zero3,
        jw_r: jw.clone(),
        jw_b: jw.clone(),
        jv: vec![zero3; nz],
        cog_r: zero3,
        jc: vec![],
        jw_w: jw,
        spin: None,
        mass,
        inertia,
    }
}

/// A body turning about `axis` relative to its parent; a wheel symmetric
/// about its axle keeps its carrier frame (and records the parameter
/// equalities that symmetry needs).
fn revolute_child(
    g: &mut Graph,
    spec: &Spec,
    c: usize,
    axis: JointAxis,
    link: Link,
    equalities: &mut Vec<(usize, usize, String)>,
) -> BodyKin {
    let Link {
        parent,
        origin: _,
        o_r,
        a_rw,
        jw_w_inherited,
        q,
        oz,
        zero3,
        mass,
        inertia,
        ..
    } = link;
    let nz = parent.jv.len();
    let body = &spec.bodies[c];

    let (cq, sq) = (g.cos(q), g.sin(q));
    let rot = axis.rotation(g, cq, sq);
    let rot_t = transpose(&rot);
    let a_rb = g.mat_mul(&a_rw, &rot);
    let r = g.v_add(&parent.r, &o_r);
    let av = axis.nodes(g);
    let axis_r = g.mat_vec(&a_rw, &av);
    let mut jw_r = parent.jw_r.clone();
    jw_r[oz] = axis_r;
    let mut jw_w = jw_w_inherited;
    jw_w[oz] = av;
    let jw_b: Vec<V3> = jw_w.iter().map(|c| g.mat_vec(&rot_t, c)).collect();
    let jv: Vec<V3> = (0..nz)
        .map(|j| {
            let x = g.cross(&parent.jw_r[j], &o_r);
            g.v_add(&parent.jv[j], &x)
        })
        .collect();
    let spin = spin_invariant(spec, c).map(|(_, eq)| {
            if let Some((a, b)) = eq {
                equalities.push((
                    a,
                    b,
                    format!(
                        "{} and {} must be equal: body {} is derived as axisymmetric about its spin axis",
                        spec.params[a].name, spec.params[b].name, body.id
                    ),
                ));
            }
            let JointAxis::Fixed(axis) = axis else {
                unreachable!("spin_invariant needs a literal axis")
            };
            Spin { col: oz, axis }
        });
    let jw_w = if spin.is_some() { jw_w } else { jw_b.clone() };
    BodyKin {
        a_rb,
        r,
        jw_r,
        jw_b,
        jv,
        cog_r: zero3,
        jc: vec![],
        jw_w,
        spin,
        mass,
        inertia,
    }
}

/// A body welded to its parent at the joint frame: the parent's angular
/// velocity columns, its velocity columns carried to the joint origin.
fn fixed_child(g: &mut Graph, link: Link) -> BodyKin {
    let o_r = link.o_r;
    carried(g, link, o_r)
}

/// A body sliding along `axis` (in the pre-rotated parent frame).
fn prismatic_child(g: &mut Graph, axis: JointAxis, link: Link) -> BodyKin {
    let av = axis.nodes(g);
    let dir_p = g.mat_vec(&link.pre, &av);
    let s_dir = g.v_scale(link.q, &dir_p);
    let lever_p = g.v_add(&link.origin, &s_dir);
    let lever = g.mat_vec(&link.parent.a_rb, &lever_p);
    let oz = link.oz;
    let dir_r = g.mat_vec(&link.parent.a_rb, &dir_p);
    let mut bk = carried(g, link, lever);
    bk.jv[oz] = dir_r;
    bk
}

/// A body that turns with its parent, its origin at `lever` (root axes)
/// from the parent's: the parent's angular velocity columns, its velocity
/// columns carried along the lever.
fn carried(g: &mut Graph, link: Link, lever: V3) -> BodyKin {
    let Link {
        parent,
        a_rw,
        jw_w_inherited,
        zero3,
        mass,
        inertia,
        ..
    } = link;
    let r = g.v_add(&parent.r, &lever);
    let jv: Vec<V3> = (0..parent.jv.len())
        .map(|j| {
            let x = g.cross(&parent.jw_r[j], &lever);
            g.v_add(&parent.jv[j], &x)
        })
        .collect();
    BodyKin {
        a_rb: a_rw,
        r,
        jw_r: parent.jw_r.clone(),
        jw_b: jw_w_inherited.clone(),
        jv,
        cog_r: zero3,
        jc: vec![],
        jw_w: jw_w_inherited,
        spin: None,
        mass,
        inertia,
    }
}

impl Kinematics {
    /// Inertial position of a point given in body `b` axes from its origin.
    pub fn point_position(&self, g: &mut Graph, b: usize, at: &V3) -> V3 {
        let bk = &self.bodies[b];
        let lever = g.mat_vec(&bk.a_rb, at);
        let rr = g.v_add(&bk.r, &lever);
        let ri = g.mat_vec(&self.a_ir, &rr);
        g.v_add(&self.r0, &ri)
    }

    /// Velocity, in root axes and without the root translation, of a point of body `b`.
    pub fn point_velocity_r(&self, g: &mut Graph, b: usize, at: &V3) -> V3 {
        let bk = &self.bodies[b];
        let lever = g.mat_vec(&bk.a_rb, at);
        let cols: Vec<V3> = (0..self.z.len())
            .map(|j| {
                let x = g.cross(&bk.jw_r[j], &lever);
                g.v_add(&bk.jv[j], &x)
            })
            .collect();
        combine(g, &cols, &self.z)
    }

    /// Inertial velocity of a point of body `b` (Eq. 4.9 along the chain).
    pub fn point_velocity(&self, g: &mut Graph, b: usize, at: &V3) -> V3 {
        let w = self.point_velocity_r(g, b, at);
        self.to_inertial_velocity(g, &w)
    }

    /// `v0 + A_IR w`.
    pub fn to_inertial_velocity(&self, g: &mut Graph, w: &V3) -> V3 {
        let wi = g.mat_vec(&self.a_ir, w);
        g.v_add(&self.v0, &wi)
    }

    /// Angular velocity of body `b` in its own axes.
    pub fn omega_body(&self, g: &mut Graph, b: usize) -> V3 {
        combine(g, &self.bodies[b].jw_b, &self.z)
    }

    /// Angular velocity of body `b` in inertial axes.
    pub fn omega_inertial(&self, g: &mut Graph, b: usize) -> V3 {
        let w = combine(g, &self.bodies[b].jw_r, &self.z);
        g.mat_vec(&self.a_ir, &w)
    }

    /// Seeds of the directional derivative along the joint coordinates:
    /// each coordinate's tangent is its rate (z held fixed).
    pub fn joint_seeds(&self, g: &Graph) -> std::collections::HashMap<u32, Id> {
        self.joint_rates
            .iter()
            .map(|&(q, qd)| (g.var_index(q).unwrap(), qd))
            .collect()
    }
}
