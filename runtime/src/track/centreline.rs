//! Reading a race-track centre line: the TUMFTM CSV format
//! (`# x_m,y_m,w_tr_right_m,w_tr_left_m`, closed loop, first point not
//! repeated). Problems name the file, the line and the column.

use std::path::Path;

use thiserror::Error;

/// A closed centre line as read: points and half-widths, metres.
#[derive(Clone, Debug, PartialEq)]
pub struct Centreline {
    /// Where it came from (file name or built-in circuit name).
    pub name: String,
    /// x of the points, m.
    pub x: Vec<f64>,
    /// y of the points, m.
    pub y: Vec<f64>,
    /// Half-width to the right of the centre line, m.
    pub w_right: Vec<f64>,
    /// Half-width to the left of the centre line, m.
    pub w_left: Vec<f64>,
}

/// Why a centre line cannot be used.
#[derive(Debug, Error)]
pub enum TrackError {
    /// The file cannot be read.
    #[error("cannot read track file {path}: {source}")]
    Io {
        /// Path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A row that is not four numbers.
    #[error("{file}:{line}: {problem}")]
    Row {
        /// File.
        file: String,
        /// 1-based line number.
        line: u64,
        /// What is wrong.
        problem: String,
    },
    /// Too few points for a closed curve.
    #[error("{file}: a closed track needs at least 4 points, found {found}")]
    TooFewPoints {
        /// File.
        file: String,
        /// Number of points.
        found: usize,
    },
    /// Two consecutive points coincide (no direction between them).
    #[error("{file}:{line}: point repeats the previous one (segment of length {length:e} m)")]
    RepeatedPoint {
        /// File.
        file: String,
        /// Line of the second point.
        line: u64,
        /// Segment length.
        length: f64,
    },
    /// No circuit of that name is built in and no such file exists.
    #[error("unknown track `{name}`: not a file and not one of the built-in circuits {known}")]
    Unknown {
        /// What was asked for.
        name: String,
        /// Built-in names.
        known: String,
    },
}

const COLUMNS: [&str; 4] = ["x_m", "y_m", "w_tr_right_m", "w_tr_left_m"];

/// Parses centre-line CSV text; `file` names it in messages.
pub fn parse(text: &str, file: &str) -> Result<Centreline, TrackError> {
    let mut c = Centreline {
        name: file.to_string(),
        x: vec![],
        y: vec![],
        w_right: vec![],
        w_left: vec![],
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    for rec in rdr.records() {
        let rec = rec.map_err(|e| TrackError::Row {
            file: file.into(),
            line: e.position().map_or(0, |p| p.line()),
            problem: e.to_string(),
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        let row_err = |problem: String| TrackError::Row {
            file: file.into(),
            line,
            problem,
        };
        if rec.len() != 4 {
            return Err(row_err(format!(
                "expected 4 columns ({}), found {}",
                COLUMNS.join(", "),
                rec.len()
            )));
        }
        let mut v = [0.0; 4];
        for (k, f) in rec.iter().enumerate() {
            v[k] = f.parse::<f64>().map_err(|_| {
                row_err(format!(
                    "column {} `{}`: `{f}` is not a number",
                    k + 1,
                    COLUMNS[k]
                ))
            })?;
            if !v[k].is_finite() {
                return Err(row_err(format!(
                    "column {} `{}`: value {f} is not finite",
                    k + 1,
                    COLUMNS[k]
                )));
            }
        }
        for k in 2..4 {
            if v[k] <= 0.0 {
                return Err(row_err(format!(
                    "column {} `{}`: half-width {} m must be positive",
                    k + 1,
                    COLUMNS[k],
                    v[k]
                )));
            }
        }
        if let (Some(&px), Some(&py)) = (c.x.last(), c.y.last()) {
            let length = (v[0] - px).hypot(v[1] - py);
            if length < 1e-6 {
                return Err(TrackError::RepeatedPoint {
                    file: file.into(),
                    line,
                    length,
                });
            }
        }
        c.x.push(v[0]);
        c.y.push(v[1]);
        c.w_right.push(v[2]);
        c.w_left.push(v[3]);
    }
    if c.x.len() < 4 {
        return Err(TrackError::TooFewPoints {
            file: file.into(),
            found: c.x.len(),
        });
    }
    // A closing point that repeats the first one is dropped (some exports repeat it).
    let n = c.x.len();
    if (c.x[n - 1] - c.x[0]).hypot(c.y[n - 1] - c.y[0]) < 1e-6 {
        for v in [&mut c.x, &mut c.y, &mut c.w_right, &mut c.w_left] {
            v.pop();
        }
    }
    Ok(c)
}

/// Parses a race line (`# x_m,y_m`, closed): a path without widths, whose
/// half-widths are NaN.
pub fn parse_line(text: &str, file: &str) -> Result<Centreline, TrackError> {
    let padded: String = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with('#') || l.trim().is_empty() {
                l.to_string()
            } else {
                format!("{l},1,1")
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let mut c = parse(&padded, file)?;
    c.w_right
        .iter_mut()
        .chain(c.w_left.iter_mut())
        .for_each(|w| *w = f64::NAN);
    Ok(c)
}

/// Race lines of the shipped circuits (`runtime/data/racelines/`, LGPL-3.0).
pub const BUILT_IN_LINES: [(&str, &str); 5] = [
    ("Sepang", include_str!("../../data/racelines/Sepang.csv")),
    (
        "Catalunya",
        include_str!("../../data/racelines/Catalunya.csv"),
    ),
    (
        "Silverstone",
        include_str!("../../data/racelines/Silverstone.csv"),
    ),
    (
        "Spielberg",
        include_str!("../../data/racelines/Spielberg.csv"),
    ),
    ("Austin", include_str!("../../data/racelines/Austin.csv")),
];

/// The race line of a built-in circuit.
pub fn race_line(name: &str) -> Result<Centreline, TrackError> {
    match BUILT_IN_LINES
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
    {
        Some((n, text)) => parse_line(text, &format!("{n} race line")),
        None => Err(TrackError::Unknown {
            name: name.into(),
            known: BUILT_IN_LINES
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}

/// The circuits shipped with bike-aim (`runtime/data/tracks/`, LGPL-3.0).
pub const BUILT_IN: [(&str, &str); 5] = [
    ("Sepang", include_str!("../../data/tracks/Sepang.csv")),
    ("Catalunya", include_str!("../../data/tracks/Catalunya.csv")),
    (
        "Silverstone",
        include_str!("../../data/tracks/Silverstone.csv"),
    ),
    ("Spielberg", include_str!("../../data/tracks/Spielberg.csv")),
    ("Austin", include_str!("../../data/tracks/Austin.csv")),
];

/// A built-in circuit by name (case-insensitive), or a CSV file by path.
pub fn load(name_or_path: &str) -> Result<Centreline, TrackError> {
    if let Some((n, text)) = BUILT_IN
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name_or_path))
    {
        return parse(text, n);
    }
    let p = Path::new(name_or_path);
    if p.exists() {
        let text = std::fs::read_to_string(p).map_err(|source| TrackError::Io {
            path: name_or_path.into(),
            source,
        })?;
        return parse(&text, name_or_path);
    }
    Err(TrackError::Unknown {
        name: name_or_path.into(),
        known: BUILT_IN
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", "),
    })
}
