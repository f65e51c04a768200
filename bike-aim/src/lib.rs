//! # bike-aim
//!
//! The `bike-aim` command line and what only it may use: clap, miette's
//! fancy diagnostics, indicatif's progress bar and the generator (`codegen`)
//! at run time. [`cli`] parses and dispatches; [`commands`] holds the
//! `simulate` and `identify` jobs; [`eval`] is the `bike-aim eval` seam;
//! [`interpreted`] evaluates any spec through the instruction interpreter.
//! Library crates return `thiserror` enums; this crate turns them into
//! diagnostics.
#![warn(missing_docs)]

pub mod cli;
pub mod commands;
pub mod eval;
pub mod interpreted;
pub mod linearise;
