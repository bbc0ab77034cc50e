//! One ray through the top level, over any inner structure of one-ray queries
//! ([`Aggregate`]): the scalar reference's (f32 and f64) and the packet BVH's single-ray path.

use super::{InstanceHit, InstanceTree};
use crate::accel::Aggregate;
use crate::accel::bvh2::{BvhNode, traverse_binary};
use crate::geometry::{Ray, Real};

impl InstanceTree {
    /// The closest hit of `ray` over every placement, `geometries[g]` being geometry g's
    /// structure; ties at equal t go to the lower placement.
    pub fn intersect<R: Real, A: Aggregate<R>>(&self, geometries: &[A], ray: &Ray<R>) -> Option<InstanceHit<R>> {
        self.trace(geometries, ray, false)
    }

    /// Whether anything lies on `ray` within (tmin, tmax) in any placement.
    pub fn occluded<R: Real, A: Aggregate<R>>(&self, geometries: &[A], ray: &Ray<R>) -> bool {
        self.trace(geometries, ray, true).is_some()
    }

    fn trace<R: Real, A: Aggregate<R>>(&self, geometries: &[A], ray: &Ray<R>, any_hit: bool) -> Option<InstanceHit<R>> {
        if self.instances.is_empty() {
            return None;
        }
        let mut best_k = u32::MAX;
        let hit = traverse_binary(&self.nodes, 0, ray, any_hit, &mut |n: &BvhNode, r: &Ray<R>, before| {
            // Each inner query runs to the ray's tmax, the search limit of the best hit so far
            // (a little beyond it); what it finds is kept if nearer, or at the same t on a
            // lower placement.
            let mut best = before.copied();
            let mut limit = r.tmax;
            let mut found = false;
            for &k in &self.order[n.first as usize..(n.first + n.count) as usize] {
                let inst = &self.instances[k as usize];
                let inner = &geometries[inst.geometry as usize];
                let q = Ray { tmax: limit, ..*r };
                let hit = if any_hit {
                    let hit = if inst.transform.is_identity() {
                        inner.occluded(&q)
                    } else {
                        inner.occluded(&inst.transform.ray_to_object(&q))
                    };
                    hit.then_some(crate::geometry::Hit::new(r.tmin, R::ZERO, R::ZERO, 0))
                } else if inst.transform.is_identity() {
                    inner.intersect(&q)
                } else {
                    inner.intersect(&inst.transform.ray_to_object(&q))
                };
                if let Some(h) = hit
                    && best.is_none_or(|b| h.t < b.t || (h.t == b.t && k < best_k))
                {
                    limit = h.search_limit();
                    best_k = k;
                    best = Some(h);
                    found = true;
                    if any_hit {
                        break;
                    }
                }
            }
            best.filter(|_| found)
        });
        hit.map(|hit| InstanceHit { hit, instance: best_k })
    }
}
