//! The trajectory reconstruction against the simulator's truth on races
//! written by `bike-aim simulate`: heading and sideslip rms errors above
//! 30 m/s, C1's speed error, each estimated zero against the offset the
//! logger applied (summary.json `sensor_offsets`) in its standard
//! deviations, and the innovation statistics.
//!
//! Run: `cargo run --release -p identify --example reconstruction -- RACE_DIR ...`

use identify::prep::REQUIRED;
use identify::rate::at_analysis_rate;
use identify::reconstruct::{TUNING, reconstruct};
use runtime::team::team_bike;
use telemetry::{ChannelMap, import};

fn main() {
    let team = team_bike(None).expect("the shipped bike");
    let (setup, _) = identify::prep::logger_and_driveline(&team).expect("logger constants");
    let m = &team.bike.model;
    for dir in std::env::args().skip(1) {
        let dir = std::path::Path::new(&dir);
        let bytes = std::fs::read(dir.join("telemetry.csv")).expect("telemetry.csv");
        let imported = import(
            &bytes,
            "telemetry.csv",
            &ChannelMap::default(),
            &REQUIRED,
            None,
        )
        .expect("readable telemetry");
        let (tel, _) = at_analysis_rate(&imported.telemetry);
        let started = std::time::Instant::now();
        let rec = match reconstruct(&tel, m, &setup, &TUNING) {
            Ok(r) => r,
            Err(e) => {
                println!("{}: {e}", dir.display());
                continue;
            }
        };
        let took = started.elapsed();
        let n = rec.heading.len();
        let truth = sim::truth_table::read(dir)
            .expect("the race's truth")
            .ground_motion()
            .expect("attitude and velocity columns");
        let mut heading2 = 0.0;
        let mut slip2 = 0.0;
        let mut speed_err = (0.0, 0.0);
        let mut count = 0usize;
        for (k, g) in truth.iter().enumerate().take(n) {
            let speed = g.speed;
            if speed < 30.0 {
                continue;
            }
            let d_heading = sim::truth_table::wrap(rec.heading[k] - g.heading);
            let slip_true = g.sideslip();
            let [vf, vl] = rec.v_c1[k];
            let slip = vl.atan2(vf);
            heading2 += d_heading.powi(2);
            slip2 += (slip - slip_true).powi(2);
            let e = vf.hypot(vl) / speed - 1.0;
            speed_err.0 += e;
            speed_err.1 += e * e;
            count += 1;
        }
        let c = count.max(1) as f64;
        println!(
            "{}: {n} samples in {took:.2?} ({:.0} samples/s); above 30 m/s: heading rms {:.4} deg, sideslip rms {:.4} deg, C1 speed mean {:+.4} %, rms {:.4} %",
            dir.display(),
            n as f64 / took.as_secs_f64(),
            (heading2 / c).sqrt().to_degrees(),
            (slip2 / c).sqrt().to_degrees(),
            100.0 * speed_err.0 / c,
            100.0 * (speed_err.1 / c).sqrt()
        );
        let summary: serde_json::Value = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|s| serde_json::from_str(&s).ok())
            .unwrap_or_default();
        let offset = |name: &str| -> f64 {
            summary["sensor_offsets"]
                .as_array()
                .and_then(|a| a.iter().find(|e| e[0] == name))
                .and_then(|e| e[1].as_f64())
                .unwrap_or(0.0)
        };
        let mut line = Vec::new();
        let zeros = [
            ("IMU_AccX", rec.acc_zero[0]),
            ("IMU_AccY", rec.acc_zero[1]),
            ("IMU_AccZ", rec.acc_zero[2]),
            ("IMU_RateX", rec.rate_zero[0]),
            ("IMU_RateY", rec.rate_zero[1]),
            ("IMU_RateZ", rec.rate_zero[2]),
            ("aLean", rec.lean_zero),
        ];
        for (name, e) in zeros {
            let o = offset(name);
            line.push(format!(
                "{name} {:+.4} (applied {:+.4}, {:+.1} sd)",
                e.value,
                o,
                (e.value - o) / e.sd
            ));
        }
        println!("  {}", line.join(", "));
        println!(
            "  wheel scales {:.4} +- {:.4}, {:.4} +- {:.4}; NIS {}",
            rec.wheel_scale[0].value,
            rec.wheel_scale[0].sd,
            rec.wheel_scale[1].value,
            rec.wheel_scale[1].sd,
            rec.innovations
                .iter()
                .zip(["gps x", "gps y", "gps z", "lean"])
                .map(|(i, n)| format!("{n} {:.2}", i.nis))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}
