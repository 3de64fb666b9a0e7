//! End-to-end tests of the `raffaello-map` binary and the crates together.
//!
//! One test binary (ripgrep's layout): each module covers one capability.

/// map --facility: static facility checks (exit 2, the key); the mount follows --length-scale.
mod cli_facility;
/// fk / ik JSON lines.
mod cli_kin;
/// map, verify, inspect, facility, export-mission, report; exit codes.
mod cli_map;
/// report: the cost/constraint landscape figure, its data files and options.
mod cli_report;
/// Running the binary in fresh directories.
mod util;
