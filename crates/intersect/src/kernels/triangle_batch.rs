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
    ///
    /// Where the CPU runs AVX-512 and two or more triangles are left, they are tested two at a
    /// time ([`Self::each_pair_avx512`]).
    #[inline(always)]
    fn each_test(
        &self,
        triangles: u32,
        rays: &mut Ray8,
        sheared: Option<&ShearedRays8>,
        f: impl FnMut(&mut Ray8, usize, Hit8),
    ) {
        let live = triangles & ((1 << self.len) - 1);
        if live == 0 {
            // Every triangle culled: no normals needed.
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if live & (live - 1) != 0 && crate::simd::isa::avx512() {
            // SAFETY: `isa::avx512` is true only where the CPU has AVX-512 F, BW, CD, DQ and VL.
            return unsafe { self.each_pair_avx512(live, rays, sheared, f) };
        }
        self.each_one(live, rays, sheared, f)
    }

    /// [`Self::each_test`] one triangle at a time: 8 rays against triangle i in 8 lanes.
    #[inline(always)]
    fn each_one(
        &self,
        live: u32,
        rays: &mut Ray8,
        sheared: Option<&ShearedRays8>,
        mut f: impl FnMut(&mut Ray8, usize, Hit8),
    ) {
        let normals = self.normals();
        for i in set_lanes(live) {
            f(rays, i, self.test8(i, rays, sheared, &normals));
        }
    }

    /// 8 rays against triangle `i` (with the batch's `normals` for Möller–Trumbore).
    #[inline(always)]
    fn test8(&self, i: usize, rays: &Ray8, sheared: Option<&ShearedRays8>, normals: &[[f32; 8]; 3]) -> Hit8 {
        let (p0, p1, p2) = (Self::splat(&self.p0, i), Self::splat(&self.p1, i), Self::splat(&self.p2, i));
        match (self.test, sheared) {
            (TriangleTest::Watertight, Some(s)) => {
                triangle_watertight::intersect8(s, rays.tmin, rays.tmax, p0, p1, p2, [self.primitive[i]; 8])
            }
            (TriangleTest::Watertight, None) => panic!("a watertight batch needs the packet's shear"),
            (TriangleTest::Moeller, _) => {
                intersect8_normal(rays, p0, p1, p2, Self::splat(normals, i), [self.primitive[i]; 8])
            }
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
        self.each_test(
            triangles,
            rays,
            sheared,
            #[inline(always)]
            |rays, i, h| {
                hits.record(&mut rays.tmax, h.mask, self.primitive[i], h.t, h.u, h.v);
            },
        );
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
        self.each_test(
            triangles,
            &mut rays,
            sheared,
            #[inline(always)]
            |_, _, h| *occluded |= h.mask,
        );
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

#[cfg(target_arch = "x86_64")]
impl Triangles8 {
    /// [`Self::each_test`] two triangles at a time: 8 rays against triangles i and j in the
    /// 16 lanes of one AVX-512 test (lanes 0–7 triangle i, 8–15 triangle j), the same
    /// arithmetic lane by lane as the 8-lane test, and `f` called for i, then j. Both are
    /// tested against the rays' `tmax` from before i's hits shorten it: a hit of j that
    /// shortened tmax would exclude could only lie beyond i's hit, which the caller's
    /// closest-hit rule ([`Hit8::record`]) drops either way, so the hits are those of the
    /// 8-lane loop. A last odd triangle runs the 8-lane test.
    ///
    /// # Safety
    /// Only where the CPU has `isa::AVX512_FEATURES` (`isa::avx512`).
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt,avx512f,avx512bw,avx512cd,avx512dq,avx512vl")]
    pub(crate) unsafe fn each_pair_avx512(
        &self,
        live: u32,
        rays: &mut Ray8,
        sheared: Option<&ShearedRays8>,
        mut f: impl FnMut(&mut Ray8, usize, Hit8),
    ) {
        use crate::geometry::lanes::LaneHits;
        use crate::geometry::vec3x8::Vec3xN;
        use crate::simd::{Pick16, f32x16};
        use triangle_watertight::ShearedRays;
        let normals = self.normals();
        let twice = |v: &Vec3x8| Vec3xN { x: f32x16::twice(v.x), y: f32x16::twice(v.y), z: f32x16::twice(v.z) };
        let pair = |a: &[[f32; 8]; 3], p: Pick16| Vec3xN {
            x: f32x16::pick(&a[0], p),
            y: f32x16::pick(&a[1], p),
            z: f32x16::pick(&a[2], p),
        };
        let (origin, dir, tmin) = (twice(&rays.origin), twice(&rays.dir), f32x16::twice(rays.tmin));
        // Not `Option::map`, which is not inlined into this function.
        #[allow(clippy::manual_map)]
        let sheared16 = match sheared {
            Some(s) => Some(ShearedRays::twice(s)),
            None => None,
        };
        let mut lanes = set_lanes(live);
        while let Some(i) = lanes.next() {
            let Some(j) = lanes.next() else {
                f(rays, i, self.test8(i, rays, sheared, &normals));
                return;
            };
            let tmax = f32x16::twice(rays.tmax);
            let p = Pick16::new(i, j);
            let (p0, p1, p2) = (pair(&self.p0, p), pair(&self.p1, p), pair(&self.p2, p));
            let h: LaneHits<f32x16> = match (self.test, &sheared16) {
                (TriangleTest::Watertight, Some(s)) => {
                    triangle_watertight::intersect_lanes(s, tmin, tmax, [p0, p1, p2])
                }
                (TriangleTest::Watertight, None) => panic!("a watertight batch needs the packet's shear"),
                (TriangleTest::Moeller, _) => {
                    super::triangle_moeller::intersect_lanes(origin, dir, tmin, tmax, [p0, p1, p2, pair(&normals, p)])
                }
            };
            let half = |mask: f32x8, t: f32x8, u: f32x8, v: f32x8, p: u32| Hit8 {
                mask,
                t,
                u,
                v,
                geometry: [0; 8],
                primitive: [p; 8],
            };
            f(rays, i, half(h.mask.lo(), h.t.lo(), h.u.lo(), h.v.lo(), self.primitive[i]));
            f(rays, j, half(h.mask.hi(), h.t.hi(), h.u.hi(), h.v.hi(), self.primitive[j]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Ray;
    use crate::test_rng::TestRng;

    /// A batch of `n` random triangles near the origin, some of them repeats of the one
    /// before (hit at exactly the same t: the tie rule decides) or sharing its edge (rays
    /// through the edge hit both, and the watertight test's edge functions are exactly 0).
    fn batch(rng: &mut TestRng, test: TriangleTest, n: usize) -> Triangles8 {
        let mut corners: Vec<[Vec3; 3]> = Vec::new();
        for k in 0..n {
            let c = rng.vec3(-1.5, 1.5);
            let mut t = [c, c + rng.vec3(-1.0, 1.0), c + rng.vec3(-1.0, 1.0)];
            if k > 0 && rng.chance(0.25) {
                t = corners[k - 1];
            } else if k > 0 && rng.chance(0.25) {
                t = [corners[k - 1][1], corners[k - 1][0], t[2]];
            }
            corners.push(t);
        }
        let ids = corners.iter().map(|_| rng.below(64));
        Triangles8::collect(
            test,
            ids.zip(&corners).map(|(id, &[a, b, c])| match test {
                TriangleTest::Moeller => (id, [a, b - a, c - a]),
                TriangleTest::Watertight => (id, [a, b, c]),
            }),
        )
    }

    /// 8 rays at the batch's corners, edges' midpoints and random points near it; from one
    /// side (one dominant axis for all) or from anywhere (each lane its own).
    fn rays(rng: &mut TestRng, b: &Triangles8) -> Ray8 {
        let one_side = rng.chance(0.5);
        let corner = |rng: &mut TestRng, k: usize| {
            let i = rng.below(b.len) as usize;
            let v = |a: &[[f32; 8]; 3]| Vec3::new(a[0][i], a[1][i], a[2][i]);
            let (p0, p1, p2) = (v(&b.p0), v(&b.p1), v(&b.p2));
            let (p1, p2) = if b.test == TriangleTest::Moeller { (p0 + p1, p0 + p2) } else { (p1, p2) };
            [p0, p1, p2, (p0 + p1) * 0.5, (p1 + p2) * 0.5][k]
        };
        let lanes: [Ray; 8] = std::array::from_fn(|_| {
            let origin = if one_side { Vec3::new(0.0, 0.0, -8.0) + rng.vec3(-1.0, 1.0) } else { rng.vec3(-6.0, 6.0) };
            let target = match rng.below(3) {
                0 => rng.vec3(-2.0, 2.0),
                _ => {
                    let k = rng.below(5) as usize;
                    corner(rng, k)
                }
            };
            let tmax = if rng.chance(0.2) { rng.range(1.0, 9.0) } else { f32::INFINITY };
            Ray { origin, dir: target - origin, tmin: 0.0, tmax }
        });
        Ray8::from_lanes(&lanes)
    }

    fn bits(h: &Hit8, tmax: f32x8) -> Vec<(u32, u32, u32, u32, u32)> {
        (0..8)
            .map(|l| match h.lane(l) {
                Some(x) => (x.t.to_bits(), x.u.to_bits(), x.v.to_bits(), x.primitive, tmax.as_array()[l].to_bits()),
                None => (u32::MAX, 0, 0, 0, tmax.as_array()[l].to_bits()),
            })
            .collect()
    }

    /// The AVX-512 leaf test (two triangles in 16 lanes) finds the 8-lane loop's hits bit for
    /// bit, and the same occluded lanes: both tests, whole and part-filled batches, any set
    /// of triangles left by the frustum, lanes with and without a hit already, ties between
    /// repeated triangles, rays through shared edges and corners. Where the CPU lacks
    /// AVX-512 it says so and checks nothing; `scripts/avx512/check.sh` (in .ci/run) runs it
    /// on an emulated AVX-512 CPU.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx512_pair_test_finds_the_8_lane_tests_hits() {
        use crate::simd::isa::{self, Isa};
        if isa::detected() != Isa::Avx512 {
            eprintln!("this CPU has no AVX-512 ({}): only the 8-lane test runs here", isa::detected().name());
            return;
        }
        let mut rng = TestRng::new(16);
        let (mut hit_lanes, mut ties, mut occluded) = (0, 0, 0);
        for round in 0..6000 {
            let test = if round % 2 == 0 { TriangleTest::Moeller } else { TriangleTest::Watertight };
            let n = 1 + rng.below(8) as usize;
            let b = batch(&mut rng, test, n);
            let mut rays = rays(&mut rng, &b);
            let mut start = Hit8::NONE;
            for lane in 0..8 {
                if rng.chance(0.2) {
                    let h = Hit::new(rng.range(2.0, 12.0), 0.25, 0.25, rng.below(64));
                    start.keep_lane(&mut rays.tmax, lane, &h);
                }
            }
            let sheared = (test == TriangleTest::Watertight).then(|| ShearedRays8::new(&rays));
            let live = if rng.chance(0.5) { u32::MAX } else { rng.below(256) } & ((1 << b.len) - 1);
            let run = |pairs: bool| {
                let (mut r, mut hits, mut occ) = (rays, start, f32x8::ZERO);
                let mut r2 = rays;
                let record =
                    |r: &mut Ray8, i: usize, h: Hit8| hits.record(&mut r.tmax, h.mask, b.primitive[i], h.t, h.u, h.v);
                let occlude = |_: &mut Ray8, _: usize, h: Hit8| occ |= h.mask;
                if pairs {
                    // SAFETY: the CPU has AVX-512 F, BW, CD, DQ and VL (checked above).
                    unsafe {
                        b.each_pair_avx512(live, &mut r, sheared.as_ref(), record);
                        b.each_pair_avx512(live, &mut r2, sheared.as_ref(), occlude);
                    }
                } else {
                    b.each_one(live, &mut r, sheared.as_ref(), record);
                    b.each_one(live, &mut r2, sheared.as_ref(), occlude);
                }
                (bits(&hits, r.tmax), occ.to_bitmask())
            };
            let (want, got) = (run(false), run(true));
            assert_eq!(want, got, "round {round}: {test:?}, triangles {live:#b} of {b:?}, rays {rays:?}");
            hit_lanes += want.0.iter().filter(|h| h.0 != u32::MAX).count();
            occluded += want.1.count_ones();
            let repeats = (1..b.len as usize).filter(|&k| b.p0[0][k] == b.p0[0][k - 1] && b.p1[0][k] == b.p1[0][k - 1]);
            ties += repeats.filter(|&k| live & (3 << (k - 1)) == 3 << (k - 1)).count();
        }
        assert!(
            hit_lanes > 8000 && occluded > 8000 && ties > 500,
            "{hit_lanes} hit lanes, {occluded} occluded, {ties} ties"
        );
    }
}
