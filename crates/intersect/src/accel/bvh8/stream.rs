//! Ray streams through the 8-wide tree: a stream's rays go through the tree together, each node
//! visited once for the subset of the rays that reach it (dynamic ray stream traversal,
//! Barringer and Akenine-Möller 2014, on 8-wide nodes as Fuetterling et al. 2015 do it).
//!
//! The stream is first sorted by direction octant, and each octant's rays go down the tree as
//! one list of (ray id, entry distance): at a node, each ray of the list tests the node's 8
//! child boxes at once (the single-ray test of `traversal1`; the list's octant picks the near
//! and far planes once for all its rays), and its id goes into the list of each child it
//! enters, with its entry distance there. The children are visited nearest first by the mean
//! entry distance of their rays; when a list is taken up, the rays whose closest hit so far
//! lies before their entry are dropped from it. A list of at most `SINGLE_BELOW` rays finishes
//! its subtree ray by ray through `traversal1`; in a leaf each ray tests the leaf's batches
//! alone (one ray against 8 primitives). The lists live in one buffer used as a stack: a
//! node's child lists replace its own list at the top, so the buffer holds the lists of one
//! path of the tree.
//!
//! Guarantees: the box test is `traversal1`'s, bit for bit, so a ray reaches the leaves it
//! would reach alone, and the leaf kernels are the same: each ray's closest hit has the t, u, v
//! of its single-ray traversal (the primitive may differ only where two give exactly the same
//! t). Rays whose reciprocal direction is not finite (which need the NaN-guarded test) are
//! traced alone.

use super::Bvh8;
use super::node::{EMPTY, LEAF_BIT, leaf_of};
use crate::accel::leaves::Leaves;
use crate::geometry::Hit;
use crate::geometry::aabb::SLAB_FAR_SCALE;
use crate::geometry::vec3x8::lane_mask;
use crate::geometry::{Ray, Ray8, Vec3x8};
use crate::kernels::triangle_watertight::{ShearedRay, ShearedRays8};
use crate::simd::f32x8;
use crate::simd::set_lanes;
use glam::Vec3;

/// Lists of at most this many rays finish their subtree one ray at a time.
const SINGLE_BELOW: usize = 4;

/// A stream's rays, structure of arrays: ray i is (`origin[.][i]`, `dir[.][i]`) over
/// (`tmin[i]`, `tmax[i]`).
#[derive(Clone, Copy)]
pub struct StreamRays<'a> {
    pub origin: [&'a [f32]; 3],
    pub dir: [&'a [f32]; 3],
    pub tmin: &'a [f32],
    pub tmax: &'a [f32],
}

impl StreamRays<'_> {
    pub fn len(&self) -> usize {
        self.tmin.len()
    }
    pub fn is_empty(&self) -> bool {
        self.tmin.is_empty()
    }
}

/// One ray of a stream as its traversal reads it, in one cache line: the node test's origin,
/// reciprocals (the far planes' with the conservative scale) and interval, and its direction.
#[derive(Clone, Copy, Default)]
#[repr(C, align(64))]
struct StreamRay {
    origin: [f32; 3],
    tmin: f32,
    inv: [f32; 3],
    /// The closest hit so far (−∞ once an any-hit query found one).
    tmax: f32,
    inv_far: [f32; 3],
    dir: [f32; 3],
}

impl StreamRay {
    fn ray(&self) -> Ray {
        Ray { origin: Vec3::from_array(self.origin), dir: Vec3::from_array(self.dir), tmin: self.tmin, tmax: self.tmax }
    }

    /// The ray broadcast to 8 lanes (the reciprocal made once, in `load`).
    fn packet(&self) -> Ray8 {
        let v = |a: [f32; 3]| Vec3x8::splat(Vec3::from_array(a));
        Ray8 {
            origin: v(self.origin),
            dir: v(self.dir),
            inv_dir: v(self.inv),
            tmin: f32x8::splat(self.tmin),
            tmax: f32x8::splat(self.tmax),
        }
    }
}

/// The buffers of a stream traversal, kept between streams so that tracing one allocates
/// nothing once they have grown to the stream's size.
#[derive(Default)]
pub struct StreamScratch {
    rays: Vec<StreamRay>,
    sheared: Vec<ShearedRay>,
    /// The closest hit so far of each ray.
    hits: Vec<Option<Hit>>,
    /// The lists: (ray id, its entry distance into the list's node).
    lists: Vec<(u32, f32)>,
    /// Per ray of the list being split that is still live: its id, the children it enters and
    /// its entry distances.
    live: Vec<(u32, u32)>,
    enter: Vec<f32x8>,
    /// (child reference, direction octant, start of its list, its length).
    stack: Vec<(u32, u8, u32, u32)>,
}

impl StreamScratch {
    /// Fills the per-ray data of `rays` and pushes the root's lists, one per direction octant;
    /// returns the rays that need the guarded test.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn load(&mut self, rays: &StreamRays, root: u32, watertight: bool) -> Vec<u32> {
        let n = rays.len();
        self.rays.clear();
        self.sheared.clear();
        self.hits.clear();
        self.hits.resize(n, None);
        let mut guarded = Vec::new();
        let mut octant = Vec::with_capacity(n);
        let mut count = [0u32; 8];
        for i in 0..n {
            let o = Vec3::new(rays.origin[0][i], rays.origin[1][i], rays.origin[2][i]);
            let d = Vec3::new(rays.dir[0][i], rays.dir[1][i], rays.dir[2][i]);
            // The reciprocal the single-ray traversal's Ray8::splat makes: 1/d per lane.
            let inv = Vec3::ONE / d;
            let (tmin, tmax) = (rays.tmin[i], rays.tmax[i]);
            self.rays.push(StreamRay {
                origin: o.to_array(),
                tmin,
                inv: inv.to_array(),
                tmax,
                inv_far: (inv * SLAB_FAR_SCALE).to_array(),
                dir: d.to_array(),
            });
            if watertight {
                self.sheared.push(ShearedRay::new(&Ray { origin: o, dir: d, tmin, tmax }));
            }
            let neg = (d.x < 0.0) as u8 | ((d.y < 0.0) as u8) << 1 | ((d.z < 0.0) as u8) << 2;
            // 8: in no octant's list (a dead ray, or one traced alone).
            let mut list = if tmin < tmax { neg } else { 8 };
            if !(inv * SLAB_FAR_SCALE).is_finite() {
                guarded.push(i as u32);
                list = 8;
            } else if list < 8 {
                count[neg as usize] += 1;
            }
            octant.push(list);
        }
        let mut start = [0u32; 8];
        let mut total = 0u32;
        for o in 0..8 {
            start[o] = total;
            total += count[o];
        }
        self.lists.clear();
        self.lists.resize(total as usize, (0, f32::NEG_INFINITY));
        let mut fill = start;
        for (i, &o) in octant.iter().enumerate() {
            if o < 8 {
                self.lists[fill[o as usize] as usize].0 = i as u32;
                fill[o as usize] += 1;
            }
        }
        self.stack.clear();
        for o in 0..8 {
            if count[o] > 0 {
                self.stack.push((root, o as u8, start[o], count[o]));
            }
        }
        guarded
    }

    /// Ray `i` found `h`, before anything found so far ([`Hit::precedes`]): its interval ends
    /// at its search limit (or, for any hit, the ray is done).
    #[inline]
    fn found(&mut self, i: usize, h: Hit, any_hit: bool) {
        self.rays[i].tmax = if any_hit { f32::NEG_INFINITY } else { h.search_limit() };
        self.hits[i] = Some(h);
    }
}

impl Bvh8 {
    /// The closest hits (or, with `any_hit`, whether anything is hit) of a stream of rays,
    /// into `hits` (one per ray).
    ///
    /// # Safety
    /// Compiled for AVX2 (`simd::isa`): called from code compiled for it, or after
    /// `isa::require()`.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub fn trace_stream(
        &self,
        leaves: &Leaves,
        rays: &StreamRays,
        hits: &mut [Option<Hit>],
        any_hit: bool,
        s: &mut StreamScratch,
    ) {
        assert_eq!(rays.len(), hits.len(), "trace_stream: one hit slot per ray");
        if self.root == EMPTY || rays.is_empty() {
            hits.fill(None);
            return;
        }
        let guarded = s.load(rays, self.root, leaves.watertight);
        for &i in &guarded {
            // SAFETY: this function is compiled for, and only called with, the kernels' set.
            s.hits[i as usize] = unsafe { self.intersect_from(leaves, self.root, &s.rays[i as usize].ray(), any_hit) };
        }
        while let Some((r, octant, start, len)) = s.stack.pop() {
            let (start, len) = (start as usize, len as usize);
            if len > SINGLE_BELOW && r & LEAF_BIT == 0 {
                self.split(r, octant, start, len, s);
                continue;
            }
            for k in start..start + len {
                let (i, near) = s.lists[k];
                let i = i as usize;
                let ray = s.rays[i];
                if !(near <= ray.tmax) {
                    continue;
                }
                let found = if len <= SINGLE_BELOW {
                    // SAFETY: as above.
                    unsafe { self.intersect_from(leaves, r, &ray.ray(), any_hit) }
                } else {
                    let sheared = if leaves.watertight { Some(ShearedRays8::splat(&s.sheared[i])) } else { None };
                    leaves.leaf1(&leaf_of(leaves, r), &ray.packet(), sheared.as_ref(), ray.tmax)
                };
                if let Some(h) = found
                    && h.improves(&s.hits[i])
                {
                    s.found(i, h, any_hit);
                }
            }
            s.lists.truncate(start);
        }
        hits.copy_from_slice(&s.hits);
    }

    /// Splits the list `start..start + len` (rays of direction octant `octant`) at inner node
    /// `r` into its children's lists, which replace it at the top of the buffer, and pushes them
    /// nearest first. Rays whose closest hit so far lies before their entry are dropped.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn split(&self, r: u32, octant: u8, start: usize, len: usize, s: &mut StreamScratch) {
        let n = self.node(r);
        let occupied = n.occupied();
        // The near and far planes of the octant, for every ray of the list.
        let (lo, hi) = n.boxes();
        let planes: [(f32x8, f32x8); 3] =
            std::array::from_fn(|a| if octant & (1 << a) != 0 { (hi[a], lo[a]) } else { (lo[a], hi[a]) });
        let (mut count, mut dist) = ([0u32; 8], f32x8::ZERO);
        s.live.clear();
        s.enter.clear();
        for &(id, near) in &s.lists[start..start + len] {
            let ray = &s.rays[id as usize];
            if !(near <= ray.tmax) {
                continue;
            }
            let mut enter = f32x8::splat(ray.tmin);
            let mut exit = f32x8::splat(ray.tmax);
            for (a, &(near, far)) in planes.iter().enumerate() {
                let o = f32x8::splat(ray.origin[a]);
                enter = enter.fast_max((near - o) * f32x8::splat(ray.inv[a]));
                exit = exit.fast_min((far - o) * f32x8::splat(ray.inv_far[a]));
            }
            let bits = enter.simd_le(exit).to_bitmask() & occupied;
            if bits == 0 {
                continue;
            }
            for (c, cnt) in count.iter_mut().enumerate() {
                *cnt += (bits >> c) & 1;
            }
            dist += lane_mask(bits).select(enter, f32x8::ZERO);
            s.live.push((id, bits));
            s.enter.push(enter);
        }
        // The children some ray enters, farthest first by the mean entry distance of their rays:
        // pushed in that order, with their lists in that order in the buffer, the nearest is
        // popped next and its list is the top of the buffer.
        let dist = dist.to_array();
        let mut order: [(f32, usize); 8] = [(0.0, 0); 8];
        let mut k = 0;
        for c in 0..8 {
            if count[c] > 0 {
                order[k] = (dist[c] / count[c] as f32, c);
                k += 1;
            }
        }
        let order = &mut order[..k];
        order.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
        let mut offset = [0u32; 8];
        let mut total = 0u32;
        for &(_, c) in order.iter() {
            offset[c] = total;
            total += count[c];
        }
        // The child lists written after the parent's, then moved down over it.
        let end = start + len;
        s.lists.resize(end + total as usize, (0, 0.0));
        let mut fill = offset.map(|o| end + o as usize);
        for (&(id, bits), enter) in s.live.iter().zip(&s.enter) {
            let enter = enter.as_array();

            for c in set_lanes(bits) {
                s.lists[fill[c]] = (id, enter[c]);
                fill[c] += 1;
            }
        }
        s.lists.copy_within(end.., start);
        s.lists.truncate(start + total as usize);
        for &(_, c) in order.iter() {
            s.stack.push((n.children()[c], octant, start as u32 + offset[c], count[c]));
        }
    }
}
