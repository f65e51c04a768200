//! Reading a logger's text export (bike-aim CSV, MoTeC i2 and AiM CSV
//! exports, RaceChrono CSV v3; [`crate::layout`] finds their parts):
//! the required columns only, converted to the channels' units and checked
//! value by value with the file line of each problem, then put on one time
//! base ([`crate::timebase`]).

use crate::channels::{self, Channel};
use crate::dialect::{Dialect, LineCounter};
use crate::import::Import;
use crate::layout::{Format, Layout};
use crate::table::{ChannelMap, Telemetry, TelemetryError};
use crate::timebase::{self, lap_steps, laps_from_beacons};

mod plain;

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

    /// Appends one sample row's required values, converted and checked
    /// (`field(i)`: the row's field `i`).
    fn push<'r>(
        &self,
        field: impl Fn(usize) -> &'r [u8],
        line: u64,
        affine: &[(f64, f64)],
        columns: &mut [Vec<f64>],
    ) -> Result<(), TelemetryError> {
        for (k, &i) in self.cols.iter().enumerate() {
            let text = field(i);
            let v: f64 = self
                .dialect
                .number(text)
                .ok_or_else(|| self.bad_value(line, k, text, true))?;
            columns[k].push(self.checked(k, v, line, text, affine)?);
        }
        Ok(())
    }

    /// Required column `k`'s value `v` (read from `text` on `line`) in its
    /// channel's unit, when it is finite and plausible.
    #[inline]
    fn checked(
        &self,
        k: usize,
        v: f64,
        line: u64,
        text: &[u8],
        affine: &[(f64, f64)],
    ) -> Result<f64, TelemetryError> {
        if !v.is_finite() {
            return Err(self.bad_value(line, k, text, false));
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
        Ok(v)
    }

    /// The error for required column `k`'s `text` on `line`: not a number,
    /// or not finite.
    #[cold]
    fn bad_value(&self, line: u64, k: usize, text: &[u8], not_a_number: bool) -> TelemetryError {
        TelemetryError::BadValue {
            file: self.file.into(),
            line,
            channel: self.required[k].into(),
            text: String::from_utf8_lossy(text.trim_ascii()).into_owned(),
            not_a_number,
        }
    }

    /// The sample rows from the layout's first one: in two halves split at
    /// a line end, parsed in parallel (number parsing is most of the read
    /// time); the halves are joined in order and the first error in file
    /// order is reported.
    fn parse_halves(
        &self,
        text: &str,
        layout: &Layout,
        affine: &[(f64, f64)],
    ) -> Result<(Vec<Vec<f64>>, Vec<u64>), TelemetryError> {
        let rest = &text[layout.data_start..];
        let base = layout.data_line;
        // Bytes, not chars: the middle may fall inside a multi-byte
        // character; the byte after a line feed is always a boundary. A
        // line end inside a quoted field (an odd number of quotes before
        // it) is no split point: then one part.
        let mid = rest.as_bytes()[rest.len() / 2..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(rest.len(), |i| rest.len() / 2 + i + 1);
        let quotes = memchr::memchr_iter(b'"', &rest.as_bytes()[..mid]).count();
        let mid = if quotes % 2 == 0 { mid } else { rest.len() };
        let (first_half, second_half) = rest.split_at(mid);
        let base_2 = base + memchr::memchr_iter(b'\n', first_half.as_bytes()).count() as u64;
        // Without quotes the rows are plain: split by byte search, each
        // half straight into its share of the columns (no joining copy).
        let plain = quotes == 0 && memchr::memchr(b'"', &rest.as_bytes()[mid..]).is_none();
        if plain {
            return self.parse_plain_halves(first_half, second_half, base, base_2, affine);
        }
        let (r1, r2) = rayon::join(
            || self.parse(first_half, base, affine),
            || self.parse(second_half, base_2, affine),
        );
        let (mut columns, mut lines) = r1?;
        let (c2, l2) = r2?;
        for (c, p) in columns.iter_mut().zip(c2) {
            c.extend(p);
        }
        lines.extend(l2);
        Ok((columns, lines))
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
            self.push(|i| rec.get(i).unwrap_or(b""), line, affine, &mut columns)?;
            lines.push(line);
        }
        Ok((columns, lines))
    }
}

/// Reads a text export. Every channel in `required` must be present
/// (under its mapped name), except the lap counter and lap time when the
/// file has beacon markers to derive them from; values are converted to
/// the channel's unit and checked (finite, plausible), rows sharing a time
/// merged and irregular time resampled.
pub(crate) fn import_text(
    text: &str,
    file: &str,
    map: &ChannelMap,
    required: &[&str],
) -> Result<Import, TelemetryError> {
    // Byte records: only the required fields are checked as text and
    // trimmed (UTF-8 validation and trimming of every field of every row
    // was most of the read time of a race's 84 MB).
    let layout = Layout::detect(text).ok_or_else(|| TelemetryError::Format {
        file: file.into(),
        message: "empty file".into(),
    })?;
    let beacons = beacon_markers(&layout);
    let mut notes = Vec::new();
    let racechrono;
    let map = if layout.format == Format::RaceChronoV3 && map.is_empty() {
        racechrono = ChannelMap::racechrono();
        notes.push("RaceChrono's channel names mapped (timestamp, lap_number, latitude, longitude, altitude, lean_angle, rpm, throttle_pos)".into());
        &racechrono
    } else {
        map
    };
    let has = |n: &str| layout.names.iter().any(|h| h == map.column(n));
    let derivable = |n: &&str| lap_derivable(n, &has, !beacons.is_empty(), required);
    let read: Vec<&str> = required.iter().copied().filter(|n| !derivable(n)).collect();
    let cols = column_indices(&layout.names, map, &read, file)?;
    let specs: Vec<&Channel> = read
        .iter()
        .map(|n| channels::find(n).expect("required channels are known channels"))
        .collect();
    let units = file_units(&layout, &read, &specs, &cols, file, &mut notes)?;
    // Unit conversions are affine (scale, offset): resolved once per column,
    // instead of parsing unit text per value.
    let mut affine: Vec<(f64, f64)> = (0..units.len())
        .map(|k| channels::affine(&units[k], specs[k].unit).unwrap_or((1.0, 0.0)))
        .collect();
    // Unix time counts from the first sample.
    if let Some(k) = read.iter().position(|n| *n == "Time")
        && is_unix_time(&units[k])
    {
        let epoch = layout
            .first_row
            .get(cols[k])
            .and_then(|f| layout.dialect.number(f.as_bytes()))
            .unwrap_or(0.0);
        affine[k] = (1.0, -epoch);
        notes.push(format!(
            "Time in unix time: counted from the first sample ({epoch} s)"
        ));
    }
    let rows = Rows {
        file,
        dialect: layout.dialect,
        required: &read,
        specs: &specs,
        cols: &cols,
        width: layout.names.len(),
    };
    let (mut columns, lines) = rows.parse_halves(text, &layout, &affine)?;
    if let Some(t_col) = read.iter().position(|n| *n == "Time") {
        notes.extend(timebase::regularise(
            &read,
            &mut columns,
            t_col,
            &lines,
            file,
        )?);
    }
    let mut named: Vec<(String, Vec<f64>)> =
        read.iter().map(|s| s.to_string()).zip(columns).collect();
    if read.len() < required.len() {
        // Only lap channels are derived, and only when Time is read.
        let derived = derive_laps(required, &read, &named, &beacons, &mut notes);
        named.extend(derived);
    }
    let telemetry = assemble(named, required);
    Ok(Import {
        telemetry,
        format: layout.format,
        meta: layout
            .meta
            .iter()
            .map(|(k, v)| (k.clone(), v.join(" ")))
            .collect(),
        beacons,
        notes,
    })
}

/// The units of the required columns: the units row's (each checked
/// against the channel's), else the channels' own.
fn file_units(
    layout: &Layout,
    read: &[&str],
    specs: &[&Channel],
    cols: &[usize],
    file: &str,
    notes: &mut Vec<String>,
) -> Result<Vec<String>, TelemetryError> {
    let Some((row, line)) = &layout.units else {
        if read.len() > 1 {
            notes.push("no units row: the channels' own units assumed (Table 5.1)".into());
        }
        return Ok(specs.iter().map(|c| c.unit.to_string()).collect());
    };
    let mut units = Vec::with_capacity(read.len());
    for (k, &i) in cols.iter().enumerate() {
        let u = row.get(i).cloned().unwrap_or_default();
        let ok = channels::convert(1.0, &u, specs[k].unit).is_some()
            || (read[k] == "Time" && is_unix_time(&u));
        if !ok {
            return Err(TelemetryError::Unit {
                file: file.into(),
                line: *line,
                column: i + 1,
                channel: read[k].into(),
                found: u,
                expected: specs[k].unit.into(),
            });
        }
        units.push(u);
    }
    Ok(units)
}

fn is_unix_time(unit: &str) -> bool {
    unit.trim().eq_ignore_ascii_case("unix time")
}

/// MoTeC's `Beacon Markers` preamble row: the times (s) of the lap beacons.
fn beacon_markers(layout: &Layout) -> Vec<f64> {
    layout
        .meta_value("Beacon Markers")
        .map(|v| v.iter().filter_map(|f| f.trim().parse().ok()).collect())
        .unwrap_or_default()
}

/// True when lap channel `name` of `required` can be derived for a file
/// that lacks it (`has` tells the file's channels): the lap counter from
/// beacons, the lap time from beacons or from the lap counter's steps;
/// both need Time.
pub(crate) fn lap_derivable(
    name: &str,
    has: &dyn Fn(&str) -> bool,
    beacons: bool,
    required: &[&str],
) -> bool {
    let time = required.contains(&"Time");
    match name {
        "NLap" => time && beacons && !has("NLap"),
        "NTime" => time && !has("NTime") && (beacons || has("NLap")),
        _ => false,
    }
}

/// The lap channels of `required` that were not `read`, from the `named`
/// columns read (Time, and the lap counter when the file has one): lap 1
/// before the first beacon, lap k+1 after the k-th; the lap time from the
/// beacons, else from the lap counter's steps.
pub(crate) fn derive_laps(
    required: &[&str],
    read: &[&str],
    named: &[(String, Vec<f64>)],
    beacons: &[f64],
    notes: &mut Vec<String>,
) -> Vec<(String, Vec<f64>)> {
    let wanted = |n: &str| required.contains(&n) && !read.contains(&n);
    if !wanted("NLap") && !wanted("NTime") {
        return Vec::new();
    }
    let column = |n: &str| {
        named
            .iter()
            .find(|(m, _)| m == n)
            .map(|(_, c)| c.as_slice())
    };
    let t = column("Time").unwrap_or(&[]);
    let (starts, source) = match column("NLap") {
        Some(lap) if beacons.is_empty() => {
            (lap_steps(t, lap), "the lap counter's steps".to_string())
        }
        _ => (
            beacons.to_vec(),
            format!("the {} beacon markers", beacons.len()),
        ),
    };
    let (lap, lap_time) = laps_from_beacons(t, &starts);
    let mut out = Vec::new();
    for (name, values) in [("NLap", lap), ("NTime", lap_time)] {
        if required.contains(&name) && !read.contains(&name) {
            out.push((name.to_string(), values));
            notes.push(format!("{name} from {source}"));
        }
    }
    out
}

/// Telemetry of named columns in `required`'s order, in the channels'
/// units (every required channel must be among them).
pub(crate) fn assemble(mut named: Vec<(String, Vec<f64>)>, required: &[&str]) -> Telemetry {
    let mut tel = Telemetry {
        names: Vec::new(),
        units: Vec::new(),
        columns: Vec::new(),
    };
    for &n in required {
        let i = named
            .iter()
            .position(|(m, _)| m == n)
            .expect("every required channel was read or derived");
        tel.names.push(n.to_string());
        tel.units
            .push(channels::find(n).map_or("", |c| c.unit).to_string());
        tel.columns.push(std::mem::take(&mut named[i].1));
    }
    tel
}

/// The column of each required channel (under its mapped name); every
/// missing one is named at once.
pub(crate) fn column_indices<H: AsRef<str>>(
    header: &[H],
    map: &ChannelMap,
    required: &[&str],
    file: &str,
) -> Result<Vec<usize>, TelemetryError> {
    let mut cols = Vec::new();
    let mut missing = Vec::new();
    let mut absent = Vec::new();
    for &name in required {
        let col = map.column(name);
        let mut at = header
            .iter()
            .enumerate()
            .filter(|(_, h)| h.as_ref() == col)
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
                missing.push(missing_text(name, col, header.iter().map(AsRef::as_ref)));
                absent.push(name.to_string());
            }
        }
    }
    if !missing.is_empty() {
        return Err(TelemetryError::MissingChannel {
            file: file.into(),
            missing,
            channels: absent,
        });
    }
    Ok(cols)
}

/// A missing channel as the user reads it: the column looked for (and the
/// channel, when mapped), and the file's column of that name in another
/// case, if any (names are case-sensitive).
pub(crate) fn missing_text<'a>(
    name: &str,
    col: &str,
    mut header: impl Iterator<Item = &'a str>,
) -> String {
    let mut text = if col == name {
        name.to_string()
    } else {
        format!("{col} ({name})")
    };
    if let Some(h) = header.find(|h| h.eq_ignore_ascii_case(col)) {
        text.push_str(&format!(
            " (the file has `{h}`: names are case-sensitive; map it with --map)"
        ));
    }
    text
}
