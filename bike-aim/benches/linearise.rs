//! Criterion benchmark of `bike-aim linearise` on the Whipple benchmark
//! bicycle (issue 14's target: 100 speeds under 10 ms): the benchmark
//! matrices from the generated programs in dual numbers, the eigenvalues at
//! 100 speeds from them, and both together with the spec's parsing and
//! generation, as the command runs them.
//!
//! Run: `cargo bench -p bike-aim --bench linearise`.

use std::hint::black_box;

use bike_aim::interpreted::Interpreted;
use bike_aim::linearise::{Layout, benchmark};
use criterion::{Criterion, criterion_group, criterion_main};

const WHIPPLE_SPEC: &str = include_str!("../../tests/models/whipple.toml");

fn bench_linearise(c: &mut Criterion) {
    let spec = model_spec::parse(WHIPPLE_SPEC, "whipple.toml").unwrap();
    let ev = Interpreted::new(&spec);
    let layout = Layout::of(&spec, None).unwrap();
    let b = benchmark(&ev, &layout).unwrap();
    let speeds: Vec<f64> = (0..100).map(|k| k as f64 * 0.1).collect();
    let mut g = c.benchmark_group("linearise");
    g.bench_function("benchmark_matrices", |bn| {
        bn.iter(|| black_box(benchmark(black_box(&ev), &layout).unwrap()))
    });
    g.bench_function("eigenvalues_100_speeds", |bn| {
        bn.iter(|| {
            for &v in &speeds {
                black_box(b.eigenvalues(black_box(v)));
            }
        })
    });
    g.bench_function("spec_to_eigenvalues_100_speeds", |bn| {
        bn.iter(|| {
            let spec = model_spec::parse(black_box(WHIPPLE_SPEC), "whipple.toml").unwrap();
            let ev = Interpreted::new(&spec);
            let layout = Layout::of(&spec, None).unwrap();
            let b = benchmark(&ev, &layout).unwrap();
            for &v in &speeds {
                black_box(b.eigenvalues(v));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench_linearise);
criterion_main!(benches);
