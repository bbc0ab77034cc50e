//! `[textures.NAME]` and `[materials.NAME]`.

use super::MAX_SAMPLES;
use super::meshes::Prefetched;
use super::reader::{Cx, Tbl};
use crate::Result;
use crate::scene::{Gloss, Material, SceneBuilder, TextureMode};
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

/// `[textures.NAME]`: each texture file loaded; the names' indices.
pub(super) fn textures(
    cx: &Cx,
    root: &Tbl,
    files: &mut Prefetched,
    b: &mut SceneBuilder,
) -> Result<HashMap<String, u32>> {
    let mut textures: HashMap<String, u32> = HashMap::new();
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
            let full = cx.dir.join(&file);
            let tex = files
                .texels(&full)
                .map(|t| {
                    b.add_input(t.source.clone());
                    t.into_texture(&name, mode)
                })
                .map_err(|e| file_f.err(cx, format!("cannot load texture file `{file}`: {e}")))?;
            textures.insert(name, b.add_texture(tex));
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

/// `[materials.NAME]`: the names' indices.
pub(super) fn materials(
    cx: &Cx,
    root: &Tbl,
    textures: &HashMap<String, u32>,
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
                Some(f) => Some(f.lookup(cx, "texture", "textures", textures)?),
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
    Ok(materials)
}
