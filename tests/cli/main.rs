//! The `octoray` command end to end: render, info, diff, sweep and `--target-psnr`.

mod commands;
mod pictures;
mod sweep;
