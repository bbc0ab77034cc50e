//! What `render` checks before it renders: the outputs can be written and replace no input,
//! and the image fits in memory.

use super::RenderArgs;
use octoray::Result;
use octoray::film::{PixelSum, Region};
use octoray::formats::image_out::ImageFormat;
use octoray::formats::output::check_output;
use octoray::scene::Scene;
use std::path::Path;

/// Bytes a pixel of the output needs while it is written, beyond the framebuffer: the 8-bit
/// copy of a PNG, the float copy (and the encoder's) of an EXR; a PFM is streamed.
pub(crate) fn write_bytes_per_pixel(format: ImageFormat) -> u64 {
    match format {
        ImageFormat::Png => 3,
        ImageFormat::Exr => 24,
        ImageFormat::Pfm => 0,
    }
}

/// Checks `-o` and `--stats` (neither may replace an input of the scene, nor each other; each
/// folder must take a new file) and the memory of the image, before any rendering.
pub(super) fn before_render(a: &RenderArgs, scene: &Scene, output: &Path, region: Option<Region>) -> Result<()> {
    let image = check_output(output, "-o", &scene.input_paths(), "the scene's input files")?;
    if let Some(stats) = &a.stats {
        let mut taken = scene.input_paths();
        taken.push(image);
        check_output(stats, "--stats", &taken, "the scene's input files and the image")?;
    }
    let (w, h) = (scene.camera.width, scene.camera.height);
    let pixels = region.map_or(w as u64 * h as u64, |r| r.width() as u64 * r.height() as u64);
    // The framebuffer (12 bytes a pixel) and the copy the writer makes, or for a partial file
    // the pixels' fixed-point sums (written as they are read); and with --check-reference the
    // reference engine's image beside the first.
    let film = if super::is_partial(output) {
        std::mem::size_of::<PixelSum>() as u64
    } else {
        12 + write_bytes_per_pixel(ImageFormat::from_path(output)?)
    };
    let per_pixel = film + if a.check_reference { 12 } else { 0 };
    let what = match region {
        Some(r) => format!("a {}x{} region of a {w}x{h} render", r.width(), r.height()),
        None => format!("a {w}x{h} render"),
    };
    octoray::memory::check_available(&what, pixels.saturating_mul(per_pixel))
}
