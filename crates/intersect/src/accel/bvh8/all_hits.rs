//! Every hit of one ray through the 8-wide tree, not only the closest: every child whose box
//! the ray enters within (tmin, tmax) is visited (the interval never shrinks), every primitive
//! of a reached leaf is tested, and each hit is reported with the place on its triangle where
//! it lies ([`Feature`]), so that the caller can count a ray through a shared edge or vertex
//! once (`Accel::intersect_all1`).
//!
//! The triangle tests are the leaf kernels the closest-hit traversals run (same t, u, v bits);
//! a sphere gives both roots of the quadratic that `kernels::sphere::intersect_sphere` solves,
//! by the same operations.

use super::Bvh8;
use super::node::{EMPTY, LEAF_BIT, leaf_of};
use super::traversal1::{RaySlabs, slab_test8};
use crate::accel::leaves::{Leaves, NONE};
use crate::geometry::aabb::SLAB_FAR_SCALE;
use crate::geometry::{Ray, Ray8};
use crate::kernels::triangle_watertight::{self, ShearedRay, ShearedRays8, edge_functions};
use crate::kernels::{LANES_BELOW, Spheres8, TriangleTest, Triangles8};
use crate::simd::set_lanes;
use glam::Vec3;

/// Where on its triangle a hit lies, by the watertight test's edge functions: inside, or
/// exactly on an edge or a corner (an edge function exactly 0, after the test's f64
/// recomputation). Edges and corners are named by their corners' positions (the bits of each
/// coordinate, −0 as +0), so neighbours sharing an edge name it alike whatever their vertex
/// order, and so do two copies of a vertex in an unindexed mesh. Möller–Trumbore hits and
/// sphere hits are always [`Feature::Interior`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Feature {
    Interior,
    /// The edge's two corners, the smaller bit pattern first.
    Edge([u32; 3], [u32; 3]),
    Vertex([u32; 3]),
}

/// One hit of [`Bvh8::all_hits`]: distance, primitive, barycentrics (0 for spheres) and where
/// on the primitive it lies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawHit {
    pub t: f32,
    pub primitive: u32,
    pub u: f32,
    pub v: f32,
    pub feature: Feature,
}

fn key(p: Vec3) -> [u32; 3] {
    // Adding +0 turns −0 into +0 and changes nothing else.
    (p + Vec3::ZERO).to_array().map(f32::to_bits)
}

fn edge(a: Vec3, b: Vec3) -> Feature {
    let (a, b) = (key(a), key(b));
    if a <= b { Feature::Edge(a, b) } else { Feature::Edge(b, a) }
}

/// The feature of a watertight hit of `ray` on triangle `[v0, v1, v2]`: the edge functions
/// recomputed as `triangle_watertight::intersect_sheared` computes them (the same operations, so
/// the same zeros as the 8-wide kernel's lane).
pub fn watertight_feature(ray: &ShearedRay, [v0, v1, v2]: [Vec3; 3]) -> Feature {
    let (kx, ky, kz) = (ray.kx, ray.ky, ray.kz);
    let shear = |p: Vec3| {
        let a = p - ray.origin;
        (a[kx] - ray.sx * a[kz], a[ky] - ray.sy * a[kz])
    };
    let ((ax, ay), (bx, by), (cx, cy)) = (shear(v0), shear(v1), shear(v2));
    // u: the edge v1–v2 (v0's weight), v: v2–v0, w: v0–v1.
    let (u, v, w) = edge_functions(ax, ay, bx, by, cx, cy);
    match (u == 0.0, v == 0.0, w == 0.0) {
        (false, false, false) => Feature::Interior,
        (true, false, false) => edge(v1, v2),
        (false, true, false) => edge(v2, v0),
        (false, false, true) => edge(v0, v1),
        (true, true, false) => Feature::Vertex(key(v2)),
        (false, true, true) => Feature::Vertex(key(v0)),
        (true, false, true) => Feature::Vertex(key(v1)),
        // All three zero: the determinant is 0 and the test reports no hit.
        (true, true, true) => Feature::Interior,
    }
}

/// Both roots of `ray` against the sphere (`center`, `radius`) that lie in (tmin, tmax), nearer
/// first; one where they are equal (a tangent ray). The operations of
/// `kernels::sphere::intersect_sphere`, so the nearer root in range has its t bits.
pub fn sphere_roots(ray: &Ray, center: Vec3, radius: f32) -> [Option<f32>; 2] {
    let d = ray.dir;
    let a = d.dot(d);
    let f = ray.origin - center;
    let b = -f.dot(d);
    let l = f + d * (b / a);
    let r2 = radius * radius;
    let disc = a * (r2 - l.dot(l));
    if !(disc >= 0.0) {
        return [None, None];
    }
    let c = f.dot(f) - r2;
    let q = b + b.signum() * disc.sqrt();
    let (t0, t1) = if q == 0.0 {
        let t = (r2 / a).sqrt();
        (-t, t)
    } else {
        let (x, y) = (c / q, q / a);
        if x <= y { (x, y) } else { (y, x) }
    };
    let inside = |t: f32| t > ray.tmin && t < ray.tmax;
    match (inside(t0), inside(t1) && t1 != t0) {
        (true, true) => [Some(t0), Some(t1)],
        (true, false) => [Some(t0), None],
        (false, true) => [Some(t1), None],
        (false, false) => [None, None],
    }
}

/// One ray's traversal state for [`Bvh8::all_hits`].
struct AllHitsRay<'a> {
    ray: &'a Ray,
    packet: Ray8,
    sheared: Option<(ShearedRay, ShearedRays8)>,
}

impl Bvh8 {
    /// Every hit of `ray` within (tmin, tmax), appended to `out` in no particular order: each
    /// triangle hit by its test once, each sphere at both roots in range. Needs no stack bound:
    /// the stack is `stack`, cleared first (a caller tracing many rays passes the same one).
    ///
    /// # Safety
    /// Compiled for AVX2 (`simd::isa`): called from code compiled for it, or after
    /// `isa::require()`.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub fn all_hits(&self, leaves: &Leaves, ray: &Ray, stack: &mut Vec<u32>, out: &mut Vec<RawHit>) {
        stack.clear();
        if self.root == EMPTY || leaves.is_empty() {
            return;
        }
        let packet = Ray8::splat(ray);
        let sheared = leaves.watertight.then(|| {
            let s = ShearedRay::new(ray);
            (s, ShearedRays8::splat(&s))
        });
        let state = AllHitsRay { ray, packet, sheared };
        // As in the closest-hit traversal: only rays whose reciprocal is infinite somewhere
        // need the slab test that tolerates 0·inf.
        let inv = crate::geometry::ray::reciprocal(ray.dir);
        if (inv * SLAB_FAR_SCALE).is_finite() {
            self.all_hits_from::<false>(leaves, &state, stack, out);
        } else {
            self.all_hits_from::<true>(leaves, &state, stack, out);
        }
    }

    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn all_hits_from<const GUARD: bool>(
        &self,
        leaves: &Leaves,
        r: &AllHitsRay,
        stack: &mut Vec<u32>,
        out: &mut Vec<RawHit>,
    ) {
        let slabs = RaySlabs::from_packet(&r.packet, r.ray);
        stack.push(self.root);
        while let Some(c) = stack.pop() {
            if c & LEAF_BIT != 0 {
                let leaf = leaf_of(leaves, c);
                if leaf.triangles != NONE {
                    leaves.with_triangles(leaf.triangles, |b| triangle_hits(b, r, out));
                }
                if leaf.spheres != NONE {
                    sphere_hits(&leaves.spheres[leaf.spheres as usize], r.ray, out);
                }
                continue;
            }
            let n = self.node(c);
            let (_, bits) = slab_test8::<GUARD>(&slabs, n.boxes(), r.ray.tmax);
            let bits = bits & n.occupied();
            for i in set_lanes(bits) {
                stack.push(n.children()[i]);
            }
        }
    }
}

/// Every hit of the ray against a triangle batch, by the kernel `Triangles8::intersect1`
/// runs.
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
fn triangle_hits(b: &Triangles8, r: &AllHitsRay, out: &mut Vec<RawHit>) {
    let (p0, p1, p2) = b.lanes();
    let h = match (b.test, &r.sheared) {
        (TriangleTest::Watertight, Some((_, s8))) => {
            triangle_watertight::intersect8(s8, r.packet.tmin, r.packet.tmax, p0, p1, p2, b.primitive)
        }
        (TriangleTest::Watertight, None) => panic!("a watertight batch needs the ray's shear"),
        (TriangleTest::Moeller, _) => crate::kernels::triangle_moeller::intersect8(&r.packet, p0, p1, p2, b.primitive),
    };
    let (t, u, v) = (h.t.to_array(), h.u.to_array(), h.v.to_array());
    for i in set_lanes((h.mask & LANES_BELOW[b.len as usize]).to_bitmask()) {
        let feature = match (b.test, &r.sheared) {
            (TriangleTest::Watertight, Some((s, _))) => {
                let corner = |p: &[[f32; 8]; 3]| Vec3::new(p[0][i], p[1][i], p[2][i]);
                watertight_feature(s, [corner(&b.p0), corner(&b.p1), corner(&b.p2)])
            }
            _ => Feature::Interior,
        };
        out.push(RawHit { t: t[i], primitive: b.primitive[i], u: u[i], v: v[i], feature });
    }
}

/// Both roots in range of the ray against each sphere of a batch.
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
fn sphere_hits(b: &Spheres8, ray: &Ray, out: &mut Vec<RawHit>) {
    for i in 0..b.len as usize {
        let c = Vec3::new(b.center[0][i], b.center[1][i], b.center[2][i]);
        for t in sphere_roots(ray, c, b.radius[i]).into_iter().flatten() {
            out.push(RawHit { t, primitive: b.primitive[i], u: 0.0, v: 0.0, feature: Feature::Interior });
        }
    }
}
