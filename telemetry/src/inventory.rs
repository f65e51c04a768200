//! What a logger file holds, as a user checks it before using it
//! (`bike-aim channels FILE`): the format, every column or channel with its
//! unit, whether it is a channel bike-aim knows, its range (and its rate in
//! a `.ld`); the sampling rate, duration and laps. Text exports are read by
//! the same layout rule as the import ([`crate::layout`]).

use crate::channels;
use crate::dialect::LineCounter;
use crate::layout::{Format, Layout};
use crate::ld::LdFile;
use crate::table::TelemetryError;
use crate::timebase::median;

/// One column of the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Name in the header.
    pub name: String,
    /// Unit from the units row (empty without one).
    pub unit: String,
    /// The bike-aim channel of that name, if it is one (Table 5.1, GPS, IMU).
    pub known: Option<&'static channels::Channel>,
    /// Values that are numbers.
    pub numbers: usize,
    /// Smallest and largest number (NaN without numbers).
    pub range: (f64, f64),
    /// The channel's own sample rate (Hz), in a `.ld`.
    pub rate: Option<f64>,
}

/// The file's inventory.
#[derive(Clone, Debug, PartialEq)]
pub struct Inventory {
    /// Which export it is.
    pub format: Format,
    /// Field delimiter (text exports).
    pub delimiter: char,
    /// Decimal commas.
    pub decimal_comma: bool,
    /// Sample rows (the most samples of a channel, in a `.ld`).
    pub rows: usize,
    /// The columns, in file order.
    pub columns: Vec<Column>,
    /// Duration (s) and median sampling rate (Hz), from the time column
    /// (`Time`, or a column in s or unix time named like a time) or, in a
    /// `.ld`, the channels' rates.
    pub time: Option<(f64, f64)>,
    /// Distinct values of the lap counter (`NLap`, or a column named like
    /// one), if any.
    pub laps: Option<usize>,
}

fn range(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

fn distinct(v: &[f64]) -> usize {
    let mut l: Vec<i64> = v.iter().map(|x| x.round() as i64).collect();
    l.sort_unstable();
    l.dedup();
    l.len()
}

/// The inventory of a file's `bytes` (a `.ld` or text in any encoding);
/// `file` names it in errors.
pub fn inventory_of(bytes: Vec<u8>, file: &str) -> Result<Inventory, TelemetryError> {
    if crate::ld::read::is_ld(&bytes) {
        return ld_inventory(&bytes, file);
    }
    inventory(&crate::text::decode(bytes).0, file)
}

fn ld_inventory(bytes: &[u8], file: &str) -> Result<Inventory, TelemetryError> {
    let ld = LdFile::parse(bytes, file)?;
    let mut columns = Vec::new();
    let mut laps = None;
    for c in &ld.channels {
        let v = c.values(bytes);
        if c.name == "NLap" {
            laps = Some(distinct(&v));
        }
        columns.push(Column {
            name: c.name.clone(),
            unit: c.unit.clone(),
            known: channels::find(&c.name),
            numbers: v.iter().filter(|x| x.is_finite()).count(),
            range: range(&v),
            rate: Some(f64::from(c.rate)),
        });
    }
    let duration = ld
        .channels
        .iter()
        .map(|c| c.count as f64 / f64::from(c.rate))
        .fold(0.0, f64::max);
    let rate = ld
        .channels
        .iter()
        .map(|c| f64::from(c.rate))
        .fold(0.0, f64::max);
    Ok(Inventory {
        format: Format::MotecLd,
        delimiter: ',',
        decimal_comma: false,
        rows: ld
            .channels
            .iter()
            .map(|c| c.count as usize)
            .max()
            .unwrap_or(0),
        columns,
        time: (rate > 0.0).then_some((duration, rate)),
        laps,
    })
}

/// The inventory of a text export (any layout the import reads); `file`
/// names it in errors.
pub fn inventory(text: &str, file: &str) -> Result<Inventory, TelemetryError> {
    let layout = Layout::detect(text).ok_or_else(|| TelemetryError::Format {
        file: file.into(),
        message: "empty file".into(),
    })?;
    let dialect = layout.dialect;
    let names = &layout.names;
    let units: Vec<String> = (0..names.len())
        .map(|i| {
            layout
                .units
                .as_ref()
                .and_then(|(u, _)| u.get(i).cloned())
                .unwrap_or_default()
        })
        .collect();
    let rest = &text[layout.data_start..];
    let mut rdr = dialect.reader(rest);
    let mut counter = LineCounter::new(rest);
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut rows = 0;
    for rec in rdr.byte_records() {
        let rec = rec.map_err(|e| TelemetryError::Format {
            file: file.into(),
            message: e.to_string(),
        })?;
        let line = layout.data_line + counter.line_of(&rec) - 1;
        if rec.len() != names.len() {
            return Err(TelemetryError::RowLength {
                file: file.into(),
                line,
                found: rec.len(),
                expected: names.len(),
            });
        }
        rows += 1;
        for (i, col) in values.iter_mut().enumerate() {
            if let Some(v) = dialect
                .number(rec.get(i).unwrap_or(b""))
                .filter(|v| v.is_finite())
            {
                col.push(v);
            }
        }
    }
    let columns: Vec<Column> = names
        .iter()
        .zip(&units)
        .zip(&values)
        .map(|((n, u), v)| Column {
            name: n.clone(),
            unit: u.clone(),
            known: channels::find(n),
            numbers: v.len(),
            range: range(v),
            rate: None,
        })
        .collect();
    let named_like = |pred: &dyn Fn(&str, &str) -> bool| {
        names
            .iter()
            .zip(&units)
            .position(|(n, u)| pred(n, u))
            .map(|i| &values[i])
    };
    let time = named_like(&|n, _| n == "Time")
        .or_else(|| {
            named_like(&|n, u| {
                (u == "s" || u.eq_ignore_ascii_case("unix time"))
                    && n.to_ascii_lowercase().contains("time")
            })
        })
        .filter(|t| t.len() >= 2)
        .map(|t| {
            let steps: Vec<f64> = t
                .windows(2)
                .map(|w| w[1] - w[0])
                .filter(|&s| s > 0.0)
                .collect();
            (
                t[t.len() - 1] - t[0],
                median(&steps).map_or(f64::NAN, |s| 1.0 / s),
            )
        });
    let laps = named_like(&|n, _| n == "NLap")
        .or_else(|| {
            named_like(&|n, _| {
                let n = n.to_ascii_lowercase();
                n == "lap" || n == "lap_number" || n == "lap number"
            })
        })
        .map(|l| distinct(l));
    Ok(Inventory {
        format: layout.format,
        delimiter: dialect.delimiter as char,
        decimal_comma: dialect.decimal_comma,
        rows,
        columns,
        time,
        laps,
    })
}
