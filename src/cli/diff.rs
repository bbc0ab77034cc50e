//! `octoray diff A B [--heatmap OUT.png]`.

use crate::film::Framebuffer;
use crate::formats::image_out::{read_image, write_image};
use crate::metrics::compare;
use crate::{Error, Result};
use glam::Vec3;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct DiffArgs {
    a: PathBuf,
    b: PathBuf,
    /// Write a heat map of the per-pixel difference (black: equal, white: the largest difference).
    #[arg(long)]
    heatmap: Option<PathBuf>,
}

pub fn run(args: DiffArgs) -> Result<ExitCode> {
    if let Some(h) = &args.heatmap {
        // Before reading: the heat map must not replace an image it compares.
        crate::formats::output::check_output(h, "--heatmap", &[args.a.clone(), args.b.clone()], "the images compared")?;
    }
    let a = read_image(&args.a)?;
    let b = read_image(&args.b)?;
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::msg(format!(
            "images differ in size: {} is {}x{}, {} is {}x{}",
            args.a.display(),
            a.width,
            a.height,
            args.b.display(),
            b.width,
            b.height
        )));
    }
    let d = compare(&a, &b);
    println!("pixels            {}", d.pixels);
    println!(
        "differing pixels  {} ({:.4}%)",
        d.differing_pixels,
        100.0 * d.differing_pixels as f64 / d.pixels.max(1) as f64
    );
    println!("mean |difference| {:.6} ({:.3}/255)", d.mean_abs, d.mean_abs * 255.0);
    println!("max |difference|  {:.6} ({:.3}/255)", d.max_abs, d.max_abs * 255.0);
    println!("RMSE              {:.6}", d.rmse);
    println!(
        "off by > 1/255    {} pixels ({:.4}%)",
        d.pixels_over_1_255,
        100.0 * d.pixels_over_1_255 as f64 / d.pixels.max(1) as f64
    );
    if d.psnr.is_finite() {
        println!("PSNR              {:.2} dB", d.psnr);
    } else {
        println!("PSNR              inf (identical)");
    }
    if let Some(path) = args.heatmap {
        let scale = if d.max_abs > 0.0 { 1.0 / d.max_abs } else { 0.0 };
        let mut heat = Framebuffer::try_new(a.width, a.height)?;
        for (h, (p, q)) in heat.pixels.iter_mut().zip(a.pixels.iter().zip(&b.pixels)) {
            // Black → red → yellow → white as the difference grows.
            let t = ((*p - *q).abs().max_element() * scale).clamp(0.0, 1.0);
            *h = Vec3::new((3.0 * t).min(1.0), (3.0 * t - 1.0).clamp(0.0, 1.0), (3.0 * t - 2.0).clamp(0.0, 1.0));
        }
        write_image(&path, &heat)?;
        println!("heat map          {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
