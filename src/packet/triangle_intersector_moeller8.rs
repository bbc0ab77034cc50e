//! Möller–Trumbore for 8 rays at once, against single triangles and SoA batches of 8.
//!
//! Same algorithm and operation order as `geometry::triangle_intersector_moeller`, lane for
//! lane: a lane hits exactly when the scalar kernel would, with the same t, u and v bits.

use super::ray_packet::{HitPacket, RayPacket, Vec3x8};
use crate::accel::primitives::TriangleEdges;
use wide::f32x8;

/// Up to 8 triangles in SoA form (v0, e1, e2 per lane) with their primitive ids; unused lanes
/// hold a degenerate triangle (det = 0) that never hits.
#[derive(Debug, Clone, Copy)]
pub struct TriangleBatch {
    pub v0: [[f32; 8]; 3],
    pub e1: [[f32; 8]; 3],
    pub e2: [[f32; 8]; 3],
    pub prim: [u32; 8],
    pub len: u32,
}

impl TriangleBatch {
    pub fn new(tris: &[(u32, TriangleEdges)]) -> Self {
        assert!(tris.len() <= 8, "a batch holds at most 8 triangles");
        let mut b = TriangleBatch {
            v0: [[0.0; 8]; 3],
            e1: [[0.0; 8]; 3],
            e2: [[0.0; 8]; 3],
            prim: [u32::MAX; 8],
            len: tris.len() as u32,
        };
        for (i, (id, t)) in tris.iter().enumerate() {
            for c in 0..3 {
                b.v0[c][i] = t.v0[c];
                b.e1[c][i] = t.e1[c];
                b.e2[c][i] = t.e2[c];
            }
            b.prim[i] = *id;
        }
        b
    }

    #[inline]
    fn splat(a: &[[f32; 8]; 3], i: usize) -> Vec3x8 {
        Vec3x8 { x: f32x8::splat(a[0][i]), y: f32x8::splat(a[1][i]), z: f32x8::splat(a[2][i]) }
    }

    /// All 8 rays against every triangle of the batch; closer hits shorten `rays.tmax`.
    #[inline]
    pub fn intersect_packet(&self, rays: &mut RayPacket, hits: &mut HitPacket) {
        for i in 0..self.len as usize {
            let (v0, e1, e2) = (Self::splat(&self.v0, i), Self::splat(&self.e1, i), Self::splat(&self.e2, i));
            let (mask, t, u, v) = intersect8(rays, v0, e1, e2);
            rays.tmax = mask.select(t, rays.tmax);
            hits.record(mask, self.prim[i], u, v);
        }
    }

    /// Shadow rays: lanes of `occluded` become set when any triangle lies within (tmin, tmax).
    #[inline]
    pub fn occluded_packet(&self, rays: &RayPacket, occluded: &mut f32x8) {
        for i in 0..self.len as usize {
            let (v0, e1, e2) = (Self::splat(&self.v0, i), Self::splat(&self.e1, i), Self::splat(&self.e2, i));
            *occluded |= intersect8(rays, v0, e1, e2).0;
        }
    }
}

/// 8 rays against one triangle: (hit mask, t, u, v).
#[inline]
pub fn intersect8(r: &RayPacket, v0: Vec3x8, e1: Vec3x8, e2: Vec3x8) -> (f32x8, f32x8, f32x8, f32x8) {
    let pvec = r.dir.cross(e2);
    let det = e1.dot(pvec);
    let ok_det = !det.simd_eq(f32x8::ZERO) & det.is_finite();
    let inv_det = f32x8::splat(1.0) / det;
    let tvec = r.origin - v0;
    let u = tvec.dot(pvec) * inv_det;
    let ok_u = u.simd_ge(f32x8::ZERO) & u.simd_le(f32x8::splat(1.0));
    let qvec = tvec.cross(e1);
    let v = r.dir.dot(qvec) * inv_det;
    let ok_v = v.simd_ge(f32x8::ZERO) & (u + v).simd_le(f32x8::splat(1.0));
    let t = e2.dot(qvec) * inv_det;
    let ok_t = t.simd_gt(r.tmin) & t.simd_lt(r.tmax);
    (ok_det & ok_u & ok_v & ok_t, t, u, v)
}
