//! `octoray diff A B [--heatmap OUT]`: exits 0 when the images are identical, 1 when they
//! differ, 2 on an error (as `cmp` does).

use octoray::film::Framebuffer;
use octoray::formats::image_out::{ImageFormat, read_image, write_image};
use octoray::formats::input::{FileKind, open_regular_file};
use octoray::metrics::compare;
use octoray::metrics::heatmap::{heat_map, value_label};
use octoray::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct DiffArgs {
    /// First image: .png (8-bit), .pfm or .exr (linear float).
    a: PathBuf,
    /// Second image, of the same size: .png, .pfm or .exr.
    b: PathBuf,
    /// Write a heat map of each pixel's largest channel difference (black: equal, then red and
    /// yellow to white: the largest difference; magenta: non-finite), with its colour scale and
    /// values in a strip below the image: .png, .pfm or .exr [default: none].
    #[arg(long, value_name = "OUT")]
    heatmap: Option<PathBuf>,
}

/// Whether the image read from `path` is 8-bit (a PNG or JPEG, by its first bytes), whose
/// values are clamped to [0, 1].
fn is_8bit(path: &Path) -> Result<bool> {
    use std::io::Read;
    let (file, _) = open_regular_file(path, FileKind::Image)?;
    let mut head = Vec::with_capacity(4);
    file.take(4).read_to_end(&mut head).map_err(|e| Error::io(path, &e))?;
    Ok(head.starts_with(b"\x89PNG") || head.starts_with(&[0xff, 0xd8, 0xff]))
}

/// Clamps `img` to [0, 1]; returns how many pixels had a finite channel outside it.
fn clamp_to_unit(img: &mut Framebuffer) -> usize {
    let mut n = 0;
    for p in &mut img.pixels {
        let c = p.clamp(octoray::glam::Vec3::ZERO, octoray::glam::Vec3::ONE);
        if p.is_finite() && c != *p {
            n += 1;
            *p = c;
        }
    }
    n
}

pub fn run(args: DiffArgs) -> Result<ExitCode> {
    // Before reading anything: the heat map's format, and it must not replace an image it
    // compares.
    if let Some(h) = &args.heatmap {
        ImageFormat::from_path(h)?;
        octoray::formats::output::check_output(
            h,
            "--heatmap",
            &[args.a.clone(), args.b.clone()],
            "the images compared",
        )?;
    }
    let mut a = read_image(&args.a)?;
    let mut b = read_image(&args.b)?;
    let (a8, b8) = (is_8bit(&args.a)?, is_8bit(&args.b)?);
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
    // An 8-bit PNG holds values clamped to [0, 1]: a float image is compared as the PNG would
    // hold it, and the clamping is reported.
    let clamped = match (a8, b8) {
        (true, false) => Some((&args.b, clamp_to_unit(&mut b), &args.a)),
        (false, true) => Some((&args.a, clamp_to_unit(&mut a), &args.b)),
        _ => None,
    };
    let d = compare(&a, &b);
    let share = |n: usize| 100.0 * n as f64 / d.pixels.max(1) as f64;
    println!("pixels            {}", d.pixels);
    println!("differing pixels  {} ({:.4}%)", d.differing_pixels, share(d.differing_pixels));
    if let Some((float, n, png)) = clamped
        && n > 0
    {
        println!(
            "clamped           {n} pixels of {} had values outside [0, 1]: compared clamped, as the 8-bit {} holds them",
            float.display(),
            png.display()
        );
    }
    if d.nonfinite_pixels > 0 {
        println!(
            "non-finite pixels {} ({:.4}%: {} in {}, {} in {}), left out of the figures below",
            d.nonfinite_pixels,
            share(d.nonfinite_pixels),
            d.nonfinite[0],
            args.a.display(),
            d.nonfinite[1],
            args.b.display()
        );
    }
    println!("mean |difference| {:.6} ({:.3}/255)", d.mean_abs, d.mean_abs * 255.0);
    println!("max |difference|  {:.6} ({:.3}/255)", d.max_abs, d.max_abs * 255.0);
    println!("RMSE              {:.6}", d.rmse);
    println!("off by > 1/255    {} pixels ({:.4}%)", d.pixels_over_1_255, share(d.pixels_over_1_255));
    if d.psnr.is_finite() {
        println!("PSNR              {:.2} dB", d.psnr);
    } else {
        println!("PSNR              inf (identical)");
    }
    if let Some(path) = args.heatmap {
        let heat = heat_map(&a, &b, d.max_abs)?;
        write_image(&path, &heat)?;
        let m = d.max_abs as f64;
        println!(
            "heat map          {}: black 0, red {}, yellow {}, white {} (the largest difference){}{}",
            path.display(),
            value_label(m / 3.0),
            value_label(2.0 * m / 3.0),
            value_label(m),
            if d.nonfinite_pixels > 0 { ", magenta non-finite" } else { "" },
            if heat.width > a.width { "; slate blue beside the image, where it has no pixels" } else { "" }
        );
    }
    Ok(if d.identical() { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
