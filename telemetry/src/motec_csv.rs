//! Writing MoTeC i2's CSV export layout: the key/value preamble (Format,
//! Venue, Vehicle, Driver, Device, Comment, Log Date, Log Time, Sample
//! Rate, Duration, Range, Beacon Markers), two empty rows, the names row,
//! the units row, two empty rows and the samples, every field quoted as i2
//! writes them. Values keep every digit (shortest round trip), so the file
//! reads back to the same numbers.

use std::io::Write;

use crate::table::Telemetry;
use crate::timebase::median;

/// The session of a MoTeC CSV export's preamble.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Session {
    /// Venue (circuit).
    pub venue: String,
    /// Vehicle.
    pub vehicle: String,
    /// Driver or rider.
    pub driver: String,
    /// Device that logged it.
    pub device: String,
    /// Free comment.
    pub comment: String,
    /// Date, `dd/mm/yyyy`.
    pub date: String,
    /// Time of day, `hh:mm:ss`.
    pub time: String,
}

/// Writes `tel` (with its `Time` channel) as a MoTeC CSV export with the
/// lap `beacons` (s).
pub fn write_motec_csv<W: Write>(
    w: W,
    tel: &Telemetry,
    session: &Session,
    beacons: &[f64],
) -> std::io::Result<()> {
    let mut wr = csv::WriterBuilder::new()
        .flexible(true)
        .quote_style(csv::QuoteStyle::Always)
        .from_writer(w);
    let t = tel.column("Time").unwrap_or(&[]);
    let steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let rate = median(&steps).map_or(0.0, |s| 1.0 / s);
    let duration = t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
    let rows: [Vec<String>; 11] = [
        vec!["Format".into(), "MoTeC CSV File".into()],
        vec!["Venue".into(), session.venue.clone()],
        vec!["Vehicle".into(), session.vehicle.clone()],
        vec!["Driver".into(), session.driver.clone()],
        vec!["Device".into(), session.device.clone()],
        vec!["Comment".into(), session.comment.clone()],
        vec!["Log Date".into(), session.date.clone()],
        vec!["Log Time".into(), session.time.clone()],
        vec!["Sample Rate".into(), format!("{rate:.3}"), "Hz".into()],
        vec!["Duration".into(), format!("{duration:.3}"), "s".into()],
        vec!["Range".into(), "entire outing".into()],
    ];
    for r in &rows {
        wr.write_record(r)?;
    }
    let mut markers = vec!["Beacon Markers".to_string()];
    markers.extend(beacons.iter().map(|b| format!("{b}")));
    wr.write_record(&markers)?;
    for _ in 0..2 {
        wr.write_record([""])?;
    }
    wr.write_record(&tel.names)?;
    wr.write_record(&tel.units)?;
    for _ in 0..2 {
        wr.write_record([""])?;
    }
    let mut row = Vec::with_capacity(tel.names.len());
    for i in 0..tel.len() {
        row.clear();
        row.extend(tel.columns.iter().map(|c| format!("{}", c[i])));
        wr.write_record(&row)?;
    }
    wr.flush()
}
