//! The fingerprint of a render: everything that decides its image, so that parts rendered on
//! different machines are merged only when they belong to the same frame.
//!
//! It covers the files the scene was read from (their bytes, by digest: the scene file, every
//! mesh, MTL library and texture), the settings after the command line's overrides (image
//! size, AA, light and gloss samples, depth, cutoff, seed, pattern, triangle test, precision)
//! and the sampling version (`sampling::SAMPLING_VERSION`). Not the thread count, tile size, queue capacity or engine (packet
//! or scalar): the image does not depend on them. File names are kept to name a differing
//! file in messages but are not part of the digest, so a scene copied elsewhere renders parts
//! that merge with the original's.

use crate::engine::{Engine, RenderOptions};
use crate::sampling::SAMPLING_VERSION;
use crate::scene::input::Digester;
use crate::scene::{Digest, Light, Scene};
use std::path::Path;

/// One input file as a fingerprint records it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputEntry {
    /// The path relative to the scene file's folder (the scene file: its own name).
    pub name: String,
    pub bytes: u64,
    pub digest: Digest,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fingerprint {
    /// (name, value) in a fixed order.
    pub settings: Vec<(String, String)>,
    pub inputs: Vec<InputEntry>,
}

/// `3,3,1` written as runs: `3*2,1` (a scene with thousands of materials stays short).
fn runs(values: impl IntoIterator<Item = u32>) -> String {
    let mut out: Vec<(u32, usize)> = Vec::new();
    for v in values {
        match out.last_mut() {
            Some((w, n)) if *w == v => *n += 1,
            _ => out.push((v, 1)),
        }
    }
    let parts: Vec<String> =
        out.iter().map(|&(v, n)| if n == 1 { v.to_string() } else { format!("{v}*{n}") }).collect();
    if parts.is_empty() { "none".into() } else { parts.join(",") }
}

impl Fingerprint {
    /// The fingerprint of rendering `scene` (its settings already overridden) with `opts`.
    pub fn of(scene: &Scene, opts: &RenderOptions) -> Fingerprint {
        let s = &scene.settings;
        let light_samples = scene.lights.iter().map(|l| match l {
            Light::Sphere { samples, .. } => *samples,
            Light::Point { .. } => 0,
        });
        let precision = if opts.engine == Engine::Scalar64 { "f64" } else { "f32" };
        let settings: Vec<(&str, String)> = vec![
            ("sampling_version", SAMPLING_VERSION.to_string()),
            ("precision", precision.into()),
            ("width", scene.camera.width.to_string()),
            ("height", scene.camera.height.to_string()),
            ("aa", s.aa.to_string()),
            ("light_samples", runs(light_samples)),
            ("gloss_samples", runs(scene.materials.iter().map(|m| m.gloss.samples))),
            ("max_depth", s.max_depth.to_string()),
            ("gloss_budget", s.gloss_budget.to_string()),
            ("cutoff", s.cutoff.to_string()),
            ("seed", s.seed.to_string()),
            ("pattern", s.pattern.name().into()),
            ("triangle_test", opts.triangle_test.name().into()),
        ];
        let dir = scene.source.parent().unwrap_or(Path::new(""));
        let inputs = scene
            .inputs
            .iter()
            .map(|f| {
                let name = if f.path == scene.source {
                    f.path
                        .file_name()
                        .map_or_else(|| f.path.display().to_string(), |n| n.to_string_lossy().into_owned())
                } else {
                    f.path.strip_prefix(dir).unwrap_or(&f.path).display().to_string()
                };
                InputEntry { name, bytes: f.bytes, digest: f.digest }
            })
            .collect();
        Fingerprint { settings: settings.into_iter().map(|(k, v)| (k.to_string(), v)).collect(), inputs }
    }

    /// The digest of the settings and the inputs' sizes and digests, in order (names left out).
    pub fn digest(&self) -> Digest {
        let mut d = Digester::new();
        d.update(b"octoray fingerprint 1\n");
        for (k, v) in &self.settings {
            d.update(format!("{k}={v}\n").as_bytes());
        }
        for f in &self.inputs {
            d.update(format!("input {} {}\n", f.bytes, f.digest.hex()).as_bytes());
        }
        d.finish()
    }

    /// How `self` differs from `other` (None if their digests agree), in words: the first
    /// input file that differs (the scene file first), or else the first setting.
    pub fn difference(&self, other: &Fingerprint) -> Option<String> {
        if self.digest() == other.digest() {
            return None;
        }
        for (i, (a, b)) in self.inputs.iter().zip(&other.inputs).enumerate() {
            if a.bytes != b.bytes || a.digest != b.digest {
                let names =
                    if a.name == b.name { a.name.clone() } else { format!("{} here, {} there", a.name, b.name) };
                return Some(format!(
                    "input file {} ({names}) differs: {} bytes, digest {} here; {} bytes, digest {} there",
                    i + 1,
                    a.bytes,
                    &a.digest.hex()[..16],
                    b.bytes,
                    &b.digest.hex()[..16]
                ));
            }
        }
        if self.inputs.len() != other.inputs.len() {
            return Some(format!("read {} input files here, {} there", self.inputs.len(), other.inputs.len()));
        }
        for ((k, v), (k2, v2)) in self.settings.iter().zip(&other.settings) {
            if k != k2 {
                return Some(format!("setting `{k}` here, `{k2}` there"));
            }
            if v != v2 {
                return Some(format!("{k} {v} here, {v2} there"));
            }
        }
        if self.settings.len() != other.settings.len() {
            return Some(format!("{} settings here, {} there", self.settings.len(), other.settings.len()));
        }
        Some("settings or inputs differ".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_shorten_repeats() {
        assert_eq!(runs([3, 3, 1, 2, 2, 2]), "3*2,1,2*3");
        assert_eq!(runs([]), "none");
        assert_eq!(runs([5]), "5");
    }
}
