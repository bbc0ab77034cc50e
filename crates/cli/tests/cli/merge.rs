//! `render --job`, `--samples`, `.partial` outputs and `merge`: the merge of a frame's parts is
//! the same bytes as one render of it, for both splits, on every scene; merges nest; samples
//! added later complete a frame; partial files are deterministic; every refusal says why and
//! leaves no output.

use super::{octoray, stderr};
use std::path::Path;

const SIZE: [&str; 4] = ["--width", "64", "--height", "48"];

/// Runs octoray and checks it succeeded.
fn ok(args: &[&str], dir: &Path) {
    let o = octoray(args, dir);
    assert!(o.status.success(), "octoray {}: {}", args.join(" "), stderr(&o));
}

fn scene(name: &str) -> String {
    crate::repo().join("scenes").join(name).display().to_string()
}

fn bytes(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Renders `scene` whole and as N = 3 and 5 jobs of both splits; each merge must be the
/// whole render's bytes.
fn merges_equal_render(scene_file: &str) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sc = scene(scene_file);
    let base: Vec<&str> = [&sc as &str, "--aa", "3", "-q"].into_iter().chain(SIZE).collect();
    let with = |extra: &[&str]| -> Vec<String> {
        ["render"].iter().chain(&base).chain(extra).map(|s| s.to_string()).collect()
    };
    let run = |v: Vec<String>| ok(&v.iter().map(String::as_str).collect::<Vec<_>>(), d);
    run(with(&["-o", "whole.png"]));
    for n in [3, 5] {
        for split in ["rows", "samples"] {
            let mut parts = Vec::new();
            for k in 0..n {
                let part = format!("{split}-{k}.partial");
                run(with(&["--job", &format!("{k}/{n}"), "--split", split, "-o", &part]));
                parts.push(part);
            }
            let out = format!("merged-{split}-{n}.png");
            let mut args: Vec<&str> = vec!["merge", "-q", "-o", &out];
            args.extend(parts.iter().map(String::as_str));
            ok(&args, d);
            assert!(bytes(d, &out) == bytes(d, "whole.png"), "{scene_file}: {n} jobs split by {split} differ");
        }
    }
}

#[test]
fn merge_equals_render_on_the_main_scenes() {
    for s in ["cols238.toml", "glossy_balls.toml", "soft_shadow.toml", "sphereflake.nff"] {
        merges_equal_render(s);
    }
}

#[test]
fn merge_equals_render_on_the_bench_scenes() {
    let dir = crate::repo().join("scenes/bench");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml") || n.ends_with(".nff"))
        .collect();
    names.sort();
    assert!(names.len() >= 11);
    for n in names {
        merges_equal_render(&format!("bench/{n}"));
    }
}

#[test]
fn merge_equals_render_on_the_hard_scenes() {
    let dir = crate::repo().join("scenes/hard");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 7);
    for n in names {
        merges_equal_render(&format!("hard/{n}"));
    }
}

/// Five row jobs of soft_shadow in `d` (part-0..4.partial) and the whole render (whole.png,
/// whole.exr, whole.partial) at --aa 4.
fn five_jobs(d: &Path) {
    let sc = scene("soft_shadow.toml");
    let render = |extra: &[&str]| {
        let mut a = vec!["render", &sc as &str, "--aa", "4", "-q"];
        a.extend(SIZE);
        a.extend(extra);
        ok(&a, d);
    };
    for out in ["whole.png", "whole.exr", "whole.partial"] {
        render(&["-o", out]);
    }
    for k in 0..5 {
        render(&["--job", &format!("{k}/5"), "-o", &format!("part-{k}.partial")]);
    }
}

#[test]
fn partial_merges_nest_into_trees() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    five_jobs(d);
    ok(&["merge", "--partial", "-q", "-o", "a.partial", "part-1.partial", "part-0.partial"], d);
    ok(&["merge", "--partial", "-q", "-o", "b.partial", "part-2.partial", "part-4.partial", "part-3.partial"], d);
    ok(&["merge", "-q", "-o", "tree.png", "b.partial", "a.partial"], d);
    assert!(bytes(d, "tree.png") == bytes(d, "whole.png"));
    ok(&["merge", "-q", "-o", "tree.exr", "a.partial", "b.partial"], d);
    assert!(bytes(d, "tree.exr") == bytes(d, "whole.exr"));
    // The whole frame as one part, merged alone; and that part is the whole render's own
    // .partial, byte for byte.
    ok(&["merge", "--partial", "-q", "-o", "all.partial", "a.partial", "b.partial"], d);
    ok(&["merge", "-q", "-o", "one.png", "all.partial"], d);
    assert!(bytes(d, "one.png") == bytes(d, "whole.png"));
    assert!(bytes(d, "all.partial") == bytes(d, "whole.partial"));
}

#[test]
fn samples_added_later_complete_the_frame() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sc = scene("glossy_balls.toml");
    let render = |extra: &[&str]| {
        let mut a = vec!["render", &sc as &str, "--aa", "4", "-q"];
        a.extend(SIZE);
        a.extend(extra);
        ok(&a, d);
    };
    render(&["-o", "whole.png"]);
    render(&["--samples", "0..9", "-o", "first.partial"]);
    render(&["--samples", "9..16", "-o", "more.partial"]);
    ok(&["merge", "-q", "-o", "merged.png", "first.partial", "more.partial"], d);
    assert!(bytes(d, "merged.png") == bytes(d, "whole.png"));
    // Samples split again by rows (bands of a part of the grid) merge as well.
    render(&["--samples", "9..16", "--job", "0/2", "-o", "more-0.partial"]);
    render(&["--samples", "9..16", "--job", "1/2", "-o", "more-1.partial"]);
    ok(&["merge", "-q", "-o", "mixed.png", "first.partial", "more-1.partial", "more-0.partial"], d);
    assert!(bytes(d, "mixed.png") == bytes(d, "whole.png"));
}

#[test]
fn partial_files_are_the_same_bytes_for_any_threads_tile_size_and_engine() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sc = scene("cols238.toml");
    let variants: [&[&str]; 5] = [
        &["--threads", "1"],
        &["--threads", "2"],
        &["--threads", "3", "--queue-capacity", "64", "--tile-size", "7"],
        &["--engine", "scalar", "--threads", "2"],
        &["--threads", "1"],
    ];
    for (split, job) in [("rows", "1/3"), ("samples", "2/3")] {
        let mut first: Option<Vec<u8>> = None;
        for (i, v) in variants.iter().enumerate() {
            let out = format!("{split}-{i}.partial");
            let mut a = vec!["render", &sc as &str, "--aa", "2", "-q", "--job", job, "--split", split, "-o", &out];
            a.extend(SIZE);
            a.extend(v.iter());
            ok(&a, d);
            let b = bytes(d, &out);
            match &first {
                None => first = Some(b),
                Some(f) => assert!(&b == f, "{split} job {job} with {v:?} differs"),
            }
        }
    }
}

#[test]
fn equal_bands_merge_into_the_same_image_and_differ_from_balanced_ones() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sc = scene("glossy_balls.toml");
    let render = |extra: &[&str]| {
        let mut args = vec!["render", &sc as &str, "-q", "--width", "64"];
        args.extend(extra);
        ok(&args, d);
    };
    render(&["-o", "whole.png"]);
    let mut parts = Vec::new();
    for k in 0..3 {
        let (equal, balanced) = (format!("equal-{k}.partial"), format!("balanced-{k}.partial"));
        render(&["--job", &format!("{k}/3"), "--bands", "equal", "-o", &equal]);
        render(&["--job", &format!("{k}/3"), "--bands", "balanced", "-o", &balanced]);
        parts.push(equal);
    }
    // glossy_balls' cost sits in the middle rows: balanced bands are not equal ones.
    assert!(bytes(d, "equal-0.partial") != bytes(d, "balanced-0.partial"), "the balanced band is the equal one");
    let mut args: Vec<&str> = vec!["merge", "-q", "-o", "merged.png"];
    args.extend(parts.iter().map(String::as_str));
    ok(&args, d);
    assert!(bytes(d, "merged.png") == bytes(d, "whole.png"), "equal bands do not make the frame");
}
