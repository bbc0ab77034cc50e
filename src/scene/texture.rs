//! Image textures: their texels and how they combine with a material (the lookup, bilinear
//! with repeat wrap, is shading's: `shading::texture`).

use glam::Vec3;

/// How the texel colour Ct combines with a material colour Cf (OpenGL's texture environment).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TextureMode {
    /// GL_MODULATE: C = Cf·Ct.
    Modulate,
    /// GL_BLEND: C = Cf·(1−Ct) + Cc·Ct with a constant colour Cc.
    Blend(Vec3),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// Row-major texels, row 0 at the top of the image, values in [0, 1] (not gamma-decoded:
    /// octoray's output is written the same way).
    pub texels: Vec<Vec3>,
    pub mode: TextureMode,
}

impl Texture {
    pub fn solid(color: Vec3, mode: TextureMode) -> Self {
        Texture { name: "solid".into(), width: 1, height: 1, texels: vec![color], mode }
    }
}
