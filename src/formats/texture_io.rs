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

/// Why the JPEG `bytes` of a `width`×`height` image cannot be whole, or None. The decoder
/// fills what a cut file lacks (the image comes out partly grey or black, without an error),
/// so two things are checked first: the end-of-image marker (FF D9) after the first scan (a
/// file cut in its image data lacks it), and the image data's size: every 8×8 block of the
/// first component has its DC coefficient coded, at least one bit each, so a file whose data
/// after its first scan header is smaller than that cannot hold the image it claims.
pub fn jpeg_damage(bytes: &[u8], width: u32, height: u32) -> Option<String> {
    // The segments before the first scan: FF, a marker, and (but for the standalone ones) a
    // big-endian length that counts itself.
    let mut at = 2;
    let scan = loop {
        while bytes.get(at) == Some(&0xFF) && bytes.get(at + 1) == Some(&0xFF) {
            at += 1;
        }
        match (bytes.get(at), bytes.get(at + 1)) {
            (Some(0xFF), Some(0xD9)) => return Some("it ends before its image data".into()),
            (Some(0xFF), Some(0x01 | 0xD0..=0xD7)) => at += 2,
            (Some(0xFF), Some(&m)) => {
                let len = bytes.get(at + 2..at + 4).map(|b| u16::from_be_bytes([b[0], b[1]]) as usize);
                let Some(len) = len.filter(|&l| l >= 2) else { return Some("its headers are cut off".into()) };
                at += 2 + len;
                if m == 0xDA {
                    break at;
                }
            }
            (None, _) | (Some(_), None) => return Some("its headers are cut off".into()),
            (Some(b), Some(_)) => return Some(format!("byte {at} is 0x{b:02X} where a marker (0xFF) belongs")),
        }
    };
    let data = bytes.len().saturating_sub(scan);
    let blocks = width.div_ceil(8) as u64 * height.div_ceil(8) as u64;
    if (data as u64) < blocks.div_ceil(8) {
        return Some(format!(
            "{data} bytes of image data cannot hold {width}x{height} pixels (its {blocks} 8x8 blocks need {} bytes at \
             the least)",
            blocks.div_ceil(8)
        ));
    }
    let tail = &bytes[scan.min(bytes.len())..];
    if !tail.windows(2).any(|w| w == [0xFF, 0xD9]) {
        return Some("its image data is cut off (no end-of-image marker)".into());
    }
    None
}

/// The JPEG check of [`jpeg_damage`] as an error naming `path`.
pub(crate) fn check_jpeg(bytes: &[u8], width: u32, height: u32, path: &Path) -> Result<()> {
    match jpeg_damage(bytes, width, height) {
        Some(why) => Err(Error::file(path, format!("truncated or corrupt JPEG: {why}"))),
        None => Ok(()),
    }
}

/// Checks a texture file as far as its header, without decoding it: a regular file within
/// the size cap, a PNG or JPEG (a JPEG whole, [`jpeg_damage`]) of a size within the texture
/// limits. For a texture no material uses.
pub fn check_texture_file(path: &Path) -> Result<()> {
    let bytes = read_regular_file(path, FileKind::Texture)?;
    decoder_of(&bytes, path).map(drop)
}

/// The decoder of a texture file's bytes, its size read from the header and checked, under
/// the texture limits.
fn decoder_of<'b>(bytes: &'b [u8], path: &Path) -> Result<(Box<dyn ImageDecoder + 'b>, u32, u32)> {
    let mut reader = image::ImageReader::new(Cursor::new(bytes));
    if let Ok(format) = image::ImageFormat::from_path(path) {
        reader.set_format(format);
    }
    // The content decides where it is recognisable (a JPEG named .png still loads).
    let mut reader = reader.with_guessed_format().map_err(|e| Error::io(path, &e))?;
    let format = match reader.format() {
        Some(f @ (image::ImageFormat::Png | image::ImageFormat::Jpeg)) => f,
        Some(other) => {
            return Err(Error::file(path, format!("unsupported image format {other:?}: textures must be PNG or JPEG")));
        }
        None => {
            return Err(Error::file(path, "not a PNG or JPEG image"));
        }
    };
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
    if format == image::ImageFormat::Jpeg {
        check_jpeg(bytes, width, height, path)?;
    }
    limits.max_image_width = Some(MAX_TEXTURE_SIDE);
    limits.max_image_height = Some(MAX_TEXTURE_SIDE);
    decoder.set_limits(limits).map_err(decode_error)?;
    Ok((Box::new(decoder), width, height))
}

/// Decodes a texture file's bytes; `path` names it in messages and gives the format a hint.
pub fn decode_texels(bytes: &[u8], path: &Path) -> Result<Texels> {
    let (decoder, width, height) = decoder_of(bytes, path)?;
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
