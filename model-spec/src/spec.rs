//! The validated, typed model: what `codegen` and `runtime` consume.
//!
//! Invariants (established by [`crate::load`], relied on everywhere else):
//! - every reference (parent, body, point, parameter) resolves;
//! - exactly one body hangs off `world`; every other body has exactly one
//!   parent joint and the joints form a tree, listed parents-first in
//!   [`Spec::tree_order`];
//! - masses are positive, inertia tensors symmetric positive definite and
//!   physically realisable, joint axes unit length;
//! - all values are SI (rad for angles).

use std::ops::Range;

use crate::units::Dim;

/// Byte range of an element in the spec source, kept so that late errors can
/// still point at the text the user wrote.
pub type Span = Range<usize>;

/// A named parameter: every nonzero number of the model lives here, with its unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Name as written, e.g. `m_C`; used as the field name in generated code.
    pub name: String,
    /// Value in SI units.
    pub value: f64,
    /// The quantity as the user wrote it, e.g. `"-22 deg"`.
    pub written: String,
    /// Dimension of the value.
    pub dim: Dim,
    /// Where the parameter is defined.
    pub span: Span,
    /// For a derived parameter, its definition in terms of the others
    /// (`value` is its value at the spec's base values). Code generation
    /// expands it, so the generated `Params` keeps only base parameters.
    pub expr: Option<crate::expr::ParamExpr>,
}

impl Param {
    /// True when the parameter is defined by an expression of others.
    pub fn is_derived(&self) -> bool {
        self.expr.is_some()
    }
}

/// Something in a spec that is allowed but probably a mistake.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    /// What is suspicious.
    pub message: String,
    /// What to do about it.
    pub help: String,
    /// Where.
    pub span: Span,
}

/// A scalar entry of a body, point or joint.
///
/// A literal `0` is a *structural zero*: the generator folds it away and
/// emits no code for it. Everything else is a named parameter, which stays a
/// runtime value of the generated code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    /// Structurally zero.
    Zero,
    /// Index into [`Spec::params`].
    Param(usize),
}

/// A rigid body with its mass properties, given about its CoG in its own axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Short identifier (the thesis's letter: C, S, G, L, H, V).
    pub id: String,
    /// Human-readable name.
    pub name: String,
    /// Mass, kg.
    pub mass: Scalar,
    /// CoG position from the body frame origin, body axes, m.
    pub cog: [Scalar; 3],
    /// Inertia tensor about the CoG, kg m^2 (symmetric), in the axes of
    /// `inertia_frame` (the body axes when that is empty).
    pub inertia: [[Scalar; 3]; 3],
    /// Fixed rotations from the body axes to the axes `inertia` is given
    /// in, applied in order (as a joint's `pre_rotation`): the tensor in
    /// body axes is `A T A^T` with `A` their product.
    pub inertia_frame: Vec<(Axis, Scalar)>,
    /// Where the parameters come from (free text).
    pub source: String,
    /// Where the body is defined.
    pub span: Span,
}

/// Axis of an elementary rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// x axis.
    X,
    /// y axis.
    Y,
    /// z axis.
    Z,
}

/// What a joint lets its child do relative to its parent.
#[derive(Clone, Debug, PartialEq)]
pub enum JointKind {
    /// Six degrees of freedom relative to the world: position of the child
    /// origin in inertial axes and a unit quaternion (scalar first).
    /// Generalized velocities: origin velocity in inertial axes, angular
    /// velocity in the child's own axes.
    Floating {
        /// Names of the 7 coordinates (3 position, 4 quaternion).
        coordinates: [String; 7],
        /// Names of the 6 velocities (3 linear, 3 angular).
        rates: [String; 6],
    },
    /// Rotation by the coordinate about a unit axis (in the pre-rotated frame).
    Revolute {
        /// Unit axis.
        axis: [f64; 3],
    },
    /// Translation by the coordinate along a unit axis (in the pre-rotated frame).
    Prismatic {
        /// Unit axis.
        axis: [f64; 3],
    },
    /// No motion: the child is welded to the parent at the joint frame (a
    /// suspension locked at a chosen travel, a rider bolted on). No
    /// coordinate, no rate.
    Fixed,
}

/// A joint between a parent (or the world) and a child body.
///
/// The child frame is: origin at `origin` (a point of the parent, or the
/// parent origin), axes = parent axes turned by the `pre_rotation`s in order,
/// then the joint motion. For a prismatic joint the child origin moves along
/// the axis by the coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// Kind and axis.
    pub kind: JointKind,
    /// Parent body index, `None` for the world.
    pub parent: Option<usize>,
    /// Child body index.
    pub child: usize,
    /// Joint origin in parent axes, from the parent origin.
    pub origin: [Scalar; 3],
    /// Fixed rotations applied before the joint motion.
    pub pre_rotation: Vec<(Axis, Scalar)>,
    /// The axis as parameters (a direction, normalised where it is used),
    /// when the spec gives it so; the kind's `axis` is then its unit value
    /// at the spec's parameters ([`Spec::joint_axis`] recomputes it).
    pub axis_params: Option<[Scalar; 3]>,
    /// Name of the generalized coordinate (revolute/prismatic).
    pub coordinate: String,
    /// Name of its rate.
    pub rate: String,
    /// Value of the coordinate in the static pose.
    pub static_value: Scalar,
    /// Free-text description.
    pub doc: String,
    /// Where the joint is defined.
    pub span: Span,
}

/// A named material point fixed to a body.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Point name, e.g. `C2`, `H1`.
    pub name: String,
    /// Body index.
    pub body: usize,
    /// Position in body axes from the body origin, m.
    pub at: [Scalar; 3],
    /// Free-text description.
    pub doc: String,
    /// Where the point is defined.
    pub span: Span,
}

/// Toroidal contact geometry of a tyre on a wheel body whose frame origin is
/// the wheel centre and whose spin axis is the joint axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Tyre {
    /// Contact point name, e.g. `H4`.
    pub name: String,
    /// Wheel body index.
    pub wheel: usize,
    /// Radius of the crown circle (wheel centre to tread centre of curvature), m.
    pub crown_circle_radius: Scalar,
    /// Crown (cross-section) radius of the tread, m.
    pub crown_radius: Scalar,
    /// Free-text description.
    pub doc: String,
    /// Where the tyre is defined.
    pub span: Span,
}

/// What a constraint holds. The ground is the plane z = 0 of the inertial
/// frame (normal +z).
#[derive(Clone, Debug, PartialEq)]
pub enum ConstraintKind {
    /// The tyre (index into [`Spec::tyres`]) touches the ground: its lowest
    /// point has height 0 (one holonomic constraint); it may slip.
    Contact {
        /// Tyre index.
        tyre: usize,
    },
    /// The tyre touches the ground and rolls without slipping: the height
    /// constraint and the two horizontal components of the velocity of the
    /// wheel's material point at the contact (nonholonomic).
    Rolling {
        /// Tyre index.
        tyre: usize,
    },
    /// Two named points coincide (a loop closure) along the given inertial
    /// axes: one holonomic constraint per axis.
    Coincident {
        /// First point (index into [`Spec::points`]).
        a: usize,
        /// Second point.
        b: usize,
        /// Inertial axes (0 = x, 1 = y, 2 = z), ascending.
        axes: Vec<usize>,
    },
}

/// A constraint on the tree's motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// Name.
    pub name: String,
    /// What it holds.
    pub kind: ConstraintKind,
    /// Free text.
    pub doc: String,
    /// Where it is defined.
    pub span: Span,
}

/// A validated model.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// Model name, used for generated module names.
    pub name: String,
    /// Free text from the spec.
    pub description: String,
    /// Gravity magnitude parameter (acts along -z of the inertial frame).
    pub gravity: Scalar,
    /// Parameters in file order.
    pub params: Vec<Param>,
    /// Bodies in file order.
    pub bodies: Vec<Body>,
    /// Joints in file order: this is the order of the generalized coordinates.
    pub joints: Vec<Joint>,
    /// Named points.
    pub points: Vec<Point>,
    /// Tyres.
    pub tyres: Vec<Tyre>,
    /// Constraints, in file order.
    pub constraints: Vec<Constraint>,
    /// Kane's independent speeds as the spec names them (indices into z,
    /// ascending); empty for the generator's own choice.
    pub independent_speeds: Vec<usize>,
    /// Joint indices ordered so that every parent comes before its children.
    pub tree_order: Vec<usize>,
    /// What the spec allows but a user should look at (unused parameters).
    pub warnings: Vec<Warning>,
}

impl Spec {
    /// SI value of a scalar.
    pub fn value(&self, s: Scalar) -> f64 {
        match s {
            Scalar::Zero => 0.0,
            Scalar::Param(i) => self.params[i].value,
        }
    }

    /// SI values of a vector.
    pub fn vec3(&self, v: &[Scalar; 3]) -> [f64; 3] {
        [self.value(v[0]), self.value(v[1]), self.value(v[2])]
    }

    /// The base parameters (those not derived), in file order: the fields
    /// of the generated `Params`.
    pub fn base_params(&self) -> impl Iterator<Item = &Param> {
        self.params.iter().filter(|p| !p.is_derived())
    }

    /// Recomputes every derived parameter from the base values now in
    /// `params` (definitions are evaluated in dependency order).
    pub fn rederive(&mut self) {
        for i in self.derive_order() {
            let e = self.params[i].expr.clone().expect("derived");
            let v = e.eval(&|k| self.params[k].value);
            self.params[i].value = v;
        }
    }

    /// Derived parameters ordered so that each comes after those it uses.
    pub fn derive_order(&self) -> Vec<usize> {
        fn visit(spec: &Spec, i: usize, done: &mut Vec<bool>, out: &mut Vec<usize>) {
            if done[i] {
                return;
            }
            done[i] = true;
            if let Some(e) = &spec.params[i].expr {
                let mut deps = Vec::new();
                e.params(&mut deps);
                for d in deps {
                    visit(spec, d, done, out);
                }
                out.push(i);
            }
        }
        let mut done = vec![false; self.params.len()];
        let mut out = Vec::new();
        for i in 0..self.params.len() {
            visit(self, i, &mut done, &mut out);
        }
        out
    }

    /// The unit axis of joint `j` (revolute or prismatic) at the current
    /// parameter values.
    pub fn joint_axis(&self, j: &Joint) -> [f64; 3] {
        match (&j.kind, &j.axis_params) {
            (_, Some(v)) => {
                let a = self.vec3(v);
                let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                [a[0] / n, a[1] / n, a[2] / n]
            }
            (JointKind::Revolute { axis } | JointKind::Prismatic { axis }, None) => *axis,
            (JointKind::Floating { .. } | JointKind::Fixed, None) => {
                panic!("a floating or fixed joint has no axis")
            }
        }
    }

    /// Index of the parameter called `name`.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }

    /// Index of the body with identifier `id`.
    pub fn body_index(&self, id: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.id == id)
    }

    /// The joint whose child is body `b`.
    pub fn joint_of(&self, b: usize) -> &Joint {
        self.joints
            .iter()
            .find(|j| j.child == b)
            .expect("validated: every body has a joint")
    }

    /// The floating joint, if the model has a free-flying root.
    pub fn floating_joint(&self) -> Option<&Joint> {
        self.joints
            .iter()
            .find(|j| matches!(j.kind, JointKind::Floating { .. }))
    }

    /// Names of the generalized coordinates y, in order.
    pub fn coordinate_names(&self) -> Vec<String> {
        self.joint_names(|c, _| c, |j| &j.coordinate)
    }

    /// Names of the generalized velocities z, in order.
    pub fn rate_names(&self) -> Vec<String> {
        self.joint_names(|_, r| r, |j| &j.rate)
    }

    /// The joints' names in coordinate order: a floating joint contributes
    /// the list `floating` picks from (coordinates, rates), the others `single`.
    fn joint_names<'a>(
        &'a self,
        floating: impl Fn(&'a [String], &'a [String]) -> &'a [String],
        single: impl Fn(&'a Joint) -> &'a String,
    ) -> Vec<String> {
        let mut out = Vec::new();
        for j in &self.joints {
            match &j.kind {
                JointKind::Floating { coordinates, rates } => {
                    out.extend(floating(coordinates, rates).iter().cloned())
                }
                JointKind::Fixed => {}
                _ => out.push(single(j).clone()),
            }
        }
        out
    }

    /// Number of generalized coordinates (length of y).
    pub fn n_y(&self) -> usize {
        self.coordinate_names().len()
    }

    /// Number of generalized velocities (length of z).
    pub fn n_z(&self) -> usize {
        self.rate_names().len()
    }

    /// Offsets of joint `j`'s first coordinate in y and first rate in z.
    pub fn offsets(&self, j: usize) -> (usize, usize) {
        let (mut oy, mut oz) = (0, 0);
        for jt in &self.joints[..j] {
            match jt.kind {
                JointKind::Floating { .. } => {
                    oy += 7;
                    oz += 6;
                }
                JointKind::Fixed => {}
                _ => {
                    oy += 1;
                    oz += 1;
                }
            }
        }
        (oy, oz)
    }

    /// The static pose y0: floating root at the origin, level, identity
    /// quaternion; other coordinates at their `static` values.
    pub fn static_pose(&self) -> Vec<f64> {
        let mut y = Vec::new();
        for j in &self.joints {
            match j.kind {
                JointKind::Floating { .. } => y.extend([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
                JointKind::Fixed => {}
                _ => y.push(self.value(j.static_value)),
            }
        }
        y
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| self.value(b.mass)).sum()
    }

    /// Index of the point called `name`.
    pub fn point_index(&self, name: &str) -> Option<usize> {
        self.points.iter().position(|p| p.name == name)
    }
}
