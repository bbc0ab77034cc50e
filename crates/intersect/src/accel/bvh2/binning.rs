//! The binned SAH's parts: the primitive references the build moves, the boxes it unites,
//! and the choice of a split from binned counts and boxes.
//!
//! Every operation here is exact and order-free: a box union is a min and a max per axis, a
//! count an integer sum, so binning a range in chunks and merging the chunks' bins gives the
//! bins of a single pass, bit for bit, whatever the chunks and the merge order (the merge still
//! runs in chunk order, which also holds for NaN, where min and max are not commutative).

use crate::geometry::Aabb;
use glam::{Vec3A, Vec4};
use rayon::prelude::*;

/// One primitive as the build moves it: its box, with its id in the pad lanes (the high and
/// low 16 bits, as floats: small integers, so the lanes never hold a NaN or a denormal, which
/// the vector arithmetic on them would meet). 32 bytes, so a range's references are contiguous
/// and binning streams through memory instead of gathering boxes by id.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub(super) struct PrimRef {
    lo: Vec4,
    hi: Vec4,
}

impl PrimRef {
    pub fn new(b: Aabb, id: u32) -> Self {
        PrimRef { lo: b.min.extend((id >> 16) as f32), hi: b.max.extend((id & 0xffff) as f32) }
    }
    /// The low corner (its fourth lane is not zero: only the x, y, z lanes mean anything).
    #[inline(always)]
    pub fn lo(&self) -> Vec3A {
        Vec3A::from_vec4(self.lo)
    }
    #[inline(always)]
    pub fn hi(&self) -> Vec3A {
        Vec3A::from_vec4(self.hi)
    }
    /// [`Aabb::centroid`] of the box, bit for bit.
    #[inline(always)]
    pub fn centroid(&self) -> Vec3A {
        (self.lo() + self.hi()) * 0.5
    }
    #[inline(always)]
    pub fn id(&self) -> u32 {
        ((self.lo.w as u32) << 16) | self.hi.w as u32
    }
}

/// A box for the build (the [`Aabb`] operations on [`Vec3A`], with the same results).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BoxA {
    pub lo: Vec3A,
    pub hi: Vec3A,
}

impl BoxA {
    pub const EMPTY: BoxA = BoxA { lo: Vec3A::INFINITY, hi: Vec3A::NEG_INFINITY };

    #[inline(always)]
    pub fn union(self, lo: Vec3A, hi: Vec3A) -> BoxA {
        BoxA { lo: self.lo.min(lo), hi: self.hi.max(hi) }
    }
    #[inline(always)]
    pub fn merge(self, o: BoxA) -> BoxA {
        self.union(o.lo, o.hi)
    }
    /// [`Aabb::area`]: 0 for an empty box.
    #[inline]
    pub fn area(&self) -> f32 {
        if !self.lo.cmple(self.hi).all() {
            return 0.0;
        }
        let e = (self.hi - self.lo).max(Vec3A::ZERO);
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }
    pub fn aabb(&self) -> Aabb {
        Aabb::new(self.lo.into(), self.hi.into())
    }
}

/// The boxes of a range of references: of their boxes, and of their centroids.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Bounds {
    pub boxes: BoxA,
    pub centroids: BoxA,
}

impl Bounds {
    pub const EMPTY: Bounds = Bounds { boxes: BoxA::EMPTY, centroids: BoxA::EMPTY };

    #[inline(always)]
    pub fn add(&mut self, r: &PrimRef) {
        let c = r.centroid();
        self.boxes = self.boxes.union(r.lo(), r.hi());
        self.centroids = self.centroids.union(c, c);
    }
    #[inline]
    pub fn merge(self, o: Bounds) -> Bounds {
        Bounds { boxes: self.boxes.merge(o.boxes), centroids: self.centroids.merge(o.centroids) }
    }
    pub fn of(refs: &[PrimRef]) -> Bounds {
        let mut b = Bounds::EMPTY;
        refs.iter().for_each(|r| b.add(r));
        b
    }
    /// [`of`](Self::of), chunks in parallel, merged in chunk order.
    pub fn of_par(refs: &[PrimRef]) -> Bounds {
        let parts: Vec<Bounds> = refs.par_chunks(CHUNK).map(Bounds::of).collect();
        parts.into_iter().fold(Bounds::EMPTY, Bounds::merge)
    }
}

/// Most SAH bins per axis (more are taken as this many).
pub(crate) const MAX_BINS: usize = 4096;

/// References per chunk of the parallel passes over one range (binning, bounds, partition).
/// The chunks are cut at fixed offsets of the range, so nothing depends on the thread count.
pub(super) const CHUNK: usize = 4096;

#[derive(Clone, Copy)]
pub(super) struct Bin {
    pub bounds: BoxA,
    pub count: u32,
}

/// How the references of one range map to bins: per axis, the offset and scale from a
/// centroid to its bin.
#[derive(Clone, Copy)]
pub(super) struct Binning {
    pub bins: usize,
    pub cmin: Vec3A,
    pub scale: Vec3A,
    pub extent: Vec3A,
}

impl Binning {
    /// `bins` bins per axis (1 to [`MAX_BINS`]) over the centroid box `c` (an axis of zero
    /// extent gets scale 0).
    pub fn new(bins: usize, c: &BoxA) -> Self {
        let extent = (c.hi - c.lo).max(Vec3A::ZERO);
        let nb = bins.clamp(1, MAX_BINS);
        let scale =
            Vec3A::from_array(std::array::from_fn(|a| if extent[a] > 0.0 { nb as f32 / extent[a] } else { 0.0 }));
        Binning { bins: nb, cmin: c.lo, scale, extent }
    }

    /// Empty bins for the three axes, axis after axis.
    pub fn empty(&self) -> Vec<Bin> {
        vec![Bin { bounds: BoxA::EMPTY, count: 0 }; 3 * self.bins]
    }

    /// Adds `refs` to `bins` (all three axes in one pass over the references). Two references
    /// at a time into two sets of bins, merged at the end: consecutive references of a mesh
    /// mostly fall into the same bins, and one set would make each update wait for the last.
    /// `second` is a buffer for the second set, reused between calls.
    #[inline]
    pub fn add(&self, refs: &[PrimRef], bins: &mut [Bin], second: &mut Vec<Bin>) {
        let nb = self.bins;
        let bins = &mut bins[..3 * nb];
        if refs.len() < 256 {
            // Too few for the chains to matter against clearing a second set.
            refs.iter().for_each(|r| self.add_one(r, bins));
            return;
        }
        second.clear();
        second.resize(3 * nb, Bin { bounds: BoxA::EMPTY, count: 0 });
        let (pairs, rest) = refs.split_at(refs.len() & !1);
        for pair in pairs.chunks_exact(2) {
            self.add_one(&pair[0], bins);
            self.add_one(&pair[1], second);
        }
        if let Some(r) = rest.first() {
            self.add_one(r, bins);
        }
        for (b, s) in bins[..3 * nb].iter_mut().zip(second.iter()) {
            b.bounds = b.bounds.merge(s.bounds);
            b.count += s.count;
        }
    }

    #[inline(always)]
    fn add_one(&self, r: &PrimRef, bins: &mut [Bin]) {
        let nb = self.bins;
        let bins = &mut bins[..3 * nb];
        let [ix, iy, iz] = bin_indices((r.centroid() - self.cmin) * self.scale, (nb - 1) as f32);
        let (lo, hi) = (r.lo(), r.hi());
        for (axis, i) in [ix, iy, iz].into_iter().enumerate() {
            // SAFETY: `bin_indices` clamps i to nb - 1 (exact in f32: nb ≤ MAX_BINS), axis < 3,
            // and `bins` was cut to 3 · nb bins above.
            let bin = unsafe { bins.get_unchecked_mut(axis * nb + i) };
            bin.bounds = bin.bounds.union(lo, hi);
            bin.count += 1;
        }
    }

    /// The bins of `refs`, in parallel chunks merged in chunk order.
    pub fn bins_par(&self, refs: &[PrimRef]) -> Vec<Bin> {
        let parts: Vec<Vec<Bin>> = refs
            .par_chunks(CHUNK)
            .map(|c| {
                let mut b = self.empty();
                self.add(c, &mut b, &mut Vec::new());
                b
            })
            .collect();
        let mut bins = self.empty();
        for part in &parts {
            for (b, p) in bins.iter_mut().zip(part) {
                b.bounds = b.bounds.merge(p.bounds);
                b.count += p.count;
            }
        }
        bins
    }

    /// Whether a reference goes left of split bin `bin` (≥ 1) on `axis`: its bin index is
    /// below `bin`, decided without converting (trunc(clamp(f)) < bin exactly when f < bin, or
    /// f is NaN, bin 0). All three axes are compared and the axis's bit taken, so the test has
    /// no branch on the axis.
    #[inline(always)]
    pub fn left_of(&self, axis: usize, bin: usize) -> impl Fn(&PrimRef) -> bool + Sync + Copy {
        let (lo, s, b) = (self.cmin, self.scale, Vec3A::splat(bin as f32));
        move |r: &PrimRef| ((r.centroid() - lo) * s).cmpge(b).bitmask() & (1 << axis) == 0
    }
}

/// Ranges of at most this many references choose their split without bins ([`best_small`]),
/// when there are at most [`MAX_SMALL_BINS`] bins per axis.
pub(super) const SMALL: usize = 32;
pub(super) const MAX_SMALL_BINS: usize = 64;

/// [`Sweep::best`] for a range of at most [`SMALL`] references, without bins: per axis, the
/// references sorted by bin index, and the cost evaluated at each boundary between two bin
/// indices (the splits the sweep does not skip). Each side is the union of the same
/// references, so every cost, and the split chosen, are the sweep's, bit for bit; most nodes
/// are this small, and for them clearing and sweeping 3 × `bins` bins cost more than the
/// references themselves.
pub(super) fn best_small(b: &Binning, refs: &[PrimRef], leaf_cost: impl Fn(u32) -> f32) -> Option<(f32, usize, usize)> {
    let n = refs.len();
    debug_assert!(n <= SMALL && b.bins <= MAX_SMALL_BINS);
    let last = (b.bins - 1) as f32;
    let mut bin = [[0u8; SMALL]; 3];
    for (k, r) in refs.iter().enumerate() {
        let i = bin_indices((r.centroid() - b.cmin) * b.scale, last);
        for a in 0..3 {
            bin[a][k] = i[a] as u8;
        }
    }
    let mut best: Option<(f32, usize, usize)> = None;
    let mut right_area = [0.0f32; SMALL];
    for (axis, key) in bin.iter().enumerate() {
        if !(b.extent[axis] > 0.0) {
            continue;
        }
        // The references in bin order: a counting sort over the occupied bins.
        let (mut start, mut occupied) = ([0u8; 64], 0u64);
        for &k in &key[..n] {
            start[k as usize] += 1;
            occupied |= 1 << k;
        }
        let mut first = 0;
        while occupied != 0 {
            let k = occupied.trailing_zeros() as usize;
            occupied &= occupied - 1;
            (start[k], first) = (first, first + start[k]);
        }
        let mut order = [0u8; SMALL];
        for (i, &k) in key[..n].iter().enumerate() {
            order[start[k as usize] as usize] = i as u8;
            start[k as usize] += 1;
        }
        let at = |k: usize| &refs[order[k] as usize];
        let boundary = |k: usize| key[order[k - 1] as usize] != key[order[k] as usize];
        let mut acc = BoxA::EMPTY;
        for k in (1..n).rev() {
            acc = acc.union(at(k).lo(), at(k).hi());
            if boundary(k) {
                right_area[k] = acc.area();
            }
        }
        let mut acc = BoxA::EMPTY;
        for k in 1..n {
            acc = acc.union(at(k - 1).lo(), at(k - 1).hi());
            if !boundary(k) {
                continue;
            }
            let cost = acc.area() * leaf_cost(k as u32) + right_area[k] * leaf_cost((n - k) as u32);
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, key[order[k - 1] as usize] as usize + 1));
            }
        }
    }
    best
}

/// The right-to-left sweep's buffers, reused by a build task.
#[derive(Default)]
pub(super) struct Sweep {
    right_area: Vec<f32>,
    right_count: Vec<u32>,
}

impl Sweep {
    /// The cheapest split of the binned axes: (cost, axis, split bin), the cost being
    /// area(left)·leaf_cost(left) + area(right)·leaf_cost(right), or None when no axis can be
    /// split (every centroid the same).
    pub fn best(&mut self, b: &Binning, bins: &[Bin], leaf_cost: impl Fn(u32) -> f32) -> Option<(f32, usize, usize)> {
        let nb = b.bins;
        let mut best: Option<(f32, usize, usize)> = None;
        self.right_area.clear();
        self.right_area.resize(nb, 0.0);
        self.right_count.clear();
        self.right_count.resize(nb, 0);
        for axis in 0..3 {
            if !(b.extent[axis] > 0.0) {
                continue;
            }
            let bins = &bins[axis * nb..(axis + 1) * nb];
            // An empty bin changes neither side: a split just past it costs what the split just
            // before it costs, and the first of equal costs wins, so it is skipped, as is the
            // area of a right side it did not change.
            let (mut acc, mut cnt, mut area) = (BoxA::EMPTY, 0, 0.0);
            for i in (1..nb).rev() {
                if bins[i].count != 0 {
                    acc = acc.merge(bins[i].bounds);
                    cnt += bins[i].count;
                    area = acc.area();
                }
                self.right_area[i] = area;
                self.right_count[i] = cnt;
            }
            let (mut acc, mut cnt) = (BoxA::EMPTY, 0);
            for i in 1..nb {
                if bins[i - 1].count == 0 {
                    continue;
                }
                acc = acc.merge(bins[i - 1].bounds);
                cnt += bins[i - 1].count;
                if self.right_count[i] == 0 {
                    break;
                }
                let cost = acc.area() * leaf_cost(cnt) + self.right_area[i] * leaf_cost(self.right_count[i]);
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, i));
                }
            }
        }
        best
    }
}

/// The bins of one primitive on the three axes from its scaled centroid offsets `f`:
/// truncated and clamped to [0, `last`], NaN to bin 0, as `(x as usize).min(last)` would give,
/// with one SIMD clamp and conversion.
#[inline]
pub(super) fn bin_indices(f: Vec3A, last: f32) -> [usize; 3] {
    // max first: _mm_max_ps returns its second operand (0) for a NaN lane.
    let f = f.max(Vec3A::ZERO).min(Vec3A::splat(last));
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE2 is part of x86_64; the conversion reads no memory.
        #[allow(unused_unsafe)]
        let i: [i32; 4] = bytemuck::cast(unsafe { std::arch::x86_64::_mm_cvttps_epi32(f.into()) });
        [i[0] as usize, i[1] as usize, i[2] as usize]
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        [f.x as usize, f.y as usize, f.z as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The SIMD bin index and the partition's comparison are the plain conversion
    /// `(x as usize).min(last)` (the builder's choice of split depends on them bit for bit).
    #[test]
    fn bin_indices_and_partition_test_are_the_saturating_conversion() {
        let special =
            [f32::NAN, -f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 0.0, -1e-30, 1e-30, 16.0, 15.999999];
        let hashes = (0..20_000u64).map(crate::test_rng::mix64);
        let values: Vec<f32> = special
            .into_iter()
            .chain(hashes.clone().map(|h| (h >> 40) as f32 / (1u64 << 24) as f32 * 20.0 - 2.0))
            .chain(hashes.map(|h| f32::from_bits(h as u32)))
            .collect();
        for nb in [1usize, 2, 8, 16, 32] {
            let last = (nb - 1) as f32;
            let want = |x: f32| (x as usize).min(nb - 1);
            for w in values.windows(3) {
                let got = bin_indices(Vec3A::new(w[0], w[1], w[2]), last);
                assert_eq!(got, [want(w[0]), want(w[1]), want(w[2])], "{w:?}, {nb} bins");
                for bin in 1..nb {
                    assert_eq!(!(w[0] >= bin as f32), want(w[0]) < bin, "{} against bin {bin} of {nb}", w[0]);
                }
            }
        }
    }

    /// The bin-free choice for small ranges is the sweep's, cost, axis and bin, on ranges with
    /// empty bins, shared bins, equal costs and flat axes.
    #[test]
    fn small_ranges_choose_the_sweeps_split() {
        let mut sweep = Sweep::default();
        let mut checked = 0;
        for seed in 0..4000u64 {
            let h = crate::test_rng::mix64(seed);
            let n = 2 + (h % (SMALL as u64 - 1)) as usize;
            let grid = [1.0, 4.0, 1e3][(h >> 8) as usize % 3];
            let flat = (h >> 12) % 4;
            let refs: Vec<PrimRef> = (0..n as u64)
                .map(|i| {
                    let g = crate::test_rng::mix64(h ^ i.wrapping_mul(0x9e37));
                    let c = |k: u32| ((g >> (k * 10)) & 1023) as f32 % grid;
                    let mut p = glam::Vec3::new(c(0), c(1), c(2));
                    if flat != 0 {
                        p[flat as usize - 1] = 0.5;
                    }
                    let size = glam::Vec3::splat(((g >> 40) & 7) as f32 * 0.25);
                    PrimRef::new(Aabb::new(p, p + size), i as u32)
                })
                .collect();
            for bins in [1, 8, 16, 32, 64] {
                let bn = Binning::new(bins, &Bounds::of(&refs).centroids);
                let mut all = bn.empty();
                bn.add(&refs, &mut all, &mut Vec::new());
                let cost = |c: u32| (c as f32 / 8.0).ceil() * 2.0;
                let want = sweep.best(&bn, &all, cost);
                let got = best_small(&bn, &refs, cost);
                assert_eq!(want.map(|(c, a, b)| (c.to_bits(), a, b)), got.map(|(c, a, b)| (c.to_bits(), a, b)));
                checked += want.is_some() as u32;
            }
        }
        assert!(checked > 10_000);
    }

    /// Binning in parallel chunks gives the bins of one sequential pass.
    #[test]
    fn chunked_bins_equal_one_pass() {
        let refs: Vec<PrimRef> = (0..50_000u32)
            .map(|i| {
                let h = crate::test_rng::mix64(i as u64);
                let p = glam::Vec3::new((h & 0xffff) as f32, ((h >> 16) & 0xffff) as f32, (h >> 48) as f32) * 1e-3;
                PrimRef::new(Aabb::new(p, p + glam::Vec3::splat(((h >> 32) & 0xff) as f32 * 1e-3)), i)
            })
            .collect();
        let b = Bounds::of(&refs);
        assert_eq!(b, Bounds::of_par(&refs));
        let binning = Binning::new(16, &b.centroids);
        let mut one = binning.empty();
        binning.add(&refs, &mut one, &mut Vec::new());
        let par = binning.bins_par(&refs);
        for (x, y) in one.iter().zip(&par) {
            assert_eq!((x.bounds, x.count), (y.bounds, y.count));
        }
    }
}
