//! The Rust API's own answers for the Python tests: a structure built from plain Python lists
//! (no numpy, no conversion of the package's), each ray traced alone on the calling thread,
//! for comparison with what the package's queries return.

use octoray_intersect::glam::Vec3;
use octoray_intersect::{Accel, AllHitsScratch, BuildQuality, Ray};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A closest hit or a listed hit: (t, geometry, primitive, u, v).
type HitTuple = (f32, u32, u32, f32, f32);

/// For each ray (origin and direction, six floats) of a scene of one mesh (geometry 0) and,
/// when `centres` is not empty, one set of spheres (geometry 1): its closest hit (or None) and
/// every hit `Accel::intersect_all1` lists.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn reference_hits(
    vertices: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
    centres: Vec<[f32; 3]>,
    radii: Vec<f32>,
    rays: Vec<[f32; 6]>,
    build_quality: &str,
) -> PyResult<Vec<(Option<HitTuple>, Vec<HitTuple>)>> {
    let quality = match build_quality {
        "low" => BuildQuality::Fast,
        "medium" => BuildQuality::Medium,
        _ => BuildQuality::High,
    };
    let mut b = Accel::builder().quality(quality);
    b.triangles(&vertices, &triangles).map_err(|e| PyValueError::new_err(e.to_string()))?;
    if !centres.is_empty() {
        b.spheres(&centres, &radii).map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    let accel = b.build();
    let mut scratch = AllHitsScratch::default();
    let mut hits = Vec::new();
    let tuple = |h: &octoray_intersect::Hit| (h.t, h.geometry, h.primitive, h.u, h.v);
    Ok(rays
        .iter()
        .map(|r| {
            let ray = Ray::new(Vec3::new(r[0], r[1], r[2]), Vec3::new(r[3], r[4], r[5]));
            accel.intersect_all1(&ray, &mut hits, &mut scratch);
            (accel.intersect1(&ray).as_ref().map(tuple), hits.iter().map(tuple).collect())
        })
        .collect())
}
