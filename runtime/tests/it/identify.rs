//! The identification chain on simulator telemetry with the sensors exact
//! (noise, quantisation and offsets off), so that what is measured is the
//! data preparation and the model algebra: the prepared states against the
//! simulator's true ones, and the identified drag against the applied one.

use model_spec::paramfile::ParamFile;
use runtime::bike::FORCES_FILE;
use runtime::gps::Reference;
use runtime::identify;
use runtime::logger::LoggerSetup;
use runtime::prep::{self, REQUIRED};
use runtime::race::Settings;
use runtime::race::output::Recorder;
use runtime::race::setup::Race;
use runtime::telemetry::{ChannelMap, read_csv};

#[test]
fn prepared_states_and_identified_drag_follow_the_truth() {
    let dir = std::env::temp_dir().join(format!("bike-aim-id-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut race = Race::new("Sepang", 2).expect("race setup");
    let f = ParamFile::parse(FORCES_FILE, "forces").unwrap();
    let gps = Reference {
        lat: 2.76,
        lon: 101.74,
        alt: 20.0,
    };
    let setup = LoggerSetup::from_file(&f, &race.bike.model, gps).unwrap();
    let driveline = race.rider.driveline.clone();
    let mut rec = Recorder::create(
        &dir,
        setup.clone(),
        driveline.clone(),
        race.bike.model.clone(),
        2,
    )
    .unwrap();
    rec.sensors = false;
    let mut truth = Vec::new();
    race.run(
        1,
        &Settings::default(),
        &mut |s| {
            rec.record(s).unwrap();
            let a = s.loads.aero;
            truth.push((s.time, *s.state, s.zdot, -a.force_p.x / a.q_dyn));
        },
        &mut |_| {},
    )
    .expect("the lap completes");
    rec.finish().unwrap();
    let text = std::fs::read_to_string(dir.join("telemetry.csv")).unwrap();
    let tel = read_csv(&text, "telemetry.csv", &ChannelMap::default(), &REQUIRED).unwrap();
    let prepared = prep::prepare(&tel, &race.bike.model, &setup, &driveline).unwrap();
    assert_eq!(prepared.len(), truth.len(), "nothing is dropped");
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
    let (mut got, mut want, mut n) = (0.0, 0.0, 0);
    for s in id
        .samples
        .iter()
        .filter(|s| s.aim_segment && s.lean_deg.abs() < 10.0)
    {
        let i = truth
            .binary_search_by(|x| x.0.total_cmp(&s.t))
            .unwrap_or_else(|i| i.min(truth.len() - 1));
        got += s.c_force[0];
        want += truth[i].3;
        n += 1;
    }
    let (got, want) = (got / n as f64, want / n as f64);
    eprintln!("upright drag over {n} samples: identified {got:.4}, applied {want:.4}");
    assert!(n > 500, "{n} upright samples in the AIM segment");
    assert!(
        (got / want - 1.0).abs() < 0.2,
        "identified c_D {got} against {want}"
    );
    assert_eq!(id.fits.len(), 7, "six Appendix B curves and Eq. 6.1");
    let _ = std::fs::remove_dir_all(&dir);
}
