//! The error budget (identify::budget) on the shared race, each source
//! checked against an independent route: the air's two sources against the
//! ideal gas law (a coefficient is a force over the dynamic pressure), the
//! longitudinal accelerometer's zero against Newton's law on the whole bike
//! (a zero of d on the chassis' specific force is a force of M d), the
//! segment route against a whole identification of the moved bike.

use identify::budget::Checkpoint;
use identify::pipeline::Method;
use identify::prep::REQUIRED;
use identify::representative::representative_lap;
use model_spec::tolerances::Tolerances;
use runtime::team::team_bike;
use telemetry::{ChannelMap, read_csv};

/// A few sources of each route and kind.
const TOLERANCES: &str = r#"
[tolerances]
air_temperature = { sd = "2 K", source = "test" }
air_pressure = { sd = "300 Pa", source = "test" }
m_C = { sd = "1.5 kg", source = "test" }
r_cH = { sd = "2 mm", source = "test" }

[sensor_zeros]
IMU_AccX = { sd = "0.05 m/s^2", source = "test" }
aSteer = { sd = "0.1 deg", estimated_sd = "0.02 deg", source = "test" }
"#;

/// The change of a checkpoint's curve that `source` makes.
fn change(c: &Checkpoint, source: &str) -> f64 {
    c.contributions
        .iter()
        .find(|k| k.source == source)
        .and_then(|k| k.change)
        .unwrap_or_else(|| panic!("{source} missing at {}", c.x))
}

#[test]
fn every_source_moves_the_curves_as_physics_says() {
    let race = crate::race::sepang();
    let text = std::fs::read_to_string(race.dir.join("telemetry.csv")).unwrap();
    let tel = read_csv(&text, "telemetry.csv", &ChannelMap::default(), &REQUIRED).unwrap();
    let (lap, _) = representative_lap(&tel).unwrap();
    let team = team_bike(None).unwrap();
    let tolerances = Tolerances::parse(TOLERANCES, "test.toml").unwrap();
    // The closure route: the aSteer zero estimated on the straights, the
    // accelerometer's zeros not (the reconstruction's are tested apart).
    let (id, _) =
        identify::identify_log(&tel, &team, Some(&tolerances), Method::Closure, 0).unwrap();
    let summary = id.budget.as_ref().unwrap();
    assert!(summary.left_out.is_empty(), "{:?}", summary.left_out);
    let route = |n: &str| {
        let s = summary.sources.iter().find(|s| s.name == n).unwrap();
        (s.route.as_str(), s.kind.as_str())
    };
    assert_eq!(route("m_C"), ("segment", "parameter"));
    // The crown radius moves the closure's contacts: the whole route.
    assert_eq!(route("r_cH"), ("whole", "parameter"));
    assert_eq!(route("IMU_AccX"), ("whole", "sensor zero"));
    assert_eq!(route("aSteer"), ("whole", "sensor zero after its estimate"));

    let air = &team.bike.air;
    let mut curves = 0;
    for f in id.fits.iter().filter(|f| f.failed.is_none()) {
        assert_eq!(f.error_budget.len(), 3, "{} {}", f.quantity, f.equation);
        assert_eq!(f.band_total.len(), f.band.len());
        curves += 1;
        for c in &f.error_budget {
            // Ideal gas: every coefficient scales with T / p.
            let by_t = c.value * 2.0 / air.temperature;
            let by_p = c.value * (air.pressure / (air.pressure + 300.0) - 1.0);
            for (source, want) in [("air_temperature", by_t), ("air_pressure", by_p)] {
                let got = change(c, source);
                assert!(
                    (got - want).abs() < 1e-3 * want.abs() + 1e-9,
                    "{} {} at {}: {source} moves it by {got:e}, the gas law by {want:e}",
                    f.quantity,
                    f.equation,
                    c.x
                );
            }
            // The total holds the regression and every source.
            let sum: f64 = c.contributions.iter().map(|k| k.half_width.powi(2)).sum();
            assert!((c.total - sum.sqrt()).abs() < 1e-12 * c.total.max(1e-12));
            assert!(c.total >= c.regression);
            let shares: f64 = c.contributions.iter().map(|k| k.share).sum();
            assert!((shares - 1.0).abs() < 1e-9, "{shares}");
        }
        // The total band is as wide as its checkpoints say, at the band's
        // own points, and about the fitted curve.
        for (t, b) in f.band_total.iter().zip(&f.band) {
            assert!((t[2] - b[2]).abs() < 1e-9 * b[2].abs().max(1.0));
            assert!(t[1] <= b[2] && b[2] <= t[3]);
        }
    }
    assert!(curves >= 5, "{curves} curves with a budget");

    // Newton on the whole bike: an accelerometer zero d along the chassis'
    // x axis (forward, upright) reads as M d of forward force on every
    // body, so the drag coefficient at speed v falls by M d / q(v).
    let mass: f64 = team.bike.model.body_masses().iter().sum();
    let drag = id.fits.iter().find(|f| f.equation == "6.1").unwrap();
    for c in &drag.error_budget {
        let q = 0.5 * air.density() * c.x * c.x;
        let want = -mass * 0.05 / q;
        let got = change(c, "IMU_AccX");
        assert!(
            (got - want).abs() < 0.25 * want.abs(),
            "at {} m/s: IMU_AccX moves c_D by {got:.5}, Newton by {want:.5}",
            c.x
        );
    }

    // The segment route (a mass) and the whole route (a crown radius,
    // which moves the closure: the second pass on the nominal first
    // pass's loads) against a whole identification of the moved bike.
    for (name, sd) in [("m_C", 1.5), ("r_cH", summary_sd(summary, "r_cH"))] {
        let value = team.used.iter().find(|u| u.name == name).unwrap().value;
        let moved = team.with_value(name, value + sd).unwrap();
        let (setup, driveline) = identify::prep::logger_and_driveline(&moved).unwrap();
        let whole = identify::identify(&lap, &moved.bike, &setup, &driveline).unwrap();
        let mut compared = 0;
        for (f, w) in id.fits.iter().zip(&whole.fits) {
            if f.failed.is_some() || w.failed.is_some() || f.equation != w.equation {
                continue;
            }
            let curve = identify::pipeline::Curve::of(f).unwrap();
            for c in &f.error_budget {
                let coefficients: Vec<f64> = w.coefficients.iter().map(|(_, v)| *v).collect();
                let want = curve.form.eval(&coefficients, c.x) - c.value;
                let got = change(c, name);
                assert!(
                    (got - want).abs() < 0.1 * want.abs() + 2e-4,
                    "{} {} at {}: the budget's route moves it by {got:.5} for {name}, a whole identification by {want:.5}",
                    f.quantity,
                    f.equation,
                    c.x
                );
                compared += 1;
            }
        }
        assert!(compared >= 15, "{name}: {compared} checkpoints compared");
    }
}

/// The standard deviation the budget gave source `name`.
fn summary_sd(summary: &identify::budget::BudgetSummary, name: &str) -> f64 {
    summary.sources.iter().find(|s| s.name == name).unwrap().sd
}

/// The budget's first order against a Monte Carlo of the same sources
/// drawn at once (an independent route through the preparation, the AIM
/// solve and the fits): 24 draws put the spread of each polynomial curve
/// and of drag within 0.55-1.45 of the first-order standard deviation
/// (the truncated normal's 0.946, +-3 standard errors of an sd from 24
/// draws); a budget that forgot a source's square or its sd would be off by
/// far more.
#[test]
fn the_monte_carlo_agrees_with_the_first_order_budget() {
    let race = crate::race::sepang();
    let logged = crate::race::telemetry(&REQUIRED);
    let (tel, _) = identify::rate::at_analysis_rate(&logged);
    let team = team_bike(None).unwrap();
    let tolerances = Tolerances::parse(
        "[tolerances]\nm_C = { sd = \"1.5 kg\", source = \"t\" }\nrear_stiffness = { sd = \"3 %\", source = \"t\" }\ntyre_H_k_y = { sd = \"10 %\", source = \"t\" }\n[sensor_zeros]\nxSuspF = { sd = \"0.05 mm\", source = \"t\" }\n",
        "test.toml",
    )
    .unwrap();
    let _ = race;
    let (id, _) = identify::pipeline::identify_log(
        &tel,
        &team,
        Some(&tolerances),
        identify::pipeline::Method::Reconstruction,
        24,
    )
    .unwrap();
    let mc = id.budget.as_ref().unwrap().monte_carlo.as_ref().unwrap();
    assert_eq!(mc.failed, 0, "{mc:?}");
    let mut checked = 0;
    for f in id
        .fits
        .iter()
        .filter(|f| f.coefficients.first().is_some_and(|(n, _)| n == "p1") || f.equation == "B.1")
    {
        for c in &f.error_budget {
            let ratio = c.monte_carlo_sd.unwrap() / c.first_order_sd;
            eprintln!(
                "{} {} at {}: Monte Carlo / first order {ratio:.2}",
                f.quantity, f.equation, c.x
            );
            assert!(
                (0.55..1.45).contains(&ratio),
                "{} at {}: {ratio}",
                f.quantity,
                c.x
            );
            checked += 1;
        }
    }
    assert!(checked >= 12, "{checked}");
}

/// A steady wind is the air's velocity: the dynamic pressure is that of
/// the air's speed past the bike, |v - w|^2 (a wind towards east slows the
/// air past a bike riding east), on every sample of the shared race.
#[test]
fn the_wind_sets_the_dynamic_pressure_of_the_air_past_the_bike() {
    let logged = crate::race::telemetry(&REQUIRED);
    let (tel, _) = identify::rate::at_analysis_rate(&logged);
    let (lap, _) = representative_lap(&tel).unwrap();
    let team = team_bike(None).unwrap();
    let windy = team.with_value("wind_east", 3.0).unwrap();
    let windy = windy.with_value("wind_north", -2.0).unwrap();
    let (setup, driveline) = identify::prep::logger_and_driveline(&team).unwrap();
    let prep = identify::pipeline::preparation(
        &lap,
        &team.bike,
        &setup,
        &driveline,
        &identify::pipeline::ZeroShift::default(),
    )
    .unwrap();
    let mut checked = 0;
    for p in prep.prepared.iter().step_by(97) {
        let (Some(calm), Some(wind)) = (
            identify::pipeline::per_sample_at(&team.bike, p),
            identify::pipeline::per_sample_at(&windy.bike, p),
        ) else {
            continue;
        };
        let v = [p.state.z[0], p.state.z[1], p.state.z[2]];
        let air = (v[0] - 3.0).powi(2) + (v[1] + 2.0).powi(2) + v[2].powi(2);
        let want = air / (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        let got = wind.q_dyn / calm.q_dyn;
        assert!((got - want).abs() < 1e-12 * want, "{got} vs {want}");
        checked += 1;
    }
    assert!(checked > 50, "{checked}");
}
