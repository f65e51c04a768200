//! One race at the log rates a team may have: the shared 100 Hz race
//! thinned to 50, 20 and 10 Hz (every 2nd, 5th, 10th sample, as a slower
//! logger of the same ride would hold it) and raised to 200 and 500 Hz
//! (interpolated, with each sensor's noise drawn at the faster rate)
//! identifies to the same coefficient curves: every window and threshold
//! is in seconds (the analysis rate, `identify::rate`).

use identify::prep::REQUIRED;

use crate::curves::{budget, curves, deviation};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use telemetry::Telemetry;
use telemetry::timebase::{grid, interpolation, onto};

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

#[test]
fn ten_to_500_hz_logs_identify_alike() {
    let tel = crate::race::telemetry(&REQUIRED);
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
