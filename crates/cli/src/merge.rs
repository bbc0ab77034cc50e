//! `octoray merge PARTS... -o OUT.png|exr|pfm` (or `--partial -o OUT.partial`): the parts of a
//! frame put together, the same bytes as one render of it (docs/distributed.md).

use octoray::distributed::merge;
use octoray::distributed::partial::write_partial;
use octoray::film::{Framebuffer, PixelSum};
use octoray::formats::image_out::{ImageFormat, write_image};
use octoray::{Error, Result};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args)]
pub struct MergeArgs {
    /// Partial files: what `octoray render --job K/N`, `--samples A..B` or `-o FILE.partial`
    /// writes, or an earlier `merge --partial`.
    parts: Vec<PathBuf>,
    /// The merged image (.png, .pfm or .exr), or with --partial a bigger part (.partial).
    #[arg(short, long)]
    output: PathBuf,
    /// Write a partial file of the box the parts cover (a step of a tree of merges) instead of
    /// an image of the whole frame.
    #[arg(long)]
    partial: bool,
    /// No summary.
    #[arg(long, short)]
    quiet: bool,
}

pub fn run(a: MergeArgs) -> Result<ExitCode> {
    let t0 = Instant::now();
    if a.partial {
        if !super::render::is_partial(&a.output) {
            return Err(Error::file(&a.output, "merge --partial writes a partial file: expected a .partial name"));
        }
    } else if super::render::is_partial(&a.output) {
        return Err(Error::file(
            &a.output,
            "merge writes an image (.png, .pfm or .exr): add --partial to write a bigger part instead",
        ));
    } else {
        ImageFormat::from_path(&a.output).map_err(|_| {
            Error::file(
                &a.output,
                "unknown output format: expected .png (8-bit), .pfm or .exr (linear float), or .partial with \
                 --partial (a bigger part)",
            )
        })?;
    }
    // Merging a tree of parts in place must never overwrite one of them.
    octoray::formats::output::check_output(&a.output, "-o", &a.parts, "the parts being merged")?;
    let (mut parts, header) = merge::plan(&a.parts, !a.partial)?;
    // The merged sums (24 bytes a pixel), and for an image its values and the writer's copy.
    let per_pixel =
        if a.partial { 24 } else { 24 + 12 + super::render::write_bytes_per_pixel(ImageFormat::from_path(&a.output)?) };
    let r = header.region;
    let pixels = r.width() as u64 * r.height() as u64;
    let what = if a.partial {
        format!("merging a {}x{} part", r.width(), r.height())
    } else {
        format!("merging a {}x{} image", header.width, header.height)
    };
    octoray::memory::check_available(&what, pixels.saturating_mul(per_pixel))?;
    let sums = merge::add_parts(&mut parts, &header)?;
    if a.partial {
        write_partial(&a.output, &header, &sums)?;
    } else {
        let pixels = sums.iter().map(PixelSum::value).collect();
        write_image(&a.output, &Framebuffer { width: header.width, height: header.height, pixels })?;
    }
    if !a.quiet {
        let r = header.region;
        eprintln!(
            "{}: {} parts merged ({}x{} image; rows {}..{}, columns {}..{}, samples {}) in {:.3} s",
            a.output.display(),
            a.parts.len(),
            header.width,
            header.height,
            r.y0,
            r.y1,
            r.x0,
            r.x1,
            header.samples,
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(ExitCode::SUCCESS)
}
