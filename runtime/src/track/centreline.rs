//! Reading a race-track centre line: the TUMFTM CSV format
//! (`# x_m,y_m,w_tr_right_m,w_tr_left_m`, closed loop, first point not
//! repeated). Problems name the file, the line and the column; a line
//! that reads but cannot be raced (a turn tighter than its half-width, a
//! spike, a loop that does not close, a line that crosses itself) is
//! refused before any race, naming the point's line ([`check`]).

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
    /// The file's line of each point (1-based; 0 for built-in text).
    pub lines: Vec<u64>,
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
    /// The centre line turns tighter than its half-width on the inside:
    /// that edge would fold over itself.
    #[error(
        "{file}:{line}: the centre line turns on a {radius:.1} m radius here, inside its {side} half-width of {half_width:.1} m: the {side} edge would fold over itself"
    )]
    TightTurn {
        /// File.
        file: String,
        /// Line of the point.
        line: u64,
        /// Radius through the points two before and two after, m.
        radius: f64,
        /// The inner half-width, m.
        half_width: f64,
        /// "left" or "right".
        side: &'static str,
    },
    /// The line turns back on itself at one point.
    #[error(
        "{file}:{line}: the line turns by {turn_deg:.0} deg at this point, a spike (the 14 TUMFTM circuits turn by at most 44 deg between points)"
    )]
    Spike {
        /// File.
        file: String,
        /// Line of the point.
        line: u64,
        /// Change of direction at the point, deg.
        turn_deg: f64,
    },
    /// The last point is far from the first.
    #[error(
        "{file}:{line}: the last point is {gap:.1} m from the first, {ratio:.0} times the points' usual spacing of {spacing:.1} m: the loop does not close"
    )]
    OpenLoop {
        /// File.
        file: String,
        /// Line of the last point.
        line: u64,
        /// Distance from the last point to the first, m.
        gap: f64,
        /// Median distance between points, m.
        spacing: f64,
        /// Their ratio.
        ratio: f64,
    },
    /// Two segments of the line cross.
    #[error(
        "{file}:{line_a}: the segment from this point crosses the segment from line {line_b}: the line crosses itself"
    )]
    SelfCrossing {
        /// File.
        file: String,
        /// Line of the first segment's start.
        line_a: u64,
        /// Line of the second segment's start.
        line_b: u64,
    },
    /// No circuit of that name is built in and no such file exists.
    #[error("unknown track `{name}`: not a file and not one of the built-in circuits {known}")]
    Unknown {
        /// What was asked for.
        name: String,
        /// Built-in names.
        known: String,
    },
    /// A race line point lies beyond the track's edge.
    #[error(
        "{file}: race line point {point} (file line {line}) lies {by:.2} m beyond the {side} edge of the track, at {s:.0} m along its centre line"
    )]
    LineOutside {
        /// The race line's file (or built-in name).
        file: String,
        /// The file's line of the point.
        line: u64,
        /// 1-based index of the point in the line.
        point: usize,
        /// Station of its projection on the centre line, m.
        s: f64,
        /// How far beyond the edge, m.
        by: f64,
        /// "left" or "right".
        side: &'static str,
    },
    /// No minimum-curvature race line could be computed for the circuit.
    #[error("{name}: no race line computed: {why}")]
    RaceLine {
        /// The circuit.
        name: String,
        /// What failed.
        why: String,
    },
}

const COLUMNS: [&str; 4] = ["x_m", "y_m", "w_tr_right_m", "w_tr_left_m"];

/// Parses centre-line CSV text and [`check`]s it; `file` names it in
/// messages.
pub fn parse(text: &str, file: &str) -> Result<Centreline, TrackError> {
    let c = parse_points(text, file)?;
    check(&c, file, true)?;
    Ok(c)
}

/// The points of centre-line CSV text, as read.
fn parse_points(text: &str, file: &str) -> Result<Centreline, TrackError> {
    let mut c = Centreline {
        name: file.to_string(),
        x: vec![],
        y: vec![],
        w_right: vec![],
        w_left: vec![],
        lines: vec![],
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
        c.lines.push(line);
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
        c.lines.pop();
    }
    Ok(c)
}

/// Largest change of direction at one point, deg: the 14 TUMFTM circuits
/// turn by at most 43.3 deg between their 5 m points (Shanghai's hairpin;
/// race lines 24.7), and a point put 4 m off the line turns it by ~75.
pub const SPIKE_DEG: f64 = 75.0;

/// Largest distance from the last point to the first, in median spacings
/// (and at least [`OPEN_LOOP_M`]): every TUMFTM file closes at one spacing.
pub const OPEN_LOOP_SPACINGS: f64 = 3.0;

/// Least closing gap that counts as open, m.
pub const OPEN_LOOP_M: f64 = 10.0;

/// Two passes of a line that cross farther apart than this along the lap
/// (and steeper than [`CROSSOVER_DEG`]) are a crossover, m.
pub const CROSSOVER_APART_M: f64 = 500.0;

/// Least angle of a crossover's two passes, deg.
pub const CROSSOVER_DEG: f64 = 30.0;

/// Checks that a closed line can be raced: it closes, has no spike, does
/// not cross itself (but at a crossover: a bridge), and (`widths`) turns nowhere tighter than its inner
/// half-width (the radius of the circle through the points two before and
/// two after, ~20 m of line: the tightest TUMFTM corner, Austin's, is 1.11
/// times its half-width there; through the neighbours alone the points'
/// noise reads Shanghai's hairpin at 1.00).
pub fn check(c: &Centreline, file: &str, widths: bool) -> Result<(), TrackError> {
    let n = c.x.len();
    let p = |i: usize| (c.x[i % n], c.y[i % n]);
    let line = |i: usize| c.lines.get(i % n).copied().unwrap_or(0);
    let dist = |a: (f64, f64), b: (f64, f64)| (b.0 - a.0).hypot(b.1 - a.1);
    let mut spacing: Vec<f64> = (0..n - 1).map(|i| dist(p(i), p(i + 1))).collect();
    spacing.sort_by(f64::total_cmp);
    let median = spacing[spacing.len() / 2];
    let gap = dist(p(n - 1), p(0));
    if gap > OPEN_LOOP_M && gap > OPEN_LOOP_SPACINGS * median {
        return Err(TrackError::OpenLoop {
            file: file.into(),
            line: line(n - 1),
            gap,
            spacing: median,
            ratio: gap / median,
        });
    }
    // The sharpest turn is the spike's point (its neighbours turn by
    // about half as much).
    let turn = |i: usize| {
        let (a, b, d) = (p(i + n - 1), p(i), p(i + 1));
        ((d.1 - b.1).atan2(d.0 - b.0) - (b.1 - a.1).atan2(b.0 - a.0) + std::f64::consts::PI)
            .rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI
    };
    let (sharpest, turn_deg) = (0..n)
        .map(|i| (i, turn(i).abs().to_degrees()))
        .fold((0, 0.0), |best, t| if t.1 > best.1 { t } else { best });
    if turn_deg > SPIKE_DEG {
        return Err(TrackError::Spike {
            file: file.into(),
            line: line(sharpest),
            turn_deg,
        });
    }
    if widths {
        for i in 0..n {
            let (a, b, d) = (p(i + n - 2), p(i), p(i + 2));
            let cross = (b.0 - a.0) * (d.1 - b.1) - (b.1 - a.1) * (d.0 - b.0);
            if cross == 0.0 {
                continue;
            }
            let radius = dist(a, b) * dist(b, d) * dist(d, a) / (2.0 * cross.abs());
            // Turning left (cross > 0), the left edge is the inner one.
            let (half_width, side) = if cross > 0.0 {
                (c.w_left[i], "left")
            } else {
                (c.w_right[i], "right")
            };
            if radius < half_width {
                return Err(TrackError::TightTurn {
                    file: file.into(),
                    line: line(i),
                    radius,
                    half_width,
                    side,
                });
            }
        }
    }
    // Segment i runs from point i to point i + 1 (the last one closes
    // the loop); neighbours share a point and are not compared. A 2-D line
    // cannot say which of two crossing segments is on a bridge: a crossing
    // of two passes far apart along the lap and at a steep angle is taken
    // for a crossover (Suzuka's, 2.4 km apart at ~70 deg), any other for
    // a line that loops over itself.
    let mut s = vec![0.0; n + 1];
    for i in 0..n {
        s[i + 1] = s[i] + dist(p(i), p(i + 1));
    }
    let lap = s[n];
    let crossover = |i: usize, j: usize| {
        let apart = (s[j] - s[i]).abs();
        let (a, b, e, f) = (p(i), p(i + 1), p(j), p(j + 1));
        let (u, w) = ((b.0 - a.0, b.1 - a.1), (f.0 - e.0, f.1 - e.1));
        let sin = (u.0 * w.1 - u.1 * w.0).abs() / (dist(a, b) * dist(e, f));
        apart.min(lap - apart) > CROSSOVER_APART_M && sin > CROSSOVER_DEG.to_radians().sin()
    };
    let crosses = |i: usize, j: usize| {
        let (a, b, e, f) = (p(i), p(i + 1), p(j), p(j + 1));
        let side = |o: (f64, f64), q: (f64, f64), r: (f64, f64)| {
            (q.0 - o.0) * (r.1 - o.1) - (q.1 - o.1) * (r.0 - o.0)
        };
        side(a, b, e) * side(a, b, f) < 0.0 && side(e, f, a) * side(e, f, b) < 0.0
    };
    for i in 0..n {
        for j in i + 2..n {
            if (j + 1) % n == i {
                continue;
            }
            if crosses(i, j) && !crossover(i, j) {
                return Err(TrackError::SelfCrossing {
                    file: file.into(),
                    line_a: line(i),
                    line_b: line(j),
                });
            }
        }
    }
    Ok(())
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
    let mut c = parse_points(&padded, file)?;
    c.w_right
        .iter_mut()
        .chain(c.w_left.iter_mut())
        .for_each(|w| *w = f64::NAN);
    check(&c, file, false)?;
    Ok(c)
}

/// Race lines of the shipped circuits (`runtime/data/racelines/`, LGPL-3.0).
pub const BUILT_IN_LINES: [(&str, &str); 14] = [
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
    (
        "Shanghai",
        include_str!("../../data/racelines/Shanghai.csv"),
    ),
    ("Suzuka", include_str!("../../data/racelines/Suzuka.csv")),
    (
        "Hockenheim",
        include_str!("../../data/racelines/Hockenheim.csv"),
    ),
    (
        "Nuerburgring",
        include_str!("../../data/racelines/Nuerburgring.csv"),
    ),
    (
        "Budapest",
        include_str!("../../data/racelines/Budapest.csv"),
    ),
    (
        "SaoPaulo",
        include_str!("../../data/racelines/SaoPaulo.csv"),
    ),
    ("Monza", include_str!("../../data/racelines/Monza.csv")),
    (
        "BrandsHatch",
        include_str!("../../data/racelines/BrandsHatch.csv"),
    ),
    (
        "Oschersleben",
        include_str!("../../data/racelines/Oschersleben.csv"),
    ),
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

/// The circuits shipped with bike-aim (`runtime/data/tracks/`, LGPL-3.0):
/// the 14 of the TUMFTM racetrack database, where motorcycles race or
/// raced (the rider finishes all 14, 21 laps, seeds 1-10: README, "The
/// rider on every circuit").
pub const BUILT_IN: [(&str, &str); 14] = [
    ("Sepang", include_str!("../../data/tracks/Sepang.csv")),
    ("Catalunya", include_str!("../../data/tracks/Catalunya.csv")),
    (
        "Silverstone",
        include_str!("../../data/tracks/Silverstone.csv"),
    ),
    ("Spielberg", include_str!("../../data/tracks/Spielberg.csv")),
    ("Austin", include_str!("../../data/tracks/Austin.csv")),
    ("Shanghai", include_str!("../../data/tracks/Shanghai.csv")),
    ("Suzuka", include_str!("../../data/tracks/Suzuka.csv")),
    (
        "Hockenheim",
        include_str!("../../data/tracks/Hockenheim.csv"),
    ),
    (
        "Nuerburgring",
        include_str!("../../data/tracks/Nuerburgring.csv"),
    ),
    ("Budapest", include_str!("../../data/tracks/Budapest.csv")),
    ("SaoPaulo", include_str!("../../data/tracks/SaoPaulo.csv")),
    ("Monza", include_str!("../../data/tracks/Monza.csv")),
    (
        "BrandsHatch",
        include_str!("../../data/tracks/BrandsHatch.csv"),
    ),
    (
        "Oschersleben",
        include_str!("../../data/tracks/Oschersleben.csv"),
    ),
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
