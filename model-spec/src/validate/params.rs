//! The `[parameters]` section: quantities with units, in file order, and
//! names that can be fields of the generated `Params`.

use crate::error::Problem;
use crate::raw::RawSpec;
use crate::spec::Param;
use crate::units::{Dim, parse_quantity};

use super::ctx::{Ctx, RUST_KEYWORDS, is_ident, sp};

/// Reads every parameter into `ctx`.
pub(super) fn read(ctx: &mut Ctx, raw: &RawSpec) {
    // Parameters, in file order.
    let mut entries: Vec<_> = raw.parameters.iter().collect();
    entries.sort_by_key(|(k, _)| k.span().start);
    for (k, v) in entries {
        let (value, dim) = match parse_quantity(v.get_ref()) {
            Ok(q) => (q.si, q.dim),
            Err(e) => {
                ctx.problems.push(Problem::BadQuantity {
                    text: v.get_ref().clone(),
                    reason: e.to_string(),
                    at: sp(&v.span()),
                });
                ctx.unreadable.insert(ctx.params.len());
                (f64::NAN, Dim::ONE)
            }
        };
        let name = k.get_ref().clone();
        if !is_ident(&name) {
            ctx.invalid(
                format!("parameter name `{name}` is not an identifier (letters, digits, _)"),
                &k.span(),
                "used as a field name in generated code",
            );
        } else if name == "_" || RUST_KEYWORDS.contains(&name.as_str()) {
            ctx.invalid(
                format!(
                    "parameter name `{name}` is reserved in Rust and cannot name a field of the generated `Params`"
                ),
                &k.span(),
                "reserved word",
            );
        }
        ctx.param_ix.insert(name.clone(), ctx.params.len());
        ctx.params.push(Param {
            name,
            value,
            written: v.get_ref().clone(),
            dim,
            span: k.span(),
        });
    }
}
