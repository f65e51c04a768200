//! Criterion benchmarks of the generated racebike equations against the plain
//! numeric nalgebra route (`runtime::reference`) on the same seeded states,
//! and of the generator itself. Prints the operation counts first.
//!
//! Run: `cargo bench -p runtime --bench equations`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use generated::racebike::{self, Model};
use runtime::reference;

/// Seeded pseudo-random states (an LCG: no dependency, same states every run).
fn states(n: usize) -> Vec<([f64; 12], [f64; 11])> {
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

fn report_counts() {
    let spec = model_spec::parse(generated::RACEBIKE_SPEC, "model-spec/racebike.toml").unwrap();
    let g = codegen::generate(&spec, "model-spec/racebike.toml");
    for name in ["mass_matrix", "q_app", "q_gyro", "q_grav", "dynamics"] {
        eprintln!("ops  {name:<12} {}", g.program(name).unwrap().counts);
    }
}

fn bench_equations(c: &mut Criterion) {
    report_counts();
    let m = Model::default();
    let spec = model_spec::parse(generated::RACEBIKE_SPEC, "model-spec/racebike.toml").unwrap();
    let xs = states(64);
    let mut g = c.benchmark_group("mass_matrix");
    g.bench_function("generated", |b| {
        let mut i = 0;
        let mut out = [[0.0; 11]; 11];
        b.iter(|| {
            i = (i + 1) & 63;
            racebike::mass_matrix(&m, black_box(&xs[i].0), &mut out);
            black_box(&out);
        })
    });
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
    let variants: [(&str, fn(&Model, &[f64; 12], &[f64; 11], &mut Out)); 2] = [
        ("generated", |m, y, z, o| {
            racebike::dynamics(m, y, z, &mut o.0, &mut o.1, &mut o.2, &mut o.3)
        }),
        ("generated_separate_calls", |m, y, z, o| {
            racebike::mass_matrix(m, y, &mut o.0);
            racebike::q_app(m, y, z, &mut o.1);
            racebike::q_gyro(m, y, z, &mut o.2);
            racebike::q_grav(m, y, &mut o.3);
        }),
    ];
    for (name, f) in variants {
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

fn bench_codegen(c: &mut Criterion) {
    let mut g = c.benchmark_group("codegen");
    g.sample_size(20);
    g.bench_function("derive_and_lower_racebike", |b| {
        b.iter(|| {
            let spec =
                model_spec::parse(black_box(generated::RACEBIKE_SPEC), "racebike.toml").unwrap();
            black_box(codegen::generate(&spec, "racebike.toml"))
        })
    });
    g.bench_function("derive_lower_and_emit_rust", |b| {
        b.iter(|| {
            let spec =
                model_spec::parse(black_box(generated::RACEBIKE_SPEC), "racebike.toml").unwrap();
            black_box(codegen::generate(&spec, "racebike.toml").rust())
        })
    });
    g.finish();
}

fn bench_simulation(c: &mut Criterion) {
    use runtime::bike::{Bike, FlatRoad};
    use runtime::forces::internal::Inputs;
    use runtime::integrate::rk4_step_with;
    let bike = Bike::default_racebike();
    let s0 =
        runtime::stability::straight_running(&bike, &FlatRoad, 50.0).expect("the bike settles");
    let u = Inputs::default();
    let mut g = c.benchmark_group("simulation");
    g.bench_function("loads_all_force_elements", |b| {
        b.iter(|| black_box(bike.loads(black_box(&s0), &u, &FlatRoad)))
    });
    g.bench_function("rk4_step_all_force_elements", |b| {
        b.iter(|| {
            rk4_step_with(&bike.model, black_box(&s0), 5e-4, 0.0, &mut |_, st| {
                bike.loads(st, &u, &FlatRoad).q
            })
            .unwrap()
        })
    });
    g.finish();
}

/// A whole flying lap of Sepang with the racing rider (the issue's
/// 1,000x-real-time target: a 160 s lap in 0.16 s), against the same lap
/// at the 1 ms step of the accuracy reference in the same run.
fn bench_race(c: &mut Criterion) {
    use runtime::race::Settings;
    use runtime::race::setup::Race;
    let race = Race::new("Sepang", 1).expect("race setup");
    let mut g = c.benchmark_group("race");
    g.sample_size(10);
    for (name, settings) in [
        ("sepang_lap_h5ms", Settings::default()),
        (
            "sepang_lap_h1ms",
            Settings {
                step: 1e-3,
                control_every: 5,
                ..Settings::default()
            },
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut r = race.clone();
                r.run(1, &settings, &mut |_| {}, &mut |_| {})
                    .expect("the lap completes")
            })
        });
    }
    g.finish();
}

/// The per-sample AIM core of the identification (tyre-load solve, q_aim,
/// extraction in patch axes, Eq. 4.50 coefficients); the target is
/// one million samples per second. Cold: 1,000 states 0.1 s apart along a
/// race lap, each solved from scratch. Lap at 100 Hz: every state of the
/// lap in order, each sample's iterations started where the previous
/// sample's ended, as `identify` runs them.
fn bench_aim(c: &mut Criterion) {
    use runtime::identify::{
        WarmStart, per_sample, per_sample_at, per_sample_at_from, per_sample_from,
    };
    use runtime::prep::Prepared;
    use runtime::race::Settings;
    use runtime::race::setup::Race;
    let mut race = Race::new("Sepang", 1).expect("race setup");
    let mut lap = Vec::new();
    race.run(
        1,
        &Settings::default(),
        &mut |s| {
            lap.push(Prepared::from_truth(s));
        },
        &mut |_| {},
    )
    .expect("the lap completes");
    let cold: Vec<Prepared> = lap.iter().step_by(10).take(1000).cloned().collect();
    let bike = race.bike.clone();
    let mut g = c.benchmark_group("aim");
    g.throughput(criterion::Throughput::Elements(cold.len() as u64));
    type PerSample = fn(&runtime::bike::Bike, &Prepared) -> Option<runtime::identify::SampleLoad>;
    let cases: [(&str, PerSample); 2] = [
        ("per_sample_core_1000", per_sample_at),
        ("per_sample_with_sideslip_solve_1000", per_sample),
    ];
    for (name, f) in cases {
        g.bench_function(name, |b| {
            b.iter(|| {
                cold.iter()
                    .filter_map(|p| f(&bike, black_box(p)))
                    .map(|l| l.coefficients().0[0])
                    .sum::<f64>()
            })
        });
    }
    g.throughput(criterion::Throughput::Elements(lap.len() as u64));
    g.bench_function("per_sample_core_lap_100hz", |b| {
        b.iter(|| {
            let mut ellipse = None;
            lap.iter()
                .filter_map(|p| {
                    let l = per_sample_at_from(&bike, black_box(p), ellipse)?;
                    ellipse = Some(l.loads.ellipse);
                    Some(l.coefficients().0[0])
                })
                .sum::<f64>()
        })
    });
    g.bench_function("per_sample_with_sideslip_solve_lap_100hz", |b| {
        b.iter(|| {
            let mut start = WarmStart::default();
            lap.iter()
                .filter_map(|p| {
                    let (l, next) = per_sample_from(&bike, black_box(p), start)?;
                    start = next;
                    Some(l.coefficients().0[0])
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    bench_equations,
    bench_codegen,
    bench_simulation,
    bench_race,
    bench_aim
);
criterion_main!(benches);
