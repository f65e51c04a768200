//! The `bike-aim` command; see `bike_aim::cli`.

use clap::Parser as _;

fn main() -> miette::Result<()> {
    bike_aim::cli::run(bike_aim::cli::Cli::parse())
}
