//! Turns a [`RawSpec`] into a [`Spec`], collecting every problem instead of
//! stopping at the first: names resolve, units agree, masses and inertia
//! tensors are physical, the joints form a tree.
//!
//! One module per section of the spec: [`params`], [`bodies`], [`points`]
//! (named points and tyres), [`joints`] and the [`tree`] they form; [`ctx`]
//! holds what they share.

mod bodies;
mod constraints;
mod ctx;
pub use ctx::closest;
mod joints;
mod params;
mod points;
mod tree;

use crate::error::Problem;
use crate::raw::RawSpec;
use crate::spec::{Spec, Warning};
use crate::units::Dim;

use ctx::{Ctx, is_ident};

/// Validates a parsed spec. Returns the typed model or every problem found.
pub fn validate(raw: &RawSpec) -> Result<Spec, Vec<Problem>> {
    let mut ctx = Ctx::new();
    params::read(&mut ctx, raw);
    let gravity = ctx.scalar(&raw.model.gravity, Dim::ACCELERATION, "gravity");
    let model_name = raw.model.name.get_ref().clone();
    if !is_ident(&model_name) {
        ctx.invalid(
            "model name must be an identifier",
            &raw.model.name.span(),
            "used as a module name",
        );
    }
    let (bodies, body_ix) = bodies::read(&mut ctx, raw);
    let points = points::read(&mut ctx, raw, &body_ix);
    let (joints, unresolved) = joints::read(&mut ctx, raw, &body_ix, &points);
    let tree_order = tree::check(&mut ctx, raw, &bodies, &joints, &unresolved);
    let tyres = points::tyres(&mut ctx, raw, &body_ix, &joints);
    let constraints = constraints::read(&mut ctx, raw, &points, &tyres);
    let independent_speeds = constraints::independent_speeds(&mut ctx, raw, &joints, &constraints);

    let warnings = unused_params(&ctx);
    if !ctx.problems.is_empty() {
        let mut p = ctx.problems;
        p.sort_by_key(|x| x.offset());
        p.dedup();
        return Err(p);
    }
    Ok(Spec {
        name: model_name,
        description: raw.model.description.clone(),
        gravity,
        params: ctx.params,
        bodies,
        joints,
        points,
        tyres,
        constraints,
        independent_speeds,
        tree_order,
        warnings,
    })
}

/// A warning for each base parameter that nothing uses: no body, point,
/// joint, tyre or gravity refers to it, directly or through a derived
/// parameter, so editing it changes nothing. Derived parameters nothing
/// uses are not warned about: they are results the spec reports (a trail,
/// a tyre radius the force elements read through the generated `Params`).
fn unused_params(ctx: &Ctx) -> Vec<Warning> {
    let mut used = vec![false; ctx.params.len()];
    let mut stack: Vec<usize> = ctx.used.iter().copied().collect();
    stack.extend((0..ctx.params.len()).filter(|&i| ctx.params[i].expr.is_some()));
    while let Some(i) = stack.pop() {
        if std::mem::replace(&mut used[i], true) {
            continue;
        }
        if let Some(e) = &ctx.params[i].expr {
            let mut deps = Vec::new();
            e.params(&mut deps);
            stack.extend(deps);
        }
    }
    ctx.params
        .iter()
        .zip(used)
        .filter(|(_, u)| !u)
        .map(|(p, _)| Warning {
            message: format!("parameter `{}` is not used by the model", p.name),
            help: "no body, point, joint, tyre, gravity or derived parameter refers to it, so editing it changes nothing; remove it or use it".to_string(),
            span: p.span.clone(),
        })
        .collect()
}
