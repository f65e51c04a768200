//! Shared helpers of the workspace's tests: the racebike spec, paths from
//! the workspace root, random racebike states (proptest) and elementwise
//! comparison. Test-only, like the rest of this crate.

use proptest::prelude::*;

/// The shipped racebike spec, parsed.
pub fn spec() -> model_spec::Spec {
    model_spec::parse(RACEBIKE_SPEC, "model-spec/racebike.toml").expect("racebike spec is valid")
}

/// Path of a file relative to the workspace root.
pub fn root(p: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(p)
}

/// The racebike spec as shipped (the text `generated` compiles in).
pub const RACEBIKE_SPEC: &str = include_str!("../../model-spec/racebike.toml");

/// Random racebike states: any position and orientation (unit quaternion),
/// joint coordinates over and beyond their riding ranges, large rates.
pub fn state() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (
        prop::array::uniform3(-50.0..50.0f64),
        prop::array::uniform4(-1.0..1.0f64),
        prop::array::uniform5(-1.5..1.5f64),
        prop::array::uniform3(-40.0..40.0f64),
        prop::array::uniform3(-3.0..3.0f64),
        prop::array::uniform5(-200.0..200.0f64),
    )
        .prop_filter("quaternion away from zero", |(_, q, ..)| {
            q.iter().map(|e| e * e).sum::<f64>() > 0.05
        })
        .prop_map(|(r, q, j, v, w, jr)| {
            let n = q.iter().map(|e| e * e).sum::<f64>().sqrt();
            let mut y = r.to_vec();
            y.extend(q.iter().map(|e| e / n));
            // s_G is a length: keep it within a fork's travel scale.
            let mut j = j.to_vec();
            j[2] *= 0.1;
            y.extend(j);
            let mut z = v.to_vec();
            z.extend(w);
            z.extend(jr.iter().enumerate().map(|(i, x)| {
                if i == 2 {
                    x * 0.01
                } else if i < 2 {
                    x * 0.05
                } else {
                    *x
                }
            }));
            (y, z)
        })
}

/// |a - b| <= tol * max(1, |b|), elementwise, with a message naming `what`.
pub fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * y.abs().max(1.0),
            "{what}[{i}]: {x} vs {y} (diff {:e})",
            x - y
        );
    }
}

/// Seeded pseudo-random racebike states (an LCG: same states every run, in
/// every benchmark that compares against them): coordinates and rates in
/// [-1, 1], a unit quaternion, wheel spins in [-100, 100] rad/s.
pub fn seeded_states(n: usize) -> Vec<([f64; 12], [f64; 11])> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    (0..n)
        .map(|_| {
            let mut y = [0.0; 12];
            let mut z = [0.0; 11];
            for v in y.iter_mut().chain(z.iter_mut()) {
                *v = next();
            }
            let q = (y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6]).sqrt();
            for e in &mut y[3..7] {
                *e /= q;
            }
            z[9] *= 100.0;
            z[10] *= 100.0;
            (y, z)
        })
        .collect()
}
