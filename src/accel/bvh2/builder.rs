//! The binned surface-area-heuristic build (Wald, "On fast Construction of SAH-based Bounding
//! Volume Hierarchies", 2007): nodes stored depth first with the two children of an inner node
//! side by side, leaves indexing a permuted primitive list. Large ranges split into parallel
//! tasks; the tree does not depend on the thread count.

use super::node::{BvhNode, EMPTY_NODE};
use crate::accel::PrimitiveSet;
use crate::accel::config::BuildOptions;
use crate::geometry::{Aabb, Real};
use glam::Vec3A;
use rayon::prelude::*;

/// The tree over `prims`: its nodes (root first) and the primitive ids in leaf order.
pub(crate) fn build<R: Real>(prims: &PrimitiveSet<R>, opt: BuildOptions) -> (Vec<BvhNode>, Vec<u32>) {
        let n = prims.len();
        let prim_boxes: Vec<BuildPrim> = (0..n as u32)
            .into_par_iter()
            .map(|p| {
                let b = prims.bounds(p);
                BuildPrim { lo: b.min.into(), hi: b.max.into(), centroid: b.centroid().into() }
            })
            .collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let ctx = Builder { opt, prims: &prim_boxes };
        let part = ctx.build_part(&mut order, 0);
        let mut nodes = Vec::with_capacity(2 * n.max(1));
        nodes.push(EMPTY_NODE);
        part.emit(&mut nodes, 0);
        if n == 0 {
            // An empty scene: one leaf of no primitives (traversal returns before touching it).
            nodes[0] = BvhNode { min: [f32::INFINITY; 3], first: 0, max: [f32::NEG_INFINITY; 3], count: 0 };
        }
        (nodes, order)
    }

/// A primitive's box and centroid as the build reads them: 16-byte vectors, so a box union is
/// two SIMD min/max instead of six scalar ones. Same values as [`Aabb`] and its centroid.
#[derive(Clone, Copy)]
struct BuildPrim {
    lo: Vec3A,
    hi: Vec3A,
    centroid: Vec3A,
}

/// A box for the build (the [`Aabb`] operations on [`Vec3A`], with the same results).
#[derive(Clone, Copy)]
struct BoxA {
    lo: Vec3A,
    hi: Vec3A,
}

impl BoxA {
    const EMPTY: BoxA = BoxA { lo: Vec3A::INFINITY, hi: Vec3A::NEG_INFINITY };

    #[inline]
    fn union(self, lo: Vec3A, hi: Vec3A) -> BoxA {
        BoxA { lo: self.lo.min(lo), hi: self.hi.max(hi) }
    }
    /// [`Aabb::area`]: 0 for an empty box.
    #[inline]
    fn area(&self) -> f32 {
        if !self.lo.cmple(self.hi).all() {
            return 0.0;
        }
        let e = (self.hi - self.lo).max(Vec3A::ZERO);
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }
    fn aabb(&self) -> Aabb {
        Aabb::new(self.lo.into(), self.hi.into())
    }
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: BoxA,
    count: usize,
}

/// A build task's reused buffers: the bins of the three axes and the right-to-left sweep.
#[derive(Default)]
struct Scratch {
    bins: Vec<Bin>,
    right_area: Vec<f32>,
    right_count: Vec<usize>,
}

/// Ranges of at least this many primitives split into two tasks (rayon::join); smaller ones
/// build sequentially. The tree does not depend on it, nor on the thread count.
const PARALLEL_RANGE: usize = 4096;

/// What a build step decided for a range of primitives.
enum Split {
    Leaf,
    At(usize),
}

/// A subtree under construction: one built sequentially (nodes with subtree-relative child
/// indices, its root at 0), or a node whose two halves were built as separate tasks.
enum Part {
    Local(Vec<BvhNode>),
    Inner { node: BvhNode, left: Box<Part>, right: Box<Part> },
}

impl Part {
    /// Writes this subtree with its root at `slot`, children pairs appended depth first (the
    /// layout a sequential build produces).
    fn emit(self, nodes: &mut Vec<BvhNode>, slot: usize) {
        match self {
            Part::Local(local) => {
                // Local node k >= 1 lands at base + k - 1.
                let base = nodes.len();
                let place = |mut n: BvhNode| {
                    if !n.is_leaf() && n.first != 0 {
                        n.first = (base + n.first as usize - 1) as u32;
                    }
                    n
                };
                nodes[slot] = place(local[0]);
                nodes.extend(local[1..].iter().map(|&n| place(n)));
            }
            Part::Inner { node, left, right } => {
                let pair = nodes.len();
                nodes.push(EMPTY_NODE);
                nodes.push(EMPTY_NODE);
                nodes[slot] = BvhNode { first: pair as u32, count: 0, ..node };
                left.emit(nodes, pair);
                right.emit(nodes, pair + 1);
            }
        }
    }
}

struct Builder<'b> {
    opt: BuildOptions,
    prims: &'b [BuildPrim],
}

impl Builder<'_> {
    #[inline]
    fn leaf_cost(&self, n: usize) -> f32 {
        let batch = self.opt.leaf_batch.max(1);
        // The sweep asks twice per bin: a shift, not a division, for the usual power of two.
        let batches =
            if batch.is_power_of_two() { (n + batch - 1) >> batch.trailing_zeros() } else { n.div_ceil(batch) };
        batches as f32 * self.opt.batch_cost
    }

    /// The subtree over `ids` (which start at position `offset` of the leaf order): large
    /// ranges split into parallel tasks, small ones build sequentially.
    fn build_part(&self, ids: &mut [u32], offset: usize) -> Part {
        if ids.len() < PARALLEL_RANGE {
            return Part::Local(self.build_local(ids, offset));
        }
        let (bounds, split) = self.split(ids, &mut Scratch::default());
        match split {
            Split::Leaf => Part::Local(vec![leaf_node(bounds, offset, ids.len())]),
            Split::At(mid) => {
                let (l, r) = ids.split_at_mut(mid);
                let (left, right) = rayon::join(|| self.build_part(l, offset), || self.build_part(r, offset + mid));
                let node = BvhNode { min: bounds.min.into(), first: 0, max: bounds.max.into(), count: 0 };
                Part::Inner { node, left: Box::new(left), right: Box::new(right) }
            }
        }
    }

    /// The subtree over `ids`, built with a work stack; child indices relative to its root.
    fn build_local(&self, ids: &mut [u32], offset: usize) -> Vec<BvhNode> {
        let mut nodes = vec![EMPTY_NODE];
        // (node index, begin, end) still to be built, relative to `ids`.
        let mut work = vec![(0usize, 0usize, ids.len())];
        let mut scratch = Scratch::default();
        while let Some((node, begin, end)) = work.pop() {
            let (bounds, split) = self.split(&mut ids[begin..end], &mut scratch);
            match split {
                Split::Leaf => nodes[node] = leaf_node(bounds, offset + begin, end - begin),
                Split::At(mid) => {
                    let left = nodes.len();
                    nodes.push(EMPTY_NODE);
                    nodes.push(EMPTY_NODE);
                    nodes[node] =
                        BvhNode { min: bounds.min.into(), first: left as u32, max: bounds.max.into(), count: 0 };
                    work.push((left + 1, begin + mid, end));
                    work.push((left, begin, begin + mid));
                }
            }
        }
        nodes
    }

    /// The box of `ids` and the best binned SAH split, partitioning `ids` in place for it.
    fn split(&self, ids: &mut [u32], scratch: &mut Scratch) -> (Aabb, Split) {
        let opt = &self.opt;
        let prims = self.prims;
        let (bounds, cbounds) = ids.iter().fold((BoxA::EMPTY, BoxA::EMPTY), |(b, c), &p| {
            let q = &prims[p as usize];
            (b.union(q.lo, q.hi), c.union(q.centroid, q.centroid))
        });
        let count = ids.len();
        if count <= 1 {
            return (bounds.aabb(), Split::Leaf);
        }
        let extent = (cbounds.hi - cbounds.lo).max(Vec3A::ZERO);
        let nb = opt.bins.max(1);
        let scale =
            Vec3A::from_array(std::array::from_fn(|a| if extent[a] > 0.0 { nb as f32 / extent[a] } else { 0.0 }));
        let cmin = cbounds.lo;
        let last = (nb - 1) as f32;
        let bins_of = |c: Vec3A| bin_indices((c - cmin) * scale, last);
        // All three axes binned in one pass over the primitives.
        let Scratch { bins, right_area, right_count } = scratch;
        bins.clear();
        bins.resize(3 * nb, Bin { bounds: BoxA::EMPTY, count: 0 });
        let (bx, rest) = bins.split_at_mut(nb);
        let (by, bz) = rest.split_at_mut(nb);
        for &p in ids.iter() {
            let q = &prims[p as usize];
            let [ix, iy, iz] = bins_of(q.centroid);
            for (bin, i) in [(&mut *bx, ix), (&mut *by, iy), (&mut *bz, iz)] {
                let bin = &mut bin[i];
                bin.bounds = bin.bounds.union(q.lo, q.hi);
                bin.count += 1;
            }
        }
        let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, split bin)
        right_area.clear();
        right_area.resize(nb, 0.0);
        right_count.clear();
        right_count.resize(nb, 0);
        for axis in 0..3 {
            if !(extent[axis] > 0.0) {
                continue;
            }
            let bins = &bins[axis * nb..(axis + 1) * nb];
            let (mut acc, mut cnt) = (BoxA::EMPTY, 0);
            for i in (1..nb).rev() {
                acc = acc.union(bins[i].bounds.lo, bins[i].bounds.hi);
                cnt += bins[i].count;
                right_area[i] = acc.area();
                right_count[i] = cnt;
            }
            let (mut acc, mut cnt) = (BoxA::EMPTY, 0);
            for i in 1..nb {
                acc = acc.union(bins[i - 1].bounds.lo, bins[i - 1].bounds.hi);
                cnt += bins[i - 1].count;
                if cnt == 0 || right_count[i] == 0 {
                    continue;
                }
                let cost = acc.area() * self.leaf_cost(cnt) + right_area[i] * self.leaf_cost(right_count[i]);
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, i));
                }
            }
        }
        let area = bounds.area();
        let split = match best {
            Some((cost, axis, bin)) => {
                let split_cost = opt.traversal_cost + if area > 0.0 { cost / area } else { 0.0 };
                if split_cost >= self.leaf_cost(count) && count <= opt.max_leaf {
                    Split::Leaf
                } else {
                    // Bin index < `bin` (≥ 1) without converting: trunc(clamp(f)) < bin exactly
                    // when f < bin, or f is NaN (bin 0).
                    let (lo, s, b) = (cmin[axis], scale[axis], bin as f32);
                    let left_of = |p: u32| !((prims[p as usize].centroid[axis] - lo) * s >= b);
                    let mut i = 0;
                    let mut j = ids.len();
                    // Partition in place: bins < `bin` to the left.
                    while i < j {
                        if left_of(ids[i]) {
                            i += 1;
                        } else {
                            j -= 1;
                            ids.swap(i, j);
                        }
                    }
                    Split::At(i)
                }
            }
            // All centroids coincide: leaf if small enough, else split the list in half.
            None if count <= opt.max_leaf => Split::Leaf,
            None => Split::At(count / 2),
        };
        (bounds.aabb(), split)
    }
}

/// The bins of one primitive on the three axes from its scaled centroid offsets `f`:
/// truncated and clamped to [0, `last`], NaN to bin 0, as `(x as usize).min(last)` would give,
/// with one SIMD clamp and conversion.
#[inline]
fn bin_indices(f: Vec3A, last: f32) -> [usize; 3] {
    // max first: _mm_max_ps returns its second operand (0) for a NaN lane.
    let f = f.max(Vec3A::ZERO).min(Vec3A::splat(last));
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE2 is part of x86_64; the conversion reads no memory.
        #[allow(unused_unsafe)]
        let i: [i32; 4] = bytemuck::cast(unsafe { std::arch::x86_64::_mm_cvttps_epi32(f.into()) });
        [i[0] as usize, i[1] as usize, i[2] as usize]
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        [f.x as usize, f.y as usize, f.z as usize]
    }
}

fn leaf_node(bounds: Aabb, first: usize, count: usize) -> BvhNode {
    BvhNode { min: bounds.min.into(), first: first as u32, max: bounds.max.into(), count: count as u32 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The SIMD bin index and the partition's comparison are the plain conversion
    /// `(x as usize).min(last)` (the builder's choice of split depends on them bit for bit).
    #[test]
    fn bin_indices_and_partition_test_are_the_saturating_conversion() {
        let special =
            [f32::NAN, -f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 0.0, -1e-30, 1e-30, 16.0, 15.999999];
        let hashes = (0..20_000u64).map(crate::sampling::mix64);
        let values: Vec<f32> = special
            .into_iter()
            .chain(hashes.clone().map(|h| (h >> 40) as f32 / (1u64 << 24) as f32 * 20.0 - 2.0))
            .chain(hashes.map(|h| f32::from_bits(h as u32)))
            .collect();
        for nb in [1usize, 2, 8, 16, 32] {
            let last = (nb - 1) as f32;
            let want = |x: f32| (x as usize).min(nb - 1);
            for w in values.windows(3) {
                let got = bin_indices(Vec3A::new(w[0], w[1], w[2]), last);
                assert_eq!(got, [want(w[0]), want(w[1]), want(w[2])], "{w:?}, {nb} bins");
                for bin in 1..nb {
                    assert_eq!(!(w[0] >= bin as f32), want(w[0]) < bin, "{} against bin {bin} of {nb}", w[0]);
                }
            }
        }
    }
}
