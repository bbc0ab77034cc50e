//! Numbers whose arithmetic overflows f32 are errors that say so (or, for a scene built in
//! code, a named warning), never primitives that silently vanish, triangles called
//! "zero-area" or an eye "equal" to its look-at point; in TOML, NFF and every mesh format
//! (OBJ, PLY, glTF) alike.

use super::mesh_writers::{self as writers, GltfKind, GltfOptions, TestMesh};
use octoray::formats::{load_scene, nff, toml_scene};
use octoray::scene::{Camera, Lens, Material, SceneBuilder};
use std::path::{Path, PathBuf};

const BEYOND: &str = "beyond the largest coordinate octoray can render (±1e11";

fn toml_err(src: &str) -> String {
    toml_scene::parse(src, Path::new("s.toml")).map(|_| ()).unwrap_err().to_string()
}

fn nff_err(src: &str) -> String {
    nff::parse(src, Path::new("s.nff")).map(|_| ()).unwrap_err().to_string()
}

#[track_caller]
fn says(msg: &str, want: &str) {
    assert!(msg.contains(want) && msg.contains(BEYOND), "expected `{want}` and the bound in: {msg}");
}

const CAM: &str = "[camera]\neye = [0, 0, 10]\nlook_at = [0, 0, 0]\n[materials.m]\n";

#[test]
fn toml_positions_beyond_the_bound_are_errors_at_their_component() {
    says(&toml_err("[camera]\neye = [0, 0, 1e30]\nlook_at = [0, 0, 0]\n"), "s.toml:2:14: `camera.eye[2]` is 1e30");
    says(
        &toml_err("[camera]\neye = [0, 0, 1]\nlook_at = [-2e19, 0, 0]\n"),
        "s.toml:3:12: `camera.look_at[0]` is -2e19",
    );
    says(
        &toml_err(&format!("{CAM}[[spheres]]\ncenter = [2e19, 0, 0]\nradius = 1\nmaterial = \"m\"\n")),
        "`spheres[0].center[0]` is 2e19",
    );
    says(
        &toml_err(&format!("{CAM}[[spheres]]\ncenter = [0, 0, 0]\nradius = 5e11\nmaterial = \"m\"\n")),
        "`spheres[0].radius` is 5e11",
    );
    says(
        &toml_err(&format!("{CAM}[[lights]]\ntype = \"point\"\nposition = [0, 3e19, 0]\n")),
        "`lights[0].position[1]` is 3e19",
    );
    says(
        &toml_err(&format!(
            "{CAM}[[triangles]]\nvertices = [[0, 0, 0], [3e38, 0, 0], [0, 3e38, 0]]\nmaterial = \"m\"\n"
        )),
        "`triangles[0].vertices[1][0]` is 3e38",
    );
    says(
        &toml_err(&format!("{CAM}[[meshes]]\nfile = \"x.obj\"\ntranslate = [0, 0, 1e12]\n")),
        "`meshes[0].translate[2]` is 1e12",
    );
}

#[test]
fn large_triangles_within_the_bound_are_kept_and_render() {
    // Edges of 2e10: their cross product's square overflows f32, and such triangles were
    // skipped as "zero-area".
    let s = 1e10;
    let src = format!(
        "[camera]\neye = [0, 0, {}]\nlook_at = [0, 0, 0]\nwidth = 16\nheight = 12\n[materials.m]\n\
         [[lights]]\ntype = \"point\"\nposition = [0, 0, {}]\n\
         [[triangles]]\nvertices = [[-{s}, -{s}, 0], [{s}, -{s}, 0], [0, {s}, 0]]\nmaterial = \"m\"\n",
        3.0 * s,
        3.0 * s
    );
    let scene = toml_scene::parse(&src, Path::new("big.toml")).unwrap();
    assert_eq!(scene.triangles.len(), 1, "{:?}", scene.warnings);
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    let out = octoray::render(&scene, &Default::default(), &|_| {}).unwrap();
    let lit = out.image.pixels.iter().filter(|p| p.max_element() > 0.0).count();
    assert!(lit > 30, "the triangle covers a quarter of the image: {lit} pixels lit");
}

#[test]
fn huge_normals_keep_their_direction() {
    let src = format!(
        "{CAM}[[triangles]]\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n\
         normals = [[0, 0, 1e30], [0, 0, 3e38], [0, 0, 1e-30]]\nmaterial = \"m\"\n"
    );
    let scene = toml_scene::parse(&src, Path::new("n.toml")).unwrap();
    for n in &scene.vertices.normals {
        assert_eq!(*n, glam::Vec3::Z);
    }
    let nff = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\nresolution 8 8\npp 3\n0 0 0 0 0 1e30\n1 0 0 0 0 1e30\n0 1 0 0 0 1e30\n";
    let scene = nff::parse(nff, Path::new("n.nff")).unwrap();
    assert!(scene.vertices.normals.iter().all(|n| *n == glam::Vec3::Z));
}

#[test]
fn nff_values_beyond_the_bound_are_errors_at_their_column() {
    let view = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\nresolution 8 8\n";
    says(&nff_err("v\nfrom 0 0 1e30\nat 0 0 0\nup 0 1 0\nangle 40\nresolution 8 8\n"), "s.nff:2:10: `from` z is 1e30");
    says(&nff_err(&format!("{view}l 3e19 0 0\n")), "s.nff:7:3: `l` x is 3e19");
    says(&nff_err(&format!("{view}s 0 2e19 0 1\n")), "s.nff:7:5: `s` y is 2e19");
    says(&nff_err(&format!("{view}s 0 0 0 1e12\n")), "`s` radius is 1e12");
    says(&nff_err(&format!("{view}p 3\n0 0 0\n3e38 0 0\n0 3e38 0\n")), "s.nff:9:1: `p` line 2 of 3 x is 3e38");
    says(&nff_err(&format!("{view}c\n0 0 0 1\n0 0 1e30 1\n")), "`c` line 2 of 2 z is 1e30");
}

#[test]
fn obj_vertices_beyond_the_bound_are_errors_before_and_after_the_transform() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| -> PathBuf {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    write("big.obj", "v 0 0 0\nv 1e20 0 0\nv 0 1 0\nf 1 2 3\n");
    write("ok.obj", "v 0 0 0\nv 1e10 0 0\nv 0 1 0\nf 1 2 3\n");
    write("long.obj", "v 0 0 0\nv 100000000000000 0 0\nv 0 1 0\nf 1 2 3\n");
    let scene = |obj: &str, extra: &str| {
        write("s.toml", &format!("{CAM}[[meshes]]\nfile = \"{obj}\"\nmaterial = \"m\"\n{extra}"));
        load_scene(&dir.path().join("s.toml"))
    };
    says(&scene("big.obj", "").unwrap_err().to_string(), "big.obj:2:3: a vertex component is 1e20");
    says(&scene("long.obj", "").unwrap_err().to_string(), "long.obj:2:3: a vertex component is 1e14");
    assert_eq!(scene("ok.obj", "").unwrap().triangles.len(), 1);
    says(&scene("ok.obj", "scale = 100\n").unwrap_err().to_string(), "after the mesh transform");
}

/// A triangle whose second vertex is `x` along x, with normals `n`.
fn triangle(x: f32, n: [f32; 3]) -> TestMesh {
    TestMesh {
        positions: vec![[0.0, 0.0, 0.0], [x, 0.0, 0.0], [0.0, 1.0, 0.0]],
        normals: vec![n; 3],
        uvs: vec![[0.0, 0.0]; 3],
        faces: vec![vec![0, 1, 2]],
    }
}

/// `m` written as ASCII and binary PLY, and as glTF: the file names.
fn ply_and_gltf(dir: &Path, m: &TestMesh) -> [String; 4] {
    std::fs::write(dir.join("a.ply"), writers::ply_ascii(m)).unwrap();
    std::fs::write(dir.join("b.ply"), writers::ply_binary(m, true, "uchar", "int")).unwrap();
    let o = |kind| GltfOptions { kind, index_bytes: 2, ..Default::default() };
    let gltf = writers::write_gltf(dir, "g", m, &o(GltfKind::External));
    let glb = writers::write_gltf(dir, "h", m, &o(GltfKind::Glb));
    ["a.ply".into(), "b.ply".into(), gltf, glb]
}

#[test]
fn ply_and_gltf_vertices_beyond_the_bound_are_errors_before_and_after_the_transform() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = |file: &str, extra: &str| {
        std::fs::write(d.join("s.toml"), format!("{CAM}[[meshes]]\nfile = \"{file}\"\nmaterial = \"m\"\n{extra}"))
            .unwrap();
        load_scene(&d.join("s.toml"))
    };
    // In the file: at the ASCII line, the binary byte, the glTF accessor element.
    let [ascii, binary, gltf, glb] = ply_and_gltf(d, &triangle(2e19, [0.0, 0.0, 1.0]));
    says(&scene(&ascii, "").unwrap_err().to_string(), "a.ply:25: element `vertex` record 1: `x` is 2e19");
    let bytes = std::fs::read(d.join(&binary)).unwrap();
    let header = bytes.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    // A vertex record: x, y, z, red (uchar), nx, ny, nz (floats), s, t (doubles).
    says(
        &scene(&binary, "").unwrap_err().to_string(),
        &format!(
            "b.ply: element `vertex` record 1 (byte {}): position (20000000000000000000, 0, 0)[0] is 2e19",
            header + 41
        ),
    );
    for file in [gltf, glb] {
        says(&scene(&file, "").unwrap_err().to_string(), "mesh 0 primitive 0: POSITION element 1[0] is 2e19");
    }
    // After the transform: the one check every format's vertices pass through.
    for file in ply_and_gltf(d, &triangle(1e10, [0.0, 0.0, 1.0])) {
        assert_eq!(scene(&file, "").unwrap().triangles.len(), 1, "{file}");
        says(
            &scene(&file, "scale = 100\n").unwrap_err().to_string(),
            "vertex (10000000000, 0, 0) after the mesh transform: (1000000000000, 0, 0)[0] is 1e12",
        );
    }
}

#[test]
fn huge_and_tiny_normals_keep_their_direction_in_every_mesh_format() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for n in [[0.0, 3e30, 0.0], [0.0, 2e-30, 0.0]] {
        let m = triangle(1.0, n);
        std::fs::write(d.join("m.obj"), writers::obj(&m, "")).unwrap();
        let mut files = ply_and_gltf(d, &m).to_vec();
        files.push("m.obj".into());
        for file in files {
            std::fs::write(d.join("s.toml"), format!("{CAM}[[meshes]]\nfile = \"{file}\"\nmaterial = \"m\"\n"))
                .unwrap();
            let s = load_scene(&d.join("s.toml")).unwrap();
            assert_eq!(s.vertices.normals, vec![glam::Vec3::Y; 3], "{file}: {n:?}");
        }
    }
}

#[test]
fn a_scene_built_in_code_warns_about_values_beyond_the_bound() {
    let cam = Camera {
        eye: glam::Vec3::Z,
        look_at: glam::Vec3::ZERO,
        up: glam::Vec3::Y,
        vfov_deg: 45.0,
        width: 8,
        height: 8,
        lens: Lens::PINHOLE,
    };
    let mut b = SceneBuilder::new("code", cam);
    let m = b.add_material(Material::default());
    b.add_sphere(glam::Vec3::new(2e19, 0.0, 0.0), 1.0, m);
    let s = b.finish();
    assert!(
        s.warnings.iter().any(|w| w.contains("a sphere (20000000000000000000, 0, 0) is 2e19") && w.contains(BEYOND)),
        "{:?}",
        s.warnings
    );
}
