//! # sim
//!
//! The race simulator, the identification's test bench: the quasi-steady
//! lap plan ([`lapsim`]), steady-turn trims ([`trim`]), linear stability
//! ([`stability`]), the circle-holding rider ([`rider`]), the racing
//! rider's gain schedule ([`schedule`]), the race loop with its racing
//! rider, set-up and recorder ([`race`]), what the logger's sensors read
//! ([`sensors`]) and their noise model ([`sensor_model`]), the readings'
//! text ([`decimal`]), the race's ground-truth file ([`truth_table`]). Built on the engine (`runtime`);
//! writes `telemetry`.
#![warn(missing_docs)]

pub mod decimal;
pub mod lapsim;
pub mod race;
pub mod rider;
pub mod schedule;
pub mod sensor_model;
pub mod sensors;
pub mod stability;
pub mod trim;
pub mod truth;
pub mod truth_table;
