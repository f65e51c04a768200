//! The bodies: ids, masses, CoGs and inertia tensors that are physical
//! (positive definite, and the triangle inequality unless waived).

use std::collections::HashMap;

use crate::error::Problem;
use crate::raw::{RawScalar, RawSpec};
use crate::spec::{Body, Scalar, Span};
use crate::units::Dim;

use super::ctx::{Ctx, check_names, is_ident, sp};

/// The bodies and the index of their ids (the first of a duplicated id).
pub(super) fn read<'a>(ctx: &mut Ctx, raw: &'a RawSpec) -> (Vec<Body>, HashMap<&'a str, usize>) {
    // Bodies.
    check_names(
        ctx,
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
                    ctx,
                    &id,
                    &inertia,
                    &rb.inertia.span(),
                    rb.waive_triangle_inequality.is_some(),
                );
            }
        }
        let inertia_frame = super::joints::rotations(ctx, &rb.inertia_frame);
        bodies.push(Body {
            id,
            name: rb.name.clone(),
            mass,
            cog,
            inertia,
            inertia_frame,
            source: rb.source.clone(),
            span: b.span(),
        });
    }
    (bodies, body_ix)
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
}
