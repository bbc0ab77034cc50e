//! No NaN or infinity ever reaches the framebuffer, in either engine, with either triangle
//! test: random scenes of every effect (testutil::random_scene) plus degenerate pieces put in
//! behind the scene builder's back (zero-area, needle and coincident triangles, zero-radius and
//! tiny spheres, zero-length vertex normals), seen by random and by axis-parallel cameras
//! (primary rays with zero direction components: infinite reciprocals). Every pixel is finite
//! and the renderer's count of non-finite samples (which it drops, and reports in the summary
//! and `--stats`) is 0.

use crate::testutil::{SceneRng, random_scene};
use glam::Vec3;
use octoray::scene::{Camera, Lens, NO_INDEX, Scene, Triangle};
use octoray::{Engine, RenderOptions, render};
use octoray_intersect::kernels::TriangleTest;
use proptest::prelude::*;

/// Adds degenerate geometry to `scene` directly (the builder would drop the zero-area pieces).
fn add_degenerate_pieces(scene: &mut Scene, r: &mut SceneRng) {
    let m = r.below(scene.materials.len() as u32);
    let tri = |scene: &mut Scene, p: [Vec3; 3], normals: Option<[Vec3; 3]>| {
        let v = &mut scene.vertices;
        let base = v.positions.len() as u32;
        v.positions.extend(p);
        let n = match normals {
            Some(ns) => {
                let nb = v.normals.len() as u32;
                v.normals.extend(ns);
                [nb, nb + 1, nb + 2]
            }
            None => [NO_INDEX; 3],
        };
        scene.triangles.push(Triangle { p: [base, base + 1, base + 2], n, uv: [NO_INDEX; 3], material: m });
    };
    let a = r.vec3(-2.0, 2.0) + Vec3::Y;
    let e = r.vec3(-1.0, 1.0);
    tri(scene, [a; 3], None); // a point
    tri(scene, [a, a + e, a + e * 2.0], None); // collinear
    tri(scene, [a, a + e, a + e], Some([Vec3::ZERO; 3])); // repeated corner, zero normals
    tri(scene, [a, a + Vec3::X * 3.0, a + Vec3::X * 3.0 + Vec3::Y * 1e-6], None); // needle
    // A triangle with zero-length and cancelling vertex normals, and an exact duplicate (equal
    // t: either may win).
    let p = [a, a + Vec3::X, a + Vec3::Z];
    tri(scene, p, Some([Vec3::ZERO, Vec3::Y, -Vec3::Y]));
    tri(scene, p, Some([Vec3::ZERO, Vec3::Y, -Vec3::Y]));
    let s = scene.spheres.first().map_or(0, |s| s.material);
    for radius in [0.0, 1e-20, 1e-6] {
        scene.spheres.push(octoray::scene::Sphere { center: r.vec3(-2.0, 2.0) + Vec3::Y, radius, material: s });
    }
}

/// A camera looking exactly along an axis, with a frame of axis-aligned vectors.
fn axis_camera(axis: usize, sign: f32, width: u32, height: u32) -> Camera {
    let mut d = Vec3::ZERO;
    d[axis] = sign;
    let up = if axis == 1 { Vec3::Z } else { Vec3::Y };
    let look_at = Vec3::new(0.0, 1.0, 0.0);
    Camera { eye: look_at - d * 6.0, look_at, up, vfov_deg: 60.0, width, height, lens: Lens::PINHOLE }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn every_pixel_is_finite(seed in any::<u64>(), camera in 0usize..8, watertight in any::<bool>()) {
        let (w, h) = (12, 10);
        let mut scene = random_scene(seed, w, h);
        let mut r = SceneRng::new(seed ^ 0x5eed);
        add_degenerate_pieces(&mut scene, &mut r);
        if camera < 6 {
            scene.camera = axis_camera(camera / 2, if camera % 2 == 0 { 1.0 } else { -1.0 }, w, h);
        }
        let triangle_test = if watertight { TriangleTest::Watertight } else { TriangleTest::Moeller };
        for engine in [Engine::Packet, Engine::Scalar] {
            let opts = RenderOptions { engine, triangle_test, threads: Some(1), ..Default::default() };
            let out = render(&scene, &opts, &|_| {}).unwrap();
            prop_assert_eq!(out.stats.trace.nonfinite_samples, 0, "{:?}: non-finite samples", engine);
            prop_assert!(out.image.pixels.iter().all(|p| p.is_finite()), "{:?}: non-finite pixel", engine);
        }
        // (Not asserted here: packet == scalar. With the zero-radius and tiny spheres the two
        // engines can differ in the last bits of a few pixels, e.g. seed 8864481018412143860,
        // camera 2, Möller; tests/engine_equality.rs covers the scenes without them.)
    }
}
