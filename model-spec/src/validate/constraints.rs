//! The constraints: a tyre's contact with the ground (`contact`), its
//! rolling without slip (`rolling`), two points that coincide
//! (`coincident`, a loop closure). Names are unique; what they name exists.

use crate::error::Problem;
use crate::raw::RawSpec;
use crate::spec::{Constraint, ConstraintKind, Point, Tyre};

use super::ctx::{Ctx, check_names, closest, is_ident, sp};

/// Reads every constraint.
pub(super) fn read(
    ctx: &mut Ctx,
    raw: &RawSpec,
    points: &[Point],
    tyres: &[Tyre],
) -> Vec<Constraint> {
    check_names(
        ctx,
        "constraint",
        raw.constraints
            .iter()
            .map(|c| (c.get_ref().name.get_ref().as_str(), c.get_ref().name.span())),
    );
    let mut out = Vec::new();
    for c in &raw.constraints {
        let rc = c.get_ref();
        if !is_ident(rc.name.get_ref()) {
            ctx.invalid(
                "constraint name must be an identifier",
                &rc.name.span(),
                "constraint name",
            );
        }
        let tyre = |ctx: &mut Ctx| -> Option<usize> {
            let Some(t) = &rc.tyre else {
                ctx.invalid(
                    format!("a `{}` constraint needs `tyre`", rc.kind.get_ref()),
                    &c.span(),
                    "`tyre` missing",
                );
                return None;
            };
            let found = tyres.iter().position(|x| &x.name == t.get_ref());
            if found.is_none() {
                ctx.problems.push(Problem::Unknown {
                    kind: "tyre",
                    name: t.get_ref().clone(),
                    at: sp(&t.span()),
                    help: closest(t.get_ref(), tyres.iter().map(|x| x.name.as_str()), "tyre"),
                });
            }
            found
        };
        let kind = match rc.kind.get_ref().as_str() {
            "contact" => tyre(ctx).map(|tyre| ConstraintKind::Contact { tyre }),
            "rolling" => tyre(ctx).map(|tyre| ConstraintKind::Rolling { tyre }),
            "coincident" => coincident(ctx, rc, points, &c.span()),
            other => {
                ctx.invalid(
                    format!("unknown constraint type `{other}`"),
                    &rc.kind.span(),
                    "expected contact, rolling or coincident",
                );
                None
            }
        };
        if let Some(kind) = kind {
            out.push(Constraint {
                name: rc.name.get_ref().clone(),
                kind,
                doc: rc.doc.clone(),
                span: c.span(),
            });
        }
    }
    out
}

fn coincident(
    ctx: &mut Ctx,
    rc: &crate::raw::RawConstraint,
    points: &[Point],
    span: &crate::spec::Span,
) -> Option<ConstraintKind> {
    let Some(ps) = &rc.points else {
        ctx.invalid(
            "a `coincident` constraint needs `points = [\"P\", \"Q\"]`",
            span,
            "`points` missing",
        );
        return None;
    };
    let names = ps.get_ref();
    if names.len() != 2 || names[0] == names[1] {
        ctx.invalid(
            "a `coincident` constraint needs two different points",
            &ps.span(),
            "expected [\"P\", \"Q\"]",
        );
        return None;
    }
    let mut ix = [0; 2];
    for (k, n) in names.iter().enumerate() {
        match points.iter().position(|p| &p.name == n) {
            Some(i) => ix[k] = i,
            None => {
                ctx.problems.push(Problem::Unknown {
                    kind: "point",
                    name: n.clone(),
                    at: sp(&ps.span()),
                    help: closest(n, points.iter().map(|p| p.name.as_str()), "point"),
                });
                return None;
            }
        }
    }
    if points[ix[0]].body == points[ix[1]].body {
        ctx.invalid(
            "the two points of a `coincident` constraint are on the same body",
            &ps.span(),
            "always coincident or never",
        );
        return None;
    }
    let axes = match &rc.axes {
        None => vec![0, 1, 2],
        Some(list) => {
            let mut axes = Vec::new();
            for a in list.get_ref() {
                match a.as_str() {
                    "x" => axes.push(0),
                    "y" => axes.push(1),
                    "z" => axes.push(2),
                    _ => {
                        ctx.invalid(
                            format!("axis `{a}` of a coincident constraint: expected \"x\", \"y\" or \"z\""),
                            &list.span(),
                            "unknown axis",
                        );
                        return None;
                    }
                }
            }
            axes.sort_unstable();
            axes.dedup();
            if axes.len() != list.get_ref().len() || axes.is_empty() {
                ctx.invalid(
                    "the axes of a coincident constraint must be distinct, at least one",
                    &list.span(),
                    "repeated or empty",
                );
                return None;
            }
            axes
        }
    };
    Some(ConstraintKind::Coincident {
        a: ix[0],
        b: ix[1],
        axes,
    })
}
