//! The `octoray` command line: render, merge, info, diff, sweep (see `octoray --help`).

mod args;
mod diff;
mod info;
mod merge;
mod overrides;
mod render;
mod signals;
mod sweep;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "octoray", version, about = "A stochastic (distribution) ray tracer")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (.toml or .nff) to an image (.png, .pfm or .exr), or a share of it to a
    /// partial file (.partial) for `merge`.
    Render(render::RenderArgs),
    /// Put the partial files of a frame's jobs together: the image one render makes, byte for
    /// byte (or, with --partial, a bigger part).
    Merge(merge::MergeArgs),
    /// Describe a scene: camera, settings, primitives, bounds, lights, materials, effects, the
    /// geometry's memory and the acceleration structure's in each `--accel` layout (built to
    /// measure it).
    Info(InfoArgs),
    /// Compare two images: differing pixels, mean and max difference, RMSE, PSNR, non-finite
    /// pixels; exits 0 when they are identical, 1 when they differ, 2 on an error (as `cmp`).
    Diff(diff::DiffArgs),
    /// Accuracy against time: render at several sample counts of one effect, measure time, rays
    /// and error against a high-sample reference; write a CSV and log-log plots.
    Sweep(sweep::SweepArgs),
}

#[derive(clap::Args)]
struct InfoArgs {
    /// Scene file to describe: .toml (octoray's format) or .nff (Eric Haines' NFF).
    scene: PathBuf,
    /// Only load the scene: no acceleration structure is built or reported.
    #[arg(long)]
    no_accel: bool,
}

fn main() -> ExitCode {
    signals::install();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return args::report(e),
    };
    // The instruction set, and an OCTORAY_ISA the CPU cannot honour, before any work starts.
    if let Err(why) = octoray_intersect::simd::isa::choose() {
        eprintln!("error: {why}");
        return ExitCode::from(args::ERROR_EXIT);
    }
    let result = match cli.command {
        Command::Render(args) => render::run(args),
        Command::Merge(args) => merge::run(args),
        Command::Info(a) => info::run(&a.scene, !a.no_accel),
        Command::Diff(args) => diff::run(args),
        Command::Sweep(args) => sweep::run(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(args::ERROR_EXIT)
        }
    }
}
