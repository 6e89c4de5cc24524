//! The `elbow` binary: everything is in the library (`crates/elbow-cli/src/lib.rs`).

fn main() -> std::process::ExitCode {
    elbow_cli::main()
}
