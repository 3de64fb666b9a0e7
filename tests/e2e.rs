//! End-to-end tests of the `raffaello-map` binary and the crates together.
//!
//! One test binary (ripgrep's layout): each module covers one capability.

/// map on mission files wrong in meaning: exit 2, file:line:field, no plan.
mod cli_bad_mission;
/// fk / ik JSON lines.
mod cli_kin;
/// map, verify, inspect, facility, export-mission, report; exit codes.
mod cli_map;
/// report: the cost/constraint landscape figure, its data files and options.
mod cli_report;
/// Running the binary in fresh directories.
mod util;
