//! Placements of one mesh become instances: a `[[meshes]]` entry's `placements`, entries naming
//! one large file with one material override, glTF nodes referencing one large mesh; small
//! repeats stay copied.

use super::mesh_writers as writers;
use glam::Vec3;
use octoray::formats::load_scene;
use octoray::scene::Scene;
use serde_json::json;
use std::path::Path;
use writers::{GltfKind, GltfOptions, TestMesh};

const HEAD: &str = "[camera]\neye = [0, 2, 7]\nlook_at = [0, 0, 0]\n[materials.m]\ncolor = 1\n";

fn load(dir: &Path, toml: &str) -> Scene {
    let path = dir.join("scene.toml");
    std::fs::write(&path, toml).unwrap();
    load_scene(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn load_err(dir: &Path, toml: &str) -> String {
    let path = dir.join("scene.toml");
    std::fs::write(&path, toml).unwrap();
    load_scene(&path).unwrap_err().to_string().replace(&dir.display().to_string(), "DIR")
}

/// An n×n grid of quads (2n² triangles) in the unit square of the xy plane.
fn grid(n: u32) -> TestMesh {
    let mut m = TestMesh { positions: Vec::new(), normals: Vec::new(), uvs: Vec::new(), faces: Vec::new() };
    for j in 0..=n {
        for i in 0..=n {
            m.positions.push([i as f32 / n as f32, j as f32 / n as f32, 0.0]);
            m.normals.push([0.0, 0.0, 1.0]);
            m.uvs.push([i as f32 / n as f32, j as f32 / n as f32]);
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            m.faces.push(vec![a, a + 1, a + n + 2, a + n + 1]);
        }
    }
    m
}

#[test]
fn placements_share_one_copy_each_with_its_transform() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("g.obj"), writers::obj(&grid(2), "")).unwrap();
    let s = load(
        dir.path(),
        &format!(
            "{HEAD}[[meshes]]\nfile = \"g.obj\"\nmaterial = \"m\"\nscale = 2\nplacements = [\n\
             {{ translate = [1, 0, 0] }},\n{{ rotate = [0, 90, 0], scale = [1, 3, 1] }},\n]\n"
        ),
    );
    assert!(s.triangles.is_empty());
    assert_eq!((s.prototypes.len(), s.prototypes[0].triangles.len(), s.instances.len()), (1, 8, 2));
    assert_eq!(s.instanced_triangle_count(), 16);
    // Placed triangles are primitives of the image: only the lights are missing.
    assert_eq!(s.what_is_missing(), ["no lights: the surfaces get only the ambient term"]);
    // P · M: the entry's scale 2, then each placement's own transform.
    let corner = |k: usize| s.instances[k].transform.point_to_world::<f32>(Vec3::new(1.0, 1.0, 0.0));
    assert!((corner(0) - Vec3::new(3.0, 2.0, 0.0)).length() < 1e-5, "{}", corner(0));
    assert!((corner(1) - Vec3::new(0.0, 6.0, -2.0)).length() < 1e-5, "{}", corner(1));
    let (lo, hi) = s.bounds();
    // (The placed boxes are widened by 2⁻¹⁶ of their largest coordinate.)
    let near = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 1e-3;
    assert!(near(lo, Vec3::new(0.0, 0.0, -2.0)) && near(hi, Vec3::new(3.0, 6.0, 0.0)), "{lo} .. {hi}");
    // A placement's keys are checked as an entry's are.
    let bad = load_err(dir.path(), &format!("{HEAD}[[meshes]]\nfile = \"g.obj\"\nplacements = [{{ scael = 2 }}]\n"));
    assert!(bad.contains("scael"), "{bad}");
    let zero = load_err(dir.path(), &format!("{HEAD}[[meshes]]\nfile = \"g.obj\"\nplacements = [{{ scale = 0 }}]\n"));
    assert!(zero.contains("nonzero"), "{zero}");
    let far = load_err(dir.path(), &format!("{HEAD}[[meshes]]\nfile = \"g.obj\"\nplacements = [{{ scale = 1e12 }}]\n"));
    assert!(far.contains("DIR/g.obj") && far.contains("1e11"), "{far}");
}

#[test]
fn entries_naming_one_large_file_share_it_small_ones_are_copied() {
    let dir = tempfile::tempdir().unwrap();
    // 2·182² = 66,248 triangles: two placements copy more than 65,536.
    std::fs::write(dir.path().join("big.obj"), writers::obj(&grid(182), "")).unwrap();
    std::fs::write(dir.path().join("small.obj"), writers::obj(&grid(4), "")).unwrap();
    let entry = |f: &str, mat: bool, x: f32| {
        format!("[[meshes]]\nfile = \"{f}\"\n{}translate = [{x}, 0, 0]\n", if mat { "material = \"m\"\n" } else { "" })
    };
    let s = load(
        dir.path(),
        &format!(
            "{HEAD}{}{}{}{}{}",
            entry("big.obj", true, 0.0),
            entry("big.obj", true, 2.0),
            entry("big.obj", false, 4.0),
            entry("small.obj", true, 0.0),
            entry("small.obj", true, 2.0)
        ),
    );
    // The two big placements with material m share one copy; the one without it (another
    // override) and the small ones are copied.
    assert_eq!((s.prototypes.len(), s.instances.len()), (1, 2));
    assert_eq!(s.prototypes[0].triangles.len(), 66_248);
    assert_eq!(s.triangles.len(), 66_248 + 2 * 32);
    assert_eq!(s.instanced_triangle_count(), 3 * 66_248 + 2 * 32);
}

#[test]
fn gltf_nodes_referencing_one_large_mesh_are_its_placements() {
    let dir = tempfile::tempdir().unwrap();
    let opts = GltfOptions { kind: GltfKind::Glb, index_bytes: 4, ..GltfOptions::default() };
    for (name, n, shared) in [("big", 100, true), ("small", 4, false)] {
        let (mut doc, bin) = writers::gltf_parts(&grid(n), &opts, None);
        let nodes: Vec<_> = (0..5).map(|k| json!({"mesh": 0, "translation": [2 * k, 0, 0]})).collect();
        doc["nodes"] = json!(nodes);
        doc["scenes"] = json!([{"nodes": [0, 1, 2, 3, 4]}]);
        std::fs::write(dir.path().join(format!("{name}.glb")), writers::glb(&doc, &bin)).unwrap();
        let s = load(dir.path(), &format!("{HEAD}[[meshes]]\nfile = \"{name}.glb\"\n"));
        let tris = 2 * (n * n) as u64;
        assert_eq!(s.instanced_triangle_count(), 5 * tris, "{name}");
        assert_eq!(s.is_instanced(), shared, "{name}");
        if shared {
            assert_eq!((s.prototypes.len(), s.instances.len(), s.triangles.len()), (1, 5, 0));
            let x = s.instances[3].transform.point_to_world::<f32>(Vec3::ZERO);
            assert_eq!(x, Vec3::new(6.0, 0.0, 0.0));
        }
    }
    // A shared mesh's placement beyond the coordinate bound is an error naming its node (two
    // nodes of 2·182² = 66,248 triangles: shared).
    let (mut doc, bin) = writers::gltf_parts(&grid(182), &opts, None);
    doc["nodes"] = json!([{"mesh": 0}, {"mesh": 0, "translation": [2e11, 0, 0]}]);
    doc["scenes"] = json!([{"nodes": [0, 1]}]);
    std::fs::write(dir.path().join("far.glb"), writers::glb(&doc, &bin)).unwrap();
    let e = load_err(dir.path(), &format!("{HEAD}[[meshes]]\nfile = \"far.glb\"\n"));
    assert!(e.contains("DIR/far.glb: node 1: a placement reaches (") && e.contains("within 1e11"), "{e}");
}

#[test]
fn placements_past_32_bit_primitive_numbers_are_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    // 2·224² = 100,352 triangles; the 42,799th placement passes 2³² − 2 placed primitives.
    std::fs::write(dir.path().join("g.obj"), writers::obj(&grid(224), "")).unwrap();
    let places: String = (0..42_800).map(|k| format!("{{ translate = [{k}, 0, 0] }},\n")).collect();
    let e = load_err(dir.path(), &format!("{HEAD}[[meshes]]\nfile = \"g.obj\"\nplacements = [\n{places}]\n"));
    let want = "DIR/g.obj: placement 42799 would bring the placed primitives to 4295065600: at most 4294967294 fit (fewer placements or smaller meshes)";
    assert!(e.starts_with("DIR/scene.toml:") && e.ends_with(want), "{e}");
}
