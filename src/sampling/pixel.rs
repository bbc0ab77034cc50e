//! Camera rays from the pixels' N×N sample grids (jittered by default, see [`SamplePattern`]):
//! one ray at a time in precision R, or 8 pixels' rays at once; through the eye (a pinhole) or
//! from a point of the lens (depth of field, [`lens`](super::lens)).

use crate::sampling::lens::{lens_disk, lens_disks8};
use crate::sampling::{SampleKey, SamplePattern, mix64};
use crate::scene::{CameraFrame, LensFrame};
use octoray_intersect::geometry::{Ray, Real, RealVec3, Vec3x8};
use octoray_intersect::simd::f32x8;

/// Camera ray (and its sampling key) of AA sample `s` (of an `aa`×`aa` grid) of pixel (x, y)
/// in an image `width` pixels wide: the one definition both engines use, so their camera rays
/// are the same bits.
/// In precision R: the jitter and the lens point are made in f32 (both precisions sample the
/// same positions), the pixel position, lens point and direction in R. With one sample a pixel
/// (aa = 1) the lens is sampled at its centre: the pinhole's ray.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn camera_ray<R: Real>(
    frame: &CameraFrame,
    seed: u64,
    width: u32,
    x: u32,
    y: u32,
    s: u32,
    aa: u32,
    pattern: SamplePattern,
) -> (Ray<R>, SampleKey) {
    let key = SampleKey::camera(seed, y * width + x, s);
    if let Some(lens) = frame.lens.as_ref().filter(|_| aa > 1) {
        return (lens_ray(frame, lens, key, x, y, aa, pattern), key);
    }
    let off = pattern.point(s, aa, key.uniform2(0));
    let dir = frame.direction_in(R::from_u32(x) + R::from_f32(off.x), R::from_u32(y) + R::from_f32(off.y)).normalize();
    (Ray::up_to(R::V3::from_vec3(frame.eye), dir, R::INFINITY), key)
}

/// The thin lens's camera ray of sample `key` of pixel (x, y): from the lens point toward where
/// the pinhole ray through the jittered image position meets the plane of focus.
#[inline]
fn lens_ray<R: Real>(
    frame: &CameraFrame,
    lens: &LensFrame,
    key: SampleKey,
    x: u32,
    y: u32,
    aa: u32,
    pattern: SamplePattern,
) -> Ray<R> {
    let v = R::V3::from_vec3;
    let prefix = key.prefix();
    let off = pattern.point(key.sample, aa, key.uniform2_after(prefix, 0));
    let d = frame.direction_in(R::from_u32(x) + R::from_f32(off.x), R::from_u32(y) + R::from_f32(off.y));
    let disk = lens_disk(key, prefix, aa, pattern);
    let eye = v(frame.eye);
    let focus = eye + d * R::from_f32(lens.focus);
    let origin = eye + (v(lens.u) * R::from_f32(disk.x) + v(lens.v) * R::from_f32(disk.y));
    Ray::up_to(origin, (focus - origin).normalize(), R::INFINITY)
}

/// The directions and keys of 8 camera rays (throughput and split 1), and their origins when
/// they leave the lens (None: the eye).
#[derive(Debug, Clone, Copy)]
pub struct CameraRays8 {
    pub dir: Vec3x8,
    pub origin: Option<Vec3x8>,
    pub keys: [SampleKey; 8],
}

/// [`camera_ray`] (in f32) for AA sample `s` of the 8 pixels `(xs[i], ys[i])` at once: the
/// keys and jitter per lane, the pixel position, direction and normalisation 8 lanes wide, in
/// the scalar code's operation order (IEEE +, −, ×, ÷ and √ round the same in every lane), so
/// each lane's direction has the bits of the scalar ray's (tested in tests/engine_equality.rs).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn camera_rays8(
    frame: &CameraFrame,
    seed: u64,
    width: u32,
    xs: &[u32; 8],
    ys: &[u32; 8],
    s: u32,
    aa: u32,
    pattern: SamplePattern,
) -> CameraRays8 {
    let keys: [SampleKey; 8] = std::array::from_fn(|i| SampleKey::camera(seed, ys[i] * width + xs[i], s));
    // The keys' numbers 8 at once (prefix_of, then uniform2_after of dimension 0), and the
    // sub-sample's cell of the pattern, which the 8 lanes share.
    let seed_hash = mix64(seed);
    let pixels = keys.map(|k| k.pixel);
    let prefixes = SampleKey::prefix_of8(seed_hash, pixels, s);
    let xi = SampleKey::uniform2x8_of(prefixes, keys.map(|k| k.path), 0);
    let (off_x, off_y) = pattern.points8([s % aa; 8], [s / aa; 8], aa, xi);
    let f = |a: &[u32; 8]| f32x8::from(a.map(|v| v as f32));
    let (px, py) = (f(xs) + off_x, f(ys) + off_y);
    // CameraFrame::direction_in, then glam's normalize: d · (1 / √((x·x + y·y) + z·z)).
    let (one, two) = (f32x8::splat(1.0), f32x8::splat(2.0));
    let sx = two * px / f32x8::splat(frame.width as f32) - one;
    let sy = one - two * py / f32x8::splat(frame.height as f32);
    let d = Vec3x8::splat(frame.forward) + Vec3x8::splat(frame.right).scale(sx) + Vec3x8::splat(frame.up).scale(sy);
    let Some(lens) = frame.lens.as_ref().filter(|_| aa > 1) else {
        let dir = d.scale(one / d.dot(d).sqrt());
        return CameraRays8 { dir, origin: None, keys };
    };
    // lens_ray's lens point, focus point and direction, 8 lanes wide.
    let (dx, dy) = lens_disks8(seed_hash, pixels, prefixes, s, aa, pattern);
    let eye = Vec3x8::splat(frame.eye);
    let focus = eye + d.scale(f32x8::splat(lens.focus));
    let origin = eye + (Vec3x8::splat(lens.u).scale(dx) + Vec3x8::splat(lens.v).scale(dy));
    let to = focus - origin;
    CameraRays8 { dir: to.scale(one / to.dot(to).sqrt()), origin: Some(origin), keys }
}
