//! A team's own bike without a rebuild: one parameter file whose entries
//! override the multibody spec's parameters (masses, centres of gravity,
//! inertias, geometry, tyre radii) and the force-element file's (tyres,
//! springs and dampers, drive line, aerodynamics, logger constants), with
//! units checked against the defaults' and unknown names answered with the
//! closest known one; and the list of every parameter then in use, with
//! where its value comes from.

use generated::racebike::{Model, ParamError, Params};
use model_spec::SpecError;
use model_spec::paramfile::ParamFile;
use model_spec::units::Dim;

use crate::bike::{Bike, FORCES_LABEL, shipped_forces};

/// Why a team's parameters cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum TeamError {
    /// A bad or unknown entry (with file, line and column).
    #[error(transparent)]
    File(Box<SpecError>),
    /// A shipped file does not parse (a build defect).
    #[error("shipped parameters: {0}")]
    Shipped(String),
    /// The multibody parameters break an assumption of the generated code.
    #[error("{file}: the bike's parameters cannot be used: {source}")]
    Model {
        /// The team's file.
        file: String,
        /// What the generated code rejects.
        source: ParamError,
    },
}

/// One parameter in use.
#[derive(Clone, Debug, PartialEq)]
pub struct UsedParam {
    /// Name.
    pub name: String,
    /// SI value.
    pub value: f64,
    /// Its SI unit.
    pub unit: String,
    /// As written where it comes from.
    pub written: String,
    /// Where it comes from: the spec, the shipped file (with its source),
    /// or the team's file.
    pub source: String,
}

/// The team's bike and the force-element file merged with its values.
#[derive(Debug)]
pub struct TeamBike {
    /// The bike.
    pub bike: Bike,
    /// The force-element file with the team's entries in place.
    pub forces: ParamFile,
    /// Every parameter in use: the spec's, then the force file's.
    pub used: Vec<UsedParam>,
}

/// The built-in bike with `over`'s entries (`None`: the shipped values).
pub fn team_bike(over: Option<&ParamFile>) -> Result<TeamBike, TeamError> {
    let shipped = shipped_forces().map_err(|e| TeamError::Shipped(e.to_string()))?;
    let spec = model_spec::parse(generated::RACEBIKE_SPEC, "model-spec/racebike.toml")
        .map_err(|e| TeamError::Shipped(e.to_string()))?;
    let dims: Vec<(&str, Dim)> = spec
        .base_params()
        .map(|p| (p.name.as_str(), p.dim))
        .collect();
    let empty;
    let over = match over {
        Some(o) => o,
        None => {
            empty = ParamFile::parse("[parameters]\n", "none").map_err(TeamError::File)?;
            &empty
        }
    };
    // A derived parameter follows its definition; a value for it would be
    // silently ignored, so it is refused at its place in the file.
    for p in &over.params {
        if let Some(d) = spec
            .params
            .iter()
            .find(|d| d.name == p.name && d.is_derived())
        {
            return Err(TeamError::File(over.error_at(
                p,
                format!(
                    "`{}` is derived in the spec (`{}`): set the parameters it is computed from",
                    d.name, d.written
                ),
                "derived, cannot be set",
            )));
        }
    }
    let (forces, model_overrides) = shipped.overlay(over, &dims).map_err(TeamError::File)?;
    let mut values = Model::default().params().to_array();
    let mut used = Vec::new();
    for (k, name) in Params::NAMES.iter().enumerate() {
        let sp = spec.params.iter().find(|p| p.name == *name);
        let (written, source) = match model_overrides.iter().find(|p| p.name == *name) {
            Some(p) => {
                values[k] = p.value;
                (
                    p.written.clone(),
                    format!("{}: {}", over_path(over), p.source),
                )
            }
            None => (
                sp.map_or(String::new(), |p| p.written.clone()),
                "model-spec/racebike.toml".into(),
            ),
        };
        used.push(UsedParam {
            name: name.to_string(),
            value: values[k],
            unit: sp.map_or(String::new(), |p| p.dim.to_string()),
            written,
            source,
        });
    }
    let model = Model::new(Params::from_array(&values)).map_err(|source| TeamError::Model {
        file: over_path(over),
        source,
    })?;
    for p in &forces.params {
        used.push(UsedParam {
            name: p.name.clone(),
            value: p.value,
            unit: p.dim.to_string(),
            written: p.written.clone(),
            source: if p.source.starts_with(&over_path(over)) {
                p.source.clone()
            } else {
                format!("{FORCES_LABEL}: {}", p.source)
            },
        });
    }
    let bike = Bike::from_file_and_model(&forces, model).map_err(TeamError::File)?;
    Ok(TeamBike { bike, forces, used })
}

/// The shipped tolerances of the parameters and the sensor zeros (what a
/// team knows of each value: `model_spec::tolerances`): the simulator draws
/// a race's true bike within them, the identification's error budget
/// carries them into its bands.
pub const TOLERANCES_FILE: &str = include_str!("../../model-spec/racebike-tolerances.toml");
/// How messages name it.
pub const TOLERANCES_LABEL: &str = "model-spec/racebike-tolerances.toml";

impl TeamBike {
    /// Every parameter in use with its dimension (the spec's and the
    /// force-element file's), as a tolerance file is checked against.
    pub fn dims(&self) -> Vec<(&str, Dim)> {
        let spec = model_spec::parse(generated::RACEBIKE_SPEC, "model-spec/racebike.toml")
            .expect("the shipped spec parses (tested)");
        self.used
            .iter()
            .filter_map(|u| {
                let dim = spec
                    .params
                    .iter()
                    .find(|p| p.name == u.name)
                    .map(|p| p.dim)
                    .or_else(|| {
                        self.forces
                            .params
                            .iter()
                            .find(|p| p.name == u.name)
                            .map(|p| p.dim)
                    })?;
                Some((u.name.as_str(), dim))
            })
            .collect()
    }

    /// This bike with parameter `name` (of the multibody spec or the
    /// force-element file) at `value` (SI), the rest as they are: a
    /// neighbouring bike, for sensitivities.
    pub fn with_value(&self, name: &str, value: f64) -> Result<TeamBike, TeamError> {
        let mut values = self.bike.model.params().to_array();
        let mut forces = self.forces.clone();
        let source = format!("{name} set to {value:e} (SI)");
        if let Some(k) = Params::NAMES.iter().position(|n| *n == name) {
            values[k] = value;
        } else if let Some(p) = forces.params.iter_mut().find(|p| p.name == name) {
            p.value = value;
            p.source = source.clone();
        } else {
            return Err(TeamError::Shipped(format!("no parameter `{name}`")));
        }
        let model = Model::new(Params::from_array(&values)).map_err(|e| TeamError::Model {
            file: source.clone(),
            source: e,
        })?;
        let bike = Bike::from_file_and_model(&forces, model).map_err(TeamError::File)?;
        let used = self
            .used
            .iter()
            .map(|u| match u.name == name {
                true => UsedParam {
                    value,
                    source: source.clone(),
                    ..u.clone()
                },
                false => u.clone(),
            })
            .collect();
        Ok(TeamBike { bike, forces, used })
    }
}

fn over_path(f: &ParamFile) -> String {
    f.path().to_string()
}
