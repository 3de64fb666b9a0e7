//! The `raffaello-map` binary. All of its code lives in `crates/cli` (`raffaello-cli`).

fn main() -> std::process::ExitCode {
    raffaello_cli::main()
}
