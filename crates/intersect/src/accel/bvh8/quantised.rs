//! The 8-wide node with its child boxes quantised: each plane a byte, relative to the node's
//! own box (128 bytes, two cache lines, against the exact node's 224), and the view the
//! traversals read either kind of node through.
//!
//! A plane `q` of axis a decodes as `origin[a] + f32(q) · scale[a]`, one rounded product and
//! one rounded sum, the same operations in the 8-wide decode and in the one-child decode, so
//! both give the same floats. The encoding is conservative in those floats: a child's low
//! plane decodes at or below its exact value and its high plane at or above (each byte is
//! chosen by trying the decode itself), so the decoded box contains the exact one and the slab
//! test, unchanged, can only accept more: no hit is lost, and every leaf the exact tree would
//! visit is visited. A node whose box is not finite in every coordinate (or whose extent
//! overflows f32) is kept exact ([`Bvh8QNode::exact`]).

use super::node::{Bvh8Node, EMPTY};
use crate::simd::f32x8;

/// No exact node: the node's boxes are its bytes.
pub(crate) const QUANTISED: u32 = u32::MAX;

/// Child boxes as bytes relative to the node's box, and the child references.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub struct Bvh8QNode {
    pub child: [u32; 8],
    /// The node box's low corner, and the step of one byte, per axis.
    pub origin: [f32; 3],
    pub scale: [f32; 3],
    /// `lo[axis][child]`, `hi[axis][child]`: the planes' bytes.
    pub lo: [[u8; 8]; 3],
    pub hi: [[u8; 8]; 3],
    /// `QUANTISED`, or the index of this node's exact form in `Bvh8::nodes` (a node whose box
    /// the bytes cannot span).
    pub exact: u32,
}

impl Bvh8QNode {
    /// The entry of a node kept exact: its `exact` is set, the rest is never read.
    pub(crate) const STAND_IN: Bvh8QNode = Bvh8QNode {
        child: [EMPTY; 8],
        origin: [0.0; 3],
        scale: [0.0; 3],
        lo: [[0; 8]; 3],
        hi: [[0; 8]; 3],
        exact: QUANTISED,
    };
}

/// One plane from its byte: the decode every traversal runs (the product, then the sum: the
/// order of the 8-wide decode's operations).
#[inline(always)]
pub(crate) fn decode(origin: f32, scale: f32, q: u8) -> f32 {
    q as f32 * scale + origin
}

/// The quantised form of `n`, or None where its box cannot be spanned by bytes (a coordinate
/// not finite, or an extent beyond f32). `exact` is stored in the node as given.
pub(crate) fn quantise(n: &Bvh8Node) -> Option<Bvh8QNode> {
    let (slots, count) =
        n.child.iter().enumerate().filter(|c| *c.1 != EMPTY).fold(([0usize; 8], 0), |(mut s, k), (i, _)| {
            s[k] = i;
            (s, k + 1)
        });
    let used = &slots[..count];
    let mut q = Bvh8QNode {
        child: n.child,
        origin: [0.0; 3],
        scale: [0.0; 3],
        lo: [[0; 8]; 3],
        hi: [[0; 8]; 3],
        exact: QUANTISED,
    };
    for a in 0..3 {
        let lo = used.iter().map(|&i| n.lo[a][i]).fold(f32::INFINITY, f32::min);
        let hi = used.iter().map(|&i| n.hi[a][i]).fold(f32::NEG_INFINITY, f32::max);
        let all_finite = used.iter().all(|&i| n.lo[a][i].is_finite() && n.hi[a][i].is_finite());
        if !all_finite || !(lo <= hi) || !(hi - lo).is_finite() {
            return None;
        }
        // The smallest step at which byte 255 reaches the box's high plane.
        let mut scale = (hi - lo) / 255.0;
        while decode(lo, scale, 255) < hi {
            scale = scale.next_up();
        }
        if !scale.is_finite() {
            return None;
        }
        (q.origin[a], q.scale[a]) = (lo, scale);
        for &i in used {
            q.lo[a][i] = byte_at_or_below(lo, scale, n.lo[a][i]);
            q.hi[a][i] = byte_at_or_above(lo, scale, n.hi[a][i]);
        }
    }
    Some(q)
}

/// The byte estimate of `x`, `(x − origin) / scale` in f64, clamped to 0..=255.
fn estimate(origin: f32, scale: f32, x: f32) -> f64 {
    if scale > 0.0 { ((x as f64 - origin as f64) / scale as f64).clamp(0.0, 255.0) } else { 0.0 }
}

/// The largest byte whose plane decodes at or below `x` (≥ `origin`: byte 0 decodes to it).
fn byte_at_or_below(origin: f32, scale: f32, x: f32) -> u8 {
    let mut q = estimate(origin, scale, x).floor() as u8;
    while q > 0 && decode(origin, scale, q) > x {
        q -= 1;
    }
    while q < 255 && decode(origin, scale, q + 1) <= x {
        q += 1;
    }
    q
}

/// The smallest byte whose plane decodes at or above `x` (≤ the high plane: byte 255 reaches
/// it by the choice of the scale).
fn byte_at_or_above(origin: f32, scale: f32, x: f32) -> u8 {
    let mut q = estimate(origin, scale, x).ceil() as u8;
    while q < 255 && decode(origin, scale, q) < x {
        q += 1;
    }
    while q > 0 && decode(origin, scale, q - 1) >= x {
        q -= 1;
    }
    q
}

impl Bvh8QNode {
    /// The 8 children's planes of `axis`, decoded.
    #[inline(always)]
    fn planes(&self, bytes: &[[u8; 8]; 3], axis: usize) -> f32x8 {
        bytes_as_floats(&bytes[axis]) * f32x8::splat(self.scale[axis]) + f32x8::splat(self.origin[axis])
    }
}

/// 8 bytes as 8 floats (exact: 0 to 255).
#[inline(always)]
fn bytes_as_floats(b: &[u8; 8]) -> f32x8 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: runs only in code compiled for AVX2, after `isa::require` (`simd::isa`); the load reads the 8 bytes of `b`.
        let v = unsafe { _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(b.as_ptr() as *const __m128i))) };
        f32x8::from(bytemuck::cast::<__m256, [f32; 8]>(v))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        f32x8::from(b.map(f32::from))
    }
}

/// A node's child planes, `lo[axis][child]` and `hi[axis][child]`: stored, or decoded.
pub(crate) enum Planes<'a> {
    Stored(&'a [[f32; 8]; 3], &'a [[f32; 8]; 3]),
    Decoded([[f32; 8]; 3], [[f32; 8]; 3]),
}

impl Planes<'_> {
    #[inline(always)]
    pub fn lo(&self) -> &[[f32; 8]; 3] {
        match self {
            Planes::Stored(lo, _) => lo,
            Planes::Decoded(lo, _) => lo,
        }
    }
    #[inline(always)]
    pub fn hi(&self) -> &[[f32; 8]; 3] {
        match self {
            Planes::Stored(_, hi) => hi,
            Planes::Decoded(_, hi) => hi,
        }
    }
    /// The 8 boxes as vectors.
    #[inline(always)]
    pub fn boxes(&self) -> ([f32x8; 3], [f32x8; 3]) {
        (self.lo().map(f32x8::from), self.hi().map(f32x8::from))
    }
}

/// A node as the traversals read it: exact, or quantised (decoded when read).
#[derive(Clone, Copy)]
pub(crate) enum NodeRef<'a> {
    Exact(&'a Bvh8Node),
    Quantised(&'a Bvh8QNode),
}

impl<'a> NodeRef<'a> {
    /// The child references (`EMPTY` for empty slots, which follow the used ones).
    #[inline(always)]
    pub fn children(self) -> &'a [u32; 8] {
        match self {
            NodeRef::Exact(n) => &n.child,
            NodeRef::Quantised(n) => &n.child,
        }
    }

    /// Bit i set: slot i holds a child.
    #[inline(always)]
    pub fn occupied(self) -> u32 {
        use crate::simd::u32x8;
        !u32x8::from(*self.children()).simd_eq(u32x8::splat(EMPTY)).to_bitmask() & 0xff
    }

    /// The 8 child boxes' low and high planes, per axis.
    #[inline(always)]
    pub fn boxes(self) -> ([f32x8; 3], [f32x8; 3]) {
        match self {
            NodeRef::Exact(n) => (n.lo.map(f32x8::from), n.hi.map(f32x8::from)),
            NodeRef::Quantised(n) => {
                (std::array::from_fn(|a| n.planes(&n.lo, a)), std::array::from_fn(|a| n.planes(&n.hi, a)))
            }
        }
    }

    /// The child boxes' planes as arrays: the exact node's own, or the quantised node's decoded
    /// once (for traversals that read the children one at a time).
    #[inline(always)]
    pub fn planes(self) -> Planes<'a> {
        match self {
            NodeRef::Exact(n) => Planes::Stored(&n.lo, &n.hi),
            NodeRef::Quantised(_) => {
                let (lo, hi) = self.boxes();
                Planes::Decoded(lo.map(|v| v.to_array()), hi.map(|v| v.to_array()))
            }
        }
    }

    /// Child `i`'s low and high planes, decoded one at a time (the reference the tests hold
    /// [`boxes`](Self::boxes) and [`planes`](Self::planes) to, bit for bit).
    #[cfg(test)]
    pub fn child_box(self, i: usize) -> ([f32; 3], [f32; 3]) {
        match self {
            NodeRef::Exact(n) => (std::array::from_fn(|a| n.lo[a][i]), std::array::from_fn(|a| n.hi[a][i])),
            NodeRef::Quantised(n) => (
                std::array::from_fn(|a| decode(n.origin[a], n.scale[a], n.lo[a][i])),
                std::array::from_fn(|a| decode(n.origin[a], n.scale[a], n.hi[a][i])),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::traversal1::{RaySlabs, slab_test8};
    use super::*;
    use crate::geometry::Ray;
    use glam::Vec3;
    use proptest::prelude::*;

    /// A coordinate of one of the hard kinds: ordinary, huge, tiny, or exactly zero.
    fn coord() -> impl Strategy<Value = f32> {
        prop_oneof![
            4 => -10.0f32..10.0,
            1 => -3e37f32..3e37,
            1 => -1e-30f32..1e-30,
            1 => Just(0.0f32),
            1 => (-2i32..=2).prop_map(|k| k as f32 * 1e5 + 0.25),
        ]
    }

    /// A child box: any two corners, flat in some axes, tiny or huge.
    fn child_box() -> impl Strategy<Value = ([f32; 3], [f32; 3])> {
        (
            prop::array::uniform3(coord()),
            prop::array::uniform3(prop_oneof![
            2 => Just(0.0f32), 4 => 0.0f32..4.0, 1 => 0.0f32..1e-20, 1 => 0.0f32..1e36]),
        )
            .prop_map(|(lo, size)| (lo, std::array::from_fn(|a| lo[a] + size[a])))
    }

    fn node(boxes: &[([f32; 3], [f32; 3])]) -> Bvh8Node {
        let mut n = Bvh8Node { lo: [[f32::INFINITY; 8]; 3], hi: [[f32::INFINITY; 8]; 3], child: [EMPTY; 8] };
        for (i, (lo, hi)) in boxes.iter().enumerate() {
            for a in 0..3 {
                (n.lo[a][i], n.hi[a][i]) = (lo[a], hi[a]);
            }
            n.child[i] = i as u32;
        }
        n
    }

    /// Rays at the boxes: from anywhere, aimed at a corner or a face's inside, some lying in a
    /// face plane (a zero direction component, origin on the plane: the NaN slabs).
    fn rays(boxes: &[([f32; 3], [f32; 3])], seeds: &[u64]) -> Vec<Ray> {
        let mut rng = crate::test_rng::TestRng::new(seeds[0]);
        let mut out = Vec::new();
        for &s in seeds {
            let (lo, hi) = boxes[s as usize % boxes.len()];
            let (lo, hi) = (Vec3::from(lo), Vec3::from(hi));
            let target = lo + (hi - lo) * Vec3::new(rng.range(0.0, 1.0), rng.range(0.0, 1.0), rng.range(0.0, 1.0));
            let corner = if rng.chance(0.5) { lo } else { hi };
            let origin = target + rng.vec3(-1.0, 1.0) * (hi - lo).max_element().max(1.0) * 3.0;
            let aim = if rng.chance(0.3) { corner } else { target };
            let mut ray = Ray { origin, dir: aim - origin, tmin: 0.0, tmax: f32::INFINITY };
            if rng.chance(0.3) {
                // In the plane of a face: no motion across that axis, origin on the plane.
                let a = rng.below(3) as usize;
                ray.dir[a] = 0.0;
                ray.origin[a] = if rng.chance(0.5) { lo[a] } else { hi[a] };
            }
            if ray.dir.length_squared() > 0.0 && ray.dir.is_finite() && ray.origin.is_finite() {
                out.push(ray);
            }
        }
        out
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]
        /// Quantised boxes contain the exact ones, so the traversals' slab test, unchanged,
        /// never rejects a child the exact boxes let a ray enter (guarded and octant forms);
        /// one child's decode is lane i of the 8-wide decode, bit for bit.
        #[test]
        fn quantised_boxes_never_reject_what_exact_boxes_accept(
            boxes in prop::collection::vec(child_box(), 2..=8),
            seeds in prop::collection::vec(any::<u64>(), 1..24),
        ) {
            let n = node(&boxes);
            let Some(q) = quantise(&n) else {
                // Only boxes the bytes cannot span stay exact.
                let spans = (0..3).all(|a| boxes.iter().all(|b| b.0[a].is_finite() && b.1[a].is_finite()));
                let extent_ok = (0..3).all(|a| {
                    let lo = boxes.iter().map(|b| b.0[a]).fold(f32::INFINITY, f32::min);
                    let hi = boxes.iter().map(|b| b.1[a]).fold(f32::NEG_INFINITY, f32::max);
                    (hi - lo).is_finite() && (decode(lo, f32::MAX, 255) >= hi)
                });
                prop_assert!(!(spans && extent_ok), "a finite node was not quantised: {boxes:?}");
                return Ok(());
            };
            let (qlo, qhi) = NodeRef::Quantised(&q).boxes();
            let planes = NodeRef::Quantised(&q).planes();
            for (i, (lo, hi)) in boxes.iter().enumerate() {
                let (dlo, dhi) = NodeRef::Quantised(&q).child_box(i);
                for a in 0..3 {
                    prop_assert!(dlo[a] <= lo[a] && dhi[a] >= hi[a], "child {i} axis {a}: {dlo:?}..{dhi:?} ⊉ {lo:?}..{hi:?}");
                    prop_assert_eq!(dlo[a].to_bits(), qlo[a].as_array()[i].to_bits());
                    prop_assert_eq!(dhi[a].to_bits(), qhi[a].as_array()[i].to_bits());
                    prop_assert_eq!(dlo[a].to_bits(), planes.lo()[a][i].to_bits());
                    prop_assert_eq!(dhi[a].to_bits(), planes.hi()[a][i].to_bits());
                }
            }
            let exact = NodeRef::Exact(&n).boxes();
            for ray in rays(&boxes, &seeds) {
                let slabs = RaySlabs::new(&ray);
                let used = (1u32 << boxes.len()) - 1;
                for tmax in [ray.tmax, 1.0, 1e-3] {
                    let want = slab_test8::<true>(&slabs, exact, tmax).1 & used;
                    let got = slab_test8::<true>(&slabs, (qlo, qhi), tmax).1;
                    prop_assert_eq!(want & !got, 0, "guarded test: {:?}", ray);
                    if (Vec3::ONE / ray.dir).is_finite() {
                        let want = slab_test8::<false>(&slabs, exact, tmax).1 & used;
                        let got = slab_test8::<false>(&slabs, (qlo, qhi), tmax).1;
                        prop_assert_eq!(want & !got, 0, "octant test: {:?}", ray);
                    }
                }
            }
        }
    }

    /// A node wider than f32 or with an infinite plane stays exact; a flat one decodes exactly.
    #[test]
    fn unspannable_nodes_stay_exact_and_flat_ones_decode_exactly() {
        let wide = node(&[([-3e38, 0.0, 0.0], [0.0, 1.0, 1.0]), ([0.0, 0.0, 0.0], [3e38, 1.0, 1.0])]);
        assert!(quantise(&wide).is_none());
        let infinite = node(&[([f32::NEG_INFINITY, 0.0, 0.0], [0.0, 1.0, 1.0]), ([0.0; 3], [1.0; 3])]);
        assert!(quantise(&infinite).is_none());
        let flat = node(&[([1.5, 2.0, -3.0], [1.5, 2.0, -3.0]), ([1.5, 2.0, -3.0], [1.5, 2.0, -3.0])]);
        let q = quantise(&flat).expect("finite");
        assert_eq!(NodeRef::Quantised(&q).child_box(1), ([1.5, 2.0, -3.0], [1.5, 2.0, -3.0]));
    }
}
