//! Criterion benchmark of the constrained dynamics (issue 14's target: one
//! RK4 step of the Whipple bicycle under 1 us): the generated Whipple
//! functions, the Schur-complement solve of the constrained accelerations
//! four times, and the projection onto the constraints; against the same
//! step without the projection and one right-hand side alone; Kane's step
//! in minimal speeds, also with the generated functions on their baseline
//! (non-AVX) build.
//!
//! Run: `cargo bench -p runtime --bench constrained`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use generated::whipple::Model;
use runtime::constrained::{ConstrainedModel, State};
use runtime::kane::KaneModel;

fn bench_constrained(c: &mut Criterion) {
    let m = Model::default();
    // Rolling upright at 5 m/s with a roll push, projected onto the constraints.
    let mut y = [0.0; 10];
    y[2] = 0.3;
    y[3] = 1.0;
    let mut z = [0.0; 9];
    (z[0], z[3], z[6], z[8]) = (5.0, 0.5, 5.0 / 0.3, 5.0 / 0.35);
    let mut s0 = State { y, z };
    m.project(&mut s0).unwrap();
    let mut g = c.benchmark_group("whipple");
    g.bench_function("derivatives", |b| {
        b.iter(|| black_box(m.derivatives(black_box(&s0), &[0.0; 9]).unwrap()))
    });
    g.bench_function("project", |b| {
        b.iter(|| {
            let mut s = black_box(s0);
            m.project(&mut s).unwrap();
            black_box(s)
        })
    });
    g.bench_function("rk4_step_with_projection", |b| {
        b.iter(|| {
            let mut s = black_box(s0);
            black_box(m.step(&mut s, 1e-3, &[0.0; 9]).unwrap());
            black_box(s)
        })
    });
    let k0 = m.minimal(&s0);
    g.bench_function("kane_derivatives", |b| {
        b.iter(|| {
            let (mut yd, mut ud) = ([0.0; 10], [0.0; 3]);
            m.kane_dynamics(
                black_box(&k0.y),
                black_box(&k0.u),
                &[0.0; 9],
                &mut yd,
                &mut ud,
            );
            black_box((yd, ud))
        })
    });
    // The step also with the generated functions on their baseline build
    // (no AVX), in the same run.
    for (name, baseline) in [
        ("kane_rk4_step", false),
        ("kane_rk4_step_baseline_isa", true),
    ] {
        generated::whipple::isa::force_baseline(baseline);
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut s = black_box(k0);
                m.kane_step(&mut s, 1e-3, &[0.0; 9]).unwrap();
                black_box(s)
            })
        });
    }
    generated::whipple::isa::force_baseline(false);
    g.finish();
}

criterion_group!(benches, bench_constrained);
criterion_main!(benches);
