//! The messages of the documented limits (docs/scene-format.md, "Limits") that the other
//! tests do not reach: files beyond their size cap, images read back beyond 32768 a side, the
//! TOML head beyond 16 MiB, TOML's duplicate key between the head and a streamed array, a table
//! below a streamed element, a symlink loop as output.

use octoray::formats::{image_out::read_image, load_scene, texture_io::read_texels, toml_scene};
use std::path::{Path, PathBuf};

const CAMERA: &str = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n";

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// A sparse file of `len` bytes: no disk used, no time spent.
fn sparse(dir: &Path, name: &str, len: u64) -> PathBuf {
    let p = dir.join(name);
    std::fs::File::create(&p).unwrap().set_len(len).unwrap();
    p
}

fn toml_err(src: &str) -> String {
    toml_scene::parse(src, Path::new("s.toml")).map(drop).unwrap_err().to_string()
}

#[test]
fn files_beyond_their_cap_are_refused_before_reading() {
    let dir = tempfile::tempdir().unwrap();
    let big = sparse(dir.path(), "big.toml", (1 << 30) + 1);
    let e = load_scene(&big).map(drop).unwrap_err().to_string();
    assert!(e.contains("big.toml: file too large: 1.000 GiB (1073741825 bytes); the largest a scene, mesh or material file octoray reads is 1.000 GiB (1073741824 bytes)"), "{e}");
    for name in ["big.obj", "big.ply", "big.glb"] {
        let mesh = sparse(dir.path(), name, (1 << 30) + 1);
        let e = octoray::formats::mesh::parse(&mesh, true).map(drop).unwrap_err().to_string();
        let want = "file too large: 1.000 GiB (1073741825 bytes); the largest a mesh file or glTF buffer octoray reads is 1.000 GiB (1073741824 bytes)";
        assert!(e.contains(&format!("{name}: {want}")), "{e}");
    }
    // Sizes that differ in their first decimals are written with enough digits to tell apart.
    let tex = sparse(dir.path(), "big.png", 1025 << 20);
    let e = read_texels(&tex).map(drop).unwrap_err().to_string();
    let want = "big.png: file too large: 1.001 GiB (1074790400 bytes); the largest a texture octoray reads is 1.000 GiB (1073741824 bytes)";
    assert!(e.contains(want), "{e}");
}

/// A PNG header (and one byte of pixel data) claiming `w`×`h` grey pixels.
fn png_header(w: u32, h: u32) -> Vec<u8> {
    let mut png = Vec::new();
    let ihdr: Vec<u8> = [&w.to_be_bytes()[..], &h.to_be_bytes(), &[8, 0, 0, 0, 0]].concat();
    let crc = crc32fast_like(&[b"IHDR".as_slice(), &ihdr].concat());
    png.extend_from_slice(b"\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR");
    png.extend_from_slice(&ihdr);
    png.extend_from_slice(&crc.to_be_bytes());
    // The start of the pixel data: the decoder reads its header up to here.
    png.extend_from_slice(b"\0\0\0\x01IDATx");
    png.extend_from_slice(&crc32fast_like(b"IDATx").to_be_bytes());
    png
}

fn crc32fast_like(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

#[test]
fn images_read_back_beyond_32768_a_side_are_refused_from_the_header() {
    let dir = tempfile::tempdir().unwrap();
    let png = write(dir.path(), "wide.png", png_header(40000, 1));
    let e = read_image(&png).map(drop).unwrap_err().to_string();
    assert!(e.contains("wide.png: image is 40000x1: octoray reads images of at most 32768 pixels a side"), "{e}");
    let pfm = write(dir.path(), "wide.pfm", "PF\n40000 1\n-1.0\n");
    let e = read_image(&pfm).map(drop).unwrap_err().to_string();
    assert!(e.contains("wide.pfm: PFM image is 40000x1: expected at most 32768 pixels a side"), "{e}");
}

#[test]
fn a_toml_head_beyond_16_mib_is_refused() {
    let materials: String = (0..600_000).map(|i| format!("[materials.m{i}]\ndiffuse = 0.5\n")).collect();
    let e = toml_err(&format!("{CAMERA}{materials}"));
    assert!(
        e.contains("s.toml: the scene's tables other than [[lights]], [[spheres]], [[triangles]] and [[meshes]] take"),
        "{e}"
    );
    assert!(e.contains("more than the 16.0 MiB octoray reads as one document"), "{e}");
    // The same number of spheres, streamed, loads.
    let spheres: String =
        (0..400_000).map(|_| "[[spheres]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n".to_string()).collect();
    let s = toml_scene::parse(&format!("{CAMERA}[materials.m]\n{spheres}"), Path::new("s.toml")).unwrap();
    assert_eq!(s.spheres.len(), 400_000);
}

#[test]
fn a_streamed_array_also_in_the_head_is_a_duplicate_key_at_the_later_one() {
    let light = "type = \"point\"\nposition = [0, 1, 0]\n";
    for (src, at) in [
        (format!("lights = []\n{CAMERA}[[lights]]\n{light}"), "s.toml:5:3:"),
        (format!("{CAMERA}[lights]\nx = 1\n[[lights]]\n{light}"), "s.toml:6:3:"),
        (format!("{CAMERA}[[lights]]\n{light}[lights]\nx = 1\n"), "s.toml:7:2:"),
    ] {
        let e = toml_err(&src);
        assert!(e.contains(&format!("{at} TOML syntax error: duplicate key")), "{src}: {e}");
    }
}

#[test]
fn a_table_below_a_streamed_element_belongs_to_it() {
    let src =
        format!("{CAMERA}[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\n[materials.m]\n[lights.extra]\nx = 1\n");
    let e = toml_err(&src);
    assert!(e.contains("s.toml:8:9: unknown key `extra` in [[lights]]"), "{e}");
    // Errors in later elements name their own lines.
    let many: String = (0..1000).map(|_| "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\n").collect();
    let e = toml_err(&format!("{CAMERA}{many}[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\n"));
    assert!(e.contains("s.toml:3005:8: expected \"point\" or \"sphere\" for `lights[1000].type`"), "{e}");
}

#[cfg(unix)]
#[test]
fn an_output_through_a_symlink_loop_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink("loop.png", dir.path().join("loop.png")).unwrap();
    let e = octoray::formats::output::resolve_output(&dir.path().join("loop.png")).unwrap_err().to_string();
    assert!(e.contains("loop.png: more than 40 symlinks to follow (a loop?)"), "{e}");
}
