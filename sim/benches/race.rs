//! Criterion benchmarks of the forward simulation: all force elements, one
//! RK4 step with them, and a whole flying lap of Sepang with the racing
//! rider at the default step against the 1 ms accuracy reference, and the
//! same lap with the generated functions on their baseline (non-AVX) build.
//!
//! Run: `cargo bench -p sim --bench race`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};

fn bench_simulation(c: &mut Criterion) {
    use runtime::bike::{Bike, FlatRoad};
    use runtime::forces::internal::Inputs;
    use runtime::integrate::rk4_step_with;
    let bike = Bike::default_racebike();
    let s0 = sim::stability::straight_running(&bike, &FlatRoad, 50.0).expect("the bike settles");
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

/// A whole flying lap of Sepang with the racing rider at the race's
/// default step (10 ms, the wheel spins exponential where they ask, rider
/// at 100 Hz; the 1,500x-real-time target: a 147 s lap in 98 ms),
/// against the same step split into classical substeps instead (the
/// integrator before the exponential one), the 5 ms step with the rider at
/// 200 Hz, and the same lap at the 1 ms of the accuracy reference.
fn bench_race(c: &mut Criterion) {
    use sim::race::Settings;
    use sim::race::setup::Race;
    let race = Race::new("Sepang", 1).expect("race setup");
    let mut fast_rider = race.clone();
    let five = fast_rider
        .settings_for_step(5e-3)
        .expect("the schedule at 5 ms");
    let mut g = c.benchmark_group("race");
    g.sample_size(10);
    for (name, race, settings) in [
        ("sepang_lap_default", &race, Settings::default()),
        (
            "sepang_lap_split_substeps",
            &race,
            Settings {
                spin_exponential_limit: None,
                ..Settings::default()
            },
        ),
        ("sepang_lap_h5ms_rider_200hz", &fast_rider, five),
        (
            "sepang_lap_h1ms",
            &race,
            Settings {
                step: 1e-3,
                control_every: 10,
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
    // The default lap with the generated functions held to their baseline
    // build (no AVX): what the instruction-set dispatch is worth, in the
    // same run.
    generated::racebike::isa::force_baseline(true);
    g.bench_function("sepang_lap_default_baseline_isa", |b| {
        b.iter(|| {
            let mut r = race.clone();
            r.run(1, &Settings::default(), &mut |_| {}, &mut |_| {})
                .expect("the lap completes")
        })
    });
    generated::racebike::isa::force_baseline(false);
    g.finish();
}

criterion_group!(benches, bench_simulation, bench_race);
criterion_main!(benches);
