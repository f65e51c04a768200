//! One race at the log rates a team may have: the shared 100 Hz race
//! thinned to 50, 20 and 10 Hz (every 2nd, 5th, 10th sample, as a slower
//! logger of the same ride would hold it) and raised to 200 and 500 Hz
//! (interpolated, with each sensor's noise drawn at the faster rate)
//! identifies to the same coefficient curves: every window and threshold
//! is in seconds (the analysis rate, `identify::rate`).

use identify::prep::REQUIRED;
use identify::rate::at_analysis_rate;
use identify::representative::representative_lap;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use telemetry::timebase::{grid, interpolation, onto};
use telemetry::{ChannelMap, Telemetry, import};

/// The race as a logger at `rate` would hold it: below 100 Hz every k-th
/// sample; above, the samples interpolated and each channel given fresh
/// white noise of its sensor (a faster logger of the same sensors
/// samples their noise more often), on the sensor's resolution.
fn at_rate(tel: &Telemetry, rate: f64) -> Telemetry {
    let t = tel.column("Time").unwrap();
    let mut out = tel.clone();
    if rate < 100.0 {
        let k = (100.0 / rate).round() as usize;
        for c in &mut out.columns {
            *c = c.iter().step_by(k).copied().collect();
        }
        return out;
    }
    let sensors = sim::sensor_model::SensorModel::default();
    let mut rng = rand::rngs::StdRng::seed_from_u64(rate as u64);
    let g = grid(t[0], t[t.len() - 1], rate);
    for (n, c) in out.names.iter().zip(&mut out.columns) {
        *c = if n == "Time" {
            g.clone()
        } else {
            onto(t, c, &g, interpolation(n))
        };
        if let Some(s) = sensors.get(n) {
            let noise = Normal::new(0.0, s.noise).unwrap();
            for x in c.iter_mut() {
                *x = s.quantise(*x + noise.sample(&mut rng));
            }
        }
    }
    out
}

/// Each fit's identified curve (band rows: x, low, fit, high).
fn curves(tel: &Telemetry) -> Vec<(String, Vec<[f64; 4]>)> {
    let race = crate::race::sepang();
    let (tel, _) = at_analysis_rate(tel);
    let (lap, _) = representative_lap(&tel).unwrap();
    let id = identify::identify(&lap, &race.bike, &race.rec.setup, &race.rec.driveline).unwrap();
    id.fits
        .iter()
        .filter(|f| !f.band.is_empty())
        .map(|f| (format!("{} ({})", f.quantity, f.against), f.band.clone()))
        .collect()
}

/// The largest difference of curve `g` from curve `b` over `b`'s range
/// that both cover.
fn deviation(b: &[[f64; 4]], g: &[[f64; 4]]) -> f64 {
    let gx: Vec<f64> = g.iter().map(|r| r[0]).collect();
    let gy: Vec<f64> = g.iter().map(|r| r[2]).collect();
    b.iter()
        .filter(|r| r[0] >= gx[0] && r[0] <= gx[gx.len() - 1])
        .map(|r| {
            (r[2]
                - onto(
                    &gx,
                    &gy,
                    &[r[0]],
                    telemetry::timebase::Interpolation::Linear,
                )[0])
                .abs()
        })
        .fold(0.0, f64::max)
}

/// What a change of log rate may move a curve by: the identification's
/// error budget against the simulator's truth (`identify/tests/it/identify.rs`:
/// c_D 3 % of its size, lift 0.035, roll 0.012, pitch 0.022, yaw 0.010), so
/// the rate is never what decides a coefficient.
fn budget(name: &str, scale: f64) -> f64 {
    match name.split(' ').next().unwrap_or("") {
        "c_D" => 0.03 * scale,
        "c_L" => 0.035,
        "c_roll" => 0.012,
        "c_pitch" => 0.022,
        _ => 0.010,
    }
}

#[test]
fn ten_to_500_hz_logs_identify_alike() {
    let race = crate::race::sepang();
    let bytes = std::fs::read(race.dir.join("telemetry.csv")).unwrap();
    let tel = import(bytes, "t.csv", &ChannelMap::default(), &REQUIRED, None)
        .unwrap()
        .telemetry;
    let base = curves(&tel);
    assert!(
        base.len() >= 5,
        "{:?}",
        base.iter().map(|b| &b.0).collect::<Vec<_>>()
    );
    for rate in [10.0, 20.0, 50.0, 200.0, 500.0] {
        let got = curves(&at_rate(&tel, rate));
        // c_Y is zero by the closure (issue 11): whether its noise passes
        // the fit's determinacy test is chance, not a rate effect.
        for (name, b) in base.iter().filter(|(n, _)| !n.starts_with("c_Y")) {
            let g = &got
                .iter()
                .find(|(n, _)| n == name)
                .unwrap_or_else(|| panic!("{rate} Hz: no {name}"))
                .1;
            let scale = b.iter().fold(0.0f64, |a, x| a.max(x[2].abs()));
            let dev = deviation(b, g);
            assert!(
                dev <= budget(name, scale),
                "{rate} Hz {name}: {dev} off the 100 Hz curve (scale {scale})"
            );
        }
    }
}
