//! End-to-end tests of the `raffaello-map` binary and the crates together.
//!
//! One test binary (ripgrep's layout): each module covers one capability.

mod cli_kin;
