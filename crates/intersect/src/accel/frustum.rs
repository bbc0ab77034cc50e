//! Interval frustum of a coherent packet: one SIMD test culls the child boxes of an 8-wide node
//! that no lane of the packet can enter (the idea of Embree's coherent-ray path).
//!
//! For each axis the packet's origins lie in [o_lo, o_hi] and its reciprocal directions in
//! [i_lo, i_hi], all of one sign (the packet shares an octant). Each lane's slab distances
//! (plane − o)·i then lie between the interval products' extremes, so
//!
//!   L = max(min tmin, max over axes of min (near − o)·i),  U = min(max tmax, min over axes of max (far − o)·i)
//!
//! bound every lane's entry from below and exit from above; a child with L > U is missed by
//! all lanes. The 8 children are the 8 lanes of the test, so a node costs one test instead of
//! one 8-ray test per child; only children that pass get the exact per-lane slab test.
//!
//! Guarantee: the cull is wider than every lane's own conservative slab test. L and U carry at
//! most three roundings each (the reciprocal, the subtraction, the product) relative to the
//! exact values, like the per-lane distances; widening them by 2^-20 of their magnitude (about
//! five times those errors together) plus an absolute 1e-30 (for underflow) means a box any
//! lane's slab test enters is never culled. So the traversal visits the same leaves a
//! frustum-free traversal would reach and the hits are identical.

use crate::geometry::Ray8;
use crate::geometry::vec3x8::{lane_max as hmax, lane_min as hmin};
use crate::kernels::Spheres8;
use crate::kernels::TriangleTest;
use crate::kernels::Triangles8;
use crate::simd::f32x8;

/// Relative widening of the bounds (see the module note).
const WIDEN: f32 = 1.0 / (1 << 20) as f32;
/// Absolute widening: covers products that underflow.
const TINY: f32 = 1e-30;

#[derive(Clone, Copy)]
pub(crate) struct Frustum8 {
    /// The origin extreme that minimises (near − o): o_hi for a positive axis, o_lo for a negative one.
    near_org: [f32; 3],
    /// The one that maximises (far − o).
    far_org: [f32; 3],
    inv_lo: [f32; 3],
    inv_hi: [f32; 3],
    tmin: f32,
    tmax: f32,
    neg: [bool; 3],
}

impl Frustum8 {
    /// The frustum of the lanes in `active` (a lane mask), whose directions all have the signs
    /// `neg` and finite reciprocals.
    #[inline(always)]
    pub fn new(rays: &Ray8, active: f32x8, neg: [bool; 3]) -> Self {
        let o = [rays.origin.x, rays.origin.y, rays.origin.z];
        let inv = [rays.inv_dir.x, rays.inv_dir.y, rays.inv_dir.z];
        let (inf, ninf) = (f32x8::INFINITY, f32x8::NEG_INFINITY);
        let lo = |v: f32x8| hmin(active.select(v, inf));
        let hi = |v: f32x8| hmax(active.select(v, ninf));
        let mut f = Frustum8 {
            near_org: [0.0; 3],
            far_org: [0.0; 3],
            inv_lo: [0.0; 3],
            inv_hi: [0.0; 3],
            tmin: lo(rays.tmin),
            tmax: hi(rays.tmax),
            neg,
        };
        for a in 0..3 {
            let (olo, ohi) = (lo(o[a]), hi(o[a]));
            // Positive axis: near − o is smallest at o_hi, far − o largest at o_lo; negative
            // axis (near = the box's hi plane): the largest near − o makes the smallest product.
            (f.near_org[a], f.far_org[a]) = if neg[a] { (olo, ohi) } else { (ohi, olo) };
            f.inv_lo[a] = lo(inv[a]);
            f.inv_hi[a] = hi(inv[a]);
        }
        f
    }

    /// Narrows the upper bound after hits: the largest tmax of the lanes in `active`.
    #[inline]
    pub fn update_tmax(&mut self, rays: &Ray8, active: f32x8) {
        self.tmax = hmax(active.select(rays.tmax, f32x8::NEG_INFINITY));
    }

    /// The children of a node whose 8 child boxes are `boxes` (low and high planes per axis;
    /// bit i for child slot i) that some lane may enter.
    #[inline]
    pub fn children(&self, boxes: ([f32x8; 3], [f32x8; 3])) -> u32 {
        self.children_entry(boxes).0
    }

    /// [`children`](Self::children) and, per slot, a lower bound of every lane's entry
    /// distance (the widened L), which orders the children and is compared with tmax later.
    #[inline]
    pub fn children_entry(&self, (lo, hi): ([f32x8; 3], [f32x8; 3])) -> (u32, f32x8) {
        self.boxes_entry(lo, hi)
    }

    /// The triangles of batch `b` (bit i for lane i) whose bounding box some lane may enter:
    /// a leaf's 8 triangle tests cost 8 times this test, and most of them hit no lane.
    /// The boxes are those the BVH builder puts around each triangle (`PrimitiveSet::bounds`:
    /// the corners as stored, v0 + e1 and v0 + e2 rounded for Möller–Trumbore batches), so a
    /// triangle is culled only where a leaf holding it alone would be; unused lanes (NaN) never pass.
    #[inline]
    pub fn triangles(&self, b: &Triangles8) -> u32 {
        let (p0, p1, p2) = b.lanes();
        let (c1, c2) = match b.test {
            TriangleTest::Moeller => (p0 + p1, p0 + p2),
            TriangleTest::Watertight => (p1, p2),
        };
        let lo = [
            p0.x.fast_min(c1.x).fast_min(c2.x),
            p0.y.fast_min(c1.y).fast_min(c2.y),
            p0.z.fast_min(c1.z).fast_min(c2.z),
        ];
        let hi = [
            p0.x.fast_max(c1.x).fast_max(c2.x),
            p0.y.fast_max(c1.y).fast_max(c2.y),
            p0.z.fast_max(c1.z).fast_max(c2.z),
        ];
        self.boxes_entry(lo, hi).0 & ((1u32 << b.len) - 1)
    }

    /// The spheres of batch `b` (bit i for lane i) whose box (center ± radius, as the BVH
    /// builder's) some lane may enter: a sphere test costs three divisions and a square root.
    #[inline]
    pub fn spheres(&self, b: &Spheres8) -> u32 {
        let r = f32x8::from(b.radius);
        let c = b.center.map(f32x8::from);
        self.boxes_entry(c.map(|c| c - r), c.map(|c| c + r)).0 & ((1u32 << b.len) - 1)
    }

    /// The test of 8 boxes given by their corners, one per lane (see the module note).
    #[inline(always)]
    fn boxes_entry(&self, lo: [f32x8; 3], hi: [f32x8; 3]) -> (u32, f32x8) {
        let zero = f32x8::ZERO;
        let mut enter = f32x8::splat(self.tmin);
        let mut exit = f32x8::splat(self.tmax);
        for a in 0..3 {
            let (near, far) = if self.neg[a] { (hi[a], lo[a]) } else { (lo[a], hi[a]) };
            let (ilo, ihi) = (f32x8::splat(self.inv_lo[a]), f32x8::splat(self.inv_hi[a]));
            // min of x·i over i in [ilo, ihi]: ilo where x ≥ 0, ihi where x < 0 (any sign of i).
            let x = near - f32x8::splat(self.near_org[a]);
            enter = enter.fast_max(x * x.simd_ge(zero).select(ilo, ihi));
            // max of y·i: ihi where y ≥ 0, ilo where y < 0.
            let y = far - f32x8::splat(self.far_org[a]);
            exit = exit.fast_min(y * y.simd_ge(zero).select(ihi, ilo));
        }
        let (w, tiny) = (f32x8::splat(WIDEN), f32x8::splat(TINY));
        let enter = enter - (enter.abs() * w + tiny);
        let exit = exit + (exit.abs() * w + tiny);
        (enter.simd_le(exit).to_bitmask(), enter)
    }

    /// The largest tmax of the lanes the frustum was made for (every lane's upper bound).
    #[inline]
    pub fn tmax(&self) -> f32 {
        self.tmax
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Ray;
    use crate::kernels::triangle_moeller::intersect_triangle;
    use crate::kernels::triangle_watertight::intersect_triangle_watertight;
    use crate::test_rng::TestRng;
    use glam::Vec3;

    /// The frustum of 8 rays, if they are a packet the coherent traversal takes: one direction
    /// octant and finite reciprocals.
    fn coherent_frustum(rays: &[Ray]) -> Option<Frustum8> {
        let sign = |d: Vec3| [d.x < 0.0, d.y < 0.0, d.z < 0.0];
        let neg = sign(rays[0].dir);
        if rays.iter().any(|r| sign(r.dir) != neg || !(Vec3::ONE / r.dir).is_finite()) {
            return None;
        }
        let packet = Ray8::from_rays(rays);
        Some(Frustum8::new(&packet, packet.active(), neg))
    }

    /// A triangle of one of the hard kinds: ordinary, axis-aligned (a flat box), a sliver,
    /// tiny and far from the rays, or huge.
    fn triangle(rng: &mut TestRng) -> [Vec3; 3] {
        let a = rng.vec3(-2.0, 2.0);
        match rng.below(5) {
            0 => [a, a + rng.vec3(-1.0, 1.0), a + rng.vec3(-1.0, 1.0)],
            1 => {
                let (u, v) = (rng.vec3(-1.0, 1.0), rng.vec3(-1.0, 1.0));
                let axis = rng.below(3) as usize;
                let (mut b, mut c) = (a + u, a + v);
                b[axis] = a[axis];
                c[axis] = a[axis];
                [a, b, c]
            }
            2 => {
                let d = rng.vec3(-1.0, 1.0);
                [a, a + d, a + d * 0.5 + rng.vec3(-1e-4, 1e-4)]
            }
            3 => {
                let a = a * 50.0;
                [a, a + rng.vec3(-1e-3, 1e-3), a + rng.vec3(-1e-3, 1e-3)]
            }
            _ => [a * 100.0, rng.vec3(-100.0, 100.0), rng.vec3(-100.0, 100.0)],
        }
    }

    /// Whenever a lane's own test (Möller–Trumbore or watertight) hits a triangle, the
    /// frustum keeps it: 8 triangles per batch, packets of 8 rays from nearby origins aimed at
    /// the triangles' corners, edges and insides (where a too tight cull would lose lanes).
    #[test]
    fn triangle_cull_keeps_every_triangle_a_lane_hits() {
        let mut rng = TestRng::new(5);
        let (mut kept_hits, mut culled) = (0u32, 0u32);
        for _ in 0..20_000 {
            let tris: Vec<[Vec3; 3]> = (0..1 + rng.below(8)).map(|_| triangle(&mut rng)).collect();
            let target_tri = tris[rng.below(tris.len() as u32) as usize];
            let eye = rng.vec3(-8.0, 8.0) * 2.0;
            let spread = [0.0, 1e-3, 0.5][rng.below(3) as usize];
            let mut rays = Vec::new();
            for _ in 0..8 {
                let (u, v) = match rng.below(3) {
                    0 => [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)][rng.below(3) as usize],
                    1 => (rng.range(0.0, 1.0), 0.0),
                    _ => (rng.range(0.0, 0.5), rng.range(0.0, 0.5)),
                };
                let [a, b, c] = target_tri;
                let p = a + (b - a) * u + (c - a) * v;
                let o = eye + rng.vec3(-spread, spread);
                let tmax = if rng.chance(0.2) { (p - o).length() * rng.range(0.9, 1.1) } else { f32::INFINITY };
                rays.push(Ray { origin: o, dir: p - o, tmin: 0.0, tmax });
            }
            let Some(frustum) = coherent_frustum(&rays) else {
                continue;
            };
            for test in [TriangleTest::Moeller, TriangleTest::Watertight] {
                let batch = match test {
                    TriangleTest::Moeller => {
                        let e: Vec<_> = tris
                            .iter()
                            .enumerate()
                            .map(|(i, &[a, b, c])| {
                                (
                                    i as u32,
                                    crate::kernels::triangle_moeller::TriangleEdges { v0: a, e1: b - a, e2: c - a },
                                )
                            })
                            .collect();
                        Triangles8::new(&e)
                    }
                    TriangleTest::Watertight => Triangles8::new_watertight(
                        &tris.iter().enumerate().map(|(i, &t)| (i as u32, t)).collect::<Vec<_>>(),
                    ),
                };
                let kept = frustum.triangles(&batch);
                for (i, &[a, b, c]) in tris.iter().enumerate() {
                    let hit = rays.iter().any(|r| match test {
                        TriangleTest::Moeller => intersect_triangle(r, 0, a, b - a, c - a).is_some(),
                        TriangleTest::Watertight => intersect_triangle_watertight(r, 0, a, b, c).is_some(),
                    });
                    if hit {
                        assert!(kept & (1 << i) != 0, "{test:?}: triangle {i} culled, hit by {rays:?}: {tris:?}");
                        kept_hits += 1;
                    } else if kept & (1 << i) == 0 {
                        culled += 1;
                    }
                }
                assert_eq!(kept >> tris.len(), 0, "lanes past the batch's length kept");
            }
        }
        // The test is void unless both cases occur often.
        assert!(kept_hits > 20_000 && culled > 20_000, "{kept_hits} hit and kept, {culled} culled");
    }

    /// The same for spheres: packets aimed at points of small, ordinary and huge spheres'
    /// silhouettes (grazing) and fronts; no sphere a lane's own test hits is culled.
    #[test]
    fn sphere_cull_keeps_every_sphere_a_lane_hits() {
        use crate::kernels::sphere::intersect_sphere;
        let mut rng = TestRng::new(6);
        let (mut kept_hits, mut culled) = (0u32, 0u32);
        for _ in 0..20_000 {
            let n = 1 + rng.below(8);
            let spheres: Vec<(u32, Vec3, f32)> = (0..n)
                .map(|i| {
                    let r = [1e-3, 0.5, 2.0, 40.0][rng.below(4) as usize] * rng.range(0.5, 1.0);
                    (i, rng.vec3(-3.0, 3.0), r)
                })
                .collect();
            let (_, c, r) = spheres[rng.below(n) as usize];
            let eye = rng.vec3(-8.0, 8.0) * 12.0;
            let spread = [0.0, 1e-3, 0.5][rng.below(3) as usize];
            let rays: Vec<Ray> = (0..8)
                .map(|_| {
                    let o = eye + rng.vec3(-spread, spread);
                    // A point on the silhouette seen from o (the ray grazes), or on the sphere.
                    let to = (c - o).normalize();
                    let side = to.any_orthonormal_pair().0;
                    let p =
                        if rng.chance(0.5) { c + side * r } else { c + rng.vec3(-1.0, 1.0).normalize_or_zero() * r };
                    Ray { origin: o, dir: p - o, tmin: 0.0, tmax: f32::INFINITY }
                })
                .collect();
            let Some(frustum) = coherent_frustum(&rays) else {
                continue;
            };
            let kept = frustum.spheres(&Spheres8::new(&spheres));
            for (i, &(_, c, r)) in spheres.iter().enumerate() {
                if rays.iter().any(|ray| intersect_sphere(ray, 0, c, r).map(|h| h.t).is_some()) {
                    assert!(kept & (1 << i) != 0, "sphere {i} culled, hit by {rays:?}: {spheres:?}");
                    kept_hits += 1;
                } else if kept & (1 << i) == 0 {
                    culled += 1;
                }
            }
            assert_eq!(kept >> n, 0, "lanes past the batch's length kept");
        }
        assert!(kept_hits > 5_000 && culled > 5_000, "{kept_hits} hit and kept, {culled} culled");
    }
}
