//! The plausibility gates on a simulated race as a team's logger would get
//! it wrong: every case of issue 12's "Why" list gives its named error
//! (wheel speed in m/s under km/h, lean in radians, a lap counter stepping
//! every 100 rows, placeholders for missing channels) and so does each
//! other wrong unit a gate looks for; the clean race passes them all; and
//! `identify` refuses such a file, or with --force reports it at the top.

use telemetry::Telemetry;
use telemetry::gates::{Severity, check};

fn race() -> Telemetry {
    crate::race::telemetry(&[])
}

fn with(tel: &Telemetry, name: &str, f: impl Fn(usize, f64) -> f64) -> Telemetry {
    let mut t = tel.clone();
    let k = t.names.iter().position(|n| n == name).unwrap();
    for (i, x) in t.columns[k].iter_mut().enumerate() {
        *x = f(i, *x);
    }
    t
}

/// The only error of `tel` is on `channel` and says `want`.
fn only_error(tel: &Telemetry, channel: &str, want: &str) {
    let errors: Vec<_> = check(tel)
        .into_iter()
        .filter(|f| f.severity == Severity::Error)
        .collect();
    assert!(
        errors.len() == 1 && errors[0].channel == channel && errors[0].message.contains(want),
        "{channel}: {errors:?}"
    );
}

#[test]
fn each_wrong_file_gets_its_named_gate_and_the_race_none() {
    let tel = race();
    assert_eq!(check(&tel), vec![], "the simulated race passes every gate");
    only_error(
        &with(&tel, "vWhF", |_, v| v / 3.6),
        "vWhF",
        "m/s under a km/h unit?",
    );
    only_error(
        &with(&tel, "vWhR", |_, v| v / 1.609_344),
        "vWhR",
        "mph under a km/h unit?",
    );
    only_error(
        &with(&tel, "aLean", |_, v| v.to_radians()),
        "aLean",
        "radians under a deg unit?",
    );
    only_error(
        &with(&tel, "cWheelFn", |_, n| n * 60.0),
        "cWheelFn",
        "rolling radius",
    );
    only_error(
        &with(&tel, "IMU_AccZ", |_, a| a / 9.80665),
        "IMU_AccZ",
        "G under an m/s^2 unit?",
    );
    only_error(
        &with(&tel, "IMU_RateZ", |_, r| r.to_radians()),
        "IMU_RateZ",
        "rad/s under a deg/s unit?",
    );
    only_error(
        &with(&tel, "NLap", |i, _| (1 + i / 100) as f64),
        "NLap",
        "steps every 1.00 s (100 rows",
    );
    // Placeholders for channels a logger lacks: errors; a constant steering
    // angle (no sensor) only a warning.
    let placeholders = with(&with(&tel, "xSuspF", |_, _| 0.0), "aSteer", |_, _| 0.0);
    let found = check(&placeholders);
    assert_eq!(found.len(), 2, "{found:?}");
    assert_eq!(
        (found[0].severity, found[0].channel.as_str()),
        (Severity::Error, "xSuspF")
    );
    assert!(
        found[0]
            .message
            .contains("constant at 0 mm over the whole file")
    );
    assert_eq!(
        (found[1].severity, found[1].channel.as_str()),
        (Severity::Warning, "aSteer")
    );
}

/// The gates hold at the log rates a team may have: the race thinned to
/// 10 Hz passes, and its wrong wheel-speed unit is still caught.
#[test]
fn the_gates_read_a_10_hz_log_as_a_100_hz_one() {
    let tel = race();
    let mut thin = tel.clone();
    for c in &mut thin.columns {
        *c = c.iter().step_by(10).copied().collect();
    }
    assert_eq!(check(&thin), vec![]);
    only_error(
        &with(&thin, "vWhF", |_, v| v / 3.6),
        "vWhF",
        "m/s under a km/h unit?",
    );
    only_error(
        &with(&thin, "NLap", |i, _| (1 + i / 10) as f64),
        "NLap",
        "steps every 1.00 s (10 rows",
    );
}

#[test]
fn identify_refuses_an_implausible_file_and_force_reports_it() {
    let race = crate::race::sepang();
    let dir = race.dir.join("gates");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(race.dir.join("telemetry.csv")).unwrap();
    // Lean in radians under its deg unit.
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head.iter().position(|n| *n == "aLean").unwrap();
    let mut out = format!("{}\n{}\n", head.join(","), lines.next().unwrap());
    for l in lines {
        let mut f: Vec<String> = l.split(',').map(String::from).collect();
        f[k] = f[k].parse::<f64>().unwrap().to_radians().to_string();
        out.push_str(&f.join(","));
        out.push('\n');
    }
    let file = dir.join("radians.csv");
    std::fs::write(&file, out).unwrap();
    let report = dir.join("aim");
    let args = [
        "identify",
        file.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
    ];
    let (ok, _, err) = crate::cli::bike_aim(&args, "");
    let err = err.replace("\n  | ", " ");
    assert!(
        !ok && err.contains("implausible telemetry") && err.contains("radians under a deg unit?"),
        "{err}"
    );
    assert!(!report.exists());
    let (ok, stdout, err) = crate::cli::bike_aim(&[&args[..], &["--force"]].concat(), "");
    assert!(ok, "{err}");
    assert!(
        stdout.contains("WARNING (--force): implausible: aLean: reaches"),
        "{stdout}"
    );
    let json = std::fs::read_to_string(report.join("coefficients.json")).unwrap();
    assert!(
        json.contains("implausible: aLean"),
        "coefficients.json carries it"
    );
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(html.contains("implausible: aLean"), "index.html carries it");
}
