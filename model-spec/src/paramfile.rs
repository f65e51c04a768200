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

use miette::NamedSource;
use serde::Deserialize;
use toml::Spanned;

use crate::error::{Problem, SpecError};
use crate::units::{Dim, parse_quantity};

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawEntry {
    Bare(String),
    Full { value: String, source: String },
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

/// A parsed parameter file.
#[derive(Debug)]
pub struct ParamFile {
    /// Parameters in file order.
    pub params: Vec<FileParam>,
    path: String,
    src: String,
}

impl ParamFile {
    /// Parses parameter-file text; `path` names it in messages.
    pub fn parse(src: &str, path: &str) -> Result<ParamFile, Box<SpecError>> {
        let fail = |problems: Vec<Problem>| {
            Box::new(SpecError {
                path: path.into(),
                src: NamedSource::new(path, src.to_string()),
                problems,
            })
        };
        let raw: RawFile = toml::from_str(src).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            fail(vec![Problem::Syntax {
                message: e.message().trim().into(),
                at: (span.start, span.end - span.start).into(),
            }])
        })?;
        let mut params = Vec::new();
        let mut problems = Vec::new();
        for (k, v) in &raw.parameters {
            let (value, source) = match v.get_ref() {
                RawEntry::Bare(v) => (v, String::new()),
                RawEntry::Full { value, source } => (value, source.clone()),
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
            path: path.into(),
            src: src.into(),
        })
    }

    /// The SI value of `name`, which must have the dimension of `unit`
    /// (e.g. `"N/m"`).
    pub fn get(&self, name: &str, unit: &str) -> Result<f64, Box<SpecError>> {
        let want = Dim::of(unit);
        let fail = |p: Problem| {
            Box::new(SpecError {
                path: self.path.clone(),
                src: NamedSource::new(&self.path, self.src.clone()),
                problems: vec![p],
            })
        };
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
        let bad = ParamFile::parse("[parameters]\nx = \"3 furlong\"\n", "p.toml").unwrap_err();
        assert!(bad.render_plain().contains("p.toml:2:5"));
    }
}
