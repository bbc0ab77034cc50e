//! Phong material with mirror reflection, glossy reflection, refraction and glossy
//! transmission (translucency).

use glam::Vec3;

/// A glossy lobe: a direction r (the mirror direction for gloss, the refracted one for
/// translucency) is perturbed over an N×N jittered grid on the square of half-width
/// `radius`·|r| perpendicular to r (weights 1/N²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gloss {
    pub radius: f32,
    pub samples: u32,
}

impl Gloss {
    pub const NONE: Gloss = Gloss { radius: 0.0, samples: 1 };
    /// N of the grid actually traced: radius 0 or N = 1 is one ray (a plain mirror, clear
    /// glass).
    pub fn grid_n(&self) -> u32 {
        if self.radius == 0.0 { 1 } else { self.samples }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    /// Phong exponent of (r·v).
    pub shininess: f32,
    /// Kr: weight of the (mirror or glossy) reflected ray.
    pub reflectivity: Vec3,
    /// Kt: weight of the refracted ray.
    pub transmission: Vec3,
    /// Index of refraction of the inside of the surface (outside is 1).
    pub ior: f32,
    pub gloss: Gloss,
    /// Glossy transmission: the refracted direction perturbed as `gloss` perturbs the mirror
    /// direction (Cook's translucency), where the material transmits.
    pub translucency: Gloss,
    /// Index into `Scene::textures`.
    pub texture: Option<u32>,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: "default".into(),
            ambient: Vec3::splat(0.1),
            diffuse: Vec3::splat(0.8),
            specular: Vec3::ZERO,
            shininess: 1.0,
            reflectivity: Vec3::ZERO,
            transmission: Vec3::ZERO,
            ior: 1.0,
            gloss: Gloss::NONE,
            translucency: Gloss::NONE,
            texture: None,
        }
    }
}

impl Material {
    pub fn reflects(&self) -> bool {
        self.reflectivity.max_element() > 0.0
    }
    pub fn transmits(&self) -> bool {
        self.transmission.max_element() > 0.0
    }
    pub fn is_glossy(&self) -> bool {
        self.reflects() && self.gloss.grid_n() > 1
    }
    /// Whether the refracted ray is a glossy lobe of more than one ray.
    pub fn is_translucent(&self) -> bool {
        self.transmits() && self.translucency.grid_n() > 1
    }
    pub fn is_lit(&self) -> bool {
        self.diffuse.max_element() > 0.0 || self.specular.max_element() > 0.0
    }
}
