//! The jobs behind `bike-aim simulate`, `identify` and `channels`, the
//! output-directory naming they share, and their all-or-nothing results
//! directories ([`staged`]).

pub mod channels;
pub mod identify;
pub mod simulate;
pub mod staged;
