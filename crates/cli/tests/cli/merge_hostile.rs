//! Parts a hostile user would hand `merge`: headers whose sizes overflow, relabelled to another
//! image than the one they were rendered for, beyond the image limits, FIFOs and folders; and
//! the jobs of images narrower than a preview. Each gets its exact error, or merges into the
//! one render's bytes.

use super::octoray;
use octoray::scene::Digest;
use serde_json::Value;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

#[track_caller]
fn ok(args: &str, dir: &Path) {
    let v: Vec<&str> = args.split_whitespace().collect();
    let o = octoray(&v, dir);
    assert!(o.status.success(), "octoray {args}: {}", String::from_utf8_lossy(&o.stderr));
}

/// `merge PARTS -o x.png` fails with exactly `message`, exit 2, and writes nothing.
#[track_caller]
fn merge_fails(dir: &Path, parts: &str, message: &str) {
    let mut v: Vec<&str> = vec!["merge"];
    v.extend(parts.split_whitespace());
    v.extend(["-o", "x.png"]);
    let o = octoray(&v, dir);
    assert_eq!(o.status.code(), Some(2), "merge {parts}: {:?}", o.status);
    assert_eq!(String::from_utf8_lossy(&o.stderr).trim_end(), message, "merge {parts}");
    assert!(!dir.join("x.png").exists(), "merge {parts} wrote x.png");
}

/// A part's header JSON, its body and the bytes rebuilt from a header and a body (lengths and
/// checksum made to agree, as a careful forger would).
fn split(bytes: &[u8]) -> (Value, Vec<u8>) {
    let h = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json = serde_json::from_slice(&bytes[16..16 + h]).unwrap();
    (json, bytes[16 + h..bytes.len() - 8].to_vec())
}

fn join(json: &Value, body: &[u8]) -> Vec<u8> {
    let text = serde_json::to_vec(json).unwrap();
    let mut out = b"OCTOPART".to_vec();
    out.extend_from_slice(&1u32.to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(&text);
    out.extend_from_slice(body);
    let sum = Digest::of(&out).word();
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// Sets setting `key` of a header and its fingerprint to match.
fn set_setting(json: &mut Value, key: &str, value: &str) {
    let settings = json["settings"].as_array_mut().unwrap();
    for pair in settings.iter_mut() {
        if pair[0] == key {
            pair[1] = value.into();
        }
    }
    let mut text = String::from("octoray fingerprint 1\n");
    for pair in json["settings"].as_array().unwrap() {
        text.push_str(&format!("{}={}\n", pair[0].as_str().unwrap(), pair[1].as_str().unwrap()));
    }
    for i in json["inputs"].as_array().unwrap() {
        text.push_str(&format!("input {} {}\n", i["bytes"], i["digest"].as_str().unwrap()));
    }
    json["fingerprint"] = Digest::of(text.as_bytes()).hex().into();
}

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(crate::repo().join("scenes/soft_shadow.toml"), dir.path().join("ss.toml")).unwrap();
    ok("render ss.toml -q --width 64 --height 48 --region 0,0,64,32 -o a.partial", dir.path());
    dir
}

#[test]
fn headers_beyond_the_image_limits_or_relabelled_are_refused() {
    let dir = setup();
    let d = dir.path();
    let (json, body) = split(&std::fs::read(d.join("a.partial")).unwrap());
    // 2³¹ × 2³⁰ pixels of 24 bytes: 2⁶⁴ × 3, which wraps to 0, so a body of 0 bytes "fits".
    let mut huge = json.clone();
    huge["image"] = serde_json::json!([1u64 << 31, 1u64 << 30]);
    huge["region"] = serde_json::json!([0, 0, 1u64 << 31, 1u64 << 30]);
    std::fs::write(d.join("huge.partial"), join(&huge, &[])).unwrap();
    merge_fails(
        d,
        "huge.partial",
        "error: huge.partial: corrupt header: image 2147483648x1073741824 with aa 1: out of range (images of 1 to 32768 pixels a side, aa 1 to 64)",
    );
    // A whole-frame part of 40000×1, its settings and fingerprint made to agree.
    let mut wide = json.clone();
    wide["image"] = serde_json::json!([40000, 1]);
    wide["region"] = serde_json::json!([0, 0, 40000, 1]);
    set_setting(&mut wide, "width", "40000");
    set_setting(&mut wide, "height", "1");
    std::fs::write(d.join("wide.partial"), join(&wide, &vec![0u8; 40000 * 24])).unwrap();
    merge_fails(
        d,
        "wide.partial",
        "error: wide.partial: corrupt header: image 40000x1 with aa 1: out of range (images of 1 to 32768 pixels a side, aa 1 to 64)",
    );
    // Rows 0..32 of 64×48, relabelled as the whole of a 64×32 image: the fingerprint's digest
    // covers the settings, which still say 48 rows.
    let mut relabelled = json.clone();
    relabelled["image"] = serde_json::json!([64, 32]);
    std::fs::write(d.join("relabelled.partial"), join(&relabelled, &body)).unwrap();
    merge_fails(
        d,
        "relabelled.partial",
        "error: relabelled.partial: corrupt header: its height is 32, but its fingerprinted settings say height 48",
    );
    let mut aa = json.clone();
    aa["aa"] = 2.into();
    std::fs::write(d.join("aa.partial"), join(&aa, &body)).unwrap();
    merge_fails(
        d,
        "aa.partial",
        "error: aa.partial: corrupt header: its aa is 2, but its fingerprinted settings say aa 1",
    );
    // The unforged part is fine as it is: the checks above are the header's, not the helpers'.
    std::fs::write(d.join("same.partial"), join(&json, &body)).unwrap();
    assert_eq!(std::fs::read(d.join("same.partial")).unwrap(), std::fs::read(d.join("a.partial")).unwrap());
    // A header length beyond the largest header.
    let mut long = std::fs::read(d.join("a.partial")).unwrap();
    long[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    std::fs::write(d.join("long.partial"), long).unwrap();
    merge_fails(
        d,
        "long.partial",
        "error: long.partial: corrupt: its header says the header is 4294967295 bytes, more than the 64.0 MiB a header can be",
    );
}

#[cfg(unix)]
#[test]
fn fifos_and_folders_given_as_parts_are_refused_at_once() {
    let dir = setup();
    let d = dir.path();
    assert!(Command::new("mkfifo").arg(d.join("fifo.partial")).status().unwrap().success());
    std::fs::create_dir(d.join("folder.partial")).unwrap();
    let start = Instant::now();
    merge_fails(
        d,
        "fifo.partial",
        "error: fifo.partial: not a regular file (a FIFO): octoray reads only regular files",
    );
    assert!(start.elapsed() < Duration::from_secs(20), "merge waited on the FIFO");
    merge_fails(
        d,
        "a.partial folder.partial",
        "error: folder.partial: not a regular file (a directory): octoray reads only regular files",
    );
}

#[test]
fn jobs_of_images_narrower_than_a_preview_merge_into_the_render() {
    let dir = setup();
    let d = dir.path();
    // A 7×100 image, and --height 2 on a 64×48 scene (its width follows: 3).
    for (size, name) in [("--width 7 --height 100", "narrow"), ("--height 2", "low")] {
        ok(&format!("render ss.toml -q {size} --job 0/2 -o {name}0.partial"), d);
        ok(&format!("render ss.toml -q {size} --job 1/2 -o {name}1.partial"), d);
        ok(&format!("merge -q {name}0.partial {name}1.partial -o {name}.png"), d);
        ok(&format!("render ss.toml -q {size} -o {name}_whole.png"), d);
        let (a, b) = (std::fs::read(d.join(format!("{name}.png"))), std::fs::read(d.join(format!("{name}_whole.png"))));
        assert_eq!(a.unwrap(), b.unwrap(), "{name}: the merged jobs differ from the render");
    }
}
