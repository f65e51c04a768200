//! Integration tests of the identification: the AIM core and load solve on
//! the simulator's truth, race-data analysis, fits, smoothing, and the
//! recovery of the applied coefficients from simulated telemetry.

mod aim;
mod analysis;
mod fit;
mod identify;
mod reconstruct;
mod smooth;
