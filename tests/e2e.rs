//! End-to-end tests of the `raffaello-map` binary and the crates together.
//!
//! One test binary (ripgrep's layout): each module covers one capability.

/// map on mission files wrong in meaning: exit 2, file:line:field, no plan.
mod cli_bad_mission;
/// --version everywhere, -o/--out on every writer, completions, man pages, debug logging.
mod cli_consistency;
/// Controllers: goal joint names from the facility, inspect's transfers, verify's transfer count.
mod cli_controller;
/// envelope, --scan-scale, --length-scale auto, a run that can host nothing.
mod cli_envelope;
/// map --facility: static facility checks (exit 2, the key); the mount follows --length-scale.
mod cli_facility;
/// Guards: no input, link or device replaced; signals; size limits; flag ranges; bounded work.
mod cli_guards;
/// fk / ik JSON lines.
mod cli_kin;
/// map, verify, inspect, facility, export-mission, report; exit codes.
mod cli_map;
/// report: the cost/constraint landscape figure, its data files and options.
mod cli_report;
/// map on a sparse independent mission: the verified plan of what can be flown.
mod cli_sparse;
/// Running the binary in fresh directories.
mod util;
