//! Telemetry as a table of channels: writing logger-style CSV (names row,
//! units row) and reading it back with validation that names the channel,
//! the line and the problem. Nothing is dropped silently: a bad value stops
//! the import with its position.

use std::collections::BTreeMap;
use std::io::Write;

use thiserror::Error;

use super::channels::{self, Channel};
use super::dialect::{Dialect, LineCounter, field_text};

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

/// How the sample rows of one file are read: the required columns, their
/// channels and the row width.
struct Rows<'a> {
    file: &'a str,
    dialect: Dialect,
    required: &'a [&'a str],
    specs: &'a [&'a Channel],
    cols: &'a [usize],
    width: usize,
}

impl Rows<'_> {
    fn check_length(&self, rec: &csv::ByteRecord, line: u64) -> Result<(), TelemetryError> {
        if rec.len() != self.width {
            return Err(TelemetryError::RowLength {
                file: self.file.into(),
                line,
                found: rec.len(),
                expected: self.width,
            });
        }
        Ok(())
    }

    /// Appends one sample row's required values, converted and checked.
    fn push(
        &self,
        rec: &csv::ByteRecord,
        line: u64,
        affine: &[(f64, f64)],
        columns: &mut [Vec<f64>],
    ) -> Result<(), TelemetryError> {
        for (k, &i) in self.cols.iter().enumerate() {
            let bad = |not_a_number| TelemetryError::BadValue {
                file: self.file.into(),
                line,
                channel: self.required[k].into(),
                text: field_text(rec, i),
                not_a_number,
            };
            let v: f64 = self
                .dialect
                .number(rec.get(i).unwrap_or(b""))
                .ok_or_else(|| bad(true))?;
            if !v.is_finite() {
                return Err(bad(false));
            }
            let v = affine[k].0 * v + affine[k].1;
            let spec = self.specs[k];
            if !(spec.min..=spec.max).contains(&v) {
                return Err(TelemetryError::OutOfRange {
                    file: self.file.into(),
                    line,
                    channel: self.required[k].into(),
                    value: v,
                    unit: spec.unit.into(),
                    min: spec.min,
                    max: spec.max,
                });
            }
            columns[k].push(v);
        }
        Ok(())
    }

    /// The sample rows of `part`, whose first line is line `base` of the
    /// file: the required columns and the file line of each row.
    fn parse(
        &self,
        part: &str,
        base: u64,
        affine: &[(f64, f64)],
    ) -> Result<(Vec<Vec<f64>>, Vec<u64>), TelemetryError> {
        let mut rdr = self.dialect.reader(part);
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); self.cols.len()];
        let mut lines = Vec::new();
        let mut counter = LineCounter::new(part);
        for rec in rdr.byte_records() {
            let rec = rec.map_err(|e| TelemetryError::Format {
                file: self.file.into(),
                message: e.to_string(),
            })?;
            let line = base + counter.line_of(&rec) - 1;
            self.check_length(&rec, line)?;
            self.push(&rec, line, affine, &mut columns)?;
            lines.push(line);
        }
        Ok((columns, lines))
    }
}

/// Reads logger CSV: names row, optional units row, samples. Every channel
/// in `required` must be present (under its mapped name); values are
/// converted to the channel's unit and checked (finite, plausible, time
/// strictly increasing without gaps).
pub fn read_csv(
    text: &str,
    file: &str,
    map: &ChannelMap,
    required: &[&str],
) -> Result<Telemetry, TelemetryError> {
    // Byte records: only the required fields are checked as text and
    // trimmed (UTF-8 validation and trimming of every field of every row
    // was most of the read time of a race's 84 MB).
    let dialect = Dialect::detect(text);
    let mut rdr = dialect.reader(text);
    let mut records = rdr.byte_records();
    let fmt = |e: csv::Error| TelemetryError::Format {
        file: file.into(),
        message: e.to_string(),
    };
    let header: Vec<String> = match records.next() {
        Some(r) => {
            let r = r.map_err(fmt)?;
            (0..r.len()).map(|i| field_text(&r, i)).collect()
        }
        None => {
            return Err(TelemetryError::Format {
                file: file.into(),
                message: "empty file".into(),
            });
        }
    };
    let cols = column_indices(&header, map, required, file)?;
    let specs: Vec<&Channel> = required
        .iter()
        .map(|n| channels::find(n).expect("required channels are known channels"))
        .collect();
    let mut units: Vec<String> = specs.iter().map(|c| c.unit.to_string()).collect();
    // Unit conversions are affine (scale, offset): resolved once per column
    // after the units row, instead of parsing unit text per value.
    let resolve = |units: &[String]| -> Vec<(f64, f64)> {
        (0..units.len())
            .map(|k| {
                let at0 = channels::convert(0.0, &units[k], specs[k].unit).unwrap_or(0.0);
                let at1 = channels::convert(1.0, &units[k], specs[k].unit).unwrap_or(1.0);
                (at1 - at0, at0)
            })
            .collect()
    };
    let rows = Rows {
        file,
        dialect,
        required,
        specs: &specs,
        cols: &cols,
        width: header.len(),
    };
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); required.len()];
    let mut lines: Vec<u64> = Vec::new();
    // The second row: the units when its first required field is not a
    // number, else the first sample.
    let mut affine = resolve(&units);
    if let Some(rec) = records.next() {
        let rec = rec.map_err(fmt)?;
        let line = LineCounter::new(text).line_of(&rec);
        rows.check_length(&rec, line)?;
        if dialect.number(rec.get(cols[0]).unwrap_or(b"")).is_none() {
            for (k, &i) in cols.iter().enumerate() {
                units[k] = field_text(&rec, i);
                if channels::convert(1.0, &units[k], specs[k].unit).is_none() {
                    return Err(TelemetryError::Unit {
                        file: file.into(),
                        line,
                        column: i + 1,
                        channel: required[k].into(),
                        found: units[k].clone(),
                        expected: specs[k].unit.into(),
                    });
                }
            }
            affine = resolve(&units);
        } else {
            rows.push(&rec, line, &affine, &mut columns)?;
            lines.push(line);
        }
    }
    // The samples: in two halves split at a line end, parsed in parallel
    // (number parsing is most of the read time); the halves are joined in
    // order and the first error in file order is reported.
    drop(records);
    let mut start = (rdr.position().byte() as usize).min(text.len());
    // After a CRLF row the reader stands between the CR and the LF: start
    // the samples after it, on a line of their own.
    if text.as_bytes().get(start) == Some(&b'\n') {
        start += 1;
    }
    let rest = &text[start..];
    let base = text[..start].matches('\n').count() as u64 + 1;
    let mid = if rest.contains('"') {
        // Quoted fields may hold line breaks: no split.
        rest.len()
    } else {
        // Bytes, not chars: the middle may fall inside a multi-byte
        // character; the byte after a line feed is always a boundary.
        rest.as_bytes()[rest.len() / 2..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(rest.len(), |i| rest.len() / 2 + i + 1)
    };
    let (first_half, second_half) = rest.split_at(mid);
    let base_2 = base + first_half.matches('\n').count() as u64;
    let (r1, r2) = rayon::join(
        || rows.parse(first_half, base, &affine),
        || rows.parse(second_half, base_2, &affine),
    );
    for part in [r1?, r2?] {
        for (c, p) in columns.iter_mut().zip(part.0) {
            c.extend(p);
        }
        lines.extend(part.1);
    }
    if let Some(t_col) = required.iter().position(|n| *n == "Time") {
        check_time_base(&columns[t_col], &lines, file)?;
    }
    Ok(Telemetry {
        names: required.iter().map(|s| s.to_string()).collect(),
        units: specs.iter().map(|c| c.unit.to_string()).collect(),
        columns,
    })
}

/// The column of each required channel (under its mapped name); every
/// missing one is named at once.
fn column_indices(
    header: &[String],
    map: &ChannelMap,
    required: &[&str],
    file: &str,
) -> Result<Vec<usize>, TelemetryError> {
    let mut cols = Vec::new();
    let mut missing = Vec::new();
    for &name in required {
        let col = map.column(name);
        let mut at = header
            .iter()
            .enumerate()
            .filter(|(_, h)| *h == col)
            .map(|(i, _)| i);
        match (at.next(), at.next()) {
            (Some(i), None) => cols.push(i),
            (Some(a), Some(b)) => {
                return Err(TelemetryError::DuplicateColumn {
                    file: file.into(),
                    name: col.into(),
                    first: a + 1,
                    second: b + 1,
                });
            }
            (None, _) => {
                let mut text = if col == name {
                    name.to_string()
                } else {
                    format!("{col} ({name})")
                };
                // Names are case-sensitive; say so when only the case differs.
                if let Some(h) = header.iter().find(|h| h.eq_ignore_ascii_case(col)) {
                    text.push_str(&format!(
                        " (the file has `{h}`: names are case-sensitive; map it with --map)"
                    ));
                }
                missing.push(text);
            }
        }
    }
    if !missing.is_empty() {
        return Err(TelemetryError::MissingChannel {
            file: file.into(),
            missing,
        });
    }
    Ok(cols)
}

/// Time base: strictly increasing, no gaps beyond 1.5 sampling steps (the
/// median step); `lines` are the file lines of the samples.
fn check_time_base(t: &[f64], lines: &[u64], file: &str) -> Result<(), TelemetryError> {
    let line_of = |i: usize| lines[i];
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    for (i, w) in t.windows(2).enumerate() {
        if w[1] <= w[0] {
            return Err(TelemetryError::Time {
                file: file.into(),
                line: line_of(i + 1),
                t: w[1],
                t_prev: w[0],
            });
        }
    }
    steps.sort_by(f64::total_cmp);
    if let Some(&step) = steps.get(steps.len() / 2) {
        for (i, w) in t.windows(2).enumerate() {
            if w[1] - w[0] > 1.5 * step {
                return Err(TelemetryError::Gap {
                    file: file.into(),
                    line: line_of(i + 1),
                    dt: w[1] - w[0],
                    t_prev: w[0],
                    step,
                });
            }
        }
    }
    Ok(())
}
