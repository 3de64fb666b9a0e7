//! The `raffaello-map` command line: clap types, one module per command, exit codes decided
//! in [`main`] only.

use clap::Parser;
use std::process::ExitCode;

/// Command-line arguments.
#[derive(Debug, Parser)]
#[command(name = "raffaello-map", version, about = "Map spacecraft proximity trajectories onto the RAFFAELLO testbed")]
pub struct Args {}

/// Entry point of the binary: parses arguments, runs, and turns the outcome into an exit code.
pub fn main() -> ExitCode {
    let _args = Args::parse();
    ExitCode::SUCCESS
}
