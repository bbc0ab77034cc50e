//! Every example scene in `scenes/` loads, has the primitives, lights and effects it says it
//! has, and renders (small) to a finite, non-uniform image.

use octoray::formats::load_scene;
use octoray::scene::{Effects, Scene};
use octoray::{RenderOptions, render};
use std::path::{Path, PathBuf};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

fn load(name: &str) -> Scene {
    let path = scenes_dir().join(name);
    match load_scene(&path) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// What each scene is expected to contain.
struct Expect {
    file: &'static str,
    spheres: usize,
    triangles: usize,
    lights: usize,
    effects: Effects,
}

/// Triangles of scenes/meshes/column.obj (see examples/make_assets.rs).
const COLUMN_TRIANGLES: usize = 2104;

fn expectations() -> Vec<Expect> {
    let none = Effects::default();
    vec![
        Expect {
            file: "cols238.toml",
            spheres: 2,
            triangles: 2 + 6 * COLUMN_TRIANGLES,
            lights: 2,
            effects: Effects {
                reflection: true,
                refraction: true,
                textures: true,
                vertex_normals: true,
                spheres: true,
                triangles: true,
                ..none
            },
        },
        Expect {
            file: "soft_shadow.toml",
            spheres: 1,
            triangles: 2,
            lights: 1,
            effects: Effects { area_lights: true, reflection: true, spheres: true, triangles: true, ..none },
        },
        Expect {
            file: "glossy_balls.toml",
            spheres: 7,
            triangles: 2,
            lights: 1,
            effects: Effects {
                antialiasing: true,
                gloss: true,
                reflection: true,
                spheres: true,
                triangles: true,
                ..none
            },
        },
        Expect {
            file: "depth_of_field.toml",
            spheres: 7,
            triangles: 2,
            lights: 1,
            effects: Effects {
                antialiasing: true,
                depth_of_field: true,
                gloss: true,
                reflection: true,
                spheres: true,
                triangles: true,
                ..none
            },
        },
        Expect {
            file: "translucency.toml",
            spheres: 3,
            triangles: 4,
            lights: 1,
            effects: Effects {
                antialiasing: true,
                reflection: true,
                refraction: true,
                translucency: true,
                textures: true,
                spheres: true,
                triangles: true,
                ..none
            },
        },
        // The static primitives (the moving ones are counted in the test below).
        Expect {
            file: "motion_blur.toml",
            spheres: 2,
            triangles: 2,
            lights: 1,
            effects: Effects {
                antialiasing: true,
                reflection: true,
                motion_blur: true,
                vertex_normals: true,
                spheres: true,
                triangles: true,
                ..none
            },
        },
        Expect {
            file: "sphereflake.nff",
            spheres: 7381,
            triangles: 2,
            lights: 3,
            effects: Effects { reflection: true, spheres: true, triangles: true, ..none },
        },
    ]
}

#[test]
fn every_scene_file_is_covered() {
    let mut found: Vec<String> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().into_string().unwrap();
            (name.ends_with(".toml") || name.ends_with(".nff")).then_some(name)
        })
        .collect();
    found.sort();
    let mut expected: Vec<String> = expectations().iter().map(|e| e.file.to_string()).collect();
    expected.sort();
    assert_eq!(found, expected, "scenes/ and the expectations in tests/scenes.rs differ");
}

#[test]
fn scenes_load_with_the_expected_contents() {
    for e in expectations() {
        let s = load(e.file);
        assert!(s.warnings.is_empty(), "{}: warnings {:?}", e.file, s.warnings);
        assert_eq!(s.spheres.len(), e.spheres, "{}: spheres", e.file);
        assert_eq!(s.triangles.len(), e.triangles, "{}: triangles", e.file);
        assert_eq!(s.lights.len(), e.lights, "{}: lights", e.file);
        assert_eq!(s.effects(), e.effects, "{}: effects {:?}", e.file, s.effects().names());
        assert_eq!((s.camera.width, s.camera.height), (800, 600), "{}: image size", e.file);
    }
}

#[test]
fn anchor_translations_match_the_pov_files() {
    let s = load("soft_shadow.toml");
    assert_eq!(s.settings.aa, 1);
    assert_eq!(s.settings.max_depth, 5);
    assert_eq!(s.lights[0].grid_n(), 3);
    assert_eq!(s.lights[0].position(), glam::Vec3::new(-4.0, 5.0, 2.0));

    let g = load("glossy_balls.toml");
    assert_eq!(g.settings.aa, 3);
    for sp in &g.spheres {
        assert_eq!(sp.radius, 0.7);
        let m = &g.materials[sp.material as usize];
        assert_eq!((m.gloss.radius, m.gloss.grid_n()), (0.1, 3));
        assert_eq!(m.reflectivity, glam::Vec3::splat(0.5));
    }
}

#[test]
fn cols238_columns_have_uvs_and_outward_normals() {
    let s = load("cols238.toml");
    let column = s.materials.iter().position(|m| m.name == "marble").unwrap() as u32;
    let mut n_col = 0;
    for t in s.triangles.iter().filter(|t| t.material == column) {
        n_col += 1;
        assert!(t.has_normals() && t.has_uvs());
        // The winding agrees with the vertex normals (both point out of the column).
        let [a, b, c] = s.vertices.corners(t);
        let ng = (b - a).cross(c - a);
        let ns: glam::Vec3 = t.n.iter().map(|&i| s.vertices.normals[i as usize]).sum();
        assert!(ng.dot(ns) > 0.0, "a column triangle's winding disagrees with its normals");
    }
    assert_eq!(n_col, 6 * COLUMN_TRIANGLES);
}

#[test]
fn motion_blur_moves_two_spheres_and_a_column() {
    let s = load("motion_blur.toml");
    let m = &s.motion;
    assert_eq!((m.shutter.open, m.shutter.close), (0.0, 1.0));
    let groups: Vec<_> = m.groups.iter().map(|g| (g.velocity, g.spheres.len(), g.triangles.len())).collect();
    use glam::Vec3;
    assert_eq!(
        groups,
        [
            (Vec3::new(1.6, 0.0, 0.0), 1, 0),
            (Vec3::new(0.0, 1.2, 0.0), 1, 0),
            (Vec3::new(1.2, 0.0, 0.0), 0, COLUMN_TRIANGLES)
        ]
    );
}

#[test]
fn scenes_render_small_finite_and_not_uniform() {
    for e in expectations() {
        let mut s = load(e.file);
        s.camera.width = 80;
        s.camera.height = 60;
        let out = render(&s, &RenderOptions::default(), &|_| {}).unwrap();
        assert_eq!(out.stats.trace.nonfinite_samples, 0, "{}: non-finite samples", e.file);
        let px = &out.image.pixels;
        assert!(px.iter().all(|p| p.is_finite()), "{}: non-finite pixel", e.file);
        let first = px[0];
        let differing = px.iter().filter(|p| (**p - first).abs().max_element() > 0.05).count();
        assert!(differing > px.len() / 10, "{}: image is (nearly) uniform", e.file);
        assert!(out.stats.trace.rays.shadow > 0, "{}: no shadow rays", e.file);
        if e.effects.reflection {
            assert!(out.stats.trace.rays.reflection + out.stats.trace.rays.gloss > 0, "{}", e.file);
        }
        if e.effects.refraction {
            assert!(out.stats.trace.rays.refraction > 0, "{}", e.file);
        }
        if e.effects.gloss {
            assert!(out.stats.trace.rays.gloss > 0, "{}", e.file);
        }
        if e.effects.translucency {
            assert!(out.stats.trace.rays.translucency > 0, "{}", e.file);
        }
        if e.effects.depth_of_field {
            assert_eq!(out.stats.trace.lens_rays, out.stats.trace.rays.camera, "{}", e.file);
        }
        // Every ray of a scene where something moves is tested against the moving groups.
        let moving = if e.effects.motion_blur { out.stats.trace.rays.total() } else { 0 };
        assert_eq!(out.stats.trace.moving_rays, moving, "{}", e.file);
        let compact = RenderOptions { layout: octoray::AccelLayout::Compact, ..Default::default() };
        let packed = render(&s, &compact, &|_| {}).unwrap();
        assert!(packed.image == out.image, "{}: the compact layout changed the image", e.file);
    }
}
