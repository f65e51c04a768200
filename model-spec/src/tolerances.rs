//! Tolerances of the bike's parameters: how well a team knows each value,
//! as one standard deviation (absolute, in a unit of the parameter's
//! dimension, or relative, in per cent of the nominal value), with where
//! the figure comes from. The simulator draws a race's true bike within
//! them, so the identification, which knows only the nominal values, is
//! not tested on the very parameters it assumes (issue 11, "no inverse
//! crime").
//!
//! The optional `[sensor_zeros]` table gives, per logger channel, the
//! spread of its zero error (an absolute quantity in any unit of the
//! channel's dimension) and, for a channel whose zero the identification
//! estimates from the data, the spread left after the estimate
//! (`estimated_sd`). The identification's error budget propagates both
//! kinds of entry into its bands.
//!
//! ```toml
//! [tolerances]
//! m_C = { sd = "1.5 kg", source = "two scales, 0.5 kg each, and the fuel load" }
//! tyre_H_c_z = { sd = "8 %", source = "pressure and temperature" }
//!
//! [sensor_zeros]
//! IMU_AccX = { sd = "0.05 m/s^2", source = "accelerometer zero spread" }
//! aSteer = { sd = "0.1 deg", estimated_sd = "0.01 deg", source = "zeroed on the straights" }
//! ```

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

use crate::error::{Problem, SpecError};
use crate::units::{Dim, parse_quantity};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTolerance {
    sd: String,
    source: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawZero {
    sd: String,
    estimated_sd: Option<String>,
    source: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    tolerances: BTreeMap<Spanned<String>, Spanned<RawTolerance>>,
    #[serde(default)]
    sensor_zeros: BTreeMap<Spanned<String>, Spanned<RawZero>>,
}

/// The spread of one logger channel's zero error.
#[derive(Clone, Debug, PartialEq)]
pub struct ZeroTolerance {
    /// Channel name (Table 5.1, GPS or IMU).
    pub channel: String,
    /// One standard deviation of the zero, SI.
    pub sd: f64,
    /// The spread left when the identification estimates this zero from
    /// the data, SI (`None`: it is never estimated).
    pub estimated_sd: Option<f64>,
    /// The dimension of both.
    pub dim: Dim,
    /// `sd` as written.
    pub written: String,
    /// Where the figures come from.
    pub source: String,
    /// Span of the name in the file.
    pub span: std::ops::Range<usize>,
}

/// One standard deviation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Spread {
    /// In SI units of `dim`.
    Absolute {
        /// SI value.
        si: f64,
        /// Its dimension (must be the parameter's).
        dim: Dim,
    },
    /// A fraction of the nominal value (`"5 %"` is 0.05).
    Relative(f64),
}

/// One parameter's tolerance.
#[derive(Clone, Debug, PartialEq)]
pub struct Tolerance {
    /// Parameter name (of the multibody spec or the force-element file).
    pub name: String,
    /// One standard deviation.
    pub spread: Spread,
    /// As written.
    pub written: String,
    /// Where the figure comes from.
    pub source: String,
    /// Span of the name in the file.
    pub span: std::ops::Range<usize>,
}

impl Tolerance {
    /// The standard deviation in SI units about `nominal` (SI).
    pub fn sd(&self, nominal: f64) -> f64 {
        match self.spread {
            Spread::Absolute { si, .. } => si,
            Spread::Relative(f) => f * nominal.abs(),
        }
    }
}

/// A parsed tolerance file.
#[derive(Debug)]
pub struct Tolerances {
    /// Tolerances in file order.
    pub entries: Vec<Tolerance>,
    /// Sensor zero spreads in file order.
    pub zeros: Vec<ZeroTolerance>,
    path: String,
    src: String,
}

impl Tolerances {
    /// Parses tolerance-file text; `path` names it in messages. Every
    /// spread must be a positive number with a unit or `%`.
    pub fn parse(src: &str, path: &str) -> Result<Tolerances, Box<SpecError>> {
        let fail = |problems: Vec<Problem>| SpecError::new(path, src, problems);
        let raw: RawFile = toml::from_str(src).map_err(|e| fail(vec![Problem::syntax(&e)]))?;
        let mut entries = Vec::new();
        let mut problems = Vec::new();
        for (k, v) in &raw.tolerances {
            let text = v.get_ref().sd.trim();
            let at = (v.span().start, v.span().len()).into();
            let spread = match text.strip_suffix('%') {
                Some(pc) => pc
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|f| f.is_finite())
                    .map(|f| Spread::Relative(f / 100.0))
                    .ok_or("not a number before `%`".to_string()),
                None => parse_quantity(text)
                    .map(|q| Spread::Absolute {
                        si: q.si,
                        dim: q.dim,
                    })
                    .map_err(|e| e.to_string()),
            };
            match spread {
                Ok(s) if sd_of(&s) > 0.0 => entries.push(Tolerance {
                    name: k.get_ref().clone(),
                    spread: s,
                    written: text.to_string(),
                    source: v.get_ref().source.clone(),
                    span: k.span(),
                }),
                Ok(_) => problems.push(Problem::Invalid {
                    message: format!("tolerance of `{}` must be positive", k.get_ref()),
                    at,
                    label: "not positive".into(),
                }),
                Err(reason) => problems.push(Problem::BadQuantity {
                    text: text.to_string(),
                    reason,
                    at,
                }),
            }
        }
        let mut zeros = Vec::new();
        for (k, v) in &raw.sensor_zeros {
            let at = (v.span().start, v.span().len()).into();
            let quantity = |text: &str| match parse_quantity(text.trim()) {
                Ok(q) if q.si > 0.0 => Ok(q),
                Ok(_) => Err(Problem::Invalid {
                    message: format!("zero spread of `{}` must be positive", k.get_ref()),
                    at,
                    label: "not positive".into(),
                }),
                Err(e) => Err(Problem::BadQuantity {
                    text: text.trim().to_string(),
                    reason: e.to_string(),
                    at,
                }),
            };
            let raw = v.get_ref();
            let sd = quantity(&raw.sd);
            let estimated = raw.estimated_sd.as_deref().map(quantity).transpose();
            match (sd, estimated) {
                (Ok(sd), Ok(est)) => {
                    if let Some(e) = &est
                        && e.dim != sd.dim
                    {
                        problems.push(Problem::Invalid {
                            message: format!(
                                "`{}`: estimated_sd is in {} but sd is in {}",
                                k.get_ref(),
                                e.dim,
                                sd.dim
                            ),
                            at,
                            label: format!("needs {}", sd.dim),
                        });
                        continue;
                    }
                    zeros.push(ZeroTolerance {
                        channel: k.get_ref().clone(),
                        sd: sd.si,
                        estimated_sd: est.map(|e| e.si),
                        dim: sd.dim,
                        written: raw.sd.trim().to_string(),
                        source: raw.source.clone(),
                        span: k.span(),
                    })
                }
                (Err(p), _) | (_, Err(p)) => problems.push(p),
            }
        }
        if !problems.is_empty() {
            return Err(fail(problems));
        }
        entries.sort_by_key(|t| t.span.start);
        zeros.sort_by_key(|t| t.span.start);
        Ok(Tolerances {
            entries,
            zeros,
            path: path.into(),
            src: src.into(),
        })
    }

    /// Checks every entry against the parameters that exist (`known`:
    /// names with their dimensions): an unknown name (with the closest
    /// known one) or an absolute spread in another dimension is an error at
    /// its place in the file, all reported together.
    pub fn check(&self, known: &[(&str, Dim)]) -> Result<(), Box<SpecError>> {
        let mut problems = Vec::new();
        for t in &self.entries {
            let at = (t.span.start, t.span.len()).into();
            match known.iter().find(|k| k.0 == t.name) {
                None => problems.push(Problem::Invalid {
                    message: format!("unknown parameter `{}`", t.name),
                    at,
                    label: crate::validate::closest(
                        &t.name,
                        known.iter().map(|k| k.0),
                        "parameter",
                    ),
                }),
                Some((_, dim)) => {
                    if let Spread::Absolute { dim: d, .. } = t.spread
                        && d != *dim
                    {
                        problems.push(Problem::Invalid {
                            message: format!(
                                "the tolerance of `{}` is in {d} but the parameter is in {dim}",
                                t.name
                            ),
                            at,
                            label: format!("needs {dim} or %"),
                        });
                    }
                }
            }
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(SpecError::new(&self.path, &self.src, problems))
        }
    }

    /// Checks every sensor zero against the channels that exist (`known`:
    /// names with the dimension of their logger unit), as [`Self::check`]
    /// does the parameters.
    pub fn check_zeros(&self, known: &[(&str, Dim)]) -> Result<(), Box<SpecError>> {
        let mut problems = Vec::new();
        for z in &self.zeros {
            let at = (z.span.start, z.span.len()).into();
            match known.iter().find(|k| k.0 == z.channel) {
                None => problems.push(Problem::Invalid {
                    message: format!("unknown channel `{}`", z.channel),
                    at,
                    label: crate::validate::closest(
                        &z.channel,
                        known.iter().map(|k| k.0),
                        "channel",
                    ),
                }),
                Some((_, dim)) if *dim != z.dim => problems.push(Problem::Invalid {
                    message: format!(
                        "the zero spread of `{}` is in {} but the channel is in {dim}",
                        z.channel, z.dim
                    ),
                    at,
                    label: format!("needs {dim}"),
                }),
                Some(_) => {}
            }
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(SpecError::new(&self.path, &self.src, problems))
        }
    }

    /// How messages name the file.
    pub fn path(&self) -> &str {
        &self.path
    }
}

fn sd_of(s: &Spread) -> f64 {
    match *s {
        Spread::Absolute { si, .. } => si,
        Spread::Relative(f) => f,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absolute_and_relative_spreads_are_read_in_si() {
        let t = Tolerances::parse(
            "[tolerances]\nm_C = { sd = \"1.5 kg\", source = \"scales\" }\nz = { sd = \"5 mm\", source = \"tilt\" }\nk = { sd = \"8 %\", source = \"x\" }\n",
            "t.toml",
        )
        .unwrap();
        assert_eq!(t.entries.len(), 3);
        assert_eq!(t.entries[0].sd(180.0), 1.5);
        assert!((t.entries[1].sd(0.2) - 0.005).abs() < 1e-15);
        assert!((t.entries[2].sd(-200e3) - 16e3).abs() < 1e-9);
        let known = [("m_C", Dim::MASS), ("z", Dim::LENGTH), ("k", Dim::ONE)];
        t.check(&known).unwrap();
    }

    #[test]
    fn bad_entries_are_named_at_their_place() {
        let e = Tolerances::parse(
            "[tolerances]\nm_C = { sd = \"-1 kg\", source = \"s\" }\nz = { sd = \"abc %\", source = \"s\" }\n",
            "t.toml",
        )
        .unwrap_err();
        let text = format!("{:?}", miette::Report::new(*e));
        assert!(text.contains("must be positive"), "{text}");
        assert!(text.contains("abc"), "{text}");
        let t = Tolerances::parse(
            "[tolerances]\nm_c = { sd = \"1 kg\", source = \"s\" }\nz = { sd = \"1 kg\", source = \"s\" }\n",
            "t.toml",
        )
        .unwrap();
        let e = t
            .check(&[("m_C", Dim::MASS), ("z", Dim::LENGTH)])
            .unwrap_err();
        let text = format!("{:?}", miette::Report::new(*e));
        assert!(text.contains("unknown parameter `m_c`"), "{text}");
        assert!(text.contains("m_C"), "{text}");
        assert!(
            text.contains("is in kg but the parameter is in m"),
            "{text}"
        );
    }

    #[test]
    fn sensor_zeros_are_read_in_si_and_checked_against_the_channels() {
        let t = Tolerances::parse(
            "[tolerances]\n[sensor_zeros]\nIMU_AccX = { sd = \"0.05 m/s^2\", source = \"s\" }\naSteer = { sd = \"0.1 deg\", estimated_sd = \"0.01 deg\", source = \"s\" }\n",
            "t.toml",
        )
        .unwrap();
        assert_eq!(t.zeros.len(), 2);
        assert_eq!(t.zeros[0].channel, "IMU_AccX");
        assert_eq!(t.zeros[0].sd, 0.05);
        assert_eq!(t.zeros[0].estimated_sd, None);
        assert!((t.zeros[1].sd - 0.1f64.to_radians()).abs() < 1e-15);
        assert!((t.zeros[1].estimated_sd.unwrap() - 0.01f64.to_radians()).abs() < 1e-15);
        let acc = parse_quantity("1 m/s^2").unwrap().dim;
        t.check_zeros(&[("IMU_AccX", acc), ("aSteer", Dim::ANGLE)])
            .unwrap();
        let e = t
            .check_zeros(&[("IMU_AccY", acc), ("aSteer", acc)])
            .unwrap_err();
        let text = format!("{:?}", miette::Report::new(*e));
        assert!(text.contains("unknown channel `IMU_AccX`"), "{text}");
        assert!(text.contains("IMU_AccY"), "{text}");
        assert!(text.contains("but the channel is in"), "{text}");
        let e = Tolerances::parse(
            "[tolerances]\n[sensor_zeros]\naLean = { sd = \"0 deg\", source = \"s\" }\nx = { sd = \"1 mm\", estimated_sd = \"1 kg\", source = \"s\" }\n",
            "t.toml",
        )
        .unwrap_err();
        let text = format!("{:?}", miette::Report::new(*e));
        assert!(text.contains("must be positive"), "{text}");
        assert!(text.contains("estimated_sd is in kg"), "{text}");
    }
}
