//! Criterion benchmarks of the generator on the racebike spec: derive and
//! lower, and the same plus Rust emission and formatting; and the Whipple
//! benchmark bicycle's spec (expressions, constraints) to its Rust file
//! (issue 14's target: under 10 ms). Prints the operation counts of the
//! dynamics functions first.
//!
//! Run: `cargo bench -p codegen --bench generate`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};

const RACEBIKE_SPEC: &str = include_str!("../../model-spec/racebike.toml");
const WHIPPLE_SPEC: &str = include_str!("../../tests/models/whipple.toml");

fn report_counts() {
    let spec = model_spec::parse(RACEBIKE_SPEC, "model-spec/racebike.toml").unwrap();
    let g = codegen::generate(&spec, "model-spec/racebike.toml");
    for name in ["mass_matrix", "q_app", "q_gyro", "q_grav", "dynamics"] {
        eprintln!("ops  {name:<12} {}", g.program(name).unwrap().counts);
    }
}

fn bench_codegen(c: &mut Criterion) {
    report_counts();
    let mut g = c.benchmark_group("codegen");
    g.sample_size(20);
    g.bench_function("derive_and_lower_racebike", |b| {
        b.iter(|| {
            let spec = model_spec::parse(black_box(RACEBIKE_SPEC), "racebike.toml").unwrap();
            black_box(codegen::generate(&spec, "racebike.toml"))
        })
    });
    g.bench_function("derive_lower_and_emit_rust", |b| {
        b.iter(|| {
            let spec = model_spec::parse(black_box(RACEBIKE_SPEC), "racebike.toml").unwrap();
            black_box(codegen::generate(&spec, "racebike.toml").rust())
        })
    });
    g.bench_function("whipple_spec_to_rust", |b| {
        b.iter(|| {
            let spec = model_spec::parse(black_box(WHIPPLE_SPEC), "whipple.toml").unwrap();
            black_box(codegen::generate(&spec, "whipple.toml").rust())
        })
    });
    g.bench_function("whipple_spec_to_programs", |b| {
        b.iter(|| {
            let spec = model_spec::parse(black_box(WHIPPLE_SPEC), "whipple.toml").unwrap();
            black_box(codegen::generate(&spec, "whipple.toml"))
        })
    });
    g.finish();
}

criterion_group!(benches, bench_codegen);
criterion_main!(benches);
