//! # identify
//!
//! The AIM identification of thesis chapters 5-6, from telemetry alone:
//! smoothing differentiation ([`smooth`]), data preparation ([`prep`]),
//! sensor zeros ([`zeros`]), the tyre-load solve ([`aim_loads`]), the AIM
//! core ([`aim`]), the fitted curves ([`curves`]), the error budget of the curves ([`budget`]), the representative lap ([`representative`]), race-data
//! analysis ([`analysis`]), regression fits ([`fit`]), and the whole
//! pipeline ([`pipeline`], re-exported here). It never sees the simulator:
//! what it knows of a race is a [`telemetry::Telemetry`].
#![warn(missing_docs)]

pub mod aim;
pub mod aim_loads;
pub mod budget;
pub mod curves;
pub mod analysis;
pub mod fallback;
pub mod fit;
pub mod pipeline;
pub mod prep;
pub mod rate;
pub mod reconstruct;
pub mod representative;
pub mod smooth;
pub mod zeros;

pub use pipeline::{AimSample, FitReport, Identification, IdentifyError, identify};
pub use pipeline::{identify_prepared, identify_with_budget};
