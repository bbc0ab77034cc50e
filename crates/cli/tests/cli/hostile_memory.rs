//! Small inputs that ask for far more memory than they hold: a mesh placed thousands of times
//! (by glTF nodes or `[[meshes]]` tables), texture entries no material uses, images to compare
//! that decode to gigabytes. Each is refused before anything is allocated, naming what it
//! needs, or takes the memory its use needs (runs are limited to 2 GiB of address space, so a
//! load that allocated what it asks for would fail there instead).

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const CAMERA: &str = "[camera]\neye = [5, 5, 10]\nlook_at = [5, 0, 5]\nwidth = 16\nheight = 12\n";

/// Runs `octoray ARGS` in `dir` under 2 GiB of address space, killed after 60 s.
fn octoray_2gib(dir: &Path, args: &[&str]) -> Output {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 2097152; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_octoray"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("{args:?} still ran after 60 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[track_caller]
fn fails_with(dir: &Path, args: &[&str], want: &str) {
    let o = octoray_2gib(dir, args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    assert!(e.contains(want), "{args:?}: expected `{want}` in: {e}");
}

/// An `n`×`n` grid of vertices, two triangles a cell: positions and 0-based triangles.
fn grid(n: u32) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let v = (0..n * n).map(|i| [(i % n) as f32 * 0.01, 0.0, (i / n) as f32 * 0.01]).collect();
    let t = (0..(n - 1) * (n - 1))
        .flat_map(|c| {
            let k = c / (n - 1) * n + c % (n - 1);
            [[k, k + n, k + 1], [k + 1, k + n, k + n + 1]]
        })
        .collect();
    (v, t)
}

/// A GLB whose `nodes` nodes each place its one mesh, a grid of 2(n-1)² triangles.
fn glb_of_nodes(path: &Path, n: u32, nodes: usize) {
    let (v, t) = grid(n);
    let (pos, idx) = (12 * v.len(), 12 * t.len());
    let node_list: Vec<String> = (0..nodes).map(|i| format!("{{\"mesh\":0,\"translation\":[{i},0,0]}}")).collect();
    let roots: Vec<String> = (0..nodes).map(|i| i.to_string()).collect();
    let mut json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[{}]}}],"nodes":[{}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],"buffers":[{{"byteLength":{}}}],
"bufferViews":[{{"buffer":0,"byteLength":{pos}}},{{"buffer":0,"byteOffset":{pos},"byteLength":{idx}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{},"type":"VEC3","min":[0,0,0],"max":[1,0,1]}},
{{"bufferView":1,"componentType":5125,"count":{},"type":"SCALAR"}}]}}"#,
        roots.join(","),
        node_list.join(","),
        pos + idx,
        v.len(),
        3 * t.len()
    );
    while !json.len().is_multiple_of(4) {
        json.push(' ');
    }
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let total = 12 + 8 + json.len() + 8 + pos + idx;
    for word in [0x4654_6C67, 2, total as u32, json.len() as u32, 0x4E4F_534A] {
        w.write_all(&u32::to_le_bytes(word)).unwrap();
    }
    w.write_all(json.as_bytes()).unwrap();
    w.write_all(&((pos + idx) as u32).to_le_bytes()).unwrap();
    w.write_all(&0x004E_4942u32.to_le_bytes()).unwrap();
    v.iter().flatten().for_each(|c| w.write_all(&c.to_le_bytes()).unwrap());
    t.iter().flatten().for_each(|i| w.write_all(&i.to_le_bytes()).unwrap());
}

fn obj_grid(path: &Path, n: u32) {
    let (v, t) = grid(n);
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    v.iter().for_each(|p| writeln!(w, "v {} {} {}", p[0], p[1], p[2]).unwrap());
    t.iter().for_each(|f| writeln!(w, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1).unwrap());
}

#[test]
fn repeated_placements_are_refused_before_allocating_with_the_memory_they_need() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 0.5 MB: 3000 nodes each placing one 20000-triangle mesh (60 million triangles).
    glb_of_nodes(&d.join("nodes.glb"), 101, 3000);
    std::fs::write(d.join("nodes.toml"), format!("{CAMERA}[[meshes]]\nfile = \"nodes.glb\"\n")).unwrap();
    fails_with(
        d,
        &["info", "--no-accel", "nodes.toml"],
        "error: nodes.toml: flattening 1 [[meshes]] placement (3000 mesh instances with the glTF files' nodes) into \
         60000000 triangles needs 2.6 GiB of memory: ",
    );
    // 5000 placements of one 20000-triangle OBJ: 100 million triangles.
    obj_grid(&d.join("grid.obj"), 101);
    let tables: String =
        (0..5000).map(|i| format!("[[meshes]]\nfile = \"grid.obj\"\ntranslate = [{i}, 0, 0]\n")).collect();
    std::fs::write(d.join("placed.toml"), format!("{CAMERA}{tables}")).unwrap();
    fails_with(
        d,
        &["info", "--no-accel", "placed.toml"],
        "error: placed.toml: flattening 5000 [[meshes]] placements into 100000000 triangles needs 4.3 GiB of memory: ",
    );
    // More than any scene can index, whatever the machine.
    let tables: String = (0..300).map(|_| "[[meshes]]\nfile = \"nodes.glb\"\n".to_string()).collect();
    std::fs::write(d.join("huge.toml"), format!("{CAMERA}{tables}")).unwrap();
    fails_with(
        d,
        &["info", "--no-accel", "huge.toml"],
        "error: huge.toml: 300 [[meshes]] placements (900000 mesh instances with the glTF files' nodes) make \
         18000000000 triangles and 9180900000 vertices, normals or texture coordinates: more than the 4294967294 a \
         scene can index",
    );
    // The placements that fit load, each triangle once.
    let tables: String =
        (0..20).map(|i| format!("[[meshes]]\nfile = \"grid.obj\"\ntranslate = [{i}, 0, 0]\n")).collect();
    std::fs::write(d.join("some.toml"), format!("{CAMERA}{tables}")).unwrap();
    let o = octoray_2gib(d, &["info", "--no-accel", "some.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("primitives  400000 (0 spheres, 400000 triangles)"));
}

/// A PNG of `w`×`h` 8-bit grey pixels, all black (a few hundred kilobytes at most).
fn grey_png(path: &Path, w: u32, h: u32) {
    image::GrayImage::new(w, h).save(path).unwrap();
}

#[test]
fn texture_entries_of_one_file_decode_it_once_and_unused_ones_not_at_all() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 8192² pixels in ~200 KB: 768 MiB as texels, once.
    grey_png(&d.join("big.png"), 8192, 8192);
    let entries: String = (0..6).map(|i| format!("[textures.t{i}]\nfile = \"big.png\"\n")).collect();
    std::fs::write(d.join("unused.toml"), format!("{CAMERA}{entries}")).unwrap();
    let o = octoray_2gib(d, &["info", "--no-accel", "unused.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let want = "warning: unused.toml: texture `t0` (big.png) is used by no material: not loaded";
    assert!(stderr(&o).contains(want), "{}", stderr(&o));
    let materials = "[materials.a]\ntexture = \"t1\"\n[materials.b]\ntexture = \"t4\"\n";
    std::fs::write(d.join("used.toml"), format!("{CAMERA}{entries}{materials}")).unwrap();
    let o = octoray_2gib(d, &["info", "--no-accel", "used.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.matches("texture t1 8192x8192 modulate").count(), 2, "{out}");
}

#[test]
fn diff_refuses_images_that_decode_to_gigabytes_before_decoding_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 144 million pixels each in ~400 KB: 1.6 GiB as floats each.
    grey_png(&d.join("a.png"), 12000, 12000);
    std::fs::copy(d.join("a.png"), d.join("b.png")).unwrap();
    fails_with(
        d,
        &["diff", "a.png", "b.png"],
        "error: a.png: image is 12000x12000 pixels (144000000 pixels): the largest PNG, JPEG or EXR image octoray \
         reads is 16384 pixels a side and 67108864 pixels (8192x8192), as for textures (a few bytes of them can \
         decode to gigabytes); compare larger images as .pfm (read as stored, up to 32768 pixels a side)",
    );
    // At the limit, two images compare.
    grey_png(&d.join("c.png"), 8192, 8192);
    std::fs::copy(d.join("c.png"), d.join("e.png")).unwrap();
    let o = octoray_2gib(d, &["diff", "c.png", "e.png"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}
