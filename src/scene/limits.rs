//! The largest numbers a scene may hold where f32 arithmetic on them must not overflow.
//!
//! The intersection tests multiply three coordinate differences (the triangle tests' scaled
//! distance is a product of an edge function, itself a product of two differences, and a
//! third), and shading squares distances. Beyond about 2e12 from the ray's origin the product
//! overflows f32 and the primitive silently vanishes; squared lengths overflow beyond ~1e19.
//! [`MAX_COORDINATE`] keeps every such product two orders of magnitude below `f32::MAX`
//! between any two points of a scene. Every loader checks positions, vertices (after the mesh
//! transform), radii, the eye, `look_at` and `up` against it and reports a value beyond it as
//! an error at its line; [`SceneBuilder::finish`](super::SceneBuilder::finish) warns about any
//! that reached the scene some other way.

use glam::Vec3;

/// Largest magnitude of a coordinate or radius (docs/scene-format.md, "Numbers").
pub const MAX_COORDINATE: f32 = 1e11;

/// Largest width or height of an image in pixels: of a render, and of every image or partial
/// file octoray reads back.
pub const MAX_IMAGE_SIDE: u32 = 32768;

/// Why `value`, the number called `what`, is too large; None when it is not.
pub fn coordinate_error(what: impl std::fmt::Display, value: f32) -> Option<String> {
    (value.abs() > MAX_COORDINATE).then(|| {
        format!(
            "{what} is {value:e}, beyond the largest coordinate octoray can render (±1e11: the intersection \
             tests multiply three coordinates, which overflows 32-bit floats beyond that)"
        )
    })
}

/// The first component of `p` that is too large, as (index, message).
pub fn point_error(what: impl std::fmt::Display, p: Vec3) -> Option<(usize, String)> {
    let i = (0..3).find(|&i| p[i].abs() > MAX_COORDINATE)?;
    Some((i, coordinate_error(format_args!("{what}[{i}]"), p[i])?))
}

/// `v / |v|`, or zero where `v` has no direction (zero, or not finite). A vector whose squared
/// length overflows or underflows f32 (components beyond ~1e19 or below ~1e-19) is scaled by
/// its largest component first, so it keeps its direction instead of becoming zero.
pub fn unit_or_zero(v: Vec3) -> Vec3 {
    let len = v.length();
    if len > 0.0 && len.is_finite() {
        let n = v / len;
        if n.is_finite() {
            return n;
        }
    }
    let m = v.abs().max_element();
    if m > 0.0 && m.is_finite() {
        let w = v / m;
        return w / w.length();
    }
    Vec3::ZERO
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_or_zero_keeps_the_direction_of_huge_and_tiny_vectors() {
        for v in [Vec3::new(0.0, 1e30, 0.0), Vec3::new(3e-30, 4e-30, 0.0), Vec3::new(3e38, 2e38, 0.0)] {
            let n = unit_or_zero(v);
            assert!((n.length() - 1.0).abs() < 1e-6 && n.dot(v) > 0.0, "{v} -> {n}");
        }
        assert_eq!(unit_or_zero(Vec3::ZERO), Vec3::ZERO);
        assert_eq!(unit_or_zero(Vec3::new(f32::INFINITY, 0.0, 0.0)), Vec3::ZERO);
        // Ordinary vectors: exactly v / |v|.
        let v = Vec3::new(0.3, -0.4, 1.7);
        assert_eq!(unit_or_zero(v), v / v.length());
    }

    #[test]
    fn coordinates_beyond_the_bound_are_named() {
        assert!(coordinate_error("x", 1e11).is_none());
        assert!(coordinate_error("x", -1.5e11).unwrap().contains("x is -1.5e11"));
        assert_eq!(point_error("p", Vec3::new(0.0, 0.0, 2e19)).unwrap().0, 2);
    }
}
