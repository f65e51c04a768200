//! What a logger file holds, as a user checks it before using it
//! (`bike-aim channels FILE`): every column with its unit, whether it is a
//! channel bike-aim knows, its range; the sampling rate, duration and laps.

use crate::channels;
use crate::dialect::{Dialect, LineCounter, field_text};
use crate::table::TelemetryError;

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
}

/// The file's inventory.
#[derive(Clone, Debug, PartialEq)]
pub struct Inventory {
    /// Field delimiter.
    pub delimiter: char,
    /// Decimal commas.
    pub decimal_comma: bool,
    /// Sample rows.
    pub rows: usize,
    /// The columns, in file order.
    pub columns: Vec<Column>,
    /// From the `Time` column, if any: duration (s) and median sampling rate (Hz).
    pub time: Option<(f64, f64)>,
    /// Distinct values of the `NLap` column, if any.
    pub laps: Option<usize>,
}

/// The inventory of logger CSV text (names row, optional units row, rows);
/// `file` names it in errors.
pub fn inventory(text: &str, file: &str) -> Result<Inventory, TelemetryError> {
    let dialect = Dialect::detect(text);
    let mut rdr = dialect.reader(text);
    let fmt = |e: csv::Error| TelemetryError::Format {
        file: file.into(),
        message: e.to_string(),
    };
    let mut records = rdr.byte_records();
    let header = match records.next() {
        Some(r) => r.map_err(fmt)?,
        None => {
            return Err(TelemetryError::Format {
                file: file.into(),
                message: "empty file".into(),
            });
        }
    };
    let names: Vec<String> = (0..header.len()).map(|i| field_text(&header, i)).collect();
    let mut columns: Vec<Column> = names
        .iter()
        .map(|n| Column {
            name: n.clone(),
            unit: String::new(),
            known: channels::find(n),
            numbers: 0,
            range: (f64::NAN, f64::NAN),
        })
        .collect();
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut counter = LineCounter::new(text);
    let mut rows = 0;
    for (k, rec) in records.enumerate() {
        let rec = rec.map_err(fmt)?;
        let line = counter.line_of(&rec);
        let numbers: Vec<Option<f64>> = (0..names.len())
            .map(|i| dialect.number(rec.get(i).unwrap_or(b"")))
            .collect();
        // A second row that is not numbers is the units row.
        if k == 0 && numbers.iter().all(Option::is_none) {
            for (i, c) in columns.iter_mut().enumerate() {
                c.unit = field_text(&rec, i);
            }
            continue;
        }
        if rec.len() != names.len() {
            return Err(TelemetryError::RowLength {
                file: file.into(),
                line,
                found: rec.len(),
                expected: names.len(),
            });
        }
        rows += 1;
        for (i, v) in numbers.into_iter().enumerate() {
            if let Some(v) = v.filter(|v| v.is_finite()) {
                values[i].push(v);
            }
        }
    }
    for (c, v) in columns.iter_mut().zip(&values) {
        c.numbers = v.len();
        if !v.is_empty() {
            c.range = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
        }
    }
    let column = |name: &str| names.iter().position(|n| n == name).map(|i| &values[i]);
    let time = column("Time").filter(|t| t.len() >= 2).map(|t| {
        let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        steps.sort_by(f64::total_cmp);
        (t[t.len() - 1] - t[0], 1.0 / steps[steps.len() / 2])
    });
    let laps = column("NLap").map(|l| {
        let mut l: Vec<i64> = l.iter().map(|x| x.round() as i64).collect();
        l.sort_unstable();
        l.dedup();
        l.len()
    });
    Ok(Inventory {
        delimiter: dialect.delimiter as char,
        decimal_comma: dialect.decimal_comma,
        rows,
        columns,
        time,
        laps,
    })
}
