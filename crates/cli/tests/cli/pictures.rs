//! The pictures in docs/images that are renders (listed in docs/images/pictures.txt with the
//! arguments that make them) equal a fresh render, pixel for pixel: they cannot drift from the
//! code. `scripts/make_pictures.sh` regenerates them.

use std::process::Command;

#[test]
fn every_picture_in_docs_images_is_a_fresh_render() {
    let root = &crate::repo();
    let manifest = std::fs::read_to_string(root.join("docs/images/pictures.txt")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut checked = 0;
    for line in manifest.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#')) {
        let mut words = line.split_whitespace();
        let picture = words.next().unwrap();
        let args: Vec<&str> = words.collect();
        let fresh = dir.path().join(format!("{checked}.png"));
        let out = Command::new(env!("CARGO_BIN_EXE_octoray"))
            .arg("render")
            .args(&args)
            .arg("-o")
            .arg(&fresh)
            .arg("--quiet")
            .current_dir(root)
            .output()
            .unwrap();
        assert!(out.status.success(), "{picture}: {}", String::from_utf8_lossy(&out.stderr));
        let want = image::open(root.join("docs/images").join(picture)).unwrap().to_rgb8();
        let got = image::open(&fresh).unwrap().to_rgb8();
        assert_eq!(want.dimensions(), got.dimensions(), "{picture}: size");
        let differing = want.pixels().zip(got.pixels()).filter(|(a, b)| a != b).count();
        assert_eq!(differing, 0, "{picture}: {differing} pixels differ from `octoray render {}`", args.join(" "));
        checked += 1;
    }
    assert!(checked >= 4, "docs/images/pictures.txt lists {checked} pictures");
}
