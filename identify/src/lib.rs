//! # identify
//!
//! The AIM identification of thesis chapters 5-6, from telemetry alone:
//! the trajectory reconstruction of the whole log ([`reconstruct`]: heading,
//! sideslip and the sensors' zeros), smoothing differentiation
//! ([`smooth`]), data preparation ([`prep`]) and its reuse by neighbouring
//! preparations ([`memo`]), sensor zeros on the straights
//! ([`zeros`]), the tyre-load solve ([`aim_loads`]), the AIM core
//! ([`aim`]), the representative lap ([`representative`]), race-data
//! analysis ([`analysis`]), regression fits ([`fit`]), the fitted curves
//! ([`curves`]), their error budget ([`budget`]), and the whole pipeline
//! ([`pipeline`], re-exported here). It never sees the simulator: what it
//! knows of a race is a [`telemetry::Telemetry`].
#![warn(missing_docs)]

pub mod aim;
pub mod aim_loads;
pub mod analysis;
pub mod budget;
pub mod curves;
pub mod fallback;
pub mod fit;
pub mod memo;
pub mod pipeline;
pub mod prep;
pub mod rate;
pub mod reconstruct;
pub mod representative;
pub mod smooth;
pub mod zeros;

pub use pipeline::{AimSample, FitReport, Identification, IdentifyError, identify};
pub use pipeline::{identify_log, identify_prepared};
