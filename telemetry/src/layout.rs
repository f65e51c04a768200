//! Where the parts of a logger's text export are, and which logger wrote
//! it: a preamble of key/value rows (MoTeC i2 and AiM Race Studio CSV
//! exports, RaceChrono's CSV v3), the names row, the units row, a row of
//! sources (RaceChrono v3: `100: gps`, `calc`, `200: obd`), and the first
//! sample row. One rule reads them all: the first row whose fields are all
//! numbers starts the samples, and the rows directly above it (after any
//! empty rows) are names, units and sources, in that order.

use crate::dialect::Dialect;

/// Which logger export a file is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// bike-aim's own CSV: a names row, an optional units row, samples.
    BikeAimCsv,
    /// MoTeC i2's CSV export (`"Format","MoTeC CSV File"` preamble).
    MotecCsv,
    /// AiM Race Studio's CSV export (`"Format","AiM CSV File"` preamble).
    AimCsv,
    /// RaceChrono's CSV v3 export (preamble, names, units, sources; unix time).
    RaceChronoV3,
    /// MoTeC's binary `.ld` log.
    MotecLd,
}

impl Format {
    /// The name a user knows it by.
    pub fn label(self) -> &'static str {
        match self {
            Format::BikeAimCsv => "CSV (names row, units row)",
            Format::MotecCsv => "MoTeC i2 CSV export",
            Format::AimCsv => "AiM Race Studio CSV export",
            Format::RaceChronoV3 => "RaceChrono CSV v3",
            Format::MotecLd => "MoTeC .ld",
        }
    }
}

/// The parts of a text export.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Layout {
    pub(crate) dialect: Dialect,
    pub(crate) format: Format,
    /// Preamble rows: the key and the row's other non-empty fields.
    pub(crate) meta: Vec<(String, Vec<String>)>,
    /// Column names; a name that repeats is qualified by its source,
    /// `speed (100: gps)`, when there is a sources row.
    pub(crate) names: Vec<String>,
    /// 1-based line of the names row.
    pub(crate) names_line: u64,
    /// The units row and its line, when there is one.
    pub(crate) units: Option<(Vec<String>, u64)>,
    /// Byte offset of the first sample row (the text's length without one).
    pub(crate) data_start: usize,
    /// Its 1-based line.
    pub(crate) data_line: u64,
    /// Its fields as text (empty without one).
    pub(crate) first_row: Vec<String>,
}

/// Rows examined for the header: preambles are a few dozen rows at most.
const HEADER_ROWS: usize = 200;

/// One line of the head of the file.
struct Row {
    fields: Vec<String>,
    start: usize,
    line: u64,
}

impl Row {
    fn blank(&self) -> bool {
        self.fields.iter().all(|f| f.is_empty())
    }
}

impl Layout {
    /// The layout of `text`; `None` when it has no row at all.
    pub(crate) fn detect(text: &str) -> Option<Layout> {
        let dialect = Dialect::detect(text);
        let numeric = |r: &Row| {
            r.fields.iter().any(|f| !f.is_empty())
                && r.fields
                    .iter()
                    .all(|f| f.is_empty() || dialect.number(f.as_bytes()).is_some())
        };
        // Rows up to the first of numbers (nothing below it is header).
        let mut rows = Vec::new();
        let mut start = 0;
        let mut data = None;
        for (k, raw) in text.split_inclusive('\n').take(HEADER_ROWS).enumerate() {
            let row = Row {
                fields: split(raw, dialect.delimiter),
                start,
                line: k as u64 + 1,
            };
            start += raw.len();
            let is_data = numeric(&row);
            rows.push(row);
            if is_data {
                data = Some(k);
                break;
            }
        }
        if rows.iter().all(Row::blank) {
            return None;
        }
        // The header run: the non-blank rows directly above the samples
        // (empty rows between them and the samples skipped); names are the
        // run's first row, or the third from its end when a preamble runs
        // into it without an empty row.
        let end = data.unwrap_or(rows.len());
        let mut last = end;
        while last > 0 && rows[last - 1].blank() {
            last -= 1;
        }
        let mut first = last;
        while first > 0 && !rows[first - 1].blank() {
            first -= 1;
        }
        if data.is_none() {
            // No samples: the first non-blank row is the names row.
            last = first + 1;
            while last < rows.len() && last < first + 2 && !rows[last].blank() {
                last += 1;
            }
        }
        let names_at = first.max(last.saturating_sub(3));
        let header = &rows[names_at..last];
        let meta: Vec<(String, Vec<String>)> = rows[..names_at]
            .iter()
            .filter(|r| !r.blank())
            .map(|r| {
                let rest = r.fields[1..]
                    .iter()
                    .filter(|f| !f.is_empty())
                    .cloned()
                    .collect();
                (r.fields[0].clone(), rest)
            })
            .collect();
        let units = header.get(1).map(|r| (r.fields.clone(), r.line));
        let sources = header.get(2).map(|r| r.fields.clone());
        let mut names = header[0].fields.clone();
        if let Some(sources) = &sources {
            qualify(&mut names, sources);
        }
        let format = Self::format_of(text, &meta, sources.is_some());
        let (data_start, data_line, first_row) = match data {
            Some(d) => (rows[d].start, rows[d].line, rows[d].fields.clone()),
            None => (text.len(), rows.len() as u64 + 1, Vec::new()),
        };
        Some(Layout {
            dialect,
            format,
            meta,
            names,
            names_line: header[0].line,
            units,
            data_start,
            data_line,
            first_row,
        })
    }

    fn format_of(text: &str, meta: &[(String, Vec<String>)], sources: bool) -> Format {
        let stated = meta
            .iter()
            .find(|(k, _)| k == "Format")
            .and_then(|(_, v)| v.first())
            .map(String::as_str);
        match stated {
            Some(f) if f.contains("MoTeC") => Format::MotecCsv,
            Some(f) if f.contains("AiM") => Format::AimCsv,
            _ if text.starts_with("This file is created using RaceChrono") || sources => {
                Format::RaceChronoV3
            }
            _ => Format::BikeAimCsv,
        }
    }

    /// The values of preamble row `key` (MoTeC's `Beacon Markers`, `Venue` ...).
    pub(crate) fn meta_value(&self, key: &str) -> Option<&[String]> {
        self.meta
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_slice())
    }
}

/// One line's fields, unquoted and trimmed.
fn split(line: &str, delimiter: u8) -> Vec<String> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(delimiter)
        .from_reader(line.as_bytes());
    match rdr.byte_records().next() {
        Some(Ok(rec)) => (0..rec.len())
            .map(|i| crate::dialect::field_text(&rec, i))
            .collect(),
        _ => Vec::new(),
    }
}

/// Names that repeat become `name (source)`: RaceChrono writes one
/// `speed` column per source (GPS, computed, OBD).
fn qualify(names: &mut [String], sources: &[String]) {
    let counts = |n: &String, all: &[String]| all.iter().filter(|m| *m == n).count();
    let original = names.to_vec();
    for (i, n) in names.iter_mut().enumerate() {
        let source = sources.get(i).map(String::as_str).unwrap_or("");
        if counts(&original[i], &original) > 1 && !source.is_empty() {
            *n = format!("{} ({source})", original[i]);
        }
    }
}
