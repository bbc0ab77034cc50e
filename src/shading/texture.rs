//! A texture's colour at a surface point: bilinear lookup with repeat wrap, and the OpenGL
//! texture environment that combines it with a material colour (8 lookups at once:
//! `texture8`).

use crate::scene::texture::{Texture, TextureMode};
use glam::{Vec2, Vec3};

/// `i.rem_euclid(n)`: repeat wrap of a texel index. [`Texture::lookup`]'s indices lie in
/// [−1, n] (its coordinates are reduced to [0, 1] first), so a compare and an add do what
/// two 64-bit divisions per texel did (8 per lookup); the division stays for any other index.
#[inline]
fn wrap(i: i64, n: u32) -> usize {
    let n = n as i64;
    // One step back or forward (selects, no branch), exact for i in [−n, 2n).
    let j = i + if i < 0 { n } else { 0 } - if i >= n { n } else { 0 };
    if (0..n).contains(&j) { j as usize } else { i.rem_euclid(n) as usize }
}

impl Texture {
    #[inline]
    fn texel(&self, x: i64, y: i64) -> Vec3 {
        let (x, y) = (wrap(x, self.width), wrap(y, self.height));
        self.texels[y * self.width as usize + x]
    }

    /// Bilinearly interpolated colour at (u, v), v = 0 at the bottom of the image (OBJ's
    /// convention); texel centres sit at half-integer positions; wrap is repeat.
    pub fn lookup(&self, uv: Vec2) -> Vec3 {
        if !uv.is_finite() {
            return self.texels[0];
        }
        // Reduce to [0, 1) first so f32 → i64 never saturates for huge coordinates.
        let u = uv.x - uv.x.floor();
        let v = uv.y - uv.y.floor();
        let x = u * self.width as f32 - 0.5;
        let y = (1.0 - v) * self.height as f32 - 0.5;
        let x0 = x.floor();
        let y0 = y.floor();
        let fx = x - x0;
        let fy = y - y0;
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = self.texel(x0, y0).lerp(self.texel(x0 + 1, y0), fx);
        let bottom = self.texel(x0, y0 + 1).lerp(self.texel(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }

    /// Applies the texture environment to a material colour `cf` given the texel `ct`.
    #[inline]
    pub fn apply(&self, cf: Vec3, ct: Vec3) -> Vec3 {
        match self.mode {
            TextureMode::Modulate => cf * ct,
            TextureMode::Blend(cc) => cf * (Vec3::ONE - ct) + cc * ct,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::wrap;

    #[test]
    fn wrap_is_rem_euclid() {
        for n in [1u32, 2, 3, 7, 64, 1000] {
            for i in -3 * n as i64 - 2..=3 * n as i64 + 2 {
                assert_eq!(wrap(i, n), i.rem_euclid(n as i64) as usize, "i {i}, n {n}");
            }
        }
        assert_eq!(wrap(i64::MIN, 7), i64::MIN.rem_euclid(7) as usize);
        assert_eq!(wrap(i64::MAX, 7), i64::MAX.rem_euclid(7) as usize);
    }
}
