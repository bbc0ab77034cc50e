//! The 8-wide node: its children's boxes as SoA lanes, and the child references.

use crate::accel::leaves::{Leaf, Leaves, NONE};

/// Child reference: an inner node index, or a leaf: `LEAF_BIT | kind | index`, where the kind
/// says what the index is (a triangle batch, a sphere batch, or for a leaf holding both an entry
/// of [`Leaves::mixed`]), so the common single-kind leaf costs no extra memory access.
/// `EMPTY` for no child.
pub(crate) const LEAF_BIT: u32 = 1 << 31;
pub(super) const SPHERES_ONLY: u32 = 1 << 30;
pub(super) const MIXED: u32 = 1 << 29;
pub(super) const INDEX: u32 = MIXED - 1;

/// The child reference of `leaf`; a leaf of both kinds names its entry of `leaves.mixed`
/// (which lists them in leaf order, so by increasing triangle batch).
pub(super) fn leaf_ref(leaf: Leaf, leaves: &Leaves) -> u32 {
    match (leaf.triangles != NONE, leaf.spheres != NONE) {
        (true, false) => LEAF_BIT | leaf.triangles,
        (false, true) => LEAF_BIT | SPHERES_ONLY | leaf.spheres,
        _ => {
            let i = leaves.mixed.binary_search_by_key(&leaf.triangles, |m| m.triangles);
            LEAF_BIT | MIXED | i.expect("every leaf of both kinds is in the mixed table") as u32
        }
    }
}

/// The batches a leaf reference names.
#[inline]
pub(crate) fn leaf_of(leaves: &Leaves, r: u32) -> Leaf {
    let i = r & INDEX;
    if r & MIXED != 0 {
        leaves.mixed[i as usize]
    } else if r & SPHERES_ONLY != 0 {
        Leaf { triangles: u32::MAX, spheres: i }
    } else {
        Leaf { triangles: i, spheres: u32::MAX }
    }
}
pub(crate) const EMPTY: u32 = u32::MAX;

/// An empty slot's planes: an inverted box, low at +inf and high at -inf, which the ordered
/// slab test of any ray with a finite reciprocal rejects (the entry is +inf, the exit -inf),
/// so the one-ray traversal needs no occupancy mask. (The order-free test would accept it:
/// the traversals that use it mask the empty slots.)
pub(crate) const EMPTY_LO: f32 = f32::INFINITY;
pub(crate) const EMPTY_HI: f32 = f32::NEG_INFINITY;

#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
pub struct Bvh8Node {
    /// Child boxes, SoA: `lo[axis][child]`, `hi[axis][child]`. Empty slots hold
    /// `EMPTY_LO` and `EMPTY_HI` (an inverted box no ray enters).
    pub lo: [[f32; 8]; 3],
    pub hi: [[f32; 8]; 3],
    pub child: [u32; 8],
}

impl Bvh8Node {
    /// Bit i set: slot i holds a child.
    #[inline(always)]
    pub fn occupied(&self) -> u32 {
        use crate::simd::u32x8;
        !u32x8::from(self.child).simd_eq(u32x8::splat(EMPTY)).to_bitmask() & 0xff
    }
}
