//! The material's colours at a surface point, after its texture environment.

use crate::scene::texture::Texture;
use crate::scene::{Material, Scene};
use glam::{Vec2, Vec3};

/// Material colours after the texture environment at a surface point.
#[derive(Debug, Clone, Copy)]
pub struct ShadingColors {
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub reflectivity: Vec3,
}

#[inline]
pub fn shading_colors(scene: &Scene, m: &Material, uv: Vec2) -> ShadingColors {
    let texel = m.texture.map(|t| {
        let tex = &scene.textures[t as usize];
        (tex, tex.lookup(uv))
    });
    shading_colors_with(m, texel)
}

/// [`shading_colors`] given the material's texture and the texel looked up in it (None for an
/// untextured material).
#[inline]
pub fn shading_colors_with(m: &Material, texel: Option<(&Texture, Vec3)>) -> ShadingColors {
    match texel {
        None => {
            ShadingColors { ambient: m.ambient, diffuse: m.diffuse, specular: m.specular, reflectivity: m.reflectivity }
        }
        Some((tex, ct)) => ShadingColors {
            ambient: tex.apply(m.ambient, ct),
            diffuse: tex.apply(m.diffuse, ct),
            specular: tex.apply(m.specular, ct),
            reflectivity: tex.apply(m.reflectivity, ct),
        },
    }
}
