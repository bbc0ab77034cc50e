//! One ray through the binary tree, nearer child first, with the conservative slab test of
//! [`Aabb::intersect`](crate::geometry::Aabb::intersect): no box containing a hit is missed.

use super::node::BvhNode;
use crate::geometry::Hit;
use crate::geometry::{Ray, Real, ray::reciprocal};

/// Depth-first traversal of a binary tree of [`BvhNode`]s from `root`, nearer child first, for
/// one ray: the closest hit, or with `any_hit` the first found. `leaf` tests a leaf against the
/// ray, whose tmax is the search limit of the best hit so far ([`Hit::search_limit`]: a little
/// beyond it, so a tie is still tested), and returns its hit only if it comes before that best
/// (given: None before the first; the order is [`Hit::precedes`], or the caller's own, as the
/// instances' placement order). Both the scalar reference's BVH and the packet BVH's
/// single-ray path run on this.
pub(crate) fn traverse_binary<R: Real, F>(
    nodes: &[BvhNode],
    root: usize,
    ray: &Ray<R>,
    any_hit: bool,
    leaf: &mut F,
) -> Option<Hit<R>>
where
    F: FnMut(&BvhNode, &Ray<R>, Option<&Hit<R>>) -> Option<Hit<R>>,
{
    walk(nodes, root, ray, None, any_hit, leaf)
}

/// [`traverse_binary`] from `root` with the best hit so far `best` (`ray.tmax` its limit).
fn walk<R: Real, F>(
    nodes: &[BvhNode],
    root: usize,
    ray: &Ray<R>,
    mut best: Option<Hit<R>>,
    any_hit: bool,
    leaf: &mut F,
) -> Option<Hit<R>>
where
    F: FnMut(&BvhNode, &Ray<R>, Option<&Hit<R>>) -> Option<Hit<R>>,
{
    let inv = reciprocal(ray.dir);
    let mut r = *ray;
    let mut stack = [0u32; 64];
    let mut sp = 0usize;
    let mut node = root;
    let hit_box = |n: &BvhNode, r: &Ray<R>| n.aabb().intersect(r.origin, inv, r.tmin, r.tmax);
    if hit_box(&nodes[root], &r).is_none() {
        return best;
    }
    loop {
        let n = &nodes[node];
        if n.is_leaf() {
            if let Some(h) = leaf(n, &r, best.as_ref()) {
                r.tmax = h.search_limit();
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
                    } else {
                        // Deeper than the stack (pathological input): finish the far side by
                        // recursion instead of dropping it.
                        let found = walk(nodes, far, &r, best, any_hit, leaf);
                        if let Some(h) = found.filter(|_| found != best) {
                            r.tmax = h.search_limit();
                            best = Some(h);
                            if any_hit {
                                return best;
                            }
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
