//! # report
//!
//! The identification's report: the SVG figures in the thesis's layout and
//! `index.html` ([`figures`]), their PNG copies ([`raster`]), and the files
//! of a finished identification ([`write`](mod@write): coefficients.json, aim.csv,
//! figures, index.html; never overwriting).
#![warn(missing_docs)]

pub mod figures;
pub mod raster;
pub mod write;

pub use write::{ReportError, write_report};
