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
            // at most.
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

/// Largest width or height of an image read back: the largest image octoray renders.
pub const MAX_READ_SIDE: u32 = 32768;

/// Reads a PNG, JPEG, PFM or EXR image as linear values (8-bit values divided by 255). The size
/// in the header is checked before the pixels are decoded: a PFM (stored as it is read, 12
/// bytes a pixel) of at most 32768 pixels a side (`MAX_READ_SIDE`); a PNG, JPEG or EXR, whose
/// few bytes can claim gigabytes of pixels, within the texture limits (16384 a side and
/// 8192×8192 pixels in all, `texture_io::check_texture_size`); and memory for it. A JPEG must be
/// whole (`texture_io::jpeg_damage`).
pub fn read_image(path: &Path) -> Result<Framebuffer> {
    use super::input::{FileKind, read_regular_file};
    use image::ImageDecoder;
    let bytes = read_regular_file(path, FileKind::Image)?;
    let is_pfm = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("pfm"));
    if is_pfm {
        return read_pfm(&bytes).map_err(|e| e.in_file(path));
    }
    let reader = image::ImageReader::new(std::io::Cursor::new(&bytes[..]))
        .with_guessed_format()
        .map_err(|e| Error::io(path, &e))?;
    let format = reader.format();
    let mut limits = image::Limits::default();
    limits.max_alloc = None;
    let mut reader = reader;
    reader.limits(limits.clone());
    let mut decoder = reader.into_decoder().map_err(|e| Error::file(path, format!("cannot decode image: {e}")))?;
    let (width, height) = decoder.dimensions();
    if width > MAX_READ_SIDE || height > MAX_READ_SIDE {
        return Err(Error::file(
            path,
            format!("image is {width}x{height}: octoray reads images of at most {MAX_READ_SIDE} pixels a side"),
        ));
    }
    if super::texture_io::check_texture_size(width, height).is_err() {
        use super::texture_io::{MAX_TEXTURE_PIXELS, MAX_TEXTURE_SIDE};
        return Err(Error::file(
            path,
            format!(
                "image is {width}x{height} pixels ({} pixels): the largest PNG, JPEG or EXR image octoray reads is \
                 {MAX_TEXTURE_SIDE} pixels a side and {MAX_TEXTURE_PIXELS} pixels (8192x8192), as for textures (a \
                 few bytes of them can decode to gigabytes); compare larger images as .pfm (read as stored, up to \
                 {MAX_READ_SIDE} pixels a side)",
                width as u64 * height as u64
            ),
        ));
    }
    if format == Some(image::ImageFormat::Jpeg) {
        super::texture_io::check_jpeg(&bytes, width, height, path)?;
    }
    limits.max_image_width = Some(MAX_READ_SIDE);
    limits.max_image_height = Some(MAX_READ_SIDE);
    decoder.set_limits(limits).map_err(|e| Error::file(path, format!("cannot decode image: {e}")))?;
    // The decoded image and the framebuffer (12 bytes a pixel); a float image's conversion
    // (16 more) where it is not RGB already.
    let need = decoder.total_bytes().saturating_mul(2).saturating_add(width as u64 * height as u64 * 12);
    crate::memory::check_available(&format!("reading the {width}x{height} image"), need)
        .map_err(|e| e.in_file(path))?;
    let img = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| Error::file(path, format!("cannot decode image: {e}")))?;
    drop(bytes);
    let pixels = match &img {
        image::DynamicImage::ImageRgb32F(b) => b.pixels().map(|p| Vec3::from(p.0)).collect(),
        image::DynamicImage::ImageRgba32F(_) => img.to_rgb32f().pixels().map(|p| Vec3::from(p.0)).collect(),
        image::DynamicImage::ImageRgb8(b) => b.pixels().map(|p| Vec3::from(p.0.map(f32::from)) / 255.0).collect(),
        _ => img.to_rgb8().pixels().map(|p| Vec3::from(p.0.map(f32::from)) / 255.0).collect(),
    };
    Ok(Framebuffer { width, height, pixels })
}

fn read_pfm(bytes: &[u8]) -> Result<Framebuffer> {
    // Header: three whitespace-separated text tokens after "PF", then one whitespace byte.
    let mut pos = 0;
    let bad = |m: &str| Error::msg(m);
    let mut token = || -> Result<String> {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err(Error::msg("truncated PFM header"));
        }
        Ok(String::from_utf8_lossy(&bytes[start..pos]).into_owned())
    };
    if token()? != "PF" {
        return Err(bad("not a colour PFM file (expected `PF`)"));
    }
    let width: u32 = token()?.parse().map_err(|_| bad("bad PFM width"))?;
    let height: u32 = token()?.parse().map_err(|_| bad("bad PFM height"))?;
    let scale: f32 = token()?.parse().map_err(|_| bad("bad PFM scale"))?;
    if width > MAX_READ_SIDE || height > MAX_READ_SIDE {
        return Err(Error::msg(format!(
            "PFM image is {width}x{height}: expected at most {MAX_READ_SIDE} pixels a side"
        )));
    }
    let data = &bytes[(pos + 1).min(bytes.len())..];
    let n = width as usize * height as usize;
    if data.len() < n * 12 {
        return Err(Error::msg(format!("PFM data truncated: expected {} bytes, found {}", n * 12, data.len())));
    }
    let mut fb = Framebuffer::try_new(width, height)?;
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
