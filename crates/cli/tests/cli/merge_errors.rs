//! Every refusal of `render --job`/`--samples` and `merge`: its exact message, a non-zero exit
//! and no output file.

use super::octoray;
use std::path::Path;

fn ok(args: &[&str], dir: &Path) {
    let o = octoray(args, dir);
    assert!(o.status.success(), "octoray {}: {}", args.join(" "), String::from_utf8_lossy(&o.stderr));
}

/// `args` must fail with exactly `message` and leave neither `output` nor a temporary file.
fn fails(dir: &Path, args: &str, output: &str, message: &str) {
    let v: Vec<&str> = args.split_whitespace().collect();
    let o = octoray(&v, dir);
    assert!(!o.status.success(), "octoray {args} succeeded");
    assert_eq!(String::from_utf8_lossy(&o.stderr).trim_end(), message, "octoray {args}");
    assert!(!dir.join(output).exists(), "octoray {args} left {output}");
    let temps: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".octoray-"))
        .collect();
    assert!(temps.is_empty(), "octoray {args} left {temps:?}");
}

/// A folder with soft_shadow as ss.toml and parts of it rendered at 64×48, aa 4: rows a.partial
/// (rows 0..32) and b.partial (32..48), samples s05 (0..5), s316 (3..16), s616 (6..16); small.partial
/// (a 32×48 image), aa2.partial (aa 2) and img.png.
fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = crate::repo().join("scenes/soft_shadow.toml");
    std::fs::copy(scene, d.join("ss.toml")).unwrap();
    for args in [
        "--width 64 --aa 4 --region 0,0,64,32 -o a.partial",
        "--width 64 --aa 4 --region 0,32,64,48 -o b.partial",
        "--width 64 --aa 4 --samples 0..5 -o s05.partial",
        "--width 64 --aa 4 --samples 3..16 -o s316.partial",
        "--width 64 --aa 4 --samples 6..16 -o s616.partial",
        "--width 32 --aa 4 --job 1/2 -o small.partial",
        "--width 64 --aa 2 --job 1/2 -o aa2.partial",
        "--width 64 -o img.png",
    ] {
        let mut v = vec!["render", "ss.toml", "-q", "--height", "48"];
        v.extend(args.split_whitespace());
        ok(&v, d);
    }
    dir
}

#[test]
fn render_refuses_bad_jobs_and_sample_ranges() {
    let dir = setup();
    let d = dir.path();
    let cases = [
        (
            "render ss.toml --job 2/2 -o x.partial",
            "error: --job `2/2`: K must be less than N (jobs are numbered 0 to 1)",
        ),
        (
            "render ss.toml --job 5/2 -o x.partial",
            "error: --job `5/2`: K must be less than N (jobs are numbered 0 to 1)",
        ),
        ("render ss.toml --job 0/0 -o x.partial", "error: --job `0/0`: N must be at least 1"),
        ("render ss.toml --job 1 -o x.partial", "error: --job `1`: expected K/N (job K of N, K from 0 to N-1)"),
        ("render ss.toml --job a/b -o x.partial", "error: --job `a/b`: expected K/N with whole numbers K and N"),
        ("render ss.toml --job=-1/2 -o x.partial", "error: --job `-1/2`: expected K/N with whole numbers K and N"),
        (
            "render ss.toml --job 0/2 --region 0,0,8,8 -o x.partial",
            "error: --job cannot be combined with --region: a job renders its own band of the frame",
        ),
        (
            "render ss.toml --split samples -o x.partial",
            "error: --split needs --job K/N: it says how the frame is split into the N jobs",
        ),
        (
            "render ss.toml --bands equal -o x.partial",
            "error: --bands chooses the bands of --job with --split rows: give it with --job, or leave it out",
        ),
        (
            "render ss.toml --job 0/2 --split samples --bands equal -o x.partial",
            "error: --bands chooses the bands of --job with --split rows: give it with --job, or leave it out",
        ),
        (
            "render ss.toml --job 0/2 --split samples --samples 0..1 -o x.partial",
            "error: --samples cannot be combined with --split samples: the job's samples are its share of the grid",
        ),
        (
            "render ss.toml --job 0/2 -o x.png",
            "error: x.png: --job renders part of a frame: expected -o FILE.partial, for octoray merge to put together",
        ),
        (
            "render ss.toml --samples 0..1 -o x.png",
            "error: x.png: --samples renders part of a frame: expected -o FILE.partial, for octoray merge to put together",
        ),
        (
            "render ss.toml --aa 4 --samples 0..17 -o x.partial",
            "error: --samples `0..17`: expected A..B, the AA samples A <= s < B of the 4x4 grid (0 <= A < B <= 16)",
        ),
        (
            "render ss.toml --aa 4 --samples 5..5 -o x.partial",
            "error: --samples `5..5`: expected A..B, the AA samples A <= s < B of the 4x4 grid (0 <= A < B <= 16)",
        ),
        (
            "render ss.toml --samples 1-3 -o x.partial",
            "error: --samples `1-3`: expected A..B, the AA samples A <= s < B of the 1x1 grid (0 <= A < B <= 1)",
        ),
        (
            "render ss.toml --aa 2 --job 0/5 --split samples -o x.partial",
            "error: --job 0/5 --split samples: 5 jobs, but the 2x2 AA grid has only 4 samples (use at most 4 jobs, a larger --aa, or the default split by rows)",
        ),
        (
            "render ss.toml --height 4 --job 0/5 -o x.partial",
            "error: --job 0/5: 5 jobs, but the image has only 4 rows (use at most 4 jobs, or --split samples)",
        ),
        (
            "render ss.toml --check-reference -o x.partial",
            "error: --check-reference compares images: it cannot be combined with a .partial output",
        ),
    ];
    for (args, message) in cases {
        let out = args.split_whitespace().last().unwrap();
        fails(d, args, out, message);
    }
}

#[test]
fn merge_refuses_parts_that_do_not_make_the_frame() {
    let dir = setup();
    let d = dir.path();
    let cases = [
        ("merge -o x.png", "error: merge: no parts given: expected one or more .partial files"),
        (
            "merge img.png -o x.png",
            "error: img.png: not an octoray partial file (it does not start with `OCTOPART`): merge takes the .partial files that `octoray render --job` writes",
        ),
        (
            "merge a.partial small.partial -o x.png",
            "error: small.partial: a part of a 32x48 image, but a.partial is of a 64x48 image: parts of different renders do not merge",
        ),
        (
            "merge a.partial aa2.partial -o x.png",
            "error: aa2.partial: rendered from other settings or files than a.partial: aa 2 here, 4 there; parts of different renders do not merge",
        ),
        (
            "merge a.partial a.partial b.partial -o x.png",
            "error: a.partial: covers the same pixels and samples as a.partial (rows 0..32): a part given twice?",
        ),
        ("merge a.partial -o x.png", "error: merge: the parts leave a gap: no part covers rows 32..48"),
        ("merge b.partial -o x.png", "error: merge: the parts leave a gap: no part covers rows 0..32"),
        (
            "merge s05.partial s316.partial -o x.png",
            "error: s316.partial: overlaps s05.partial: both cover samples 3..5",
        ),
        (
            "merge s05.partial a.partial -o x.png",
            "error: a.partial: overlaps s05.partial: both cover rows 0..32, samples 0..5",
        ),
        ("merge s05.partial s616.partial -o x.png", "error: merge: the parts leave a gap: no part covers samples 5..6"),
        (
            "merge s05.partial s616.partial --partial -o x.partial",
            "error: merge: the parts leave a gap of the box they span (rows 0..48, columns 0..64, samples 0..16): no part covers samples 5..6",
        ),
        (
            "merge a.partial b.partial -o x.jpg",
            "error: x.jpg: unknown output format: expected .png (8-bit), .pfm or .exr (linear float), or .partial with \
             --partial (a bigger part)",
        ),
        (
            "merge a.partial b.partial --partial -o x.png",
            "error: x.png: merge --partial writes a partial file: expected a .partial name",
        ),
        (
            "merge a.partial b.partial -o x.partial",
            "error: x.partial: merge writes an image (.png, .pfm or .exr): add --partial to write a bigger part instead",
        ),
        ("merge nothere.partial -o x.png", "error: nothere.partial: file not found"),
    ];
    for (args, message) in cases {
        let out = args.split_whitespace().last().unwrap();
        fails(d, args, out, message);
    }
}

#[test]
fn merge_refuses_truncated_corrupt_and_foreign_parts() {
    let dir = setup();
    let d = dir.path();
    let good = std::fs::read(d.join("b.partial")).unwrap();
    let header = 16 + u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
    let n = good.len();
    let write = |name: &str, bytes: &[u8]| std::fs::write(d.join(name), bytes).unwrap();
    write("short.partial", &good[..n - 1]);
    write("half.partial", &good[..header + 100]);
    write("head.partial", &good[..40]);
    write("tiny.partial", &good[..5]);
    write("long.partial", &[&good[..], b"x"].concat());
    let mut flipped = good.clone();
    flipped[header + 1000] ^= 0x10;
    write("flipped.partial", &flipped);
    let mut version = good.clone();
    version[8] = 9;
    write("v9.partial", &version);
    let mut json = good.clone();
    json[16] = b'[';
    write("json.partial", &json);
    let want = n;
    let cases = [
        ("short.partial", format!("error: short.partial: truncated: {} bytes, expected {want} for its region", n - 1)),
        ("half.partial", format!("error: half.partial: truncated: {} bytes, expected {want} for its region", header + 100)),
        (
            "head.partial",
            format!("error: head.partial: truncated: 40 bytes, but its header says the header alone is {} bytes", header - 16),
        ),
        ("tiny.partial", "error: tiny.partial: not an octoray partial file (it does not start with `OCTOPART`): merge takes the .partial files that `octoray render --job` writes".into()),
        ("long.partial", format!("error: long.partial: corrupt: {} bytes, expected {want} for its region", n + 1)),
        ("flipped.partial", "error: flipped.partial: corrupt: its checksum does not match its contents".into()),
        ("v9.partial", "error: v9.partial: partial file format version 9: this octoray reads version 1".into()),
    ];
    for (part, message) in &cases {
        fails(d, &format!("merge a.partial {part} -o x.png"), "x.png", message);
    }
    let o = octoray(&["merge", "a.partial", "json.partial", "-o", "x.png"], d);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.starts_with("error: json.partial: corrupt header: "), "{e}");
    assert!(!d.join("x.png").exists());
}

#[test]
fn merge_names_the_input_file_that_differs() {
    let dir = setup();
    let d = dir.path();
    let text = std::fs::read_to_string(d.join("ss.toml")).unwrap();
    std::fs::write(d.join("ss.toml"), format!("{text}\n# edited\n")).unwrap();
    ok(
        &[
            "render",
            "ss.toml",
            "-q",
            "--width",
            "64",
            "--height",
            "48",
            "--aa",
            "4",
            "--job",
            "1/2",
            "-o",
            "edited.partial",
        ],
        d,
    );
    let o = octoray(&["merge", "a.partial", "edited.partial", "-o", "x.png"], d);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.starts_with("error: edited.partial: rendered from other settings or files than a.partial: input file 1 (ss.toml) differs: "),
        "{e}"
    );
    assert!(!d.join("x.png").exists());
}

#[test]
fn merge_never_writes_over_one_of_its_parts() {
    let dir = setup();
    let d = dir.path();
    let before = std::fs::read(d.join("a.partial")).unwrap();
    let o = octoray(&["merge", "a.partial", "b.partial", "--partial", "-o", "a.partial"], d);
    assert!(!o.status.success(), "merge onto one of its parts succeeded");
    let msg = String::from_utf8_lossy(&o.stderr);
    assert!(msg.trim_end().ends_with("one of the parts being merged: refusing (choose another output file)"), "{msg}");
    assert_eq!(std::fs::read(d.join("a.partial")).unwrap(), before, "the part was changed");
}
