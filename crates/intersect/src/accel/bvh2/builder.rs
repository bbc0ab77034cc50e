//! The binned surface-area-heuristic build (Wald, "On fast Construction of SAH-based Bounding
//! Volume Hierarchies", 2007): nodes stored depth first with the two children of an inner node
//! side by side, leaves indexing a permuted primitive list.
//!
//! Parallel at every scale, and the same tree for any thread count: the build moves 32-byte
//! primitive references (`binning::PrimRef`), so a node's range is contiguous; large ranges
//! are binned and partitioned in parallel chunks cut at fixed offsets and merged in chunk order
//! (`binning`, `partition`), and the two halves of a split build as parallel tasks
//! (rayon::join) down to small ranges, which build sequentially. The bounds of both halves
//! are gathered while partitioning, so no pass over a range does nothing but bound it.

use super::binning::{Bin, Binning, Bounds, BoxA, MAX_SMALL_BINS, PrimRef, SMALL, Sweep, best_small};
use super::node::{BvhNode, EMPTY_NODE};
use super::partition::{partition, partition_par};
use crate::accel::build_stages::{BuildStages, Laps};
use crate::accel::config::BuildOptions;
use crate::geometry::Aabb;
use rayon::prelude::*;

/// The tree over the `n` primitives whose boxes `bounds` gives: its nodes (root first) and the
/// primitive ids in leaf order.
pub(crate) fn build(n: usize, bounds: impl Fn(u32) -> Aabb + Sync, opt: BuildOptions) -> (Vec<BvhNode>, Vec<u32>) {
    build_timed(n, bounds, opt, &mut BuildStages::default())
}

/// [`build`], writing the seconds of its stages (references, SAH tree, layout) into `stages`.
pub(crate) fn build_timed(
    n: usize,
    bounds: impl Fn(u32) -> Aabb + Sync,
    opt: BuildOptions,
    stages: &mut BuildStages,
) -> (Vec<BvhNode>, Vec<u32>) {
    let mut laps = Laps::start();
    let mut refs: Vec<PrimRef> = (0..n as u32).into_par_iter().map(|p| PrimRef::new(bounds(p), p)).collect();
    if n == 0 {
        // An empty scene: one leaf of no primitives (traversal returns before touching it).
        let empty = BvhNode { min: [f32::INFINITY; 3], first: 0, max: [f32::NEG_INFINITY; 3], count: 0 };
        return (vec![empty], Vec::new());
    }
    let root = if n >= PARALLEL_PASSES { Bounds::of_par(&refs) } else { Bounds::of(&refs) };
    stages.references = laps.lap();
    let part = Builder { opt }.build_part(&mut refs, 0, root);
    stages.sah = laps.lap();
    let mut nodes = Vec::with_capacity(part.nodes());
    nodes.push(EMPTY_NODE);
    part.emit(&mut nodes, 0);
    let order = refs.par_iter().map(PrimRef::id).collect();
    stages.layout = laps.lap();
    (nodes, order)
}

/// Ranges of at least this many primitives split into two tasks (rayon::join); smaller ones
/// build sequentially. The tree does not depend on it, nor on the thread count.
const PARALLEL_RANGE: usize = 4096;

/// Ranges of at least this many primitives are binned, bounded and partitioned in parallel
/// chunks (a node this large is one of the few at the top of the tree, where too few tasks run
/// for every thread). The tree does not depend on it.
const PARALLEL_PASSES: usize = 1 << 16;

/// What a build step decided for a range of primitives.
enum Split {
    Leaf,
    /// The left side's length and both sides' bounds.
    At(usize, Bounds, Bounds),
}

/// A subtree under construction: one built sequentially (nodes with subtree-relative child
/// indices, its root at 0), or a node whose two halves were built as separate tasks.
enum Part {
    Local(Vec<BvhNode>),
    Inner { node: BvhNode, left: Box<Part>, right: Box<Part> },
}

impl Part {
    /// Nodes in this subtree.
    fn nodes(&self) -> usize {
        match self {
            Part::Local(v) => v.len(),
            Part::Inner { left, right, .. } => 1 + left.nodes() + right.nodes(),
        }
    }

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

/// A build task's reused buffers.
#[derive(Default)]
struct Scratch {
    bins: Vec<Bin>,
    second: Vec<Bin>,
    sweep: Sweep,
}

struct Builder {
    opt: BuildOptions,
}

impl Builder {
    #[inline]
    fn leaf_cost(&self, n: u32) -> f32 {
        let n = n as usize;
        let batch = self.opt.leaf_batch.max(1);
        // The sweep asks twice per bin: a shift, not a division, for the usual power of two.
        let batches =
            if batch.is_power_of_two() { (n + batch - 1) >> batch.trailing_zeros() } else { n.div_ceil(batch) };
        batches as f32 * self.opt.batch_cost
    }

    /// The subtree over `refs` (which start at position `offset` of the leaf order, and whose
    /// bounds are `b`): large ranges split into parallel tasks, small ones build sequentially.
    fn build_part(&self, refs: &mut [PrimRef], offset: usize, b: Bounds) -> Part {
        if refs.len() < PARALLEL_RANGE {
            return Part::Local(self.build_local(refs, offset, b));
        }
        match self.split(refs, &b, &mut Scratch::default()) {
            Split::Leaf => Part::Local(vec![leaf_node(b.boxes.aabb(), offset, refs.len())]),
            Split::At(mid, lb, rb) => {
                let (l, r) = refs.split_at_mut(mid);
                let (left, right) =
                    rayon::join(|| self.build_part(l, offset, lb), || self.build_part(r, offset + mid, rb));
                let node = inner_node(b.boxes.aabb(), 0);
                Part::Inner { node, left: Box::new(left), right: Box::new(right) }
            }
        }
    }

    /// The subtree over `refs`, built with a work stack; child indices relative to its root.
    fn build_local(&self, refs: &mut [PrimRef], offset: usize, b: Bounds) -> Vec<BvhNode> {
        let mut nodes = vec![EMPTY_NODE];
        // (node index, begin, end, bounds) still to be built, relative to `refs`.
        let mut work = vec![(0usize, 0usize, refs.len(), b)];
        let mut scratch = Scratch::default();
        while let Some((node, begin, end, b)) = work.pop() {
            match self.split(&mut refs[begin..end], &b, &mut scratch) {
                Split::Leaf => nodes[node] = leaf_node(b.boxes.aabb(), offset + begin, end - begin),
                Split::At(mid, lb, rb) => {
                    let left = nodes.len();
                    nodes.push(EMPTY_NODE);
                    nodes.push(EMPTY_NODE);
                    nodes[node] = inner_node(b.boxes.aabb(), left as u32);
                    work.push((left + 1, begin + mid, end, rb));
                    work.push((left, begin, begin + mid, lb));
                }
            }
        }
        nodes
    }

    /// The best binned SAH split of `refs` (bounds `b`), partitioning `refs` in place for it.
    fn split(&self, refs: &mut [PrimRef], b: &Bounds, scratch: &mut Scratch) -> Split {
        let opt = &self.opt;
        let count = refs.len();
        if count <= 1 {
            return Split::Leaf;
        }
        let par = count >= PARALLEL_PASSES;
        let binning = Binning::new(opt.bins, &b.centroids);
        let leaf_cost = |n| self.leaf_cost(n);
        let best = if count <= SMALL && binning.bins <= MAX_SMALL_BINS {
            best_small(&binning, refs, leaf_cost)
        } else {
            if par {
                scratch.bins = binning.bins_par(refs);
            } else {
                scratch.bins.clear();
                scratch.bins.resize(3 * binning.bins, Bin { bounds: BoxA::EMPTY, count: 0 });
                binning.add(refs, &mut scratch.bins, &mut scratch.second);
            }
            scratch.sweep.best(&binning, &scratch.bins, leaf_cost)
        };
        let area = b.boxes.area();
        match best {
            Some((cost, axis, bin)) => {
                let split_cost = opt.traversal_cost + if area > 0.0 { cost / area } else { 0.0 };
                if split_cost >= self.leaf_cost(count as u32) && count <= opt.max_leaf {
                    return Split::Leaf;
                }
                let left = binning.left_of(axis, bin);
                let (mid, lb, rb) = if par { partition_par(refs, left) } else { partition(refs, left) };
                Split::At(mid, lb, rb)
            }
            // All centroids coincide: leaf if small enough, else split the list in half.
            None if count <= opt.max_leaf => Split::Leaf,
            None => {
                let mid = count / 2;
                let (l, r) = refs.split_at(mid);
                let of = if par { Bounds::of_par } else { Bounds::of };
                Split::At(mid, of(l), of(r))
            }
        }
    }
}

fn leaf_node(bounds: Aabb, first: usize, count: usize) -> BvhNode {
    BvhNode { min: bounds.min.into(), first: first as u32, max: bounds.max.into(), count: count as u32 }
}

fn inner_node(bounds: Aabb, first: u32) -> BvhNode {
    BvhNode { min: bounds.min.into(), first, max: bounds.max.into(), count: 0 }
}
