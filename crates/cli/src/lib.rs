//! The `raffaello-map` command line: clap types (`cli`), input resolution (`config`), one
//! module per command (`commands`); exit codes are decided in [`main`] only.
//!
//! Streams: results (tables, JSON, fk/ik answers) go to stdout; progress bars, warnings and
//! `tracing` logs (filter with `RUST_LOG`) go to stderr.
//!
//! Exit codes: 0 success; 1 infeasible legs, verification violations, or failed fk/ik lines;
//! 2 bad input, bad usage (clap) or an I/O error — in which case nothing was written, unless
//! the message says what was kept. 130/143/129 on SIGINT/SIGTERM/SIGHUP (temp files removed).
#![deny(missing_docs)]

mod cli;
mod commands;
mod config;
mod files;
mod hosting;
mod phases;
mod run;

pub(crate) use phases::Phases;

use clap::Parser;
use std::io::{self, IsTerminal};
use std::process::ExitCode;

/// What a command achieved; `main` turns it into the exit code.
#[derive(Debug)]
pub(crate) enum Outcome {
    /// Everything succeeded (exit 0).
    Success,
    /// The command ran to the end but found a problem (exit 1): the message says which.
    Failure(String),
}

fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(io::stderr)
        .with_ansi(io::stderr().is_terminal())
        .with_target(false)
        .try_init();
}

fn run(args: cli::Args) -> anyhow::Result<Outcome> {
    use cli::Command;
    match args.command {
        Some(Command::Fk(a)) => commands::fk::run(&a, io::stdin().lock(), io::stdout().lock()),
        Some(Command::Ik(a)) => commands::ik::run(&a, io::stdin().lock(), io::stdout().lock()),
        Some(Command::Map(a)) => commands::map::run(&a),
        Some(Command::Envelope(a)) => commands::envelope::run(&a),
        Some(Command::Verify(a)) => commands::verify::run(&a),
        Some(Command::Inspect(a)) => commands::inspect::run(&a),
        Some(Command::Facility(a)) => commands::facility::run(&a, io::stdout().lock()),
        Some(Command::Urdf(a)) => commands::urdf::run(&a, io::stdout().lock()),
        Some(Command::Report(a)) => commands::report::run(&a),
        Some(Command::ExportMission(a)) => commands::export_mission::run(&a),
        Some(Command::Completions(a)) => commands::completions::run(&a, io::stdout().lock()),
        Some(Command::Man(a)) => commands::man::run(&a, io::stdout().lock()),
        None => commands::map::run(&args.map),
    }
}

fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.downcast_ref::<io::Error>()
            .is_some_and(|io| io.kind() == io::ErrorKind::BrokenPipe)
    })
}

/// `println!` that returns the write error instead of panicking, so that a closed stdout
/// (`raffaello-map inspect plan.mcap | head`) ends the command quietly through
/// [`is_broken_pipe`] with exit 0, like the JSON-lines commands.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}
pub(crate) use outln;

/// Entry point of the binary: parses arguments, runs, and turns the outcome into an exit code.
pub fn main() -> ExitCode {
    files::install_signal_cleanup();
    let args = cli::Args::parse();
    if let Err(e) = args.check() {
        e.exit();
    }
    init_logging();
    match run(args) {
        Ok(Outcome::Success) => ExitCode::SUCCESS,
        Ok(Outcome::Failure(msg)) => {
            eprintln!("raffaello-map: {msg}");
            ExitCode::from(1)
        }
        Err(err) if is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("raffaello-map: error: {err:#}");
            ExitCode::from(2)
        }
    }
}
