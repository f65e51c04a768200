//! Integration tests of the engine: the generated racebike against the
//! independent nalgebra route, conservation laws, the static-pose figures
//! of MODEL.md, the mass solve, force elements and circuits.

mod aero;
mod common;
mod constrained;
mod driveline;
mod equations;
mod free_flight;
mod internal;
mod kane;
mod mass_solve;
mod static_pose;
mod track;
mod tyre;
