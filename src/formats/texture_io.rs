//! Texture images in: PNG and JPEG.
//!
//! A texture is at most [`MAX_TEXTURE_SIDE`] pixels on a side and [`MAX_TEXTURE_PIXELS`] in
//! all (docs/scene-format.md). The size is read from the file's header and checked before
//! anything is decoded, and the decoder runs under `image::Limits` set from the same numbers,
//! so a small file that claims to decode to gigabytes (a decompression bomb) is refused by
//! name and size, not decoded.

use crate::formats::input::{FileKind, read_regular_file};
use crate::memory::human_bytes;
use crate::scene::{InputFile, Texture, TextureMode};
use crate::{Error, Result};
use glam::Vec3;
use image::ImageDecoder;
use std::io::Cursor;
use std::path::Path;

/// Largest width or height of a texture.
pub const MAX_TEXTURE_SIDE: u32 = 16384;
/// Largest number of pixels of a texture (8192×8192): 768 MiB of texels at 12 bytes each.
pub const MAX_TEXTURE_PIXELS: u64 = 8192 * 8192;
/// The decoder's allocation limit: the largest texture decoded at 8 bytes a pixel (16-bit
/// RGBA), and room for the decoder's own buffers.
pub const MAX_DECODE_BYTES: u64 = MAX_TEXTURE_PIXELS * 8 + (64 << 20);

/// Rows converted to texels at a time (the decoded image and the texels are both whole; only
/// this strip is converted in between).
const STRIP_ROWS: u32 = 64;

/// Loads a PNG or JPEG image as a [`Texture`]: RGB texels in [0, 1] (no gamma decoding),
/// row 0 at the top. A missing, unreadable or corrupt file is an error naming it.
pub fn load_texture(path: &Path, name: &str, mode: TextureMode) -> Result<Texture> {
    read_texels(path).map(|t| t.into_texture(name, mode))
}

/// A texture file's texels, before a scene names it and gives it a mode.
#[derive(Clone)]
pub struct Texels {
    /// The file and the digest of its bytes.
    pub source: InputFile,
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
}

impl Texels {
    pub fn into_texture(self, name: &str, mode: TextureMode) -> Texture {
        Texture { name: name.to_string(), width: self.width, height: self.height, texels: self.texels, mode }
    }
}

/// Reads and decodes the image file at `path` ([`load_texture`] without the name and mode).
pub fn read_texels(path: &Path) -> Result<Texels> {
    let bytes = read_regular_file(path, FileKind::Texture)?;
    decode_texels(&bytes, path)
}

/// Whether a `width`×`height` image is within the texture limits; the error says by how much
/// it is not.
pub fn check_texture_size(width: u32, height: u32) -> std::result::Result<(), String> {
    let pixels = width as u64 * height as u64;
    if width > MAX_TEXTURE_SIDE || height > MAX_TEXTURE_SIDE || pixels > MAX_TEXTURE_PIXELS {
        return Err(format!(
            "texture is {width}x{height} pixels ({pixels} pixels, {} as texels): the largest texture octoray \
             loads is {MAX_TEXTURE_SIDE} pixels a side and {MAX_TEXTURE_PIXELS} pixels (8192x8192)",
            human_bytes(pixels.saturating_mul(12))
        ));
    }
    Ok(())
}

/// Decodes a texture file's bytes; `path` names it in messages and gives the format a hint.
pub fn decode_texels(bytes: &[u8], path: &Path) -> Result<Texels> {
    let mut reader = image::ImageReader::new(Cursor::new(bytes));
    if let Ok(format) = image::ImageFormat::from_path(path) {
        reader.set_format(format);
    }
    // The content decides where it is recognisable (a JPEG named .png still loads).
    let mut reader = reader.with_guessed_format().map_err(|e| Error::io(path, &e))?;
    match reader.format() {
        Some(image::ImageFormat::Png | image::ImageFormat::Jpeg) => {}
        Some(other) => {
            return Err(Error::file(path, format!("unsupported image format {other:?}: textures must be PNG or JPEG")));
        }
        None => {
            return Err(Error::file(path, "not a PNG or JPEG image"));
        }
    }
    let decode_error = |e: image::ImageError| Error::file(path, format!("cannot decode image: {e}"));
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_DECODE_BYTES);
    reader.limits(limits.clone());
    let mut decoder = reader.into_decoder().map_err(decode_error)?;
    // The header's size, before any pixel is decoded: our message names it; then the decoder
    // gets the same limits of its own.
    let (width, height) = decoder.dimensions();
    if width == 0 || height == 0 {
        return Err(Error::file(path, "image has no pixels"));
    }
    check_texture_size(width, height).map_err(|m| Error::file(path, m))?;
    limits.max_image_width = Some(MAX_TEXTURE_SIDE);
    limits.max_image_height = Some(MAX_TEXTURE_SIDE);
    decoder.set_limits(limits).map_err(decode_error)?;
    let img = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| Error::file(path, format!("cannot decode image: {e}")))?;
    let n = width as usize * height as usize;
    let mut texels: Vec<Vec3> = Vec::new();
    texels.try_reserve_exact(n).map_err(|_| {
        Error::file(path, format!("not enough memory for the texture's texels ({})", human_bytes(n as u64 * 12)))
    })?;
    // Strip by strip: the f32 copy of the whole image would be as large as the texels.
    for y in (0..height).step_by(STRIP_ROWS as usize) {
        let strip = img.crop_imm(0, y, width, STRIP_ROWS.min(height - y)).to_rgb32f();
        texels.extend(strip.pixels().map(|p| Vec3::from_array(p.0).clamp(Vec3::ZERO, Vec3::ONE)));
    }
    Ok(Texels { source: InputFile::of(path, bytes), width, height, texels })
}
