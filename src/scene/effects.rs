//! The set of effects a scene calls for, found at load: the renderer simulates only these.

use super::{Scene, TextureMode};
use serde::Serialize;

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Effects {
    /// aa above 1.
    pub antialiasing: bool,
    /// At least one sphere light with radius > 0, more than one sample and a colour (a black
    /// light sends no rays).
    pub area_lights: bool,
    /// At least one reflective material with gloss radius > 0 and samples > 1.
    pub gloss: bool,
    /// At least one material with reflectivity > 0 (mirror or glossy).
    pub reflection: bool,
    /// At least one material with transmission > 0.
    pub refraction: bool,
    /// At least one transmitting material with a translucency radius > 0 and samples > 1.
    pub translucency: bool,
    /// A camera lens of radius > 0, with aa above 1 (one sample is the lens's centre).
    pub depth_of_field: bool,
    /// Some primitive moves while the shutter is open (close > open), with aa above 1 (one
    /// sample a pixel sees the middle of the shutter).
    pub motion_blur: bool,
    /// At least one material with a texture.
    pub textures: bool,
    /// At least one triangle with per-vertex normals.
    pub vertex_normals: bool,
    pub spheres: bool,
    pub triangles: bool,
}

impl Effects {
    pub fn of(scene: &Scene) -> Effects {
        let used = scene.used_materials();
        let moving = scene.motion.groups.iter();
        let mats = || scene.materials.iter().zip(&used).filter(|(_, u)| **u).map(|(m, _)| m);
        Effects {
            antialiasing: scene.settings.aa > 1,
            area_lights: scene.lights.iter().any(|l| l.is_area() && l.color().max_element() > 0.0),
            gloss: mats().any(|m| m.is_glossy()),
            // A blend texture with a non-black constant colour can make any material reflect.
            reflection: mats().any(|m| {
                m.reflects()
                    || m.texture.is_some_and(
                        |t| matches!(scene.textures[t as usize].mode, TextureMode::Blend(cc) if cc.max_element() > 0.0),
                    )
            }),
            refraction: mats().any(|m| m.transmits()),
            translucency: mats().any(|m| m.is_translucent()),
            depth_of_field: scene.camera.lens.is_thin_lens() && scene.settings.aa > 1,
            motion_blur: scene.motion.blurs() && scene.settings.aa > 1,
            textures: mats().any(|m| m.texture.is_some()),
            vertex_normals: scene
                .triangles
                .iter()
                .chain(moving.clone().flat_map(|g| &g.triangles))
                .any(|t| t.has_normals()),
            spheres: !scene.spheres.is_empty() || moving.clone().any(|g| !g.spheres.is_empty()),
            triangles: !scene.triangles.is_empty() || moving.clone().any(|g| !g.triangles.is_empty()),
        }
    }

    /// Names of the effects that are on, in a fixed order.
    pub fn names(&self) -> Vec<&'static str> {
        let all = [
            (self.antialiasing, "antialiasing"),
            (self.area_lights, "area-lights"),
            (self.gloss, "gloss"),
            (self.reflection, "reflection"),
            (self.refraction, "refraction"),
            (self.translucency, "translucency"),
            (self.depth_of_field, "depth-of-field"),
            (self.motion_blur, "motion-blur"),
            (self.textures, "textures"),
            (self.vertex_normals, "vertex-normals"),
            (self.spheres, "spheres"),
            (self.triangles, "triangles"),
        ];
        all.iter().filter(|(on, _)| *on).map(|(_, n)| *n).collect()
    }
}
