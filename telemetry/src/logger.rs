//! The logger's constants: what a team knows about its own logger and
//! bike to turn raw channels into physical quantities (the rear shock's
//! motion ratio, the swingarm's extension and length, the tyre-pressure and
//! coolant readings a sensor model writes) and the GPS reference.

use crate::gps::Reference;

/// Constant sensor values and geometry of the logger.
#[derive(Clone, Debug, PartialEq)]
pub struct LoggerSetup {
    /// Wheel travel over shock stroke.
    pub rear_shock_ratio: f64,
    /// Swingarm angle at full extension, rad.
    pub theta_s_ext: f64,
    /// Swingarm length (pivot to axle), m.
    pub swingarm_length: f64,
    /// Front and rear tyre pressures, Pa.
    pub tpms: (f64, f64),
    /// Engine coolant temperature, K.
    pub coolant: f64,
    /// GPS reference of the local origin.
    pub gps: Reference,
}

impl LoggerSetup {
    /// The swingarm angle (rad) of a rear stroke reading xSuspR (mm): the
    /// full-extension angle plus the stroke through the shock ratio over
    /// the swingarm's length.
    pub fn swingarm_angle(&self, stroke_mm: f64) -> f64 {
        self.theta_s_ext + stroke_mm / 1e3 * self.rear_shock_ratio / self.swingarm_length
    }

    /// Reads the logger's constants from the force parameter file; the
    /// swingarm length (pivot to axle, m) is the bike's, the GPS reference
    /// the circuit's.
    pub fn from_file(
        f: &model_spec::paramfile::ParamFile,
        swingarm_length: f64,
        gps: Reference,
    ) -> Result<LoggerSetup, Box<model_spec::SpecError>> {
        Ok(LoggerSetup {
            rear_shock_ratio: f.get("rear_shock_ratio", "1")?,
            theta_s_ext: f.get("rear_theta_ext", "rad")?,
            swingarm_length,
            tpms: (f.get("tpms_front", "Pa")?, f.get("tpms_rear", "Pa")?),
            coolant: f.get("engine_coolant", "K")?,
            gps,
        })
    }
}
