//! The binary bounding volume hierarchy: the scalar reference's tree, and the tree the packet
//! BVH builds its leaves and its 8-wide collapse from.
//!
//! Nodes are 32 bytes, stored depth-first with the two children of an inner node side by
//! side. Leaves index a permuted primitive list. Traversal visits the nearer child first and
//! uses the conservative slab test of [`Aabb::intersect`](crate::geometry::Aabb::intersect), so no box containing a hit is missed.

mod binning;
mod builder;
mod node;
#[cfg(feature = "variants")]
pub(crate) mod packet8;
mod partition;
mod traversal;

pub(crate) use builder::{build, build_timed};
pub use node::BvhNode;
pub(crate) use traversal::traverse_binary;

use super::config::BuildOptions;
use super::primitives::sheared_ray;
use super::{Aggregate, Hit, PrimitiveSet};
use crate::geometry::{Ray, Real};

/// Nodes and boxes are f32 whatever R; the leaves test R primitives (see [`Real`]).
pub struct Bvh<'a, R: Real = f32> {
    pub prims: &'a PrimitiveSet<R>,
    pub nodes: Vec<BvhNode>,
    /// Primitive ids in leaf order.
    pub order: Vec<u32>,
}

impl<'a, R: Real> Bvh<'a, R> {
    pub fn build(prims: &'a PrimitiveSet<R>) -> Self {
        Self::build_with(prims, BuildOptions::default())
    }

    pub fn build_with(prims: &'a PrimitiveSet<R>, opt: BuildOptions) -> Self {
        let (nodes, order) = builder::build(prims.len(), |p| prims.bounds(p), opt);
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
    fn traverse(&self, ray: &Ray<R>, any_hit: bool) -> Option<Hit<R>> {
        if self.prims.is_empty() {
            return None;
        }
        let sheared = sheared_ray(ray);
        traverse_binary(&self.nodes, 0, ray, any_hit, &mut |n: &BvhNode, r: &Ray<R>, before: Option<&Hit<R>>| {
            let mut r = *r;
            let mut best = before.copied();
            let mut found = false;
            for &p in &self.order[n.first as usize..(n.first + n.count) as usize] {
                if let Some(h) = self.prims.intersect_with(p, &r, &sheared)
                    && h.improves(&best)
                {
                    r.tmax = h.search_limit();
                    best = Some(h);
                    found = true;
                    if any_hit {
                        break;
                    }
                }
            }
            best.filter(|_| found)
        })
    }
}

impl<R: Real> Aggregate<R> for Bvh<'_, R> {
    fn intersect(&self, ray: &Ray<R>) -> Option<Hit<R>> {
        self.traverse(ray, false)
    }
    fn occluded(&self, ray: &Ray<R>) -> bool {
        self.traverse(ray, true).is_some()
    }
}
