//! The jobs behind `bike-aim simulate` and `bike-aim identify`, and the
//! output-directory naming they share.

pub mod identify;
pub mod simulate;
