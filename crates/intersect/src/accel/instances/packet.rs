//! 8 rays through the top level, over packet BVHs: each lane tests the top level's boxes alone
//! (with its own interval), and a leaf's placement moves the lanes that reached it into object
//! space together and asks the inner tree's 8-ray query for them (whose own traversal picks how
//! to trace them from the coherence hint).

use super::InstanceTree;
use crate::accel::bvh2::BvhNode;
use crate::accel::{Coherence, PacketBvh};
use crate::geometry::{Hit8, Ray8};
use crate::simd::f32x8;
use crate::simd::set_lanes;

/// An inner structure of 8-ray queries: the packet BVH's (or a structure holding one).
pub trait Packet8: Sync {
    /// Closest hits of all 8 lanes (each lane's tmax becomes its hit distance).
    fn intersect8(&self, rays: &mut Ray8, hits: &mut Hit8, coherence: Coherence);
    /// The lanes that hit anything within (tmin, tmax), as a bit mask.
    fn occluded8(&self, rays: &mut Ray8, coherence: Coherence) -> u32;
}

impl Packet8 for PacketBvh {
    #[inline(always)]
    fn intersect8(&self, rays: &mut Ray8, hits: &mut Hit8, coherence: Coherence) {
        PacketBvh::intersect8(self, rays, hits, coherence)
    }
    #[inline(always)]
    fn occluded8(&self, rays: &mut Ray8, coherence: Coherence) -> u32 {
        PacketBvh::occluded8(self, rays, coherence)
    }
}

/// An [`InstanceTree`] with the packet structures of its geometries: what 8-ray queries run on.
pub struct PacketInstances<'a, G: Packet8 = PacketBvh> {
    pub tree: &'a InstanceTree,
    pub geometries: &'a [G],
}

/// The lanes' rays as arrays, for the top level's per-lane box tests.
struct Lanes {
    origin: [[f32; 8]; 3],
    inv_dir: [[f32; 8]; 3],
    tmin: [f32; 8],
}

impl Lanes {
    fn of(rays: &Ray8) -> Self {
        let a = |v: &crate::geometry::Vec3x8| [v.x.to_array(), v.y.to_array(), v.z.to_array()];
        Lanes { origin: a(&rays.origin), inv_dir: a(&rays.inv_dir), tmin: rays.tmin.to_array() }
    }

    /// The lanes of `lanes` whose ray meets `node`'s box within (tmin, tmax), and the entry
    /// distance of the first of them.
    #[inline]
    fn meet(&self, node: &BvhNode, tmax: &[f32; 8], lanes: u32) -> (u32, f32) {
        let b = node.aabb();
        let (mut mask, mut first) = (0, f32::INFINITY);
        for l in set_lanes(lanes) {
            let o = glam::Vec3::new(self.origin[0][l], self.origin[1][l], self.origin[2][l]);
            let inv = glam::Vec3::new(self.inv_dir[0][l], self.inv_dir[1][l], self.inv_dir[2][l]);
            if let Some(t) = b.intersect::<f32>(o, inv, self.tmin[l], tmax[l]) {
                if mask == 0 {
                    first = t;
                }
                mask |= 1 << l;
            }
        }
        (mask, first)
    }
}

/// A packet's state while it crosses the top level.
struct Walk<'p> {
    rays: &'p mut Ray8,
    hits: &'p mut Hit8,
    instance: &'p mut [u32; 8],
    /// Each lane's interval end: its own tmax, then the search limit of its best hit
    /// ([`Hit::search_limit`](crate::geometry::Hit::search_limit)), whose t is `best_t`.
    tmax: [f32; 8],
    best_t: [f32; 8],
    /// Lanes still looking (occlusion: not yet occluded).
    live: u32,
    any_hit: bool,
    coherence: Coherence,
}

impl<G: Packet8> PacketInstances<'_, G> {
    /// Closest hits of all 8 lanes over every placement: each lane's `tmax` becomes its hit
    /// distance, `hits` the inner hit and `instance[lane]` its placement (ties at equal t to
    /// the lower placement).
    pub fn intersect8(&self, rays: &mut Ray8, hits: &mut Hit8, instance: &mut [u32; 8], coherence: Coherence) {
        crate::simd::isa::require();
        // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
        unsafe { self.trace8(rays, hits, instance, false, coherence) };
    }

    /// The lanes that hit anything within (tmin, tmax) in any placement, as a bit mask.
    pub fn occluded8(&self, rays: &mut Ray8, coherence: Coherence) -> u32 {
        let mut hits = Hit8::NONE;
        let mut instance = [u32::MAX; 8];
        crate::simd::isa::require();
        // SAFETY: as in `intersect8`.
        unsafe { self.trace8(rays, &mut hits, &mut instance, true, coherence) };
        hits.mask.to_bitmask()
    }

    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn trace8(&self, rays: &mut Ray8, hits: &mut Hit8, instance: &mut [u32; 8], any_hit: bool, coherence: Coherence) {
        let live = rays.active().to_bitmask();
        if self.tree.instances.is_empty() || live == 0 {
            return;
        }
        let lanes = Lanes::of(rays);
        let tmax = rays.tmax.to_array();
        let mut w = Walk { rays, hits, instance, tmax, best_t: tmax, live, any_hit, coherence };
        self.visit(&lanes, &mut w, 0);
        w.rays.tmax = f32x8::from(w.best_t);
    }

    /// Visits the subtree at `root` depth first, nearer child first (by the first lane's entry).
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn visit(&self, lanes: &Lanes, w: &mut Walk, root: usize) {
        let nodes = &self.tree.nodes;
        let mut stack = [0u32; 64];
        let mut sp = 0;
        let mut node = root;
        loop {
            let n = &nodes[node];
            let (mask, _) = lanes.meet(n, &w.tmax, w.live);
            if mask != 0 {
                if n.is_leaf() {
                    self.leaf(n, mask, w);
                } else {
                    let (a, b) = (n.first as usize, n.first as usize + 1);
                    let (ma, ta) = lanes.meet(&nodes[a], &w.tmax, mask);
                    let (mb, tb) = lanes.meet(&nodes[b], &w.tmax, mask);
                    let (near, far, far_mask) = if ma != 0 && (mb == 0 || ta <= tb) { (a, b, mb) } else { (b, a, ma) };
                    if far_mask != 0 {
                        if sp < stack.len() {
                            stack[sp] = far as u32;
                            sp += 1;
                        } else {
                            self.visit(lanes, w, far);
                        }
                    }
                    if ma | mb != 0 {
                        node = near;
                        continue;
                    }
                }
            }
            if sp == 0 || w.live == 0 {
                return;
            }
            sp -= 1;
            node = stack[sp] as usize;
        }
    }

    /// The placements of leaf `n` for the lanes of `mask`.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn leaf(&self, n: &BvhNode, mut mask: u32, w: &mut Walk) {
        for &k in &self.tree.order[n.first as usize..(n.first + n.count) as usize] {
            mask &= w.live;
            if mask == 0 {
                return;
            }
            let inst = &self.tree.instances[k as usize];
            let mut q = if inst.transform.is_identity() { *w.rays } else { inst.transform.packet_to_object(w.rays) };
            let mut qt = [f32::NEG_INFINITY; 8];
            for l in set_lanes(mask) {
                qt[l] = w.tmax[l];
            }
            q.tmax = f32x8::from(qt);
            let inner = &self.geometries[inst.geometry as usize];
            if w.any_hit {
                let got = inner.occluded8(&mut q, w.coherence) & mask;
                if got != 0 {
                    let m: [f32; 8] =
                        std::array::from_fn(|l| if got & (1 << l) != 0 { f32::from_bits(!0) } else { 0.0 });
                    w.hits.mask |= f32x8::from(m);
                    w.live &= !got;
                }
                continue;
            }
            let mut h = Hit8::NONE;
            inner.intersect8(&mut q, &mut h, w.coherence);
            let mut got = h.mask.to_bitmask() & mask;
            let (t, u, v) = (q.tmax.to_array(), h.u.to_array(), h.v.to_array());
            // Kept where nearer than the lane's best, or at its t on a lower placement.
            let had = w.hits.mask.to_bitmask();
            for l in set_lanes(got & had) {
                if !(t[l] < w.best_t[l] || (t[l] == w.best_t[l] && k < w.instance[l])) {
                    got &= !(1 << l);
                }
            }
            if got == 0 {
                continue;
            }
            let (mut hu, mut hv, mut hh) = (w.hits.u.to_array(), w.hits.v.to_array(), w.hits.mask.to_array());
            for l in set_lanes(got) {
                w.best_t[l] = t[l];
                w.tmax[l] = crate::geometry::hit::search_limit(t[l]);
                (hu[l], hv[l], hh[l]) = (u[l], v[l], f32::from_bits(!0));
                w.hits.primitive[l] = h.primitive[l];
                w.instance[l] = k;
            }
            (w.hits.u, w.hits.v, w.hits.mask) = (f32x8::from(hu), f32x8::from(hv), f32x8::from(hh));
        }
    }
}
