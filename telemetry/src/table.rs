//! Telemetry as a table of channels: writing logger-style CSV (names row,
//! units row) and reading it back with validation that names the channel,
//! the line and the problem. Nothing is dropped silently: a bad value stops
//! the import with its position.

use std::collections::BTreeMap;
use std::io::Write;

use thiserror::Error;

use super::channels;

/// Channels with units and values (one column per channel).
#[derive(Clone, Debug, PartialEq)]
pub struct Telemetry {
    /// Channel names.
    pub names: Vec<String>,
    /// Their units.
    pub units: Vec<String>,
    /// Values, one vector per channel, all of the same length.
    pub columns: Vec<Vec<f64>>,
}

/// Why telemetry cannot be imported.
#[derive(Debug, Error, PartialEq)]
pub enum TelemetryError {
    /// Required channels that the file does not have.
    #[error("{file}: missing channel{} {}", if missing.len() == 1 { "" } else { "s" }, missing.join(", "))]
    MissingChannel {
        /// File.
        file: String,
        /// Channels (as mapped names, with the canonical name when they differ).
        missing: Vec<String>,
        /// The same channels under their bike-aim names.
        channels: Vec<String>,
    },
    /// A channel's column appears twice in the header (which one is meant?).
    #[error("{file}:1: column `{name}` appears twice (columns {first} and {second})")]
    DuplicateColumn {
        /// File.
        file: String,
        /// The column name.
        name: String,
        /// Its first column (1-based).
        first: usize,
        /// Its second column.
        second: usize,
    },
    /// A row with the wrong number of fields.
    #[error("{file}:{line}: {found} fields, the header has {expected}")]
    RowLength {
        /// File.
        file: String,
        /// Line.
        line: u64,
        /// Fields found.
        found: usize,
        /// Fields expected.
        expected: usize,
    },
    /// A unit that cannot be converted to the channel's unit.
    #[error(
        "{file}:{line}: column {column}, channel {channel}: unit `{found}` cannot be converted to `{expected}`"
    )]
    Unit {
        /// File.
        file: String,
        /// Line of the units row.
        line: u64,
        /// Column (1-based).
        column: usize,
        /// Channel.
        channel: String,
        /// Unit in the file.
        found: String,
        /// Unit of the channel.
        expected: String,
    },
    /// A value that is not a number or not finite.
    #[error("{file}:{line}: channel {channel}: `{text}` is {}", if *not_a_number { "not a number" } else { "not finite" })]
    BadValue {
        /// File.
        file: String,
        /// Line.
        line: u64,
        /// Channel.
        channel: String,
        /// The text.
        text: String,
        /// Unreadable (true) or NaN/infinite (false).
        not_a_number: bool,
    },
    /// Time that does not increase.
    #[error("{file}:{line}: channel Time: {t} s {} the previous {t_prev} s", if t == t_prev { "duplicates" } else { "goes back before" })]
    Time {
        /// File.
        file: String,
        /// Line.
        line: u64,
        /// This time.
        t: f64,
        /// The previous time.
        t_prev: f64,
    },
    /// A gap in the time base.
    #[error("{file}:{line}: channel Time: gap of {dt} s after {t_prev} s (sampling step {step} s)")]
    Gap {
        /// File.
        file: String,
        /// Line.
        line: u64,
        /// The gap.
        dt: f64,
        /// Time before the gap.
        t_prev: f64,
        /// Median sampling step.
        step: f64,
    },
    /// A value outside the channel's plausible range.
    #[error(
        "{file}:{line}: channel {channel}: {value} {unit} is outside the plausible range {min} .. {max} {unit}"
    )]
    OutOfRange {
        /// File.
        file: String,
        /// Line.
        line: u64,
        /// Channel.
        channel: String,
        /// Value (channel unit).
        value: f64,
        /// Unit.
        unit: String,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// A channel of a binary log that cannot be used.
    #[error("{file}: channel {channel}: {message}")]
    LdChannel {
        /// File.
        file: String,
        /// The channel's name in the file.
        channel: String,
        /// What is wrong, with the sample.
        message: String,
    },
    /// The file is not CSV, or the channel map is not valid TOML.
    #[error("{file}: {message}")]
    Format {
        /// File.
        file: String,
        /// What is wrong.
        message: String,
    },
}

/// Maps the channel names bike-aim uses to the column names of a logger
/// export, so other naming schemes work without code changes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChannelMap {
    map: BTreeMap<String, String>,
}

impl ChannelMap {
    /// Reads `[channels]` entries `bike_aim_name = "column name"` from TOML.
    pub fn from_toml(text: &str, file: &str) -> Result<ChannelMap, TelemetryError> {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            channels: BTreeMap<String, String>,
        }
        let raw: Raw = toml::from_str(text).map_err(|e| TelemetryError::Format {
            file: file.into(),
            message: e.to_string(),
        })?;
        if let Some(bad) = raw.channels.keys().find(|k| channels::find(k).is_none()) {
            return Err(TelemetryError::Format {
                file: file.into(),
                message: format!("`{bad}` is not a bike-aim channel"),
            });
        }
        Ok(ChannelMap { map: raw.channels })
    }

    /// True when it maps nothing (every channel under its own name).
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }

    /// RaceChrono's own channel names (its CSV v3 names are the app's,
    /// not the user's): time, lap, GPS, its lean estimate, engine speed and
    /// throttle. Its accelerations are the phone's or the computed ones,
    /// not a chassis IMU's, so they are not mapped.
    pub fn racechrono() -> ChannelMap {
        let pairs = [
            ("Time", "timestamp"),
            ("NLap", "lap_number"),
            ("GPS_Latitude", "latitude"),
            ("GPS_Longitude", "longitude"),
            ("GPS_Altitude", "altitude"),
            ("aLean", "lean_angle"),
            ("nEngine720", "rpm"),
            ("rThrottle1", "throttle_pos"),
        ];
        ChannelMap {
            map: pairs
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
        }
    }

    /// The column name of channel `name`.
    pub fn column<'a>(&'a self, name: &'a str) -> &'a str {
        self.map.get(name).map_or(name, |s| s.as_str())
    }
}

impl Telemetry {
    /// The values of channel `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.len())
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The times at which the lap counter `NLap` steps (the lap beacons),
    /// empty without a lap counter.
    pub fn lap_beacons(&self) -> Vec<f64> {
        let (Some(t), Some(lap)) = (self.column("Time"), self.column("NLap")) else {
            return Vec::new();
        };
        crate::timebase::lap_steps(t, lap)
    }

    /// Writes logger-style CSV: a names row, a units row, then the samples.
    pub fn write_csv<W: Write>(&self, w: W) -> std::io::Result<()> {
        let mut wr = csv::Writer::from_writer(w);
        wr.write_record(&self.names)?;
        wr.write_record(&self.units)?;
        let mut row = Vec::with_capacity(self.names.len());
        for i in 0..self.len() {
            row.clear();
            row.extend(self.columns.iter().map(|c| format!("{}", c[i])));
            wr.write_record(&row)?;
        }
        wr.flush()
    }
}
