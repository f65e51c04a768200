//! The joints: kinds with their axes and coordinate names, origins at
//! points of the parent, fixed pre-rotations and static values. Which joints
//! the tree check can judge is decided here (unknown or duplicated bodies
//! are reported where they are named).

use std::collections::HashMap;

use toml::Spanned;

use crate::error::Problem;
use crate::raw::{RawJoint, RawScalar, RawSpec, RawVec};
use crate::spec::{Axis, Joint, JointKind, Point, Scalar, Span};
use crate::units::Dim;

use super::ctx::{Ctx, check_names, closest, lookup_body, sp};

/// The joints, and per joint whether its place in the tree is unresolved.
pub(super) fn read(
    ctx: &mut Ctx,
    raw: &RawSpec,
    body_ix: &HashMap<&str, usize>,
    points: &[Point],
) -> (Vec<Joint>, Vec<bool>) {
    // Joints.
    check_names(
        ctx,
        "joint",
        raw.joints
            .iter()
            .map(|j| (j.get_ref().name.get_ref().as_str(), j.get_ref().name.span())),
    );
    let mut joints = Vec::new();
    let mut coord_names: Vec<(String, Span)> = Vec::new();
    // Body ids given twice (reported above): a joint naming one cannot say
    // which body it means, so the tree checks leave it out.
    let duplicated: std::collections::HashSet<&str> = raw
        .bodies
        .iter()
        .enumerate()
        .filter(|(i, b)| {
            raw.bodies[..*i]
                .iter()
                .any(|o| o.get_ref().id == b.get_ref().id)
        })
        .map(|(_, b)| b.get_ref().id.get_ref().as_str())
        .collect();
    // Per joint: its place in the tree is unknown (an unknown or duplicated
    // parent or child, reported where it is named).
    let mut unresolved = Vec::new();
    for j in &raw.joints {
        let rj = j.get_ref();
        let parent = if rj.parent.get_ref() == "world" {
            None
        } else {
            lookup_body(ctx, &body_ix, &rj.parent, true)
        };
        let child = lookup_body(ctx, &body_ix, &rj.child, false).unwrap_or(usize::MAX);
        unresolved.push(
            (rj.parent.get_ref() != "world" && parent.is_none())
                || [rj.parent.get_ref(), rj.child.get_ref()]
                    .iter()
                    .any(|n| duplicated.contains(n.as_str())),
        );
        let (kind, coordinate, rate, axis_params) =
            kind(ctx, rj, j.span(), parent, &mut coord_names);
        let origin = origin(ctx, rj, parent, points);
        let pre_rotation = pre_rotations(ctx, rj);
        let static_dim = if matches!(kind, JointKind::Prismatic { .. }) {
            Dim::LENGTH
        } else {
            Dim::ANGLE
        };
        let static_value = match &rj.static_value {
            Some(s) => ctx.scalar(s, static_dim, "a static joint value"),
            None => Scalar::Zero,
        };
        joints.push(Joint {
            name: rj.name.get_ref().clone(),
            kind,
            parent,
            child,
            origin,
            pre_rotation,
            axis_params,
            coordinate,
            rate,
            static_value,
            doc: rj.doc.clone(),
            span: j.span(),
        });
    }
    check_names(
        ctx,
        "coordinate",
        coord_names.iter().map(|(n, s)| (n.as_str(), s.clone())),
    );
    (joints, unresolved)
}

/// The joint's kind with its normalised axis, and its coordinate and rate
/// names (registered in `coord_names` for the duplicate check).
fn kind(
    ctx: &mut Ctx,
    rj: &RawJoint,
    span: Span,
    parent: Option<usize>,
    coord_names: &mut Vec<(String, Span)>,
) -> (JointKind, String, String, Option<[Scalar; 3]>) {
    let axis = rj.axis.as_ref().map(|a| joint_axis(ctx, rj, a));
    let kind_text = rj.kind.get_ref().as_str();
    let need = |ctx: &mut Ctx, what: &str| {
        ctx.invalid(
            format!("a {kind_text} joint needs `{what}`"),
            &span,
            format!("`{what}` missing"),
        );
    };
    let (kind, coordinate, rate, axis_params) = match kind_text {
        "floating" => {
            let names = |ctx: &mut Ctx,
                         v: &Option<Spanned<Vec<String>>>,
                         n: usize,
                         what: &str|
             -> Vec<String> {
                match v {
                    Some(v) if v.get_ref().len() == n => v.get_ref().clone(),
                    Some(v) => {
                        ctx.invalid(
                            format!("`{what}` of a floating joint needs {n} names"),
                            &v.span(),
                            format!("expected {n} names"),
                        );
                        (0..n).map(|i| format!("{what}{i}")).collect()
                    }
                    None => {
                        need(ctx, what);
                        (0..n).map(|i| format!("{what}{i}")).collect()
                    }
                }
            };
            let c = names(ctx, &rj.coordinates, 7, "coordinates");
            let r = names(ctx, &rj.rates, 6, "rates");
            if parent.is_some() {
                ctx.invalid(
                    "a floating joint must have parent `world`",
                    &rj.parent.span(),
                    "not `world`",
                );
            }
            if let Some(cs) = &rj.coordinates {
                coord_names.extend(c.iter().map(|n| (n.clone(), cs.span())));
            }
            (
                JointKind::Floating {
                    coordinates: c.try_into().unwrap(),
                    rates: r.try_into().unwrap(),
                },
                String::new(),
                String::new(),
                None,
            )
        }
        "fixed" => {
            for (given, what) in [
                (rj.axis.as_ref().map(|a| a.span()), "axis"),
                (rj.coordinate.as_ref().map(|a| a.span()), "coordinate"),
                (rj.rate.as_ref().map(|a| a.span()), "rate"),
                (rj.static_value.as_ref().map(|a| a.span()), "static"),
            ] {
                if let Some(at) = given {
                    ctx.invalid(
                        format!("a fixed joint has no `{what}` (it does not move)"),
                        &at,
                        "remove it",
                    );
                }
            }
            (JointKind::Fixed, String::new(), String::new(), None)
        }
        "revolute" | "prismatic" => {
            let (axis, axis_params) = axis.unwrap_or_else(|| {
                need(ctx, "axis");
                ([0.0, 0.0, 1.0], None)
            });
            let c = rj
                .coordinate
                .as_ref()
                .map(|c| c.get_ref().clone())
                .unwrap_or_else(|| {
                    need(ctx, "coordinate");
                    String::new()
                });
            let r = rj
                .rate
                .as_ref()
                .map(|c| c.get_ref().clone())
                .unwrap_or_else(|| {
                    need(ctx, "rate");
                    String::new()
                });
            if let Some(cs) = &rj.coordinate {
                coord_names.push((c.clone(), cs.span()));
            }
            let k = if kind_text == "revolute" {
                JointKind::Revolute { axis }
            } else {
                JointKind::Prismatic { axis }
            };
            (k, c, r, axis_params)
        }
        other => {
            ctx.invalid(
                format!("unknown joint type `{other}`"),
                &rj.kind.span(),
                "expected floating, revolute, prismatic or fixed",
            );
            (
                JointKind::Revolute {
                    axis: [0.0, 0.0, 1.0],
                },
                String::new(),
                String::new(),
                None,
            )
        }
    };
    (kind, coordinate, rate, axis_params)
}

/// A joint axis: literal numbers (normalised here), or parameter names and
/// zeros, a direction the generated code normalises (so it follows the
/// parameters). Returns the unit value at the spec's parameters and the
/// parameters, if any.
fn joint_axis(ctx: &mut Ctx, rj: &RawJoint, a: &RawVec) -> ([f64; 3], Option<[Scalar; 3]>) {
    let v = a.get_ref();
    if v.len() != 3 {
        ctx.invalid("axis needs 3 components", &a.span(), "expected [x, y, z]");
        return ([0.0, 0.0, 1.0], None);
    }
    let named = v.iter().any(|e| matches!(e.get_ref(), RawScalar::Name(_)));
    let (value, params) = if named {
        // The unit of the first named entry; all must agree (a direction in
        // metres, between two points, is as good as a dimensionless one).
        let dim = v
            .iter()
            .find_map(|e| match e.get_ref() {
                RawScalar::Name(n) => ctx.param_ix.get(n).map(|&i| ctx.params[i].dim),
                RawScalar::Number(_) => None,
            })
            .unwrap_or(Dim::ONE);
        let mut s = [Scalar::Zero; 3];
        for (k, e) in v.iter().enumerate() {
            match e.get_ref() {
                RawScalar::Number(x) if *x != 0.0 => ctx.invalid(
                    format!(
                        "axis entry {x} beside parameter names: name it in [parameters] too (only 0 may be written bare in an axis of parameters)"
                    ),
                    &e.span(),
                    "number in an axis of parameters",
                ),
                _ => s[k] = ctx.scalar(e, dim, "a joint axis"),
            }
        }
        (ctx_vec(ctx, &s), Some(s))
    } else {
        let x = |e: &Spanned<RawScalar>| match e.get_ref() {
            RawScalar::Number(x) => *x,
            RawScalar::Name(_) => unreachable!("no names"),
        };
        ([x(&v[0]), x(&v[1]), x(&v[2])], None)
    };
    let n = (value[0] * value[0] + value[1] * value[1] + value[2] * value[2]).sqrt();
    if !(n > 1e-12) {
        ctx.problems.push(Problem::ZeroAxis {
            joint: rj.name.get_ref().clone(),
            at: sp(&a.span()),
        });
        return ([0.0, 0.0, 1.0], None);
    }
    ([value[0] / n, value[1] / n, value[2] / n], params)
}

fn ctx_vec(ctx: &Ctx, s: &[Scalar; 3]) -> [f64; 3] {
    [ctx.value(s[0]), ctx.value(s[1]), ctx.value(s[2])]
}

/// The joint's origin: a point of the parent body, or the parent's origin.
fn origin(ctx: &mut Ctx, rj: &RawJoint, parent: Option<usize>, points: &[Point]) -> [Scalar; 3] {
    let origin = match &rj.origin {
        None => [Scalar::Zero; 3],
        Some(o) => match points.iter().find(|p| &p.name == o.get_ref()) {
            Some(p) => {
                if parent.is_some_and(|pb| pb != p.body) || (parent.is_none()) {
                    ctx.invalid(
                        format!(
                            "joint origin `{}` is not a point of the parent body",
                            o.get_ref()
                        ),
                        &o.span(),
                        "origin must be a point of the parent",
                    );
                }
                p.at
            }
            None => {
                let help = closest(o.get_ref(), points.iter().map(|p| p.name.as_str()), "point");
                ctx.problems.push(Problem::Unknown {
                    kind: "point",
                    name: o.get_ref().clone(),
                    at: sp(&o.span()),
                    help,
                });
                [Scalar::Zero; 3]
            }
        },
    };
    origin
}

/// The fixed rotations applied before the joint motion.
fn pre_rotations(ctx: &mut Ctx, rj: &RawJoint) -> Vec<(Axis, Scalar)> {
    rotations(ctx, &rj.pre_rotation)
}

/// A list of fixed elementary rotations (a joint's pre-rotation, a body's
/// inertia frame).
pub(super) fn rotations(
    ctx: &mut Ctx,
    list: &[Spanned<crate::raw::RawRotation>],
) -> Vec<(Axis, Scalar)> {
    let mut pre_rotation = Vec::new();
    for r in list {
        let rr = r.get_ref();
        let axis = match rr.axis.get_ref().as_str() {
            "x" => Axis::X,
            "y" => Axis::Y,
            "z" => Axis::Z,
            _ => {
                ctx.invalid(
                    "rotation axis must be \"x\", \"y\" or \"z\"",
                    &rr.axis.span(),
                    "unknown axis",
                );
                Axis::X
            }
        };
        let angle = ctx.scalar(&rr.angle, Dim::ANGLE, "a rotation angle");
        pre_rotation.push((axis, angle));
    }
    pre_rotation
}
