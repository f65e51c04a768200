//! The `bike-aim` command; see `runtime::cli`.

use clap::Parser as _;

fn main() -> miette::Result<()> {
    runtime::cli::run(runtime::cli::Cli::parse())
}
