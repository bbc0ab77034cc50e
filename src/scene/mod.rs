//! The scene model: what every format parses into and every engine renders.
//!
//! Data flows one way: scene files (`formats`) → [`Scene`] → acceleration structure (`accel`)
//! → engines (`render`) → framebuffer → image.

pub mod camera;
pub mod effects;
pub mod input;
pub mod instance;
pub mod light;
pub mod limits;
pub mod material;
pub mod motion;
pub mod pattern;
pub mod shape;
pub mod texture;

pub use camera::{Camera, CameraFrame, Lens, LensFrame};
pub use effects::Effects;
pub use input::{Digest, InputFile};
pub use instance::{Instance, MAX_INSTANCED_PRIMITIVES, MeshView, Prototype, Transform};
pub use light::Light;
pub use material::{Gloss, Material};
pub use motion::{Motion, MovingGroup, Shutter};
pub use pattern::SamplePattern;
pub use shape::{NO_INDEX, Sphere, Triangle, VertexPool};
pub use texture::{Texture, TextureMode};

use glam::{Vec2, Vec3};
use std::path::PathBuf;

/// How a render is run; every value has a documented default (docs/scene-format.md).
#[derive(Debug, Clone, PartialEq)]
pub struct RenderSettings {
    /// N of the N×N jittered grid of samples per pixel; 1 is the pixel centre.
    pub aa: u32,
    /// Longest ray path: 1 traces camera rays only; 5 is a camera ray and 4 bounces.
    pub max_depth: u32,
    /// Secondary rays whose throughput (largest channel of the product of the weights along
    /// the path) falls below this are not traced. Default 1/255: they cannot change an 8-bit pixel
    /// by more than one level.
    pub cutoff: f32,
    pub seed: u64,
    /// Where the N×N samples of pixels, sphere lights and gloss go (jittered by default).
    pub pattern: SamplePattern,
    /// Count secondary rays that hit their own surface (`TraceStats::self_hits`; one primitive
    /// test per secondary ray, so off unless asked for: `octoray render --self-hits`, tests).
    pub count_self_hits: bool,
    /// The most gloss rays one camera sample's path may fan out into: a path's first glossy
    /// lobe keeps its N×N, and the lobes behind it get the largest N that keeps the product of
    /// the N² along the path at most this (or the first lobe's N², if more). At N = 1 a lobe
    /// traces one ray at a random point of it (the blur stays, as noise the pixel's other
    /// samples average). Without it gloss multiplies at every bounce, N^(2·depth) rays per
    /// camera sample; with it a path's rays grow with depth, not exponentially. Default
    /// [`DEFAULT_GLOSS_BUDGET`].
    pub gloss_budget: u32,
}

/// [`RenderSettings::gloss_budget`]'s default: a 3×3 lobe behind a 3×3 lobe, then one ray per
/// glossy bounce (docs/scene-format.md#gloss-budget).
pub const DEFAULT_GLOSS_BUDGET: u32 = 81;

/// The largest [`RenderSettings::gloss_budget`]: 4096² (two 64×64 lobes).
pub const MAX_GLOSS_BUDGET: u32 = 16_777_216;

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            aa: 1,
            max_depth: 5,
            cutoff: 1.0 / 255.0,
            seed: 0,
            pattern: SamplePattern::Jittered,
            count_self_hits: false,
            gloss_budget: DEFAULT_GLOSS_BUDGET,
        }
    }
}

/// A scene's geometry: spheres, triangles (each its vertex, normal and UV indices and its
/// material) and the vertex pool's positions, normals and UVs, and their bytes in all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct GeometrySizes {
    pub spheres: usize,
    pub triangles: usize,
    pub positions: usize,
    pub normals: usize,
    pub uvs: usize,
    pub bytes: usize,
    /// Prototypes' spheres and triangles (each once), and placements.
    pub prototype_primitives: usize,
    pub instances: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The file the scene came from (for messages).
    pub source: PathBuf,
    pub camera: Camera,
    pub settings: RenderSettings,
    pub background: Vec3,
    pub ambient: Vec3,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub spheres: Vec<Sphere>,
    pub triangles: Vec<Triangle>,
    pub vertices: VertexPool,
    /// Meshes kept once and placed by [`Scene::instances`] (in object space; their triangles
    /// index [`Scene::vertices`] too).
    pub prototypes: Vec<Prototype>,
    /// Placements of prototypes, each with its transform ([`instance`]).
    pub instances: Vec<Instance>,
    /// The shutter and the primitives that move while it is open ([`motion`]; none by default).
    pub motion: Motion,
    /// Non-fatal findings of the loader (e.g. skipped zero-area triangles), shown to the user.
    pub warnings: Vec<String>,
    /// Every file the loader read (scene, meshes, MTL, textures), each once, in the order
    /// first used: a render's fingerprint (docs/distributed.md). Empty for a scene built in code.
    pub inputs: Vec<InputFile>,
}

impl Scene {
    /// The paths of [`Scene::inputs`] (no output may replace one of them).
    pub fn input_paths(&self) -> Vec<PathBuf> {
        self.inputs.iter().map(|f| f.path.clone()).collect()
    }

    /// What the scene lacks for a render to show much, said before one (the command line
    /// prints these beside [`Self::warnings`]): no primitives, or no lights.
    pub fn what_is_missing(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.instanced_primitive_count() == 0 {
            out.push("no spheres or triangles: the image shows the background alone".to_string());
        }
        if self.lights.is_empty() {
            out.push("no lights: the surfaces get only the ambient term".to_string());
        }
        out
    }

    pub fn effects(&self) -> Effects {
        Effects::of(self)
    }

    /// The scene's own primitives and its prototypes', each counted once.
    pub fn primitive_count(&self) -> usize {
        self.spheres.len()
            + self.triangles.len()
            + self.motion.primitive_count()
            + self.prototypes.iter().map(Prototype::primitive_count).sum::<usize>()
    }

    /// Primitives the engines meet: the scene's own, and each prototype's once per placement.
    pub fn instanced_primitive_count(&self) -> u64 {
        let own = (self.spheres.len() + self.triangles.len() + self.motion.primitive_count()) as u64;
        own + self.instances.iter().map(|i| self.prototypes[i.prototype as usize].primitive_count() as u64).sum::<u64>()
    }

    /// Triangles the engines meet (each prototype's once per placement).
    pub fn instanced_triangle_count(&self) -> u64 {
        let own = (self.triangles.len() + self.motion.groups.iter().map(|g| g.triangles.len()).sum::<usize>()) as u64;
        own + self.instances.iter().map(|i| self.prototypes[i.prototype as usize].triangles.len() as u64).sum::<u64>()
    }

    /// Whether the scene places prototypes (then the engines trace a two-level structure).
    pub fn is_instanced(&self) -> bool {
        !self.instances.is_empty()
    }

    /// The scene's own spheres and triangles.
    pub fn own_mesh(&self) -> MeshView<'_> {
        MeshView { spheres: &self.spheres, triangles: &self.triangles }
    }

    /// Which materials some primitive refers to.
    pub fn used_materials(&self) -> Vec<bool> {
        let mut used = vec![false; self.materials.len()];
        for s in &self.spheres {
            used[s.material as usize] = true;
        }
        for t in &self.triangles {
            used[t.material as usize] = true;
        }
        for g in &self.motion.groups {
            for s in &g.spheres {
                used[s.material as usize] = true;
            }
            for t in &g.triangles {
                used[t.material as usize] = true;
            }
        }
        for p in &self.prototypes {
            for s in &p.spheres {
                used[s.material as usize] = true;
            }
            for t in &p.triangles {
                used[t.material as usize] = true;
            }
        }
        used
    }

    /// The geometry the scene holds, counted and in bytes: what any acceleration structure
    /// comes on top of.
    pub fn geometry_sizes(&self) -> GeometrySizes {
        let v = &self.vertices;
        let bytes = self.spheres.len() * std::mem::size_of::<Sphere>()
            + self.triangles.len() * std::mem::size_of::<Triangle>()
            + (v.positions.len() + v.normals.len()) * std::mem::size_of::<Vec3>()
            + v.uvs.len() * std::mem::size_of::<Vec2>()
            + self
                .prototypes
                .iter()
                .map(|p| {
                    p.spheres.len() * std::mem::size_of::<Sphere>()
                        + p.triangles.len() * std::mem::size_of::<Triangle>()
                })
                .sum::<usize>()
            + self.instances.len() * std::mem::size_of::<Instance>()
            + self
                .motion
                .groups
                .iter()
                .map(|g| {
                    g.spheres.len() * std::mem::size_of::<Sphere>()
                        + g.triangles.len() * std::mem::size_of::<Triangle>()
                })
                .sum::<usize>();
        GeometrySizes {
            prototype_primitives: self.prototypes.iter().map(Prototype::primitive_count).sum(),
            instances: self.instances.len(),
            spheres: self.spheres.len(),
            triangles: self.triangles.len(),
            positions: v.positions.len(),
            normals: v.normals.len(),
            uvs: v.uvs.len(),
            bytes,
        }
    }

    /// Axis-aligned bounds of all primitives (min, max); an empty scene gives (+inf, -inf).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::INFINITY;
        let mut hi = Vec3::NEG_INFINITY;
        for s in &self.spheres {
            lo = lo.min(s.center - s.radius);
            hi = hi.max(s.center + s.radius);
        }
        for t in &self.triangles {
            for p in self.vertices.corners(t) {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        // A moving primitive's box over the shutter: its boxes at open and at close.
        let shutter = self.motion.shutter;
        for g in &self.motion.groups {
            for d in [g.velocity * shutter.open, g.velocity * shutter.close] {
                for s in &g.spheres {
                    lo = lo.min(s.center + d - s.radius);
                    hi = hi.max(s.center + d + s.radius);
                }
                for t in &g.triangles {
                    for p in self.vertices.corners(t) {
                        lo = lo.min(p + d);
                        hi = hi.max(p + d);
                    }
                }
            }
        }
        if self.is_instanced() {
            let boxes = self.prototype_bounds();
            for i in &self.instances {
                let b = i.transform.world_bounds(boxes[i.prototype as usize]);
                if !b.is_empty() {
                    lo = lo.min(b.min);
                    hi = hi.max(b.max);
                }
            }
        }
        (lo, hi)
    }
}

impl Scene {
    /// Each prototype's object-space box (empty for an empty prototype).
    pub fn prototype_bounds(&self) -> Vec<octoray_intersect::geometry::Aabb> {
        use octoray_intersect::geometry::Aabb;
        self.prototypes
            .iter()
            .map(|p| {
                let spheres = p.spheres.iter().map(|s| Aabb::new(s.center - s.radius, s.center + s.radius));
                let tris = p.triangles.iter().map(|t| Aabb::from_points(&self.vertices.corners(t)));
                spheres.chain(tris).fold(Aabb::EMPTY, Aabb::union)
            })
            .collect()
    }
}

/// Whether a triangle has an area (a finite, nonzero one): the builder skips the others.
fn has_area(v: &VertexPool, t: &Triangle) -> bool {
    let [a, b, c] = v.corners(t);
    let area2 = (b - a).cross(c - a).length_squared();
    // An overflowing square (edges beyond ~1e10) is a large area, not none; NaN (from
    // non-finite corners) is none.
    area2 > 0.0
}

/// Collects a scene from any format: parsers add materials, lights and primitives, and the
/// builder checks what every format shares (zero-area triangles are skipped and counted).
#[derive(Debug)]
pub struct SceneBuilder {
    scene: Scene,
    zero_area: usize,
    /// Textures by the file (or glTF image) they were decoded from and their mode: a file
    /// named again (by another entry, or another placement of a mesh) shares one texture.
    texture_sources: std::collections::HashMap<(PathBuf, [u32; 4]), u32>,
    /// The prototype that spheres and triangles go to while one is open.
    open: Option<usize>,
    /// The moving group that spheres and triangles go to while one is chosen.
    moving: Option<usize>,
    /// Primitives placed by the instances so far.
    placed: u64,
}

impl SceneBuilder {
    pub fn new(source: impl Into<PathBuf>, camera: Camera) -> Self {
        let source = source.into();
        SceneBuilder {
            scene: Scene {
                source,
                camera,
                settings: RenderSettings::default(),
                background: Vec3::ZERO,
                ambient: Vec3::ONE,
                lights: Vec::new(),
                materials: Vec::new(),
                textures: Vec::new(),
                spheres: Vec::new(),
                triangles: Vec::new(),
                vertices: VertexPool::default(),
                prototypes: Vec::new(),
                instances: Vec::new(),
                motion: Motion::default(),
                warnings: Vec::new(),
                inputs: Vec::new(),
            },
            zero_area: 0,
            texture_sources: std::collections::HashMap::new(),
            open: None,
            moving: None,
            placed: 0,
        }
    }

    pub fn scene_mut(&mut self) -> &mut Scene {
        &mut self.scene
    }
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn add_material(&mut self, m: Material) -> u32 {
        self.scene.materials.push(m);
        (self.scene.materials.len() - 1) as u32
    }
    pub fn add_texture(&mut self, t: Texture) -> u32 {
        self.scene.textures.push(t);
        (self.scene.textures.len() - 1) as u32
    }
    /// The texture decoded from `source` in `mode`: the one added for it before, or the one
    /// `load` gives (with the file it read, recorded as an input), added now. A file is decoded
    /// once however often it is used in the same mode.
    pub fn texture_from(
        &mut self,
        source: &std::path::Path,
        mode: TextureMode,
        load: impl FnOnce() -> crate::Result<(Texture, Option<InputFile>)>,
    ) -> crate::Result<u32> {
        let key = match mode {
            TextureMode::Modulate => [0; 4],
            TextureMode::Blend(c) => [1, c.x.to_bits(), c.y.to_bits(), c.z.to_bits()],
        };
        if let Some(&i) = self.texture_sources.get(&(source.to_path_buf(), key)) {
            return Ok(i);
        }
        let (texture, input) = load()?;
        if let Some(f) = input {
            self.add_input(f);
        }
        let i = self.add_texture(texture);
        self.texture_sources.insert((source.to_path_buf(), key), i);
        Ok(i)
    }
    pub fn add_light(&mut self, l: Light) {
        self.scene.lights.push(l);
    }
    /// From now until [`end_prototype`](Self::end_prototype), spheres and triangles go to a
    /// new prototype named `name` (their vertices to the shared pool, as always). Returns its
    /// number.
    pub fn begin_prototype(&mut self, name: impl Into<String>) -> u32 {
        self.scene.prototypes.push(Prototype { name: name.into(), ..Prototype::default() });
        self.open = Some(self.scene.prototypes.len() - 1);
        (self.scene.prototypes.len() - 1) as u32
    }

    /// From now until [`end_motion`](Self::end_motion), spheres and triangles go to the
    /// moving group of `velocity` (their vertices to the shared pool, where they are at time
    /// 0). A zero velocity is no motion: they stay static.
    pub fn begin_motion(&mut self, velocity: Vec3) {
        assert!(self.open.is_none(), "a prototype does not move");
        self.moving = (velocity != Vec3::ZERO).then(|| self.scene.motion.group_of(velocity));
    }

    /// Spheres and triangles are static again.
    pub fn end_motion(&mut self) {
        self.moving = None;
    }

    /// Whether a prototype is open (a mesh added now becomes part of it).
    pub fn in_prototype(&self) -> bool {
        self.open.is_some()
    }

    /// Spheres and triangles go to the scene's own geometry again.
    pub fn end_prototype(&mut self) {
        self.open = None;
    }

    /// Places prototype `prototype` (which must exist) with `transform`.
    pub fn add_instance(&mut self, prototype: u32, transform: Transform) {
        assert!((prototype as usize) < self.scene.prototypes.len(), "no prototype {prototype}");
        self.scene.instances.push(Instance { prototype, transform });
        self.placed += self.scene.prototypes[prototype as usize].primitive_count() as u64;
    }

    /// Primitives the placements so far hold, each prototype's once per placement (as
    /// [`Scene::instanced_primitive_count`] counts them, less the scene's own).
    pub fn placed_primitives(&self) -> u64 {
        self.placed
    }

    /// Where a mesh being added goes, for making room before it is added: the vertex pool,
    /// the triangles (the open prototype's, or the scene's own) and the placements.
    pub fn room(&mut self) -> (&mut VertexPool, &mut Vec<Triangle>, &mut Vec<Instance>) {
        let s = &mut self.scene;
        let triangles = match (self.open, self.moving) {
            (Some(k), _) => &mut s.prototypes[k].triangles,
            (None, Some(g)) => &mut s.motion.groups[g].triangles,
            (None, None) => &mut s.triangles,
        };
        (&mut s.vertices, triangles, &mut s.instances)
    }

    /// The primitives being added: the open prototype's, or the scene's own.
    fn target(&mut self) -> (&VertexPool, &mut Vec<Sphere>, &mut Vec<Triangle>) {
        let s = &mut self.scene;
        match (self.open, self.moving) {
            (Some(k), _) => {
                let p = &mut s.prototypes[k];
                (&s.vertices, &mut p.spheres, &mut p.triangles)
            }
            (None, Some(g)) => {
                let g = &mut s.motion.groups[g];
                (&s.vertices, &mut g.spheres, &mut g.triangles)
            }
            (None, None) => (&s.vertices, &mut s.spheres, &mut s.triangles),
        }
    }

    pub fn add_sphere(&mut self, center: Vec3, radius: f32, material: u32) {
        self.target().1.push(Sphere { center, radius, material });
    }
    pub fn add_position(&mut self, p: Vec3) -> u32 {
        self.scene.vertices.positions.push(p);
        (self.scene.vertices.positions.len() - 1) as u32
    }
    pub fn add_normal(&mut self, n: Vec3) -> u32 {
        self.scene.vertices.normals.push(n);
        (self.scene.vertices.normals.len() - 1) as u32
    }
    pub fn add_uv(&mut self, uv: Vec2) -> u32 {
        self.scene.vertices.uvs.push(uv);
        (self.scene.vertices.uvs.len() - 1) as u32
    }

    /// Adds a triangle whose indices refer to vertices already added; a triangle of zero area
    /// (including one with repeated or collinear corners) is skipped and counted. Returns
    /// whether it was kept.
    pub fn add_triangle(&mut self, t: Triangle) -> bool {
        if !has_area(&self.scene.vertices, &t) {
            self.zero_area += 1;
            return false;
        }
        self.target().2.push(t);
        true
    }

    /// [`add_triangle`](Self::add_triangle) for many triangles, checked in parallel (mesh
    /// files); the kept ones are appended in order.
    pub fn add_triangles(&mut self, tris: impl rayon::iter::IndexedParallelIterator<Item = Triangle>) {
        use rayon::iter::{IntoParallelRefIterator, ParallelExtend, ParallelIterator};
        let (vertices, _, triangles) = self.target();
        let before = triangles.len();
        // Written in place, then the (rare) zero-area ones squeezed out.
        triangles.par_extend(tris);
        let zero = triangles[before..].par_iter().filter(|t| !has_area(vertices, t)).count();
        if zero > 0 {
            let mut kept = before;
            for i in before..triangles.len() {
                if has_area(vertices, &triangles[i]) {
                    triangles[kept] = triangles[i];
                    kept += 1;
                }
            }
            triangles.truncate(kept);
        }
        self.zero_area += zero;
    }

    /// Adds a triangle from its corners alone (no normals or UVs).
    pub fn add_flat_triangle(&mut self, p: [Vec3; 3], material: u32) -> bool {
        let i = p.map(|v| self.add_position(v));
        self.add_triangle(Triangle { p: i, n: [NO_INDEX; 3], uv: [NO_INDEX; 3], material })
    }

    /// Records a file the scene was read from (once: a file used again is not added again).
    pub fn add_input(&mut self, f: InputFile) {
        if !self.scene.inputs.iter().any(|g| g.path == f.path) {
            self.scene.inputs.push(f);
        }
    }

    /// A warning naming the first value beyond [`limits::MAX_COORDINATE`] (the loaders report
    /// them as errors; this catches what reached the scene another way).
    fn beyond_bounds(&self) -> Option<String> {
        let s = &self.scene;
        let c = &s.camera;
        let camera = [("the eye", c.eye), ("look_at", c.look_at), ("up", c.up)];
        let lights = s.lights.iter().map(|l| ("a light", l.position()));
        let spheres = s.spheres.iter().flat_map(|sp| [("a sphere", sp.center), ("a sphere", Vec3::splat(sp.radius))]);
        let vertices = s.vertices.positions.iter().map(|&p| ("a vertex", p));
        let (what, p) = camera
            .into_iter()
            .chain(lights)
            .chain(spheres)
            .chain(vertices)
            .find(|(_, p)| limits::point_error("", *p).is_some())?;
        let (i, _) = limits::point_error("", p)?;
        let msg = limits::coordinate_error(format_args!("{what} ({}, {}, {})", p.x, p.y, p.z), p[i])?;
        Some(format!("{msg}; it may not render"))
    }

    pub fn warn(&mut self, w: impl Into<String>) {
        self.scene.warnings.push(w.into());
    }

    pub fn finish(mut self) -> Scene {
        if let Some(w) = self.beyond_bounds() {
            self.scene.warnings.push(w);
        }
        if self.zero_area > 0 {
            let n = self.zero_area;
            let what = if n == 1 { "triangle" } else { "triangles" };
            self.scene.warnings.push(format!("skipped {n} zero-area {what}"));
        }
        self.scene
    }
}
