//! The `octoray` command line: render, info, diff, sweep (see `octoray --help`).

fn main() -> std::process::ExitCode {
    octoray::cli::main()
}
