//! Named points and tyre contacts: one namespace, names that do not clash
//! with generated functions, each on a known body; tyres on revolute wheels.

use std::collections::HashMap;

use crate::raw::RawSpec;
use crate::spec::{Joint, JointKind, Point, Tyre};
use crate::units::Dim;

use super::ctx::{Ctx, check_names, is_ident, lookup_body};

/// The named points.
pub(super) fn read(ctx: &mut Ctx, raw: &RawSpec, body_ix: &HashMap<&str, usize>) -> Vec<Point> {
    // Points (needed by joint origins); tyre contact points share their namespace.
    check_names(
        ctx,
        "point",
        raw.points
            .iter()
            .map(|p| (p.get_ref().name.get_ref().as_str(), p.get_ref().name.span()))
            .chain(
                raw.tyres
                    .iter()
                    .map(|t| (t.get_ref().name.get_ref().as_str(), t.get_ref().name.span())),
            ),
    );
    // A point or tyre contact `P` generates `f_rPI` and `f_vPI`; body `B`'s
    // CoG functions are `f_rB0I` and `f_vB0I`: a point called `B0` would
    // generate the same function twice.
    for (name, span) in raw
        .points
        .iter()
        .map(|p| &p.get_ref().name)
        .chain(raw.tyres.iter().map(|t| &t.get_ref().name))
        .map(|n| (n.get_ref(), n.span()))
    {
        if let Some(b) = raw
            .bodies
            .iter()
            .find(|b| format!("{}0", b.get_ref().id.get_ref()) == *name)
        {
            ctx.invalid(
                format!(
                    "point name `{name}` would generate `f_r{name}I`, which is already the CoG position of body `{}`",
                    b.get_ref().id.get_ref()
                ),
                &span,
                "clashes with a body's CoG (`<body>0`)",
            );
        }
    }
    let mut points = Vec::new();
    for p in &raw.points {
        let rp = p.get_ref();
        let body = lookup_body(ctx, &body_ix, &rp.body, false);
        let at = ctx.vec3(&rp.at, Dim::LENGTH, "a point position");
        if !is_ident(rp.name.get_ref()) {
            ctx.invalid(
                "point name must be an identifier",
                &rp.name.span(),
                "point name",
            );
        }
        points.push(Point {
            name: rp.name.get_ref().clone(),
            body: body.unwrap_or(0),
            at,
            doc: rp.doc.clone(),
            span: p.span(),
        });
    }
    points
}

/// The tyres (after the joints: a tyre's wheel must spin on a revolute joint).
pub(super) fn tyres(
    ctx: &mut Ctx,
    raw: &RawSpec,
    body_ix: &HashMap<&str, usize>,
    joints: &[Joint],
) -> Vec<Tyre> {
    // Tyres.
    let mut tyres = Vec::new();
    for t in &raw.tyres {
        let rt = t.get_ref();
        let wheel = lookup_body(ctx, &body_ix, &rt.wheel, false);
        if let Some(w) = wheel
            && let Some(jt) = joints.iter().find(|j| j.child == w)
            && !matches!(jt.kind, JointKind::Revolute { .. })
        {
            ctx.invalid(
                "a tyre's wheel must be attached by a revolute joint (its spin axis)",
                &rt.wheel.span(),
                "not a revolute wheel",
            );
        }
        let crown_circle_radius = ctx.scalar(&rt.crown_circle_radius, Dim::LENGTH, "a tyre radius");
        let crown_radius = ctx.scalar(&rt.crown_radius, Dim::LENGTH, "a tyre radius");
        tyres.push(Tyre {
            name: rt.name.get_ref().clone(),
            wheel: wheel.unwrap_or(0),
            crown_circle_radius,
            crown_radius,
            doc: rt.doc.clone(),
            span: t.span(),
        });
    }
    tyres
}
