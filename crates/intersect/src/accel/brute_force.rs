//! Every primitive against every ray: the ground truth the BVH is tested against.

use super::{Aggregate, Hit, PrimitiveSet};
use crate::geometry::{Ray, Real};

pub struct BruteForce<'a, R: Real = f32> {
    pub prims: &'a PrimitiveSet<R>,
}

impl<R: Real> Aggregate<R> for BruteForce<'_, R> {
    fn intersect(&self, ray: &Ray<R>) -> Option<Hit<R>> {
        let mut r = *ray;
        let mut best = None;
        for p in 0..self.prims.len() as u32 {
            if let Some(h) = self.prims.intersect(p, &r)
                && h.improves(&best)
            {
                r.tmax = h.search_limit();
                best = Some(h);
            }
        }
        best
    }
    fn occluded(&self, ray: &Ray<R>) -> bool {
        (0..self.prims.len() as u32).any(|p| self.prims.intersect(p, ray).is_some())
    }
}
