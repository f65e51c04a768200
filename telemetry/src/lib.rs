//! # telemetry
//!
//! Race telemetry, the only seam between the simulator and the
//! identification: the channels of thesis Table 5.1 (plus GPS and IMU,
//! [`channels`]), the logger's constants ([`logger`]), local metres <->
//! GPS ([`gps`]), the text of an export in any of its encodings ([`text`]),
//! and the files loggers write: bike-aim's CSV, MoTeC i2 and AiM CSV
//! exports, RaceChrono CSV v3 (`layout`, `text_import`) and MoTeC `.ld`
//! with its `.ldx` ([`ld`]), detected from the file ([`import()`]) and put
//! on one time base ([`timebase`]).
#![warn(missing_docs)]

pub mod channels;
mod dialect;
pub mod gates;
pub mod gps;
pub mod gps_track;
mod import;
pub mod inventory;
mod layout;
pub mod ld;
pub mod logger;
pub mod motec_csv;
mod table;
pub mod text;
mod text_import;
pub mod timebase;

pub use import::{Import, import};
pub use layout::Format;
pub use table::{ChannelMap, Telemetry, TelemetryError};

/// Reads telemetry text of any text format (see [`import()`]) and returns
/// only the telemetry.
pub fn read_csv(
    text: &str,
    file: &str,
    map: &ChannelMap,
    required: &[&str],
) -> Result<Telemetry, TelemetryError> {
    text_import::import_text(text, file, map, required).map(|i| i.telemetry)
}
