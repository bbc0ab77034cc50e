//! End-to-end shading: small scenes made in code, rendered with `render::render`, against
//! closed-form answers or against equivalent scenes.

use crate::testutil::{add_floor, builder, material};
use glam::{Vec2, Vec3};
use octoray::scene::{Camera, Gloss, Lens, Light, Material, Scene, SceneBuilder, Texture, TextureMode};
use octoray::{Framebuffer, RenderOptions, RenderOutput, render};
use octoray_intersect::geometry::{Ray, offset_ray_origin};
use octoray_intersect::kernels::sphere::intersect_sphere;

fn run(scene: &Scene) -> RenderOutput {
    let out = render(scene, &RenderOptions { threads: Some(2), ..Default::default() }, &|_| {}).unwrap();
    assert_eq!(out.stats.trace.nonfinite_samples, 0);
    out
}

fn max_diff(a: &Framebuffer, b: &Framebuffer) -> f32 {
    assert_eq!((a.width, a.height), (b.width, b.height));
    a.pixels.iter().zip(&b.pixels).map(|(p, q)| (*p - *q).abs().max_element()).fold(0.0, f32::max)
}

/// A camera 5 above the origin looking straight down (image up = +z), over one large
/// triangle in the plane y = 0 that fills the view.
fn looking_down(size: u32, m: Material) -> SceneBuilder {
    let cam = Camera {
        eye: Vec3::new(0.0, 5.0, 0.0),
        look_at: Vec3::ZERO,
        up: Vec3::Z,
        vfov_deg: 45.0,
        width: size,
        height: size,
        lens: Lens::PINHOLE,
    };
    let mut b = SceneBuilder::new("<test>", cam);
    b.scene_mut().background = Vec3::new(0.3, 0.2, 0.1);
    let m = b.add_material(m);
    assert!(
        b.add_flat_triangle([Vec3::new(-20.0, 0.0, 20.0), Vec3::new(20.0, 0.0, 20.0), Vec3::new(0.0, 0.0, -20.0)], m)
    );
    b
}

fn diffuse_only(kd: Vec3) -> Material {
    Material { ambient: Vec3::ZERO, diffuse: kd, specular: Vec3::ZERO, ..Material::default() }
}

#[test]
fn diffuse_plane_under_a_point_light_is_kd_times_light_times_cos() {
    let kd = Vec3::splat(0.7);
    let light_pos = Vec3::new(0.0, 8.0, 0.0);
    let light = Vec3::new(0.9, 0.8, 0.6);
    let mut b = looking_down(9, diffuse_only(kd));
    b.add_light(Light::Point { position: light_pos, color: light });
    let scene = b.finish();
    let out = run(&scene);
    assert_eq!(out.stats.trace.camera_hits, 81);
    // The centre pixel sees the plane head-on, straight under the light: n·l = 1.
    let centre = out.image.get(4, 4);
    assert!((centre - kd * light).abs().max_element() <= 1e-5, "centre {centre} vs {}", kd * light);
    // Every other pixel: Kd·light·(n·l) with n·l from the geometry.
    let frame = scene.camera.frame();
    for y in 0..9 {
        for x in 0..9 {
            let d = frame.direction(x as f32 + 0.5, y as f32 + 0.5).normalize();
            let p = frame.eye + d * (-frame.eye.y / d.y);
            // The offset (a few 1e-7 here) moves n·l by less than the 1e-5 tolerance: no error bound.
            let so = offset_ray_origin(p, Vec3::ZERO, Vec3::Y);
            let ndotl = (light_pos - so).normalize().y;
            let want = kd * light * ndotl;
            let got = out.image.get(x, y);
            assert!((got - want).abs().max_element() <= 1e-5, "pixel ({x}, {y}): {got} vs {want}");
        }
    }
    // Sanity: off-centre pixels really are darker (the test can tell n·l from 1).
    assert!(out.image.get(0, 0).x < centre.x - 1e-3);
}

#[test]
fn ambient_only_is_ambient_times_ka_exactly() {
    let ka = Vec3::new(0.2, 0.4, 0.6);
    let mut b =
        looking_down(7, Material { ambient: ka, diffuse: Vec3::ZERO, specular: Vec3::ZERO, ..Material::default() });
    // A light changes nothing for an unlit material.
    b.add_light(Light::Point { position: Vec3::new(0.0, 8.0, 0.0), color: Vec3::ONE });
    let ambient = Vec3::new(0.5, 1.0, 0.25);
    b.scene_mut().ambient = ambient;
    let out = run(&b.finish());
    for (i, p) in out.image.pixels.iter().enumerate() {
        assert_eq!(*p, ambient * ka, "pixel {i}");
    }
    assert_eq!(out.stats.trace.rays.shadow, 0);
}

/// A floor, an occluding sphere casting a shadow into view, and one light.
fn shadow_scene(light: Light) -> Scene {
    let mut b = builder(32, 24);
    let floor = b.add_material(material(Vec3::new(0.8, 0.7, 0.6)));
    let ball =
        b.add_material(Material { specular: Vec3::splat(0.4), shininess: 20.0, ..material(Vec3::new(0.3, 0.5, 0.9)) });
    add_floor(&mut b, 5.0, 0.0, floor);
    b.add_sphere(Vec3::new(0.0, 0.8, 0.0), 0.6, ball);
    b.add_light(light);
    b.finish()
}

#[test]
fn degenerate_sphere_lights_are_point_lights_bit_for_bit() {
    let (c, color) = (Vec3::new(1.5, 4.0, 1.0), Vec3::new(0.9, 0.9, 0.8));
    let point = run(&shadow_scene(Light::Point { position: c, color }));
    let zero_radius = run(&shadow_scene(Light::Sphere { center: c, radius: 0.0, color, samples: 4 }));
    let one_sample = run(&shadow_scene(Light::Sphere { center: c, radius: 0.7, color, samples: 1 }));
    assert!(point.image == zero_radius.image, "radius 0, 4 samples differs from a point light");
    assert!(point.image == one_sample.image, "radius 0.7, 1 sample differs from a point light");
    assert_eq!(point.stats.trace, zero_radius.stats.trace);
    assert_eq!(point.stats.trace, one_sample.stats.trace);
    // Sanity: the scene does show the light's size when it is sampled.
    let soft = run(&shadow_scene(Light::Sphere { center: c, radius: 0.7, color, samples: 3 }));
    assert!(max_diff(&point.image, &soft.image) > 1e-2, "soft shadow indistinguishable from hard");
    let (soft_rays, point_rays) = (soft.stats.trace.rays.shadow, point.stats.trace.rays.shadow);
    assert!(soft_rays > point_rays * 8 && soft_rays < point_rays * 10, "{soft_rays} vs 9 × {point_rays}");
}

fn mirror_scene(gloss: Gloss) -> Scene {
    let mut b = builder(32, 24);
    let floor =
        b.add_material(Material { reflectivity: Vec3::splat(0.6), gloss, ..material(Vec3::new(0.5, 0.5, 0.5)) });
    let ball = b.add_material(material(Vec3::new(0.9, 0.2, 0.1)));
    add_floor(&mut b, 5.0, 0.0, floor);
    b.add_sphere(Vec3::new(0.0, 0.8, 0.0), 0.6, ball);
    b.add_light(Light::Point { position: Vec3::new(2.0, 5.0, 3.0), color: Vec3::ONE });
    b.finish()
}

#[test]
fn zero_radius_gloss_is_a_mirror_bit_for_bit() {
    let mirror = run(&mirror_scene(Gloss::NONE));
    let zero = run(&mirror_scene(Gloss { radius: 0.0, samples: 3 }));
    assert!(mirror.image == zero.image, "gloss radius 0 differs from a mirror");
    assert_eq!(mirror.stats.trace, zero.stats.trace);
    assert_eq!(zero.stats.trace.rays.gloss, 0);
    assert!(zero.stats.trace.rays.reflection > 0);
    // Sanity: a real gloss radius traces gloss rays and changes the image.
    let glossy = run(&mirror_scene(Gloss { radius: 0.2, samples: 3 }));
    assert_eq!(glossy.stats.trace.rays.reflection, 0);
    assert_eq!(glossy.stats.trace.rays.gloss, mirror.stats.trace.rays.reflection * 9);
    assert!(max_diff(&mirror.image, &glossy.image) > 1e-3);
}

/// Floor and sphere of one material (specular, reflective), lit by a point light and a
/// sphere light, optionally textured.
fn texture_scene(m: Material, texture: Option<Texture>) -> Scene {
    let mut b = builder(32, 24);
    let mut m = m;
    if let Some(t) = texture {
        m.texture = Some(b.add_texture(t));
    }
    let mi = b.add_material(m);
    let other = b.add_material(material(Vec3::new(0.2, 0.8, 0.3)));
    add_floor(&mut b, 5.0, 0.0, mi);
    b.add_sphere(Vec3::new(-0.8, 0.7, 0.0), 0.7, mi);
    b.add_sphere(Vec3::new(0.9, 0.5, 0.8), 0.5, other);
    b.add_light(Light::Point { position: Vec3::new(2.0, 5.0, 3.0), color: Vec3::splat(0.7) });
    b.add_light(Light::Sphere { center: Vec3::new(-3.0, 4.0, 2.0), radius: 0.5, color: Vec3::splat(0.4), samples: 2 });
    b.scene_mut().ambient = Vec3::new(0.6, 0.5, 0.4);
    b.finish()
}

fn shiny(ka: Vec3, kd: Vec3, ks: Vec3, kr: Vec3) -> Material {
    Material {
        ambient: ka,
        diffuse: kd,
        specular: ks,
        shininess: 15.0,
        reflectivity: kr,
        gloss: Gloss { radius: 0.05, samples: 2 },
        ..Material::default()
    }
}

fn map_colors(m: &Material, f: impl Fn(Vec3) -> Vec3) -> Material {
    Material {
        ambient: f(m.ambient),
        diffuse: f(m.diffuse),
        specular: f(m.specular),
        reflectivity: f(m.reflectivity),
        ..m.clone()
    }
}

#[test]
fn modulate_texture_scales_every_term() {
    let ct = Vec3::new(0.9, 0.5, 0.25);
    let base = shiny(Vec3::new(0.2, 0.3, 0.1), Vec3::new(0.6, 0.7, 0.8), Vec3::splat(0.5), Vec3::new(0.4, 0.3, 0.5));
    let textured = run(&texture_scene(base.clone(), Some(Texture::solid(ct, TextureMode::Modulate))));
    let scaled = run(&texture_scene(map_colors(&base, |k| k * ct), None));
    let d = max_diff(&textured.image, &scaled.image);
    assert!(d <= 1e-6, "modulate differs from the scaled material by {d}");
    // Sanity: the texture does something.
    let plain = run(&texture_scene(base, None));
    assert!(max_diff(&plain.image, &textured.image) > 1e-2);
}

#[test]
fn blend_texture_mixes_every_term_with_the_constant() {
    let ct = Vec3::new(0.9, 0.5, 0.25);
    let cc = Vec3::new(0.2, 0.9, 0.4);
    let blend = |k: Vec3| k * (Vec3::ONE - ct) + cc * ct;
    let base = shiny(Vec3::new(0.2, 0.3, 0.1), Vec3::new(0.6, 0.7, 0.8), Vec3::splat(0.5), Vec3::new(0.4, 0.3, 0.5));
    let textured = run(&texture_scene(base.clone(), Some(Texture::solid(ct, TextureMode::Blend(cc)))));
    let mixed = run(&texture_scene(map_colors(&base, blend), None));
    let d = max_diff(&textured.image, &mixed.image);
    assert!(d <= 1e-6, "blend differs from the mixed material by {d}");
}

/// GL_BLEND applies to every coefficient, including black ones: a blend texture with a
/// non-black constant colour turns on the specular term, the lights and the reflected ray.
#[test]
fn blend_texture_of_black_specular_and_reflectivity() {
    let ct = Vec3::new(0.9, 0.5, 0.25);
    let cc = Vec3::new(0.2, 0.9, 0.4);
    let blend = |k: Vec3| k * (Vec3::ONE - ct) + cc * ct;
    let base = shiny(Vec3::new(0.2, 0.3, 0.1), Vec3::new(0.6, 0.7, 0.8), Vec3::ZERO, Vec3::ZERO);
    let textured = run(&texture_scene(base.clone(), Some(Texture::solid(ct, TextureMode::Blend(cc)))));
    let mixed = run(&texture_scene(map_colors(&base, blend), None));
    let d = max_diff(&textured.image, &mixed.image);
    assert!(d <= 1e-6, "blend of a black specular/reflectivity differs from the mixed material by {d}");
}

/// Camera at z = 6 looking at a glass sphere at the origin; optionally a checkerboard wall
/// (ambient-only, so no shadows) at z = −3 behind it.
fn glass_scene(ior: f32, sphere: bool, wall: bool) -> Scene {
    let cam = crate::testutil::camera(Vec3::new(0.0, 0.0, 6.0), Vec3::ZERO, 40, 30);
    let mut b = SceneBuilder::new("<test>", cam);
    b.scene_mut().background = Vec3::new(0.1, 0.2, 0.3);
    let glass = b.add_material(Material {
        ambient: Vec3::ZERO,
        diffuse: Vec3::ZERO,
        specular: Vec3::ZERO,
        reflectivity: Vec3::ZERO,
        transmission: Vec3::ONE,
        ior,
        ..Material::default()
    });
    if sphere {
        b.add_sphere(Vec3::ZERO, 1.0, glass);
    }
    if wall {
        let unlit = |c: Vec3| Material { ambient: c, diffuse: Vec3::ZERO, specular: Vec3::ZERO, ..Material::default() };
        let dark = b.add_material(unlit(Vec3::new(0.9, 0.1, 0.1)));
        let light = b.add_material(unlit(Vec3::new(0.1, 0.1, 0.9)));
        let s = 0.5;
        for i in -8..8 {
            for j in -8..8 {
                let (x, y) = (i as f32 * s, j as f32 * s);
                let m = if (i + j) % 2 == 0 { dark } else { light };
                let p = [Vec2::new(x, y), Vec2::new(x + s, y), Vec2::new(x + s, y + s), Vec2::new(x, y + s)]
                    .map(|q| Vec3::new(q.x, q.y, -3.0));
                b.add_flat_triangle([p[0], p[1], p[2]], m);
                b.add_flat_triangle([p[0], p[2], p[3]], m);
            }
        }
    }
    b.add_light(Light::Point { position: Vec3::new(0.0, 5.0, 5.0), color: Vec3::ONE });
    b.finish()
}

/// Pixels whose (centre) camera ray hits the unit sphere at the origin.
fn sphere_pixels(scene: &Scene) -> Vec<(u32, u32)> {
    let f = scene.camera.frame();
    let mut out = Vec::new();
    for y in 0..f.height {
        for x in 0..f.width {
            let d = f.direction(x as f32 + 0.5, y as f32 + 0.5).normalize();
            if intersect_sphere(&Ray::new(f.eye, d), 0, Vec3::ZERO, 1.0).map(|h| h.t).is_some() {
                out.push((x, y));
            }
        }
    }
    out
}

#[test]
fn index_one_glass_is_invisible() {
    // Against the background alone: exactly the background.
    let scene = glass_scene(1.0, true, false);
    let pixels = sphere_pixels(&scene);
    assert!(pixels.len() > 50, "the sphere covers {} pixels", pixels.len());
    let out = run(&scene);
    assert!(out.stats.trace.rays.refraction >= 2 * pixels.len() as u64);
    for &(x, y) in &pixels {
        let p = out.image.get(x, y);
        assert!((p - scene.background).abs().max_element() <= 1e-6, "({x}, {y}): {p}");
    }
    // In front of a checkerboard: the same image as without the sphere.
    let with = glass_scene(1.0, true, true);
    let without = run(&glass_scene(1.0, false, true));
    let out = run(&with);
    for &(x, y) in &pixels {
        let (p, q) = (out.image.get(x, y), without.image.get(x, y));
        assert!((p - q).abs().max_element() <= 1e-6, "({x}, {y}): {p} through the sphere vs {q}");
    }
    // Sanity: a real index bends the checkerboard.
    let bent = run(&glass_scene(1.5, true, true));
    let changed = pixels.iter().filter(|&&(x, y)| bent.image.get(x, y) != without.image.get(x, y)).count();
    assert!(changed > pixels.len() / 10, "ior 1.5 changed only {changed} pixels");
}
