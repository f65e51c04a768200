//! The constraints: a tyre's contact with the ground (`contact`), its
//! rolling without slip (`rolling`), two points that coincide
//! (`coincident`, a loop closure). Names are unique; what they name exists.

use crate::error::Problem;
use crate::raw::RawSpec;
use crate::spec::{Constraint, ConstraintKind, Joint, JointKind, Point, Tyre};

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

/// `[model] independent_speeds`: names of rates, each once, as many as the
/// speeds the constraints leave free (rates minus constraint rows);
/// ascending indices into z, empty when absent.
pub(super) fn independent_speeds(
    ctx: &mut Ctx,
    raw: &RawSpec,
    joints: &[Joint],
    constraints: &[Constraint],
) -> Vec<usize> {
    let Some(list) = &raw.model.independent_speeds else {
        return vec![];
    };
    let rates: Vec<&str> = joints
        .iter()
        .flat_map(|j| match &j.kind {
            JointKind::Floating { rates, .. } => rates.iter().map(|r| r.as_str()).collect(),
            JointKind::Fixed => vec![],
            _ => vec![j.rate.as_str()],
        })
        .collect();
    let rows: usize = constraints
        .iter()
        .map(|c| match &c.kind {
            ConstraintKind::Contact { .. } => 1,
            ConstraintKind::Rolling { .. } => 3,
            ConstraintKind::Coincident { axes, .. } => axes.len(),
        })
        .sum();
    let span = list.span();
    if constraints.is_empty() {
        ctx.invalid(
            "`independent_speeds` without constraints: every speed is independent",
            &span,
            "remove it, or declare [[constraint]]s",
        );
        return vec![];
    }
    let mut out = Vec::new();
    for entry in list.get_ref() {
        let name = entry.get_ref();
        match rates.iter().position(|r| r == name) {
            Some(i) if out.contains(&i) => {
                ctx.invalid(
                    format!("independent speed `{name}` named twice"),
                    &entry.span(),
                    "each rate once",
                );
            }
            Some(i) => out.push(i),
            None => ctx.problems.push(Problem::Unknown {
                kind: "rate",
                name: name.clone(),
                at: sp(&entry.span()),
                help: closest(name, rates.iter().copied(), "rate"),
            }),
        }
    }
    let free = rates.len().saturating_sub(rows);
    if list.get_ref().len() != free {
        ctx.invalid(
            format!(
                "{} independent speeds named, but the {} rates less the constraints' {} rows leave {free}",
                list.get_ref().len(),
                rates.len(),
                rows
            ),
            &span,
            format!("name {free}"),
        );
    }
    out.sort_unstable();
    out
}
