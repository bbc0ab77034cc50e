//! [`Texture::lookup`] for 8 texture coordinates into one texture at once: the packet
//! engine's bilinear lookups.
//!
//! The scalar lookup's operations in its order, 8 lanes wide (IEEE −, × and floor round alike
//! in every lane), the texel indices wrapped with the same one-step repeat, and each lane's four
//! texels gathered by index, so every lane has the bits of `Texture::lookup` (tested below on
//! random, huge, negative, non-finite and edge coordinates). Eight lookups at once, not lane
//! by lane: on a textured surface every lane of a packet looks up the same texture.

use crate::scene::Scene;
use crate::scene::texture::Texture;
use glam::{Vec2, Vec3};
use octoray_intersect::simd::set_lanes;

/// Lanes sharing a texture below which they are looked up one by one (2, 4 and 8 measured
/// alike: PERF.md section 5.3).
const MIN_LANES: u32 = 2;

/// The texel `Texture::lookup` gives each lane of `textured` (a hit on material `material[i]`,
/// which has a texture, at `uv[i]`); the other lanes get zero. Lanes whose materials share a
/// texture (the common case: a packet on one surface) are looked up 8 wide together. Called
/// only for packets with a textured lane, and not inlined: inlined into the packet engine's
/// shading it costs untextured scenes instructions by themselves.
#[inline(never)]
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
pub fn texels8(scene: &Scene, material: &[u32; 8], uv: &[Vec2; 8], textured: u32) -> [Vec3; 8] {
    let mut out = [Vec3::ZERO; 8];
    let texture = |i: usize| scene.materials[material[i] as usize].texture;
    let mut rest = textured;
    while rest != 0 {
        // The lanes on the first remaining lane's texture, looked up together.
        let t = texture(rest.trailing_zeros() as usize);
        let group = set_lanes(rest).filter(|&i| texture(i) == t).fold(0, |g, i| g | 1 << i);
        rest &= !group;
        let Some(t) = t else { continue };
        let tex = &scene.textures[t as usize];
        let all = if group.count_ones() >= MIN_LANES { Some(lookup8(tex, uv)) } else { None };
        for i in set_lanes(group) {
            out[i] = all.map_or_else(|| tex.lookup(uv[i]), |a| a[i]);
        }
    }
    out
}

/// Lane i: `tex.lookup(uv[i])`.
#[inline(always)]
pub fn lookup8(tex: &Texture, uv: &[Vec2; 8]) -> [Vec3; 8] {
    #[cfg(target_arch = "x86_64")]
    if fits(tex) {
        return avx2::lookup8(tex, uv);
    }
    uv.map(|c| tex.lookup(c))
}

/// Textures the gathered lookup takes: one texel per pixel, every texel's last float at an
/// i32 index, and sides below 2²³, where `u · side − 0.5` stays within a step of the integers
/// [−1, side] that the one-step wrap handles (the scalar lookup's division fallback is then
/// never needed).
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
fn fits(t: &Texture) -> bool {
    t.texels.len() == t.width as usize * t.height as usize
        && t.texels.len() <= (i32::MAX as usize - 2) / 3
        && t.width < (1 << 23)
        && t.height < (1 << 23)
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::Texture;
    use glam::{Vec2, Vec3};
    use octoray_intersect::simd::{f32x8, i32x8};
    use std::arch::x86_64::*;

    /// `Texture`'s repeat wrap for indices in [−n, 2n): one step back or forward.
    #[inline(always)]
    fn wrap(i: i32x8, n: i32) -> i32x8 {
        let n8 = i32x8::splat(n);
        let below = i.simd_lt(i32x8::ZERO);
        let above = i.simd_gt(i32x8::splat(n - 1));
        i + (below & n8) - (above & n8)
    }

    #[inline(always)]
    pub fn lookup8(tex: &Texture, uv: &[Vec2; 8]) -> [Vec3; 8] {
        let ux = f32x8::from(uv.map(|c| c.x));
        let uy = f32x8::from(uv.map(|c| c.y));
        // Non-finite coordinates take texel 0 (as in the scalar lookup); computed with 0.
        let finite = ux.is_finite() & uy.is_finite();
        let (ux, uy) = (finite.select(ux, f32x8::ZERO), finite.select(uy, f32x8::ZERO));
        let one = f32x8::splat(1.0);
        let half = f32x8::splat(0.5);
        let u = ux - ux.floor();
        let v = uy - uy.floor();
        let x = u * f32x8::splat(tex.width as f32) - half;
        let y = (one - v) * f32x8::splat(tex.height as f32) - half;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        // Whole numbers in [−1, side]: the conversion is exact.
        let (ix, iy) = (x0.round_int(), y0.round_int());
        let (w, h) = (tex.width as i32, tex.height as i32);
        let one_i = i32x8::splat(1);
        let (cx0, cx1) = (wrap(ix, w), wrap(ix + one_i, w));
        let (ry0, ry1) = (wrap(iy, h) * i32x8::splat(w), wrap(iy + one_i, h) * i32x8::splat(w));
        let base = tex.texels.as_ptr() as *const f32;
        // The 3 channels of the texel at each lane's index (texels are 3 f32 each).
        let texel = |idx: i32x8| -> [f32x8; 3] {
            let f = idx * i32x8::splat(3);
            std::array::from_fn(|c| {
                let off: [i32; 8] = (f + i32x8::splat(c as i32)).to_array();
                // SAFETY: runs only in code compiled for AVX2, after `isa::require` (`simd::isa`). Every lane's index is
                // row · width + column with the row in [0, height) and the column in [0, width)
                // (wrapped above), so 3 · index + c < 3 · texels.len() ≤ i32::MAX (`fits`):
                // each gathered float lies inside `texels`.
                let g = unsafe { _mm256_i32gather_ps::<4>(base, _mm256_loadu_si256(off.as_ptr() as *const __m256i)) };
                let mut out = [0.0f32; 8];
                // SAFETY: stores the 8 floats of `g` into the 8-float array `out`.
                unsafe { _mm256_storeu_ps(out.as_mut_ptr(), g) };
                f32x8::from(out)
            })
        };
        let (t00, t10, t01, t11) = (texel(ry0 + cx0), texel(ry0 + cx1), texel(ry1 + cx0), texel(ry1 + cx1));
        // glam's lerp: a·(1 − s) + b·s.
        let (gx, gy) = (one - fx, one - fy);
        let c: [f32x8; 3] = std::array::from_fn(|k| {
            let top = t00[k] * gx + t10[k] * fx;
            let bottom = t01[k] * gx + t11[k] * fx;
            top * gy + bottom * fy
        });
        let (r, g, b) = (c[0].to_array(), c[1].to_array(), c[2].to_array());
        let ok = finite.to_bitmask();
        std::array::from_fn(|i| if ok & (1 << i) != 0 { Vec3::new(r[i], g[i], b[i]) } else { tex.texels[0] })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::texture::TextureMode;

    fn texture(width: u32, height: u32, seed: u32) -> Texture {
        let texels = (0..width * height)
            .map(|i| {
                let h = (i ^ seed).wrapping_mul(0x9E37_79B9);
                Vec3::new((h >> 8) as f32 / 16_777_216.0, (h & 0xFFFF) as f32 / 65_536.0, (h >> 20) as f32 / 4096.0)
            })
            .collect();
        Texture { name: "test".into(), width, height, texels, mode: TextureMode::Modulate }
    }

    #[test]
    fn texels8_is_each_lanes_own_lookup() {
        // Three textures, an untextured material and two materials sharing a texture, in
        // every mix of lanes (groups of 1 to 8 lanes on one texture, below and above
        // MIN_LANES), against each lane's scalar lookup.
        use crate::scene::{Camera, Lens, Material, SceneBuilder};
        let camera = Camera {
            eye: Vec3::ZERO,
            look_at: Vec3::NEG_Z,
            up: Vec3::Y,
            vfov_deg: 45.0,
            width: 1,
            height: 1,
            lens: Lens::PINHOLE,
        };
        let mut b = SceneBuilder::new(std::path::Path::new("test"), camera);
        for k in 0..3 {
            b.add_texture(texture(3 + k, 2 + k, k));
        }
        let mats = [None, Some(0), Some(1), Some(2), Some(1)]
            .map(|texture| b.add_material(Material { texture, ..Material::default() }));
        let scene = b.finish();
        let mut state = 12345u64;
        for _ in 0..4000 {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let material: [u32; 8] = std::array::from_fn(|i| mats[((state >> (3 * i + 20)) % 5) as usize]);
            let uv: [Vec2; 8] =
                std::array::from_fn(|i| Vec2::new(i as f32 * 0.37 - 1.1, (state >> i) as u8 as f32 / 97.0));
            let lanes = (state >> 8) as u32 & 0xFF;
            let textured = (0..8)
                .filter(|&i| lanes & (1 << i) != 0 && scene.materials[material[i] as usize].texture.is_some())
                .fold(0u32, |m, i| m | 1 << i);
            octoray_intersect::simd::isa::require();
            // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
            let got = unsafe { texels8(&scene, &material, &uv, textured) };
            for i in 0..8 {
                let want = match scene.materials[material[i] as usize].texture {
                    Some(t) if textured & (1 << i) != 0 => scene.textures[t as usize].lookup(uv[i]),
                    _ => Vec3::ZERO,
                };
                assert_eq!(got[i].to_array().map(f32::to_bits), want.to_array().map(f32::to_bits), "lane {i}");
            }
        }
    }

    #[test]
    fn lanes_are_the_scalar_lookup_bit_for_bit() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let edges = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            1e-9,
            -1e-9,
            1.0 - f32::EPSILON,
            1e30,
            -1e30,
            7.25,
            -3.75,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MIN_POSITIVE,
        ];
        for (w, h) in [(1, 1), (1, 7), (2, 3), (16, 16), (37, 5), (640, 480)] {
            let tex = texture(w, h, w * 31 + h);
            for round in 0..400 {
                let uv: [Vec2; 8] = std::array::from_fn(|_| {
                    let r = next();
                    let pick = |bits: u64| {
                        if bits.is_multiple_of(4) {
                            edges[(bits >> 2) as usize % edges.len()]
                        } else {
                            // Texel centres and edges, and random points around [−3, 3].
                            let k = ((bits >> 8) % 2048) as f32 / 2048.0 * 6.0 - 3.0;
                            if bits % 4 == 1 { (k * w as f32).round() / (2.0 * w as f32) } else { k }
                        }
                    };
                    Vec2::new(pick(r), pick(r >> 32))
                });
                let got = lookup8(&tex, &uv);
                for (i, (g, c)) in got.iter().zip(uv).enumerate() {
                    let want = tex.lookup(c);
                    assert_eq!(
                        g.to_array().map(f32::to_bits),
                        want.to_array().map(f32::to_bits),
                        "{w}x{h}, round {round}, lane {i}, uv {c:?}"
                    );
                }
            }
        }
    }
}
