//! The shading stage: every ray of a queue that has a closest hit, 8 at a time, as the
//! reference's [`shade`] shades each and bit-equal to it: surface points, the ambient term, ray
//! offsets and point lights 8 lanes wide; the disk lights' samples of the 8 points 8 at a time;
//! mirror and refracted rays 8 lanes wide; a glossy or translucency lobe per lane, 8 directions
//! at a time, and the last ray of lobes of odd N (the one ray where the gloss budget lowered N
//! to 1, else the lone ray after the full 8s) 8 lobes at a time. Contributions go straight
//! into the tile's pixels; shadow rays and secondary rays are handed on through the engine's
//! `enqueue` methods (their light's shadow queue, the next depth's queue). When self hits are
//! counted, each ray is shaded by [`shade`] itself, through [`Sink`], which calls only those
//! methods.

use super::queues::{KINDS, RayQueue, load8};
use super::{FROM_SECONDARY, TileEngine};
use crate::engine::motion::AtTime;
use crate::film::framebuffer::{add_fixed_lanes, to_fixed8};
use crate::film::{Stage, TraceStats};
use crate::sampling::time::sample_time;
use crate::scene::Scene;
use crate::shading::colors::shading_colors_with;
use crate::shading::direct_lighting8::{Receivers8, disk_lights8, point_lights8};
use crate::shading::geometry::HitGeometry;
use crate::shading::glossy_reflection::Reflection;
use crate::shading::secondary8::Parents8;
use crate::shading::shade::{PathRay, RayKind, ShadeSink, count_ray, reflection, shade, translucency};
use crate::shading::surface8::SurfacePoints8;
use crate::shading::texture8::texels8;
use glam::Vec3;
use octoray_intersect::geometry::vec3x8::lane_mask;
use octoray_intersect::geometry::{Ray, Vec3x8, offset_ray_origin8};
use octoray_intersect::simd::f32x8;
use octoray_intersect::simd::set_lanes;

/// The sink of one shading call: which pixel and which depth the results belong to, and the
/// time of the ray's path (motion blur; 0 where nothing moves).
struct Sink<'e, 'a, 'b> {
    engine: &'e mut TileEngine<'a, 'b>,
    slot: u32,
    depth: usize,
    time: f32,
}

impl ShadeSink for Sink<'_, '_, '_> {
    #[inline]
    fn add(&mut self, c: Vec3) {
        self.engine.fb[self.slot as usize].add(c);
    }
    /// (Only when self hits are counted, which shades a ray at a time.)
    #[inline]
    fn shadow(&mut self, ray: Ray, c: Vec3) {
        let slot = self.slot | if self.depth > 0 { FROM_SECONDARY } else { 0 };
        // SAFETY: a TileEngine exists only after `isa::require` (TileEngine::new).
        unsafe { self.engine.enqueue_shadow(&ray, c, slot, self.time) };
    }
    /// A glossy lobe's rays (gloss or translucency) made 8 at a time; the mirror ray, and
    /// every ray when self hits are counted, as the reference makes them.
    #[inline]
    fn reflect(&mut self, prims: &impl HitGeometry, refl: &Reflection, stats: &mut TraceStats) {
        if refl.n == 1 || refl.count_self_hits_of.is_some() {
            return refl.spawn(prims, self, stats);
        }
        // SAFETY: as above.
        unsafe { self.engine.enqueue_lobe(self.depth + 1, self.slot, refl) };
    }
    #[inline]
    fn spawn(&mut self, child: PathRay) {
        // SAFETY: as above.
        unsafe { self.engine.enqueue_path_ray(self.depth + 1, &child, self.slot) };
    }
}

/// The material colours of 8 hits after their textures, lane by lane, and which lanes need
/// which stage.
struct Colors8 {
    ambient: [[f32; 8]; 3],
    diffuse: [[f32; 8]; 3],
    specular: [[f32; 8]; 3],
    reflectivity: [[f32; 8]; 3],
    shininess: [f32; 8],
    /// Lanes with a diffuse or specular colour (which sample the lights).
    lit: u32,
    /// Lanes with a specular colour.
    shiny: u32,
    /// Lanes that reflect or transmit.
    secondary: u32,
}

/// Up to 8 rays of a queue being shaded: where they are in the queue, and what the stages
/// after the surface points share.
struct Shading8<'q, 'b> {
    queue: &'q RayQueue<'b>,
    start: usize,
    lanes: usize,
    /// The queue holds rays of depth d + 1.
    d: usize,
    slots: [u32; 8],
    dir: Vec3x8,
    throughput: Vec3x8,
    /// The path weight: throughput × the AA weight.
    w: Vec3x8,
    sp: &'q SurfacePoints8,
    /// Where shadow and reflected rays start: offset from the surface along ng.
    above: Vec3x8,
    /// Lanes with a hit.
    hit: u32,
    /// Each lane's path time (0 where nothing moves).
    times: [f32; 8],
}

/// The lobes of one kind and one odd N gathered from up to 8 lanes, whose last rays are made
/// together.
#[derive(Default)]
struct LastRays {
    lobes: [Option<Reflection>; 8],
    slots: [u32; 8],
    n: usize,
}

impl LastRays {
    /// The sets of one kind of lobe: N = 1, and one odd N > 1.
    #[inline]
    fn sets() -> [LastRays; 2] {
        [LastRays::default(), LastRays::default()]
    }
    /// Whether `refl` may join: the set is empty or of its N.
    #[inline]
    fn takes(&self, refl: &Reflection) -> bool {
        self.lobes[0].is_none_or(|first| first.n == refl.n)
    }
    #[inline]
    fn push(&mut self, refl: Reflection, slot: u32) {
        (self.lobes[self.n], self.slots[self.n]) = (Some(refl), slot);
        self.n += 1;
    }
    /// The gathered lobes, lanes past n repeating the last (None: no lobe).
    #[inline]
    fn lobes(&self) -> Option<[Reflection; 8]> {
        let n = self.n.checked_sub(1)?;
        Some(std::array::from_fn(|l| self.lobes[l.min(n)].expect("a gathered lobe")))
    }
}

#[inline]
fn cols(a: [[f32; 8]; 3]) -> Vec3x8 {
    Vec3x8 { x: f32x8::from(a[0]), y: f32x8::from(a[1]), z: f32x8::from(a[2]) }
}

impl<'a, 'b> TileEngine<'a, 'b> {
    /// Shades queue `d` (rays of depth d + 1), whose closest hits are in `queue.hits`.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn shade_stage(&mut self, queue: &RayQueue, d: usize) {
        let timer = self.clock.start();
        let (scene, prims, aa_weight) = (self.scene, self.geo, self.aa_weight);
        let seed = scene.settings.seed;
        let n = queue.len();
        // The queue's counters, merged once (the sink borrows the engine, and with it its own).
        let mut st = TraceStats::default();
        if let Some(moving) = prims.moving().filter(|_| scene.settings.count_self_hits) {
            // Self hits counted where something moves: each ray shaded by `shade` at its path's
            // time, on the geometry at that time (the reference's `AtTime`).
            let s = &scene.settings;
            for i in 0..n {
                let pr = queue.path_ray(i, seed, d as u32 + 1);
                count_ray(pr.kind, &mut st);
                let hit = queue.hits[i / 8].lane(i % 8);
                let time = sample_time(&scene.motion.shutter, pr.key, s.aa, s.pattern);
                let at = AtTime { agg: prims, geo: prims, moving: &moving, time };
                let mut sink = Sink { engine: self, slot: queue.slot[i], depth: d, time };
                shade(scene, &at, &pr, hit, aa_weight, &mut sink, &mut st);
            }
        } else if scene.settings.count_self_hits {
            for i in 0..n {
                let pr = queue.path_ray(i, seed, d as u32 + 1);
                count_ray(pr.kind, &mut st);
                let hit = queue.hits[i / 8].lane(i % 8);
                let mut sink = Sink { engine: self, slot: queue.slot[i], depth: d, time: 0.0 };
                shade(scene, prims, &pr, hit, aa_weight, &mut sink, &mut st);
            }
        } else {
            // Rays per kind and camera hits, counted per queue (no branch per ray).
            let (mut kinds, mut camera_hits) = ([0u64; KINDS.len()], 0u64);
            for start in (0..n).step_by(8) {
                self.shade8(queue, start, (n - start).min(8), d, &mut kinds, &mut camera_hits, &mut st);
            }
            let r = &mut st.rays;
            for (kind, count) in KINDS.into_iter().zip(kinds) {
                *match kind {
                    RayKind::Camera => &mut r.camera,
                    RayKind::Reflection => &mut r.reflection,
                    RayKind::Gloss => &mut r.gloss,
                    RayKind::Refraction => &mut r.refraction,
                    RayKind::Translucency => &mut r.translucency,
                } += count;
            }
            st.camera_hits += camera_hits;
        }
        self.stats += st;
        self.clock.stop(Stage::Shading, timer);
    }

    /// Shades rays `start..start + lanes` (lanes ≤ 8) of `queue` (depth d + 1), as [`shade`]
    /// shades each.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn shade8(
        &mut self,
        queue: &RayQueue,
        start: usize,
        lanes: usize,
        d: usize,
        kinds: &mut [u64; KINDS.len()],
        camera_hits: &mut u64,
        st: &mut TraceStats,
    ) {
        let (scene, prims) = (self.scene, self.geo);
        let load3 = |a: &[&mut [f32]; 3]| Vec3x8 {
            x: load8(a[0], start, lanes),
            y: load8(a[1], start, lanes),
            z: load8(a[2], start, lanes),
        };
        let (origin, dir, throughput) = (load3(&queue.origin), load3(&queue.dir), load3(&queue.throughput));
        let mut slots = [0u32; 8];
        slots[..lanes].copy_from_slice(&queue.slot[start..start + lanes]);
        let hits = &queue.hits[start / 8];
        let hit = hits.lanes();
        for l in 0..lanes {
            let kind = queue.kind[start + l];
            kinds[kind as usize] += 1;
            *camera_hits += (kind == RayKind::Camera as u8 && hit & (1 << l) != 0) as u64;
        }
        // (Escaped lanes got the background in the escaped stage.)
        if hit == 0 {
            return;
        }
        let w = throughput.scale(f32x8::splat(self.aa_weight));
        // Where something moves: each lane's path time (from its key), for its surface point
        // and its shadow rays.
        let mut times = [0.0f32; 8];
        let sp = match prims.moving_groups() {
            None => prims.surface_points8(scene, hits, origin, dir),
            Some(moving) => {
                let s = &scene.settings;
                for l in set_lanes(hit & 0xff) {
                    let key = queue.key(start + l, s.seed);
                    times[l] = sample_time(&scene.motion.shutter, key, s.aa, s.pattern);
                }
                moving.surface_points8_at(scene, prims, hits, origin, dir, &times)
            }
        };
        let c = material_colors8(scene, &sp, hit);
        self.add8(&slots, w * Vec3x8::splat(scene.ambient) * cols(c.ambient), hit, st);
        let above = offset_ray_origin8(sp.p, sp.p_error, sp.ng);
        let s = Shading8 { queue, start, lanes, d, slots, dir, throughput, w, sp: &sp, above, hit, times };
        if c.lit != 0 {
            self.lights8(&s, &c, st);
        }
        if d as u32 + 1 < scene.settings.max_depth {
            self.secondaries8(&s, &c, hits.primitive, st);
        }
    }

    /// The lit lanes' shadow rays toward every light, into the lights' shadow queues.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn lights8(&mut self, s: &Shading8, c: &Colors8, st: &mut TraceStats) {
        let scene = self.scene;
        let shadow_slots = if s.d == 0 { s.slots } else { s.slots.map(|slot| slot | FROM_SECONDARY) };
        let rx = Receivers8 {
            origin: s.above,
            ns: s.sp.ns,
            ng: s.sp.ng,
            view: -s.dir,
            diffuse: cols(c.diffuse),
            specular: cols(c.specular),
            has_specular: lane_mask(c.shiny),
            shininess: c.shininess,
        };
        if self.has_point_lights {
            point_lights8(scene, &rx, s.w, c.lit, st, |li, rays| {
                self.enqueue_shadows8(li, rays, &shadow_slots, &s.times)
            });
        }
        if self.has_disk_lights {
            let seed = scene.settings.seed;
            let key = |l: usize| s.queue.key(s.start + l, seed);
            disk_lights8(scene, &rx, s.sp.p, s.w, key, c.lit, st, |li, rays, of| {
                self.enqueue_shadows8(li, rays, &of.map(|l| shadow_slots[l as usize]), &of.map(|l| s.times[l as usize]))
            });
        }
    }

    /// Which secondary rays each lane spawns, as `spawn_secondaries` decides: a mirror ray or a
    /// glossy lobe where Kr' > 0, a refracted ray or a translucency lobe where the material
    /// transmits; into the next depth's queue.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn secondaries8(&mut self, s: &Shading8, c: &Colors8, prim: [u32; 8], st: &mut TraceStats) {
        let (scene, d) = (self.scene, s.d);
        let (mut mirror, mut glossy, mut transmit, mut translucent) = (0u32, 0u32, 0u32, 0u32);
        let (mut transmission, mut eta) = ([[0.0f32; 8]; 3], [0.0f32; 8]);
        let kr = |l: usize| Vec3::new(c.reflectivity[0][l], c.reflectivity[1][l], c.reflectivity[2][l]);
        for l in set_lanes(c.secondary & s.hit & 0xff) {
            let m = &scene.materials[s.sp.material[l] as usize];
            if kr(l).max_element() > 0.0 {
                *if m.gloss.grid_n() == 1 { &mut mirror } else { &mut glossy } |= 1 << l;
            }
            if m.is_translucent() {
                translucent |= 1 << l;
            } else if m.transmits() {
                transmit |= 1 << l;
                for (a, t) in transmission.iter_mut().enumerate() {
                    t[l] = m.transmission[a];
                }
                eta[l] = if s.sp.entering & (1 << l) != 0 { 1.0 / m.ior } else { m.ior };
            }
        }
        let seed = scene.settings.seed;
        // Glossy and translucency lobes per lane, 8 directions at a time (Sink::reflect,
        // enqueue_lobe); the last rays of lobes of odd N (one ray where the gloss budget
        // lowered N to 1, else the lone ray after the full 8s), 8 lobes of one N at a time.
        let mut sets = LastRays::sets();
        for l in set_lanes(glossy & 0xff) {
            let pr = s.queue.path_ray(s.start + l, seed, d as u32 + 1);
            let spl = s.sp.lane(l);
            let m = &scene.materials[spl.material as usize];
            if let Some(refl) = reflection(scene, &pr, &spl, m, kr(l), s.above.lane(l), prim[l], st) {
                self.enqueue_lobe_of(s, l, refl, &mut sets, st);
            }
        }
        self.enqueue_last_rays(d, &sets);
        if translucent != 0 {
            let mut sets = LastRays::sets();
            for l in set_lanes(translucent) {
                let pr = s.queue.path_ray(s.start + l, seed, d as u32 + 1);
                let spl = s.sp.lane(l);
                let m = &scene.materials[spl.material as usize];
                if let Some(lobe) = translucency(scene, &pr, &spl, m, prim[l], st) {
                    self.enqueue_lobe_of(s, l, lobe, &mut sets, st);
                }
            }
            self.enqueue_last_rays(d, &sets);
        }
        if mirror | transmit == 0 {
            return;
        }
        // Mirror and refracted rays 8 lanes wide.
        let (q, start) = (s.queue, s.start);
        let (mut pixel, mut sample, mut path) = ([0u32; 8], [0u32; 8], [0u64; 8]);
        for l in 0..s.lanes {
            (pixel[l], sample[l], path[l]) = (q.key_pixel[start + l], q.key_sample[start + l], q.key_path[start + l]);
        }
        let parents = Parents8 {
            dir: s.dir,
            throughput: s.throughput,
            split: load8(q.split, start, s.lanes),
            path,
            p: s.sp.p,
            p_error: s.sp.p_error,
            ng: s.sp.ng,
            ns: s.sp.ns,
            above: s.above,
        };
        let cutoff = scene.settings.cutoff;
        if mirror != 0 {
            let (rays, cut) = parents.mirror8(cols(c.reflectivity), mirror, cutoff);
            st.cutoff_rays += cut.count_ones() as u64;
            self.enqueue_secondaries8(d + 1, &rays, RayKind::Reflection, &s.slots, &pixel, &sample);
        }
        if transmit != 0 {
            let (rays, cut) = parents.refraction8(cols(transmission), f32x8::from(eta), transmit, cutoff);
            st.cutoff_rays += cut.count_ones() as u64;
            self.enqueue_secondaries8(d + 1, &rays, RayKind::Refraction, &s.slots, &pixel, &sample);
        }
    }

    /// Lane l's lobe: its rays now, but for the last ray of an odd N, which joins `sets` (of
    /// N = 1, of N > 1) when the set is empty or of its N.
    #[inline(always)]
    fn enqueue_lobe_of(
        &mut self,
        s: &Shading8,
        l: usize,
        refl: Reflection,
        sets: &mut [LastRays; 2],
        st: &mut TraceStats,
    ) {
        let set = &mut sets[(refl.n > 1) as usize];
        if refl.count_self_hits_of.is_none() && refl.n % 2 == 1 && set.takes(&refl) {
            if refl.n > 1 {
                // SAFETY: a TileEngine exists only after `isa::require` (TileEngine::new).
                unsafe { self.enqueue_lobe_head(s.d + 1, s.slots[l], &refl) };
            }
            set.push(refl, s.slots[l]);
        } else {
            let geo = self.geo;
            Sink { engine: self, slot: s.slots[l], depth: s.d, time: s.times[l] }.reflect(geo, &refl, st);
        }
    }

    /// The gathered lobes' last rays, 8 lobes at a time, into queue d + 1.
    #[inline(always)]
    fn enqueue_last_rays(&mut self, d: usize, sets: &[LastRays; 2]) {
        for set in sets {
            if let Some(lobes) = set.lobes() {
                // SAFETY: as above.
                unsafe { self.enqueue_last_rays8(d + 1, &lobes, set.n, &set.slots) };
            }
        }
    }

    /// Adds contribution lane i of `c` to the pixel of `slots[i]`, for the lanes of `lanes`;
    /// a non-finite one is counted and dropped (the reference's add, 8 lanes at a time).
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn add8(&mut self, slots: &[u32; 8], c: Vec3x8, lanes: u32, st: &mut TraceStats) {
        let finite = (c.x.is_finite() & c.y.is_finite() & c.z.is_finite()).to_bitmask();
        st.nonfinite_samples += (lanes & !finite).count_ones() as u64;
        let rest = lanes & finite;
        // One or two lanes (an escaped ray or two): the scalar conversion, not three 8-lane
        // ones (the threshold is a guess, not measured).
        if rest.count_ones() < 3 {
            for l in set_lanes(rest) {
                self.fb[slots[l] as usize].add(c.lane(l));
            }
            return;
        }
        // Non-finite lanes zeroed: to_fixed8 reads every lane.
        let ok = lane_mask(rest);
        let f = [c.x, c.y, c.z].map(|x| to_fixed8(ok.select(x, f32x8::ZERO).as_array()));
        add_fixed_lanes(&mut self.fb, &f, rest, |l| slots[l] as usize);
    }
}

/// The material colours of the hit lanes `hit` after their textures, as `shading_colors`
/// makes each, and which stages each lane needs.
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
fn material_colors8(scene: &Scene, sp: &SurfacePoints8, hit: u32) -> Colors8 {
    let z = [[0.0f32; 8]; 3];
    let mut c = Colors8 {
        ambient: z,
        diffuse: z,
        specular: z,
        reflectivity: z,
        shininess: [0.0; 8],
        lit: 0,
        shiny: 0,
        secondary: 0,
    };
    let textured = sp.textured & hit;
    let texels = if textured != 0 { texels8(scene, &sp.material, &sp.uv, textured) } else { [Vec3::ZERO; 8] };
    for l in set_lanes(hit & 0xff) {
        let m = &scene.materials[sp.material[l] as usize];
        let mc = shading_colors_with(m, m.texture.map(|t| (&scene.textures[t as usize], texels[l])));
        for a in 0..3 {
            (c.ambient[a][l], c.diffuse[a][l], c.specular[a][l]) = (mc.ambient[a], mc.diffuse[a], mc.specular[a]);
            c.reflectivity[a][l] = mc.reflectivity[a];
        }
        c.shininess[l] = m.shininess;
        // Gated on the colours after the texture: GL_BLEND can turn a black coefficient on.
        let has_specular = mc.specular.max_element() > 0.0;
        c.lit |= ((mc.diffuse.max_element() > 0.0 || has_specular) as u32) << l;
        c.shiny |= (has_specular as u32) << l;
        c.secondary |= ((mc.reflectivity.max_element() > 0.0 || m.transmits()) as u32) << l;
    }
    c
}
