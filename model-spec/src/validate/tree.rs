//! The joint tree: one root at the world, no loops, every body attached;
//! the parents-first order of the joints.

use crate::error::Problem;
use crate::raw::RawSpec;
use crate::spec::{Body, Joint, JointKind};

use super::ctx::{Ctx, sp};

/// Checks that the joints form a tree rooted at the world; returns the joint
/// indices parents-first. Joints marked `unresolved` (an unknown or
/// duplicated body, already reported) attach their child but are not
/// judged: a follow-on "two roots" or "loop" would not be true.
pub(super) fn check(
    ctx: &mut Ctx,
    raw: &RawSpec,
    bodies: &[Body],
    joints: &[Joint],
    unresolved: &[bool],
) -> Vec<usize> {
    let n = bodies.len();
    let mut parent_joint: Vec<Option<usize>> = vec![None; n];
    let mut root: Option<usize> = None;
    for (k, j) in joints.iter().enumerate() {
        if j.child == usize::MAX {
            continue;
        }
        if unresolved[k] {
            parent_joint[j.child].get_or_insert(k);
            continue;
        }
        if j.parent == Some(j.child) {
            ctx.problems.push(Problem::Loop {
                detail: format!(
                    "joint `{}` attaches body `{}` to itself",
                    j.name, bodies[j.child].id
                ),
                at: sp(&j.span),
            });
            continue;
        }
        if let Some(prev) = parent_joint[j.child] {
            ctx.problems.push(Problem::Loop {
                detail: format!(
                    "body `{}` is the child of both `{}` and `{}`",
                    bodies[j.child].id, joints[prev].name, j.name
                ),
                at: sp(&j.span),
            });
            continue;
        }
        parent_joint[j.child] = Some(k);
        if j.parent.is_none() {
            match root {
                Some(r) => ctx.problems.push(Problem::MultipleRoots {
                    first_body: bodies[joints[r].child].id.clone(),
                    body: bodies[j.child].id.clone(),
                    at: sp(&j.span),
                    first: sp(&joints[r].span),
                }),
                None => root = Some(k),
            }
        }
    }
    if root.is_none() && !joints.is_empty() && !unresolved.iter().any(|&u| u) {
        let start = raw.joints.first().map(|j| j.span().start).unwrap_or(0);
        let end = raw.joints.last().map(|j| j.span().end).unwrap_or(0);
        ctx.problems.push(Problem::NoRoot {
            at: sp(&(start..end)),
        });
    }
    for (b, pj) in parent_joint.iter().enumerate() {
        // A duplicate id is reported as such; its second body cannot be referenced.
        let duplicate = bodies[..b].iter().any(|o| o.id == bodies[b].id);
        if pj.is_none() && !duplicate {
            ctx.problems.push(Problem::Unattached {
                body: bodies[b].id.clone(),
                at: sp(&bodies[b].span),
            });
        }
    }
    // Walk up from every body; a walk that revisits a body without reaching
    // the world is a cycle.
    let mut reported = vec![false; n];
    for start in 0..n {
        let mut seen = vec![false; n];
        let mut b = start;
        while let Some(k) = parent_joint[b] {
            if unresolved[k] {
                break;
            }
            if seen[b] {
                if !reported[b] {
                    let mut cyc = Vec::new();
                    let mut c = b;
                    loop {
                        reported[c] = true;
                        cyc.push(bodies[c].id.clone());
                        c = joints[parent_joint[c].unwrap()].parent.unwrap();
                        if c == b {
                            break;
                        }
                    }
                    ctx.problems.push(Problem::Loop {
                        detail: format!(
                            "bodies {} form a cycle that never reaches `world`",
                            cyc.join(" -> ")
                        ),
                        at: sp(&joints[k].span),
                    });
                }
                break;
            }
            seen[b] = true;
            match joints[k].parent {
                Some(p) => b = p,
                None => break,
            }
        }
    }
    // Parents-first order (only meaningful when the tree is sound).
    let mut order = Vec::new();
    let mut placed = vec![false; n];
    for _ in 0..n {
        for (k, j) in joints.iter().enumerate() {
            if j.child == usize::MAX || placed[j.child] || parent_joint[j.child] != Some(k) {
                continue;
            }
            if j.parent.is_none_or(|p| placed[p]) {
                placed[j.child] = true;
                order.push(k);
            }
        }
    }
    let floating: Vec<_> = joints
        .iter()
        .enumerate()
        .filter(|(_, j)| matches!(j.kind, JointKind::Floating { .. }))
        .collect();
    if let Some((k, j)) = floating.first()
        && *k != 0
    {
        ctx.invalid(
            "the floating joint must be the first joint (its coordinates come first in y)",
            &j.span,
            "move this joint first",
        );
    }
    order
}
