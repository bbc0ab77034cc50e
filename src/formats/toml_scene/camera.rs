//! `[camera]`, `[render]` and `[world]`: the view and the settings.

use super::reader::{Cx, Tbl, vecn};
use super::{MAX_SAMPLES, MAX_SIDE};
use crate::scene::{Camera, Lens, RenderSettings, SceneBuilder, Shutter};
use crate::{Error, Result};
use glam::Vec3;

const CAMERA_KEYS: &[&str] =
    &["eye", "look_at", "up", "fov", "width", "height", "aperture", "focus_distance", "focus_point", "shutter"];
const RENDER_KEYS: &[&str] = &["aa", "max_depth", "cutoff", "seed"];
const WORLD_KEYS: &[&str] = &["background", "ambient"];

/// `[camera]`: eye, look_at, up, fov, width and height, the lens, and the shutter.
pub(super) fn camera(cx: &Cx, root: &Tbl) -> Result<(Camera, Shutter)> {
    let path = cx.path;
    let Some(camera) = root.get("camera") else {
        return Err(Error::file(path, "missing table [camera] (it needs at least `eye` and `look_at`)"));
    };
    let camera = camera.table(cx, "[camera]")?;
    camera.check_keys(cx, CAMERA_KEYS)?;
    let eye_f = camera.req(cx, "eye")?;
    let eye = eye_f.point(cx)?;
    let look_f = camera.req(cx, "look_at")?;
    let look_at = look_f.point(cx)?;
    if (look_at - eye).normalize_or_zero() == Vec3::ZERO {
        return Err(look_f.err(cx, "`camera.look_at` must differ from `camera.eye`"));
    }
    let up = match camera.get("up") {
        Some(f) => {
            let up = f.point(cx)?;
            let forward = (look_at - eye).normalize();
            let u = up.normalize_or_zero();
            if u == Vec3::ZERO || forward.cross(u).length_squared() < 1e-12 {
                return Err(
                    f.err(cx, "`camera.up` must be nonzero and not parallel to the view direction (look_at - eye)")
                );
            }
            up
        }
        None => {
            let forward = (look_at - eye).normalize();
            if forward.cross(Vec3::Y).length_squared() < 1e-12 {
                return Err(look_f.err(
                    cx,
                    "the view direction (look_at - eye) is parallel to the default `up` [0, 1, 0]: give `camera.up`",
                ));
            }
            Vec3::Y
        }
    };
    let fov = match camera.get("fov") {
        Some(f) => {
            let v = f.number(cx)?;
            if !(v > 0.0 && v < 180.0) {
                return Err(f.err(cx, format!("`camera.fov` must be in (0, 180) degrees, found {v}")));
            }
            v
        }
        None => 45.0,
    };
    let width = camera.get("width").map_or(Ok(800), |f| f.int_in(cx, 1, MAX_SIDE))? as u32;
    let height = camera.get("height").map_or(Ok(600), |f| f.int_in(cx, 1, MAX_SIDE))? as u32;
    let mut cam = Camera { eye, look_at, up, vfov_deg: fov, width, height, lens: Lens::PINHOLE };
    cam.lens = lens(cx, &camera, &cam)?;
    Ok((cam, shutter(cx, &camera)?))
}

/// The lens keys of `[camera]`: `aperture` (the lens radius, default 0: a pinhole) and the
/// plane of focus, by `focus_distance` or `focus_point` (default: through `look_at`).
fn lens(cx: &Cx, camera: &Tbl, cam: &Camera) -> Result<Lens> {
    let radius = match camera.get("aperture") {
        Some(f) => {
            let v = f.length(cx)?;
            if v < 0.0 {
                return Err(f.err(cx, format!("`camera.aperture` (the lens radius) must be >= 0, found {v}")));
            }
            v
        }
        None => 0.0,
    };
    let focus_distance = match (camera.get("focus_distance"), camera.get("focus_point")) {
        (Some(_), Some(p)) => {
            return Err(p.key_err(
                cx,
                "`camera.focus_point` and `camera.focus_distance` both place the plane of focus: give one of them",
            ));
        }
        (Some(f), None) => {
            let v = f.length(cx)?;
            if v <= 0.0 {
                return Err(f.err(cx, format!("`camera.focus_distance` must be > 0, found {v}")));
            }
            v
        }
        (None, Some(f)) => {
            let v = cam.focus_distance_of(f.point(cx)?);
            if v <= 0.0 {
                return Err(f.err(
                    cx,
                    format!(
                        "`camera.focus_point` must lie in front of the eye: its distance along the view \
                         direction must be > 0, found {v}"
                    ),
                ));
            }
            v
        }
        (None, None) => (cam.look_at - cam.eye).length(),
    };
    Ok(if radius > 0.0 { Lens { radius, focus_distance } } else { Lens::PINHOLE })
}

/// The largest |time| of `camera.shutter`: a moving primitive's displacement velocity·t stays
/// far inside f32 (velocities are within the coordinate limit, and the displacement is checked
/// against it at the end of the load).
pub(super) const MAX_SHUTTER_TIME: f32 = 1e6;

/// `camera.shutter = [open, close]` (default [0, 0]: no motion blur): open ≤ close, both
/// finite and within ±[`MAX_SHUTTER_TIME`].
fn shutter(cx: &Cx, camera: &Tbl) -> Result<Shutter> {
    let Some(f) = camera.get("shutter") else {
        return Ok(Shutter::INSTANT);
    };
    let v = f.value(cx, "an array of 2 numbers ([open, close])")?;
    let [open, close] = vecn::<2>(cx, v, &f.path, f.loc())?;
    for (what, v) in [("open", open), ("close", close)] {
        if v.abs() > MAX_SHUTTER_TIME {
            return Err(
                f.err(cx, format!("`camera.shutter` {what} time must be within ±{MAX_SHUTTER_TIME:e}, found {v:e}"))
            );
        }
    }
    if close < open {
        return Err(f.err(
            cx,
            format!("`camera.shutter` = [open, close] must close at or after it opens, found [{open}, {close}]"),
        ));
    }
    Ok(Shutter { open, close })
}

/// `[render]`: aa, max_depth, cutoff and seed.
pub(super) fn render_settings(cx: &Cx, root: &Tbl, b: &mut SceneBuilder) -> Result<()> {
    if let Some(render) = root.get("render") {
        let render = render.table(cx, "[render]")?;
        render.check_keys(cx, RENDER_KEYS)?;
        let d = RenderSettings::default();
        let aa = render.get("aa").map_or(Ok(d.aa as i64), |f| f.int_in(cx, 1, MAX_SAMPLES))? as u32;
        let max_depth = render.get("max_depth").map_or(Ok(d.max_depth as i64), |f| f.int_in(cx, 1, 64))? as u32;
        let cutoff = match render.get("cutoff") {
            Some(f) => {
                let v = f.number(cx)?;
                if !(0.0..1.0).contains(&v) {
                    return Err(f.err(cx, format!("`render.cutoff` must be in [0, 1), found {v}")));
                }
                v
            }
            None => d.cutoff,
        };
        let seed = render.get("seed").map_or(Ok(d.seed as i64), |f| f.int_in(cx, 0, i64::MAX))? as u64;
        b.scene_mut().settings = RenderSettings { aa, max_depth, cutoff, seed, ..d };
    }
    Ok(())
}

/// `[world]`: background and ambient colours.
pub(super) fn world(cx: &Cx, root: &Tbl, b: &mut SceneBuilder) -> Result<()> {
    if let Some(world) = root.get("world") {
        let world = world.table(cx, "[world]")?;
        world.check_keys(cx, WORLD_KEYS)?;
        if let Some(f) = world.get("background") {
            b.scene_mut().background = f.colour(cx)?;
        }
        if let Some(f) = world.get("ambient") {
            b.scene_mut().ambient = f.colour(cx)?;
        }
    }
    Ok(())
}
