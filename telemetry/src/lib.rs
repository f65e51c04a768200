//! # telemetry
//!
//! Race telemetry, the only seam between the simulator and the
//! identification: the channels of thesis Table 5.1 (plus GPS and IMU,
//! [`channels`]), the logger's constants ([`logger`]), local metres <->
//! GPS ([`gps`]), the text of an export in any of its encodings ([`text`]),
//! and the CSV form as logger exports write it (a names row and a units
//! row, `,` `;` or tab delimited, decimal points or commas) with an import
//! that validates and converts.
#![warn(missing_docs)]

pub mod channels;
mod dialect;
pub mod gps;
pub mod inventory;
pub mod logger;
mod table;
pub mod text;

pub use table::{ChannelMap, Telemetry, TelemetryError, read_csv};
