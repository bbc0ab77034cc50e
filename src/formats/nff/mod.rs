//! Eric Haines' Neutral File Format, as used by the Standard Procedural Databases (SPD).
//!
//! The format is line-oriented: every entity starts a line with its keyword (`v`, `b`, `l`,
//! `f`, `c`, `s`, `p`, `pp`), blocks (`v`, `c`, `p`, `pp`) continue on the following lines, and
//! `#` lines and blank lines are skipped anywhere. Where NFF.DOC is silent octoray follows the
//! conventions of the POV-Ray and Tachyon anchor conversions (docs/nff.md): `angle` is the
//! vertical field of view, every light is scaled by 1/sqrt(number of lights), `Ks` is both the
//! Phong coefficient and the mirror reflectance, the ambient coefficient is 0.1, cones are
//! tessellated into [`CONE_SEGMENTS`] segments and polygons are fan-triangulated.

use crate::{
    Error, Result,
    scene::{Camera, InputFile, Lens, Light, Material, NO_INDEX, Scene, SceneBuilder, Triangle, limits},
};
use glam::Vec3;
use std::path::Path;
use tokens::{Line, RawLine, Tok, tokenize};

mod tokens;

/// Segments around the axis of a tessellated `c` cone or cylinder (2 triangles each for a
/// frustum, 1 for a cone whose apex or base radius is 0).
pub const CONE_SEGMENTS: usize = 32;

/// Largest accepted width or height of the `resolution` line.
pub const MAX_RESOLUTION: u32 = 32768;

/// Ambient coefficient of every NFF material (NFF has none; Tachyon's NFF reader uses 0.1).
pub const NFF_AMBIENT: f32 = 0.1;

const ENTITIES: &str = "v, b, l, f, c, s, p, pp, #";
const VIEW_KEYS: [&str; 6] = ["from", "at", "up", "angle", "hither", "resolution"];

/// Reads and parses an NFF file.
pub fn load(path: &Path) -> Result<Scene> {
    let src = super::read_text(path)?;
    parse(&src, path)
}

/// Parses NFF text; `path` names the file in messages and becomes `Scene::source`.
pub fn parse(src: &str, path: &Path) -> Result<Scene> {
    let mut parser = Parser::new(src, path);
    parser.builder.add_input(InputFile::of(path, src.as_bytes()));
    parser.run()
}

fn plural(n: usize, one: &str, many: &str) -> String {
    if n == 1 { format!("{n} {one}") } else { format!("{n} {many}") }
}

struct Parser<'a> {
    path: &'a Path,
    src: &'a str,
    /// Non-blank, non-comment lines.
    lines: Vec<RawLine>,
    pos: usize,
    /// Where the end of the file is (for "unexpected end of file").
    eof: (usize, usize),
    builder: SceneBuilder,
    camera: Option<(usize, Camera)>,
    background: Vec3,
    current: Option<u32>,
    nff_materials: usize,
}

impl<'a> Parser<'a> {
    fn new(src: &'a str, path: &'a Path) -> Self {
        // Sized once (an upper bound: blank and comment lines are not kept).
        let mut lines = Vec::with_capacity(src.bytes().filter(|&b| b == b'\n').count() + 1);
        let mut count = 0;
        // Lights and spheres are counted as the lines are found, and their vectors sized once.
        let (mut lights, mut spheres) = (0, 0);
        for (i, l) in src.split('\n').enumerate() {
            count = i + 1;
            // What `tokenize` splits at (char::is_whitespace) is what trim_start trims.
            let first = l.trim_start();
            if first.is_empty() || first.starts_with('#') {
                continue;
            }
            let key = first.split_whitespace().next();
            (lights, spheres) = (lights + (key == Some("l")) as usize, spheres + (key == Some("s")) as usize);
            let start = l.as_ptr() as usize - src.as_ptr() as usize;
            lines.push(RawLine { no: (i + 1) as u32, start: start as u32, len: l.len() as u32 });
        }
        let last = src.rsplit('\n').next().unwrap_or("");
        let eof = (count.max(1), last.chars().count() + 1);
        let placeholder = Camera {
            eye: Vec3::ZERO,
            look_at: Vec3::NEG_Z,
            up: Vec3::Y,
            vfov_deg: 45.0,
            width: 1,
            height: 1,
            lens: Lens::PINHOLE,
        };
        let mut builder = SceneBuilder::new(path, placeholder);
        builder.scene_mut().lights.reserve(lights);
        builder.scene_mut().spheres.reserve(spheres);
        Parser {
            path,
            src,
            lines,
            pos: 0,
            eof,
            builder,
            camera: None,
            background: Vec3::ZERO,
            current: None,
            nff_materials: 0,
        }
    }

    /// Line `i` of [`Self::lines`], tokenised.
    fn line(&self, i: usize) -> Line<'a> {
        Line { no: self.lines[i].no as usize, toks: tokenize(self.text(i)) }
    }

    fn text(&self, i: usize) -> &'a str {
        let l = &self.lines[i];
        &self.src[l.start as usize..(l.start + l.len) as usize]
    }

    /// The first word of line `i`.
    fn first_word(&self, i: usize) -> &'a str {
        self.text(i).split_whitespace().next().unwrap_or("")
    }

    fn err(&self, line: usize, col: usize, msg: impl Into<String>) -> Error {
        Error::at(self.path, line, Some(col), msg)
    }

    fn eof_err(&self, msg: impl Into<String>) -> Error {
        Error::at(self.path, self.eof.0, Some(self.eof.1), format!("unexpected end of file: {}", msg.into()))
    }

    /// A finite number, or an error naming `what`.
    /// `what` is formatted only for a message (`format_args!` at the call: no allocation per
    /// number, which was most of the sphereflake's parse).
    fn num(&self, line: usize, t: Tok<'_>, what: impl std::fmt::Display) -> Result<f32> {
        match t.text.parse::<f32>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(self.err(line, t.col, format!("{what} must be a finite number, found `{}`", t.text))),
            Err(_) => Err(self.err(line, t.col, format!("expected a number for {what}, found `{}`", t.text))),
        }
    }

    /// A whole number (possibly negative), or an error naming `what`.
    fn int(&self, line: usize, t: Tok<'_>, what: impl std::fmt::Display) -> Result<i64> {
        match t.text.parse::<i64>() {
            Ok(v) => Ok(v),
            Err(_) if t.text.parse::<f64>().is_ok() => {
                Err(self.err(line, t.col, format!("{what} must be a whole number, found `{}`", t.text)))
            }
            Err(_) => Err(self.err(line, t.col, format!("expected a whole number for {what}, found `{}`", t.text))),
        }
    }

    /// Checks that `toks` holds exactly `n` values; `anchor` is where a shortfall is reported
    /// and `who`/`desc` name the entity ("`s` expects 4 numbers (x y z radius)").
    fn count(&self, line: usize, anchor: usize, toks: &[Tok<'_>], n: usize, who: &str, desc: &str) -> Result<()> {
        if toks.len() == n {
            return Ok(());
        }
        let col = if toks.len() > n { toks[n].col } else { anchor };
        let what = if n == 1 { "number" } else { "numbers" };
        Err(self.err(line, col, format!("{who} expects {n} {what} ({desc}), found {}", toks.len())))
    }

    /// The numbers named by `names` (one name per value, at most `N`; the count is checked
    /// before), the rest of the array 0.
    fn nums<const N: usize>(&self, line: usize, toks: &[Tok<'_>], who: &str, names: &[&str]) -> Result<[f32; N]> {
        debug_assert!(names.len() <= N);
        let mut v = [0.0; N];
        for ((x, t), name) in v.iter_mut().zip(toks).zip(names) {
            *x = self.num(line, *t, format_args!("{who} {name}"))?;
        }
        Ok(v)
    }

    /// Checks that the first `names.len()` values (read from `toks`) are within
    /// [`MAX_COORDINATE`](crate::scene::limits::MAX_COORDINATE).
    fn bounded(&self, line: usize, toks: &[Tok<'_>], v: &[f32], who: &str, names: &[&str]) -> Result<()> {
        for i in 0..names.len() {
            if let Some(msg) = limits::coordinate_error(format_args!("{who} {}", names[i]), v[i]) {
                return Err(self.err(line, toks[i].col, msg));
            }
        }
        Ok(())
    }

    fn vec3(v: &[f32]) -> Vec3 {
        Vec3::new(v[0], v[1], v[2])
    }

    fn next_line(&mut self) -> Option<usize> {
        if self.pos < self.lines.len() {
            self.pos += 1;
            Some(self.pos - 1)
        } else {
            None
        }
    }

    fn material(&mut self) -> u32 {
        if let Some(m) = self.current {
            return m;
        }
        let m = self.builder.add_material(Material::default());
        self.current = Some(m);
        m
    }

    fn run(mut self) -> Result<Scene> {
        while let Some(i) = self.next_line() {
            let line = &self.line(i);
            let (no, key) = (line.no, line.key());
            match key.text {
                "v" => self.view(i)?,
                "b" => {
                    let args = line.args();
                    self.count(no, key.col, args, 3, "`b`", "r g b")?;
                    let v = self.nums::<3>(no, args, "`b`", &["red", "green", "blue"])?;
                    if let Some(k) = v.iter().position(|c| *c < 0.0) {
                        let msg = format!("`b` colour must be >= 0, found {}", args[k].text);
                        return Err(self.err(no, args[k].col, msg));
                    }
                    self.background = Self::vec3(&v);
                }
                "l" => self.light(i)?,
                "f" => self.fill(i)?,
                "s" => {
                    let args = line.args();
                    self.count(no, key.col, args, 4, "`s`", "x y z radius")?;
                    let v = self.nums::<4>(no, args, "`s`", &["x", "y", "z", "radius"])?;
                    self.bounded(no, args, &v, "`s`", &["x", "y", "z", "radius"])?;
                    if v[3] <= 0.0 {
                        return Err(self.err(
                            no,
                            args[3].col,
                            format!("`s` radius must be > 0, found {}", args[3].text),
                        ));
                    }
                    let m = self.material();
                    self.builder.add_sphere(Self::vec3(&v), v[3], m);
                }
                "c" => self.cone(i)?,
                "p" => self.polygon(i, false)?,
                "pp" => self.polygon(i, true)?,
                k if VIEW_KEYS.contains(&k) => {
                    return Err(self.err(
                        no,
                        key.col,
                        format!("unknown NFF entity `{k}`: `{k}` belongs in a `v` view block (after a line `v`)"),
                    ));
                }
                k => {
                    return Err(self.err(no, key.col, format!("unknown NFF entity `{k}`: expected one of {ENTITIES}")));
                }
            }
        }
        let Some((_, camera)) = self.camera.take() else {
            return Err(Error::file(
                self.path,
                "no `v` view block: an NFF file needs `v` followed by from, at, up, angle and resolution lines",
            ));
        };
        let mut scene = self.builder.finish();
        scene.camera = camera;
        scene.background = self.background;
        scene.ambient = Vec3::ONE;
        let n = scene.lights.len();
        if n > 0 {
            let k = 1.0 / (n as f32).sqrt();
            for l in &mut scene.lights {
                if let Light::Point { color, .. } = l {
                    *color *= k;
                }
            }
        }
        Ok(scene)
    }

    /// `v` followed by from/at/up/angle/[hither]/resolution lines, in any order.
    fn view(&mut self, i: usize) -> Result<()> {
        let vline = self.line(i);
        let (vno, vkey) = (vline.no, vline.key());
        if let Some((first, _)) = &self.camera {
            return Err(self.err(vno, vkey.col, format!("a second `v` view block (the first is at line {first})")));
        }
        if let Some(t) = vline.args().first() {
            return Err(self.err(
                vno,
                t.col,
                "`v` takes no values: from, at, up, angle, hither and resolution go on the following lines",
            ));
        }
        // (line, value) of each keyword seen.
        let mut from = None;
        let mut at = None;
        let mut up = None;
        let mut angle = None;
        let mut hither = None;
        let mut res = None;
        while self.pos < self.lines.len() && VIEW_KEYS.contains(&self.first_word(self.pos)) {
            let line = &self.line(self.pos);
            self.pos += 1;
            let (no, key, args) = (line.no, line.key(), line.args());
            let seen = match key.text {
                "from" => from.is_some(),
                "at" => at.is_some(),
                "up" => up.is_some(),
                "angle" => angle.is_some(),
                "hither" => hither.is_some(),
                _ => res.is_some(),
            };
            if seen {
                return Err(self.err(no, key.col, format!("`{}` appears twice in the `v` block", key.text)));
            }
            let who = format!("`{}`", key.text);
            match key.text {
                "from" | "at" | "up" => {
                    self.count(no, key.col, args, 3, &who, "x y z")?;
                    let v = self.nums::<3>(no, args, &who, &["x", "y", "z"])?;
                    self.bounded(no, args, &v, &who, &["x", "y", "z"])?;
                    let v = Self::vec3(&v);
                    let slot = match key.text {
                        "from" => &mut from,
                        "at" => &mut at,
                        _ => &mut up,
                    };
                    *slot = Some((no, key.col, v));
                }
                "angle" => {
                    self.count(no, key.col, args, 1, &who, "vertical field of view in degrees")?;
                    let a = self.num(no, args[0], "`angle`")?;
                    if !(a > 0.0 && a < 180.0) {
                        return Err(self.err(
                            no,
                            args[0].col,
                            format!("`angle` must be between 0 and 180 degrees (exclusive), found {}", args[0].text),
                        ));
                    }
                    angle = Some(a);
                }
                "hither" => {
                    self.count(no, key.col, args, 1, &who, "near clipping distance")?;
                    let h = self.num(no, args[0], "`hither`")?;
                    if h < 0.0 {
                        return Err(self.err(
                            no,
                            args[0].col,
                            format!("`hither` must be >= 0, found {}", args[0].text),
                        ));
                    }
                    hither = Some(h);
                }
                _ => {
                    self.count(no, key.col, args, 2, &who, "width height")?;
                    let mut wh = [0u32; 2];
                    for (k, name) in ["width", "height"].iter().enumerate() {
                        let v = self.int(no, args[k], format_args!("`resolution` {name}"))?;
                        if !(1..=MAX_RESOLUTION as i64).contains(&v) {
                            return Err(self.err(
                                no,
                                args[k].col,
                                format!("`resolution` {name} must be 1 to {MAX_RESOLUTION}, found {}", args[k].text),
                            ));
                        }
                        wh[k] = v as u32;
                    }
                    res = Some(wh);
                }
            }
        }
        let missing: Vec<&str> = [
            ("from", from.is_none()),
            ("at", at.is_none()),
            ("up", up.is_none()),
            ("angle", angle.is_none()),
            ("resolution", res.is_none()),
        ]
        .iter()
        .filter(|(_, m)| *m)
        .map(|(k, _)| *k)
        .collect();
        if !missing.is_empty() {
            let list = missing.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
            let msg = format!("the `v` view block lacks {list} (it needs from, at, up, angle and resolution lines)");
            return Err(if self.pos >= self.lines.len() { self.eof_err(msg) } else { self.err(vno, vkey.col, msg) });
        }
        let ((_, _, eye), (at_no, at_col, look_at), (up_no, up_col, upv)) = (from.unwrap(), at.unwrap(), up.unwrap());
        let dir = look_at - eye;
        if dir.length_squared() == 0.0 {
            return Err(self.err(at_no, at_col, "`at` is the same point as `from`: the view has no direction"));
        }
        let c = dir.normalize().cross(upv);
        if upv.length_squared() == 0.0 || c.length_squared() <= 1e-12 * upv.length_squared() {
            return Err(self.err(up_no, up_col, "`up` is zero or parallel to the view direction (from -> at)"));
        }
        let ([width, height], lens) = (res.unwrap(), Lens::PINHOLE);
        self.camera = Some((vno, Camera { eye, look_at, up: upv, vfov_deg: angle.unwrap(), width, height, lens }));
        Ok(())
    }

    /// `l x y z [r g b]`; colours are scaled by 1/sqrt(#lights) at the end.
    fn light(&mut self, i: usize) -> Result<()> {
        let line = &self.line(i);
        let (no, key, args) = (line.no, line.key(), line.args());
        if args.len() != 3 && args.len() != 6 {
            let col = if args.len() > 6 {
                args[6].col
            } else if args.len() > 3 {
                args[3].col
            } else {
                key.col
            };
            return Err(self.err(no, col, format!("`l` expects 3 or 6 numbers (x y z [r g b]), found {}", args.len())));
        }
        let v = self.nums::<6>(no, args, "`l`", &["x", "y", "z", "red", "green", "blue"])?;
        self.bounded(no, args, &v, "`l`", &["x", "y", "z"])?;
        let color = if args.len() == 6 { Vec3::new(v[3], v[4], v[5]) } else { Vec3::ONE };
        if color.min_element() < 0.0 {
            let k = 3 + v[3..].iter().position(|c| *c < 0.0).unwrap_or(0);
            return Err(self.err(no, args[k].col, format!("`l` colour must be >= 0, found {}", args[k].text)));
        }
        self.builder.add_light(Light::Point { position: Self::vec3(&v), color });
        Ok(())
    }

    /// `f r g b Kd Ks Shine T ior`.
    fn fill(&mut self, i: usize) -> Result<()> {
        let line = &self.line(i);
        let (no, key, args) = (line.no, line.key(), line.args());
        self.count(no, key.col, args, 8, "`f`", "r g b Kd Ks Shine T ior")?;
        let v = self.nums::<8>(no, args, "`f`", &["red", "green", "blue", "Kd", "Ks", "Shine", "T", "ior"])?;
        for (k, name) in [(0, "red"), (1, "green"), (2, "blue"), (3, "Kd"), (4, "Ks"), (5, "Shine"), (6, "T")] {
            if v[k] < 0.0 {
                return Err(self.err(no, args[k].col, format!("`f` {name} must be >= 0, found {}", args[k].text)));
            }
        }
        let (color, kd, ks, shine, t, ior) = (Self::vec3(&v), v[3], v[4], v[5], v[6], v[7]);
        let ior = if t > 0.0 {
            if ior <= 0.0 {
                return Err(self.err(
                    no,
                    args[7].col,
                    format!("`f` index of refraction must be > 0 when T > 0, found {}", args[7].text),
                ));
            }
            ior
        } else if ior > 0.0 {
            ior
        } else {
            1.0 // SPD files write `0` when nothing is transparent.
        };
        let m = Material {
            name: format!("nff{}", self.nff_materials),
            ambient: NFF_AMBIENT * color,
            diffuse: kd * color,
            specular: Vec3::splat(ks),
            shininess: shine,
            reflectivity: Vec3::splat(ks),
            transmission: Vec3::splat(t),
            ior,
            ..Material::default()
        };
        self.nff_materials += 1;
        self.current = Some(self.builder.add_material(m));
        Ok(())
    }

    /// The next `n` data lines of the block started at line `start` by `who`, each with `k`
    /// numbers described by `desc` / `names`.
    fn block(&mut self, start: usize, who: &str, n: usize, desc: &str, names: &[&str]) -> Result<Vec<[f32; 6]>> {
        let mut rows = Vec::with_capacity(n.min(self.lines.len() - self.pos));
        for j in 0..n {
            let Some(i) = self.next_line() else {
                return Err(self.eof_err(format!(
                    "{who} at line {start} expects {} ({desc}), found {}",
                    plural(n, "line", "lines"),
                    j
                )));
            };
            let line = &self.line(i);
            let item = format!("{who} line {} of {n}", j + 1);
            self.count(line.no, line.toks[0].col, &line.toks, names.len(), &item, desc)?;
            let row = self.nums::<6>(line.no, &line.toks, &item, names)?;
            // Positions and radii; a `pp` normal (nx ny nz) is only a direction.
            let lengths = names.iter().take_while(|n| !n.starts_with('n')).count();
            self.bounded(line.no, &line.toks, &row, &item, &names[..lengths])?;
            rows.push(row);
        }
        Ok(rows)
    }

    /// `p n` or `pp n` followed by n vertex lines; fan-triangulated.
    fn polygon(&mut self, i: usize, patch: bool) -> Result<()> {
        let line = &self.line(i);
        let (no, key, args) = (line.no, line.key(), line.args());
        let who = if patch { "`pp`" } else { "`p`" };
        if args.len() != 1 {
            let col = if args.len() > 1 { args[1].col } else { key.col };
            return Err(self.err(no, col, format!("{who} expects 1 number (vertex count), found {}", args.len())));
        }
        let n = self.int(no, args[0], format_args!("{who} vertex count"))?;
        if n < 3 {
            return Err(self.err(no, args[0].col, format!("{who} polygon needs at least 3 vertices, found {n}")));
        }
        let n = n as usize;
        let rows = if patch {
            self.block(no, who, n, "x y z nx ny nz", &["x", "y", "z", "nx", "ny", "nz"])?
        } else {
            self.block(no, who, n, "x y z", &["x", "y", "z"])?
        };
        let m = self.material();
        let p: Vec<u32> = rows.iter().map(|r| self.builder.add_position(Self::vec3(r))).collect();
        let nrm: Vec<u32> = if patch {
            let mut out = Vec::with_capacity(n);
            for (j, r) in rows.iter().enumerate() {
                let n = Vec3::new(r[3], r[4], r[5]);
                // A normal too long or too short to square still has its direction.
                let Some(v) = n.try_normalize().or_else(|| Some(limits::unit_or_zero(n)).filter(|u| *u != Vec3::ZERO))
                else {
                    let l = &self.line(i + 1 + j);
                    return Err(self.err(l.no, l.toks[3].col, "`pp` vertex normal is zero"));
                };
                out.push(self.builder.add_normal(v));
            }
            out
        } else {
            Vec::new()
        };
        for k in 1..n - 1 {
            let n3 = if patch { [nrm[0], nrm[k], nrm[k + 1]] } else { [NO_INDEX; 3] };
            self.builder.add_triangle(Triangle { p: [p[0], p[k], p[k + 1]], n: n3, uv: [NO_INDEX; 3], material: m });
        }
        Ok(())
    }

    /// `c` followed by `base.x base.y base.z base_radius` and `apex.x apex.y apex.z apex_radius`:
    /// an open frustum tessellated into [`CONE_SEGMENTS`] segments with smooth normals.
    fn cone(&mut self, i: usize) -> Result<()> {
        let line = &self.line(i);
        let (no, key, args) = (line.no, line.key(), line.args());
        if let Some(t) = args.first() {
            return Err(self.err(no, t.col, "`c` takes no values: base and apex go on the next two lines"));
        }
        let key_col = key.col;
        let names = ["x", "y", "z", "radius"];
        let rows = self.block(no, "`c`", 2, "x y z radius", &names)?;
        let (base, apex) = (Self::vec3(&rows[0]), Self::vec3(&rows[1]));
        // NFF: negative radii mean "only the inside is visible"; octoray's triangles are
        // two-sided, so the magnitude is all that matters.
        let (r0, r1) = (rows[0][3].abs(), rows[1][3].abs());
        let axis = apex - base;
        let h = axis.length();
        if h <= 0.0 || !h.is_finite() {
            return Err(self.err(no, key_col, "`c` base and apex are the same point"));
        }
        if r0 == 0.0 && r1 == 0.0 {
            return Err(self.err(no, key_col, "`c` has both radii 0: a line, not a surface"));
        }
        let a = axis / h;
        let e1 = a.any_orthonormal_vector();
        let e2 = a.cross(e1);
        let s = CONE_SEGMENTS;
        let dir = |t: f32| {
            let th = t * std::f32::consts::TAU / s as f32;
            e1 * th.cos() + e2 * th.sin()
        };
        // Outward normal of the slanted surface at radial direction u: perpendicular to the
        // slant h·a + (r1 − r0)·u and to the tangent.
        let normal = |u: Vec3| (h * u + (r0 - r1) * a).normalize();
        let m = self.material();
        let b = &mut self.builder;
        let ring = |b: &mut SceneBuilder, c: Vec3, r: f32| -> Vec<u32> {
            if r == 0.0 {
                vec![b.add_position(c)]
            } else {
                (0..s).map(|k| b.add_position(c + r * dir(k as f32))).collect()
            }
        };
        let pb = ring(b, base, r0);
        let pa = ring(b, apex, r1);
        let n: Vec<u32> = (0..s).map(|k| b.add_normal(normal(dir(k as f32)))).collect();
        let mid: Vec<u32> = if r0 == 0.0 || r1 == 0.0 {
            (0..s).map(|k| b.add_normal(normal(dir(k as f32 + 0.5)))).collect()
        } else {
            Vec::new()
        };
        let uv = [NO_INDEX; 3];
        for k in 0..s {
            let j = (k + 1) % s;
            if r1 == 0.0 {
                b.add_triangle(Triangle { p: [pb[k], pb[j], pa[0]], n: [n[k], n[j], mid[k]], uv, material: m });
            } else if r0 == 0.0 {
                b.add_triangle(Triangle { p: [pb[0], pa[j], pa[k]], n: [mid[k], n[j], n[k]], uv, material: m });
            } else {
                b.add_triangle(Triangle { p: [pb[k], pb[j], pa[j]], n: [n[k], n[j], n[j]], uv, material: m });
                b.add_triangle(Triangle { p: [pb[k], pa[j], pa[k]], n: [n[k], n[j], n[k]], uv, material: m });
            }
        }
        Ok(())
    }
}
