//! What shading needs of a hit: position, geometric and shading normals facing the incoming
//! ray, texture coordinates and material. Shared by every engine.

use crate::scene::{MeshView, Scene, Transform, Triangle};
use glam::{Vec2, Vec3};
use octoray_intersect::accel::Primitives;
use octoray_intersect::geometry::Hit;
use octoray_intersect::geometry::{Ray, Real, RealVec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint<R: Real = f32> {
    /// Hit position, rebuilt from the primitive (not o + t·d) for accuracy.
    pub p: R::V3,
    /// Per-coordinate bound on |p − p_exact|, p_exact a point of the exact surface: the forward
    /// error of the operations that built p (the offset of secondary rays is derived from it,
    /// [`octoray_intersect::geometry::offset_ray_origin`]).
    pub p_error: R::V3,
    /// Unit geometric normal on the side the ray came from.
    pub ng: R::V3,
    /// Unit shading normal (interpolated vertex normal, else ng) on the same side.
    pub ns: R::V3,
    /// Texture coordinates; (0, 0) when the material has no texture (not computed).
    pub uv: Vec2,
    pub material: u32,
    /// True when the ray arrived on the outside (against the outward geometric normal).
    pub entering: bool,
}

/// Spherical texture coordinates of a unit direction from a sphere's centre: u runs around the
/// y axis from −x (u = 0) through +z, v from the south pole (0) to the north pole (1).
#[inline]
pub fn sphere_uv(n: Vec3) -> Vec2 {
    let u = 0.5 + n.z.atan2(-n.x) * (0.5 * std::f32::consts::FRAC_1_PI);
    let v = 0.5 + n.y.clamp(-1.0, 1.0).asin() * std::f32::consts::FRAC_1_PI;
    Vec2::new(u.clamp(0.0, 1.0), v)
}

/// Texture coordinates of the point of barycentrics (w, u, v) of triangle `t`: its vertex UVs
/// interpolated, or (u, v) itself when it has none.
#[inline]
pub fn triangle_uv(scene: &Scene, t: &Triangle, u: f32, v: f32, w: f32) -> Vec2 {
    if t.has_uvs() {
        let vt = &scene.vertices.uvs;
        vt[t.uv[0] as usize] * w + vt[t.uv[1] as usize] * u + vt[t.uv[2] as usize] * v
    } else {
        Vec2::new(u, v)
    }
}

/// The surface point of `hit` in the ray's precision (texture coordinates in f32: they only
/// index textures).
pub fn surface_point<R: Real>(
    scene: &Scene,
    prims: &impl Primitives<R>,
    hit: &Hit<R>,
    ray: &Ray<R>,
) -> SurfacePoint<R> {
    surface_point_of(scene, scene.own_mesh(), prims, hit, ray)
}

/// [`surface_point`] of a hit on `mesh` (the scene's own primitives or a prototype's), whose
/// primitives are `prims`.
pub fn surface_point_of<R: Real>(
    scene: &Scene,
    mesh: MeshView,
    prims: &impl Primitives<R>,
    hit: &Hit<R>,
    ray: &Ray<R>,
) -> SurfacePoint<R> {
    let i = hit.primitive as usize;
    let (p, p_error, outward, shading, uv, material) = if i < prims.sphere_count() {
        let s = &mesh.spheres[i];
        let (center, radius) = prims.sphere(i);
        let q = ray.at(hit.t);
        // Reproject onto the sphere: removes the error of o + t·d along the ray.
        let d = q - center;
        let len = d.length();
        let n = if len > R::ZERO { d / len } else { R::V3::Z };
        let p = center + n * radius;
        // p is the exact c + r·n̂ of n̂ = d/|d| (the exact direction of the rounded d, a point of
        // the sphere) up to: |d| γ(3) (sum of squares, then the root), n = d/|d| γ(4), r·n γ(5),
        // c + r·n γ(6) of |c| + |r·n| (not of |p|: c and r·n may cancel).
        let p_error = (center.abs() + (n * radius).abs()) * R::gamma(6);
        // Texture coordinates only where a texture will read them (atan2 and asin are dear).
        let uv =
            if scene.materials[s.material as usize].texture.is_some() { sphere_uv(n.to_vec3()) } else { Vec2::ZERO };
        (p, p_error, n, n, uv, s.material)
    } else {
        let t = &mesh.triangles[i - prims.sphere_count()];
        let e = &prims.triangle(i - prims.sphere_count());
        let (u, v) = (hit.u, hit.v);
        let w = R::ONE - u - v;
        let p = e.v0 + e.e1 * u + e.e2 * v;
        // Forward error of (v0 + e1·u) + e2·v: γ(2)|v0| + γ(3)|e1·u| + γ(2)|e2·v|, plus the rounding
        // of the stored edges (e1 = fl(v1 − v0): ε/2·|e1| in f32, exact in f64), all within
        // γ(4)·(|v0| + |e1·u| + |e2·v|). The barycentrics' own error moves p within the plane
        // of (v0, v0 + e1, v0 + e2), so it needs no offset. The bound is taken in its largest
        // coordinate for all three: a triangle exact in one coordinate (a floor at y = 0) would
        // otherwise move its origins by one ULP of 0, a denormal, and denormal ray origins run
        // the traversal and kernels on the slow microcoded path.
        let p_error = R::V3::ONE * ((e.v0.abs() + (e.e1 * u).abs() + (e.e2 * v).abs()) * R::gamma(4)).max_element();
        let ng = e.e1.cross(e.e2).normalize_or_zero();
        let ns = if t.has_normals() {
            let vn = |k: usize| R::V3::from_vec3(scene.vertices.normals[t.n[k] as usize]);
            let n = vn(0) * w + vn(1) * u + vn(2) * v;
            let n = n.normalize_or_zero();
            // Zero-length or cancelling vertex normals: fall back to the geometric normal.
            if n == R::V3::ZERO { ng } else { n }
        } else {
            ng
        };
        let uv = if scene.materials[t.material as usize].texture.is_none() {
            Vec2::ZERO
        } else {
            triangle_uv(scene, t, u.to_f32(), v.to_f32(), w.to_f32())
        };
        (p, p_error, ng, ns, uv, t.material)
    };
    let entering = ray.dir.dot(outward) <= R::ZERO;
    let flip = if entering { R::ONE } else { -R::ONE };
    let ng = outward * flip;
    let mut ns = shading * flip;
    // An interpolated normal may lean past the horizon of the true surface: keep it on the
    // ray's side so shading and secondary rays stay consistent.
    if ns.dot(ng) < R::ZERO {
        ns = ng;
    }
    SurfacePoint { p, p_error, ng, ns, uv, material, entering }
}

/// The surface point of a hit on a placement of `mesh` through `transform`, the world ray
/// being `ray`: the object-space point of the hit of the ray moved into object space (as the
/// traversals move it), its position brought back to world space, its normals by the inverse
/// transpose (renormalised) and its error bound grown by both transforms' rounding. The
/// identity transforms nothing: the point is [`surface_point_of`]'s, bit for bit.
pub fn instance_surface_point<R: Real>(
    scene: &Scene,
    mesh: MeshView,
    prims: &impl Primitives<R>,
    transform: &Transform,
    hit: &Hit<R>,
    ray: &Ray<R>,
) -> SurfacePoint<R> {
    if transform.is_identity() {
        return surface_point_of(scene, mesh, prims, hit, ray);
    }
    let local = transform.ray_to_object(ray);
    let sp = surface_point_of(scene, mesh, prims, hit, &local);
    let p = transform.point_to_world::<R>(sp.p);
    let p_error = R::V3::ONE * transform.world_error::<R>(sp.p, sp.p_error, p).max_element();
    let ng = transform.normal_to_world::<R>(sp.ng).normalize_or_zero();
    let mut ns = transform.normal_to_world::<R>(sp.ns).normalize_or_zero();
    if ns.dot(ng) < R::ZERO || ns == R::V3::ZERO {
        ns = ng;
    }
    SurfacePoint { p, p_error, ng, ns, ..sp }
}
