//! Loading a scene takes memory in proportion to the file: a small, stated multiple of its size
//! (docs/scene-format.md, "Memory"), measured as the peak resident set of `octoray info --no-accel` on
//! large generated TOML and NFF scenes and OBJ, PLY (ASCII and binary) and GLB meshes; and where
//! a few bytes make many triangles (polygon fans with 8-bit indices, a mesh placed many times by
//! `[[meshes]]` tables or glTF nodes) or the head of a TOML scene is all `[materials]`, the
//! stated bounds of those shapes.
//!
//! A binary of its own, and every file written straight to disk: a child's peak as `wait4`
//! reports it includes its parent's resident memory when it was spawned (the exec that starts
//! the child leaves the parent's peak in the child's record), so the measuring process must
//! hold nothing large, and no other test may run beside it.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes a file through a buffer: the text is never whole in this process.
fn write_file(path: &Path, fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>) -> u64 {
    let mut w = BufWriter::new(File::create(path).unwrap());
    fill(&mut w).unwrap();
    w.flush().unwrap();
    drop(w);
    std::fs::metadata(path).unwrap().len()
}

fn toml_scene(w: &mut impl Write, n: usize) -> std::io::Result<()> {
    writeln!(w, "[camera]\neye = [0, 0, 10]\nlook_at = [0, 0, 0]\n[materials.m]")?;
    for i in 0..n {
        let (x, y, z) = ((i % 97) as f32 * 0.1, (i % 89) as f32 * 0.1, (i % 83) as f32 * 0.1);
        writeln!(w, "[[spheres]]\ncenter = [{x}, {y}, {z}]\nradius = 0.01\nmaterial = \"m\"")?;
        writeln!(w, "[[lights]]\ntype = \"point\"\nposition = [{x}, {y}, {z}]\ncolor = 0.001")?;
    }
    Ok(())
}

fn nff_scene(w: &mut impl Write, n: usize) -> std::io::Result<()> {
    writeln!(w, "v\nfrom 0 0 10\nat 0 0 0\nup 0 1 0\nangle 45\nresolution 8 6\nf 1 1 1 1 0 0 0 0")?;
    for i in 0..n {
        let (x, y, z) = ((i % 97) as f32 * 0.1, (i % 89) as f32 * 0.1, (i % 83) as f32 * 0.1);
        writeln!(w, "s {x} {y} {z} 0.01\nl {x} {y} {z}")?;
    }
    Ok(())
}

/// A bumpy `n`×`n` grid of vertices, two triangles a cell (0-based indices).
struct Grid(u32);

impl Grid {
    fn vertices(&self) -> impl Iterator<Item = [f32; 3]> + '_ {
        (0..self.0 * self.0)
            .map(|i| [(i % self.0) as f32 * 0.01, ((i * 7) % 13) as f32 * 0.001, (i / self.0) as f32 * 0.01])
    }
    fn triangles(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        let n = self.0;
        (0..(n - 1) * (n - 1)).flat_map(move |c| {
            let k = c / (n - 1) * n + c % (n - 1);
            [[k, k + n, k + 1], [k + 1, k + n, k + n + 1]]
        })
    }
    fn counts(&self) -> (usize, usize) {
        let n = self.0 as usize;
        (n * n, 2 * (n - 1) * (n - 1))
    }
}

fn obj(w: &mut impl Write, g: &Grid) -> std::io::Result<()> {
    for [x, y, z] in g.vertices() {
        writeln!(w, "v {x} {y} {z}")?;
    }
    for [a, b, c] in g.triangles() {
        writeln!(w, "f {} {} {}", a + 1, b + 1, c + 1)?;
    }
    Ok(())
}

fn ply(w: &mut impl Write, g: &Grid, binary: bool) -> std::io::Result<()> {
    let (v, t) = g.counts();
    let format = if binary { "binary_little_endian" } else { "ascii" };
    write!(
        w,
        "ply\nformat {format} 1.0\nelement vertex {v}\nproperty float x\nproperty float y\nproperty float z\n\
         element face {t}\nproperty list uchar int vertex_indices\nend_header\n"
    )?;
    for p in g.vertices() {
        if binary {
            p.iter().try_for_each(|c| w.write_all(&c.to_le_bytes()))?;
        } else {
            writeln!(w, "{} {} {}", p[0], p[1], p[2])?;
        }
    }
    for t in g.triangles() {
        if binary {
            w.write_all(&[3])?;
            t.iter().try_for_each(|i| w.write_all(&i.to_le_bytes()))?;
        } else {
            writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
        }
    }
    Ok(())
}

fn glb(w: &mut impl Write, g: &Grid) -> std::io::Result<()> {
    let (v, t) = g.counts();
    let (pos, idx) = (12 * v, 12 * t);
    // glTF requires POSITION's bounds.
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in g.vertices() {
        for c in 0..3 {
            (lo[c], hi[c]) = (lo[c].min(p[c]), hi[c].max(p[c]));
        }
    }
    let mut json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],"buffers":[{{"byteLength":{}}}],
"bufferViews":[{{"buffer":0,"byteLength":{pos}}},{{"buffer":0,"byteOffset":{pos},"byteLength":{idx}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{v},"type":"VEC3","min":{lo:?},"max":{hi:?}}},
{{"bufferView":1,"componentType":5125,"count":{},"type":"SCALAR"}}]}}"#,
        pos + idx,
        3 * t
    );
    while !json.len().is_multiple_of(4) {
        json.push(' ');
    }
    let total = 12 + 8 + json.len() + 8 + pos + idx;
    for word in [0x4654_6C67, 2, total as u32, json.len() as u32, 0x4E4F_534A] {
        w.write_all(&u32::to_le_bytes(word))?;
    }
    w.write_all(json.as_bytes())?;
    w.write_all(&((pos + idx) as u32).to_le_bytes())?;
    w.write_all(&0x004E_4942u32.to_le_bytes())?;
    g.vertices().flatten().try_for_each(|c| w.write_all(&c.to_le_bytes()))?;
    g.triangles().flatten().try_for_each(|i| w.write_all(&i.to_le_bytes()))
}

/// Peak resident bytes of `octoray info --no-accel PATH` (loading only).
#[cfg(target_os = "linux")]
fn peak_of_info(path: &Path) -> u64 {
    use std::process::{Command, Stdio};
    // Waited for with wait4 below, which also gives the child's peak memory.
    #[allow(clippy::zombie_processes)]
    let child = Command::new(env!("CARGO_BIN_EXE_octoray"))
        .arg("info")
        .arg("--no-accel")
        .arg(path)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut status = 0;
    // SAFETY: an all-zero rusage is valid; wait4 fills it for the child this test started.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = child.id() as libc::pid_t;
    // SAFETY: waiting for our own child; status and usage point at live locals.
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(r, pid);
    assert!(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0, "{}: status {status}", path.display());
    usage.ru_maxrss as u64 * 1024 // KiB on Linux
}

#[cfg(target_os = "linux")]
#[test]
fn loading_takes_a_bounded_multiple_of_the_file_size() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let grid = Grid(1000);
    // The documented bounds (docs/scene-format.md, "Memory"), in tenths of the file's size:
    // TOML and NFF, the text itself, the index of its tables (16 bytes an element) or lines
    // (12 bytes a line) and the scene; meshes, about 64 bytes a triangle (the scene's and the
    // parsed file's), which is this multiple of a grid's file in each encoding. Plus the
    // program itself.
    type Fill<'a> = Box<dyn FnOnce(&mut BufWriter<File>) -> std::io::Result<()> + 'a>;
    let files: [(&str, Fill, u64); 6] = [
        ("big.toml", Box::new(|w| toml_scene(w, 400_000)), 30),
        ("big.nff", Box::new(|w| nff_scene(w, 400_000)), 40),
        ("grid.obj", Box::new(|w| obj(w, &grid)), 25),
        ("ascii.ply", Box::new(|w| ply(w, &grid, false)), 25),
        ("binary.ply", Box::new(|w| ply(w, &grid, true)), 40),
        ("grid.glb", Box::new(|w| glb(w, &grid)), 40),
    ];
    for (name, fill, tenths) in files {
        let path = d.join(name);
        let file = write_file(&path, fill);
        let scene = if name.ends_with(".toml") || name.ends_with(".nff") {
            path
        } else {
            let toml = d.join(format!("{name}.toml"));
            std::fs::write(
                &toml,
                format!("[camera]\neye = [5, 5, 10]\nlook_at = [5, 0, 5]\n[[meshes]]\nfile = \"{name}\"\n"),
            )
            .unwrap();
            toml
        };
        let peak = peak_of_info(&scene);
        let bound = tenths * file / 10 + (16 << 20);
        eprintln!("{name}: {} MB file, {} MB peak ({:.2} times)", file >> 20, peak >> 20, peak as f64 / file as f64);
        assert!(
            peak <= bound,
            "{name}: peak {} MB for a {} MB file (bound {} MB)",
            peak >> 20,
            file >> 20,
            bound >> 20
        );
        std::fs::remove_file(d.join(name)).unwrap();
    }
}

/// A binary PLY of `faces` polygons of 255 corners around a circle of 256 vertices, with 8-bit
/// counts and indices: 256 bytes a polygon for 253 triangles.
fn ply_fans(w: &mut impl Write, faces: usize) -> std::io::Result<()> {
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\nelement vertex 256\nproperty float x\nproperty float y\n\
         property float z\nelement face {faces}\nproperty list uchar uchar vertex_indices\nend_header\n"
    )?;
    for i in 0..256 {
        let a = i as f32 * std::f32::consts::TAU / 256.0;
        [a.cos(), a.sin(), (i % 7) as f32 * 0.001].iter().try_for_each(|c| w.write_all(&c.to_le_bytes()))?;
    }
    let face: Vec<u8> = std::iter::once(255).chain(0..255).collect();
    (0..faces).try_for_each(|_| w.write_all(&face))
}

/// A GLB whose `nodes` nodes each place its one mesh, the `Grid`.
fn glb_nodes(w: &mut impl Write, g: &Grid, nodes: usize) -> std::io::Result<()> {
    let mut one = Vec::new();
    glb(&mut one, g)?;
    let json_len = u32::from_le_bytes(one[12..16].try_into().unwrap()) as usize;
    let text = String::from_utf8(one[20..20 + json_len].to_vec()).unwrap();
    let list: Vec<String> = (0..nodes).map(|i| format!("{{\"mesh\":0,\"translation\":[0,{i},0]}}")).collect();
    let roots: Vec<String> = (0..nodes).map(|i| i.to_string()).collect();
    let mut json = text
        .replace(r#""scenes":[{"nodes":[0]}]"#, &format!(r#""scenes":[{{"nodes":[{}]}}]"#, roots.join(",")))
        .replace(r#""nodes":[{"mesh":0}]"#, &format!(r#""nodes":[{}]"#, list.join(",")))
        .trim_end()
        .to_string();
    while !json.len().is_multiple_of(4) {
        json.push(' ');
    }
    let bin = &one[20 + json_len..];
    let total = 12 + 8 + json.len() + bin.len();
    for word in [0x4654_6C67, 2, total as u32, json.len() as u32, 0x4E4F_534A] {
        w.write_all(&u32::to_le_bytes(word))?;
    }
    w.write_all(json.as_bytes())?;
    w.write_all(bin)
}

/// A TOML scene whose head is `bytes` of `[materials.NAME]` tables.
fn toml_materials(w: &mut impl Write, bytes: usize) -> std::io::Result<()> {
    let mut n = 0;
    writeln!(w, "[camera]\neye = [0, 0, 10]\nlook_at = [0, 0, 0]")?;
    for i in 0.. {
        let t = format!("[materials.m{i}]\ndiffuse = 0.5\n");
        if n + t.len() > bytes {
            break;
        }
        n += t.len();
        w.write_all(t.as_bytes())?;
    }
    Ok(())
}

#[cfg(target_os = "linux")]
#[test]
fn loading_takes_a_bounded_memory_per_triangle_and_per_head_byte() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let camera = "[camera]\neye = [5, 5, 10]\nlook_at = [5, 0, 5]\n";
    let grid = Grid(100);
    let (gv, gt) = grid.counts();
    std::fs::write(d.join("fans.toml"), format!("{camera}[[meshes]]\nfile = \"fans.ply\"\n")).unwrap();
    std::fs::write(d.join("nodes.toml"), format!("{camera}[[meshes]]\nfile = \"nodes.glb\"\n")).unwrap();
    let tables: String =
        (0..500).map(|i| format!("[[meshes]]\nfile = \"grid.obj\"\ntranslate = [{i}, 0, 0]\n")).collect();
    std::fs::write(d.join("placed.toml"), format!("{camera}{tables}")).unwrap();
    // The documented bounds (docs/scene-format.md, "Memory"): 40 bytes a placed triangle and
    // 12 a placed vertex (the scene's), 12 a triangle and a vertex of each file (its parsed
    // copy, kept to place it again), the file itself while it is read, and the program; a
    // TOML head, 65 times its text.
    type Fill<'a> = Box<dyn FnOnce(&mut BufWriter<File>) -> std::io::Result<()> + 'a>;
    let cases: [(&str, &str, Fill, u64); 4] = [
        ("fans.ply", "fans.toml", Box::new(|w| ply_fans(w, 20_000)), 20_000 * 253 * 52 + 256 * 24),
        (
            "nodes.glb",
            "nodes.toml",
            Box::new(|w| glb_nodes(w, &grid, 400)),
            400 * (40 * gt + 12 * gv) as u64 + (12 * (gt + gv)) as u64,
        ),
        (
            "grid.obj",
            "placed.toml",
            Box::new(|w| obj(w, &grid)),
            500 * (40 * gt + 12 * gv) as u64 + (12 * (gt + gv)) as u64,
        ),
        ("mats.toml", "mats.toml", Box::new(|w| toml_materials(w, 12 << 20)), 0),
    ];
    for (file, scene, fill, bytes) in cases {
        let size = write_file(&d.join(file), fill);
        let bound = bytes + if bytes == 0 { 65 * size } else { size } + (16 << 20);
        let peak = peak_of_info(&d.join(scene));
        eprintln!("{file}: {} MB file, {} MB peak, bound {} MB", size >> 20, peak >> 20, bound >> 20);
        assert!(peak <= bound, "{file}: peak {} MB, bound {} MB", peak >> 20, bound >> 20);
        // Not far below it either: the bound is the shape's, not a loose one.
        assert!(peak >= bound / 2, "{file}: peak {} MB, half the bound {} MB", peak >> 20, bound >> 20);
    }
}
