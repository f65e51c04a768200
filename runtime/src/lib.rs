//! # runtime
//!
//! The engine of bike-aim: what every stage after the generator needs from
//! the generated equations of motion. Evaluation of every model quantity at
//! a state ([`evaluator`]), forward integration ([`integrate`]) with the
//! blocked mass-matrix solve ([`mass_solve`]), the static geometry
//! ([`geometry`]), the force elements
//! ([`forces`]) assembled on a road ([`bike`]), and circuits ([`track`]).
//!
//! The stages built on it are crates of their own: the race simulator
//! (`sim`), telemetry (`telemetry`), the identification (`identify`), its
//! report (`report`) and the `bike-aim` binary; ARCHITECTURE.md gives what
//! each may depend on.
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

pub mod bike;
pub mod constrained;
pub mod evaluator;
pub mod forces;
pub mod geometry;
pub mod integrate;
pub mod kane;
pub mod mass_solve;
pub mod team;
pub mod track;
