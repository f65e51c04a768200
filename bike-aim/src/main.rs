//! The `bike-aim` command; see `bike_aim::cli`.

use clap::Parser as _;

fn main() -> miette::Result<()> {
    bike_aim::cli::run(bike_aim::cli::Cli::parse())
}

/// mimalloc: the identification allocates and frees many short-lived
/// channel-sized vectors (the budget's moved preparations); glibc's
/// allocator returned them to the system and faulted them in again
/// (identify on the default race 4 % faster, measured interleaved).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
