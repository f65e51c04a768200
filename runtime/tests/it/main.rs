//! Integration tests of the runtime: the generated racebike against the
//! independent nalgebra route, conservation laws, the static-pose figures of
//! MODEL.md, spec edits, the CLI seam and a second model.

mod aero;
mod aim;
mod analysis;
mod cli;
mod coastdown;
mod common;
mod cornering;
mod driveline;
mod equations;
mod fit;
mod free_flight;
mod generality;
mod identify;
mod internal;
mod lapsim;
mod logger;
mod mass_solve;
mod race;
mod raster;
mod smooth;
mod stability;
mod static_pose;
mod telemetry;
mod track;
mod tyre;
