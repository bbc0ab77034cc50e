//! Motion blur against what a translation must do: a sphere moving by d while the shutter is
//! open smears over d (in pixels, from the camera's projection) at the place the motion puts
//! it, its shadow moves with it, and a shutter of zero length, or no motion, is the static
//! scene bit for bit; in both engines.

use crate::testutil::{add_floor, camera, material};
use glam::Vec3;
use octoray::scene::{Light, Material, Scene, SceneBuilder, Shutter};
use octoray::{Engine, RenderOptions, RenderOutput, render};

const ENGINES: [Engine; 2] = [Engine::Packet, Engine::Scalar];

fn run(scene: &Scene, engine: Engine) -> RenderOutput {
    render(scene, &RenderOptions { engine, ..Default::default() }, &|_| {}).unwrap()
}

const W: u32 = 128;
const H: u32 = 64;
/// The camera's distance to the plane z = 0 the spheres move in.
const Z: f32 = 10.0;

/// Pixels per world unit on the plane z = 0 (45° vertical field of view): a point (x, y, 0)
/// projects to image column W/2 + x·pixels_per_unit().
fn pixels_per_unit() -> f32 {
    H as f32 / (2.0 * Z * 22.5f32.to_radians().tan())
}

/// Ambient light only, on black: a pixel's value is the fraction of its samples that hit.
/// Camera at (0, 0, Z) looking at the origin, W×H pixels; a sphere of radius 0.3 at `center`
/// moving with `velocity` (zero: static) under `shutter`.
fn sphere_scene(aa: u32, center: Vec3, velocity: Vec3, shutter: Shutter) -> Scene {
    let mut b = SceneBuilder::new("<test>", camera(Vec3::new(0.0, 0.0, Z), Vec3::ZERO, W, H));
    b.scene_mut().background = Vec3::ZERO;
    b.scene_mut().ambient = Vec3::ONE;
    b.scene_mut().settings.aa = aa;
    b.scene_mut().motion.shutter = shutter;
    let white = b.add_material(Material { ambient: Vec3::ONE, diffuse: Vec3::ZERO, ..Material::default() });
    b.begin_motion(velocity);
    b.add_sphere(center, 0.3, white);
    b.end_motion();
    b.finish()
}

/// The two image columns (continuous, pixel centres at x + ½) where row `y` of a smear
/// crosses half its plateau, interpolated between pixels. A sphere whose row profile f is
/// symmetric about its centre, moving at constant speed by d ≥ its width, smears into
/// (1/d)∫ f over the motion: its plateau is ∫f / d, and it is at half of that exactly where
/// the centre was when the shutter opened and where it was when it closed.
fn half_plateau(out: &RenderOutput, y: u32) -> (f32, f32) {
    let row: Vec<f32> = (0..W).map(|x| out.image.pixels[(y * W + x) as usize].x).collect();
    let max = row.iter().copied().fold(0.0f32, f32::max);
    let mut high: Vec<f32> = row.iter().copied().filter(|&v| v > 0.5 * max).collect();
    high.sort_by(f32::total_cmp);
    let half = 0.5 * high[high.len() / 2];
    let first = (1..W as usize).find(|&x| row[x] >= half).expect("a rising edge");
    let last = (0..W as usize - 1).rev().find(|&x| row[x] >= half).expect("a falling edge");
    let left = first as f32 - 0.5 + (half - row[first - 1]) / (row[first] - row[first - 1]);
    let right = last as f32 + 0.5 + (row[last] - half) / (row[last] - row[last + 1]);
    (left, right)
}

#[test]
fn a_sphere_moving_by_d_smears_over_d_pixels_where_it_moves() {
    // 16×16 samples a pixel: 256 shutter strata.
    let shutter = Shutter { open: 0.0, close: 1.0 };
    let column = |x: f32| W as f32 / 2.0 + x * pixels_per_unit();
    for (x0, d) in [(-2.0f32, 3.0f32), (1.5, -1.5), (-0.5, 2.0)] {
        let moving = sphere_scene(16, Vec3::new(x0, 0.0, 0.0), Vec3::new(d, 0.0, 0.0), shutter);
        let d_px = d.abs() * pixels_per_unit();
        let (open, close) = (column(x0), column(x0 + d));
        for engine in ENGINES {
            for y in [H / 2 - 1, H / 2] {
                let (left, right) = half_plateau(&run(&moving, engine), y);
                println!(
                    "{engine:?} x0 {x0} d {d} row {y}: smear {left:.2}..{right:.2} ({:.2} px), centre from {open:.2} to {close:.2} ({d_px:.2} px)",
                    right - left
                );
                assert!(
                    ((right - left) - d_px).abs() <= 1.0,
                    "{engine:?}: smear of {} px, d is {d_px} px",
                    right - left
                );
                let (from, to) = if d > 0.0 { (open, close) } else { (close, open) };
                assert!(
                    (left - from).abs() <= 1.0 && (right - to).abs() <= 1.0,
                    "{engine:?}: smear over {left}..{right}, the centre moves over {from}..{to}"
                );
            }
        }
    }
}

#[test]
fn a_zero_length_shutter_or_no_motion_is_the_static_scene_bit_for_bit() {
    let c = Vec3::new(-0.5, 0.2, 0.0);
    for aa in [1, 3] {
        let still = sphere_scene(aa, c, Vec3::ZERO, Shutter::INSTANT);
        assert!(!still.motion.has_moving(), "a zero velocity is no motion");
        let instant = sphere_scene(aa, c, Vec3::new(2.0, 1.0, 0.5), Shutter::INSTANT);
        assert!(instant.motion.has_moving() && !instant.effects().motion_blur);
        let zero = sphere_scene(aa, c, Vec3::ZERO, Shutter { open: 0.0, close: 1.0 });
        for engine in ENGINES {
            let a = run(&still, engine);
            for other in [&instant, &zero] {
                let b = run(other, engine);
                assert_eq!(a.image.pixels, b.image.pixels, "{engine:?} aa {aa}");
                assert_eq!(a.stats.trace.rays, b.stats.trace.rays, "{engine:?} aa {aa}");
            }
        }
    }
}

/// A floor lit from straight above by a point light, a sphere of radius 0.5 floating over it
/// at `center` moving with `velocity`; camera above and in front, looking down at the floor.
fn shadow_scene(center: Vec3, velocity: Vec3, shutter: Shutter) -> Scene {
    let mut b = SceneBuilder::new("<test>", camera(Vec3::new(0.0, 6.0, 6.0), Vec3::ZERO, 64, 48));
    b.scene_mut().background = Vec3::ZERO;
    b.scene_mut().ambient = Vec3::ZERO;
    b.scene_mut().settings.aa = 6;
    b.scene_mut().motion.shutter = shutter;
    b.add_light(Light::Point { position: Vec3::new(0.0, 20.0, 0.0), color: Vec3::ONE });
    let floor = b.add_material(material(Vec3::splat(0.8)));
    add_floor(&mut b, 6.0, 0.0, floor);
    let ball = b.add_material(material(Vec3::new(0.2, 0.4, 0.9)));
    b.begin_motion(velocity);
    b.add_sphere(center, 0.5, ball);
    b.end_motion();
    b.finish()
}

#[test]
fn a_moving_spheres_shadow_moves_with_it() {
    let (p, v) = (Vec3::new(-1.5, 1.5, 0.0), Vec3::new(3.0, 0.0, 0.0));
    let at_start = shadow_scene(p, Vec3::ZERO, Shutter::INSTANT);
    let at_end = shadow_scene(p + v, Vec3::ZERO, Shutter::INSTANT);
    // A zero-length shutter at time 1: the moving sphere (and its shadow) where it is then.
    let frozen = shadow_scene(p, v, Shutter { open: 1.0, close: 1.0 });
    let blurred = shadow_scene(p, v, Shutter { open: 0.0, close: 1.0 });
    for engine in ENGINES {
        let (s, e) = (run(&at_start, engine).image.pixels, run(&at_end, engine).image.pixels);
        let (f, m) = (run(&frozen, engine).image.pixels, run(&blurred, engine).image.pixels);
        // The frozen image is the static one at p + v, up to the rounding of the moved rays.
        let differ = f.iter().zip(&e).filter(|(a, b)| (**a - **b).abs().max_element() > 1e-3).count();
        assert!(differ <= 2, "{engine:?}: {differ} pixels differ from the sphere at p + v");
        // Floor pixels in the shadow at the start only (lit at the end, the sphere over
        // neither): in the blur they are lit for part of the shutter.
        let lit = e.iter().map(|c| c.x).fold(0.0f32, f32::max);
        let start_shadow: Vec<usize> = (0..s.len())
            .filter(|&i| {
                s[i].x < 0.25 * lit && (e[i].x - s[i].x) > 0.5 * lit && (e[i] - f[i]).abs().max_element() < 1e-3
            })
            .collect();
        assert!(start_shadow.len() > 20, "{engine:?}: {} pixels in the shadow at the start", start_shadow.len());
        // A floor point at distance q behind the leading edge of the start's shadow is in the
        // shadow for the time the shadow takes to move by q: every such pixel is darker than
        // lit, and on average they are lit most of the time (the shadow, about a unit wide,
        // moves by 3 units).
        let mean = |img: &[Vec3]| start_shadow.iter().map(|&i| img[i].x).sum::<f32>() / start_shadow.len() as f32;
        let (ms, me, mm) = (mean(&s), mean(&e), mean(&m));
        println!("{engine:?}: {} pixels: shadowed {ms:.3}, lit {me:.3}, blurred {mm:.3}", start_shadow.len());
        assert!(start_shadow.iter().all(|&i| m[i].x <= e[i].x + 1e-4), "{engine:?}: a pixel brighter than lit");
        assert!(
            mm < me - 0.05 * (me - ms) && mm > ms + 0.5 * (me - ms),
            "{engine:?}: blurred {mm}, shadowed {ms}, lit {me}"
        );
    }
}
