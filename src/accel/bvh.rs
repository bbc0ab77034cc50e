//! Bounding volume hierarchy over all primitives, built with the binned surface-area
//! heuristic (Wald, "On fast Construction of SAH-based Bounding Volume Hierarchies", 2007).
//!
//! Nodes are 32 bytes, stored depth-first with the two children of an inner node side by
//! side. Leaves index a permuted primitive list. Traversal visits the nearer child first and
//! uses the conservative slab test of [`Aabb::intersect`], so no box containing a hit is missed.

use super::{Aggregate, Hit, PrimitiveSet};
use crate::geometry::{Aabb, Ray, ray::reciprocal, triangle_intersector_watertight::ShearedRay};
use glam::Vec3;

/// One node: its box, and either (first primitive, count > 0) for a leaf or (left child, 0)
/// for an inner node whose right child is left + 1.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct BvhNode {
    pub min: [f32; 3],
    pub first: u32,
    pub max: [f32; 3],
    pub count: u32,
}

impl BvhNode {
    #[inline]
    pub fn aabb(&self) -> Aabb {
        Aabb::new(Vec3::from(self.min), Vec3::from(self.max))
    }
    #[inline]
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
}

/// Build presets, from quick to thorough.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildOptions {
    /// SAH bins per axis.
    pub bins: usize,
    /// Largest leaf the SAH may choose; a range of identical centroids may exceed it.
    pub max_leaf: usize,
    /// Cost of one traversal step relative to one primitive test.
    pub traversal_cost: f32,
    /// Primitives tested together by one SIMD leaf test (1: one at a time). The SAH then
    /// charges a leaf of n primitives ceil(n / leaf_batch) · batch_cost instead of n.
    pub leaf_batch: usize,
    pub batch_cost: f32,
}

impl BuildOptions {
    pub const FAST: BuildOptions =
        BuildOptions { bins: 8, max_leaf: 8, traversal_cost: 1.0, leaf_batch: 1, batch_cost: 1.0 };
    pub const MEDIUM: BuildOptions =
        BuildOptions { bins: 16, max_leaf: 4, traversal_cost: 1.0, leaf_batch: 1, batch_cost: 1.0 };
    pub const HIGH: BuildOptions =
        BuildOptions { bins: 32, max_leaf: 4, traversal_cost: 1.0, leaf_batch: 1, batch_cost: 1.0 };
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions::MEDIUM
    }
}

pub struct Bvh<'a> {
    pub prims: &'a PrimitiveSet,
    pub nodes: Vec<BvhNode>,
    /// Primitive ids in leaf order.
    pub order: Vec<u32>,
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: usize,
}

impl<'a> Bvh<'a> {
    pub fn build(prims: &'a PrimitiveSet) -> Self {
        Self::build_with(prims, BuildOptions::default())
    }

    pub fn build_with(prims: &'a PrimitiveSet, opt: BuildOptions) -> Self {
        let n = prims.len();
        let boxes: Vec<Aabb> = (0..n as u32).map(|p| prims.bounds(p)).collect();
        let centroids: Vec<Vec3> = boxes.iter().map(|b| b.centroid()).collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut nodes = Vec::with_capacity(2 * n.max(1));
        nodes.push(BvhNode { min: [0.0; 3], first: 0, max: [0.0; 3], count: 0 });
        // (node index, begin, end) still to be built.
        let mut work = vec![(0usize, 0usize, n)];
        let mut bins = vec![Bin { bounds: Aabb::EMPTY, count: 0 }; opt.bins];
        let mut right_area = vec![0.0f32; opt.bins];
        let mut right_count = vec![0usize; opt.bins];
        let leaf_cost_of = |n: usize| n.div_ceil(opt.leaf_batch.max(1)) as f32 * opt.batch_cost;
        while let Some((node, begin, end)) = work.pop() {
            let ids = &mut order[begin..end];
            let bounds = ids.iter().fold(Aabb::EMPTY, |b, &p| b.union(boxes[p as usize]));
            let cbounds = ids.iter().fold(Aabb::EMPTY, |b, &p| b.grow(centroids[p as usize]));
            let count = end - begin;
            let make_leaf = |nodes: &mut Vec<BvhNode>| {
                nodes[node] = BvhNode {
                    min: bounds.min.into(),
                    first: begin as u32,
                    max: bounds.max.into(),
                    count: count as u32,
                };
            };
            if count <= 1 {
                make_leaf(&mut nodes);
                continue;
            }
            // Best binned SAH split over the three axes.
            let extent = cbounds.extent();
            let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, split bin)
            for axis in 0..3 {
                if !(extent[axis] > 0.0) {
                    continue;
                }
                let scale = opt.bins as f32 / extent[axis];
                let bin_of = |c: Vec3| (((c[axis] - cbounds.min[axis]) * scale) as usize).min(opt.bins - 1);
                bins.iter_mut().for_each(|b| *b = Bin { bounds: Aabb::EMPTY, count: 0 });
                for &p in ids.iter() {
                    let b = &mut bins[bin_of(centroids[p as usize])];
                    b.bounds = b.bounds.union(boxes[p as usize]);
                    b.count += 1;
                }
                let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
                for i in (1..opt.bins).rev() {
                    acc = acc.union(bins[i].bounds);
                    cnt += bins[i].count;
                    right_area[i] = acc.area();
                    right_count[i] = cnt;
                }
                let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
                for i in 1..opt.bins {
                    acc = acc.union(bins[i - 1].bounds);
                    cnt += bins[i - 1].count;
                    if cnt == 0 || right_count[i] == 0 {
                        continue;
                    }
                    let cost = acc.area() * leaf_cost_of(cnt) + right_area[i] * leaf_cost_of(right_count[i]);
                    if best.is_none_or(|(c, _, _)| cost < c) {
                        best = Some((cost, axis, i));
                    }
                }
            }
            let area = bounds.area();
            let leaf_cost = leaf_cost_of(count);
            let split = match best {
                Some((cost, axis, bin)) => {
                    let split_cost = opt.traversal_cost + if area > 0.0 { cost / area } else { 0.0 };
                    if split_cost >= leaf_cost && count <= opt.max_leaf {
                        None
                    } else {
                        let scale = opt.bins as f32 / extent[axis];
                        let mut i = 0;
                        let mut j = ids.len();
                        // Partition in place: bins < `bin` to the left.
                        while i < j {
                            let c = centroids[ids[i] as usize];
                            let b = (((c[axis] - cbounds.min[axis]) * scale) as usize).min(opt.bins - 1);
                            if b < bin {
                                i += 1;
                            } else {
                                j -= 1;
                                ids.swap(i, j);
                            }
                        }
                        Some(i)
                    }
                }
                // All centroids coincide: leaf if small enough, else split the list in half.
                None if count <= opt.max_leaf => None,
                None => Some(count / 2),
            };
            match split {
                None => make_leaf(&mut nodes),
                Some(mid) => {
                    let left = nodes.len();
                    nodes.push(BvhNode { min: [0.0; 3], first: 0, max: [0.0; 3], count: 0 });
                    nodes.push(BvhNode { min: [0.0; 3], first: 0, max: [0.0; 3], count: 0 });
                    nodes[node] =
                        BvhNode { min: bounds.min.into(), first: left as u32, max: bounds.max.into(), count: 0 };
                    work.push((left + 1, begin + mid, end));
                    work.push((left, begin, begin + mid));
                }
            }
        }
        if n == 0 {
            // An empty scene: one leaf of no primitives (traversal returns before touching it).
            nodes[0] = BvhNode { min: [f32::INFINITY; 3], first: 0, max: [f32::NEG_INFINITY; 3], count: 0 };
        }
        Bvh { prims, nodes, order }
    }

    /// Bytes of the nodes and the leaf order (the primitives themselves not counted).
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<BvhNode>() + self.order.len() * 4
    }

    pub fn depth(&self) -> usize {
        fn go(n: &[BvhNode], i: usize) -> usize {
            if n[i].is_leaf() || n[i].first == 0 {
                1
            } else {
                1 + go(n, n[i].first as usize).max(go(n, n[i].first as usize + 1))
            }
        }
        go(&self.nodes, 0)
    }

    #[inline]
    fn traverse(&self, ray: &Ray, any_hit: bool) -> Option<Hit> {
        if self.prims.is_empty() {
            return None;
        }
        let sheared = ShearedRay::new(ray);
        traverse_binary(&self.nodes, 0, ray, any_hit, &mut |n: &BvhNode, r: &Ray| {
            let mut r = *r;
            let mut best = None;
            for &p in &self.order[n.first as usize..(n.first + n.count) as usize] {
                if let Some(h) = self.prims.intersect_with(p, &r, &sheared) {
                    r.tmax = h.t;
                    best = Some(h);
                    if any_hit {
                        break;
                    }
                }
            }
            best
        })
    }
}

/// Depth-first traversal of a binary tree of [`BvhNode`]s from `root`, nearer child first, for
/// one ray: the closest hit, or with `any_hit` the first found. `leaf` tests a leaf against the
/// ray (whose tmax is the closest hit so far) and returns its closest hit below that tmax. Both
/// the scalar reference's BVH and the packet BVH's single-ray path run on this.
pub(crate) fn traverse_binary<F>(nodes: &[BvhNode], root: usize, ray: &Ray, any_hit: bool, leaf: &mut F) -> Option<Hit>
where
    F: FnMut(&BvhNode, &Ray) -> Option<Hit>,
{
    let inv = reciprocal(ray.dir);
    let mut r = *ray;
    let mut best = None;
    let mut stack = [0u32; 64];
    let mut sp = 0usize;
    let mut node = root;
    let hit_box = |n: &BvhNode, r: &Ray| n.aabb().intersect(r.origin, inv, r.tmin, r.tmax);
    hit_box(&nodes[root], &r)?;
    loop {
        let n = &nodes[node];
        if n.is_leaf() {
            if let Some(h) = leaf(n, &r) {
                r.tmax = h.t;
                best = Some(h);
                if any_hit {
                    return best;
                }
            }
        } else {
            let (a, b) = (n.first as usize, n.first as usize + 1);
            match (hit_box(&nodes[a], &r), hit_box(&nodes[b], &r)) {
                (Some(ta), Some(tb)) => {
                    let (near, far) = if ta <= tb { (a, b) } else { (b, a) };
                    if sp < stack.len() {
                        stack[sp] = far as u32;
                        sp += 1;
                    } else if let Some(h) = traverse_binary(nodes, far, &r, any_hit, leaf) {
                        // Deeper than the stack (pathological input): finish the far side by
                        // recursion instead of dropping it.
                        r.tmax = h.t;
                        best = Some(h);
                        if any_hit {
                            return best;
                        }
                    }
                    node = near;
                    continue;
                }
                (Some(_), None) => {
                    node = a;
                    continue;
                }
                (None, Some(_)) => {
                    node = b;
                    continue;
                }
                (None, None) => {}
            }
        }
        // Pop the next node still in reach.
        loop {
            if sp == 0 {
                return best;
            }
            sp -= 1;
            node = stack[sp] as usize;
            if hit_box(&nodes[node], &r).is_some() {
                break;
            }
        }
    }
}

impl Aggregate for Bvh<'_> {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.traverse(ray, false)
    }
    fn occluded(&self, ray: &Ray) -> bool {
        self.traverse(ray, true).is_some()
    }
}
