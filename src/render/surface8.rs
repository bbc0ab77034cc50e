//! [`surface_point`](super::surface::surface_point) for 8 hits at once: the packet engine's
//! shading points, 8 lanes wide.
//!
//! Each lane's primitive data is gathered (sphere centre and radius, or triangle vertex, edges
//! and vertex normals); then both the sphere and the triangle formulas run 8 lanes wide, in the
//! scalar code's operation order, and each lane takes its primitive's result. IEEE +, −, ×, ÷
//! and √ round the same in every lane, so every lane has the bits of the scalar surface point
//! (tested lane for lane in tests/engine_equality.rs). Texture coordinates are made per lane
//! with the scalar code, and only for textured materials, as there.

use super::surface::{SurfacePoint, sphere_uv, triangle_uv};
use crate::accel::{Hit, PrimitiveSet};
use crate::geometry::Real;
use crate::packet::ray_packet::{Vec3x8, lane_mask, select3};
use crate::scene::Scene;
use glam::{Vec2, Vec3};
use wide::f32x8;

/// Up to 8 hits of one packet: the lanes of `lanes` are hits (the others are ignored).
#[derive(Debug, Clone, Copy)]
pub struct Hits8 {
    pub lanes: u32,
    pub t: f32x8,
    pub prim: [u32; 8],
    pub u: f32x8,
    pub v: f32x8,
}

impl Hits8 {
    /// No hits.
    pub const NONE: Hits8 = Hits8 { lanes: 0, t: f32x8::ZERO, prim: [u32::MAX; 8], u: f32x8::ZERO, v: f32x8::ZERO };

    /// Lane i's hit, if it has one.
    #[inline]
    pub fn lane(&self, i: usize) -> Option<Hit> {
        (self.lanes & (1 << i) != 0).then(|| Hit {
            t: self.t.as_array()[i],
            prim: self.prim[i],
            u: self.u.as_array()[i],
            v: self.v.as_array()[i],
        })
    }
}

/// The surface points of a packet's hits, lane i that of hit i (see [`SurfacePoint`]).
#[derive(Debug, Clone, Copy)]
pub struct SurfacePoints8 {
    pub p: Vec3x8,
    pub p_error: Vec3x8,
    pub ng: Vec3x8,
    pub ns: Vec3x8,
    /// Only for lanes whose material has a texture; (0, 0) elsewhere.
    pub uv: [Vec2; 8],
    pub material: [u32; 8],
    /// Bit i: lane i arrived on the outside.
    pub entering: u32,
    /// Bit i: lane i is a hit on a textured material (its `uv` is set).
    pub textured: u32,
}

impl SurfacePoints8 {
    /// Lane i as the scalar [`SurfacePoint`].
    #[inline]
    pub fn lane(&self, i: usize) -> SurfacePoint {
        SurfacePoint {
            p: self.p.lane(i),
            p_error: self.p_error.lane(i),
            ng: self.ng.lane(i),
            ns: self.ns.lane(i),
            uv: self.uv[i],
            material: self.material[i],
            entering: self.entering & (1 << i) != 0,
        }
    }
}

#[inline]
fn abs3(a: Vec3x8) -> Vec3x8 {
    Vec3x8 { x: a.x.abs(), y: a.y.abs(), z: a.z.abs() }
}

/// glam's `normalize_or_zero`: v · (1/|v|) where 1/|v| is finite and positive, else zero.
#[inline]
fn normalize_or_zero8(v: Vec3x8) -> Vec3x8 {
    let rcp = f32x8::ONE / v.dot(v).sqrt();
    let ok = rcp.is_finite() & rcp.simd_gt(f32x8::ZERO);
    select3(ok, v.scale(rcp), Vec3x8::splat(Vec3::ZERO))
}

/// Columns of 8 lanes of three-component vectors, filled lane by lane.
#[derive(Default)]
struct Gather3([[f32; 8]; 3]);

impl Gather3 {
    #[inline]
    fn set(&mut self, i: usize, v: Vec3) {
        (self.0[0][i], self.0[1][i], self.0[2][i]) = (v.x, v.y, v.z);
    }
    #[inline]
    fn get(&self) -> Vec3x8 {
        Vec3x8 { x: f32x8::from(self.0[0]), y: f32x8::from(self.0[1]), z: f32x8::from(self.0[2]) }
    }
}

/// The surface points of the hits `h` of rays (`origin`, `dir`), 8 lanes wide.
pub fn surface_points8(scene: &Scene, prims: &PrimitiveSet, h: &Hits8, origin: Vec3x8, dir: Vec3x8) -> SurfacePoints8 {
    let n_spheres = prims.spheres.len();
    // Gather each lane's primitive: spheres' centre and radius, triangles' Möller–Trumbore
    // form and vertex normals.
    let (mut center, mut radius) = (Gather3::default(), [0.0f32; 8]);
    let (mut v0, mut e1, mut e2) = (Gather3::default(), Gather3::default(), Gather3::default());
    let (mut vn0, mut vn1, mut vn2) = (Gather3::default(), Gather3::default(), Gather3::default());
    let (mut sphere_bits, mut normal_bits, mut textured) = (0u32, 0u32, 0u32);
    let mut material = [0u32; 8];
    let mut rest = h.lanes & 0xFF;
    while rest != 0 {
        let i = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        let prim = h.prim[i] as usize;
        if prim < n_spheres {
            let (c, r) = prims.spheres[prim];
            center.set(i, c);
            radius[i] = r;
            sphere_bits |= 1 << i;
            material[i] = scene.spheres[prim].material;
        } else {
            let e = &prims.triangles[prim - n_spheres];
            v0.set(i, e.v0);
            e1.set(i, e.e1);
            e2.set(i, e.e2);
            let t = &scene.triangles[prim - n_spheres];
            if t.has_normals() {
                let vn = |k: usize| scene.vertices.normals[t.n[k] as usize];
                vn0.set(i, vn(0));
                vn1.set(i, vn(1));
                vn2.set(i, vn(2));
                normal_bits |= 1 << i;
            }
            material[i] = t.material;
        }
        if scene.materials[material[i] as usize].texture.is_some() {
            textured |= 1 << i;
        }
    }
    let zero = f32x8::ZERO;

    // Spheres: the hit reprojected onto the sphere (see surface.rs for the error bound).
    let (c, r) = (center.get(), f32x8::from(radius));
    let q = origin + dir.scale(h.t);
    let d = q - c;
    let len = d.dot(d).sqrt();
    let dn = Vec3x8 { x: d.x / len, y: d.y / len, z: d.z / len };
    let sn = select3(len.simd_gt(zero), dn, Vec3x8::splat(Vec3::Z));
    let nr = sn.scale(r);
    let sp = c + nr;
    let s_err = (abs3(c) + abs3(nr)).scale(f32x8::splat(<f32 as Real>::gamma(6)));

    // Triangles: p from the barycentrics, its bound's largest coordinate in all three.
    let (v0, e1, e2) = (v0.get(), e1.get(), e2.get());
    let (u, v) = (h.u, h.v);
    let w = f32x8::ONE - u - v;
    let (e1u, e2v) = (e1.scale(u), e2.scale(v));
    let tp = v0 + e1u + e2v;
    let b = (abs3(v0) + abs3(e1u) + abs3(e2v)).scale(f32x8::splat(<f32 as Real>::gamma(4)));
    let gt_max = |a: f32x8, b: f32x8| a.simd_gt(b).select(a, b);
    let b = gt_max(gt_max(b.x, b.y), b.z);
    let t_err = Vec3x8 { x: b, y: b, z: b };
    let tng = normalize_or_zero8(e1.cross(e2));
    let tns = if normal_bits != 0 {
        let n = vn0.get().scale(w) + vn1.get().scale(u) + vn2.get().scale(v);
        let n = normalize_or_zero8(n);
        // Zero-length or cancelling vertex normals: the geometric normal.
        let is_zero = n.x.simd_eq(zero) & n.y.simd_eq(zero) & n.z.simd_eq(zero);
        select3(lane_mask(normal_bits) & !is_zero, n, tng)
    } else {
        tng
    };

    let is_sphere = lane_mask(sphere_bits);
    let p = select3(is_sphere, sp, tp);
    let p_error = select3(is_sphere, s_err, t_err);
    let outward = select3(is_sphere, sn, tng);
    let shading = select3(is_sphere, sn, tns);
    let entering = dir.dot(outward).simd_le(zero);
    let flip = entering.select(f32x8::ONE, -f32x8::ONE);
    let ng = outward.scale(flip);
    let ns = shading.scale(flip);
    // An interpolated normal leaning past the horizon: the geometric normal.
    let ns = select3(ns.dot(ng).simd_lt(zero), ng, ns);

    let mut uv = [Vec2::ZERO; 8];
    let mut rest = textured & h.lanes;
    while rest != 0 {
        let i = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        let prim = h.prim[i] as usize;
        uv[i] = if prim < n_spheres {
            sphere_uv(sn.lane(i))
        } else {
            let t = &scene.triangles[prim - n_spheres];
            triangle_uv(scene, t, u.as_array()[i], v.as_array()[i], w.as_array()[i])
        };
    }
    SurfacePoints8 { p, p_error, ng, ns, uv, material, entering: entering.to_bitmask(), textured: textured & h.lanes }
}

/// [`offset_ray_origin`](crate::geometry::offset_ray_origin) of 8 points: p moved by
/// |n|·p_error along n, then each coordinate one float further away from the surface.
#[inline]
pub fn offset_ray_origin8(p: Vec3x8, p_error: Vec3x8, n: Vec3x8) -> Vec3x8 {
    let d = abs3(n).dot(p_error);
    let po = p + n.scale(d);
    Vec3x8 { x: away8(po.x, n.x), y: away8(po.y, n.y), z: away8(po.z, n.z) }
}

/// Per lane: `x.next_up()` where n > 0, `x.next_down()` where n < 0, else x (on the bits:
/// one step toward +inf is +1 on a positive float's bits and −1 on a negative one's; ±0 steps
/// to the smallest float of the direction's sign; NaN and the infinity of the direction stay).
#[inline]
fn away8(x: f32x8, n: f32x8) -> f32x8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    // SAFETY: the target has AVX2 (checked at compile time); register operations only.
    unsafe {
        use std::arch::x86_64::*;
        let ld = |v: f32x8| _mm256_loadu_ps(v.as_array().as_ptr());
        let (xf, nf) = (ld(x), ld(n));
        let zero = _mm256_setzero_ps();
        let xb = _mm256_castps_si256(xf);
        let up = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(nf, zero));
        let down = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_LT_OQ>(nf, zero));
        let negative = _mm256_srai_epi32::<31>(xb);
        // +1 where the step and the sign agree (up on positive, down on negative), else −1.
        let plus = _mm256_xor_si256(up, negative);
        let one = _mm256_set1_epi32(1);
        let delta = _mm256_or_si256(_mm256_and_si256(plus, one), _mm256_andnot_si256(plus, _mm256_set1_epi32(-1)));
        let stepped = _mm256_add_epi32(xb, delta);
        let sign = _mm256_set1_epi32(i32::MIN);
        let is_zero = _mm256_cmpeq_epi32(_mm256_andnot_si256(sign, xb), _mm256_setzero_si256());
        let tiny = _mm256_blendv_epi8(_mm256_or_si256(sign, one), one, up);
        let v = _mm256_blendv_epi8(stepped, tiny, is_zero);
        let nan = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_UNORD_Q>(xf, xf));
        let inf = _mm256_set1_epi32(f32::INFINITY.to_bits() as i32);
        let neg_inf = _mm256_set1_epi32(f32::NEG_INFINITY.to_bits() as i32);
        let stays = _mm256_or_si256(
            _mm256_or_si256(nan, _mm256_andnot_si256(_mm256_or_si256(up, down), _mm256_set1_epi32(-1))),
            _mm256_or_si256(
                _mm256_and_si256(up, _mm256_cmpeq_epi32(xb, inf)),
                _mm256_and_si256(down, _mm256_cmpeq_epi32(xb, neg_inf)),
            ),
        );
        let mut out = [0.0f32; 8];
        _mm256_storeu_ps(out.as_mut_ptr(), _mm256_castsi256_ps(_mm256_blendv_epi8(v, xb, stays)));
        f32x8::from(out)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        let (x, n) = (x.to_array(), n.to_array());
        f32x8::from(std::array::from_fn::<f32, 8, _>(|i| {
            if n[i] > 0.0 {
                x[i].next_up()
            } else if n[i] < 0.0 {
                x[i].next_down()
            } else {
                x[i]
            }
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn away8_is_next_up_and_next_down_lane_for_lane() {
        let xs = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::from_bits(1),
            f32::from_bits(SIGN_BIT | 1),
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            3.5e-3,
            -7.25e12,
        ];
        const SIGN_BIT: u32 = 0x8000_0000;
        for (k, ns) in [[1.0f32; 8], [-1.0; 8], [0.0; 8], [-0.0; 8], [f32::NAN; 8]].iter().enumerate() {
            for chunk in xs.chunks(8) {
                let x: [f32; 8] = chunk.try_into().unwrap();
                let got = away8(f32x8::from(x), f32x8::from(*ns)).to_array();
                for i in 0..8 {
                    let want = if ns[i] > 0.0 {
                        x[i].next_up()
                    } else if ns[i] < 0.0 {
                        x[i].next_down()
                    } else {
                        x[i]
                    };
                    assert_eq!(got[i].to_bits(), want.to_bits(), "x {:e}, normal case {k}", x[i]);
                }
            }
        }
    }
}
