//! The `[parameters]` section: quantities with units and expressions of
//! other parameters, in file order, with names that can be fields of the
//! generated `Params`.
//!
//! A value is a quantity (`"0.102 m"`) or, when it does not start with a
//! number followed by a unit, an expression (`"w + c*cos(lambda)"`,
//! [`crate::expr`]). Expressions may use parameters defined anywhere in the
//! section; they are resolved in dependency order, cycles are rejected, and
//! each derived value is evaluated in SI.

use std::collections::HashMap;
use std::ops::Range;

use crate::error::Problem;
use crate::expr::{self, ExprError, Parsed};
use crate::raw::RawSpec;
use crate::spec::{Param, Span};
use crate::units::{Dim, UnitError, parse_quantity};

use super::ctx::{C_KEYWORDS, Ctx, RUST_KEYWORDS, closest, is_ident, sp};

const EXPRESSION_HELP: &str = "a value is a quantity (\"0.102 m\") or an expression of parameters: numbers without units, + - * / ^n, ( ), pi, sin cos tan asin acos atan atan2 sqrt";

/// An expression waiting for the names it uses to be known.
struct Pending {
    param: usize,
    parsed: Parsed,
    /// Byte offset of the expression text in the file, when it is exact.
    origin: Option<usize>,
    /// The whole value as written.
    value_span: Span,
}

/// Reads every parameter into `ctx`.
pub(super) fn read(ctx: &mut Ctx, raw: &RawSpec) {
    let mut entries: Vec<_> = raw.parameters.iter().collect();
    entries.sort_by_key(|(k, _)| k.span().start);
    let mut pending = Vec::new();
    for (k, v) in entries {
        let text = v.get_ref();
        let span = v.span();
        // The text starts one byte into the span, after the opening quote
        // (escapes would shift it; then the whole value is pointed at).
        let origin = (span.len() == text.len() + 2).then_some(span.start + 1);
        let index = ctx.params.len();
        let (value, dim) = match parse_quantity(text) {
            Ok(q) => (q.si, q.dim),
            Err(UnitError::NoNumber) if !text.trim().is_empty() => match expr::parse(text) {
                Ok(parsed) => {
                    pending.push(Pending {
                        param: index,
                        parsed,
                        origin,
                        value_span: span.clone(),
                    });
                    (f64::NAN, Dim::ONE)
                }
                Err(e) => {
                    // Neither a quantity nor an expression: say both.
                    ctx.problems.push(Problem::BadQuantity {
                        text: text.clone(),
                        reason: format!(
                            "{}; read as an expression of parameters: {} ({})",
                            UnitError::NoNumber,
                            e.message,
                            match text.get(e.at.clone()).filter(|t| !t.is_empty()) {
                                Some(t) => format!("at `{t}`"),
                                None => "at the end".to_string(),
                            }
                        ),
                        at: sp(&span),
                    });
                    ctx.unreadable.insert(index);
                    (f64::NAN, Dim::ONE)
                }
            },
            Err(e) => {
                ctx.problems.push(Problem::BadQuantity {
                    text: text.clone(),
                    reason: e.to_string(),
                    at: sp(&span),
                });
                ctx.unreadable.insert(index);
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
        } else if name == "_"
            || name == "pi"
            || RUST_KEYWORDS.contains(&name.as_str())
            || C_KEYWORDS.contains(&name.as_str())
        {
            ctx.invalid(
                format!(
                    "parameter name `{name}` is reserved (a Rust or C keyword, or `pi` of the expressions) and cannot name a field of the generated `Params`"
                ),
                &k.span(),
                "reserved word",
            );
        }
        ctx.param_ix.insert(name.clone(), index);
        ctx.params.push(Param {
            name,
            value,
            written: text.clone(),
            dim,
            span: k.span(),
            expr: None,
        });
    }
    resolve(ctx, pending);
}

/// The place in the file of a range within an expression.
fn place(origin: Option<usize>, at: &Range<usize>, whole: &Span) -> Span {
    match origin {
        Some(o) => o + at.start..o + at.end,
        None => whole.clone(),
    }
}

fn expression_problem(
    ctx: &mut Ctx,
    name: &str,
    e: &ExprError,
    origin: Option<usize>,
    whole: &Span,
) {
    let at = place(origin, &e.at, whole);
    ctx.problems.push(Problem::BadExpression {
        name: name.to_string(),
        message: e.message.clone(),
        at: sp(&at),
        help: EXPRESSION_HELP.to_string(),
    });
}

/// Resolves the expressions in dependency order (depth first), reporting
/// unknown names, unit errors and cycles, and evaluates each value.
fn resolve(ctx: &mut Ctx, pending: Vec<Pending>) {
    let by_param: HashMap<usize, usize> = pending
        .iter()
        .enumerate()
        .map(|(k, p)| (p.param, k))
        .collect();
    // 0: not visited, 1: on the stack, 2: done.
    let mut state = vec![0u8; pending.len()];
    for start in 0..pending.len() {
        let mut stack = Vec::new();
        visit(ctx, &pending, &by_param, &mut state, &mut stack, start);
    }
}

fn visit(
    ctx: &mut Ctx,
    pending: &[Pending],
    by_param: &HashMap<usize, usize>,
    state: &mut [u8],
    stack: &mut Vec<usize>,
    k: usize,
) {
    match state[k] {
        2 => return,
        1 => {
            // A cycle: report it once, at its first member on the stack.
            let from = stack.iter().position(|&s| s == k).unwrap_or(0);
            let members: Vec<usize> = stack[from..].to_vec();
            let names: Vec<&str> = members
                .iter()
                .chain(std::iter::once(&k))
                .map(|&m| ctx.params[pending[m].param].name.as_str())
                .collect();
            let first = &ctx.params[pending[k].param];
            ctx.problems.push(Problem::ParamCycle {
                name: first.name.clone(),
                cycle: names.join(" -> "),
                at: sp(&first.span),
            });
            for m in members {
                ctx.unreadable.insert(pending[m].param);
            }
            return;
        }
        _ => {}
    }
    state[k] = 1;
    stack.push(k);
    let p = &pending[k];
    let mut names = Vec::new();
    p.parsed.names(&mut names);
    for (n, _) in &names {
        if let Some(&i) = ctx.param_ix.get(n)
            && let Some(&dep) = by_param.get(&i)
        {
            visit(ctx, pending, by_param, state, stack, dep);
        }
    }
    stack.pop();
    state[k] = 2;
    let index = p.param;
    let name = ctx.params[index].name.clone();
    // A definition that uses an unreadable parameter is not reported again.
    let broken = names.iter().any(|(n, _)| {
        ctx.param_ix
            .get(n)
            .is_some_and(|i| ctx.unreadable.contains(i))
    });
    if broken || ctx.unreadable.contains(&index) {
        ctx.unreadable.insert(index);
        return;
    }
    let unknown: Vec<(String, Range<usize>)> = names
        .into_iter()
        .filter(|(n, _)| !ctx.param_ix.contains_key(n))
        .collect();
    if !unknown.is_empty() {
        for (n, at) in unknown {
            let help = closest(&n, ctx.params.iter().map(|p| p.name.as_str()), "parameter");
            ctx.problems.push(Problem::Unknown {
                kind: "parameter",
                name: n,
                at: sp(&place(p.origin, &at, &p.value_span)),
                help,
            });
        }
        ctx.unreadable.insert(index);
        return;
    }
    let lookup = |n: &str| ctx.param_ix.get(n).map(|&i| (i, ctx.params[i].dim));
    match p.parsed.resolve(&lookup) {
        Ok((e, dim)) => {
            let value = e.eval(&|i| ctx.params[i].value);
            if !value.is_finite() {
                let at = ctx.params[index].span.clone();
                ctx.invalid(
                    format!("parameter `{name}` evaluates to {value} at the spec's values"),
                    &at,
                    "not a finite number",
                );
                ctx.unreadable.insert(index);
            }
            let param = &mut ctx.params[index];
            param.value = value;
            param.dim = dim;
            param.expr = Some(e);
        }
        Err(e) => {
            expression_problem(ctx, &name, &e, p.origin, &p.value_span);
            ctx.unreadable.insert(index);
        }
    }
}
