//! Which step of the data preparation costs the identification its
//! accuracy: one lap of Sepang with exact sensors, the upright drag
//! coefficient of the AIM segment identified from (a) the true state,
//! acceleration and inputs, (b)-(d) with the prepared state, acceleration or
//! inputs substituted one at a time, (e) all prepared.
//!
//! Run: `cargo run --release -p runtime --example aim_errors`

use runtime::gps::Reference;
use runtime::identify::per_sample;
use runtime::prep::{self, Prepared, REQUIRED};
use runtime::race::output::{Logging, record_race};
use runtime::race::setup::Race;
use runtime::telemetry::{ChannelMap, read_csv};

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
    };
    let mut truth = Vec::new();
    let rec = record_race(
        &mut race,
        1,
        &dir,
        &logging,
        &mut |s| {
            let a = s.loads.aero;
            truth.push((
                *s.state,
                s.zdot,
                s.command.inputs,
                -a.force_p.x / a.q_dyn,
                s.loads.tyre_v.fz,
                s.loads.tyre_h.fz,
            ));
        },
        &mut |_| {},
    )
    .unwrap();
    let (setup, driveline) = (rec.setup, rec.driveline);
    let text = std::fs::read_to_string(dir.join("telemetry.csv")).unwrap();
    let tel = read_csv(&text, "t", &ChannelMap::default(), &REQUIRED).unwrap();
    let prepared = prep::prepare(&tel, &race.bike.model, &setup, &driveline).unwrap();
    let bike = &race.bike;
    let cases: [(&str, [bool; 3]); 5] = [
        ("truth", [false, false, false]),
        ("prepared state", [true, false, false]),
        ("prepared zdot", [false, true, false]),
        ("prepared inputs", [false, false, true]),
        ("all prepared", [true, true, true]),
    ];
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
        let (mut got, mut want) = (0.0, 0.0);
        for (i, p) in prepared
            .iter()
            .enumerate()
            .skip(50)
            .take(prepared.len() - 100)
        {
            if !(p.a > 0.0 && p.v > 30.0 && p.lean.abs() < 10f64.to_radians()) {
                continue;
            }
            let (s, zd, u, cd, _, _) = &truth[i];
            let mut st = *s;
            for k in ys.clone() {
                st.y[k] = p.state.y[k];
            }
            for k in zs.clone() {
                st.z[k] = p.state.z[k];
            }
            let q = Prepared {
                state: st,
                zdot: *zd,
                inputs: runtime::forces::internal::Inputs {
                    steer_torque: 0.0,
                    ..*u
                },
                ..p.clone()
            };
            let Some(load) = per_sample(bike, &q) else {
                continue;
            };
            got += load.coefficients().0[0];
            want += cd;
        }
        println!("only {name:22}: c_D {:+.1} %", 100.0 * (got / want - 1.0));
    }
    for (name, [ps, pz, pi]) in cases {
        let (mut got, mut want, mut fzv, mut n) = (0.0, 0.0, 0.0, 0);
        for (i, p) in prepared
            .iter()
            .enumerate()
            .skip(50)
            .take(prepared.len() - 100)
        {
            if !(p.a > 0.0 && p.v > 30.0 && p.lean.abs() < 10f64.to_radians()) {
                continue;
            }
            let (s, zd, u, cd, fz_v, _) = &truth[i];
            let q = Prepared {
                state: if ps { p.state } else { *s },
                zdot: if pz { p.zdot } else { *zd },
                inputs: if pi {
                    p.inputs
                } else {
                    runtime::forces::internal::Inputs {
                        steer_torque: 0.0,
                        ..*u
                    }
                },
                ..p.clone()
            };
            let Some(load) = per_sample(bike, &q) else {
                continue;
            };
            got += load.coefficients().0[0];
            want += cd;
            fzv += load.loads.fz.1 - fz_v;
            n += 1;
        }
        println!(
            "{name:16}: c_D {:.4} vs {:.4} ({:+.1} %), front load error {:+.1} N, {n} samples",
            got / n as f64,
            want / n as f64,
            100.0 * (got / want - 1.0),
            fzv / n as f64
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
