//! The rider's and the sensor model's tunables come from their shipped
//! files, with units and sources, and a bad file is a clear error.

use model_spec::paramfile::ParamFile;
use sim::race::rider::{RIDER_FILE, RiderStyle};
use sim::sensor_model::{SENSORS_FILE, SensorFileError, SensorModel};

#[test]
fn the_rider_is_the_shipped_file() {
    let f = ParamFile::parse(RIDER_FILE, "racebike-rider.toml").unwrap();
    let style = RiderStyle::from_file(&f).unwrap();
    assert_eq!(style, RiderStyle::default());
    assert_eq!(style.pace, 0.97);
    assert_eq!(style.lateral_cap, 11.0);
    assert_eq!(style.upshift_rev_share, 0.96);
    // A missing tunable names itself and its unit.
    let cut: String = RIDER_FILE
        .lines()
        .filter(|l| !l.starts_with("rider_lateral_reserve"))
        .collect::<Vec<_>>()
        .join("\n");
    let f = ParamFile::parse(&cut, "r.toml").unwrap();
    let e = RiderStyle::from_file(&f).unwrap_err().render_plain();
    assert!(
        e.contains("missing parameter `rider_lateral_reserve` [1]"),
        "{e}"
    );
    // A wrong unit names file, line and column.
    let bad = RIDER_FILE.replace("\"0.3 s\"", "\"0.3 m\"");
    let f = ParamFile::parse(&bad, "r.toml").unwrap();
    let e = RiderStyle::from_file(&f).unwrap_err().render_plain();
    assert!(e.contains("`rider_preview` is in m but needs s"), "{e}");
    assert!(e.contains("r.toml:"), "{e}");
    // A count must be a whole number.
    let bad = RIDER_FILE.replace("value = \"4\"", "value = \"4.5\"");
    let f = ParamFile::parse(&bad, "r.toml").unwrap();
    let e = RiderStyle::from_file(&f).unwrap_err().render_plain();
    assert!(
        e.contains("`rider_schedule_points` must be a whole number of at least 1, is 4.5"),
        "{e}"
    );
}

#[test]
fn the_sensor_model_is_the_shipped_file_and_checks_units() {
    let m = SensorModel::default();
    assert_eq!(m.iter().count(), 22);
    let s = m.get("xSuspF").unwrap();
    assert_eq!((s.noise, s.step, s.offset_sd), (0.2, 0.1, 0.05));
    assert!(m.get("Time").is_none() && m.get("TPMS_FrontPres").is_none());
    let unit = SENSORS_FILE.replacen("unit = \"km/h\"", "unit = \"m/s\"", 1);
    match SensorModel::from_toml(&unit, "s.toml").unwrap_err() {
        SensorFileError::Unit {
            channel, expected, ..
        } => {
            assert_eq!((channel.as_str(), expected), ("vWhF", "km/h"))
        }
        e => panic!("{e}"),
    }
    let unknown = format!(
        "{SENSORS_FILE}\n[channel.vWheel]\nunit = \"km/h\"\nnoise = 0.1\nstep = 0.01\noffset_sd = 0.0\nsource = \"typo\"\n"
    );
    let e = SensorModel::from_toml(&unknown, "s.toml")
        .unwrap_err()
        .to_string();
    assert_eq!(e, "s.toml: [channel.vWheel]: no such telemetry channel");
    let negative = SENSORS_FILE.replacen("noise = 0.1\n", "noise = -0.1\n", 1);
    let e = SensorModel::from_toml(&negative, "s.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("noise must be finite and >= 0, is -0.1"), "{e}");
    let e = SensorModel::from_toml("[channel.vWhF]\nunit = 3\n", "s.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("s.toml") && e.contains("line 2"), "{e}");
}
