//! The trajectory reconstruction on the shared race (shipped sensor noise
//! and zero offsets): heading and sideslip against the simulator's, every
//! estimated zero against the offset the logger applied, in its own
//! standard deviations, the innovations against the noise model, and the
//! error budget taking the estimated zeros with their spreads.

use identify::pipeline::{Method, identify_log};
use identify::prep::REQUIRED;
use identify::reconstruct::{TUNING, reconstruct};
use model_spec::tolerances::Tolerances;
use runtime::team::team_bike;

#[test]
fn the_reconstruction_finds_heading_and_zeros_within_their_bounds() {
    let race = crate::race::sepang();
    let logged = crate::race::telemetry(&REQUIRED);
    let (tel, _) = identify::rate::at_analysis_rate(&logged);
    let team = team_bike(None).unwrap();
    let r = reconstruct(&tel, &team.bike.model, &race.rec.setup, &TUNING).unwrap();
    let (heading, slip) = heading_and_sideslip_rms(&r, &race.dir);
    eprintln!("heading rms {heading:.4} deg, sideslip rms {slip:.4} deg");
    assert!(heading < 0.03 && slip < 0.03);
    // Each zero within 3 of its standard deviations of the applied offset
    // (a wrong sign or axis is off by twice the offset, 0.1-0.7 of them
    // being 10 to 100 standard deviations).
    let applied = |c: &str| {
        race.rec
            .summary
            .sensor_offsets
            .iter()
            .find(|(n, _)| n == c)
            .unwrap()
            .1
    };
    let zeros = [
        ("IMU_AccX", r.acc_zero[0]),
        ("IMU_AccY", r.acc_zero[1]),
        ("IMU_AccZ", r.acc_zero[2]),
        ("IMU_RateX", r.rate_zero[0]),
        ("IMU_RateY", r.rate_zero[1]),
        ("IMU_RateZ", r.rate_zero[2]),
        ("aLean", r.lean_zero),
    ];
    for (c, e) in zeros {
        let off = (e.value - applied(c)) / e.sd;
        eprintln!(
            "{c}: {:+.4} +- {:.4} against {:+.4} ({off:+.1} sd)",
            e.value,
            e.sd,
            applied(c)
        );
        assert!(off.abs() < 3.0, "{c}: {off} sd");
        assert!(applied(c).abs() > 3.0 * e.sd, "{c} resolved");
    }
    // The innovations agree with the noise model.
    for k in [0, 1, 2, 3] {
        let nis = r.innovations[k].nis;
        assert!((0.3..1.5).contains(&nis), "sensor {k}: NIS {nis}");
    }
    // The budget takes the estimated zeros with their spreads, on the
    // lap's channel itself.
    let tolerances = Tolerances::parse(
        "[tolerances]\n[sensor_zeros]\nIMU_AccX = { sd = \"0.05 m/s^2\", source = \"test\" }\n",
        "test.toml",
    )
    .unwrap();
    let (id, _) = identify_log(&tel, &team, Some(&tolerances), Method::Reconstruction, 0).unwrap();
    let b = id.budget.unwrap();
    let s = &b.sources[0];
    assert_eq!(s.kind, "sensor zero after the reconstruction's estimate");
    assert!((s.sd - r.acc_zero[0].sd).abs() < 1e-12, "{s:?}");
    // c_Y is identified on this route.
    let c_y = id.fits.iter().find(|f| f.quantity == "c_Y").unwrap();
    assert!(
        !c_y.failed.as_deref().unwrap_or("").contains("closure"),
        "{:?}",
        c_y.failed
    );
}

/// The reconstruction's heading and C1's sideslip against the
/// simulator's above 30 m/s: rms errors, deg.
fn heading_and_sideslip_rms(
    r: &identify::reconstruct::Reconstruction,
    dir: &std::path::Path,
) -> (f64, f64) {
    let truth = sim::truth_table::read(dir)
        .unwrap()
        .ground_motion()
        .unwrap();
    let (mut heading, mut slip, mut count) = (0.0, 0.0, 0);
    for (k, g) in truth.iter().enumerate().take(r.heading.len()) {
        if g.speed < 30.0 {
            continue;
        }
        heading += sim::truth_table::wrap(r.heading[k] - g.heading).powi(2);
        let [f, l] = r.v_c1[k];
        slip += (l.atan2(f) - g.sideslip()).powi(2);
        count += 1;
    }
    let rms = |s: f64| (s / count as f64).sqrt().to_degrees();
    (rms(heading), rms(slip))
}

/// A logger that holds its GPS between 10 Hz fixes: each fix is one
/// measurement, not ten (the zeros' spreads grow as the information
/// shrinks), and the heading still holds. A GPS that never changes is
/// refused.
#[test]
fn a_held_gps_is_one_fix_not_ten() {
    let race = crate::race::sepang();
    let logged = crate::race::telemetry(&REQUIRED);
    let (tel, _) = identify::rate::at_analysis_rate(&logged);
    let team = team_bike(None).unwrap();
    let at_100 = reconstruct(&tel, &team.bike.model, &race.rec.setup, &TUNING).unwrap();
    let hold = |every: usize| {
        let mut held = tel.clone().into_owned();
        for c in ["GPS_Latitude", "GPS_Longitude", "GPS_Altitude"] {
            let k = held.names.iter().position(|n| n == c).unwrap();
            let col = &mut held.columns[k];
            for i in 0..col.len() {
                col[i] = col[i - i % every];
            }
        }
        held
    };
    let at_10 = reconstruct(&hold(10), &team.bike.model, &race.rec.setup, &TUNING).unwrap();
    let n = tel.column("Time").unwrap().len();
    for k in 0..3 {
        assert_eq!(at_100.innovations[k].used, n);
        assert_eq!(at_10.innovations[k].used, n.div_ceil(10));
    }
    let (heading, slip) = heading_and_sideslip_rms(&at_10, &race.dir);
    eprintln!("10 Hz GPS: heading rms {heading:.4} deg, sideslip rms {slip:.4} deg");
    assert!(heading < 0.05 && slip < 0.05);
    // A tenth of the fixes never narrows a zero; the accelerometer's
    // horizontal zeros, which the position pins, widen (by 12-17 % on
    // this race: the lean channel and gravity's direction hold most of
    // what the zeros need).
    let pairs = [
        (at_100.acc_zero, at_10.acc_zero),
        (at_100.rate_zero, at_10.rate_zero),
    ];
    for (k, (a, b)) in pairs.iter().flat_map(|(a, b)| a.iter().zip(b)).enumerate() {
        eprintln!("zero {k}: sd {:.6} at 100 Hz, {:.6} at 10 Hz", a.sd, b.sd);
        assert!(b.sd >= a.sd, "zero {k}");
    }
    for k in 0..2 {
        assert!(
            at_10.acc_zero[k].sd > 1.08 * at_100.acc_zero[k].sd,
            "acc zero {k}"
        );
    }
    assert!(at_10.lean_zero.sd >= at_100.lean_zero.sd);
    let e = reconstruct(&hold(n), &team.bike.model, &race.rec.setup, &TUNING).unwrap_err();
    assert!(
        matches!(e, identify::reconstruct::ReconstructError::GpsRate { .. }),
        "{e}"
    );
}

/// Data the noise model cannot explain are refused, never reconstructed
/// into garbage zeros: a lean logged in radians under its deg unit.
#[test]
fn a_lean_in_radians_is_refused() {
    let race = crate::race::sepang();
    let mut logged = crate::race::telemetry(&REQUIRED);
    let k = logged.names.iter().position(|n| n == "aLean").unwrap();
    for v in logged.columns[k].iter_mut() {
        *v = v.to_radians();
    }
    let (tel, _) = identify::rate::at_analysis_rate(&logged);
    let team = team_bike(None).unwrap();
    let e = reconstruct(&tel, &team.bike.model, &race.rec.setup, &TUNING).unwrap_err();
    assert!(
        matches!(
            e,
            identify::reconstruct::ReconstructError::Inconsistent { .. }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("contradict the noise model"), "{e}");
    // identify takes the closure route and says why.
    let (id, _) = identify_log(&tel, &team, None, Method::Reconstruction, 0).unwrap();
    assert!(id.reconstruction.is_none());
    assert!(id.reconstruction_refused.is_some());
}
