//! # runtime
//!
//! Uses the generated equations of motion: evaluation of every model
//! quantity at a state ([`evaluator`], compiled or interpreted), the
//! `bike-aim eval` seam ([`eval`]), forward integration ([`integrate`]),
//! and an independent nalgebra route to the same quantities
//! ([`reference`](mod@reference)) that the tests and benchmarks compare against.
//!
//! Forward simulation: force elements ([`forces`]) assembled on a road
//! ([`bike`]), circuits ([`track`]), the quasi-steady lap plan ([`lapsim`]),
//! steady-turn trims ([`trim`]), linear stability ([`stability`]) and the
//! circle-holding rider ([`rider`]); what a logger records ([`logger`],
//! [`gps`]) and its CSV form ([`telemetry`]).
//!
//! Identification: the AIM core ([`aim`]), race-data analysis
//! ([`analysis`]) and regression fits ([`fit`]).
//!
//! ```
//! use runtime::evaluator::{Compiled, Evaluator};
//! let bike = Compiled::default();
//! let mut y = vec![0.0; 12];
//! y[3] = 1.0;
//! let e = bike.evaluate(&y, &[0.0; 11]);
//! assert_eq!(e.m[0][0], 224.0);
//! ```
#![warn(missing_docs)]

pub mod aim;
pub mod aim_loads;
pub mod analysis;
pub mod bike;
pub mod cli;
pub mod eval;
pub mod evaluator;
pub mod fit;
pub mod forces;
pub mod gps;
pub mod identify;
pub mod identify_command;
pub mod integrate;
pub mod lapsim;
pub mod logger;
pub mod mass_solve;
pub mod prep;
pub mod race;
pub mod raster;
pub mod reference;
pub mod report;
pub mod representative;
pub mod rider;
pub mod schedule;
pub mod smooth;
pub mod stability;
pub mod telemetry;
pub mod track;
pub mod trim;
pub mod zeros;
