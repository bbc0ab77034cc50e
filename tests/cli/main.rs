//! The `octoray` command end to end: render, info, diff, sweep and `--target-psnr`.

mod commands;
mod merge;
mod merge_errors;
mod sweep;
