//! SoA batches of up to 8 triangles, the leaves of the packet BVH: 8 rays against every
//! triangle of a batch (Möller–Trumbore or watertight, lane for lane the scalar kernels), and
//! one ray against all 8 triangles at once.

use super::triangle_watertight::{self, ShearedRays8};
use super::{LANES_BELOW, TriangleTest, closest_lane, triangle_moeller::intersect8_normal};
use crate::geometry::Hit;
use crate::geometry::vec3x8::Vec3x8;
use crate::geometry::{Hit8, Ray8};
use crate::kernels::triangle_moeller::TriangleEdges;
use crate::simd::f32x8;
use crate::simd::set_lanes;
use glam::Vec3;

/// Up to 8 triangles in SoA form with their primitive ids, in the form their test needs:
/// Möller–Trumbore: `p0, p1, p2` = v0, e1, e2; watertight: the corners v0, v1, v2. Unused
/// lanes hold NaN, which never hits either test: every comparison with NaN is false. (Not a
/// degenerate triangle at the origin: its three equal corners make the watertight edge
/// functions exactly 0, which sends the lane to the f64 fallback on every single-ray test of a
/// part-filled batch, which is slow.)
#[derive(Debug, Clone, Copy)]
pub struct Triangles8 {
    pub p0: [[f32; 8]; 3],
    pub p1: [[f32; 8]; 3],
    pub p2: [[f32; 8]; 3],
    pub primitive: [u32; 8],
    pub len: u32,
    pub test: TriangleTest,
}

impl Triangles8 {
    /// A Möller–Trumbore batch.
    pub fn new(tris: &[(u32, TriangleEdges)]) -> Self {
        Self::collect(TriangleTest::Moeller, tris.iter().map(|(id, t)| (*id, [t.v0, t.e1, t.e2])))
    }

    /// A watertight batch of triangles given by their corners.
    pub fn new_watertight(tris: &[(u32, [Vec3; 3])]) -> Self {
        Self::collect(TriangleTest::Watertight, tris.iter().copied())
    }

    /// The batch of at most 8 (asserted) triangles (id, vectors), the vectors in the form
    /// `test` needs: (v0, e1, e2) for Möller–Trumbore, the corners for the watertight test.
    pub fn collect(test: TriangleTest, tris: impl IntoIterator<Item = (u32, [Vec3; 3])>) -> Self {
        let mut b = Triangles8 {
            p0: [[f32::NAN; 8]; 3],
            p1: [[f32::NAN; 8]; 3],
            p2: [[f32::NAN; 8]; 3],
            primitive: [u32::MAX; 8],
            len: 0,
            test,
        };
        for (i, (id, [p0, p1, p2])) in tris.into_iter().enumerate() {
            assert!(i < 8, "a batch holds at most 8 triangles");
            for c in 0..3 {
                b.p0[c][i] = p0[c];
                b.p1[c][i] = p1[c];
                b.p2[c][i] = p2[c];
            }
            b.primitive[i] = id;
            b.len = i as u32 + 1;
        }
        b
    }

    #[inline]
    fn splat(a: &[[f32; 8]; 3], i: usize) -> Vec3x8 {
        Vec3x8 { x: f32x8::splat(a[0][i]), y: f32x8::splat(a[1][i]), z: f32x8::splat(a[2][i]) }
    }

    /// The three stored vectors of every lane.
    #[inline]
    pub fn lanes(&self) -> (Vec3x8, Vec3x8, Vec3x8) {
        let v = |a: &[[f32; 8]; 3]| Vec3x8 { x: f32x8::from(a[0]), y: f32x8::from(a[1]), z: f32x8::from(a[2]) };
        (v(&self.p0), v(&self.p1), v(&self.p2))
    }

    /// Runs the test of every triangle in `triangles` (bit i: lane i) against the 8 rays, in
    /// lane order, and hands each result to `f` with the rays, which `f`
    /// may shorten before the next test. A batch with no triangle left computes nothing.
    #[inline(always)]
    fn each_test(
        &self,
        triangles: u32,
        rays: &mut Ray8,
        sheared: Option<&ShearedRays8>,
        mut f: impl FnMut(&mut Ray8, usize, Hit8),
    ) {
        let mut lanes = set_lanes(triangles & ((1 << self.len) - 1)).peekable();
        if lanes.peek().is_none() {
            // Every triangle culled: no normals needed.
            return;
        }
        let normals = self.normals();
        for i in lanes {
            let (p0, p1, p2) = (Self::splat(&self.p0, i), Self::splat(&self.p1, i), Self::splat(&self.p2, i));
            let result = match (self.test, sheared) {
                (TriangleTest::Watertight, Some(s)) => {
                    triangle_watertight::intersect8(s, rays.tmin, rays.tmax, p0, p1, p2, [self.primitive[i]; 8])
                }
                (TriangleTest::Watertight, None) => panic!("a watertight batch needs the packet's shear"),
                (TriangleTest::Moeller, _) => {
                    intersect8_normal(rays, p0, p1, p2, Self::splat(&normals, i), [self.primitive[i]; 8])
                }
            };
            f(rays, i, result);
        }
    }

    /// Möller–Trumbore's normals e1 × e2 of the 8 lanes (zeros for a watertight batch, which
    /// needs none): one SIMD cross product per leaf instead of one per triangle test.
    #[inline(always)]
    fn normals(&self) -> [[f32; 8]; 3] {
        if self.test == TriangleTest::Watertight {
            return [[0.0; 8]; 3];
        }
        let (_, e1, e2) = self.lanes();
        let n = e1.cross_fused(e2);
        [n.x.to_array(), n.y.to_array(), n.z.to_array()]
    }

    /// All 8 rays against every triangle of the batch; hits before a lane's own
    /// ([`Hit8::record`]) replace it, and the lane's `rays.tmax` becomes their search limit.
    #[inline]
    pub fn intersect_packet(&self, rays: &mut Ray8, hits: &mut Hit8) {
        let sheared = (self.test == TriangleTest::Watertight).then(|| ShearedRays8::new(rays));
        self.intersect_packet_with(rays, hits, sheared.as_ref(), u32::MAX);
    }

    /// [`intersect_packet`](Self::intersect_packet) with the packet's watertight shear
    /// computed once by the caller (`ShearedRays8::new(rays)`; needed for watertight batches),
    /// for the triangles in `triangles` only (bit i: lane i; the others are skipped).
    #[inline(always)]
    pub fn intersect_packet_with(
        &self,
        rays: &mut Ray8,
        hits: &mut Hit8,
        sheared: Option<&ShearedRays8>,
        triangles: u32,
    ) {
        self.each_test(triangles, rays, sheared, |rays, i, h| {
            hits.record(&mut rays.tmax, h.mask, self.primitive[i], h.t, h.u, h.v);
        });
    }

    /// Shadow rays: lanes of `occluded` become set when any triangle lies within (tmin, tmax).
    #[inline]
    pub fn occluded_packet(&self, rays: &Ray8, occluded: &mut f32x8) {
        let sheared = (self.test == TriangleTest::Watertight).then(|| ShearedRays8::new(rays));
        self.occluded_packet_with(rays, occluded, sheared.as_ref(), u32::MAX);
    }

    /// [`occluded_packet`](Self::occluded_packet) with the shear computed by the caller, for
    /// the triangles in `triangles` only.
    #[inline(always)]
    pub fn occluded_packet_with(
        &self,
        rays: &Ray8,
        occluded: &mut f32x8,
        sheared: Option<&ShearedRays8>,
        triangles: u32,
    ) {
        // A copy the tests only read (inlined, it stays in registers).
        let mut rays = *rays;
        self.each_test(triangles, &mut rays, sheared, |_, _, h| *occluded |= h.mask);
    }
}

impl Triangles8 {
    /// One ray (broadcast in `packet`, with its watertight shear `sheared` for a watertight
    /// batch, see [`ShearedRays8::splat`]) against the 8 triangles at once: the closest hit
    /// below `tmax` (of equal t, the lowest primitive number).
    #[inline(always)]
    pub fn intersect1(&self, packet: &Ray8, sheared: Option<&ShearedRays8>, tmax: f32) -> Option<Hit> {
        let b = self;
        let r = Ray8 { tmax: f32x8::splat(tmax), ..*packet };
        let (p0, p1, p2) = b.lanes();
        let h = match b.test {
            TriangleTest::Moeller => super::triangle_moeller::intersect8(&r, p0, p1, p2, b.primitive),
            TriangleTest::Watertight => {
                let s = sheared.expect("a watertight batch needs the ray's shear");
                triangle_watertight::intersect8(s, r.tmin, r.tmax, p0, p1, p2, b.primitive)
            }
        };
        closest_lane(h.mask & LANES_BELOW[b.len as usize], h.t, &b.primitive)
            .map(|i| Hit::new(h.t.as_array()[i], h.u.as_array()[i], h.v.as_array()[i], b.primitive[i]))
    }
}
