//! A race's true bike: the shipped parameters with each toleranced one
//! drawn from its tolerance (`model-spec/racebike-tolerances.toml`: one
//! standard deviation each, normal, truncated at 2.5 of them), seeded per
//! race. The simulator rides the drawn bike; the identification knows only
//! the nominal one, so a recovery test is not run on the very parameters
//! the identification assumes (the "inverse crime").

use model_spec::paramfile::ParamFile;
use model_spec::tolerances::Tolerances;
use model_spec::units::parse_unit;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use runtime::team::{TeamBike, TeamError, UsedParam, team_bike};
use serde::Serialize;

pub use runtime::team::{TOLERANCES_FILE, TOLERANCES_LABEL};

/// Draws are truncated at this many standard deviations (a drawn mass or
/// stiffness stays positive and a drawn bike stays a plausible one).
pub const TRUNCATION: f64 = 2.5;

/// The stream of the random generator the draw uses, apart from the
/// rider's and the sensors' (the same seed drives all three).
const STREAM: u64 = 0x7255_7468_0000_0011;

/// One drawn parameter, as summary.json lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DrawnParam {
    /// Name.
    pub name: String,
    /// The nominal (shipped) value, SI.
    pub nominal: f64,
    /// The race's true value, SI.
    pub value: f64,
    /// SI unit.
    pub unit: String,
    /// One standard deviation, SI.
    pub sd: f64,
    /// Where the tolerance comes from.
    pub source: String,
}

/// Why a true bike cannot be drawn.
#[derive(Debug, thiserror::Error)]
pub enum TruthError {
    /// The tolerance file is bad (file, line, column).
    #[error(transparent)]
    Tolerances(Box<model_spec::SpecError>),
    /// The drawn parameters cannot make a bike.
    #[error(transparent)]
    Bike(#[from] TeamError),
}

/// The shipped tolerances, parsed and checked against the parameters.
pub fn shipped_tolerances() -> Result<Tolerances, TruthError> {
    Tolerances::parse(TOLERANCES_FILE, TOLERANCES_LABEL).map_err(TruthError::Tolerances)
}

/// The true bike of race `seed`: every parameter of `tolerances` drawn
/// about its nominal value ([`draw`]); the others nominal. Returns the bike
/// and the drawn parameters in the file's order.
pub fn drawn_bike(
    tolerances: &Tolerances,
    seed: u64,
) -> Result<(TeamBike, Vec<DrawnParam>), TruthError> {
    let nominal = team_bike(None)?;
    tolerances
        .check(&nominal.dims())
        .map_err(TruthError::Tolerances)?;
    let drawn = draw(tolerances, &nominal.used, seed);
    let mut overlay = String::from("[parameters]\n");
    for (d, t) in drawn.iter().zip(&tolerances.entries) {
        let used = nominal
            .used
            .iter()
            .find(|u| u.name == d.name)
            .expect("drawn from the parameters in use");
        // Written in the unit the nominal value is written in, to full
        // precision (an f64's shortest round-trip digits).
        let unit = used
            .written
            .trim()
            .split_once(char::is_whitespace)
            .map_or("", |(_, u)| u.trim());
        let scale = if unit.is_empty() {
            1.0
        } else {
            parse_unit(unit).map_or(1.0, |(s, _)| s)
        };
        overlay.push_str(&format!(
            "{} = {{ value = \"{:?} {unit}\", source = \"drawn for seed {seed}, sd {}\" }}\n",
            d.name,
            d.value / scale,
            t.written
        ));
    }
    let over = ParamFile::parse(&overlay, &format!("the true bike of seed {seed}"))
        .map_err(TruthError::Tolerances)?;
    Ok((team_bike(Some(&over))?, drawn))
}

/// [`drawn_bike`] within the shipped tolerances ([`shipped_tolerances`]):
/// the true bike of `simulate --truth drawn` for race `seed`.
pub fn shipped_drawn_bike(seed: u64) -> Result<(TeamBike, Vec<DrawnParam>), TruthError> {
    drawn_bike(&shipped_tolerances()?, seed)
}

/// The draw of race `seed`: each parameter of `tolerances` (all named in
/// `used`, as [`Tolerances::check`] ensures) at its nominal value plus its
/// standard deviation times a standard normal number truncated at
/// [`TRUNCATION`], in the file's order, from a generator seeded by `seed`
/// alone.
pub fn draw(tolerances: &Tolerances, used: &[UsedParam], seed: u64) -> Vec<DrawnParam> {
    let mut rng = StdRng::seed_from_u64(seed ^ STREAM);
    tolerances
        .entries
        .iter()
        .filter_map(|t| {
            let u = used.iter().find(|u| u.name == t.name)?;
            let sd = t.sd(u.value);
            let z = loop {
                let z: f64 = StandardNormal.sample(&mut rng);
                if z.abs() <= TRUNCATION {
                    break z;
                }
            };
            Some(DrawnParam {
                name: t.name.clone(),
                nominal: u.value,
                value: u.value + sd * z,
                unit: u.unit.clone(),
                sd,
                source: t.source.clone(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Over 400 races each parameter's draw, in its own standard
    /// deviations, has the mean and spread of a standard normal truncated
    /// at 2.5 (mean 0, sd 0.946) and never leaves the truncation; a seed
    /// always draws the same bike, two seeds different ones.
    #[test]
    fn draws_follow_the_tolerances() {
        let tolerances = shipped_tolerances().unwrap();
        let nominal = team_bike(None).unwrap();
        tolerances.check(&nominal.dims()).unwrap();
        let n = 400;
        let draws: Vec<Vec<DrawnParam>> = (0..n)
            .map(|s| draw(&tolerances, &nominal.used, s))
            .collect();
        assert_eq!(draws[0].len(), tolerances.entries.len());
        assert_eq!(draws[7], draw(&tolerances, &nominal.used, 7));
        assert_ne!(draws[7], draws[8]);
        for k in 0..tolerances.entries.len() {
            let z: Vec<f64> = draws
                .iter()
                .map(|d| (d[k].value - d[k].nominal) / d[k].sd)
                .collect();
            let mean = z.iter().sum::<f64>() / n as f64;
            let sd = (z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
            let name = &draws[0][k].name;
            assert!(z.iter().all(|x| x.abs() <= TRUNCATION), "{name}");
            // 4 standard errors of the mean (0.946 / 20) and of the sd.
            assert!(mean.abs() < 0.19, "{name}: mean {mean}");
            assert!((sd - 0.946).abs() < 0.14, "{name}: sd {sd}");
        }
    }

    /// The drawn bike carries the drawn values: a multibody parameter (the
    /// chassis mass), a force element's (the rear tyre's radial stiffness)
    /// and the air (its density follows the drawn temperature and
    /// pressure).
    #[test]
    fn the_drawn_bike_is_built_from_the_draw() {
        let tolerances = shipped_tolerances().unwrap();
        let (bike, drawn) = drawn_bike(&tolerances, 3).unwrap();
        let value = |n: &str| drawn.iter().find(|d| d.name == n).unwrap().value;
        let m_c = bike.bike.model.params().m_C;
        assert!((m_c - value("m_C")).abs() < 1e-12 * m_c, "{m_c}");
        assert!(m_c != 180.0);
        let c_z = bike.bike.tyre_h.c_z;
        assert!((c_z - value("tyre_H_c_z")).abs() < 1e-9 * c_z, "{c_z}");
        let air = &bike.bike.air;
        assert_eq!(air.temperature, value("air_temperature"));
        assert_eq!(air.pressure, value("air_pressure"));
        // Ideal gas, R of dry air: an independent reading of the density.
        let rho = air.pressure / (287.05 * air.temperature);
        assert!(
            (air.density() - rho).abs() < 1e-3 * rho,
            "{} vs {rho}",
            air.density()
        );
        let nominal = team_bike(None).unwrap().bike;
        assert!(air.density() != nominal.air.density());
    }
}
