//! The validation context: the problems found so far and the parameters,
//! with the lookups every section shares (scalars with units, 3-vectors,
//! names, bodies) and the "did you mean" help.

use std::collections::HashMap;

use toml::Spanned;

use crate::error::Problem;
use crate::raw::{RawScalar, RawVec};
use crate::spec::{Param, Scalar, Span};
use crate::units::Dim;

/// A miette span of a byte range.
pub(super) fn sp(s: &Span) -> miette::SourceSpan {
    (s.start, s.end.saturating_sub(s.start)).into()
}

pub(super) struct Ctx {
    pub(super) problems: Vec<Problem>,
    pub(super) params: Vec<Param>,
    pub(super) param_ix: HashMap<String, usize>,
    /// Parameters whose quantity could not be read: reported once, never again per use.
    pub(super) unreadable: std::collections::HashSet<usize>,
    /// (parameter, role) pairs already reported as inconsistent.
    pub(super) reported_units: std::collections::HashSet<(usize, String)>,
    /// Parameters a body, point, joint, tyre or the gravity refers to.
    pub(super) used: std::collections::HashSet<usize>,
}

impl Ctx {
    pub(super) fn new() -> Ctx {
        Ctx {
            problems: Vec::new(),
            params: Vec::new(),
            param_ix: HashMap::new(),
            unreadable: Default::default(),
            reported_units: Default::default(),
            used: Default::default(),
        }
    }

    pub(super) fn invalid(
        &mut self,
        message: impl Into<String>,
        at: &Span,
        label: impl Into<String>,
    ) {
        self.problems.push(Problem::Invalid {
            message: message.into(),
            at: sp(at),
            label: label.into(),
        });
    }

    /// Resolves a scalar to a parameter of dimension `dim` (or a structural zero).
    pub(super) fn scalar(&mut self, s: &Spanned<RawScalar>, dim: Dim, role: &str) -> Scalar {
        let span = s.span();
        match s.get_ref() {
            RawScalar::Number(v) if *v == 0.0 => Scalar::Zero,
            RawScalar::Number(v) => {
                self.invalid(
                    format!("bare number {v} for {role}: give it a name and a unit in [parameters] (only 0 may be written bare)"),
                    &span,
                    "number without a unit",
                );
                Scalar::Zero
            }
            RawScalar::Name(name) => match self.param_ix.get(name) {
                Some(&i) => {
                    self.used.insert(i);
                    let p = &self.params[i];
                    let fresh = !self.unreadable.contains(&i)
                        && self.reported_units.insert((i, role.to_string()));
                    if p.dim != dim && fresh {
                        self.problems.push(Problem::InconsistentUnit {
                            name: name.clone(),
                            found: p.dim.to_string(),
                            expected: dim.to_string(),
                            role: role.to_string(),
                            at: sp(&span),
                            def: sp(&p.span),
                        });
                    }
                    Scalar::Param(i)
                }
                None => {
                    let help = closest(
                        name,
                        self.params.iter().map(|p| p.name.as_str()),
                        "parameter",
                    );
                    self.problems.push(Problem::Unknown {
                        kind: "parameter",
                        name: name.clone(),
                        at: sp(&span),
                        help,
                    });
                    Scalar::Zero
                }
            },
        }
    }

    pub(super) fn vec3(&mut self, v: &RawVec, dim: Dim, role: &str) -> [Scalar; 3] {
        let items = v.get_ref();
        if items.len() != 3 {
            self.invalid(
                format!("{role} needs 3 entries [x, y, z], found {}", items.len()),
                &v.span(),
                "expected [x, y, z]",
            );
            return [Scalar::Zero; 3];
        }
        [
            self.scalar(&items[0], dim, role),
            self.scalar(&items[1], dim, role),
            self.scalar(&items[2], dim, role),
        ]
    }

    pub(super) fn value(&self, s: Scalar) -> f64 {
        match s {
            Scalar::Zero => 0.0,
            Scalar::Param(i) => self.params[i].value,
        }
    }
}

/// A help line naming the closest existing name, or listing what exists.
pub fn closest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>, kind: &str) -> String {
    let plural = if kind.ends_with('y') {
        format!("{}ies", &kind[..kind.len() - 1])
    } else {
        format!("{kind}s")
    };
    let all: Vec<&str> = candidates.collect();
    let best = all
        .iter()
        .map(|c| (edit_distance(name, c), *c))
        .min()
        .filter(|(d, _)| *d <= 2 + name.len() / 4);
    match best {
        Some((_, c)) => format!("did you mean `{c}`?"),
        None if all.is_empty() => format!("no {kind} is defined"),
        None => format!("defined {plural}: {}", all.join(", ")),
    }
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

pub(super) fn check_names<'a>(
    ctx: &mut Ctx,
    kind: &'static str,
    names: impl Iterator<Item = (&'a str, Span)>,
) {
    let mut seen: HashMap<&str, Span> = HashMap::new();
    for (n, s) in names {
        if let Some(first) = seen.get(n) {
            ctx.problems.push(Problem::Duplicate {
                kind,
                name: n.to_string(),
                at: sp(&s),
                first: sp(first),
            });
        } else {
            seen.insert(n, s);
        }
    }
}

/// Rust's strict and reserved keywords (2024 edition): a parameter becomes a
/// field of the generated `Params`, so none of these can name one.
pub(super) const RUST_KEYWORDS: [&str; 52] = [
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try",
];

/// C99's keywords that are not Rust's: a parameter is also a field of the
/// C export's `<model>_params` struct.
pub(super) const C_KEYWORDS: [&str; 23] = [
    "auto", "case", "char", "default", "double", "float", "goto", "inline", "int", "long",
    "register", "restrict", "short", "signed", "sizeof", "switch", "typedef", "union", "unsigned",
    "void", "volatile", "_Bool", "_Complex",
];

pub(super) fn is_ident(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

pub(super) fn lookup_body(
    ctx: &mut Ctx,
    ix: &HashMap<&str, usize>,
    name: &Spanned<String>,
    as_parent: bool,
) -> Option<usize> {
    match ix.get(name.get_ref().as_str()) {
        Some(&i) => Some(i),
        None => {
            let mut help = closest(name.get_ref(), ix.keys().copied(), "body");
            if as_parent {
                help.push_str(" (or `world`)");
            }
            ctx.problems.push(Problem::Unknown {
                kind: if as_parent { "parent body" } else { "body" },
                name: name.get_ref().clone(),
                at: sp(&name.span()),
                help,
            });
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_close_names() {
        assert_eq!(
            closest("m_c", ["m_C", "m_S"].into_iter(), "parameter"),
            "did you mean `m_C`?"
        );
    }
}
