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

/// The repository's root (the scenes, README.md and docs/ the tests read).
fn repo() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}
