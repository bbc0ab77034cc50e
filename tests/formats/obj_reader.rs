//! octoray's parallel OBJ reader against tobj (which read OBJ files before it): random files
//! of every statement form (positions with w or colours, relative indices, points, lines,
//! polygons, objects, groups, materials that change or do not resolve, malformed statements)
//! give the same triangles, materials, warnings and `bad OBJ statement` errors (tobj's message
//! at its line, shown with the line's text and what was expected).

use glam::{Vec2, Vec3};
use octoray::formats::load_scene;
use octoray::formats::mtl::{expected_obj, statement_error};
use std::fmt::Write as _;
use std::io::{BufRead, Read};
use std::path::Path;

const MTL: &str = "newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 1 0\n";

/// A triangle's corners, normals, UVs and material name.
type Tri = ([Vec3; 3], Option<[Vec3; 3]>, Option<[Vec2; 3]>, String);

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
    fn num(&mut self) -> String {
        ["0", "1", "-1", "0.5", "2.25", "-3", "1e1", "0.125", "7"][self.below(9) as usize].to_string()
    }
}

/// A random OBJ text; `bad` lets malformed statements in.
fn random_obj(r: &mut Rng, bad: bool) -> String {
    let mut s = String::new();
    let (mut v, mut vt, mut vn) = (0u64, 0u64, 0u64);
    let colours = r.below(5) == 0;
    if r.below(3) > 0 {
        s.push_str("mtllib m.mtl\n");
    }
    let lines = 5 + r.below(60);
    for _ in 0..lines {
        let eol = if r.below(8) == 0 { "\r\n" } else { "\n" };
        match r.below(20) {
            0..=4 => {
                v += 1;
                // Colours on every vertex or on none: tobj fails a model whose vertices mix them.
                let extra = match r.below(6) {
                    _ if colours => format!(" {} {} {}", r.num(), r.num(), r.num()),
                    0 => format!(" {}", ["2", "0.5", "-4", "0"][r.below(4) as usize]),
                    _ => String::new(),
                };
                write!(s, "v {} {} {}{extra}", r.num(), r.num(), r.num()).unwrap();
            }
            5 | 6 => {
                vt += 1;
                write!(s, "vt {} {}{}", r.num(), r.num(), if r.below(4) == 0 { " 0" } else { "" }).unwrap();
            }
            7 | 8 => {
                vn += 1;
                write!(s, "vn {} {} {}", r.num(), r.num(), r.num()).unwrap();
            }
            9..=13 if v > 0 => {
                let head = if r.below(6) == 0 { "l" } else { "f" };
                let n = 1 + r.below(6);
                let form = r.below(4);
                s.push_str(head);
                for _ in 0..n {
                    let idx = |r: &mut Rng, count: u64| {
                        let i = 1 + r.below(count);
                        if r.below(3) == 0 { format!("-{}", count - i + 1) } else { i.to_string() }
                    };
                    let p = idx(r, v);
                    let corner = match form {
                        1 if vt > 0 => format!("{p}/{}", idx(r, vt)),
                        2 if vn > 0 => format!("{p}//{}", idx(r, vn)),
                        3 if vt > 0 && vn > 0 => format!("{p}/{}/{}", idx(r, vt), idx(r, vn)),
                        // A corner without vt/vn now and then makes mixed objects.
                        _ => p,
                    };
                    write!(s, " {corner}").unwrap();
                }
            }
            14 => write!(s, "{} {}", ["o", "g"][r.below(2) as usize], ["", "x", "y z", "  w  "][r.below(4) as usize])
                .unwrap(),
            15 | 16 => write!(s, "usemtl {}", ["a", "b", "c"][r.below(3) as usize]).unwrap(),
            17 => write!(s, "{}", ["# comment", "", "   ", "s 1"][r.below(4) as usize]).unwrap(),
            18 if bad => {
                let b = [
                    "v 1 2",
                    "v 1 2 3 4 5",
                    "v 1 2 3 4 5 6 7",
                    "vt 1",
                    "vn 1 2",
                    "f 1/1/1/1",
                    "usemtl",
                    "f",
                    "v a b c",
                ];
                let pick = b[r.below(b.len() as u64) as usize];
                // Indices must pass octoray's range checks, which come before tobj's errors.
                if !pick.contains('/') || (v > 0 && vt > 0 && vn > 0) {
                    s.push_str(pick);
                }
            }
            _ => {}
        }
        s.push_str(eol);
    }
    s
}

fn normalize_or_zero(v: Vec3) -> Vec3 {
    let len = v.length();
    if len > 0.0 && len.is_finite() && (v / len).is_finite() { v / len } else { Vec3::ZERO }
}

/// A reader that knows which line tobj stopped on (as octoray's OBJ loader did with tobj).
struct Lines<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Lines<'_> {
    fn line(&self) -> usize {
        let done = &self.data[..self.pos];
        let n = done.iter().filter(|&&b| b == b'\n').count();
        if done.last() == Some(&b'\n') { n.max(1) } else { n + 1 }
    }
}

impl Read for Lines<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = (self.data.len() - self.pos).min(buf.len());
        buf[..n].copy_from_slice(&self.data[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

impl BufRead for Lines<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(&self.data[self.pos..])
    }
    fn consume(&mut self, n: usize) {
        self.pos = (self.pos + n).min(self.data.len());
    }
}

/// What octoray made of OBJ files with tobj: triangles and warnings, or the error's line and
/// message.
fn with_tobj(text: &str) -> Result<(Vec<Tri>, Vec<String>), String> {
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let mut reader = Lines { data: text.as_bytes(), pos: 0 };
    let loader = |_: &Path| tobj::load_mtl_buf(&mut MTL.as_bytes());
    let (models, materials) = tobj::load_obj_buf(&mut reader, &opts, loader).map_err(|e| {
        format!("m.obj:{}: {}", reader.line(), statement_error("OBJ", text, reader.line(), &e, expected_obj))
    })?;
    let materials = materials.unwrap_or_default();
    let (mut tris, mut warnings, mut zero) = (Vec::new(), Vec::new(), 0);
    for m in &models {
        let mesh = &m.mesh;
        let name = mesh.material_id.and_then(|i| materials.get(i)).map_or("default".to_string(), |m| m.name.clone());
        let n = mesh.positions.len() / 3;
        let has_n = !mesh.normals.is_empty() && mesh.normals.len() == mesh.positions.len();
        let has_uv = !mesh.texcoords.is_empty() && mesh.texcoords.len() / 2 == n;
        if !mesh.normals.is_empty() && !has_n {
            warnings
                .push(format!("object `{}` gives normals for some faces only; its vertex normals are ignored", m.name));
        }
        if !mesh.texcoords.is_empty() && !has_uv {
            warnings
                .push(format!("object `{}` gives texture coordinates for some faces only; they are ignored", m.name));
        }
        let p = |i: u32| Vec3::from_slice(&mesh.positions[3 * i as usize..]);
        for t in mesh.indices.chunks_exact(3) {
            let c = [p(t[0]), p(t[1]), p(t[2])];
            let area2 = (c[1] - c[0]).cross(c[2] - c[0]).length_squared();
            if area2 <= 0.0 || !area2.is_finite() {
                zero += 1;
                continue;
            }
            let nrm = has_n
                .then(|| [0, 1, 2].map(|k| normalize_or_zero(Vec3::from_slice(&mesh.normals[3 * t[k] as usize..]))));
            let uv = has_uv.then(|| [0, 1, 2].map(|k| Vec2::from_slice(&mesh.texcoords[2 * t[k] as usize..])));
            tris.push((c, nrm, uv, name.clone()));
        }
    }
    if zero > 0 {
        warnings.push(format!("skipped {zero} zero-area triangle{}", if zero == 1 { "" } else { "s" }));
    }
    Ok((tris, warnings))
}

fn with_octoray(dir: &Path, text: &str) -> Result<(Vec<Tri>, Vec<String>), String> {
    std::fs::write(dir.join("m.obj"), text).unwrap();
    let scene = dir.join("s.toml");
    std::fs::write(&scene, "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[meshes]]\nfile = \"m.obj\"\n").unwrap();
    let prefix = format!("{}/", dir.display());
    let s = load_scene(&scene)
        .map_err(|e| e.to_string().replace(&prefix, "").split(" (mesh of").next().unwrap().to_string())?;
    let v = &s.vertices;
    let tris = s
        .triangles
        .iter()
        .map(|t| {
            let n = t.has_normals().then(|| t.n.map(|i| v.normals[i as usize]));
            let uv = t.has_uvs().then(|| t.uv.map(|i| v.uvs[i as usize]));
            (v.corners(t), n, uv, s.materials[t.material as usize].name.clone())
        })
        .collect();
    let warnings =
        s.warnings.iter().map(|w| w.replace(&prefix, "").trim_start_matches("m.obj: ").to_string()).collect();
    Ok((tris, warnings))
}

#[test]
fn random_obj_files_read_as_tobj_reads_them() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.mtl"), MTL).unwrap();
    let mut r = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut errors, mut triangles) = (0, 0);
    for case in 0..1000 {
        let text = random_obj(&mut r, case % 4 == 0);
        let want = with_tobj(&text);
        let got = with_octoray(dir.path(), &text);
        // A face without corners ("f" alone) fails in tobj where its model ends (after any
        // later statement error); octoray names the face's own line.
        if got.as_ref().is_err_and(|g| g.contains(": invalid polygon; expected")) {
            assert!(want.is_err(), "case {case}:\n{text}");
            continue;
        }
        assert_eq!(got, want, "case {case}:\n{text}");
        match &want {
            Ok((t, _)) => triangles += t.len(),
            Err(_) => errors += 1,
        }
    }
    assert!(errors > 20 && triangles > 2500, "{errors} errors, {triangles} triangles");
}
