//! Parameter files: named quantities with units and a stated source, for
//! the force elements and environment that the multibody spec does not
//! describe (tyres, suspension, drive line, aerodynamics, air).
//!
//! ```toml
//! [parameters]
//! rho_air = "1.225 kg/m^3"                                   # bare form
//! c_z_H = { value = "190 kN/m", source = "Table 4.1 range" } # with its source
//! ```
//!
//! Values are converted to SI on load; a consumer asks for each parameter
//! with the dimension it needs, and a missing or inconsistent one is an
//! error pointing at the file.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

use crate::error::{Problem, SpecError};
use crate::units::{Dim, parse_quantity};

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawEntry {
    Bare(String),
    Full {
        value: String,
        source: String,
    },
    Table {
        x: String,
        y: String,
        points: Vec<[f64; 2]>,
        source: String,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    parameters: BTreeMap<Spanned<String>, Spanned<RawEntry>>,
}

/// One parameter of a parameter file.
#[derive(Clone, Debug, PartialEq)]
pub struct FileParam {
    /// Name.
    pub name: String,
    /// SI value.
    pub value: f64,
    /// Dimension.
    pub dim: Dim,
    /// As written.
    pub written: String,
    /// Where the default comes from (empty for the bare form).
    pub source: String,
    /// Span of the name.
    pub span: std::ops::Range<usize>,
}

/// A tabulated curve `y(x)` of a parameter file, SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct FileTable {
    /// Name.
    pub name: String,
    /// Points (x, y), SI.
    pub points: Vec<(f64, f64)>,
    /// Dimensions of x and y.
    pub dims: (Dim, Dim),
    /// Where it comes from.
    pub source: String,
    /// Span of the name.
    pub span: std::ops::Range<usize>,
}

/// A parsed parameter file.
#[derive(Clone, Debug)]
pub struct ParamFile {
    /// Parameters in file order.
    pub params: Vec<FileParam>,
    /// Tabulated curves in file order.
    pub tables: Vec<FileTable>,
    path: String,
    src: String,
}

impl ParamFile {
    /// Parses parameter-file text; `path` names it in messages.
    pub fn parse(src: &str, path: &str) -> Result<ParamFile, Box<SpecError>> {
        let fail = |problems: Vec<Problem>| SpecError::new(path, src, problems);
        let raw: RawFile = toml::from_str(src).map_err(|e| fail(vec![Problem::syntax(&e)]))?;
        let mut params = Vec::new();
        let mut tables = Vec::new();
        let mut problems = Vec::new();
        for (k, v) in &raw.parameters {
            let (value, source) = match v.get_ref() {
                RawEntry::Bare(v) => (v, String::new()),
                RawEntry::Full { value, source } => (value, source.clone()),
                RawEntry::Table {
                    x,
                    y,
                    points,
                    source,
                } => {
                    let at = (v.span().start, v.span().len()).into();
                    match (crate::units::parse_unit(x), crate::units::parse_unit(y)) {
                        (Ok((sx, dx)), Ok((sy, dy))) => {
                            if points.windows(2).any(|w| !(w[1][0] > w[0][0])) {
                                problems.push(Problem::Invalid {
                                    message: format!("table `{}`: x must increase", k.get_ref()),
                                    at,
                                    label: "not increasing".into(),
                                });
                            }
                            tables.push(FileTable {
                                name: k.get_ref().clone(),
                                points: points.iter().map(|p| (p[0] * sx, p[1] * sy)).collect(),
                                dims: (dx, dy),
                                source: source.clone(),
                                span: k.span(),
                            });
                        }
                        (Err(e), _) | (_, Err(e)) => problems.push(Problem::BadQuantity {
                            text: format!("{x} / {y}"),
                            reason: e.to_string(),
                            at,
                        }),
                    }
                    continue;
                }
            };
            match parse_quantity(value) {
                Ok(q) => params.push(FileParam {
                    name: k.get_ref().clone(),
                    value: q.si,
                    dim: q.dim,
                    written: value.clone(),
                    source,
                    span: k.span(),
                }),
                Err(e) => problems.push(Problem::BadQuantity {
                    text: value.clone(),
                    reason: e.to_string(),
                    at: (v.span().start, v.span().len()).into(),
                }),
            }
        }
        if !problems.is_empty() {
            return Err(fail(problems));
        }
        params.sort_by_key(|p| p.span.start);
        Ok(ParamFile {
            params,
            tables,
            path: path.into(),
            src: src.into(),
        })
    }

    /// The points of table `name`, whose columns must have the dimensions
    /// of `x_unit` and `y_unit`.
    pub fn table(
        &self,
        name: &str,
        x_unit: &str,
        y_unit: &str,
    ) -> Result<Vec<(f64, f64)>, Box<SpecError>> {
        let want = (Dim::of(x_unit), Dim::of(y_unit));
        let fail = |p: Problem| SpecError::new(&self.path, &self.src, vec![p]);
        match self.tables.iter().find(|t| t.name == name) {
            Some(t) if t.dims == want && t.points.len() >= 2 => Ok(t.points.clone()),
            Some(t) => Err(fail(Problem::Invalid {
                message: format!(
                    "table `{name}` needs at least 2 points of ({x_unit}, {y_unit}), has {} in ({}, {})",
                    t.points.len(),
                    t.dims.0,
                    t.dims.1
                ),
                at: (t.span.start, t.span.len()).into(),
                label: "wrong units or too few points".into(),
            })),
            None => Err(fail(Problem::Invalid {
                message: format!("missing table `{name}` ({x_unit} -> {y_unit})"),
                at: (0, 0).into(),
                label: "add it under [parameters]".into(),
            })),
        }
    }

    /// A parameter file compiled into a binary, parsed once per process
    /// into `cell` (the bike, the rider, the logger and the identification
    /// all read the shipped files).
    pub fn parse_once(
        cell: &'static std::sync::OnceLock<Result<ParamFile, Box<SpecError>>>,
        text: &str,
        path: &str,
    ) -> Result<&'static ParamFile, &'static SpecError> {
        cell.get_or_init(|| ParamFile::parse(text, path))
            .as_ref()
            .map_err(|e| &**e)
    }

    /// The count `name`: a dimensionless whole number of at least 1.
    pub fn get_count(&self, name: &str) -> Result<usize, Box<SpecError>> {
        let v = self.get(name, "1")?;
        if v >= 1.0 && v.fract() == 0.0 && v < 1e9 {
            return Ok(v as usize);
        }
        let p = self
            .params
            .iter()
            .find(|p| p.name == name)
            .expect("get found it");
        Err(SpecError::new(
            &self.path,
            &self.src,
            vec![Problem::Invalid {
                message: format!("`{name}` must be a whole number of at least 1, is {v}"),
                at: (p.span.start, p.span.len()).into(),
                label: "a count".into(),
            }],
        ))
    }

    /// `self` with the entries of `over` in place of its own: a team's
    /// values for the shipped defaults. Names in `extra` (with their
    /// dimensions: the multibody spec's parameters) may appear in `over`
    /// too and are returned apart. Every name neither knows (with the
    /// closest known one) and every dimension unlike the default's is an
    /// error at its place in `over`; nothing is half applied.
    pub fn overlay<'o>(
        &self,
        over: &'o ParamFile,
        extra: &[(&str, Dim)],
    ) -> Result<(ParamFile, Vec<&'o FileParam>), Box<SpecError>> {
        let mut merged = ParamFile {
            params: self.params.clone(),
            tables: self.tables.clone(),
            path: self.path.clone(),
            src: self.src.clone(),
        };
        let mut apart = Vec::new();
        let mut problems = Vec::new();
        let known = || {
            self.params
                .iter()
                .map(|p| p.name.as_str())
                .chain(self.tables.iter().map(|t| t.name.as_str()))
                .chain(extra.iter().map(|e| e.0))
        };
        let wrong_dim =
            |name: &str, have: Dim, want: Dim, span: &std::ops::Range<usize>| Problem::Invalid {
                message: format!("`{name}` is in {have} but the default is in {want}"),
                at: (span.start, span.len()).into(),
                label: format!("needs {want}"),
            };
        for p in &over.params {
            let source = format!("{}: {}", over.path, p.source);
            if let Some(base) = merged.params.iter_mut().find(|b| b.name == p.name) {
                if base.dim != p.dim {
                    problems.push(wrong_dim(&p.name, p.dim, base.dim, &p.span));
                } else {
                    *base = FileParam {
                        source,
                        span: base.span.clone(),
                        ..p.clone()
                    };
                }
            } else if let Some((_, dim)) = extra.iter().find(|e| e.0 == p.name) {
                if *dim != p.dim {
                    problems.push(wrong_dim(&p.name, p.dim, *dim, &p.span));
                } else {
                    apart.push(p);
                }
            } else {
                problems.push(Problem::Invalid {
                    message: format!("unknown parameter `{}`", p.name),
                    at: (p.span.start, p.span.len()).into(),
                    label: crate::validate::closest(&p.name, known(), "parameter"),
                });
            }
        }
        for t in &over.tables {
            match merged.tables.iter_mut().find(|b| b.name == t.name) {
                Some(base) if base.dims == t.dims => {
                    *base = FileTable {
                        source: format!("{}: {}", over.path, t.source),
                        span: base.span.clone(),
                        ..t.clone()
                    };
                }
                Some(base) => problems.push(Problem::Invalid {
                    message: format!(
                        "table `{}` is in ({}, {}) but the default is in ({}, {})",
                        t.name, t.dims.0, t.dims.1, base.dims.0, base.dims.1
                    ),
                    at: (t.span.start, t.span.len()).into(),
                    label: "wrong units".into(),
                }),
                None => problems.push(Problem::Invalid {
                    message: format!("unknown table `{}`", t.name),
                    at: (t.span.start, t.span.len()).into(),
                    label: crate::validate::closest(&t.name, known(), "parameter"),
                }),
            }
        }
        if !problems.is_empty() {
            return Err(SpecError::new(&over.path, &over.src, problems));
        }
        Ok((merged, apart))
    }

    /// An error at entry `p` of this file.
    pub fn error_at(
        &self,
        p: &FileParam,
        message: impl Into<String>,
        label: impl Into<String>,
    ) -> Box<SpecError> {
        SpecError::new(
            &self.path,
            &self.src,
            vec![Problem::Invalid {
                message: message.into(),
                at: (p.span.start, p.span.len()).into(),
                label: label.into(),
            }],
        )
    }

    /// How messages name the file.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The SI value of `name`, which must have the dimension of `unit`
    /// (e.g. `"N/m"`).
    pub fn get(&self, name: &str, unit: &str) -> Result<f64, Box<SpecError>> {
        let want = Dim::of(unit);
        let fail = |p: Problem| SpecError::new(&self.path, &self.src, vec![p]);
        match self.params.iter().find(|p| p.name == name) {
            Some(p) if p.dim == want => Ok(p.value),
            Some(p) => Err(fail(Problem::Invalid {
                message: format!(
                    "inconsistent unit: `{name}` is in {} but needs {want}",
                    p.dim
                ),
                at: (p.span.start, p.span.len()).into(),
                label: format!("expected {unit}"),
            })),
            None => Err(fail(Problem::Invalid {
                message: format!("missing parameter `{name}` [{unit}]"),
                at: (0, 0).into(),
                label: "add it under [parameters]".into(),
            })),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_both_forms_and_checks_dimensions() {
        let f = ParamFile::parse(
            "[parameters]\nc_z = { value = \"190 kN/m\", source = \"typical\" }\nrho = \"1.225 kg/m^3\"\n",
            "p.toml",
        )
        .unwrap();
        assert_eq!(f.get("c_z", "N/m").unwrap(), 190e3);
        assert_eq!(f.params[0].source, "typical");
        assert_eq!(f.get("rho", "kg/m^3").unwrap(), 1.225);
        let e = f.get("rho", "m").unwrap_err();
        assert!(
            e.render_plain()
                .contains("inconsistent unit: `rho` is in kg m^-3 but needs m")
        );
        assert!(
            f.get("nope", "m")
                .unwrap_err()
                .render_plain()
                .contains("missing parameter `nope` [m]")
        );
        let t = ParamFile::parse("[parameters]\nc = { x = \"rpm\", y = \"N m\", points = [[6000, 60], [12000, 80]], source = \"s\" }\n", "t.toml").unwrap();
        let pts = t.table("c", "rad/s", "N m").unwrap();
        assert!(
            (pts[1].0 - 12000.0 * std::f64::consts::PI / 30.0).abs() < 1e-9 && pts[1].1 == 80.0
        );
        assert!(t.table("c", "m", "N m").is_err());
        let bad = ParamFile::parse("[parameters]\nx = \"3 furlong\"\n", "p.toml").unwrap_err();
        assert!(bad.render_plain().contains("p.toml:2:5"));
    }
}
