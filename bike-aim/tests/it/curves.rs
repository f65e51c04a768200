//! The identified curves of a telemetry, and how far one set lies from
//! another against the identification's error budget: what the rate and
//! fallback tests compare.

use identify::rate::at_analysis_rate;
use identify::representative::representative_lap;
use telemetry::Telemetry;
use telemetry::timebase::onto;

/// Each fit's identified curve (band rows: x, low, fit, high).
pub fn curves(tel: &Telemetry) -> Vec<(String, Vec<[f64; 4]>)> {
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
pub fn deviation(b: &[[f64; 4]], g: &[[f64; 4]]) -> f64 {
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
pub fn budget(name: &str, scale: f64) -> f64 {
    match name.split(' ').next().unwrap_or("") {
        "c_D" => 0.03 * scale,
        "c_L" => 0.035,
        "c_roll" => 0.012,
        "c_pitch" => 0.022,
        _ => 0.010,
    }
}
