//! Depth of field against the thin lens's closed forms: an out-of-focus point's image is a disk
//! the size of the circle of confusion, a surface at the focus distance is as sharp as through
//! a pinhole, and a lens of radius 0 (or one sample a pixel) is the pinhole, bit for bit.

use crate::testutil::{camera, showcase};
use glam::Vec3;
use octoray::scene::{Lens, Material, Scene, SceneBuilder};
use octoray::{Engine, RenderOptions, RenderOutput, render};

fn run(scene: &Scene, engine: Engine) -> RenderOutput {
    render(scene, &RenderOptions { engine, ..Default::default() }, &|_| {}).unwrap()
}

const W: u32 = 48;

/// A scene lit by ambient light only, on black: a surface of material `white` shows exactly
/// the fraction of a pixel's samples that hit it. Camera at the origin looking down −z,
/// 45° vertical field of view, W×W pixels.
fn ambient_scene(aa: u32, lens: Lens) -> (SceneBuilder, u32) {
    let mut cam = camera(Vec3::ZERO, Vec3::NEG_Z, W, W);
    cam.lens = lens;
    let mut b = SceneBuilder::new("<test>", cam);
    b.scene_mut().background = Vec3::ZERO;
    b.scene_mut().ambient = Vec3::ONE;
    b.scene_mut().settings.aa = aa;
    let white = b.add_material(Material { ambient: Vec3::ONE, diffuse: Vec3::ZERO, ..Material::default() });
    (b, white)
}

/// The size of one pixel on the image plane at distance 1 from the eye.
fn pixel_size() -> f32 {
    2.0 * 22.5f32.to_radians().tan() / W as f32
}

/// The extents (columns, rows) of the pixels any sample of which hit something.
fn lit_extents(out: &RenderOutput) -> (u32, u32) {
    let (mut x0, mut x1, mut y0, mut y1) = (u32::MAX, 0, u32::MAX, 0);
    for (i, p) in out.image.pixels.iter().enumerate() {
        if p.x > 0.0 {
            let (x, y) = (i as u32 % W, i as u32 / W);
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
    }
    assert!(x0 <= x1, "nothing lit");
    (x1 - x0 + 1, y1 - y0 + 1)
}

#[test]
fn an_out_of_focus_point_is_a_disk_the_size_of_the_circle_of_confusion() {
    // A sphere ~1.4 pixels across at depth z, out of focus (focus distance f): its image is the
    // pinhole image grown by the circle of confusion, of diameter 2·R·|1/f − 1/z| on the image
    // plane at distance 1. 48×48 samples a pixel leave no pixel of the disk without a hit.
    for (z, f, radius) in [(10.0f32, 5.0f32, 1.7f32), (3.0, 8.0, 0.6), (20.0, 4.0, 0.5)] {
        let sphere = |lens| {
            let (mut b, white) = ambient_scene(48, lens);
            b.add_sphere(Vec3::new(0.0, 0.0, -z), 0.12 * z / 10.0, white);
            b.finish()
        };
        let pinhole = lit_extents(&run(&sphere(Lens::PINHOLE), Engine::Packet));
        let blurred = lit_extents(&run(&sphere(Lens { radius, focus_distance: f }), Engine::Packet));
        let coc = 2.0 * radius * (1.0 / f - 1.0 / z).abs() / pixel_size();
        assert!(coc > 10.0, "a disk of {coc} pixels");
        for (axis, p, b) in [("width", pinhole.0, blurred.0), ("height", pinhole.1, blurred.1)] {
            let grown = b as f32 - p as f32;
            println!("z {z}, focus {f}, radius {radius}: {axis} grew by {grown} px, circle of confusion {coc:.2} px");
            assert!(
                (grown - coc).abs() <= 1.0,
                "z {z}, focus {f}, radius {radius}: the disk's {axis} grew by {grown} pixels, the circle of \
                 confusion is {coc}"
            );
        }
    }
}

/// Pixels of row `y` strictly between dark and white: the width of the edge.
fn edge_width(out: &RenderOutput, y: u32) -> usize {
    (0..W).filter(|&x| (0.01..0.99).contains(&out.image.pixels[(y * W + x) as usize].x)).count()
}

#[test]
fn a_surface_at_the_focus_distance_is_as_sharp_as_through_a_pinhole() {
    // A white square facing the camera at depth 5 whose right edge, x = 0.037, falls inside a
    // pixel: every row's edge as wide through a lens focused at 5 as through the pinhole, and
    // wider when the lens focuses elsewhere.
    let plane = |lens| {
        let (mut b, white) = ambient_scene(4, lens);
        let (x1, z) = (0.037, -5.0);
        let p = [Vec3::new(-9.0, -9.0, z), Vec3::new(x1, -9.0, z), Vec3::new(x1, 9.0, z), Vec3::new(-9.0, 9.0, z)];
        b.add_flat_triangle([p[0], p[1], p[2]], white);
        b.add_flat_triangle([p[0], p[2], p[3]], white);
        run(&b.finish(), Engine::Packet)
    };
    let pinhole = plane(Lens::PINHOLE);
    let focused = plane(Lens { radius: 0.5, focus_distance: 5.0 });
    let defocused = plane(Lens { radius: 0.5, focus_distance: 2.5 });
    for y in 0..W {
        let w = edge_width(&pinhole, y);
        assert!((1..=2).contains(&w), "row {y}: the pinhole's edge is {w} pixels wide");
        assert_eq!(edge_width(&focused, y), w, "row {y}: in focus, as sharp as the pinhole");
        assert!(edge_width(&defocused, y) > w + 4, "row {y}: out of focus, the edge blurs");
    }
}

#[test]
fn aperture_zero_and_one_sample_a_pixel_are_the_pinhole_bit_for_bit() {
    let base = showcase(40, 30);
    let with_lens = |lens, aa| {
        let mut s = base.clone();
        s.camera.lens = lens;
        s.settings.aa = aa;
        s
    };
    for engine in [Engine::Packet, Engine::Scalar] {
        for aa in [1, 3] {
            let pinhole = run(&with_lens(Lens::PINHOLE, aa), engine);
            let zero = run(&with_lens(Lens { radius: 0.0, focus_distance: 3.0 }, aa), engine);
            assert_eq!(zero.image.pixels, pinhole.image.pixels, "{engine:?} aa {aa}: radius 0");
            assert_eq!(zero.stats.trace, pinhole.stats.trace);
            assert_eq!(pinhole.stats.trace.lens_rays, 0);
        }
        let lens = Lens { radius: 0.3, focus_distance: 4.0 };
        let one = run(&with_lens(lens, 1), engine);
        assert_eq!(one.image.pixels, run(&with_lens(Lens::PINHOLE, 1), engine).image.pixels, "aa 1: the lens's centre");
        let three = run(&with_lens(lens, 3), engine);
        assert_eq!(three.stats.trace.lens_rays, three.stats.trace.rays.camera, "every camera ray leaves the lens");
        assert_ne!(three.image.pixels, run(&with_lens(Lens::PINHOLE, 3), engine).image.pixels);
    }
}
