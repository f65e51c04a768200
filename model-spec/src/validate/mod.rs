//! Turns a [`RawSpec`] into a [`Spec`], collecting every problem instead of
//! stopping at the first: names resolve, units agree, masses and inertia
//! tensors are physical, the joints form a tree.
//!
//! One module per section of the spec: [`params`], [`bodies`], [`points`]
//! (named points and tyres), [`joints`] and the [`tree`] they form; [`ctx`]
//! holds what they share.

mod bodies;
mod ctx;
pub(crate) use ctx::closest;
mod joints;
mod params;
mod points;
mod tree;

use crate::error::Problem;
use crate::raw::RawSpec;
use crate::spec::Spec;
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
        tree_order,
    })
}
