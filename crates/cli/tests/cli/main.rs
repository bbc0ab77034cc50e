//! The `octoray` command end to end: render, info, diff, sweep and `--target-psnr`.

mod commands;
mod first_hour;
mod hostile_input;
mod hostile_memory;
mod merge;
mod merge_errors;
mod merge_hostile;
mod motion;
mod output_safety;
mod pictures;
mod runaway;
mod sweep;

/// Runs the `octoray` binary with `args` in `dir`.
fn octoray(args: &[&str], dir: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_octoray"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("octoray runs")
}

/// A finished command's standard error, as text.
fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The repository's root (the scenes, README.md and docs/ the tests read).
fn repo() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}
