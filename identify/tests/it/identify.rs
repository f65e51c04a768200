//! The identification chain on simulator telemetry with the sensors exact
//! (noise, quantisation and offsets off), so that what is measured is the
//! data preparation and the model algebra: the prepared states against the
//! simulator's true ones, and the identified drag against the applied one.

use identify::prep::{self, REQUIRED};
use sim::race::Settings;
use sim::race::Snapshot;
use sim::race::output::{Logging, Recorded, record_race};
use sim::race::setup::Race;
use telemetry::gps::Reference;
use telemetry::{ChannelMap, Telemetry, read_csv};

/// Fits `form` to the identified `yi` and the applied `yt` coefficients at
/// leans `x`, prints both at -0.8, 0 and 0.8 rad and returns the largest
/// difference of the two curves over [-0.8, 0.8] rad (`None`: a fit failed).
fn compare(
    name: &str,
    form: identify::fit::Form,
    x: &[f64],
    yi: &[f64],
    yt: &[f64],
) -> Option<f64> {
    use identify::fit;
    let (fi, ft) = match (fit::fit(form, x, yi), fit::fit(form, x, yt)) {
        (Ok(a), Ok(b)) => (a, b),
        (a, b) => {
            eprintln!("{name}: {:?} {:?}", a.err(), b.err());
            return None;
        }
    };
    let at = |f: &fit::Fit, l: f64| form.eval(&f.coefficients, l);
    eprintln!(
        "{name}: identified/applied at lean -0.8, 0, 0.8 rad: {:+.4}/{:+.4} {:+.4}/{:+.4} {:+.4}/{:+.4}",
        at(&fi, -0.8),
        at(&ft, -0.8),
        at(&fi, 0.0),
        at(&ft, 0.0),
        at(&fi, 0.8),
        at(&ft, 0.8)
    );
    Some(
        [-0.8, -0.4, 0.0, 0.4, 0.8]
            .iter()
            .map(|&l| (at(&fi, l) - at(&ft, l)).abs())
            .fold(0.0, f64::max),
    )
}

/// Mean identified and applied drag coefficient over the upright (|lean| <
/// 10 deg) samples of the final AIM segment, and their count; the applied
/// one is `applied(i)` at the logged instant `times[i]` of the sample.
fn upright_drag(
    id: &identify::Identification,
    times: &[f64],
    applied: &dyn Fn(usize) -> f64,
) -> (f64, f64, usize) {
    let (mut got, mut want, mut n) = (0.0, 0.0, 0);
    for s in id
        .samples
        .iter()
        .filter(|s| s.aim_segment && s.lean_deg.abs() < 10.0)
    {
        let i = times
            .binary_search_by(|t| t.total_cmp(&s.t))
            .unwrap_or_else(|i| i.min(times.len() - 1));
        got += s.c_force[0];
        want += applied(i);
        n += 1;
    }
    (got / n as f64, want / n as f64, n)
}

/// Races `laps` laps of Sepang with `seed` into a fresh temporary directory
/// and reads the telemetry back; `hills` m is the amplitude of an
/// elevation profile with three crests and dips per lap (0: level).
pub(crate) fn simulated(
    name: &str,
    seed: u64,
    laps: u32,
    sensors: bool,
    hills: f64,
    also: &mut dyn FnMut(&Snapshot),
) -> (Race, Recorded, Telemetry, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("bike-aim-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut race = Race::new("Sepang", seed).expect("race setup");
    if hills > 0.0 {
        let l = race.track.length();
        let profile: Vec<(f64, f64)> = (0..60)
            .map(|i| {
                let s = l * i as f64 / 60.0;
                (s, hills * (3.0 * std::f64::consts::TAU * s / l).sin())
            })
            .collect();
        race.track = race.track.clone().with_elevation(&profile);
    }
    let gps = Reference {
        lat: 2.76,
        lon: 101.74,
        alt: 20.0,
    };
    let logging = Logging {
        gps,
        seed,
        sensors,
        truth: sim::truth_table::TruthFormat::Npy,
    };
    let rec = record_race(
        &mut race,
        laps,
        &Settings::default(),
        &dir,
        &logging,
        also,
        &mut |_| {},
    )
    .unwrap();
    assert!(rec.result.is_ok(), "{:?}", rec.result);
    let text = std::fs::read_to_string(dir.join("telemetry.csv")).unwrap();
    let tel = read_csv(&text, "telemetry.csv", &ChannelMap::default(), &REQUIRED).unwrap();
    (race, rec, tel, dir)
}

#[test]
fn prepared_states_and_identified_drag_follow_the_truth() {
    let mut truth = Vec::new();
    let mut truth_moments = Vec::new();
    let (race, rec, tel, dir) = simulated("id", 2, 1, false, 0.0, &mut |s| {
        let a = s.loads.aero;
        truth.push((s.time, *s.state, s.zdot, -a.force_p.x / a.q_dyn));
        // Eq. 4.50 moment coefficients: A_x = 1 m^2, l_ref = the wheelbase.
        let l = (s.loads.contact_v.point - s.loads.contact_h.point).norm();
        truth_moments.push(a.moment_p / (a.q_dyn * l));
    });
    let (setup, driveline) = (rec.setup, rec.driveline);
    let prepared = prep::prepare(&tel, &race.bike.model, &setup, &driveline).unwrap();
    assert_eq!(prepared.len(), truth.len(), "nothing is dropped");
    // Telemetry shorter than one smoothing window is refused, not turned
    // into an empty identification.
    let short = telemetry::Telemetry {
        names: tel.names.clone(),
        units: tel.units.clone(),
        columns: tel.columns.iter().map(|c| c[..24].to_vec()).collect(),
    };
    let err = identify::identify(&short, &race.bike, &setup, &driveline).unwrap_err();
    assert!(
        err.to_string()
            .contains("24 samples; the preparation needs at least 25"),
        "{err}"
    );
    // Over the samples the identification uses (the final AIM segment:
    // accelerating above 30 m/s), away from the smoothing windows at the ends.
    let (mut dz, mut dq, mut dv, mut da, mut dj, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0f64, 0);
    for i in 50..prepared.len() - 50 {
        let (p, (_, s, zd, _)) = (&prepared[i], &truth[i]);
        if !(p.a > 0.0 && p.v > 30.0) {
            continue;
        }
        n += 1;
        dz += (p.state.y[2] - s.y[2]).powi(2);
        // Orientation: the angle between the prepared and true chassis attitudes.
        let dot: f64 = (3..7)
            .map(|k| p.state.y[k] * s.y[k])
            .sum::<f64>()
            .abs()
            .min(1.0);
        dq += (2.0 * dot.acos()).powi(2);
        dv += (p.state.z[0].hypot(p.state.z[1]) - s.z[0].hypot(s.z[1])).powi(2);
        da += (0..3).map(|k| (p.zdot[k] - zd[k]).powi(2)).sum::<f64>();
        dj = dj.max((p.state.y[9] - s.y[9]).abs());
    }
    let rms = |x: f64| (x / n as f64).sqrt();
    let (dz, dq, dv, da) = (rms(dz), rms(dq), rms(dv), rms(da));
    eprintln!(
        "prep vs truth over {n} samples (rms): C1 height {dz:.4} m, attitude {:.3} deg, speed {dv:.3} m/s, C1 acceleration {da:.3} m/s^2; fork max {dj:.1e} m",
        dq.to_degrees()
    );
    // The closure ignores the tyres' radial deflection (a few mm), the course
    // stands for the heading (sideslip ignored), the speed is the front wheel's.
    assert!(n > 3000, "{n} samples");
    assert!(dz < 0.02, "C1 height off by {dz} m");
    assert!(
        dq.to_degrees() < 3.0,
        "attitude off by {} deg",
        dq.to_degrees()
    );
    assert!(dv < 1.0, "speed off by {dv} m/s");
    assert!(da < 1.0, "C1 acceleration off by {da} m/s^2");
    assert!(dj < 1e-9, "the fork stroke is the measured one");
    // Identification: drag of the upright bike in the final AIM segment.
    let id = identify::identify(&tel, &race.bike, &setup, &driveline).unwrap();
    // The sensor zeros estimated on the straights: ~0 with exact sensors
    // (the next test checks them against real offsets). What is left is the
    // method's own error, and it depends on how the rider rides the
    // straights: IMU_AccZ reads -0.011 .. -0.015 m/s^2 on one lap of
    // Sepang, seeds 1-6, at the race's 10 ms step (rider at 100 Hz), and
    // -0.002 .. -0.005 at the former 5 ms (rider at 200 Hz). The prepared
    // attitude's and wheel-speed derivative's errors, a few hundredths of a
    // m/s^2 each on these straights, partly cancel; with the true attitude,
    // acceleration and C1 height, the expected reading is the measured one
    // to 0.0025 m/s^2 (the IMU's lever arm) on either step.
    let zeros = &id.sensor_zeros;
    eprintln!(
        "zeros, exact sensors: aSteer {:+.4} deg, IMU_AccZ {:+.4} m/s^2 over {} samples",
        zeros.a_steer.value, zeros.imu_acc_z.value, zeros.imu_acc_z.samples
    );
    assert!(zeros.imu_acc_z.samples > 1000, "{zeros:?}");
    assert!(zeros.imu_acc_z.value.abs() < 0.02, "{zeros:?}");
    assert!(zeros.a_steer.value.abs() < 0.02, "{zeros:?}");
    let times: Vec<f64> = truth.iter().map(|x| x.0).collect();
    let (got, want, n) = upright_drag(&id, &times, &|i| truth[i].3);
    eprintln!("upright drag over {n} samples: identified {got:.4}, applied {want:.4}");
    assert!(n > 500, "{n} upright samples in the AIM segment");
    assert!(
        (got / want - 1.0).abs() < 0.2,
        "identified c_D {got} against {want}"
    );
    assert!(id.fits.len() >= 7, "six Appendix B curves and Eq. 6.1");
    // Pitch (B.5) and yaw (B.6) moments with exact sensors: the same forms
    // fitted to the identified and the applied coefficients over the AIM
    // segment. (With the shipped sensors the next test's tolerances are
    // ten times wider: the fork rests on its top-out stop while the bike
    // accelerates, where every 0.05 mm of potentiometer zero error is 20 N
    // of front load.)
    use identify::fit::Form;
    let seg: Vec<&identify::AimSample> = id.samples.iter().filter(|s| s.aim_segment).collect();
    let x: Vec<f64> = seg.iter().map(|s| s.lean_deg.to_radians()).collect();
    let at_truth = |s: &identify::AimSample| {
        truth
            .binary_search_by(|x| x.0.total_cmp(&s.t))
            .unwrap_or_else(|i| i.min(truth.len() - 1))
    };
    for (q, name, form, tol) in [
        (1, "pitch", Form::Poly(3), 0.004),
        (2, "yaw", Form::Poly(1), 0.003),
    ] {
        let yi: Vec<f64> = seg.iter().map(|s| s.c_moment[q]).collect();
        let yt: Vec<f64> = seg.iter().map(|s| truth_moments[at_truth(s)][q]).collect();
        let worst = compare(&format!("{name} moment, exact sensors"), form, &x, &yi, &yt)
            .expect("both fits");
        assert!(worst < tol, "{name} moment off by {worst}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The recovery check on simulator telemetry as shipped (sensor
/// noise, quantisation and offsets on): the race's representative lap is
/// identified, the same form (B.1) is fitted to the drag coefficients the
/// simulator applied (the truth file, averaged over the same laps and segments)
/// over the same samples, and the two agree at zero lean within 3 %.
#[test]
fn identified_drag_at_zero_lean_recovers_the_truth() {
    use identify::analysis::average_laps;
    use identify::fit::{self, Form};
    use identify::representative::representative_lap;
    let (race, rec, tel, dir) = simulated("rec", 4, 4, true, 0.0, &mut |_| {});
    let (setup, driveline) = (rec.setup, rec.driveline);
    let (lap, averaging) = representative_lap(&tel).unwrap();
    assert!(averaging.laps_used.len() >= 2, "{averaging:?}");
    let id = identify::identify(&lap, &race.bike, &setup, &driveline).unwrap();
    // Every nonlinear fit reported as a result determines its coefficients
    // (bounds within ten times their size; a polynomial is linear in them
    // and determined as a curve however small a coefficient: its band is
    // finite); a stand-in for B.3 replaces a B.3 the data do not
    // determine. Samples the load solve could not do are counted.
    for f in id.fits.iter().filter(|f| f.failed.is_none()) {
        assert!(
            f.band.iter().all(|b| b.iter().all(|v| v.is_finite())) && !f.band.is_empty(),
            "{} {}",
            f.quantity,
            f.equation
        );
        if f.coefficients.first().is_some_and(|(n, _)| n == "p1") {
            continue;
        }
        for ((n, c), (lo, hi)) in f.coefficients.iter().zip(&f.bounds) {
            assert!(
                0.5 * (hi - lo) < 10.0 * c.abs().max(1e-9),
                "{} {n}",
                f.quantity
            );
        }
    }
    // One c_L entry: B.3, or the quadratic that stands in for it, saying so.
    let lift: Vec<_> = id.fits.iter().filter(|f| f.quantity == "c_L").collect();
    assert_eq!(lift.len(), 1, "{lift:#?}");
    assert!(
        lift[0].equation == "B.3"
            || lift[0]
                .stand_in
                .as_deref()
                .is_some_and(|w| w.starts_with("B.3")),
        "{lift:#?}"
    );
    assert!(
        id.load_failures.len() < id.samples.len() / 100,
        "{}",
        id.load_failures.len()
    );
    // The zeros as estimated against the offsets the sensor model put on
    // the channels. With the rider of issue 13 (all circuits), Sepang, 4
    // laps, seeds 1-8 (`bike-aim identify --method closure`): IMU_AccZ
    // -0.016..+0.003 m/s^2 off offsets of -0.155..+0.034, aSteer within
    // 0.011 deg of offsets of -0.149..+0.114 (seed 4, this test's, is the
    // worst of both); the rider before it gave +0.004..+0.016 and
    // 0.003-0.006 on seeds 1-4. The bound is the estimators' spread over
    // those riders and seeds, with a margin.
    let offset = |channel: &str| {
        rec.summary
            .sensor_offsets
            .iter()
            .find(|(n, _)| n == channel)
            .expect("the sensor model offsets the channel")
            .1
    };
    let zeros = &id.sensor_zeros;
    eprintln!(
        "zeros: IMU_AccZ estimated {:+.4}, applied {:+.4} m/s^2; aSteer estimated {:+.4}, applied {:+.4} deg",
        zeros.imu_acc_z.value,
        offset("IMU_AccZ"),
        zeros.a_steer.value,
        offset("aSteer")
    );
    assert!((zeros.imu_acc_z.value - offset("IMU_AccZ")).abs() < 0.02);
    assert!((zeros.a_steer.value - offset("aSteer")).abs() < 0.02);
    // The applied drag coefficient, averaged over the same laps and segments.
    let table = sim::truth_table::read(&dir).unwrap();
    let c_x = table.column("c_x").unwrap();
    let truth = average_laps(&c_x, &averaging.ranges);
    assert_eq!(truth.len(), lap.len());
    let dt = 0.01;
    let (mut x, mut y_id, mut y_truth) = (Vec::new(), Vec::new(), Vec::new());
    for s in id.samples.iter().filter(|s| s.aim_segment) {
        x.push(s.lean_deg.to_radians());
        y_id.push(s.c_force[0]);
        y_truth.push(truth[(s.t / dt).round() as usize]);
    }
    let fi = fit::fit(Form::ExpPair, &x, &y_id).unwrap();
    let ft = fit::fit(Form::ExpPair, &x, &y_truth).unwrap();
    let (c_id, c_truth) = (
        Form::ExpPair.eval(&fi.coefficients, 0.0),
        Form::ExpPair.eval(&ft.coefficients, 0.0),
    );
    eprintln!(
        "B.1 at zero lean over {} samples of {} averaged laps: identified {c_id:.4}, truth {c_truth:.4} ({:+.2} %)",
        x.len(),
        averaging.laps_used.len(),
        100.0 * (c_id / c_truth - 1.0)
    );
    assert!(
        (c_id / c_truth - 1.0).abs() < 0.03,
        "c_D(0) {c_id} against {c_truth}"
    );
    // The other five curves against the truth fitted the same way.
    let seg: Vec<&identify::AimSample> = id.samples.iter().filter(|s| s.aim_segment).collect();
    for (q, name, form, moment) in [
        (1, "c_y", Form::ExpPair, false),
        // B.3 degenerates on this nearly constant lift: compare quadratics.
        (2, "c_z", Form::Poly(2), false),
        (0, "c_mx", Form::Poly(3), true),
        (1, "c_my", Form::Poly(3), true),
        (2, "c_mz", Form::Poly(1), true),
    ] {
        let tr = average_laps(&table.column(name).unwrap(), &averaging.ranges);
        let yi: Vec<f64> = seg
            .iter()
            .map(|s| if moment { s.c_moment[q] } else { s.c_force[q] })
            .collect();
        let yt: Vec<f64> = seg
            .iter()
            .map(|s| tr[(s.t / dt).round() as usize])
            .collect();
        // Tolerances from the spread over seeds 1-4 (4 laps, representative
        // lap, shipped sensors, the aSteer and IMU_AccZ zeros estimated;
        // largest difference of the curves over -0.8..0.8 rad): lift
        // 0.014-0.029, roll 0.0044-0.0081, pitch 0.0016-0.0174, yaw
        // 0.0034-0.0073, against
        // applied curves of 0.05-0.10, 0.008, 0.014-0.020 and 0.004, and
        // 95 % bands of the identified curves of +-0.004, 0.0006, 0.002 and
        // 0.001: the errors are systematic, up to 14 times the bands (the
        // sideslip closure alone costs 0.015, 0.006, 0.0024 and 0.0024 at
        // large lean: example sideslip_cost). The side force is assumed
        // zero (the sideslip is solved for it), so c_y is recorded, not
        // asserted.
        // A fit that fails is a failure of the check, not a skipped one
        // (c_y is zero by construction: its fit may be degenerate).
        let worst = compare(name, form, &x, &yi, &yt);
        let tolerance = match name {
            "c_z" => Some(0.035),
            "c_mx" => Some(0.012),
            "c_my" => Some(0.022),
            "c_mz" => Some(0.010),
            _ => None,
        };
        if let Some(tol) = tolerance {
            let worst = worst.unwrap_or_else(|| panic!("{name}: a fit failed"));
            assert!(worst < tol, "{name} off by {worst} (tolerance {tol})");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// On a circuit that is not level (Sepang with +-5 m of elevation, three
/// crests and dips per lap, grades up to 1.7 %; exact sensors) the
/// identification needs no road grade: the preparation works in the road's
/// own frame, where the accelerometer's specific force carries gravity's
/// share along the slope. The upright drag comes out as on the level road
/// (+1.2 %), and the accelerometer zero, which crests and dips on the
/// straights would bias, is not estimated, with the reason.
#[test]
fn a_hilly_circuit_identifies_like_a_level_one() {
    let mut applied = Vec::new();
    let (race, rec, tel, dir) = simulated("hills", 2, 1, false, 5.0, &mut |s| {
        let a = s.loads.aero;
        applied.push((s.time, -a.force_p.x / a.q_dyn));
    });
    let alt = tel.column("GPS_Altitude").unwrap();
    let rise = alt.iter().fold(f64::NEG_INFINITY, |m, &h| m.max(h))
        - alt.iter().fold(f64::INFINITY, |m, &h| m.min(h));
    assert!(rise > 9.0, "the race climbs and descends ({rise} m)");
    let id = identify::identify(&tel, &race.bike, &rec.setup, &rec.driveline).unwrap();
    let why = id
        .sensor_zeros
        .imu_acc_z
        .not_estimated
        .clone()
        .unwrap_or_default();
    assert!(why.contains("not level"), "{:?}", id.sensor_zeros);
    let times: Vec<f64> = applied.iter().map(|x| x.0).collect();
    let (got, want, n) = upright_drag(&id, &times, &|i| applied[i].1);
    eprintln!(
        "upright drag on the hilly Sepang over {n} samples: identified {got:.4}, applied {want:.4}"
    );
    assert!(n > 500, "{n} upright samples");
    assert!((got / want - 1.0).abs() < 0.02, "c_D {got} against {want}");
    let _ = std::fs::remove_dir_all(&dir);
}
