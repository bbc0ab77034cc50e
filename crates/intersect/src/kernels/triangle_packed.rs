//! Up to 8 triangles packed for memory: a leaf's distinct corners stored once, each triangle
//! naming its three by a byte, unpacked into a [`Triangles8`] when a ray reaches the leaf.
//!
//! Neighbouring triangles of a mesh share corners: a leaf of 8 triangles has 7 to 12 distinct
//! ones, so it packs in about 24 bytes a triangle against the batch's 41 (the batch stores 3
//! corners a triangle and its unused lanes). Unpacking copies the corners' floats, so the batch
//! is bit for bit the one [`Triangles8::collect`] makes from the same triangles, and the
//! kernels, which only see batches, give the same hits.
//!
//! Layout, in 32-bit words from the leaf's offset:
//!
//! | words | what |
//! |---|---|
//! | 1 | header: triangles (bits 0–3), corners stored (bits 4–8), [`EDGES`] (bit 9) |
//! | n | the triangles' primitive ids |
//! | 6 | 3 × 8 bytes: corner k of triangle i is stored corner `idx[k][i]` |
//! | 3·m | the m stored corners' x, then y, then z coordinates |
//!
//! A Möller–Trumbore batch holds (v0, e1, e2) with e1 = v1 − v0 and e2 = v2 − v0 as rounded;
//! unpacking recomputes them from the corners with the same subtractions. Where a triangle's
//! given edges are not those differences (a set made in edge form), the leaf stores each
//! triangle's v0, e1 and e2 as its "corners" ([`EDGES`]), and unpacking copies them as they
//! are.
//!
//! The arena that holds the leaves ends with [`PAD`] spare words: unpacking loads the corner
//! columns 8 floats at a time, past a leaf's last corner.

#[cfg(target_arch = "x86_64")]
use super::LANES_BELOW;
use super::{TriangleTest, Triangles8};
use glam::Vec3;

/// Header bit: the corners are each triangle's (v0, e1, e2), copied as they are.
pub const EDGES: u32 = 1 << 9;
/// Spare words after the last leaf of an arena (see the module note).
pub const PAD: usize = 24;
/// Words before the corners: header, 8 ids at most, 6 index words.
const fn corners_at(n: usize) -> usize {
    1 + n + 6
}

/// What a leaf stores: its stored corners (distinct, or each triangle's v0, e1, e2) and, per
/// triangle, the index of each of its three.
struct Packing {
    corners: [Vec3; 24],
    m: usize,
    idx: [[u8; 8]; 3],
    n: usize,
    edges: bool,
}

impl Packing {
    /// `tris`: (id, corners, the vectors the batch would hold) of at most 8 triangles.
    fn new(tris: &[(u32, [Vec3; 3], [Vec3; 3])], test: TriangleTest) -> Self {
        assert!(!tris.is_empty() && tris.len() <= 8, "a packed leaf holds 1 to 8 triangles");
        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
        let mut p = Packing { corners: [Vec3::ZERO; 24], m: 0, idx: [[0; 8]; 3], n: tris.len(), edges: false };
        // Möller–Trumbore batches hold v0, e1, e2: packable as corners only if they are the
        // corners' differences, bit for bit.
        p.edges = test == TriangleTest::Moeller
            && tris.iter().any(|(_, [a, b, c], [v0, e1, e2])| {
                bits(*a) != bits(*v0) || bits(*b - *a) != bits(*e1) || bits(*c - *a) != bits(*e2)
            });
        for (i, (_, corners, vectors)) in tris.iter().enumerate() {
            let points = if p.edges { vectors } else { corners };
            for (k, &q) in points.iter().enumerate() {
                let found = p.corners[..p.m].iter().position(|&c| bits(c) == bits(q));
                let j = found.unwrap_or_else(|| {
                    p.corners[p.m] = q;
                    p.m += 1;
                    p.m - 1
                });
                p.idx[k][i] = j as u8;
            }
        }
        p
    }

    fn words(&self) -> usize {
        corners_at(self.n) + 3 * self.m
    }
}

/// Words the packed leaf of these triangles takes. `tris`: (id, corners, the vectors a batch of
/// `test` would hold: (v0, e1, e2) for Möller–Trumbore, the corners for the watertight test).
pub fn packed_words(tris: &[(u32, [Vec3; 3], [Vec3; 3])], test: TriangleTest) -> usize {
    Packing::new(tris, test).words()
}

/// Writes the packed leaf of `tris` (as [`packed_words`]) into `out`, which is exactly
/// [`packed_words`] long.
pub fn pack(tris: &[(u32, [Vec3; 3], [Vec3; 3])], test: TriangleTest, out: &mut [u32]) {
    let p = Packing::new(tris, test);
    assert_eq!(out.len(), p.words(), "a packed leaf's slice is its size");
    out[0] = p.n as u32 | (p.m as u32) << 4 | if p.edges { EDGES } else { 0 };
    for (o, t) in out[1..].iter_mut().zip(tris) {
        *o = t.0;
    }
    let idx = &mut out[1 + p.n..corners_at(p.n)];
    for (k, row) in p.idx.iter().enumerate() {
        idx[2 * k] = u32::from_le_bytes(row[..4].try_into().expect("4 bytes"));
        idx[2 * k + 1] = u32::from_le_bytes(row[4..].try_into().expect("4 bytes"));
    }
    let at = corners_at(p.n);
    for (j, c) in p.corners[..p.m].iter().enumerate() {
        for a in 0..3 {
            out[at + a * p.m + j] = c[a].to_bits();
        }
    }
}

/// The batch of the leaf packed at `words[off..]`, for `test`: what [`Triangles8::collect`]
/// makes of the same triangles, bit for bit.
#[inline(always)]
pub fn unpack(words: &[u32], off: usize, test: TriangleTest) -> Triangles8 {
    let head = words[off];
    let (n, m) = ((head & 15) as usize, ((head >> 4) & 31) as usize);
    // The ids and the first index words: 8 words, within the leaf (it has at least 11).
    let ids: &[u32; 8] = words[off + 1..off + 9].try_into().expect("8 words");
    let idx: &[u32; 6] = words[off + 1 + n..off + corners_at(n)].try_into().expect("6 words");
    let at = off + corners_at(n);
    // Each coordinate's column, read 8 floats at a time past its end (the arena's spare words).
    let columns = &words[at..at + 2 * m + PAD];
    let moeller = test == TriangleTest::Moeller && head & EDGES == 0;
    let (p0, p1, p2, prim) = unpack_columns(columns, m, idx, ids, n, moeller);
    Triangles8 { p0, p1, p2, primitive: prim, len: n as u32, test }
}

type Rows = [[f32; 8]; 3];

/// The batch's corner rows and ids: lane i of corner k, axis a, is column a's entry
/// `idx[k][i]`; lanes from `n` on are NaN (ids u32::MAX); with `moeller`, corners 1 and 2 become
/// the edges from corner 0.
#[inline(always)]
fn unpack_columns(
    columns: &[u32],
    m: usize,
    idx: &[u32; 6],
    ids: &[u32; 8],
    n: usize,
    moeller: bool,
) -> (Rows, Rows, Rows, [u32; 8]) {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: runs only in code compiled for AVX2, after `isa::require` (`simd::isa`); every load reads 8 floats within
        // `columns` (its length is 2·m + PAD, the largest offset read a·m + 16 + 8 with a ≤ 2),
        // `idx` or `ids`.
        unsafe { unpack_avx2(columns, m, idx, ids, n, moeller) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let byte = |k: usize, i: usize| (idx[2 * k + i / 4] >> (8 * (i % 4))) as u8 as usize;
        let mut rows = [[[0.0f32; 8]; 3]; 3];
        for (k, row) in rows.iter_mut().enumerate() {
            for a in 0..3 {
                for i in 0..8 {
                    row[a][i] = if i < n { f32::from_bits(columns[a * m + byte(k, i)]) } else { f32::NAN };
                }
            }
        }
        if moeller {
            for a in 0..3 {
                for i in 0..8 {
                    rows[1][a][i] -= rows[0][a][i];
                    rows[2][a][i] -= rows[0][a][i];
                }
            }
        }
        let prim = std::array::from_fn(|i| if i < n { ids[i] } else { u32::MAX });
        (rows[0], rows[1], rows[2], prim)
    }
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn unpack_avx2(
    columns: &[u32],
    m: usize,
    idx: &[u32; 6],
    ids: &[u32; 8],
    n: usize,
    moeller: bool,
) -> (Rows, Rows, Rows, [u32; 8]) {
    use std::arch::x86_64::*;
    // SAFETY (all below): see `unpack_columns`; a __m256 and a [f32; 8] or [u32; 8] have the
    // same size and every bit pattern is valid in each.
    unsafe {
        let keep = _mm256_loadu_ps(LANES_BELOW[n].as_array().as_ptr());
        let nan = _mm256_set1_ps(f32::NAN);
        let mut rows = [[nan; 3]; 3];
        for (k, row) in rows.iter_mut().enumerate() {
            let i = _mm256_cvtepu8_epi32(_mm_loadl_epi64(idx[2 * k..].as_ptr() as *const __m128i));
            // The corner's bit 3 picks the second group of 8, bit 4 the third.
            let (second, third) =
                (_mm256_castsi256_ps(_mm256_slli_epi32(i, 28)), _mm256_castsi256_ps(_mm256_slli_epi32(i, 27)));
            for (a, out) in row.iter_mut().enumerate() {
                let col = columns[a * m..].as_ptr() as *const f32;
                let mut v = _mm256_permutevar8x32_ps(_mm256_loadu_ps(col), i);
                if m > 8 {
                    v = _mm256_blendv_ps(v, _mm256_permutevar8x32_ps(_mm256_loadu_ps(col.add(8)), i), second);
                }
                if m > 16 {
                    v = _mm256_blendv_ps(v, _mm256_permutevar8x32_ps(_mm256_loadu_ps(col.add(16)), i), third);
                }
                *out = _mm256_blendv_ps(nan, v, keep);
            }
        }
        if moeller {
            let [v0, v1, v2] = &mut rows;
            for ((v0, v1), v2) in v0.iter().zip(v1.iter_mut()).zip(v2.iter_mut()) {
                *v1 = _mm256_sub_ps(*v1, *v0);
                *v2 = _mm256_sub_ps(*v2, *v0);
            }
        }
        let none = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
        let prim = _mm256_blendv_ps(none, _mm256_loadu_ps(ids.as_ptr() as *const f32), keep);
        let row = |r: [__m256; 3]| r.map(|v| std::mem::transmute::<__m256, [f32; 8]>(v));
        (row(rows[0]), row(rows[1]), row(rows[2]), std::mem::transmute::<__m256, [u32; 8]>(prim))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn batch_bits(b: &Triangles8) -> Vec<u32> {
        let mut v: Vec<u32> =
            [&b.p0, &b.p1, &b.p2].iter().flat_map(|p| p.iter().flatten().map(|x| x.to_bits())).collect();
        v.extend(b.primitive);
        v.push(b.len);
        v
    }

    /// Unpacking gives the batch `collect` makes, bit for bit (NaN lanes aside, which are NaN in
    /// both), for 1 to 8 triangles with 1 to 24 distinct corners, signed zeros, both tests, and
    /// edges that are not the corners' differences.
    #[test]
    fn unpacked_leaves_are_the_batches() {
        let mut rng = crate::test_rng::TestRng::new(3);
        let pool: Vec<Vec3> = (0..40).map(|_| rng.vec3(-3.0, 3.0)).chain([Vec3::ZERO, -Vec3::ZERO]).collect();
        for round in 0..4000 {
            let n = 1 + rng.below(8) as usize;
            let distinct = 1 + rng.below(pool.len() as u32);
            let tris: Vec<[Vec3; 3]> =
                (0..n).map(|_| std::array::from_fn(|_| pool[rng.below(distinct) as usize])).collect();
            for test in [TriangleTest::Moeller, TriangleTest::Watertight] {
                let given_edges = test == TriangleTest::Moeller && round % 5 == 0;
                let items: Vec<(u32, [Vec3; 3], [Vec3; 3])> = tris
                    .iter()
                    .enumerate()
                    .map(|(i, &[a, b, c])| {
                        let vectors = match test {
                            // Edges given, as a set in edge form: not always b − a.
                            TriangleTest::Moeller if given_edges => [a, (b - a) * 1.0000001, c - a],
                            TriangleTest::Moeller => [a, b - a, c - a],
                            TriangleTest::Watertight => [a, b, c],
                        };
                        (1000 + i as u32, [a, b, c], vectors)
                    })
                    .collect();
                let want = Triangles8::collect(test, items.iter().map(|t| (t.0, t.2)));
                let words = packed_words(&items, test);
                let mut arena = vec![7u32; 5 + words + PAD];
                pack(&items, test, &mut arena[5..5 + words]);
                let got = unpack(&arena, 5, test);
                assert_eq!(batch_bits(&got), batch_bits(&want), "{test:?}, {n} triangles: {tris:?}");
                assert!(words <= corners_at(n) + 3 * 3 * n);
            }
        }
    }
}
