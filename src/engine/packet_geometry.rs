//! The packet engine's geometry: a plain scene's one packet BVH over the scene's own
//! primitives (as it always was), or an instanced scene's packet BVH per mesh under the
//! top-level tree over its placements ([`Placements`]). One type for the wavefront stages and
//! the ray estimate: 8-ray and one-ray queries, and the surface points of hits.

use super::instanced::{Instanced, Placements, meets_placed, surface_point_placed};
use super::motion::{Moving, MovingGroups};
use super::scene_primitives::{MeshPrimitives, ScenePrimitives};
use crate::scene::Scene;
use crate::shading::geometry::HitGeometry;
use crate::shading::surface::SurfacePoint;
use crate::shading::surface8::{SurfacePoints8, surface_points8};
use octoray_intersect::accel::config::PacketLayout;
use octoray_intersect::accel::instances::PacketInstances;
use octoray_intersect::accel::{Aggregate, BuildOptions, BuildStages, Coherence, PacketBvh};
use octoray_intersect::geometry::{Hit, Hit8, Ray, Ray8, Vec3x8};
use octoray_intersect::kernels::TriangleTest;
use octoray_intersect::simd::f32x8;

/// The packet engine's moving groups (motion blur): each group's primitives, read in place,
/// and its packet BVH, queried one ray at a time (a ray's time moves it: packets of 8 rays
/// may have 8 times).
pub struct PacketMoving<'s> {
    groups: MovingGroups<'s>,
    prims: Vec<MeshPrimitives<'s>>,
    trees: Vec<PacketBvh>,
}

/// The queries of [`PacketMoving`]'s groups at a time.
pub type PacketMovingView<'a, 's> = Moving<'a, 's, MeshPrimitives<'s>, PacketBvh>;

impl<'s> PacketMoving<'s> {
    fn build(scene: &'s Scene, test: TriangleTest, layout: PacketLayout) -> Option<Self> {
        let groups = MovingGroups::of(scene)?;
        let prims: Vec<_> =
            groups.meshes.iter().map(|&mesh| MeshPrimitives { mesh, vertices: &scene.vertices, test }).collect();
        let trees = prims.iter().map(|p| PacketBvh::build_layout(p, BuildOptions::PACKET, layout)).collect();
        Some(PacketMoving { groups, prims, trees })
    }
    pub fn view(&self) -> PacketMovingView<'_, 's> {
        Moving { groups: &self.groups, prims: &self.prims, accels: &self.trees }
    }

    /// `rays` (lane l at time `times[l]`) moved into group g's frame: each origin moved by
    /// −velocity·t, lane by lane the scalar `Moving`'s operations (v·t, then origin − d).
    #[inline(always)]
    fn moved8(&self, g: usize, rays: &Ray8, times: f32x8) -> Ray8 {
        let v = self.groups.velocities[g];
        let d = Vec3x8 { x: f32x8::splat(v.x) * times, y: f32x8::splat(v.y) * times, z: f32x8::splat(v.z) * times };
        Ray8 { origin: rays.origin - d, ..*rays }
    }

    /// The moving groups' closest hits of 8 rays at their times, nearer than each lane's
    /// `rays.tmax` (the static hit's distance, or infinity): as the scalar `Moving::closest`
    /// of each lane, 8 lanes at a time (each group's packet BVH gives each lane the hit its
    /// one-ray query gives). `hits` gets the nearer ones, their distances in `hits.t`.
    #[inline(always)]
    pub fn closest8(&self, rays: &Ray8, times: f32x8, hits: &mut Hit8) {
        let mut tmax = rays.tmax;
        for (g, tree) in self.trees.iter().enumerate() {
            let mut r = self.moved8(g, &Ray8 { tmax, ..*rays }, times);
            let mut h = Hit8::NONE;
            tree.intersect8(&mut r, &mut h, Coherence::Auto);
            for l in octoray_intersect::simd::set_lanes(h.lanes() & 0xff) {
                let hit = Hit { t: r.tmax.as_array()[l], ..h.lane(l).expect("a hit lane") };
                hits.set_lane(l, &Hit { primitive: self.groups.number(g, hit.primitive), ..hit });
            }
            tmax = r.tmax;
        }
    }

    /// The surface points of a packet's hits, moving lanes (primitive numbers from the
    /// groups' base) at their times `times`: the static lanes 8 wide as `surface_points8`,
    /// each moving lane by the scalar `Moving::surface_point` (the reference's bits).
    ///
    /// # Safety
    /// Compiled for AVX2 (`simd::isa`): called from code compiled for it, or after
    /// `isa::require()`.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub fn surface_points8_at(
        &self,
        scene: &Scene,
        geo: &PacketGeometry,
        h: &Hit8,
        origin: Vec3x8,
        dir: Vec3x8,
        times: &[f32; 8],
    ) -> SurfacePoints8 {
        let base = self.groups.base;
        let moving = octoray_intersect::simd::set_lanes(h.lanes() & 0xff)
            .filter(|&l| h.primitive[l] >= base)
            .fold(0u32, |m, l| m | 1 << l);
        let mut still = *h;
        still.mask = h.mask & octoray_intersect::geometry::vec3x8::lane_mask(!moving & 0xff);
        for l in octoray_intersect::simd::set_lanes(moving) {
            still.primitive[l] = Hit8::NONE.primitive[l];
        }
        let mut out = geo.surface_points8(scene, &still, origin, dir);
        let view = self.view();
        for l in octoray_intersect::simd::set_lanes(moving) {
            let hit = h.lane(l).expect("a hit lane");
            let sp = view.surface_point(scene, &hit, &Ray::new(origin.lane(l), dir.lane(l)), times[l]);
            for (v, x) in
                [(&mut out.p, sp.p), (&mut out.p_error, sp.p_error), (&mut out.ng, sp.ng), (&mut out.ns, sp.ns)]
            {
                (v.x.as_mut_array()[l], v.y.as_mut_array()[l], v.z.as_mut_array()[l]) = (x.x, x.y, x.z);
            }
            out.uv[l] = sp.uv;
            out.material[l] = sp.material;
            // (The 8-wide pass set these bits for every lane it computed, hit or not.)
            out.entering = out.entering & !(1 << l) | (sp.entering as u32) << l;
            let textured = scene.materials[sp.material as usize].texture.is_some();
            out.textured = out.textured & !(1 << l) | (textured as u32) << l;
        }
        out
    }

    /// The lanes of `live` whose ray (at its time) some moving primitive blocks.
    #[inline(always)]
    pub fn occluded8(&self, rays: &Ray8, times: f32x8, live: u32, coherence: Coherence) -> u32 {
        let mut blocked = 0;
        for g in 0..self.trees.len() {
            if live & !blocked == 0 {
                break;
            }
            let mut r = self.moved8(g, rays, times);
            blocked |= self.trees[g].occluded8(&mut r, coherence) & live;
        }
        blocked
    }
}

pub enum PacketGeometry<'s> {
    /// A scene without placements, and its moving groups (None: nothing moves; boxed, so a
    /// static scene's geometry does not carry their size).
    Plain { prims: ScenePrimitives<'s>, bvh: PacketBvh, moving: Option<Box<PacketMoving<'s>>> },
    /// A scene with placements: mesh m's primitives and tree are `prims[m]`, `inner[m]`.
    Instanced { placements: Placements<'s>, prims: Vec<MeshPrimitives<'s>>, inner: Vec<PacketBvh> },
}

impl<'s> PacketGeometry<'s> {
    /// Builds the geometry of `scene` (on the current rayon pool): each tree in `layout`.
    pub fn build(scene: &'s Scene, test: TriangleTest, layout: PacketLayout) -> Self {
        if !scene.is_instanced() {
            let prims = ScenePrimitives::new(scene, test);
            let bvh = PacketBvh::build_layout(&prims, BuildOptions::PACKET, layout);
            let moving = PacketMoving::build(scene, test, layout).map(Box::new);
            return PacketGeometry::Plain { prims, bvh, moving };
        }
        let mut prims = vec![MeshPrimitives { mesh: scene.own_mesh(), vertices: &scene.vertices, test }];
        prims.extend(scene.prototypes.iter().map(|p| MeshPrimitives {
            mesh: crate::scene::MeshView::of_prototype(p),
            vertices: &scene.vertices,
            test,
        }));
        let placements = Placements::of(scene, &Placements::mesh_bounds(&prims));
        let inner = prims.iter().map(|p| PacketBvh::build_layout(p, BuildOptions::PACKET, layout)).collect();
        PacketGeometry::Instanced { placements, prims, inner }
    }

    /// The moving groups (None: nothing moves).
    #[inline]
    pub fn moving(&self) -> Option<PacketMovingView<'_, 's>> {
        self.moving_groups().map(PacketMoving::view)
    }

    /// The moving groups, for 8-ray queries (None: nothing moves).
    #[inline]
    pub fn moving_groups(&self) -> Option<&PacketMoving<'s>> {
        match self {
            PacketGeometry::Plain { moving: Some(m), .. } => Some(&**m),
            _ => None,
        }
    }

    /// Bytes of the structures: the tree (and the moving groups'), or every mesh's tree and
    /// the top level.
    pub fn memory_bytes(&self) -> usize {
        match self {
            PacketGeometry::Plain { bvh, moving, .. } => {
                bvh.memory_bytes() + moving.iter().flat_map(|m| &m.trees).map(PacketBvh::memory_bytes).sum::<usize>()
            }
            PacketGeometry::Instanced { placements, inner, .. } => {
                inner.iter().map(PacketBvh::memory_bytes).sum::<usize>() + placements.tree.memory_bytes()
            }
        }
    }

    /// Bytes of the top-level tree alone (0 without placements).
    pub fn top_level_bytes(&self) -> usize {
        match self {
            PacketGeometry::Plain { .. } => 0,
            PacketGeometry::Instanced { placements, .. } => placements.tree.memory_bytes(),
        }
    }

    /// Placements the top level holds (0 without placements; the scene's own primitives
    /// count as one when it has both).
    pub fn placements(&self) -> usize {
        match self {
            PacketGeometry::Plain { .. } => 0,
            PacketGeometry::Instanced { placements, .. } => placements.tree.instances().len(),
        }
    }

    /// Binary nodes the trees had (the top level's included).
    /// Seconds of each stage of the packet BVHs' builds (with instances: summed over the
    /// meshes' trees; the top level is not staged).
    pub fn build_stages(&self) -> BuildStages {
        match self {
            PacketGeometry::Plain { bvh, .. } => *bvh.build_stages(),
            PacketGeometry::Instanced { inner, .. } => {
                inner.iter().fold(BuildStages::default(), |s, b| s.plus(b.build_stages()))
            }
        }
    }

    pub fn binary_nodes(&self) -> usize {
        match self {
            PacketGeometry::Plain { bvh, moving, .. } => {
                bvh.binary_nodes() + moving.iter().flat_map(|m| &m.trees).map(PacketBvh::binary_nodes).sum::<usize>()
            }
            PacketGeometry::Instanced { placements, inner, .. } => {
                inner.iter().map(PacketBvh::binary_nodes).sum::<usize>() + placements.tree.node_count()
            }
        }
    }

    /// Closest hits of all 8 lanes (each lane's tmax becomes its hit distance).
    #[inline(always)]
    pub fn intersect8(&self, rays: &mut Ray8, hits: &mut Hit8, coherence: Coherence) {
        match self {
            PacketGeometry::Plain { bvh, .. } => bvh.intersect8(rays, hits, coherence),
            PacketGeometry::Instanced { placements, inner, .. } => {
                let mut inst = [u32::MAX; 8];
                PacketInstances { tree: &placements.tree, geometries: inner }
                    .intersect8(rays, hits, &mut inst, coherence);
                let mut bits = hits.mask.to_bitmask();
                while bits != 0 {
                    let l = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    hits.primitive[l] = placements.number(inst[l], hits.primitive[l]);
                }
            }
        }
    }

    /// The lanes that hit anything within (tmin, tmax), as a bit mask.
    #[inline(always)]
    pub fn occluded8(&self, rays: &mut Ray8, coherence: Coherence) -> u32 {
        match self {
            PacketGeometry::Plain { bvh, .. } => bvh.occluded8(rays, coherence),
            PacketGeometry::Instanced { placements, inner, .. } => {
                PacketInstances { tree: &placements.tree, geometries: inner }.occluded8(rays, coherence)
            }
        }
    }

    /// The surface points of a packet's hits: 8 lanes wide on a plain scene, lane by lane
    /// through the scalar code on an instanced one (the same bits either way).
    ///
    /// # Safety
    /// Compiled for AVX2 (`simd::isa`): called from code compiled for it, or after
    /// `isa::require()`.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub fn surface_points8(&self, scene: &Scene, h: &Hit8, origin: Vec3x8, dir: Vec3x8) -> SurfacePoints8 {
        let (placements, prims) = match self {
            PacketGeometry::Plain { prims, .. } => return surface_points8(scene, prims, h, origin, dir),
            PacketGeometry::Instanced { placements, prims, .. } => (placements, prims),
        };
        let mut cols = [[[0.0f32; 8]; 3]; 4];
        let mut out = SurfacePoints8 {
            p: Vec3x8::splat(glam::Vec3::ZERO),
            p_error: Vec3x8::splat(glam::Vec3::ZERO),
            ng: Vec3x8::splat(glam::Vec3::ZERO),
            ns: Vec3x8::splat(glam::Vec3::ZERO),
            uv: [glam::Vec2::ZERO; 8],
            material: [0; 8],
            entering: 0,
            textured: 0,
        };
        let mut rest = h.lanes() & 0xFF;
        while rest != 0 {
            let l = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            let hit = h.lane(l).expect("a hit lane");
            let ray = Ray::new(origin.lane(l), dir.lane(l));
            let sp = surface_point_placed(placements, prims, scene, &hit, &ray);
            for (c, v) in [sp.p, sp.p_error, sp.ng, sp.ns].into_iter().enumerate() {
                (cols[c][0][l], cols[c][1][l], cols[c][2][l]) = (v.x, v.y, v.z);
            }
            out.uv[l] = sp.uv;
            out.material[l] = sp.material;
            out.entering |= (sp.entering as u32) << l;
            out.textured |= (scene.materials[sp.material as usize].texture.is_some() as u32) << l;
        }
        let v = |a: [[f32; 8]; 3]| Vec3x8 { x: f32x8::from(a[0]), y: f32x8::from(a[1]), z: f32x8::from(a[2]) };
        (out.p, out.p_error, out.ng, out.ns) = (v(cols[0]), v(cols[1]), v(cols[2]), v(cols[3]));
        out
    }
}

impl HitGeometry for PacketGeometry<'_> {
    #[inline]
    fn surface_point(&self, scene: &Scene, hit: &Hit, ray: &Ray) -> SurfacePoint {
        match self {
            PacketGeometry::Plain { prims, .. } => prims.surface_point(scene, hit, ray),
            PacketGeometry::Instanced { placements, prims, .. } => {
                surface_point_placed(placements, prims, scene, hit, ray)
            }
        }
    }
    #[inline]
    fn meets(&self, prim: u32, ray: &Ray) -> bool {
        match self {
            PacketGeometry::Plain { prims, .. } => prims.meets(prim, ray),
            PacketGeometry::Instanced { placements, prims, .. } => meets_placed(placements, prims, prim, ray),
        }
    }
}

impl Aggregate for PacketGeometry<'_> {
    #[inline]
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        match self {
            PacketGeometry::Plain { bvh, .. } => bvh.intersect1(ray),
            PacketGeometry::Instanced { placements, prims, inner } => {
                Instanced { placements, prims: prims.as_slice(), inner: inner.as_slice() }.intersect(ray)
            }
        }
    }
    #[inline]
    fn occluded(&self, ray: &Ray) -> bool {
        match self {
            PacketGeometry::Plain { bvh, .. } => bvh.occluded1(ray),
            PacketGeometry::Instanced { placements, prims, inner } => {
                Instanced { placements, prims: prims.as_slice(), inner: inner.as_slice() }.occluded(ray)
            }
        }
    }
}
