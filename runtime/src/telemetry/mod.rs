//! Race telemetry: the channels of thesis Table 5.1 (plus GPS and IMU), and
//! their CSV form as logger exports write it (a names row and a units row),
//! with an import that validates and converts (the seam between the
//! simulator and the identification).

pub mod channels;
mod table;

pub use table::{ChannelMap, Telemetry, TelemetryError, read_csv};
