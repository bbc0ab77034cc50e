//! The `octoray` command end to end: render, info, diff, sweep and `--target-psnr`.

mod commands;
mod first_hour;
mod hostile_input;
mod merge;
mod merge_errors;
mod output_safety;
mod pictures;
mod runaway;
mod sweep;
