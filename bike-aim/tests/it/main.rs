//! Integration tests of the `bike-aim` binary: the commands as a user runs
//! them, the interpreter path, and a second model through it.

mod architecture;
mod budget;
mod c_export;
mod cli;
mod common;
mod curves;
mod expressions;
mod fallbacks;
mod formats;
mod gates;
mod generality;
mod interpreted;
mod loop_closure;
mod params;
mod race;
mod rates;
mod reconstruct;
mod report;
mod whipple;
