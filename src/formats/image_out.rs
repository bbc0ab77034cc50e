//! Rendered images out: 8-bit PNG, or linear float PFM / OpenEXR, chosen by the extension.
//! Written to a temporary file beside the target and renamed into place at the end, so a failed
//! or interrupted render never leaves a truncated image and never destroys an existing one.
//! Also reads those formats back (for `octoray diff`).

use crate::film::Framebuffer;
use crate::{Error, Result};
use glam::Vec3;
use std::io::Write;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    Png,
    Pfm,
    Exr,
}

impl ImageFormat {
    pub fn from_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
            Some("png") => Ok(ImageFormat::Png),
            Some("pfm") => Ok(ImageFormat::Pfm),
            Some("exr") => Ok(ImageFormat::Exr),
            _ => Err(Error::file(path, "unknown image format: expected .png (8-bit), .pfm or .exr (linear float)")),
        }
    }
}

/// Writes `fb` to `path` atomically (temporary file in the same directory, then rename).
pub fn write_image(path: &Path, fb: &Framebuffer) -> Result<()> {
    let format = ImageFormat::from_path(path)?;
    super::write_atomically(path, |w| encode(w, fb, format))
}

fn encode<W: Write + std::io::Seek>(w: &mut W, fb: &Framebuffer, format: ImageFormat) -> std::io::Result<()> {
    let to_io = |e: image::ImageError| std::io::Error::other(e.to_string());
    match format {
        ImageFormat::Png => {
            use image::ImageEncoder;
            use image::codecs::png::{CompressionType, FilterType, PngEncoder};
            // Fast deflate with the Paeth filter on every row: much faster to encode than the
            // adaptive filter (which tries all five per row), for files a few per cent larger
            // at most (docs/perf-log.md, tenth pass).
            let bytes = fb.to_rgb8();
            PngEncoder::new_with_quality(w, CompressionType::Fast, FilterType::Paeth)
                .write_image(&bytes, fb.width, fb.height, image::ExtendedColorType::Rgb8)
                .map_err(to_io)
        }
        ImageFormat::Exr => {
            let data: Vec<f32> = fb.pixels.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
            let img = image::Rgb32FImage::from_raw(fb.width, fb.height, data).expect("buffer size matches");
            img.write_to(w, image::ImageFormat::OpenExr).map_err(to_io)
        }
        ImageFormat::Pfm => {
            // Portable float map: little-endian (negative scale), rows bottom to top.
            write!(w, "PF\n{} {}\n-1.0\n", fb.width, fb.height)?;
            for y in (0..fb.height).rev() {
                for x in 0..fb.width {
                    let p = fb.get(x, y);
                    for c in [p.x, p.y, p.z] {
                        w.write_all(&c.to_le_bytes())?;
                    }
                }
            }
            Ok(())
        }
    }
}

/// Reads a PNG, JPEG, PFM or EXR image as linear values (8-bit values divided by 255).
pub fn read_image(path: &Path) -> Result<Framebuffer> {
    let is_pfm = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("pfm"));
    if is_pfm {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, &e))?;
        return read_pfm(&bytes).map_err(|m| Error::file(path, m));
    }
    let img = image::ImageReader::open(path)
        .map_err(|e| Error::io(path, &e))?
        .with_guessed_format()
        .map_err(|e| Error::io(path, &e))?
        .decode()
        .map_err(|e| Error::file(path, format!("cannot decode image: {e}")))?;
    let (width, height) = (img.width(), img.height());
    let pixels = if matches!(img, image::DynamicImage::ImageRgb32F(_) | image::DynamicImage::ImageRgba32F(_)) {
        img.to_rgb32f().pixels().map(|p| Vec3::from(p.0)).collect()
    } else {
        img.to_rgb8().pixels().map(|p| Vec3::new(p.0[0] as f32, p.0[1] as f32, p.0[2] as f32) / 255.0).collect()
    };
    Ok(Framebuffer { width, height, pixels })
}

fn read_pfm(bytes: &[u8]) -> std::result::Result<Framebuffer, String> {
    // Header: three whitespace-separated text tokens after "PF", then one whitespace byte.
    let mut pos = 0;
    let mut token = || -> std::result::Result<String, String> {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err("truncated PFM header".into());
        }
        Ok(String::from_utf8_lossy(&bytes[start..pos]).into_owned())
    };
    if token()? != "PF" {
        return Err("not a colour PFM file (expected `PF`)".into());
    }
    let width: u32 = token()?.parse().map_err(|_| "bad PFM width")?;
    let height: u32 = token()?.parse().map_err(|_| "bad PFM height")?;
    let scale: f32 = token()?.parse().map_err(|_| "bad PFM scale")?;
    let data = &bytes[(pos + 1).min(bytes.len())..];
    let n = width as usize * height as usize;
    if data.len() < n * 12 {
        return Err(format!("PFM data truncated: expected {} bytes, found {}", n * 12, data.len()));
    }
    let mut fb = Framebuffer::new(width, height);
    for (i, c) in data[..n * 12].chunks_exact(4).enumerate() {
        let b = [c[0], c[1], c[2], c[3]];
        let v = if scale < 0.0 { f32::from_le_bytes(b) } else { f32::from_be_bytes(b) };
        let (px, ch) = (i / 3, i % 3);
        let (x, y) = ((px % width as usize) as u32, height - 1 - (px / width as usize) as u32);
        let mut p = fb.get(x, y);
        p[ch] = v;
        fb.set(x, y, p);
    }
    Ok(fb)
}
