//! The scene: geometries added in order (numbered from 0), the structure over all of them built
//! on the first query after a change, and the queries of Open3D's `RaycastingScene` (closest hit,
//! occlusion, hit counts, every hit), each over a (n, 6) float32 array of rays.

use crate::pool;
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use octoray_intersect::glam::Vec3;
use octoray_intersect::{Accel, AccelBuilder, AllHitsScratch, BuildQuality, Coherence, Hit, Ray};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Rays a task of the pool traces.
const CHUNK: usize = 1024;

/// Open3D's (and Embree's) id of no geometry and no primitive.
const INVALID_ID: u32 = u32::MAX;

/// What a hit's normal is computed from.
enum Geometry {
    /// Each triangle's unit normal, (v1 − v0) × (v2 − v0) normalised, as Open3D reports it.
    Triangles(Vec<[f32; 3]>),
    Spheres(Vec<([f32; 3], f32)>),
}

#[pyclass(module = "octoray._octoray")]
pub struct Scene {
    builder: AccelBuilder,
    geometries: Vec<Geometry>,
    accel: OnceLock<Accel>,
}

/// A (n, k) C-contiguous array's rows (numpy's checks: the Python layer passes such arrays).
fn rows<'a, T: numpy::Element, const K: usize>(name: &str, a: &'a PyReadonlyArray2<'_, T>) -> PyResult<&'a [[T; K]]> {
    let shape = a.shape();
    let slice = a.as_slice().map_err(|_| PyValueError::new_err(format!("{name}: not a C-contiguous array")))?;
    if shape[1] != K {
        return Err(PyValueError::new_err(format!("{name}: shape ({}, {}), expected (n, {K})", shape[0], shape[1])));
    }
    Ok(slice.as_chunks::<K>().0)
}

fn non_finite<const K: usize>(name: &str, rows: &[[f32; K]]) -> PyResult<()> {
    match rows.par_iter().position_first(|r| !r.iter().all(|c| c.is_finite())) {
        Some(i) => Err(PyValueError::new_err(format!("{name}[{i}] = {:?} is not finite (as float32)", rows[i]))),
        None => Ok(()),
    }
}

pyo3::create_exception!(
    _octoray,
    BadRay,
    PyValueError,
    "A ray with a non-finite component or a zero direction: args (its index, what is wrong)."
);

/// The first bad ray the chunks of a query found (each chunk checks its rays before tracing them,
/// in the same pass, so a query reads its rays once).
struct Faults(AtomicUsize);

impl Faults {
    fn new() -> Self {
        Faults(AtomicUsize::new(usize::MAX))
    }

    /// Whether chunk `k` (rays `k * CHUNK ..`) is free of bad rays; if not, notes the first.
    fn check(&self, k: usize, rays: &[[f32; 6]]) -> bool {
        match rays.iter().position(|r| ray_fault(r).is_some()) {
            None => true,
            Some(i) => {
                self.0.fetch_min(k * CHUNK + i, Ordering::Relaxed);
                false
            }
        }
    }

    /// `BadRay` for the first bad ray, if a chunk found one.
    fn result(&self, rays: &[[f32; 6]]) -> PyResult<()> {
        match self.0.load(Ordering::Relaxed) {
            usize::MAX => Ok(()),
            i => Err(BadRay::new_err((i, ray_fault(&rays[i]).unwrap_or("is bad")))),
        }
    }
}

fn ray_fault(r: &[f32; 6]) -> Option<&'static str> {
    if !r.iter().all(|c| c.is_finite()) {
        Some("has a non-finite component (as float32)")
    } else if r[3] == 0.0 && r[4] == 0.0 && r[5] == 0.0 {
        Some("has a zero direction")
    } else {
        None
    }
}

fn ray(r: &[f32; 6], tmin: f32, tmax: f32) -> Ray {
    Ray { origin: Vec3::new(r[0], r[1], r[2]), dir: Vec3::new(r[3], r[4], r[5]), tmin, tmax }
}

fn quality(name: &str) -> PyResult<BuildQuality> {
    match name {
        "low" | "fast" => Ok(BuildQuality::Fast),
        "medium" => Ok(BuildQuality::Medium),
        "high" => Ok(BuildQuality::High),
        _ => Err(PyValueError::new_err(format!("build_quality: {name:?} is not one of \"low\", \"medium\", \"high\""))),
    }
}

#[pymethods]
impl Scene {
    #[new]
    fn new(build_quality: &str) -> PyResult<Self> {
        Ok(Scene {
            builder: Accel::builder().quality(quality(build_quality)?),
            geometries: Vec::new(),
            accel: OnceLock::new(),
        })
    }

    /// Adds a mesh: vertices (n, 3) float32, triangles (m, 3) uint32 naming rows of vertices.
    fn add_triangles(
        &mut self,
        py: Python<'_>,
        vertices: PyReadonlyArray2<'_, f32>,
        triangles: PyReadonlyArray2<'_, u32>,
    ) -> PyResult<u32> {
        let v = rows::<f32, 3>("vertices", &vertices)?;
        let t = rows::<u32, 3>("triangles", &triangles)?;
        non_finite("vertices", v)?;
        if let Some(i) = t.iter().position(|t| t.iter().any(|&k| k as usize >= v.len())) {
            return Err(PyValueError::new_err(format!(
                "triangles[{i}] = {:?} names a vertex past the {} rows of vertices",
                t[i],
                v.len()
            )));
        }
        let normals = pool::detached(py, || {
            t.iter()
                .map(|t| {
                    let [a, b, c] = t.map(|k| Vec3::from(v[k as usize]));
                    (b - a).cross(c - a).normalize_or_zero().to_array()
                })
                .collect()
        })?;
        let id = self.builder.triangles(v, t).map_err(|e| PyValueError::new_err(e.to_string()))?;
        self.geometries.push(Geometry::Triangles(normals));
        self.accel = OnceLock::new();
        Ok(id)
    }

    /// Adds spheres: centres (n, 3) float32, radii (n,) float32, positive.
    fn add_spheres(&mut self, centres: PyReadonlyArray2<'_, f32>, radii: PyReadonlyArray1<'_, f32>) -> PyResult<u32> {
        let c = rows::<f32, 3>("centres", &centres)?;
        let r = radii.as_slice().map_err(|_| PyValueError::new_err("radii: not a contiguous array"))?;
        non_finite("centres", c)?;
        if r.len() != c.len() {
            return Err(PyValueError::new_err(format!(
                "radii: {} radii for {} centres (one radius per sphere)",
                r.len(),
                c.len()
            )));
        }
        if let Some(i) = r.iter().position(|r| !(*r > 0.0 && r.is_finite())) {
            return Err(PyValueError::new_err(format!(
                "radii[{i}] = {} is not a positive finite number (as float32)",
                r[i]
            )));
        }
        let id = self.builder.spheres(c, r).map_err(|e| PyValueError::new_err(e.to_string()))?;
        self.geometries.push(Geometry::Spheres(c.iter().copied().zip(r.iter().copied()).collect()));
        self.accel = OnceLock::new();
        Ok(id)
    }

    /// Builds the structure now (queries build it when needed).
    fn commit(&self, py: Python<'_>) -> PyResult<()> {
        pool::detached(py, || {
            self.accel();
        })
    }

    /// Triangles and spheres in all.
    fn primitive_count(&self) -> usize {
        self.geometries
            .iter()
            .map(|g| match g {
                Geometry::Triangles(n) => n.len(),
                Geometry::Spheres(s) => s.len(),
            })
            .sum()
    }

    /// Closest hits: (t_hit, geometry_ids, primitive_ids, primitive_uvs, primitive_normals).
    #[allow(clippy::type_complexity)]
    fn cast_rays<'py>(
        &self,
        py: Python<'py>,
        rays: PyReadonlyArray2<'py, f32>,
        nthreads: i64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<u32>>,
        Bound<'py, PyArray1<u32>>,
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray2<f32>>,
    )> {
        let rays = rows::<f32, 6>("rays", &rays)?;
        let n = rays.len();
        let t = PyArray1::<f32>::zeros(py, n, false);
        let g = PyArray1::<u32>::zeros(py, n, false);
        let p = PyArray1::<u32>::zeros(py, n, false);
        let uv = PyArray2::<f32>::zeros(py, [n, 2], false);
        let nrm = PyArray2::<f32>::zeros(py, [n, 3], false);
        // SAFETY: the arrays were just made here, contiguous, and nothing else holds them.
        let (ts, gs, ps, uvs, ns) = unsafe {
            (t.as_slice_mut()?, g.as_slice_mut()?, p.as_slice_mut()?, uv.as_slice_mut()?, nrm.as_slice_mut()?)
        };
        let faults = Faults::new();
        pool::run(py, nthreads, || {
            let accel = self.accel();
            let parts: Vec<_> = ts
                .chunks_mut(CHUNK)
                .zip(gs.chunks_mut(CHUNK))
                .zip(ps.chunks_mut(CHUNK))
                .zip(uvs.chunks_mut(2 * CHUNK))
                .zip(ns.chunks_mut(3 * CHUNK))
                .collect();
            rays.par_chunks(CHUNK).zip(parts).enumerate().for_each(|(k, (rays, ((((t, g), p), uv), nrm)))| {
                if !faults.check(k, rays) {
                    return;
                }
                // Traced as the stream API cuts them, 8 consecutive rays to a packet (packets
                // of scattered rays go lane by lane): a ray's hit does not depend on the rays
                // beside it, ties at equal t included (the lowest primitive wins), and the rays
                // have no far end whose rounding could differ.
                let stream: Vec<Ray> = rays.iter().map(|r| ray(r, 0.0, f32::INFINITY)).collect();
                let mut hits = vec![None; stream.len()];
                accel.intersect_stream(&stream, &mut hits, Coherence::Auto);
                for (i, hit) in hits.into_iter().enumerate() {
                    match hit {
                        Some(h) => {
                            (t[i], g[i], p[i]) = (h.t, h.geometry, h.primitive);
                            (uv[2 * i], uv[2 * i + 1]) = (h.u, h.v);
                        }
                        None => (t[i], g[i], p[i]) = (f32::INFINITY, INVALID_ID, INVALID_ID),
                    }
                }
                // The normals in a pass of their own: their loads (a cache miss each on a large
                // mesh) are independent, so they overlap, where between traversals they would
                // wait one by one.
                for (i, r) in rays.iter().enumerate() {
                    if g[i] != INVALID_ID {
                        nrm[3 * i..3 * i + 3].copy_from_slice(&self.normal(r, g[i], p[i], t[i]));
                    }
                }
            });
        })?;
        faults.result(rays)?;
        Ok((t, g, p, uv, nrm))
    }

    /// Whether each ray hits anything within (tnear, tfar).
    fn test_occlusions<'py>(
        &self,
        py: Python<'py>,
        rays: PyReadonlyArray2<'py, f32>,
        tnear: f32,
        tfar: f32,
        nthreads: i64,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        if !(tnear >= 0.0 && tnear.is_finite()) {
            return Err(PyValueError::new_err(format!("tnear: {tnear} is not a finite number >= 0")));
        }
        if !(tfar >= tnear) {
            return Err(PyValueError::new_err(format!("tfar: {tfar} is not a number >= tnear ({tnear})")));
        }
        let rays = rows::<f32, 6>("rays", &rays)?;
        let out = PyArray1::<bool>::zeros(py, rays.len(), false);
        // SAFETY: made here, contiguous, held by nothing else.
        let o = unsafe { out.as_slice_mut()? };
        let faults = Faults::new();
        pool::run(py, nthreads, || {
            let accel = self.accel();
            rays.par_chunks(CHUNK).zip(o.par_chunks_mut(CHUNK)).enumerate().for_each(|(k, (rays, o))| {
                if faults.check(k, rays) {
                    // One ray at a time: a packet's box tests against `tfar` round differently
                    // from one ray's, so a hit a few units in the last place below `tfar` could
                    // count in one and not the other.
                    for (r, o) in rays.iter().zip(o) {
                        *o = accel.occluded1(&ray(r, tnear, tfar));
                    }
                }
            });
        })?;
        faults.result(rays)?;
        Ok(out)
    }

    /// The number of surface crossings along each ray (`intersect_all1`'s hits).
    fn count_intersections<'py>(
        &self,
        py: Python<'py>,
        rays: PyReadonlyArray2<'py, f32>,
        nthreads: i64,
    ) -> PyResult<Bound<'py, PyArray1<i32>>> {
        let rays = rows::<f32, 6>("rays", &rays)?;
        let out = PyArray1::<i32>::zeros(py, rays.len(), false);
        // SAFETY: made here, contiguous, held by nothing else.
        let o = unsafe { out.as_slice_mut()? };
        let faults = Faults::new();
        pool::run(py, nthreads, || {
            let accel = self.accel();
            rays.par_chunks(CHUNK).zip(o.par_chunks_mut(CHUNK)).enumerate().for_each(|(k, (rays, o))| {
                if !faults.check(k, rays) {
                    return;
                }
                let mut scratch = AllHitsScratch::default();
                for (r, o) in rays.iter().zip(o) {
                    let n = accel.count_all1(&ray(r, 0.0, f32::INFINITY), &mut scratch);
                    *o = n.min(i32::MAX as usize) as i32;
                }
            });
        })?;
        faults.result(rays)?;
        Ok(out)
    }

    /// Every hit along each ray, nearest first: (ray_splits, ray_ids, geometry_ids,
    /// primitive_ids, primitive_uvs, t_hit).
    #[allow(clippy::type_complexity)]
    fn list_intersections<'py>(
        &self,
        py: Python<'py>,
        rays: PyReadonlyArray2<'py, f32>,
        nthreads: i64,
    ) -> PyResult<(
        Bound<'py, PyArray1<u32>>,
        Bound<'py, PyArray1<u32>>,
        Bound<'py, PyArray1<u32>>,
        Bound<'py, PyArray1<u32>>,
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f32>>,
    )> {
        let rays = rows::<f32, 6>("rays", &rays)?;
        // Each chunk's hits and its rays' hit counts, in ray order.
        let faults = Faults::new();
        let chunks: Vec<(Vec<Hit>, Vec<u32>)> = pool::run(py, nthreads, || {
            let accel = self.accel();
            rays.par_chunks(CHUNK)
                .enumerate()
                .map(|(k, rays)| {
                    let (mut all, mut counts) = (Vec::new(), Vec::with_capacity(rays.len()));
                    if !faults.check(k, rays) {
                        return (all, counts);
                    }
                    let (mut hits, mut scratch) = (Vec::new(), AllHitsScratch::default());
                    for r in rays {
                        accel.intersect_all1(&ray(r, 0.0, f32::INFINITY), &mut hits, &mut scratch);
                        all.extend_from_slice(&hits);
                        counts.push(hits.len() as u32);
                    }
                    (all, counts)
                })
                .collect()
        })?;
        faults.result(rays)?;
        let m: usize = chunks.iter().map(|c| c.0.len()).sum();
        if m > u32::MAX as usize {
            return Err(PyValueError::new_err(format!(
                "rays: {m} hits in all, more than the 2^32 - 1 that uint32 splits count"
            )));
        }
        let splits = PyArray1::<u32>::zeros(py, rays.len() + 1, false);
        let ray_ids = PyArray1::<u32>::zeros(py, m, false);
        let g = PyArray1::<u32>::zeros(py, m, false);
        let p = PyArray1::<u32>::zeros(py, m, false);
        let uv = PyArray2::<f32>::zeros(py, [m, 2], false);
        let t = PyArray1::<f32>::zeros(py, m, false);
        // SAFETY: made here, contiguous, held by nothing else.
        let (ss, rs, gs, ps, uvs, ts) = unsafe {
            (
                splits.as_slice_mut()?,
                ray_ids.as_slice_mut()?,
                g.as_slice_mut()?,
                p.as_slice_mut()?,
                uv.as_slice_mut()?,
                t.as_slice_mut()?,
            )
        };
        pool::detached(py, || {
            let (mut k, mut ray) = (0usize, 0usize);
            for (hits, counts) in &chunks {
                let mut hits = hits.iter();
                for &c in counts {
                    for h in hits.by_ref().take(c as usize) {
                        (rs[k], gs[k], ps[k], ts[k]) = (ray as u32, h.geometry, h.primitive, h.t);
                        (uvs[2 * k], uvs[2 * k + 1]) = (h.u, h.v);
                        k += 1;
                    }
                    ray += 1;
                    ss[ray] = k as u32;
                }
            }
        })?;
        Ok((splits, ray_ids, g, p, uv, t))
    }
}

impl Scene {
    /// The structure over every geometry added, built on first use after a change.
    fn accel(&self) -> &Accel {
        self.accel.get_or_init(|| self.builder.clone().build())
    }

    /// The unit normal of the hit of ray `r` on `primitive` of `geometry` at `t`: the triangle's,
    /// or the sphere's at the hit point.
    fn normal(&self, r: &[f32; 6], geometry: u32, primitive: u32, t: f32) -> [f32; 3] {
        match &self.geometries[geometry as usize] {
            Geometry::Triangles(n) => n[primitive as usize],
            Geometry::Spheres(s) => {
                let ray = ray(r, 0.0, f32::INFINITY);
                let (c, _) = s[primitive as usize];
                (ray.origin + ray.dir * t - Vec3::from(c)).normalize_or_zero().to_array()
            }
        }
    }
}
