//! The `octoray` command line: render, info, diff.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
