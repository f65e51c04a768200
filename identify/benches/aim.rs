//! Criterion benchmark of the identification's per-sample AIM core on the
//! simulator's true states along a Sepang lap (the simulator is a
//! dev-dependency: the identification itself never sees it).
//!
//! Run: `cargo bench -p identify --bench aim`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};

/// The per-sample AIM core of the identification (tyre-load solve, q_aim,
/// extraction in patch axes, Eq. 4.50 coefficients); the target is
/// one million samples per second. Cold: 1,000 states 0.1 s apart along a
/// race lap, each solved from scratch. Lap at 100 Hz: every state of the
/// lap in order, each sample's iterations started where the previous
/// sample's ended, as `identify` runs them.
fn bench_aim(c: &mut Criterion) {
    use identify::pipeline::{
        WarmStart, per_sample, per_sample_at, per_sample_at_from, per_sample_from,
    };
    use identify::prep::Prepared;
    use sim::race::Settings;
    use sim::race::setup::Race;
    let mut race = Race::new("Sepang", 1).expect("race setup");
    let mut lap = Vec::new();
    race.run(
        1,
        &Settings::default(),
        &mut |s| {
            lap.push(Prepared::exact(
                s.time,
                s.lap,
                s.lap_time,
                *s.state,
                s.zdot,
                s.command.inputs,
            ));
        },
        &mut |_| {},
    )
    .expect("the lap completes");
    let cold: Vec<Prepared> = lap.iter().step_by(10).take(1000).cloned().collect();
    let bike = race.bike.clone();
    let mut g = c.benchmark_group("aim");
    g.throughput(criterion::Throughput::Elements(cold.len() as u64));
    type PerSample = fn(&runtime::bike::Bike, &Prepared) -> Option<identify::pipeline::SampleLoad>;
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

criterion_group!(benches, bench_aim);
criterion_main!(benches);
