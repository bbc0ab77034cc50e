//! Every hit along a ray, one per surface crossing: the 8-wide tree's all-hits traversal
//! (`accel::bvh8::all_hits`), then the hits that are one crossing merged.
//!
//! The rule: hits are ordered by (t, geometry, primitive); a hit that lies exactly on an edge or
//! a corner of its triangle (the watertight test's edge function 0) is dropped when an earlier
//! hit of the same geometry lies on the same edge or corner, named by the corners' positions.
//! A ray through an edge shared by two triangles, or through a vertex shared by a fan, so
//! counts once, whichever of its neighbours the test reports, at the t of the first; hits
//! strictly inside triangles, sphere hits and hits of different geometries are never merged.
//! Nothing depends on the traversal order, so the list is the same for every thread count and
//! batch split.

use super::{Accel, Hit};
use crate::accel::bvh8::all_hits::{Feature, RawHit};
use crate::geometry::Ray;

/// Reusable buffers of [`Accel::intersect_all1`]: a caller tracing many rays passes the same
/// one to each call, so that no call allocates once they have grown.
#[derive(Debug, Default, Clone)]
pub struct AllHitsScratch {
    stack: Vec<u32>,
    raw: Vec<RawHit>,
    named: Vec<(Hit, Feature)>,
    /// The list [`Accel::count_all1`] counts.
    hits: Vec<Hit>,
}

impl Accel {
    /// Every hit of `ray` within (tmin, tmax), nearest first, one per surface crossing (see the
    /// rule in the module's documentation), written to `hits` (cleared first). A structure
    /// with instances reports none: all-hit queries do not cross the top level.
    pub fn intersect_all1(&self, ray: &Ray, hits: &mut Vec<Hit>, scratch: &mut AllHitsScratch) {
        hits.clear();
        let AllHitsScratch { stack, raw, named, .. } = scratch;
        raw.clear();
        crate::simd::isa::require();
        // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
        unsafe { self.bvh.bvh8().all_hits(self.bvh.leaves(), ray, stack, raw) };
        named.clear();
        named.extend(raw.iter().map(|h| {
            let (geometry, primitive) = self.name(h.primitive);
            (Hit { t: h.t, u: h.u, v: h.v, geometry, primitive }, h.feature)
        }));
        merge_crossings(named, hits);
    }

    /// The number of hits [`Accel::intersect_all1`] reports for `ray`.
    pub fn count_all1(&self, ray: &Ray, scratch: &mut AllHitsScratch) -> usize {
        let mut hits = std::mem::take(&mut scratch.hits);
        self.intersect_all1(ray, &mut hits, scratch);
        let n = hits.len();
        scratch.hits = hits;
        n
    }
}

/// Sorts `hits` by (t, geometry, primitive) and writes them to `out`, less those on an edge or
/// corner already met by an earlier hit of the same geometry (the module's rule).
pub(crate) fn merge_crossings(hits: &mut [(Hit, Feature)], out: &mut Vec<Hit>) {
    hits.sort_unstable_by(|(a, _), (b, _)| {
        a.t.total_cmp(&b.t).then(a.geometry.cmp(&b.geometry)).then(a.primitive.cmp(&b.primitive))
    });
    // Kept hits on an edge or corner: (index in `hits`); few, so a linear search.
    let mut boundary: Vec<usize> = Vec::new();
    for i in 0..hits.len() {
        let (h, f) = hits[i];
        if f != Feature::Interior {
            if boundary.iter().any(|&k| hits[k].1 == f && hits[k].0.geometry == h.geometry) {
                continue;
            }
            boundary.push(i);
        }
        out.push(h);
    }
}

#[cfg(test)]
mod tests;
