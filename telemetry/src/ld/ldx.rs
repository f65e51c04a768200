//! The `.ldx` beside a `.ld`: MoTeC i2's XML of lap beacons (`Marker`
//! elements of the `Beacons` marker group, `Time` in microseconds) and
//! session details. Read for the lap counter of a log that has none;
//! written beside a simulated race's `.ld` so i2 shows its laps.

use std::fmt::Write as _;

use quick_xml::events::Event;
use quick_xml::{Reader, XmlVersion};

use crate::table::TelemetryError;

/// The beacon times (s, increasing) of an `.ldx`'s text; `file` names it in
/// errors.
pub fn beacons(text: &str, file: &str) -> Result<Vec<f64>, TelemetryError> {
    let bad = |message: String| TelemetryError::Format {
        file: file.into(),
        message,
    };
    let mut reader = Reader::from_str(text);
    let mut in_beacons = false;
    let mut times = Vec::new();
    loop {
        let event = reader
            .read_event()
            .map_err(|e| bad(format!("at byte {}: {e}", reader.buffer_position())))?;
        match event {
            Event::Start(e) | Event::Empty(e) => {
                let attr = |key: &str| -> Option<String> {
                    e.attributes()
                        .flatten()
                        .find(|a| a.key.as_ref() == key)
                        .and_then(|a| {
                            a.normalized_value(XmlVersion::default())
                                .ok()
                                .map(|v| v.into_owned())
                        })
                };
                match e.local_name().as_ref() {
                    "MarkerGroup" => in_beacons = attr("Name").as_deref() == Some("Beacons"),
                    "Marker" if in_beacons => {
                        let t = attr("Time")
                            .ok_or_else(|| bad("a beacon Marker has no Time".into()))?;
                        let us: f64 = t
                            .trim()
                            .parse()
                            .map_err(|_| bad(format!("beacon Time `{t}` is not a number")))?;
                        times.push(us * 1e-6);
                    }
                    _ => {}
                }
            }
            Event::End(e) if e.local_name().as_ref() == "MarkerGroup" => in_beacons = false,
            Event::Eof => break,
            _ => {}
        }
    }
    times.sort_by(f64::total_cmp);
    Ok(times)
}

/// The `.ldx` text of a session with lap beacons at `times` (s).
pub fn write_beacons(times: &[f64]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<LDXFile Locale=\"English_United Kingdom.1252\" DefaultLocale=\"C\" Version=\"1.6\">\n <Layers>\n  <Layer>\n   <MarkerBlock>\n    <MarkerGroup Name=\"Beacons\" Index=\"3\">\n",
    );
    for (k, t) in times.iter().enumerate() {
        let _ = writeln!(
            s,
            "     <Marker Version=\"100\" ClassName=\"BCN\" Name=\"Manual.{}\" Flags=\"77\" Time=\"{:.2}\"/>",
            k + 1,
            t * 1e6
        );
    }
    let _ = write!(
        s,
        "    </MarkerGroup>\n   </MarkerBlock>\n   <RangeBlock/>\n  </Layer>\n  <Details>\n   <String Id=\"Total Laps\" Value=\"{}\"/>\n  </Details>\n </Layers>\n</LDXFile>\n",
        times.len() + 1
    );
    s
}
