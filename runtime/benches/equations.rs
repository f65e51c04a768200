//! Criterion benchmarks of the generated racebike equations against the plain
//! numeric nalgebra route (the test-only `reference` crate) on the same
//! seeded states; the generated functions also on their baseline (non-AVX)
//! build (`racebike::isa::force_baseline`).
//!
//! Run: `cargo bench -p runtime --bench equations`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use generated::racebike::{self, Model};

fn bench_equations(c: &mut Criterion) {
    let m = Model::default();
    let spec = model_spec::parse(generated::RACEBIKE_SPEC, "model-spec/racebike.toml").unwrap();
    let xs = reference::testing::seeded_states(64);
    let mut g = c.benchmark_group("mass_matrix");
    for (name, baseline) in [("generated", false), ("generated_baseline_isa", true)] {
        racebike::isa::force_baseline(baseline);
        g.bench_function(name, |b| {
            let mut i = 0;
            let mut out = [[0.0; 11]; 11];
            b.iter(|| {
                i = (i + 1) & 63;
                racebike::mass_matrix(&m, black_box(&xs[i].0), &mut out);
                black_box(&out);
            })
        });
    }
    racebike::isa::force_baseline(false);
    g.bench_function("nalgebra_reference", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            let jz = reference::jacobians_z(&spec, black_box(&xs[i].0));
            let mut mm = nalgebra::DMatrix::<f64>::zeros(11, 11);
            for (k, (jv, jw)) in jz.iter().enumerate() {
                let t =
                    nalgebra::DMatrix::from_fn(3, 3, |r, c| reference::inertia(&spec, k)[(r, c)]);
                mm += jv.transpose() * jv * spec.value(spec.bodies[k].mass)
                    + jw.transpose() * &t * jw;
            }
            black_box(mm)
        })
    });
    g.finish();
    let mut g = c.benchmark_group("dynamics");
    type Out = ([[f64; 11]; 11], [f64; 11], [f64; 11], [f64; 11]);
    let fused: fn(&Model, &[f64; 12], &[f64; 11], &mut Out) =
        |m, y, z, o| racebike::dynamics(m, y, z, &mut o.0, &mut o.1, &mut o.2, &mut o.3);
    let variants: [(&str, fn(&Model, &[f64; 12], &[f64; 11], &mut Out)); 3] = [
        ("generated", fused),
        ("generated_baseline_isa", fused),
        ("generated_separate_calls", |m, y, z, o| {
            racebike::mass_matrix(m, y, &mut o.0);
            racebike::q_app(m, y, z, &mut o.1);
            racebike::q_gyro(m, y, z, &mut o.2);
            racebike::q_grav(m, y, &mut o.3);
        }),
    ];
    for (name, f) in variants {
        racebike::isa::force_baseline(name.ends_with("_baseline_isa"));
        g.bench_function(name, |b| {
            let mut i = 0;
            let mut out: Out = ([[0.0; 11]; 11], [0.0; 11], [0.0; 11], [0.0; 11]);
            b.iter(|| {
                i = (i + 1) & 63;
                let (y, z) = &xs[i];
                f(&m, black_box(y), black_box(z), &mut out);
                black_box(&out);
            })
        });
    }
    g.bench_function("nalgebra_reference", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            let (y, z) = &xs[i];
            black_box(reference::dynamics(&spec, black_box(y), black_box(z)))
        })
    });
    g.finish();
}

criterion_group!(benches, bench_equations);
criterion_main!(benches);
