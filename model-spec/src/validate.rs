//! Turns a [`RawSpec`] into a [`Spec`], collecting every problem instead of
//! stopping at the first: names resolve, units agree, masses and inertia
//! tensors are physical, the joints form a tree.

use std::collections::HashMap;

use toml::Spanned;

use crate::error::Problem;
use crate::raw::{RawScalar, RawSpec, RawVec};
use crate::spec::{Axis, Body, Joint, JointKind, Param, Point, Scalar, Span, Spec, Tyre};
use crate::units::{Dim, parse_quantity};

fn sp(s: &Span) -> miette::SourceSpan {
    (s.start, s.end.saturating_sub(s.start)).into()
}

struct Ctx {
    problems: Vec<Problem>,
    params: Vec<Param>,
    param_ix: HashMap<String, usize>,
    /// Parameters whose quantity could not be read: reported once, never again per use.
    unreadable: std::collections::HashSet<usize>,
    /// (parameter, role) pairs already reported as inconsistent.
    reported_units: std::collections::HashSet<(usize, String)>,
}

impl Ctx {
    fn invalid(&mut self, message: impl Into<String>, at: &Span, label: impl Into<String>) {
        self.problems.push(Problem::Invalid {
            message: message.into(),
            at: sp(at),
            label: label.into(),
        });
    }

    /// Resolves a scalar to a parameter of dimension `dim` (or a structural zero).
    fn scalar(&mut self, s: &Spanned<RawScalar>, dim: Dim, role: &str) -> Scalar {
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

    fn vec3(&mut self, v: &RawVec, dim: Dim, role: &str) -> [Scalar; 3] {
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

    fn value(&self, s: Scalar) -> f64 {
        match s {
            Scalar::Zero => 0.0,
            Scalar::Param(i) => self.params[i].value,
        }
    }
}

/// A help line naming the closest existing name, or listing what exists.
fn closest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>, kind: &str) -> String {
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

/// Eigenvalues of a symmetric 3x3 matrix (closed form, ascending).
fn sym_eigenvalues(a: [[f64; 3]; 3]) -> [f64; 3] {
    let p1 = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    if p1 == 0.0 {
        let mut e = [a[0][0], a[1][1], a[2][2]];
        e.sort_by(f64::total_cmp);
        return e;
    }
    let p2 = (a[0][0] - q).powi(2) + (a[1][1] - q).powi(2) + (a[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = |i: usize, j: usize| (a[i][j] - if i == j { q } else { 0.0 }) / p;
    let det_b = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1))
        - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
        + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
    let r = (det_b / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let e1 = q + 2.0 * p * phi.cos();
    let e3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    let e2 = 3.0 * q - e1 - e3;
    let mut e = [e1, e2, e3];
    e.sort_by(f64::total_cmp);
    e
}

fn check_names<'a>(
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

/// Validates a parsed spec. Returns the typed model or every problem found.
pub fn validate(raw: &RawSpec) -> Result<Spec, Vec<Problem>> {
    let mut ctx = Ctx {
        problems: Vec::new(),
        params: Vec::new(),
        param_ix: HashMap::new(),
        unreadable: Default::default(),
        reported_units: Default::default(),
    };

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

    let gravity = ctx.scalar(&raw.model.gravity, Dim::ACCELERATION, "gravity");
    let model_name = raw.model.name.get_ref().clone();
    if !is_ident(&model_name) {
        ctx.invalid(
            "model name must be an identifier",
            &raw.model.name.span(),
            "used as a module name",
        );
    }

    // Bodies.
    check_names(
        &mut ctx,
        "body",
        raw.bodies
            .iter()
            .map(|b| (b.get_ref().id.get_ref().as_str(), b.get_ref().id.span())),
    );
    let body_ix: HashMap<&str, usize> = raw
        .bodies
        .iter()
        .enumerate()
        .map(|(i, b)| (b.get_ref().id.get_ref().as_str(), i))
        .rev()
        .collect();
    let mut bodies = Vec::new();
    for b in &raw.bodies {
        let rb = b.get_ref();
        let id = rb.id.get_ref().clone();
        if !is_ident(&id) || id == "world" {
            ctx.invalid(
                format!("body id `{id}` must be an identifier other than `world`"),
                &rb.id.span(),
                "body id",
            );
        }
        let mass = ctx.scalar(&rb.mass, Dim::MASS, "a mass");
        if matches!(mass, Scalar::Zero) || ctx.value(mass) <= 0.0 {
            let value = ctx.value(mass);
            // An unknown or unreadable parameter is reported already.
            let unresolved =
                matches!(rb.mass.get_ref(), RawScalar::Name(n) if !ctx.param_ix.contains_key(n));
            if !unresolved {
                ctx.problems.push(Problem::NonPositiveMass {
                    body: id.clone(),
                    value,
                    at: sp(&rb.mass.span()),
                });
            }
        }
        let cog = ctx.vec3(&rb.cog, Dim::LENGTH, "a CoG position");
        let mut inertia = [[Scalar::Zero; 3]; 3];
        let rows = rb.inertia.get_ref();
        if rows.len() != 3 || rows.iter().any(|r| r.get_ref().len() != 3) {
            ctx.invalid(
                "inertia needs a 3x3 matrix [[xx, xy, xz], [yx, yy, yz], [zx, zy, zz]]",
                &rb.inertia.span(),
                "expected 3x3",
            );
        } else {
            for i in 0..3 {
                inertia[i] = ctx.vec3(&rows[i], Dim::INERTIA, "an inertia tensor");
            }
            let unresolved = rows.iter().flat_map(|r| r.get_ref().iter()).any(
                |e| matches!(e.get_ref(), RawScalar::Name(n) if !ctx.param_ix.contains_key(n)),
            );
            if !unresolved {
                check_inertia(
                    &mut ctx,
                    &id,
                    &inertia,
                    &rb.inertia.span(),
                    rb.waive_triangle_inequality.is_some(),
                );
            }
        }
        bodies.push(Body {
            id,
            name: rb.name.clone(),
            mass,
            cog,
            inertia,
            source: rb.source.clone(),
            span: b.span(),
        });
    }

    // Points (needed by joint origins); tyre contact points share their namespace.
    check_names(
        &mut ctx,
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
        let body = lookup_body(&mut ctx, &body_ix, &rp.body, false);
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

    // Joints.
    check_names(
        &mut ctx,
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
        .filter(|(i, b)| raw.bodies[..*i].iter().any(|o| o.get_ref().id == b.get_ref().id))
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
            lookup_body(&mut ctx, &body_ix, &rj.parent, true)
        };
        let child = lookup_body(&mut ctx, &body_ix, &rj.child, false).unwrap_or(usize::MAX);
        unresolved.push(
            (rj.parent.get_ref() != "world" && parent.is_none())
                || [rj.parent.get_ref(), rj.child.get_ref()]
                    .iter()
                    .any(|n| duplicated.contains(n.as_str())),
        );
        let axis = rj.axis.as_ref().map(|a| {
            let v = a.get_ref();
            if v.len() != 3 {
                ctx.invalid("axis needs 3 components", &a.span(), "expected [x, y, z]");
                return [0.0, 0.0, 1.0];
            }
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if !(n > 1e-12) {
                ctx.problems.push(Problem::ZeroAxis {
                    joint: rj.name.get_ref().clone(),
                    at: sp(&a.span()),
                });
                return [0.0, 0.0, 1.0];
            }
            [v[0] / n, v[1] / n, v[2] / n]
        });
        let kind_text = rj.kind.get_ref().as_str();
        let need = |ctx: &mut Ctx, what: &str| {
            ctx.invalid(
                format!("a {kind_text} joint needs `{what}`"),
                &j.span(),
                format!("`{what}` missing"),
            );
        };
        let (kind, coordinate, rate) = match kind_text {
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
                let c = names(&mut ctx, &rj.coordinates, 7, "coordinates");
                let r = names(&mut ctx, &rj.rates, 6, "rates");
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
                )
            }
            "revolute" | "prismatic" => {
                let axis = axis.unwrap_or_else(|| {
                    need(&mut ctx, "axis");
                    [0.0, 0.0, 1.0]
                });
                let c = rj
                    .coordinate
                    .as_ref()
                    .map(|c| c.get_ref().clone())
                    .unwrap_or_else(|| {
                        need(&mut ctx, "coordinate");
                        String::new()
                    });
                let r = rj
                    .rate
                    .as_ref()
                    .map(|c| c.get_ref().clone())
                    .unwrap_or_else(|| {
                        need(&mut ctx, "rate");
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
                (k, c, r)
            }
            other => {
                ctx.invalid(
                    format!("unknown joint type `{other}`"),
                    &rj.kind.span(),
                    "expected floating, revolute or prismatic",
                );
                (
                    JointKind::Revolute {
                        axis: [0.0, 0.0, 1.0],
                    },
                    String::new(),
                    String::new(),
                )
            }
        };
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
                    let help =
                        closest(o.get_ref(), points.iter().map(|p| p.name.as_str()), "point");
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
        let mut pre_rotation = Vec::new();
        for r in &rj.pre_rotation {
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
            coordinate,
            rate,
            static_value,
            doc: rj.doc.clone(),
            span: j.span(),
        });
    }
    check_names(
        &mut ctx,
        "coordinate",
        coord_names.iter().map(|(n, s)| (n.as_str(), s.clone())),
    );

    // Tree structure.
    let tree_order = check_tree(&mut ctx, raw, &bodies, &joints, &unresolved);

    // Tyres.
    let mut tyres = Vec::new();
    for t in &raw.tyres {
        let rt = t.get_ref();
        let wheel = lookup_body(&mut ctx, &body_ix, &rt.wheel, false);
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

/// Rust's strict and reserved keywords (2024 edition): a parameter becomes a
/// field of the generated `Params`, so none of these can name one.
const RUST_KEYWORDS: [&str; 52] = [
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum",
    "extern", "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod",
    "move", "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait",
    "true", "type", "unsafe", "use", "where", "while", "abstract", "become", "box", "do",
    "final", "macro", "override", "priv", "typeof", "unsized", "virtual", "yield", "try",
];

fn is_ident(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

fn lookup_body(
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

fn check_inertia(
    ctx: &mut Ctx,
    body: &str,
    t: &[[Scalar; 3]; 3],
    span: &Span,
    waive_triangle: bool,
) {
    let v = |s: Scalar| ctx.value(s);
    let m: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| v(t[i][j])));
    if m.iter().flatten().any(|x| !x.is_finite()) {
        return; // an unreadable parameter, reported where it is defined
    }
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        if t[i][j] != t[j][i] && m[i][j] != m[j][i] {
            ctx.problems.push(Problem::InertiaNotSymmetric {
                body: body.to_string(),
                i: i + 1,
                j: j + 1,
                at: sp(span),
            });
            return;
        }
    }
    let e = sym_eigenvalues(m);
    let moments = format!("{:.4}, {:.4}, {:.4} kg m^2", e[0], e[1], e[2]);
    if e[0] <= 0.0 {
        ctx.problems.push(Problem::InertiaNotPositiveDefinite {
            body: body.to_string(),
            moments,
            at: sp(span),
        });
    } else if !waive_triangle && e[0] + e[1] < e[2] * (1.0 - 1e-12) {
        ctx.problems.push(Problem::InertiaTriangle {
            body: body.to_string(),
            moments,
            at: sp(span),
        });
    }
}

/// Checks that the joints form a tree rooted at the world; returns the joint
/// indices parents-first. Joints marked `unresolved` (an unknown or
/// duplicated body, already reported) attach their child but are not
/// judged: a follow-on "two roots" or "loop" would not be true.
fn check_tree(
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_chassis_tensor() {
        let e = sym_eigenvalues([[11.0, 0.0, -4.0], [0.0, 22.0, 0.0], [-4.0, 0.0, 15.0]]);
        // Closed form of the xz block: 13 -+ sqrt(4 + 16).
        let d = 20f64.sqrt();
        assert!((e[0] - (13.0 - d)).abs() < 1e-12);
        assert!((e[1] - (13.0 + d)).abs() < 1e-12);
        assert!((e[2] - 22.0).abs() < 1e-12);
    }

    #[test]
    fn suggests_close_names() {
        assert_eq!(
            closest("m_c", ["m_C", "m_S"].into_iter(), "parameter"),
            "did you mean `m_C`?"
        );
    }
}
