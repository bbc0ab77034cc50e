//! Texture images in: PNG and JPEG.

use crate::scene::{InputFile, Texture, TextureMode};
use crate::{Error, Result};
use glam::Vec3;
use std::io::Cursor;
use std::path::Path;

/// Loads a PNG or JPEG image as a [`Texture`]: RGB texels in [0, 1] (no gamma decoding),
/// row 0 at the top. A missing, unreadable or corrupt file is an error naming it.
pub fn load_texture(path: &Path, name: &str, mode: TextureMode) -> Result<Texture> {
    read_texels(path).map(|t| t.into_texture(name, mode))
}

/// A texture file's texels, before a scene names it and gives it a mode.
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
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, &e))?;
    let source = InputFile::of(path, &bytes);
    let mut reader = image::ImageReader::new(Cursor::new(bytes));
    if let Ok(format) = image::ImageFormat::from_path(path) {
        reader.set_format(format);
    }
    // The content decides where it is recognisable (a JPEG named .png still loads).
    let reader = reader.with_guessed_format().map_err(|e| Error::io(path, &e))?;
    match reader.format() {
        Some(image::ImageFormat::Png | image::ImageFormat::Jpeg) => {}
        Some(other) => {
            return Err(Error::file(path, format!("unsupported image format {other:?}: textures must be PNG or JPEG")));
        }
        None => {
            return Err(Error::file(path, "not a PNG or JPEG image"));
        }
    }
    let img = reader.decode().map_err(|e| Error::file(path, format!("cannot decode image: {e}")))?;
    let (width, height) = (img.width(), img.height());
    if width == 0 || height == 0 {
        return Err(Error::file(path, "image has no pixels"));
    }
    let rgb = img.to_rgb32f();
    let texels = rgb.pixels().map(|p| Vec3::from_array(p.0).clamp(Vec3::ZERO, Vec3::ONE)).collect();
    Ok(Texels { source, width, height, texels })
}
