//! `[[lights]]`, `[[spheres]]` and `[[triangles]]`.

use super::MAX_SAMPLES;
use super::chunks::Streamed;
use super::reader::{Cx, Tbl, point, vecn};
use crate::Result;
use crate::scene::{Light, NO_INDEX, SceneBuilder, Triangle};
use glam::{Vec2, Vec3};
use std::collections::HashMap;

const SPHERE_LIGHT_KEYS: &[&str] = &["type", "position", "color", "radius", "samples"];
const SPHERE_KEYS: &[&str] = &["center", "radius", "material", "velocity"];
const TRIANGLE_KEYS: &[&str] = &["vertices", "normals", "uvs", "material", "velocity"];

/// A primitive's `velocity` (default [0, 0, 0]: static), within the coordinate limit.
pub(super) fn velocity(cx: &Cx, t: &Tbl) -> Result<Vec3> {
    t.get("velocity").map_or(Ok(Vec3::ZERO), |f| f.point(cx))
}

/// `[[lights]]`: point and sphere lights.
pub(super) fn lights(cx: &Cx, root: &Tbl, arrays: &Streamed, b: &mut SceneBuilder) -> Result<()> {
    arrays.each(cx, root, "lights", "[[lights]]", |cx, t| {
        {
            if let Some(f) = t.get("velocity") {
                return Err(f.key_err(
                    cx,
                    format!("`{}`: lights do not move (motion blur moves spheres, triangles and meshes only)", f.path),
                ));
            }
            // Every key a light may have first (a misspelt `type` is reported as such),
            // then the sphere-only ones on point lights.
            t.check_keys(cx, SPHERE_LIGHT_KEYS)?;
            let tf = t.req(cx, "type")?;
            let kind = tf.string(cx)?;
            let sphere = match kind.as_str() {
                "point" => false,
                "sphere" => true,
                other => {
                    return Err(
                        tf.err(cx, format!("expected \"point\" or \"sphere\" for `{}`, found \"{other}\"", tf.path))
                    );
                }
            };
            if !sphere {
                for key in ["radius", "samples"] {
                    if let Some(f) = t.get(key) {
                        return Err(f.key_err(
                            cx,
                            format!("key `{key}` in [[lights]] is only for type = \"sphere\" (this is a point light)"),
                        ));
                    }
                }
            }
            let position = t.req(cx, "position")?.point(cx)?;
            let color = t.get("color").map_or(Ok(Vec3::ONE), |f| f.colour(cx))?;
            if sphere {
                let rf = t.req(cx, "radius")?;
                let radius = rf.length(cx)?;
                if radius < 0.0 {
                    return Err(rf.err(cx, format!("`{}` must be >= 0, found {radius}", rf.path)));
                }
                let samples = t.get("samples").map_or(Ok(1), |f| f.int_in(cx, 1, MAX_SAMPLES))? as u32;
                b.add_light(Light::Sphere { center: position, radius, color, samples });
            } else {
                b.add_light(Light::Point { position, color });
            }
        }
        Ok(())
    })
}

/// `[[spheres]]`.
pub(super) fn spheres(
    cx: &Cx,
    root: &Tbl,
    arrays: &Streamed,
    materials: &HashMap<String, u32>,
    b: &mut SceneBuilder,
) -> Result<()> {
    arrays.each(cx, root, "spheres", "[[spheres]]", |cx, t| {
        {
            t.check_keys(cx, SPHERE_KEYS)?;
            let center = t.req(cx, "center")?.point(cx)?;
            let rf = t.req(cx, "radius")?;
            let radius = rf.length(cx)?;
            if radius <= 0.0 {
                return Err(rf.err(cx, format!("`{}` must be > 0, found {radius}", rf.path)));
            }
            let material = t.req(cx, "material")?.lookup(cx, "material", "materials", materials)?;
            b.begin_motion(velocity(cx, t)?);
            b.add_sphere(center, radius, material);
            b.end_motion();
        }
        Ok(())
    })
}

/// `[[triangles]]`: vertices, and optional per-vertex normals and UVs.
pub(super) fn triangles(
    cx: &Cx,
    root: &Tbl,
    arrays: &Streamed,
    materials: &HashMap<String, u32>,
    b: &mut SceneBuilder,
) -> Result<()> {
    arrays.each(cx, root, "triangles", "[[triangles]]", |cx, t| {
        {
            t.check_keys(cx, TRIANGLE_KEYS)?;
            let p = t.req(cx, "vertices")?.triple(cx, point)?;
            let normals = match t.get("normals") {
                Some(f) => Some(f.triple(cx, |cx, v, what, loc| vecn::<3>(cx, v, what, loc).map(Vec3::from_array))?),
                None => None,
            };
            let uvs = match t.get("uvs") {
                Some(f) => Some(f.triple(cx, |cx, v, what, loc| vecn::<2>(cx, v, what, loc).map(Vec2::from_array))?),
                None => None,
            };
            let material = t.req(cx, "material")?.lookup(cx, "material", "materials", materials)?;
            let v = velocity(cx, t)?;
            let pi = p.map(|v| b.add_position(v));
            let ni = normals.map_or([NO_INDEX; 3], |n| n.map(|v| b.add_normal(normalize_or_keep_zero(v))));
            let ui = uvs.map_or([NO_INDEX; 3], |u| u.map(|v| b.add_uv(v)));
            b.begin_motion(v);
            b.add_triangle(Triangle { p: pi, n: ni, uv: ui, material });
            b.end_motion();
        }
        Ok(())
    })
}

/// `v / |v|`, or zero where `v` has no direction (the renderer then uses the geometric normal).
fn normalize_or_keep_zero(v: Vec3) -> Vec3 {
    crate::scene::limits::unit_or_zero(v)
}
