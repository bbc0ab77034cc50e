//! Input a hostile user would try: valid but unusual files that must not panic, files that
//! decode to gigabytes, devices and FIFOs named as inputs, sizes at the documented maximum,
//! absurd thread counts, byte-order marks, bytes that are not UTF-8, a cut pipe. Nothing
//! panics, hangs or eats the machine's memory: each gets a clear error or just works.

use octoray::formats::{load_scene, toml_scene};
use octoray::glam::Vec3;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const CAMERA: &str = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nwidth = 16\nheight = 12\n";
const NFF: &str = "v\nfrom 0 -5 1\nat 0 0 0.5\nup 0 0 1\nangle 40\nresolution 16 12\nl 3 -3 5\ns 0 0 0.5 0.5\n";
const TRIANGLE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n";

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn load_err(path: &Path) -> String {
    match load_scene(path) {
        Ok(_) => panic!("{} unexpectedly loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

/// Runs `octoray` in `dir` with `args`, under `sh -c` with `ulimit -v` (KiB of address space)
/// when `mem_kib` is given, killed after `limit`; None if it had to be killed.
fn octoray_limited(dir: &Path, args: &[&str], mem_kib: Option<u64>, limit: Duration) -> Option<Output> {
    let bin = env!("CARGO_BIN_EXE_octoray");
    let mut cmd = match mem_kib {
        Some(kib) => {
            let mut c = Command::new("sh");
            c.arg("-c").arg(format!("ulimit -v {kib}; exec \"$0\" \"$@\"")).arg(bin).args(args);
            c
        }
        None => {
            let mut c = Command::new(bin);
            c.args(args);
            c
        }
    };
    let mut child = cmd.current_dir(dir).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Some(child.wait_with_output().unwrap())
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `octoray ARGS` fails within 20 s (under 2 GiB of address space where `mem`), with `want`
/// in its message and no panic.
#[track_caller]
fn fails_with(dir: &Path, args: &[&str], mem: bool, want: &str) {
    let o = octoray_limited(dir, args, mem.then_some(2 << 20), Duration::from_secs(20))
        .unwrap_or_else(|| panic!("{args:?} still ran after 20 s"));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: expected a clean failure, got {:?}: {err}", o.status);
    assert!(err.contains(want), "{args:?}: expected `{want}` in: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
}

fn mesh_scene(dir: &Path, obj: &str, mtl: &str) -> PathBuf {
    write(dir, "m.mtl", mtl);
    write(dir, "m.obj", format!("mtllib m.mtl\nusemtl grey\n{obj}"));
    write(dir, "scene.toml", format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\n"))
}

#[test]
fn mtl_colour_of_one_number_is_a_grey() {
    let dir = tempfile::tempdir().unwrap();
    let scene =
        mesh_scene(dir.path(), &format!("{TRIANGLE_OBJ}f 1 2 3\n"), "newmtl grey\nKd 0.5\nKa 0.25\r\nKs 1 0.5 0\n");
    let s = load_scene(&scene).unwrap();
    let m = s.materials.iter().find(|m| m.name == "grey").unwrap();
    assert_eq!(m.diffuse, Vec3::splat(0.5));
    assert_eq!(m.ambient, Vec3::splat(0.25));
    assert_eq!(m.specular, Vec3::new(1.0, 0.5, 0.0));
}

#[test]
fn mtl_colour_without_numbers_is_an_error_at_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let obj = format!("{TRIANGLE_OBJ}f 1 2 3\n");
    for (mtl, line, want) in [
        ("newmtl grey\nKd\n", 2, "`Kd` without a colour: expected `Kd r [g b]`"),
        ("newmtl grey\n\nKs 1 2\n", 3, "`Ks` with two numbers"),
        ("newmtl grey\nKd spectral x.rfl\n", 2, "bad MTL statement `Kd spectral x.rfl`"),
        ("newmtl grey\nNs shiny\n", 2, "expected one number"),
    ] {
        let scene = mesh_scene(dir.path(), &obj, mtl);
        let msg = load_err(&scene);
        assert!(msg.contains(&format!("m.mtl:{line}: ")) && msg.contains(want), "{mtl:?}: {msg}");
    }
}

#[test]
fn obj_index_zero_says_indices_start_at_one() {
    let dir = tempfile::tempdir().unwrap();
    let scene = mesh_scene(dir.path(), &format!("{TRIANGLE_OBJ}f 1 0 3\n"), "newmtl grey\n");
    let msg = load_err(&scene);
    assert!(msg.contains("m.obj:9:5: face vertex index 0 in `0`: OBJ indices start at 1"), "{msg}");
}

#[test]
fn tobj_errors_show_the_line_and_what_was_expected() {
    let dir = tempfile::tempdir().unwrap();
    for (obj, want) in [
        ("vn 1 2\n", "m.obj:3: bad OBJ statement `vn 1 2`: normal parse error; expected `vn x y z` with 3 numbers"),
        ("v 1 two 3\n", "bad OBJ statement `v 1 two 3`: position parse error; expected `v x y z` with numbers"),
        ("usemtl\n", "bad OBJ statement `usemtl`"),
    ] {
        let scene = mesh_scene(dir.path(), obj, "newmtl grey\n");
        let msg = load_err(&scene);
        assert!(msg.contains(want), "{obj:?}: {msg}");
    }
}

#[test]
fn byte_order_marks_are_accepted_in_every_text_format() {
    let dir = tempfile::tempdir().unwrap();
    let bom = "\u{feff}";
    write(dir.path(), "m.mtl", format!("{bom}newmtl grey\nKd 0.5 0.5 0.5\n"));
    write(dir.path(), "m.obj", format!("{bom}{TRIANGLE_OBJ}mtllib m.mtl\nusemtl grey\nf 1 2 3\n"));
    let toml = write(dir.path(), "scene.toml", format!("{bom}{CAMERA}[[meshes]]\nfile = \"m.obj\"\n"));
    let s = load_scene(&toml).unwrap();
    assert_eq!(s.triangles.len(), 1);
    assert_eq!(s.materials[s.triangles[0].material as usize].diffuse, Vec3::splat(0.5));
    let nff = write(dir.path(), "scene.nff", format!("{bom}{NFF}"));
    assert_eq!(load_scene(&nff).unwrap().spheres.len(), 1);
    // Positions after a BOM count from the character after it.
    let bad = write(dir.path(), "bad.toml", format!("{bom}{CAMERA}zoom = 1\n"));
    assert!(load_err(&bad).contains("bad.toml:6:1: unknown key `zoom`"));
}

#[test]
fn text_that_is_not_utf8_is_an_error_at_its_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = b"[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0] # caf\xe9\n".to_vec();
    bytes.extend_from_slice(b"width = 4\n");
    let p = write(dir.path(), "latin1.toml", &bytes);
    let msg = load_err(&p);
    assert!(msg.contains("latin1.toml:3:26: not UTF-8 text: byte 0xE9"), "{msg}");
    let p = write(dir.path(), "latin1.nff", b"v\nfrom 0 0 0 \xff\n");
    assert!(load_err(&p).contains("latin1.nff:2:12: not UTF-8 text: byte 0xFF"));
}

#[cfg(unix)]
#[test]
fn devices_fifos_and_folders_are_refused_by_name_for_every_input() {
    use std::os::unix::fs::symlink;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fifo = d.join("fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    symlink("/dev/zero", d.join("zero.nff")).unwrap();
    symlink("/dev/urandom", d.join("urandom.toml")).unwrap();
    symlink(&fifo, d.join("fifo.toml")).unwrap();
    symlink("/dev/zero", d.join("zero.obj")).unwrap();
    std::fs::create_dir(d.join("folder.toml")).unwrap();
    fails_with(d, &["info", "zero.nff"], true, "zero.nff: not a regular file (a character device)");
    fails_with(d, &["info", "urandom.toml"], true, "urandom.toml: not a regular file (a character device)");
    fails_with(d, &["info", "fifo.toml"], false, "fifo.toml: not a regular file (a FIFO)");
    fails_with(d, &["info", "folder.toml"], false, "folder.toml: not a regular file (a directory)");
    // Meshes, material libraries and textures the scene names.
    write(d, "t.obj", "mtllib fifo\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    write(d, "mesh.toml", format!("{CAMERA}[[meshes]]\nfile = \"zero.obj\"\n"));
    write(d, "mtl.toml", format!("{CAMERA}[[meshes]]\nfile = \"t.obj\"\n"));
    write(d, "tex.toml", format!("{CAMERA}[textures.t]\nfile = \"fifo\"\n"));
    fails_with(d, &["info", "mesh.toml"], true, "zero.obj: not a regular file (a character device)");
    fails_with(d, &["info", "mtl.toml"], false, "fifo: not a regular file (a FIFO)");
    fails_with(d, &["info", "tex.toml"], false, "fifo: not a regular file (a FIFO)");
    // Images compared by diff.
    fails_with(d, &["diff", "fifo", "/dev/zero"], true, "fifo: not a regular file (a FIFO)");
}

#[test]
fn a_symlink_to_a_regular_file_is_read() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "real.nff", NFF);
    #[cfg(unix)]
    std::os::unix::fs::symlink("real.nff", dir.path().join("link.nff")).unwrap();
    #[cfg(unix)]
    assert_eq!(load_scene(&dir.path().join("link.nff")).unwrap().spheres.len(), 1);
}

/// A PNG of `w`×`h` 8-bit grey pixels, all black (a few hundred kilobytes at most).
fn grey_png(path: &Path, w: u32, h: u32) {
    image::GrayImage::new(w, h).save(path).unwrap();
}

#[test]
fn textures_beyond_the_documented_size_are_refused_before_decoding() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 81 million pixels in a file of ~80 KB: 970 MB as texels.
    grey_png(&d.join("bomb.png"), 9000, 9000);
    grey_png(&d.join("wide.png"), 16385, 2);
    for (file, want) in [
        ("bomb.png", "bomb.png: texture is 9000x9000 pixels (81000000 pixels, 927.0 MiB as texels)"),
        ("wide.png", "wide.png: texture is 16385x2 pixels"),
    ] {
        let scene = write(d, "t.toml", format!("{CAMERA}[textures.t]\nfile = \"{file}\"\n"));
        let msg = load_err(&scene);
        assert!(msg.contains(want) && msg.contains("the largest texture octoray loads is 16384"), "{msg}");
    }
    // The header alone decides: a file whose pixel data is cut off still gets the size error.
    let bytes = std::fs::read(d.join("bomb.png")).unwrap();
    write(d, "cut.png", &bytes[..200]);
    let scene = write(d, "t.toml", format!("{CAMERA}[textures.t]\nfile = \"cut.png\"\n"));
    assert!(load_err(&scene).contains("texture is 9000x9000 pixels"));
    // The largest side is fine.
    grey_png(&d.join("edge.png"), 16384, 2);
    let scene =
        write(d, "t.toml", format!("{CAMERA}[textures.t]\nfile = \"edge.png\"\n[materials.m]\ntexture = \"t\"\n"));
    assert_eq!(load_scene(&scene).unwrap().textures[0].width, 16384);
}

#[test]
fn an_image_of_the_largest_size_is_an_error_saying_how_much_memory_it_needs() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "ball.nff", NFF);
    // 4 GiB of address space: far less than a 32768x32768 image takes.
    let args = ["render", "ball.nff", "--width", "32768", "--height", "32768", "-o", "big.png", "-q"];
    let o = octoray_limited(dir.path(), &args, Some(4 << 20), Duration::from_secs(60)).expect("fails at once");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{:?}: {err}", o.status);
    assert!(err.contains("a 32768x32768 render needs 15.0 GiB of memory"), "{err}");
    assert!(!dir.path().join("big.png").exists());
}

#[test]
fn memory_requests_beyond_the_machine_are_errors() {
    let e = octoray::memory::check_available("a test", u64::MAX / 2).unwrap_err().to_string();
    assert!(e.starts_with("a test needs 8388608.0 TiB of memory: "), "{e}");
    assert!(octoray::memory::check_available("a test", 1 << 20).is_ok());
}

#[test]
fn thread_counts_are_capped() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "ball.nff", NFF);
    for n in ["0", "1025", "100000"] {
        let want = format!("--threads {n}: expected a whole number from 1 to 1024");
        fails_with(dir.path(), &["render", "ball.nff", "--threads", n, "-q"], false, &want);
    }
    fails_with(dir.path(), &["sweep", "ball.nff", "--vary", "aa", "--threads", "5000"], false, "--threads 5000");
    let o =
        octoray_limited(dir.path(), &["render", "ball.nff", "--threads", "1024", "-q"], None, Duration::from_secs(60));
    assert!(o.unwrap().status.success());
}

#[cfg(unix)]
#[test]
fn a_cut_pipe_ends_the_output_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    let lights: String = (0..2000).map(|i| format!("l {i} 0 5\n")).collect();
    write(dir.path(), "many.nff", format!("{NFF}{lights}"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_octoray"))
        .args(["info", "many.nff"])
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // `| head -0`: the reader is gone before the first line
    let o = child.wait_with_output().unwrap();
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
    assert_eq!(o.status.signal(), Some(libc::SIGPIPE), "{:?}", o.status);
}

#[test]
fn toml_scene_parse_names_the_file_for_in_memory_text() {
    // The entry point the fuzz harness and tests use, with no file behind it.
    let e =
        toml_scene::parse("[camera]\neye = [0, 0, 1e30]\nlook_at = [0, 0, 0]\n", Path::new("mem.toml")).unwrap_err();
    assert_eq!(e.file.as_deref(), Some(Path::new("mem.toml")));
}
