//! The report of a finished identification as a user gets it: every figure
//! as SVG and as a PNG of 1.5 times its size, the coefficient table, the
//! per-sample CSV and index.html; a second report into the same directory
//! is refused (nothing is overwritten).

use identify::prep::REQUIRED;
use identify::representative::representative_lap;
use telemetry::{ChannelMap, read_csv};

#[test]
fn report_writes_every_figure_as_svg_and_png_and_never_overwrites() {
    let race = crate::race::sepang();
    let dir = race.dir.join("report");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(race.dir.join("telemetry.csv")).unwrap();
    let tel = read_csv(&text, "telemetry.csv", &ChannelMap::default(), &REQUIRED).unwrap();
    let (lap, averaging) = representative_lap(&tel).unwrap();
    let id = identify::identify(&lap, &race.bike, &race.rec.setup, &race.rec.driveline).unwrap();
    let report = dir.join("aim");
    report::write_report(
        &id,
        &averaging,
        &report,
        "telemetry.csv",
        &[],
        &serde_json::Value::Null,
    )
    .unwrap();
    let mut figures = 0;
    for entry in std::fs::read_dir(&report).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "svg") {
            figures += 1;
            let svg = std::fs::read_to_string(&path).unwrap();
            let width: f64 = svg
                .split("width=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap()
                .parse()
                .unwrap();
            let png = std::fs::File::open(path.with_extension("png")).unwrap();
            let info = png::Decoder::new(std::io::BufReader::new(png))
                .read_info()
                .unwrap();
            assert_eq!(
                info.info().width,
                (width * 1.5).ceil() as u32,
                "{}",
                path.display()
            );
        }
    }
    assert!(figures >= 10, "{figures} figures");
    // Both bands of every determined fit are in coefficients.json and the
    // figures; the race's residuals are correlated over many samples, so
    // the band that takes it in is the wider one (B.1 mid-range, near zero
    // lean: more than twice).
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(report.join("coefficients.json")).unwrap()).unwrap();
    let b1 = json["fits"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["equation"] == "B.1")
        .unwrap();
    let half = |band: &serde_json::Value| {
        let rows = band.as_array().unwrap();
        let mid = &rows[rows.len() / 2];
        0.5 * (mid[3].as_f64().unwrap() - mid[1].as_f64().unwrap())
    };
    assert_eq!(b1["band_correlated"].as_array().unwrap().len(), 41);
    assert!(
        b1["correlation_lags"].as_u64().unwrap() > 10,
        "{}",
        b1["correlation_lags"]
    );
    assert!(half(&b1["band_correlated"]) > 2.0 * half(&b1["band"]));
    let svg = std::fs::read_to_string(report.join("coefficient_c_D.svg")).unwrap();
    assert!(svg.contains("correlated residuals") && svg.contains("independent residuals"));
    for name in ["coefficients.json", "aim.csv", "index.html"] {
        assert!(report.join(name).is_file(), "{name}");
    }
    // An identification with no sample in the final AIM segment is no
    // result: the library says why (the command refuses on it, below).
    assert!(id.problems().is_empty(), "{:?}", id.problems());
    let mut slow_lap = lap.clone();
    for (name, c) in slow_lap.names.iter().zip(&mut slow_lap.columns) {
        if matches!(name.as_str(), "vWhF" | "vWhR" | "cWheelFn" | "cWheelRn") {
            c.iter_mut().for_each(|x| *x *= 0.3);
        }
    }
    let slow_id =
        identify::identify(&slow_lap, &race.bike, &race.rec.setup, &race.rec.driveline).unwrap();
    // Wheel speeds a third of what the lean and yaw rate need: the first
    // pass's loads run away (~1 MN) and are capped, and said so; the
    // race's own lap has none.
    assert!(id.capped_loads.is_empty(), "{:?}", id.capped_loads);
    assert!(!slow_id.capped_loads.is_empty());
    assert!(
        slow_id.problems()[0].starts_with("no sample lies in the final AIM segment"),
        "{:?}",
        slow_id.problems()
    );
    // Nothing is overwritten: a second report into the same directory is refused.
    assert!(
        report::write_report(&id, &averaging, &report, "t", &[], &serde_json::Value::Null).is_err()
    );
    // A race whose wheel speeds never reach the final AIM segment (both at
    // 0.3 times, below 30 m/s everywhere): `identify` refuses and writes
    // nothing; with --force it writes the report with the reason on top.
    let lines: Vec<&str> = text.lines().collect();
    let names: Vec<&str> = lines[0].split(',').collect();
    let speeds: Vec<usize> = ["vWhF", "vWhR"]
        .iter()
        .map(|n| names.iter().position(|c| c == n).unwrap())
        .collect();
    let slow: Vec<String> = lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            if i < 2 {
                return l.to_string();
            }
            let mut f: Vec<String> = l.split(',').map(str::to_string).collect();
            for &k in &speeds {
                f[k] = (f[k].parse::<f64>().unwrap() * 0.3).to_string();
            }
            f.join(",")
        })
        .collect();
    let slow_file = dir.join("slow.csv");
    std::fs::write(&slow_file, slow.join("\n")).unwrap();
    let out = dir.join("slow-aim");
    let args = [
        "identify",
        slow_file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    // The gates see it first: wheel speeds 0.3 times the GPS speed.
    let (ok, _, err) = crate::cli::bike_aim(&args, "");
    let err = err.replace("\n  | ", " ");
    assert!(
        !ok && err.contains("vWhF: reads 0.29") && err.contains("nothing written"),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written");
    let leftovers = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .contains("partial")
        })
        .count();
    assert_eq!(leftovers, 0, "no partial directory is left");
    let mut forced = args.to_vec();
    forced.push("--force");
    let (ok, stdout, err) = crate::cli::bike_aim(&forced, "");
    assert!(ok, "{err}");
    assert!(
        stdout.contains("WARNING (--force): implausible: vWhF")
            && stdout.contains("WARNING (--force): no sample lies"),
        "{stdout}"
    );
    let json = std::fs::read_to_string(out.join("coefficients.json")).unwrap();
    assert!(
        json.contains("no sample lies in the final AIM segment"),
        "{json}"
    );
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("Warning: no sample lies"));
    let _ = std::fs::remove_dir_all(&dir);
}
