//! `[textures.NAME]` and `[materials.NAME]`.

use super::MAX_SAMPLES;
use super::meshes::Prefetched;
use super::reader::{Cx, Field, Tbl};
use crate::Result;
use crate::formats::texture_io;
use crate::scene::{Gloss, Material, SceneBuilder, Texture, TextureMode};
use glam::Vec3;
use std::collections::HashMap;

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
    "translucency",
    "texture",
];
const GLOSS_KEYS: &[&str] = &["radius", "samples"];

/// A `[textures.NAME]` entry, read and checked; its file is decoded when a material first
/// uses it ([`Textures::scene_index`]).
struct TextureEntry<'a> {
    name: String,
    file: String,
    file_f: Field<'a>,
    mode: TextureMode,
    /// Its index among the scene's textures, once loaded.
    loaded: Option<u32>,
}

/// The `[textures.NAME]` entries: names to entries (for lookups), and the entries.
pub(super) struct Textures<'a> {
    names: HashMap<String, u32>,
    entries: Vec<TextureEntry<'a>>,
}

impl Textures<'_> {
    /// The scene's texture of entry `i`: decoded on first use; an entry of the same file and
    /// mode shares it, one of the same file in another mode copies its texels (a file is
    /// decoded once).
    fn scene_index(&mut self, i: u32, cx: &Cx, files: &mut Prefetched, b: &mut SceneBuilder) -> Result<u32> {
        let e = &self.entries[i as usize];
        if let Some(t) = e.loaded {
            return Ok(t);
        }
        let loaded = |same_mode: bool| {
            let same = |o: &&TextureEntry| o.file == e.file && (!same_mode || o.mode == e.mode);
            self.entries.iter().filter(same).find_map(|o| o.loaded)
        };
        let t = match (loaded(true), loaded(false)) {
            (Some(t), _) => t,
            (None, Some(other)) => {
                let texels = b.scene().textures[other as usize].clone();
                b.add_texture(Texture { name: e.name.clone(), mode: e.mode, ..texels })
            }
            (None, None) => {
                let t = files
                    .texels(&cx.dir.join(&e.file))
                    .map_err(|err| e.file_f.err(cx, format!("cannot load texture file `{}`: {err}", e.file)))?;
                b.add_input(t.source.clone());
                b.add_texture(t.into_texture(&e.name, e.mode))
            }
        };
        self.entries[i as usize].loaded = Some(t);
        Ok(t)
    }

    /// After the materials: the entries no material uses, checked as far as their headers
    /// (the file is a PNG or JPEG within the texture limits) but not decoded, each with a
    /// warning.
    fn check_unused(&self, cx: &Cx, b: &mut SceneBuilder) -> Result<()> {
        for e in self.entries.iter().filter(|e| e.loaded.is_none()) {
            let full = cx.dir.join(&e.file);
            texture_io::check_texture_file(&full)
                .map_err(|err| e.file_f.err(cx, format!("cannot load texture file `{}`: {err}", e.file)))?;
            b.warn(format!("texture `{}` ({}) is used by no material: not loaded", e.name, e.file));
        }
        Ok(())
    }
}

/// The names of the textures `[materials.*]` tables use (`texture = "NAME"`): those decoded.
pub(super) fn used_textures(materials: Option<&toml_edit::Item>) -> Vec<String> {
    let Some(all) = materials.and_then(toml_edit::Item::as_table_like) else { return Vec::new() };
    all.iter().filter_map(|(_, m)| m.as_table_like()?.get("texture")?.as_str().map(str::to_string)).collect()
}

/// `[textures.NAME]`: each entry read and checked (its file is decoded when a material uses
/// it).
pub(super) fn textures<'a>(cx: &Cx, root: &Tbl<'a>) -> Result<Textures<'a>> {
    let mut textures = Textures { names: HashMap::new(), entries: Vec::new() };
    if let Some(all) = root.get("textures") {
        for (name, f) in all.table(cx, "[textures]")?.entries() {
            let t = f.table(cx, &format!("[textures.{name}]"))?;
            t.check_keys(cx, TEXTURE_KEYS)?;
            let file_f = t.req(cx, "file")?;
            let file = file_f.string(cx)?;
            let blend = t.get("blend_color");
            let mode = match t.get("mode") {
                None => "modulate".to_string(),
                Some(m) => m.string(cx)?,
            };
            let mode = match mode.as_str() {
                "modulate" => {
                    if let Some(bc) = blend {
                        return Err(bc.err(
                            cx,
                            format!("`textures.{name}.blend_color` is only used with mode = \"blend\" (this texture modulates)"),
                        ));
                    }
                    TextureMode::Modulate
                }
                "blend" => match blend {
                    Some(bc) => TextureMode::Blend(bc.colour(cx)?),
                    None => {
                        return Err(t.err(
                            cx,
                            format!("missing key `blend_color` in [textures.{name}] (mode = \"blend\" needs it)"),
                        ));
                    }
                },
                other => {
                    let f = t.get("mode").expect("mode was read");
                    return Err(f.err(
                        cx,
                        format!("expected \"modulate\" or \"blend\" for `textures.{name}.mode`, found \"{other}\""),
                    ));
                }
            };
            textures.names.insert(name.clone(), textures.entries.len() as u32);
            textures.entries.push(TextureEntry { name, file, file_f, mode, loaded: None });
        }
    }
    Ok(textures)
}

/// A glossy lobe's table, `key = { radius = R, samples = N }` (`gloss`, `translucency`) of
/// material `name`; [`Gloss::NONE`] when absent.
fn lobe(cx: &Cx, t: &Tbl, name: &str, key: &str) -> Result<Gloss> {
    let Some(g) = t.get(key) else {
        return Ok(Gloss::NONE);
    };
    let g = g.table(cx, &format!("`materials.{name}.{key}`"))?;
    g.check_keys(cx, GLOSS_KEYS)?;
    let rf = g.req(cx, "radius")?;
    let radius = rf.number(cx)?;
    if radius < 0.0 {
        return Err(rf.err(cx, format!("`{}` must be >= 0, found {radius}", rf.path)));
    }
    let samples = g.req(cx, "samples")?.int_in(cx, 1, MAX_SAMPLES)? as u32;
    Ok(Gloss { radius, samples })
}

/// `[materials.NAME]`: the names' indices. The textures they use are decoded here, on first
/// use; the unused ones are checked and warned about after them.
pub(super) fn materials(
    cx: &Cx,
    root: &Tbl,
    textures: &mut Textures,
    files: &mut Prefetched,
    b: &mut SceneBuilder,
) -> Result<HashMap<String, u32>> {
    let mut materials: HashMap<String, u32> = HashMap::new();
    if let Some(all) = root.get("materials") {
        for (name, f) in all.table(cx, "[materials]")?.entries() {
            let t = f.table(cx, &format!("[materials.{name}]"))?;
            t.check_keys(cx, MATERIAL_KEYS)?;
            let d = Material::default();
            let colour = |key: &str, dflt: Vec3| t.get(key).map_or(Ok(dflt), |f| f.colour(cx));
            let color = colour("color", Vec3::ONE)?;
            let ambient = colour("ambient", d.ambient)? * color;
            let diffuse = colour("diffuse", d.diffuse)? * color;
            let specular = colour("specular", d.specular)?;
            let reflectivity = colour("reflectivity", d.reflectivity)?;
            let transmission = colour("transmission", d.transmission)?;
            let shininess = match t.get("shininess") {
                Some(f) => {
                    let v = f.number(cx)?;
                    if v < 0.0 {
                        return Err(f.err(cx, format!("`{}` must be >= 0, found {v}", f.path)));
                    }
                    v
                }
                None => d.shininess,
            };
            let ior = match t.get("ior") {
                Some(f) => {
                    let v = f.number(cx)?;
                    if v <= 0.0 {
                        return Err(f.err(cx, format!("`{}` must be > 0, found {v}", f.path)));
                    }
                    v
                }
                None => d.ior,
            };
            let gloss = lobe(cx, &t, &name, "gloss")?;
            let translucency = lobe(cx, &t, &name, "translucency")?;
            let texture = match t.get("texture") {
                None => None,
                Some(f) => {
                    let entry = f.lookup(cx, "texture", "textures", &textures.names)?;
                    Some(textures.scene_index(entry, cx, files, b)?)
                }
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
                translucency,
                texture,
            };
            materials.insert(name, b.add_material(m));
        }
    }
    textures.check_unused(cx, b)?;
    Ok(materials)
}
