//! The report of a finished identification as a user gets it: every figure
//! as SVG and as a PNG of 1.5 times its size, the coefficient table, the
//! per-sample CSV and index.html; a second report into the same directory
//! is refused (nothing is overwritten).

use identify::prep::REQUIRED;
use identify::representative::representative_lap;
use sim::race::output::{Logging, record_race};
use sim::race::setup::Race;
use telemetry::gps::Reference;
use telemetry::{ChannelMap, read_csv};

#[test]
fn report_writes_every_figure_as_svg_and_png_and_never_overwrites() {
    let dir = std::env::temp_dir().join(format!("bike-aim-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut race = Race::new("Sepang", 2).expect("race setup");
    let gps = Reference {
        lat: 2.76,
        lon: 101.74,
        alt: 20.0,
    };
    let logging = Logging {
        gps,
        seed: 2,
        sensors: true,
    };
    let rec = record_race(&mut race, 3, &dir, &logging, &mut |_| {}, &mut |_| {}).unwrap();
    assert!(rec.result.is_ok(), "{:?}", rec.result);
    let text = std::fs::read_to_string(dir.join("telemetry.csv")).unwrap();
    let tel = read_csv(&text, "telemetry.csv", &ChannelMap::default(), &REQUIRED).unwrap();
    let (lap, averaging) = representative_lap(&tel).unwrap();
    let id = identify::identify(&lap, &race.bike, &rec.setup, &rec.driveline).unwrap();
    let report = dir.join("aim");
    report::write_report(&id, &averaging, &report, "telemetry.csv").unwrap();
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
    for name in ["coefficients.json", "aim.csv", "index.html"] {
        assert!(report.join(name).is_file(), "{name}");
    }
    // Nothing is overwritten: a second report into the same directory is refused.
    assert!(report::write_report(&id, &averaging, &report, "t").is_err());
    let _ = std::fs::remove_dir_all(&dir);
}
