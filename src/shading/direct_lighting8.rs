//! The packet engine's direct lighting, in two parts, lane for lane in the reference's
//! operation order ([`DirectLighting::sample`]): [`disk_lights8`], the disk lights' samples of
//! 8 shading points as one stream cut into batches of 8, and [`point_lights8`], a point light's
//! one sample for 8 shading points at a time. IEEE +, −, ×, ÷ and √ round the same in every
//! lane, the disk map's sin and cos are our own polynomial in both ([`concentric_disk8`]), and
//! the specular power is the same `powf` per lane, so the two give every shadow ray and
//! contribution the same bits. Only the order differs (point lights before disk lights), and a
//! pixel's sum does not depend on it (fixed point, see `film::framebuffer`).
//!
//! [`DirectLighting::sample`]: super::direct_lighting::DirectLighting::sample

#[cfg(doc)]
use super::direct_lighting::DirectLighting;
use super::direct_lighting::light_share;
use crate::film::TraceStats;
use crate::sampling::light::{LightFrame, has_disk};
use crate::sampling::{SampleKey, concentric_disk8, light_dim, mix64x8, uniform2x8};
use crate::scene::Scene;
use glam::Vec3;
use octoray_intersect::geometry::vec3x8::{Vec3x8, gather_lanes, select3};
use octoray_intersect::simd::{f32x8, set_lanes};

/// Up to 8 shadow rays (of one shading point, or one per shading point of a packet): lanes in
/// `mask` are rays.
#[derive(Debug, Clone, Copy)]
pub struct ShadowRays8 {
    /// Bit i set: lane i is a ray.
    pub mask: u32,
    pub origin: Vec3x8,
    pub dir: Vec3x8,
    /// The distance to the light point: the ray's tmax.
    pub dist: f32x8,
    pub contribution: Vec3x8,
}

/// Up to 8 light samples of [`disk_lights8`], each of any shading point: sample `k[i]` of
/// the point in lane `of[i]`, in cell (`ci[i]`, `cj[i]`) of the N×N grid, for i < len.
struct Disks8 {
    len: usize,
    of: [u32; 8],
    k: [u32; 8],
    ci: [u32; 8],
    cj: [u32; 8],
}

impl Disks8 {
    /// Samples `start` to `start + 7` (those below `total`) of a stream of N² samples per
    /// point, point by point (the o-th point in lane `lane_of[o]`) and each point's grid row by
    /// row (k = j·N + i); past `total`, lanes read the first point's sample 0. For N ≤ 256 the
    /// divisions by N² and N are done in f32 on 8 lanes: (s + ½)/d lies at least ½/d from an
    /// integer, beyond f32's error there (s < 2¹⁹), so its floor is exactly ⌊s/d⌋.
    #[inline]
    fn at(start: u32, total: u32, n: u32, lane_of: &[u32; 8]) -> Disks8 {
        let len = (total - start).min(8) as usize;
        if n > 256 {
            let mut b = Disks8 { len, of: [lane_of[0]; 8], k: [0; 8], ci: [0; 8], cj: [0; 8] };
            for l in 0..len {
                let s = start + l as u32;
                let k = s % (n * n);
                (b.of[l], b.k[l], b.ci[l], b.cj[l]) = (lane_of[(s / (n * n)) as usize], k, k % n, k / n);
            }
            return b;
        }
        // Past `total`, sample 0 (the first point's first sample) is what the lanes must read.
        let s = std::array::from_fn::<f32, 8, _>(|l| if l < len { (start + l as u32) as f32 } else { 0.0 });
        let (nf, nn) = (f32x8::splat(n as f32), f32x8::splat((n * n) as f32));
        let half = f32x8::splat(0.5);
        let s = f32x8::from(s);
        let point = ((s + half) / nn).floor();
        let k = s - point * nn;
        let j = ((k + half) / nf).floor();
        let i = k - j * nf;
        // Whole numbers in [0, 2¹⁹): the plain conversion, 8 lanes at once.
        let int = |x: f32x8| -> [u32; 8] { bytemuck::cast(x.round_int().to_array()) };
        let point = int(point);
        Disks8 { len, of: point.map(|o| lane_of[o as usize]), k: int(k), ci: int(i), cj: int(j) }
    }
}

/// The light samples of every light sampled on a disk (a sphere light of N > 1) for the 8
/// shading points of `rx` at once (lane i at surface point `p` lane i, with path weight `w`
/// lane i and sampling key `key(i)`, asked for the lanes in `lanes` only), in the lanes of
/// `lanes`: batches of up to 8 shadow rays to `emit`, with the light's index in
/// `scene.lights` and, per ray lane, the lane of the shading point it belongs to. Each
/// point's rays and contributions are those [`DirectLighting::sample`] makes of it for those
/// lights, in the same order (tests/engine_equality.rs); self hits are not counted here (the
/// engine uses `sample` when they are).
///
/// The samples of all the points are one stream, 8 to a batch: a point's N² samples are
/// consecutive, and a batch may end one point's and start the next's. Batched per shading
/// point, a 3×3 light took two batches, the second with one lane of 8; as one stream, every
/// batch but the last is full. Each lane reads its point's values by a lane permute.
#[allow(clippy::too_many_arguments)]
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
pub fn disk_lights8(
    scene: &Scene,
    rx: &Receivers8,
    p: Vec3x8,
    w: Vec3x8,
    key: impl Fn(usize) -> SampleKey,
    lanes: u32,
    stats: &mut TraceStats,
    mut emit: impl FnMut(usize, &ShadowRays8, &[u32; 8]),
) {
    let pattern = scene.settings.pattern;
    // The keys' streams, made for the first light that reads them.
    let mut streams: Option<[u64; 8]> = None;
    for (li, light) in scene.lights.iter().enumerate() {
        if !has_disk(light) {
            continue;
        }
        let Some(share) = light_share::<f32>(light) else { continue };
        // sample_weight's w·(colour / N²) in each lane.
        let ww = w * Vec3x8::splat(share);
        let n = light.grid_n();
        // Each point's disk: the axes differ per point, the centre and radius do not.
        let (mut u, mut v) = ([[0.0f32; 8]; 3], [[0.0f32; 8]; 3]);
        let (mut center, mut radius, mut points) = (Vec3::ZERO, 0.0, 0u32);
        let rest = lanes;
        for l in set_lanes(rest) {
            let frame = LightFrame::new(light, p.lane(l));
            let Some((ul, vl, r)) = frame.disk() else { continue };
            for c in 0..3 {
                (u[c][l], v[c][l]) = (ul[c], vl[c]);
            }
            (center, radius, points) = (frame.center(), r, points | 1 << l);
        }
        if points == 0 {
            continue;
        }
        if streams.is_none() && pattern.is_random(n) {
            // Only the lanes asked for have a key (past a queue's last ray there is none).
            streams = Some(std::array::from_fn(|l| {
                if lanes & (1 << l) == 0 {
                    return 0;
                }
                let k = key(l);
                k.stream_after(k.prefix())
            }));
        }
        let v3 = |a: [[f32; 8]; 3]| Vec3x8 { x: f32x8::from(a[0]), y: f32x8::from(a[1]), z: f32x8::from(a[2]) };
        let (u, v) = (v3(u), v3(v));
        let (center, radius) = (Vec3x8::splat(center), f32x8::splat(radius));
        // LightFrame::point for the batch's 8 samples: centre + (u·dx + v·dy)·radius, the
        // disk point (dx, dy) of each sample's point of the square, u and v its point's.
        let mut run = |b: &Disks8, stats: &mut TraceStats| {
            let xi = match streams {
                Some(s) => {
                    uniform2x8(mix64x8(std::array::from_fn(|i| s[b.of[i] as usize] ^ light_dim(li as u32, b.k[i]))))
                }
                None => (f32x8::splat(0.5), f32x8::splat(0.5)),
            };
            let (sx, sy) = pattern.points8(b.ci, b.cj, n, xi);
            let (dx, dy) = concentric_disk8(sx, sy);
            let q = center + (u.gather(&b.of).scale(dx) + v.gather(&b.of).scale(dy)).scale(radius);
            let rays = (1u32 << b.len) - 1;
            rx.gather(&b.of).toward8(q, ww.gather(&b.of), rays, stats, &mut |r: &ShadowRays8| emit(li, r, &b.of));
        };
        // The stream's batches straight from their sample indices (no loop over the samples).
        // lane_of[o]: the lane of the o-th point (slots past the last point are never read).
        let mut lane_of = [0u32; 8];
        let mut rest = points;
        for slot in lane_of.iter_mut() {
            *slot = rest.trailing_zeros().min(7);
            rest &= rest.wrapping_sub(1);
        }
        let total = points.count_ones() * n * n;
        for start in (0..total).step_by(8) {
            run(&Disks8::at(start, total, n, &lane_of), stats);
        }
    }
}

/// Up to 8 shading points that receive light, one per lane: what [`DirectLighting`] holds of
/// each that its light samples read.
#[derive(Debug, Clone, Copy)]
pub struct Receivers8 {
    pub origin: Vec3x8,
    pub ns: Vec3x8,
    pub ng: Vec3x8,
    pub view: Vec3x8,
    pub diffuse: Vec3x8,
    pub specular: Vec3x8,
    /// Lanes whose Ks' is not black (the specular term is evaluated), as a vector mask.
    pub has_specular: f32x8,
    pub shininess: [f32; 8],
}

impl Receivers8 {
    /// Lane i is lane `idx[i]` of `self`: the receivers of 8 light samples of any points.
    #[inline]
    fn gather(&self, idx: &[u32; 8]) -> Self {
        Receivers8 {
            origin: self.origin.gather(idx),
            ns: self.ns.gather(idx),
            ng: self.ng.gather(idx),
            view: self.view.gather(idx),
            diffuse: self.diffuse.gather(idx),
            specular: self.specular.gather(idx),
            has_specular: gather_lanes(self.has_specular, idx),
            shininess: idx.map(|i| self.shininess[i as usize]),
        }
    }

    /// [`DirectLighting::toward`] in each lane of `lanes`: lane i's shading point toward light
    /// point `q` of weight `ww` (lane i's).
    #[inline(always)]
    fn toward8(&self, q: Vec3x8, ww: Vec3x8, lanes: u32, stats: &mut TraceStats, emit: &mut impl FnMut(&ShadowRays8)) {
        let zero = f32x8::ZERO;
        let to_light = q - self.origin;
        let dist = to_light.dot(to_light).sqrt();
        let l = Vec3x8 { x: to_light.x / dist, y: to_light.y / dist, z: to_light.z / dist };
        let ndotl = self.ns.dot(l);
        // The reference's early outs, NaN included: `!(dist > 0)`, `ndotl <= 0 || ng·l <= 0`.
        let lit = dist.simd_gt(zero) & !ndotl.simd_le(zero) & !self.ng.dot(l).simd_le(zero);
        let mut mask = lit.to_bitmask() & lanes;
        if mask == 0 {
            return;
        }
        let mut local = self.diffuse.scale(ndotl);
        let specular_lanes = self.has_specular.to_bitmask() & mask;
        if specular_lanes != 0 {
            // reflect(−l, ns) = −l − ns·(2·(−l)·ns), then · view.
            let nl = Vec3x8 { x: -l.x, y: -l.y, z: -l.z };
            let r = nl - self.ns.scale(f32x8::splat(2.0) * nl.dot(self.ns));
            let rv = r.dot(self.view);
            let rv_positive = rv.simd_gt(zero);
            let shiny = rv_positive.to_bitmask() & specular_lanes;
            if shiny != 0 {
                // The same powf as the reference, lane by lane.
                let rv = rv.to_array();
                let mut pw = [0.0f32; 8];
                for (i, p) in pw.iter_mut().enumerate() {
                    if shiny & (1 << i) != 0 {
                        *p = rv[i].powf(self.shininess[i]);
                    }
                }
                let add = local + self.specular.scale(f32x8::from(pw));
                // Lanes of `m` outside `shiny` are outside `lanes`, dropped below.
                let m = rv_positive & lit & self.has_specular;
                local = select3(m, add, local);
            }
        }
        let c = Vec3x8 { x: ww.x * local.x, y: ww.y * local.y, z: ww.z * local.z };
        let finite = (c.x.is_finite() & c.y.is_finite() & c.z.is_finite()).to_bitmask();
        stats.nonfinite_samples += (mask & !finite).count_ones() as u64;
        mask &= finite;
        if mask != 0 {
            emit(&ShadowRays8 { mask, origin: self.origin, dir: l, dist, contribution: c });
        }
    }
}

/// The light samples of every light sampled at its centre (point lights, one-sample sphere
/// lights) for the 8 shading points of `rx` at once, lane i with path weight `w` (lane i's),
/// in the lanes of `lanes`: per light one batch of up to 8 shadow rays to `emit` with the
/// light's index in `scene.lights`, one ray per shading point. Each lane's rays and
/// contributions are those [`DirectLighting::sample`] makes of its point for those lights, in
/// the same order (tests/engine_equality.rs).
pub fn point_lights8(
    scene: &Scene,
    rx: &Receivers8,
    w: Vec3x8,
    lanes: u32,
    stats: &mut TraceStats,
    mut emit: impl FnMut(usize, &ShadowRays8),
) {
    for (li, light) in scene.lights.iter().enumerate() {
        if has_disk(light) {
            continue;
        }
        // sample_weight's w·(colour / N²), the light's factor made once.
        let Some(share) = light_share::<f32>(light) else { continue };
        let ww = w * Vec3x8::splat(share);
        let q = Vec3x8::splat(LightFrame::<f32, Vec3>::new(light, Vec3::ZERO).center());
        rx.toward8(q, ww, lanes, stats, &mut |rays| emit(li, rays));
    }
}

#[cfg(test)]
mod tests {
    use super::Disks8;

    /// [`Disks8::at`] gives the batches of walking the stream sample by sample: point by
    /// point in lane order, each point's grid row by row, unused lanes at the first point's
    /// sample 0 (for N up to 256 by f32 division, past it by integer division).
    #[test]
    fn disk_batches_are_the_stream_walked_sample_by_sample() {
        for n in [1u32, 2, 3, 5, 8, 64, 255, 256, 257, 300] {
            for points in [0b1u32, 0b1000_0000, 0b1010_0110, 0xff, 0b0111_1110] {
                let lanes: Vec<u32> = (0..8).filter(|l| points & (1 << l) != 0).collect();
                let mut lane_of = [7u32; 8];
                lane_of[..lanes.len()].copy_from_slice(&lanes);
                let walk: Vec<(u32, u32, u32, u32)> =
                    lanes.iter().flat_map(|&l| (0..n * n).map(move |k| (l, k, k % n, k / n))).collect();
                let total = walk.len() as u32;
                for start in (0..total).step_by(8) {
                    let b = Disks8::at(start, total, n, &lane_of);
                    assert_eq!(b.len, (total - start).min(8) as usize);
                    for l in 0..8 {
                        let want = walk.get(start as usize + l).filter(|_| l < b.len).copied();
                        let want = want.unwrap_or((lanes[0], 0, 0, 0));
                        assert_eq!(
                            (b.of[l], b.k[l], b.ci[l], b.cj[l]),
                            want,
                            "N {n}, points {points:#b}, sample {}",
                            start as usize + l
                        );
                    }
                }
            }
        }
    }
}
