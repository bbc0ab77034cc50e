//! One ray through the binary tree, nearer child first, with the conservative slab test of
//! [`Aabb::intersect`](crate::geometry::Aabb::intersect): no box containing a hit is missed.

use super::node::BvhNode;
use crate::geometry::Hit;
use crate::geometry::{Ray, Real, ray::reciprocal};

/// Depth-first traversal of a binary tree of [`BvhNode`]s from `root`, nearer child first, for
/// one ray: the closest hit, or with `any_hit` the first found. `leaf` tests a leaf against the
/// ray (whose tmax is the closest hit so far) and returns its closest hit below that tmax. Both
/// the scalar reference's BVH and the packet BVH's single-ray path run on this.
pub(crate) fn traverse_binary<R: Real, F>(
    nodes: &[BvhNode],
    root: usize,
    ray: &Ray<R>,
    any_hit: bool,
    leaf: &mut F,
) -> Option<Hit<R>>
where
    F: FnMut(&BvhNode, &Ray<R>) -> Option<Hit<R>>,
{
    let inv = reciprocal(ray.dir);
    let mut r = *ray;
    let mut best = None;
    let mut stack = [0u32; 64];
    let mut sp = 0usize;
    let mut node = root;
    let hit_box = |n: &BvhNode, r: &Ray<R>| n.aabb().intersect(r.origin, inv, r.tmin, r.tmax);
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
