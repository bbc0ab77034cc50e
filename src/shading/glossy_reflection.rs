//! The reflected rays of one shading point: the mirror ray, or a glossy lobe's N×N rays (the
//! mirror direction r perturbed on a jittered grid perpendicular to it, each of weight 1/N²);
//! and, the same lobe around the refracted direction, its translucency (glossy transmission).
//!
//! [`Reflection::spawn`] is the reference, a ray at a time. [`Reflection::directions8`] makes
//! 8 of a lobe's directions at once for the packet engine, and [`Reflection::last_rays8`]
//! the last ray of each of 8 lobes (the one ray of a lobe the gloss budget lowered to N = 1,
//! or the lone last one of an odd N), lane for lane in the reference's operation order
//! (IEEE +, −, ×, ÷ and √ round the same in every lane), so both engines' gloss and
//! translucency rays have the same bits (tests/engine_equality.rs).

use super::geometry::HitGeometry;
use super::shade::{PathRay, RayKind, ShadeSink, self_hit};
use crate::film::TraceStats;
use crate::sampling::gloss::GlossLobe;
use crate::sampling::{Branch, LobeBranch, SampleKey, SamplePattern, grid_cells8};
use octoray_intersect::geometry::vec3x8::{Vec3x8, select3};
use octoray_intersect::geometry::{Ray, Real, RealVec3};
use octoray_intersect::simd::f32x8;

/// Which rays a lobe makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LobeKind {
    /// Reflected rays: the mirror ray, or gloss rays ([`Branch::Gloss`]).
    Reflection,
    /// Glossy transmitted rays ([`Branch::Translucent`]) around the refracted direction.
    Translucency,
}

/// What every reflected ray of one shading point shares (or every translucency ray: `kind`).
#[derive(Debug, Clone, Copy)]
pub struct Reflection<R: Real = f32> {
    /// The rays' origin: the surface point offset along the geometric normal, to the side the
    /// rays go.
    pub origin: R::V3,
    /// The surface point (for self-hit counting).
    pub p: R::V3,
    /// The geometric normal on the side the rays go (the side the ray came from for
    /// reflection, the other for refraction): perturbed directions on the wrong side of the
    /// surface are folded back.
    pub ng: R::V3,
    /// The lobe's centre: the mirror direction (the refracted one for translucency).
    pub r: R::V3,
    /// N of the N×N lobe (1: one ray, the mirror ray unless `glossy`).
    pub n: u32,
    /// Whether the rays sample the lobe (a glossy material, whose N the per-path gloss budget
    /// may have lowered to 1: its one ray goes to a random point of the lobe).
    pub glossy: bool,
    /// The lobe's square half size, in units of |r|.
    pub radius: f32,
    pub pattern: SamplePattern,
    /// The shading point's key; each ray's is its child.
    pub key: SampleKey,
    /// Each ray's throughput and split (the lobe's share 1/N² included).
    pub throughput: R::V3,
    pub split: R,
    /// The rays' depth.
    pub depth: u32,
    /// The primitive the rays leave, when self hits are counted.
    pub count_self_hits_of: Option<u32>,
    pub kind: LobeKind,
}

impl<R: Real> Reflection<R> {
    /// The branch of the lobe's samples.
    #[inline]
    pub fn lobe_branch(&self) -> LobeBranch {
        match self.kind {
            LobeKind::Reflection => LobeBranch::Gloss,
            LobeKind::Translucency => LobeBranch::Translucent,
        }
    }

    /// The kind of the lobe's rays (of its glossy rays, when it is a mirror: `glossy` false).
    #[inline]
    pub fn ray_kind(&self) -> RayKind {
        match self.kind {
            LobeKind::Reflection => RayKind::Gloss,
            LobeKind::Translucency => RayKind::Translucency,
        }
    }

    /// Every reflected ray, one at a time, into `sink` (the reference).
    pub fn spawn<S: ShadeSink<R>>(&self, prims: &impl HitGeometry<R>, sink: &mut S, stats: &mut TraceStats) {
        let key = self.key;
        // The lobe's axes and the hash of (seed, pixel, sample), once for its N² samples.
        let gloss = self.glossy.then(|| (GlossLobe::new(self.r, self.radius), key.prefix()));
        for k in 0..self.n * self.n {
            let (ckey, dir, kind) = match &gloss {
                None => (key.child(Branch::Reflect), self.r, RayKind::Reflection),
                Some((gloss, prefix)) => {
                    let ckey = key.child(self.lobe_branch().sample(k));
                    let xi = ckey.uniform2_after(*prefix, 0);
                    let mut d = if self.n == 1 {
                        gloss.single_direction(self.pattern, xi)
                    } else {
                        gloss.direction(self.pattern, k, self.n, xi)
                    };
                    // A perturbed direction on the wrong side of the surface is folded back.
                    let below = d.dot(self.ng);
                    if below < R::ZERO {
                        d = (d - self.ng * (R::from_f32(2.0) * below)).normalize();
                    }
                    (ckey, d, self.ray_kind())
                }
            };
            let ray = Ray::up_to(self.origin, dir, R::INFINITY);
            if let Some(prim) = self.count_self_hits_of {
                stats.self_hits += self_hit(prims, prim, &ray, self.p) as u64;
            }
            sink.spawn(PathRay {
                ray,
                key: ckey,
                kind,
                depth: self.depth,
                throughput: self.throughput,
                split: self.split,
            });
        }
    }
}

/// Up to 8 gloss (or translucency) rays of one lobe: the first `n` lanes are rays.
#[derive(Debug, Clone, Copy)]
pub struct GlossRays8 {
    pub n: usize,
    pub dir: Vec3x8,
    /// Each ray's key path (the child key of its gloss sample).
    pub path: [u64; 8],
}

impl Reflection<f32> {
    /// A glossy lobe's (N > 1) directions, 8 at a time in sample order, to `emit`: the
    /// reference's rays, bit for bit.
    #[inline(always)]
    pub fn directions8(&self, emit: impl FnMut(&GlossRays8)) {
        self.directions8_in(false, emit);
    }

    /// [`directions8`](Self::directions8) but for a lone last sample (odd N: N² = 1 mod 8),
    /// which [`last_rays8`](Self::last_rays8) makes with the last samples of other lobes.
    #[inline(always)]
    pub fn directions8_head(&self, emit: impl FnMut(&GlossRays8)) {
        self.directions8_in(true, emit);
    }

    #[inline(always)]
    fn directions8_in(&self, skip_lone_last: bool, mut emit: impl FnMut(&GlossRays8)) {
        debug_assert!(self.n > 1);
        let (lobe, prefix) = (GlossLobe::new(self.r, self.radius), self.key.prefix());
        let (u, v, half) = lobe.parts();
        let n = self.n;
        for (k0, lanes, ci, cj) in grid_cells8(n) {
            if skip_lone_last && lanes == 1 {
                break;
            }
            // Each sample's child key and its numbers, then GlossLobe::direction's square
            // point, c = p·2 − 1, all 8 lanes at once.
            let path = self.key.lobe_children8(k0, self.lobe_branch());
            let (px, py) = self.pattern.points8(ci, cj, n, SampleKey::uniform2x8_after(prefix, path, 0));
            let (two, one) = (f32x8::splat(2.0), f32x8::splat(1.0));
            let (r, ng) = (Vec3x8::splat(self.r), Vec3x8::splat(self.ng));
            let (u, v, half) = (Vec3x8::splat(u), Vec3x8::splat(v), f32x8::splat(half));
            let dir = lobe_directions8(r, u, v, half, ng, px * two - one, py * two - one);
            emit(&GlossRays8 { n: lanes as usize, dir, path });
        }
    }

    /// The last rays (sample N² − 1) of up to 8 glossy lobes of one kind, one pattern and one
    /// odd N (`lobes[..n]`; lanes past n repeat a lobe and are not rays), 8 at once: the one
    /// ray of lobes the gloss budget lowered to N = 1, or the lone last one that
    /// [`directions8_head`](Self::directions8_head) leaves. Lane l is the ray `lobes[l].spawn`
    /// makes for that sample, bit for bit (its lobe's axes as [`GlossLobe::new`] makes them,
    /// then [`GlossLobe::single_direction`], or `direction` at the grid's last cell).
    #[inline(always)]
    pub fn last_rays8(lobes: &[Reflection; 8], n: usize) -> GlossRays8 {
        let (grid, kind, pattern) = (lobes[0].n, lobes[0].kind, lobes[0].pattern);
        debug_assert!(grid % 2 == 1 && lobes.iter().all(|l| l.glossy && l.n == grid && l.kind == kind));
        debug_assert!(lobes.iter().all(|l| l.pattern == pattern));
        // (By reference: `map` would copy the 8 lobes for each field.)
        let r = Vec3x8::from_lanes(std::array::from_fn(|l| lobes[l].r));
        let ng = Vec3x8::from_lanes(std::array::from_fn(|l| lobes[l].ng));
        // GlossLobe::new: r.normalize() (glam's r · (1 / |r|)), then glam's
        // any_orthonormal_pair (Duff et al. 2017), term by term; half = radius·|r|.
        let one = f32x8::splat(1.0);
        let len = r.dot(r).sqrt();
        let rn = r.scale(one / len);
        let sign = rn.z.is_nan().select(rn.z, one.copysign(rn.z));
        let a = f32x8::splat(-1.0) / (sign + rn.z);
        let b = rn.x * rn.y * a;
        let u = Vec3x8 { x: one + sign * rn.x * rn.x * a, y: sign * b, z: -sign * rn.x };
        let v = Vec3x8 { x: b, y: sign + rn.y * rn.y * a, z: -rn.y };
        let half = f32x8::from(std::array::from_fn::<f32, 8, _>(|l| lobes[l].radius)) * len;
        // Each lobe's last sample: its key's child, and that key's numbers.
        let last = grid * grid - 1;
        let keys: [SampleKey; 8] = std::array::from_fn(|l| lobes[l].key);
        let path = SampleKey::children8(keys.map(|k| k.path), lobes[0].lobe_branch().sample(last));
        // GlossLobe::single_direction: the centre, or a point of the whole square; for N > 1
        // the grid's last cell, (N − 1, N − 1). (No closure: it would lose AVX2.)
        let (px, py) = if grid == 1 && pattern == SamplePattern::Regular {
            (f32x8::splat(0.5), f32x8::splat(0.5))
        } else {
            let xi = SampleKey::uniform2x8_of(SampleKey::prefixes8(&keys), path, 0);
            if grid == 1 { xi } else { pattern.points8([grid - 1; 8], [grid - 1; 8], grid, xi) }
        };
        let two = f32x8::splat(2.0);
        GlossRays8 { n, dir: lobe_directions8(r, u, v, half, ng, px * two - one, py * two - one), path }
    }
}

/// 8 directions of glossy lobes (r, axes u and v, half size `half`, surface normal ng) through
/// the square points c: (r + (u·cx + v·cy)·half).normalize() (glam's d · (1 / |d|)), folded
/// back where on the wrong side of the surface: (d − ng·(2·below)).normalize().
#[inline(always)]
fn lobe_directions8(r: Vec3x8, u: Vec3x8, v: Vec3x8, half: f32x8, ng: Vec3x8, cx: f32x8, cy: f32x8) -> Vec3x8 {
    let one = f32x8::splat(1.0);
    let d = r + (u.scale(cx) + v.scale(cy)).scale(half);
    let d = d.scale(one / d.dot(d).sqrt());
    let below = d.dot(ng);
    let fold = below.simd_lt(f32x8::ZERO);
    if fold.any() {
        let f = d - ng.scale(f32x8::splat(2.0) * below);
        let f = f.scale(one / f.dot(f).sqrt());
        select3(fold, f, d)
    } else {
        d
    }
}
