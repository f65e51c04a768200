//! Force elements of the racebike (thesis Sec. 3.3-3.4, 4.5.7), each a small
//! module that turns a state into generalized forces through the generated
//! Jacobians. Groundwork of the forward simulation.

pub mod aero;
pub mod driveline;
pub mod internal;
pub mod tyre;
