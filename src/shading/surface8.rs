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
use crate::scene::Scene;
use glam::{Vec2, Vec3};
use octoray_intersect::accel::Primitives;
use octoray_intersect::geometry::Hit8;
use octoray_intersect::geometry::Real;
use octoray_intersect::geometry::vec3x8::{Vec3x8, lane_mask, select3};
use octoray_intersect::simd::f32x8;
use octoray_intersect::simd::set_lanes;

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

/// glam's `normalize_or_zero`: v · (1/|v|) where 1/|v| is finite and positive, else zero.
#[inline(always)]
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
    #[inline(always)]
    fn get(&self) -> Vec3x8 {
        Vec3x8 { x: f32x8::from(self.0[0]), y: f32x8::from(self.0[1]), z: f32x8::from(self.0[2]) }
    }
}

/// The surface points of the hits `h` of rays (`origin`, `dir`), 8 lanes wide.
#[inline(always)]
pub fn surface_points8(
    scene: &Scene,
    prims: &impl Primitives,
    h: &Hit8,
    origin: Vec3x8,
    dir: Vec3x8,
) -> SurfacePoints8 {
    let n_spheres = prims.sphere_count();
    // Gather each lane's primitive: spheres' centre and radius, triangles' Möller–Trumbore
    // form and vertex normals.
    let (mut center, mut radius) = (Gather3::default(), [0.0f32; 8]);
    let (mut v0, mut e1, mut e2) = (Gather3::default(), Gather3::default(), Gather3::default());
    let (mut vn0, mut vn1, mut vn2) = (Gather3::default(), Gather3::default(), Gather3::default());
    let (mut sphere_bits, mut normal_bits, mut textured) = (0u32, 0u32, 0u32);
    let mut material = [0u32; 8];
    let rest = h.lanes() & 0xFF;
    for i in set_lanes(rest) {
        let prim = h.primitive[i] as usize;
        if prim < n_spheres {
            let (c, r) = prims.sphere(prim);
            center.set(i, c);
            radius[i] = r;
            sphere_bits |= 1 << i;
            material[i] = scene.spheres[prim].material;
        } else {
            let e = &prims.triangle(prim - n_spheres);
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
    let s_err = (c.abs() + nr.abs()).scale(f32x8::splat(<f32 as Real>::gamma(6)));

    // Triangles: p from the barycentrics, its bound's largest coordinate in all three.
    let (v0, e1, e2) = (v0.get(), e1.get(), e2.get());
    let (u, v) = (h.u, h.v);
    let w = f32x8::ONE - u - v;
    let (e1u, e2v) = (e1.scale(u), e2.scale(v));
    let tp = v0 + e1u + e2v;
    let b = (v0.abs() + e1u.abs() + e2v.abs()).scale(f32x8::splat(<f32 as Real>::gamma(4)));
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
    let rest = textured & h.lanes();
    for i in set_lanes(rest) {
        let prim = h.primitive[i] as usize;
        uv[i] = if prim < n_spheres {
            sphere_uv(sn.lane(i))
        } else {
            let t = &scene.triangles[prim - n_spheres];
            triangle_uv(scene, t, u.as_array()[i], v.as_array()[i], w.as_array()[i])
        };
    }
    SurfacePoints8 { p, p_error, ng, ns, uv, material, entering: entering.to_bitmask(), textured: textured & h.lanes() }
}
