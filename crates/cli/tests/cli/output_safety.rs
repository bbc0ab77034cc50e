//! Nothing the user had is lost: an output never replaces one of the run's inputs, a symlinked
//! output is written through, bad output folders and `--stats` paths are found before the
//! render, and an interrupted write leaves no temporary file behind.

use super::{octoray, stderr};
use std::path::{Path, PathBuf};
use std::process::Command;

const CAMERA: &str = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nwidth = 16\nheight = 12\n";
const NFF: &str = "v\nfrom 0 -5 1\nat 0 0 0.5\nup 0 0 1\nangle 40\nresolution 16 12\nl 3 -3 5\ns 0 0 0.5 0.5\n";

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[track_caller]
fn refused(dir: &Path, args: &[&str], want: &str) {
    let o = octoray(args, dir);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert!(stderr(&o).contains(want), "{args:?}: expected `{want}` in: {}", stderr(&o));
}

fn partials(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".octoray-"))
        .collect()
}

/// A scene with a texture (`tex.png`), a mesh (`m.obj`) and its MTL file (`m.mtl`).
fn textured_scene(dir: &Path) -> PathBuf {
    image::RgbImage::from_pixel(4, 4, image::Rgb([200, 100, 50])).save(dir.join("tex.png")).unwrap();
    write(dir, "m.mtl", "newmtl a\nKd 0.5 0.5 0.5\nmap_Kd tex.png\n");
    write(dir, "m.obj", "mtllib m.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
    let scene = format!(
        "{CAMERA}[textures.t]\nfile = \"tex.png\"\n[materials.m]\ntexture = \"t\"\n\
         [[spheres]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n[[meshes]]\nfile = \"m.obj\"\n\
         [[lights]]\ntype = \"point\"\nposition = [3, 3, 3]\n"
    );
    write(dir, "scene.toml", scene)
}

#[test]
fn the_scene_records_every_file_it_read() {
    let dir = tempfile::tempdir().unwrap();
    let scene = octoray::formats::load_scene(&textured_scene(dir.path())).unwrap();
    let names: Vec<String> =
        scene.inputs.iter().map(|p| p.path.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["scene.toml", "tex.png", "m.obj", "m.mtl"]);
}

#[test]
fn output_onto_an_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    textured_scene(d);
    let tex = std::fs::read(d.join("tex.png")).unwrap();
    refused(
        d,
        &["render", "scene.toml", "-o", "tex.png", "-q"],
        "-o would replace tex.png, one of the scene's input files",
    );
    // Another spelling of the same file, and a hard link to it.
    refused(d, &["render", "scene.toml", "-o", "./sub/../tex.png", "-q"], "the folder ./sub/.. does not exist");
    std::fs::create_dir(d.join("sub")).unwrap();
    refused(d, &["render", "scene.toml", "-o", "./sub/../tex.png", "-q"], "-o would replace");
    std::fs::hard_link(d.join("tex.png"), d.join("hard.png")).unwrap();
    refused(d, &["render", "scene.toml", "-o", "hard.png", "-q"], "-o would replace tex.png");
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("tex.png", d.join("link.png")).unwrap();
        refused(d, &["render", "scene.toml", "-o", "link.png", "-q"], "(through the symlink to");
        std::os::unix::fs::symlink("scene.toml", d.join("scene.json")).unwrap();
        refused(
            d,
            &["render", "scene.toml", "-o", "x.png", "--stats", "scene.json", "-q"],
            "--stats would replace scene.toml",
        );
    }
    assert_eq!(std::fs::read(d.join("tex.png")).unwrap(), tex);
    assert!(!d.join("x.png").exists(), "nothing was rendered");
    #[cfg(unix)]
    {
        // --stats through a symlink to -o's file, whether or not that file is there yet.
        std::os::unix::fs::symlink("x.png", d.join("x.json")).unwrap();
        let want = "error: x.json: --stats would replace x.png (through the symlink to x.png), one of the scene's input \
                    files and the image: refusing (choose another output file)";
        for _ in 0..2 {
            let o = octoray(&["render", "scene.toml", "-o", "x.png", "--stats", "x.json", "-q"], d);
            assert_eq!((o.status.code(), stderr(&o).trim_end()), (Some(2), want));
            write(d, "x.png", "the image the user had");
        }
        assert_eq!(std::fs::read(d.join("x.png")).unwrap(), b"the image the user had");
    }
    // The texture the MTL file names is an input too.
    std::fs::rename(d.join("tex.png"), d.join("tex2.png")).unwrap();
    write(d, "m.mtl", "newmtl a\nmap_Kd tex2.png\n");
    write(d, "mesh.toml", format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\n"));
    refused(d, &["render", "mesh.toml", "-o", "tex2.png", "-q"], "-o would replace");
}

#[test]
fn heatmap_onto_a_compared_image_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "ball.nff", NFF);
    assert!(octoray(&["render", "ball.nff", "-o", "a.png", "-q"], d).status.success());
    assert!(octoray(&["render", "ball.nff", "-o", "b.png", "-q", "--seed", "3"], d).status.success());
    let a = std::fs::read(d.join("a.png")).unwrap();
    refused(
        d,
        &["diff", "a.png", "b.png", "--heatmap", "a.png"],
        "--heatmap would replace a.png, one of the images compared",
    );
    assert_eq!(std::fs::read(d.join("a.png")).unwrap(), a);
}

#[cfg(unix)]
#[test]
fn output_through_a_symlink_writes_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "ball.nff", NFF);
    std::fs::create_dir(d.join("real")).unwrap();
    write(d, "real/out.png", "old");
    std::os::unix::fs::symlink("real/out.png", d.join("link.png")).unwrap();
    // A dangling link is followed too: its target is created.
    std::os::unix::fs::symlink("real/new.png", d.join("dangling.png")).unwrap();
    for link in ["link.png", "dangling.png"] {
        let o = octoray(&["render", "ball.nff", "-o", link, "-q"], d);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(std::fs::symlink_metadata(d.join(link)).unwrap().file_type().is_symlink(), "{link} is still a link");
    }
    for target in ["real/out.png", "real/new.png"] {
        assert_eq!(image::open(d.join(target)).unwrap().width(), 16, "{target} was written");
    }
    assert!(partials(&d.join("real")).is_empty() && partials(d).is_empty());
}

#[test]
fn bad_output_folders_and_stats_paths_are_found_before_the_render() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "ball.nff", NFF);
    write(d, "file.txt", "not a folder");
    std::fs::create_dir(d.join("folder.png")).unwrap();
    refused(
        d,
        &["render", "ball.nff", "-o", "missing/out.png", "-q"],
        "missing/out.png: -o: the folder missing does not exist",
    );
    refused(d, &["render", "ball.nff", "-o", "file.txt/out.png", "-q"], "-o: file.txt is not a folder");
    refused(d, &["render", "ball.nff", "-o", "folder.png", "-q"], "folder.png: -o names a directory");
    refused(
        d,
        &["render", "ball.nff", "-o", "out.png", "--stats", "missing/s.json", "-q"],
        "--stats: the folder missing does not exist",
    );
    // The image was not rendered and written before the --stats path failed.
    assert!(!d.join("out.png").exists());
    refused(d, &["sweep", "ball.nff", "--vary", "aa", "--values", "1", "-o", "file.txt"], "file.txt");
}

#[cfg(unix)]
#[test]
fn a_stale_temporary_file_of_a_killed_run_is_removed_by_the_next() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "ball.nff", NFF);
    // A process that has ended: its pid is free (and not reused this soon).
    let mut gone = Command::new("true").spawn().unwrap();
    let dead = gone.id();
    gone.wait().unwrap();
    let alive = std::process::id();
    let stale = format!(".octoray-out.png.{dead}.AbC123.partial");
    let live = format!(".octoray-out.png.{alive}.XyZ789.partial");
    let other = format!(".octoray-other.png.{dead}.QwE456.partial");
    for n in [&stale, &live, &other] {
        write(d, n, "partial");
    }
    let o = octoray(&["render", "ball.nff", "-o", "out.png", "-q"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut left = partials(d);
    left.sort();
    let mut want = vec![live, other];
    want.sort();
    assert_eq!(left, want, "only the dead run's file for this output goes");
}

#[cfg(unix)]
#[test]
fn an_interrupted_write_leaves_no_temporary_file() {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "ball.nff", NFF);
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // A large PFM: long enough a write to be caught in the middle.
        let mut child = Command::new(env!("CARGO_BIN_EXE_octoray"))
            .args(["render", "ball.nff", "--width", "4000", "--height", "3000", "-o", "big.pfm", "-q"])
            .current_dir(d)
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        while partials(d).is_empty() && child.try_wait().unwrap().is_none() {
            assert!(start.elapsed().as_secs() < 120, "no temporary file appeared");
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        // SAFETY: signalling the child this test started.
        unsafe { libc::kill(child.id() as libc::pid_t, signal) };
        let status = child.wait().unwrap();
        if status.success() {
            // The write finished first: nothing to test this time.
            std::fs::remove_file(d.join("big.pfm")).unwrap();
            continue;
        }
        assert_eq!(status.signal(), Some(signal), "{status:?}");
        assert!(partials(d).is_empty(), "left behind: {:?}", partials(d));
        assert!(!d.join("big.pfm").exists());
    }
}
