//! octoray's native scene format (TOML); every key is documented in docs/scene-format.md.
//!
//! The file is parsed with toml_edit's span-preserving [`Document`], and read by hand rather
//! than through serde so that every error (unknown key, missing key, wrong type, bad value)
//! names the line and column of the key or value at fault and the key's full path
//! (`spheres[2].radius`).

use crate::error::line_col;
use crate::formats::{obj, read_text, texture_io};
use crate::scene::{
    Camera, Gloss, Light, Material, NO_INDEX, RenderSettings, Scene, SceneBuilder, TextureMode, Triangle,
};
use crate::{Error, Result};
use glam::{Affine3A, Vec2, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml_edit::{Document, Item, TableLike, Value};

/// Reads and parses the TOML scene file at `path`.
pub fn load(path: &Path) -> Result<Scene> {
    let src = read_text(path)?;
    parse(&src, path)
}

const ROOT_KEYS: &[&str] =
    &["camera", "render", "world", "textures", "materials", "lights", "spheres", "triangles", "meshes"];
const CAMERA_KEYS: &[&str] = &["eye", "look_at", "up", "fov", "width", "height"];
const RENDER_KEYS: &[&str] = &["aa", "max_depth", "cutoff", "seed"];
const WORLD_KEYS: &[&str] = &["background", "ambient"];
const TEXTURE_KEYS: &[&str] = &["file", "mode", "blend_color"];
const MATERIAL_KEYS: &[&str] = &[
    "color",
    "ambient",
    "diffuse",
    "specular",
    "shininess",
    "reflectivity",
    "transmission",
    "ior",
    "gloss",
    "texture",
];
const GLOSS_KEYS: &[&str] = &["radius", "samples"];
const SPHERE_LIGHT_KEYS: &[&str] = &["type", "position", "color", "radius", "samples"];
const SPHERE_KEYS: &[&str] = &["center", "radius", "material"];
const TRIANGLE_KEYS: &[&str] = &["vertices", "normals", "uvs", "material"];
const MESH_KEYS: &[&str] = &["file", "material", "scale", "rotate", "translate"];

/// Largest image side and the largest N of an N×N sample grid.
const MAX_SIDE: i64 = 32768;
const MAX_SAMPLES: i64 = 64;

/// Parses a TOML scene; `path` names the file in messages, and every file path in the scene
/// is relative to its directory.
pub fn parse(src: &str, path: &Path) -> Result<Scene> {
    let doc = Document::parse(src).map_err(|e| {
        let (line, col) = line_col(src, e.span().map_or(0, |s| s.start));
        Error::at(path, line, Some(col), format!("TOML syntax error: {}", e.message().trim_end()))
    })?;
    let cx = Cx { src, path, dir: path.parent().unwrap_or(Path::new("")) };
    let mut files = Prefetched::read(&doc, cx.dir);
    let root = Tbl { t: doc.as_table(), display: "the top level".into(), path: String::new(), loc: None };
    root.check_keys(&cx, ROOT_KEYS)?;

    // [camera]
    let Some(camera) = root.get("camera") else {
        return Err(Error::file(path, "missing table [camera] (it needs at least `eye` and `look_at`)"));
    };
    let camera = camera.table(&cx, "[camera]")?;
    camera.check_keys(&cx, CAMERA_KEYS)?;
    let eye_f = camera.req(&cx, "eye")?;
    let eye = eye_f.vec3(&cx)?;
    let look_f = camera.req(&cx, "look_at")?;
    let look_at = look_f.vec3(&cx)?;
    if (look_at - eye).normalize_or_zero() == Vec3::ZERO {
        return Err(look_f.err(&cx, "`camera.look_at` must differ from `camera.eye`"));
    }
    let up = match camera.get("up") {
        Some(f) => {
            let up = f.vec3(&cx)?;
            let forward = (look_at - eye).normalize();
            let u = up.normalize_or_zero();
            if u == Vec3::ZERO || forward.cross(u).length_squared() < 1e-12 {
                return Err(
                    f.err(&cx, "`camera.up` must be nonzero and not parallel to the view direction (look_at - eye)")
                );
            }
            up
        }
        None => {
            let forward = (look_at - eye).normalize();
            if forward.cross(Vec3::Y).length_squared() < 1e-12 {
                return Err(look_f.err(
                    &cx,
                    "the view direction (look_at - eye) is parallel to the default `up` [0, 1, 0]: give `camera.up`",
                ));
            }
            Vec3::Y
        }
    };
    let fov = match camera.get("fov") {
        Some(f) => {
            let v = f.number(&cx)?;
            if !(v > 0.0 && v < 180.0) {
                return Err(f.err(&cx, format!("`camera.fov` must be in (0, 180) degrees, found {v}")));
            }
            v
        }
        None => 45.0,
    };
    let width = camera.get("width").map_or(Ok(800), |f| f.int_in(&cx, 1, MAX_SIDE))? as u32;
    let height = camera.get("height").map_or(Ok(600), |f| f.int_in(&cx, 1, MAX_SIDE))? as u32;
    let mut b = SceneBuilder::new(path, Camera { eye, look_at, up, vfov_deg: fov, width, height });

    // [render]
    if let Some(render) = root.get("render") {
        let render = render.table(&cx, "[render]")?;
        render.check_keys(&cx, RENDER_KEYS)?;
        let d = RenderSettings::default();
        let aa = render.get("aa").map_or(Ok(d.aa as i64), |f| f.int_in(&cx, 1, MAX_SAMPLES))? as u32;
        let max_depth = render.get("max_depth").map_or(Ok(d.max_depth as i64), |f| f.int_in(&cx, 1, 64))? as u32;
        let cutoff = match render.get("cutoff") {
            Some(f) => {
                let v = f.number(&cx)?;
                if !(0.0..1.0).contains(&v) {
                    return Err(f.err(&cx, format!("`render.cutoff` must be in [0, 1), found {v}")));
                }
                v
            }
            None => d.cutoff,
        };
        let seed = render.get("seed").map_or(Ok(d.seed as i64), |f| f.int_in(&cx, 0, i64::MAX))? as u64;
        b.scene_mut().settings = RenderSettings { aa, max_depth, cutoff, seed, ..d };
    }

    // [world]
    if let Some(world) = root.get("world") {
        let world = world.table(&cx, "[world]")?;
        world.check_keys(&cx, WORLD_KEYS)?;
        if let Some(f) = world.get("background") {
            b.scene_mut().background = f.colour(&cx)?;
        }
        if let Some(f) = world.get("ambient") {
            b.scene_mut().ambient = f.colour(&cx)?;
        }
    }

    // [textures.NAME]
    let mut textures: HashMap<String, u32> = HashMap::new();
    if let Some(all) = root.get("textures") {
        for (name, f) in all.table(&cx, "[textures]")?.entries() {
            let t = f.table(&cx, &format!("[textures.{name}]"))?;
            t.check_keys(&cx, TEXTURE_KEYS)?;
            let file_f = t.req(&cx, "file")?;
            let file = file_f.string(&cx)?;
            let blend = t.get("blend_color");
            let mode = match t.get("mode") {
                None => "modulate".to_string(),
                Some(m) => m.string(&cx)?,
            };
            let mode = match mode.as_str() {
                "modulate" => {
                    if let Some(bc) = blend {
                        return Err(bc.err(
                            &cx,
                            format!("`textures.{name}.blend_color` is only used with mode = \"blend\" (this texture modulates)"),
                        ));
                    }
                    TextureMode::Modulate
                }
                "blend" => match blend {
                    Some(bc) => TextureMode::Blend(bc.colour(&cx)?),
                    None => {
                        return Err(t.err(
                            &cx,
                            format!("missing key `blend_color` in [textures.{name}] (mode = \"blend\" needs it)"),
                        ));
                    }
                },
                other => {
                    let f = t.get("mode").expect("mode was read");
                    return Err(f.err(
                        &cx,
                        format!("expected \"modulate\" or \"blend\" for `textures.{name}.mode`, found \"{other}\""),
                    ));
                }
            };
            let tex = files
                .texels(&cx.dir.join(&file))
                .map(|t| t.into_texture(&name, mode))
                .map_err(|e| file_f.err(&cx, format!("cannot load texture file `{file}`: {e}")))?;
            textures.insert(name, b.add_texture(tex));
        }
    }

    // [materials.NAME]
    let mut materials: HashMap<String, u32> = HashMap::new();
    if let Some(all) = root.get("materials") {
        for (name, f) in all.table(&cx, "[materials]")?.entries() {
            let t = f.table(&cx, &format!("[materials.{name}]"))?;
            t.check_keys(&cx, MATERIAL_KEYS)?;
            let d = Material::default();
            let colour = |key: &str, dflt: Vec3| t.get(key).map_or(Ok(dflt), |f| f.colour(&cx));
            let color = colour("color", Vec3::ONE)?;
            let ambient = colour("ambient", d.ambient)? * color;
            let diffuse = colour("diffuse", d.diffuse)? * color;
            let specular = colour("specular", d.specular)?;
            let reflectivity = colour("reflectivity", d.reflectivity)?;
            let transmission = colour("transmission", d.transmission)?;
            let shininess = match t.get("shininess") {
                Some(f) => {
                    let v = f.number(&cx)?;
                    if v < 0.0 {
                        return Err(f.err(&cx, format!("`{}` must be >= 0, found {v}", f.path)));
                    }
                    v
                }
                None => d.shininess,
            };
            let ior = match t.get("ior") {
                Some(f) => {
                    let v = f.number(&cx)?;
                    if v <= 0.0 {
                        return Err(f.err(&cx, format!("`{}` must be > 0, found {v}", f.path)));
                    }
                    v
                }
                None => d.ior,
            };
            let gloss = match t.get("gloss") {
                None => Gloss::NONE,
                Some(g) => {
                    let g = g.table(&cx, &format!("`materials.{name}.gloss`"))?;
                    g.check_keys(&cx, GLOSS_KEYS)?;
                    let rf = g.req(&cx, "radius")?;
                    let radius = rf.number(&cx)?;
                    if radius < 0.0 {
                        return Err(rf.err(&cx, format!("`{}` must be >= 0, found {radius}", rf.path)));
                    }
                    let samples = g.req(&cx, "samples")?.int_in(&cx, 1, MAX_SAMPLES)? as u32;
                    Gloss { radius, samples }
                }
            };
            let texture = match t.get("texture") {
                None => None,
                Some(f) => Some(f.lookup(&cx, "texture", "textures", &textures)?),
            };
            let m = Material {
                name: name.clone(),
                ambient,
                diffuse,
                specular,
                shininess,
                reflectivity,
                transmission,
                ior,
                gloss,
                texture,
            };
            materials.insert(name, b.add_material(m));
        }
    }

    // [[lights]]
    if let Some(all) = root.get("lights") {
        for t in all.array_of_tables(&cx, "[[lights]]")? {
            // Every key a light may have first (a misspelt `type` is reported as such),
            // then the sphere-only ones on point lights.
            t.check_keys(&cx, SPHERE_LIGHT_KEYS)?;
            let tf = t.req(&cx, "type")?;
            let kind = tf.string(&cx)?;
            let sphere = match kind.as_str() {
                "point" => false,
                "sphere" => true,
                other => {
                    return Err(
                        tf.err(&cx, format!("expected \"point\" or \"sphere\" for `{}`, found \"{other}\"", tf.path))
                    );
                }
            };
            if !sphere {
                for key in ["radius", "samples"] {
                    if let Some(f) = t.get(key) {
                        return Err(f.key_err(
                            &cx,
                            format!("key `{key}` in [[lights]] is only for type = \"sphere\" (this is a point light)"),
                        ));
                    }
                }
            }
            let position = t.req(&cx, "position")?.vec3(&cx)?;
            let color = t.get("color").map_or(Ok(Vec3::ONE), |f| f.colour(&cx))?;
            if sphere {
                let rf = t.req(&cx, "radius")?;
                let radius = rf.number(&cx)?;
                if radius < 0.0 {
                    return Err(rf.err(&cx, format!("`{}` must be >= 0, found {radius}", rf.path)));
                }
                let samples = t.get("samples").map_or(Ok(1), |f| f.int_in(&cx, 1, MAX_SAMPLES))? as u32;
                b.add_light(Light::Sphere { center: position, radius, color, samples });
            } else {
                b.add_light(Light::Point { position, color });
            }
        }
    }

    // [[spheres]]
    if let Some(all) = root.get("spheres") {
        for t in all.array_of_tables(&cx, "[[spheres]]")? {
            t.check_keys(&cx, SPHERE_KEYS)?;
            let center = t.req(&cx, "center")?.vec3(&cx)?;
            let rf = t.req(&cx, "radius")?;
            let radius = rf.number(&cx)?;
            if radius <= 0.0 {
                return Err(rf.err(&cx, format!("`{}` must be > 0, found {radius}", rf.path)));
            }
            let material = t.req(&cx, "material")?.lookup(&cx, "material", "materials", &materials)?;
            b.add_sphere(center, radius, material);
        }
    }

    // [[triangles]]
    if let Some(all) = root.get("triangles") {
        for t in all.array_of_tables(&cx, "[[triangles]]")? {
            t.check_keys(&cx, TRIANGLE_KEYS)?;
            let p = t
                .req(&cx, "vertices")?
                .triple(&cx, |cx, v, what, loc| vecn::<3>(cx, v, what, loc).map(Vec3::from_array))?;
            let normals = match t.get("normals") {
                Some(f) => Some(f.triple(&cx, |cx, v, what, loc| vecn::<3>(cx, v, what, loc).map(Vec3::from_array))?),
                None => None,
            };
            let uvs = match t.get("uvs") {
                Some(f) => Some(f.triple(&cx, |cx, v, what, loc| vecn::<2>(cx, v, what, loc).map(Vec2::from_array))?),
                None => None,
            };
            let material = t.req(&cx, "material")?.lookup(&cx, "material", "materials", &materials)?;
            let pi = p.map(|v| b.add_position(v));
            let ni = normals.map_or([NO_INDEX; 3], |n| n.map(|v| b.add_normal(normalize_or_keep_zero(v))));
            let ui = uvs.map_or([NO_INDEX; 3], |u| u.map(|v| b.add_uv(v)));
            b.add_triangle(Triangle { p: pi, n: ni, uv: ui, material });
        }
    }

    // [[meshes]]
    if let Some(all) = root.get("meshes") {
        // Each file parsed once (per whether its MTL files are read), however often placed.
        let mut parsed: HashMap<(PathBuf, bool), obj::ObjFile> = HashMap::new();
        for t in all.array_of_tables(&cx, "[[meshes]]")? {
            t.check_keys(&cx, MESH_KEYS)?;
            let file_f = t.req(&cx, "file")?;
            let file = file_f.string(&cx)?;
            let material = match t.get("material") {
                Some(f) => Some(f.lookup(&cx, "material", "materials", &materials)?),
                None => None,
            };
            let scale = match t.get("scale") {
                None => Vec3::ONE,
                Some(f) => {
                    let s = f.vec3_or_scalar(&cx, "a number or an array of 3 numbers")?;
                    if s.cmpeq(Vec3::ZERO).any() {
                        return Err(f.err(&cx, format!("`{}` must be nonzero in every component, found {s}", f.path)));
                    }
                    s
                }
            };
            let rotate = t.get("rotate").map_or(Ok(Vec3::ZERO), |f| f.vec3(&cx))?;
            let translate = t.get("translate").map_or(Ok(Vec3::ZERO), |f| f.vec3(&cx))?;
            let m = mesh_transform(scale, rotate, translate);
            let full = cx.dir.join(&file);
            let wrap = |e: Error| {
                if e.line.is_some() {
                    // An error inside the OBJ/MTL: it names its own file and line.
                    let (line, _) = file_f.line_col(&cx);
                    Error { msg: format!("{} (mesh of {}:{line})", e.msg, path.display()), ..e }
                } else {
                    file_f.err(&cx, format!("cannot load mesh file `{file}`: {e}"))
                }
            };
            let obj = match parsed.entry((full.clone(), material.is_none())) {
                Entry::Occupied(e) => e.into_mut(),
                Entry::Vacant(v) => v.insert(files.obj(&full, material.is_none()).map_err(wrap)?),
            };
            obj::add_obj(obj, &mut b, m, material).map_err(wrap)?;
        }
    }

    Ok(b.finish())
}

/// The texture images and OBJ files a scene names, read and parsed in parallel (textures beside
/// meshes, each file once) before the tables are read in order. The ordered pass takes each
/// file's result, or its error, where it would have read the file, so messages and their order
/// are as without the prefetch; a file named again, or not found by the pre-pass (a malformed
/// entry, which the ordered pass reports), is read there.
struct Prefetched {
    textures: HashMap<PathBuf, Result<texture_io::Texels>>,
    objs: HashMap<(PathBuf, bool), Result<obj::ObjFile>>,
}

impl Prefetched {
    fn read(doc: &Document<&str>, dir: &Path) -> Prefetched {
        let file = |t: &dyn TableLike| t.get("file").and_then(Item::as_str).map(|f| dir.join(f));
        let mut textures: Vec<PathBuf> = doc
            .get("textures")
            .and_then(Item::as_table_like)
            .map(|all| all.iter().filter_map(|(_, t)| t.as_table_like().and_then(file)).collect())
            .unwrap_or_default();
        // (file, whether its MTL files are read: no `material` key)
        let mut objs: Vec<(PathBuf, bool)> = match doc.get("meshes") {
            Some(Item::ArrayOfTables(all)) => {
                all.iter().filter_map(|t| file(t).map(|f| (f, !t.contains_key("material")))).collect()
            }
            _ => Vec::new(),
        };
        if textures.is_empty() && objs.is_empty() {
            // No file to read: no thread pool to wake.
            return Prefetched { textures: HashMap::new(), objs: HashMap::new() };
        }
        textures.sort();
        textures.dedup();
        objs.sort();
        objs.dedup();
        let (textures, objs) = rayon::join(
            || textures.into_par_iter().map(|p| (p.clone(), texture_io::read_texels(&p))).collect(),
            || objs.into_par_iter().map(|(p, mtl)| ((p.clone(), mtl), obj::parse_obj(&p, mtl))).collect(),
        );
        Prefetched { textures, objs }
    }

    fn texels(&mut self, path: &Path) -> Result<texture_io::Texels> {
        self.textures.remove(path).unwrap_or_else(|| texture_io::read_texels(path))
    }

    fn obj(&mut self, path: &Path, read_mtl: bool) -> Result<obj::ObjFile> {
        self.objs.remove(&(path.to_path_buf(), read_mtl)).unwrap_or_else(|| obj::parse_obj(path, read_mtl))
    }
}

/// M = T·Rz·Ry·Rx·S: scale, then rotate about x, y and z (degrees), then translate.
pub fn mesh_transform(scale: Vec3, rotate_deg: Vec3, translate: Vec3) -> Affine3A {
    let r = rotate_deg * (std::f32::consts::PI / 180.0);
    Affine3A::from_translation(translate)
        * Affine3A::from_rotation_z(r.z)
        * Affine3A::from_rotation_y(r.y)
        * Affine3A::from_rotation_x(r.x)
        * Affine3A::from_scale(scale)
}

fn normalize_or_keep_zero(v: Vec3) -> Vec3 {
    let len = v.length();
    if len > 0.0 && len.is_finite() && (v / len).is_finite() { v / len } else { Vec3::ZERO }
}

/// What every reader needs: the source (for spans), the file name and its directory.
struct Cx<'a> {
    src: &'a str,
    path: &'a Path,
    dir: &'a Path,
}

impl Cx<'_> {
    fn err(&self, loc: Option<Range<usize>>, msg: impl Into<String>) -> Error {
        match loc {
            Some(r) => {
                let (line, col) = line_col(self.src, r.start);
                Error::at(self.path, line, Some(col), msg)
            }
            None => Error::file(self.path, msg),
        }
    }
}

/// A table (or inline table) of the document, with its name for messages.
struct Tbl<'a> {
    t: &'a dyn TableLike,
    /// How messages name it: `[camera]`, `[[spheres]]`, `materials.red.gloss`.
    display: String,
    /// Key path of the table, `""` for the root, `spheres[2]`.
    path: String,
    /// Where it is written (header or inline table).
    loc: Option<Range<usize>>,
}

/// One key's value in a table.
struct Field<'a> {
    item: &'a Item,
    key_loc: Option<Range<usize>>,
    /// Full key path: `spheres[2].radius`.
    path: String,
}

impl<'a> Tbl<'a> {
    fn child_path(&self, key: &str) -> String {
        if self.path.is_empty() { key.to_string() } else { format!("{}.{key}", self.path) }
    }

    fn err(&self, cx: &Cx, msg: impl Into<String>) -> Error {
        cx.err(self.loc.clone(), msg)
    }

    fn check_keys(&self, cx: &Cx, allowed: &[&str]) -> Result<()> {
        for (key, _) in self.t.iter() {
            if allowed.contains(&key) {
                continue;
            }
            let loc = self.t.get_key_value(key).and_then(|(k, _)| k.span());
            let hint = match suggest(key, allowed.iter().copied()) {
                Some(s) => format!(", did you mean `{s}`?"),
                None => format!(" (expected one of {})", list(allowed.iter().copied())),
            };
            return Err(cx.err(loc, format!("unknown key `{key}` in {}{hint}", self.display)));
        }
        Ok(())
    }

    fn get(&self, key: &str) -> Option<Field<'a>> {
        let (k, item) = self.t.get_key_value(key)?;
        if item.is_none() {
            return None;
        }
        Some(Field { item, key_loc: k.span(), path: self.child_path(key) })
    }

    fn req(&self, cx: &Cx, key: &str) -> Result<Field<'a>> {
        self.get(key).ok_or_else(|| self.err(cx, format!("missing key `{key}` in {}", self.display)))
    }

    fn entries(&self) -> Vec<(String, Field<'a>)> {
        self.t.iter().filter_map(|(k, _)| self.get(k).map(|f| (k.to_string(), f))).collect()
    }
}

impl<'a> Field<'a> {
    fn loc(&self) -> Option<Range<usize>> {
        self.item.span().or_else(|| self.key_loc.clone())
    }
    fn line_col(&self, cx: &Cx) -> (usize, usize) {
        line_col(cx.src, self.loc().map_or(0, |r| r.start))
    }
    fn err(&self, cx: &Cx, msg: impl Into<String>) -> Error {
        cx.err(self.loc(), msg)
    }
    fn key_err(&self, cx: &Cx, msg: impl Into<String>) -> Error {
        cx.err(self.key_loc.clone().or_else(|| self.loc()), msg)
    }
    fn type_err(&self, cx: &Cx, expected: &str) -> Error {
        self.err(cx, format!("expected {expected} for `{}`, found {}", self.path, item_kind(self.item)))
    }
    fn value(&self, cx: &Cx, expected: &str) -> Result<&'a Value> {
        self.item.as_value().ok_or_else(|| self.type_err(cx, expected))
    }

    fn table(&self, cx: &Cx, display: &str) -> Result<Tbl<'a>> {
        let t = self.item.as_table_like().ok_or_else(|| self.type_err(cx, "a table"))?;
        Ok(Tbl { t, display: display.to_string(), path: self.path.clone(), loc: self.loc() })
    }

    /// `[[name]]` tables, or an inline array of inline tables.
    fn array_of_tables(&self, cx: &Cx, display: &str) -> Result<Vec<Tbl<'a>>> {
        let mut out = Vec::new();
        match self.item {
            Item::ArrayOfTables(a) => {
                for (i, t) in a.iter().enumerate() {
                    let loc = t.span().or_else(|| self.loc());
                    out.push(Tbl { t, display: display.to_string(), path: format!("{}[{i}]", self.path), loc });
                }
            }
            Item::Value(Value::Array(a)) => {
                for (i, v) in a.iter().enumerate() {
                    let path = format!("{}[{i}]", self.path);
                    let Value::InlineTable(t) = v else {
                        return Err(cx.err(v.span(), format!("expected a table for `{path}`, found {}", value_kind(v))));
                    };
                    out.push(Tbl { t, display: display.to_string(), path, loc: v.span() });
                }
            }
            _ => return Err(self.type_err(cx, &format!("an array of tables ({display})"))),
        }
        Ok(out)
    }

    fn number(&self, cx: &Cx) -> Result<f32> {
        number(cx, self.value(cx, "a number")?, &self.path, self.loc())
    }

    fn int_in(&self, cx: &Cx, lo: i64, hi: i64) -> Result<i64> {
        let v = self.value(cx, "an integer")?;
        let Value::Integer(i) = v else {
            return Err(self.type_err(cx, "an integer"));
        };
        let i = *i.value();
        if i < lo || i > hi {
            let range = if hi == i64::MAX { format!(">= {lo}") } else { format!("in {lo}..={hi}") };
            return Err(self.err(cx, format!("`{}` must be {range}, found {i}", self.path)));
        }
        Ok(i)
    }

    fn string(&self, cx: &Cx) -> Result<String> {
        match self.value(cx, "a string")? {
            Value::String(s) => Ok(s.value().clone()),
            _ => Err(self.type_err(cx, "a string")),
        }
    }

    fn vec3(&self, cx: &Cx) -> Result<Vec3> {
        let v = self.value(cx, "an array of 3 numbers")?;
        vecn::<3>(cx, v, &self.path, self.loc()).map(Vec3::from_array)
    }

    fn vec3_or_scalar(&self, cx: &Cx, expected: &str) -> Result<Vec3> {
        match self.value(cx, expected)? {
            v @ (Value::Integer(_) | Value::Float(_)) => Ok(Vec3::splat(number(cx, v, &self.path, self.loc())?)),
            v @ Value::Array(_) => vecn::<3>(cx, v, &self.path, self.loc()).map(Vec3::from_array),
            _ => Err(self.type_err(cx, expected)),
        }
    }

    /// A colour: a number s (= [s, s, s]) or [r, g, b], every component >= 0.
    fn colour(&self, cx: &Cx) -> Result<Vec3> {
        let c = self.vec3_or_scalar(cx, "a colour (a number or an array of 3 numbers)")?;
        if c.min_element() < 0.0 {
            return Err(self.err(cx, format!("`{}` must be >= 0 in every component, found {c}", self.path)));
        }
        Ok(c)
    }

    /// An array of exactly 3 elements, each read by `elem`.
    fn triple<T>(
        &self,
        cx: &Cx,
        elem: impl Fn(&Cx, &Value, &str, Option<Range<usize>>) -> Result<T>,
    ) -> Result<[T; 3]> {
        let expected = "an array of 3 arrays";
        let Value::Array(a) = self.value(cx, expected)? else {
            return Err(self.type_err(cx, expected));
        };
        if a.len() != 3 {
            return Err(self.err(cx, format!("expected {expected} for `{}`, found {} elements", self.path, a.len())));
        }
        let mut out = Vec::with_capacity(3);
        for (i, v) in a.iter().enumerate() {
            out.push(elem(cx, v, &format!("{}[{i}]", self.path), v.span().or_else(|| self.loc()))?);
        }
        Ok(out.try_into().unwrap_or_else(|_| unreachable!("three elements")))
    }

    /// The index of the material or texture this string names.
    fn lookup(&self, cx: &Cx, what: &str, table: &str, names: &HashMap<String, u32>) -> Result<u32> {
        let name = self.string(cx)?;
        if let Some(&i) = names.get(&name) {
            return Ok(i);
        }
        let mut known: Vec<&str> = names.keys().map(String::as_str).collect();
        known.sort_unstable();
        let hint = match suggest(&name, known.iter().copied()) {
            Some(s) => format!(", did you mean `{s}`?"),
            None if known.is_empty() => format!(" (the scene defines no [{table}.NAME])"),
            None => format!(" (defined: {})", list(known.iter().copied())),
        };
        Err(self.err(cx, format!("unknown {what} `{name}` for `{}`{hint}", self.path)))
    }
}

fn number(cx: &Cx, v: &Value, what: &str, loc: Option<Range<usize>>) -> Result<f32> {
    let loc = v.span().or(loc);
    let x = match v {
        Value::Integer(i) => *i.value() as f64,
        Value::Float(f) => *f.value(),
        _ => {
            return Err(cx.err(loc, format!("expected a number for `{what}`, found {}", value_kind(v))));
        }
    };
    let y = x as f32;
    if !y.is_finite() {
        let shown = if x.is_finite() { format!("{x:e}") } else { x.to_string() };
        return Err(cx.err(loc, format!("`{what}` must be a finite number, found {shown}")));
    }
    Ok(y)
}

fn vecn<const N: usize>(cx: &Cx, v: &Value, what: &str, loc: Option<Range<usize>>) -> Result<[f32; N]> {
    let loc = v.span().or(loc);
    let Value::Array(a) = v else {
        return Err(cx.err(loc, format!("expected an array of {N} numbers for `{what}`, found {}", value_kind(v))));
    };
    if a.len() != N {
        return Err(cx.err(loc, format!("expected an array of {N} numbers for `{what}`, found {} elements", a.len())));
    }
    let mut out = [0.0; N];
    for (i, (o, e)) in out.iter_mut().zip(a.iter()).enumerate() {
        *o = number(cx, e, &format!("{what}[{i}]"), loc.clone())?;
    }
    Ok(out)
}

fn item_kind(item: &Item) -> &'static str {
    match item {
        Item::None => "nothing",
        Item::Value(v) => value_kind(v),
        Item::Table(_) => "a table",
        Item::ArrayOfTables(_) => "an array of tables",
    }
}

fn value_kind(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::InlineTable(_) => "a table",
    }
}

/// The candidate closest to `word`, if it is close enough to be a likely typo.
fn suggest<'s>(word: &str, candidates: impl Iterator<Item = &'s str>) -> Option<&'s str> {
    candidates
        .map(|c| (strsim::jaro_winkler(word, c), c))
        .filter(|(score, _)| *score >= 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
}

fn list<'s>(names: impl Iterator<Item = &'s str>) -> String {
    names.map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
}
