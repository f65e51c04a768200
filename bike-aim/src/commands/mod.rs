//! The jobs behind `bike-aim simulate` and `bike-aim identify`, the
//! output-directory naming they share, and their all-or-nothing results
//! directories ([`staged`]).

pub mod identify;
pub mod simulate;
pub mod staged;
