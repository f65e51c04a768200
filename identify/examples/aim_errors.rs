//! Which step of the data preparation costs the identification its
//! accuracy: one lap of Sepang with exact sensors, the upright drag
//! coefficient of the AIM segment identified from (a) the true state,
//! acceleration and inputs, (b)-(d) with the prepared state, acceleration or
//! inputs substituted one at a time, (e) all prepared. The preparation is
//! `prep::prepare`, the first pass of `identify` (undeformed tyres in the
//! closure), so the height term shows what the deflection pass corrects.
//!
//! Run: `cargo run --release -p identify --example aim_errors`

use identify::pipeline::per_sample;
use identify::prep::{self, Prepared, REQUIRED};
use runtime::forces::internal::Inputs;
use runtime::integrate::State;
use sim::race::Settings;
use sim::race::output::{Logging, record_race};
use sim::race::setup::Race;
use telemetry::gps::Reference;
use telemetry::{ChannelMap, read_csv};

/// What the simulator applied at one logged instant.
struct Truth {
    state: State,
    zdot: [f64; 11],
    inputs: Inputs,
    c_d: f64,
    fz_front: f64,
}

fn main() {
    let dir = std::env::temp_dir().join(format!("bike-aim-err-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut race = Race::new("Sepang", 2).expect("race setup");
    let logging = Logging {
        gps: Reference {
            lat: 2.76,
            lon: 101.74,
            alt: 20.0,
        },
        seed: 2,
        sensors: false,
        truth: sim::truth_table::TruthFormat::Npy,
    };
    let mut truth: Vec<Truth> = Vec::new();
    let rec = record_race(
        &mut race,
        1,
        &Settings::default(),
        &dir,
        &logging,
        &mut |s| {
            let a = s.loads.aero;
            truth.push(Truth {
                state: *s.state,
                zdot: s.zdot,
                inputs: s.command.inputs,
                c_d: -a.force_p.x / a.q_dyn,
                fz_front: s.loads.tyre_v.fz,
            });
        },
        &mut |_| {},
    )
    .unwrap();
    let (setup, driveline) = (rec.setup, rec.driveline);
    let text = std::fs::read_to_string(dir.join("telemetry.csv")).unwrap();
    let tel = read_csv(&text, "t", &ChannelMap::default(), &REQUIRED).unwrap();
    let prepared = prep::prepare(&tel, &race.bike.model, &setup, &driveline).unwrap();
    let bike = &race.bike;
    // Mean upright drag (identified, applied), front-load error and sample
    // count over the AIM segment, for samples made by `mix` from the
    // prepared sample and the truth.
    let upright = |mix: &dyn Fn(&Prepared, &Truth) -> Prepared| {
        let (mut got, mut want, mut fzv, mut n) = (0.0, 0.0, 0.0, 0);
        for (p, t) in prepared
            .iter()
            .zip(&truth)
            .skip(50)
            .take(prepared.len() - 100)
        {
            if !(p.a > 0.0 && p.v > 30.0 && p.lean.abs() < 10f64.to_radians()) {
                continue;
            }
            let Some(load) = per_sample(bike, &mix(p, t)) else {
                continue;
            };
            got += load.coefficients().0[0];
            want += t.c_d;
            fzv += load.loads.fz.1 - t.fz_front;
            n += 1;
        }
        (got / n as f64, want / n as f64, fzv / n as f64, n)
    };
    let true_inputs = |t: &Truth| Inputs {
        steer_torque: 0.0,
        ..t.inputs
    };
    let parts: [(&str, std::ops::Range<usize>, std::ops::Range<usize>); 7] = [
        ("height y[2]", 2..3, 0..0),
        ("attitude y[3..7]", 3..7, 0..0),
        ("joints y[7..10]", 7..10, 0..0),
        ("C1 velocity z[0..3]", 0..0, 0..3),
        ("chassis rates z[3..6]", 0..0, 3..6),
        ("joint rates z[6..9]", 0..0, 6..9),
        ("wheel spins z[9..11]", 0..0, 9..11),
    ];
    for (name, ys, zs) in parts {
        let (got, want, _, _) = upright(&|p, t| {
            let mut st = t.state;
            st.y[ys.clone()].copy_from_slice(&p.state.y[ys.clone()]);
            st.z[zs.clone()].copy_from_slice(&p.state.z[zs.clone()]);
            Prepared {
                state: st,
                zdot: t.zdot,
                inputs: true_inputs(t),
                ..p.clone()
            }
        });
        println!("only {name:22}: c_D {:+.1} %", 100.0 * (got / want - 1.0));
    }
    let cases: [(&str, [bool; 3]); 5] = [
        ("truth", [false, false, false]),
        ("prepared state", [true, false, false]),
        ("prepared zdot", [false, true, false]),
        ("prepared inputs", [false, false, true]),
        ("all prepared", [true, true, true]),
    ];
    for (name, [ps, pz, pi]) in cases {
        let (got, want, fzv, n) = upright(&|p, t| Prepared {
            state: if ps { p.state } else { t.state },
            zdot: if pz { p.zdot } else { t.zdot },
            inputs: if pi { p.inputs } else { true_inputs(t) },
            ..p.clone()
        });
        println!(
            "{name:16}: c_D {got:.4} vs {want:.4} ({:+.1} %), front load error {fzv:+.1} N, {n} samples",
            100.0 * (got / want - 1.0)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
