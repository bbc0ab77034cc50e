//! Scenes and meshes made in code, for tests, benchmarks and property tests. One file, included
//! by path where it is needed: as a module of the crate's own unit tests, and of each
//! integration test and benchmark binary (it names the crate `octoray` in both).

#[path = "../crates/intersect/src/test_rng.rs"]
mod test_rng;
pub use test_rng::TestRng as SceneRng;

use glam::{Vec2, Vec3};
use octoray::scene::{Camera, Gloss, Lens, Light, Material, NO_INDEX, Scene, SceneBuilder, Triangle};

/// An image's pixels as bits, for comparing renders exactly.
pub fn pixel_bits(o: &octoray::RenderOutput) -> Vec<[u32; 3]> {
    o.image.pixels.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
}

pub fn camera(eye: Vec3, look_at: Vec3, width: u32, height: u32) -> Camera {
    Camera { eye, look_at, up: Vec3::Y, vfov_deg: 45.0, width, height, lens: Lens::PINHOLE }
}

/// A builder with a camera at (0, 2, 6) looking at (0, 0.5, 0).
pub fn builder(width: u32, height: u32) -> SceneBuilder {
    let mut b = SceneBuilder::new("<test>", camera(Vec3::new(0.0, 2.0, 6.0), Vec3::new(0.0, 0.5, 0.0), width, height));
    b.scene_mut().background = Vec3::new(0.1, 0.1, 0.2);
    b
}

/// Adds the square [−h, h]² at height y, facing +y, as two triangles with UVs over [0, 1]².
pub fn add_floor(b: &mut SceneBuilder, h: f32, y: f32, material: u32) {
    let p = [Vec3::new(-h, y, -h), Vec3::new(-h, y, h), Vec3::new(h, y, h), Vec3::new(h, y, -h)];
    let uv = [Vec2::new(0.0, 1.0), Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0)];
    let pi = p.map(|v| b.add_position(v));
    let ui = uv.map(|v| b.add_uv(v));
    for [i, j, k] in [[0, 1, 2], [0, 2, 3]] {
        b.add_triangle(Triangle { p: [pi[i], pi[j], pi[k]], n: [NO_INDEX; 3], uv: [ui[i], ui[j], ui[k]], material });
    }
}

/// A closed UV sphere of `stacks`×`slices` quads (triangles at the poles) with smooth normals
/// and UVs; 2·slices·(stacks − 1) triangles.
pub fn add_uv_sphere(b: &mut SceneBuilder, center: Vec3, radius: f32, stacks: u32, slices: u32, material: u32) {
    let mut rows = Vec::new();
    for i in 0..=stacks {
        let theta = std::f32::consts::PI * i as f32 / stacks as f32;
        let mut row = Vec::new();
        for j in 0..=slices {
            let phi = 2.0 * std::f32::consts::PI * (j % slices) as f32 / slices as f32;
            let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            let p = b.add_position(center + n * radius);
            let nn = b.add_normal(n);
            let uv = b.add_uv(Vec2::new(j as f32 / slices as f32, 1.0 - i as f32 / stacks as f32));
            row.push((p, nn, uv));
        }
        rows.push(row);
    }
    let tri = |b: &mut SceneBuilder, v: [(u32, u32, u32); 3]| {
        b.add_triangle(Triangle { p: v.map(|x| x.0), n: v.map(|x| x.1), uv: v.map(|x| x.2), material });
    };
    for i in 0..stacks as usize {
        for j in 0..slices as usize {
            let (a, bb, c, d) = (rows[i][j], rows[i][j + 1], rows[i + 1][j], rows[i + 1][j + 1]);
            if i != 0 {
                tri(b, [a, bb, c]);
            }
            if i + 1 != stacks as usize {
                tri(b, [bb, d, c]);
            }
        }
    }
}

pub fn material(diffuse: Vec3) -> Material {
    Material { name: "m".into(), ambient: diffuse * 0.1, diffuse, ..Material::default() }
}

/// A small scene using every effect: a textured-free reflective floor, a glossy sphere, a glass
/// sphere, a smooth mesh sphere, a point light and a sphere light; aa 2.
pub fn showcase(width: u32, height: u32) -> Scene {
    let mut b = builder(width, height);
    let floor = b.add_material(Material { reflectivity: Vec3::splat(0.3), ..material(Vec3::new(0.8, 0.8, 0.7)) });
    let glossy = b.add_material(Material {
        specular: Vec3::splat(0.5),
        shininess: 30.0,
        reflectivity: Vec3::splat(0.5),
        gloss: Gloss { radius: 0.1, samples: 2 },
        ..material(Vec3::new(0.9, 0.3, 0.2))
    });
    let glass = b.add_material(Material {
        transmission: Vec3::splat(0.9),
        ior: 1.5,
        reflectivity: Vec3::splat(0.1),
        ..material(Vec3::splat(0.05))
    });
    let mesh =
        b.add_material(Material { specular: Vec3::splat(0.3), shininess: 10.0, ..material(Vec3::new(0.2, 0.6, 0.9)) });
    add_floor(&mut b, 5.0, 0.0, floor);
    b.add_sphere(Vec3::new(-1.2, 0.7, 0.0), 0.7, glossy);
    b.add_sphere(Vec3::new(0.3, 0.6, 1.2), 0.6, glass);
    add_uv_sphere(&mut b, Vec3::new(1.4, 0.6, -0.5), 0.6, 8, 12, mesh);
    b.add_light(Light::Point { position: Vec3::new(4.0, 6.0, 4.0), color: Vec3::splat(0.6) });
    b.add_light(Light::Sphere { center: Vec3::new(-3.0, 5.0, 2.0), radius: 0.8, color: Vec3::splat(0.5), samples: 2 });
    b.scene_mut().settings.aa = 2;
    b.finish()
}

/// A random scene using any mix of every effect: spheres, flat and smooth triangles, mesh
/// spheres, point and sphere lights, mirror, glossy, glass and translucent materials,
/// solid-colour textures in both modes, AA 1 to 3, a pinhole or a thin lens. Same seed, same
/// scene.
pub fn random_scene(seed: u64, width: u32, height: u32) -> Scene {
    use octoray::scene::{Texture, TextureMode};
    let mut r = SceneRng::new(seed);
    let mut b = builder(width, height);
    let cam = camera(r.vec3(-1.0, 1.0) + Vec3::new(0.0, 2.5, 7.0), r.vec3(-0.5, 0.5), width, height);
    *b.scene_mut() = Scene { camera: cam, ..b.scene().clone() };
    b.scene_mut().background = r.vec3(0.0, 0.5);
    b.scene_mut().ambient = Vec3::splat(r.range(0.5, 1.0));
    b.scene_mut().settings.aa = 1 + r.below(3);
    b.scene_mut().settings.seed = r.next_u64();
    if r.chance(0.4) {
        b.scene_mut().camera.lens = Lens { radius: r.range(0.01, 0.4), focus_distance: r.range(2.0, 12.0) };
    }
    let n_textures = 1 + r.below(2);
    for _ in 0..n_textures {
        let mode = if r.chance(0.5) { TextureMode::Modulate } else { TextureMode::Blend(r.vec3(0.0, 1.0)) };
        let mut t = Texture::solid(r.vec3(0.2, 1.0), mode);
        // A 2×2 texture so that bilinear interpolation matters.
        t.width = 2;
        t.height = 2;
        t.texels = (0..4).map(|_| r.vec3(0.0, 1.0)).collect();
        b.add_texture(t);
    }
    let n_materials = 2 + r.below(4);
    for i in 0..n_materials {
        let glossy = r.chance(0.3);
        let m = Material {
            name: format!("m{i}"),
            ambient: r.vec3(0.0, 0.2),
            diffuse: r.vec3(0.0, 0.9),
            specular: if r.chance(0.6) { Vec3::splat(r.range(0.0, 0.8)) } else { Vec3::ZERO },
            shininess: r.range(1.0, 60.0),
            reflectivity: if r.chance(0.5) { Vec3::splat(r.range(0.0, 0.8)) } else { Vec3::ZERO },
            transmission: if r.chance(0.25) { Vec3::splat(r.range(0.3, 0.95)) } else { Vec3::ZERO },
            ior: r.range(1.0, 2.0),
            gloss: if glossy { Gloss { radius: r.range(0.0, 0.3), samples: 1 + r.below(3) } } else { Gloss::NONE },
            texture: if r.chance(0.3) { Some(r.below(n_textures)) } else { None },
            translucency: if r.chance(0.4) {
                Gloss { radius: r.range(0.0, 0.3), samples: 1 + r.below(3) }
            } else {
                Gloss::NONE
            },
        };
        b.add_material(m);
    }
    add_floor(&mut b, r.range(3.0, 8.0), 0.0, r.below(n_materials));
    for _ in 0..r.below(8) {
        let c = r.vec3(-2.5, 2.5) * Vec3::new(1.0, 0.5, 1.0) + Vec3::new(0.0, 1.0, 0.0);
        b.add_sphere(c, r.range(0.1, 1.0), r.below(n_materials));
    }
    for _ in 0..r.below(6) {
        let a = r.vec3(-3.0, 3.0) + Vec3::Y * 1.5;
        let p = [a, a + r.vec3(-1.5, 1.5), a + r.vec3(-1.5, 1.5)];
        if r.chance(0.5) {
            b.add_flat_triangle(p, r.below(n_materials));
        } else {
            let pi = p.map(|v| b.add_position(v));
            let ni = [0; 3].map(|_| {
                let n = r.vec3(-1.0, 1.0).normalize_or_zero();
                b.add_normal(n)
            });
            let ui = [0; 3].map(|_| {
                let uv = Vec2::new(r.range(-1.0, 2.0), r.range(-1.0, 2.0));
                b.add_uv(uv)
            });
            b.add_triangle(Triangle { p: pi, n: ni, uv: ui, material: r.below(n_materials) });
        }
    }
    if r.chance(0.5) {
        let c = r.vec3(-2.0, 2.0) + Vec3::Y * 1.0;
        add_uv_sphere(&mut b, c, r.range(0.3, 1.0), 4 + r.below(6), 6 + r.below(8), r.below(n_materials));
    }
    for _ in 0..1 + r.below(3) {
        let position = r.vec3(-5.0, 5.0) + Vec3::new(0.0, 7.0, 0.0);
        let color = r.vec3(0.2, 0.8);
        if r.chance(0.5) {
            b.add_light(Light::Point { position, color });
        } else {
            let radius = if r.chance(0.2) { 0.0 } else { r.range(0.1, 1.5) };
            b.add_light(Light::Sphere { center: position, radius, color, samples: 1 + r.below(3) });
        }
    }
    b.finish()
}

/// [`random_scene`] with moving primitives added (motion blur): a shutter of random length
/// (sometimes zero), 1 to 3 moving spheres, sometimes a moving triangle and a moving mesh
/// sphere, each with its own velocity (two sometimes sharing one). Same seed, same scene.
pub fn random_motion_scene(seed: u64, width: u32, height: u32) -> Scene {
    let scene = random_scene(seed, width, height);
    let mut r = SceneRng::new(seed ^ 0x6d6f_7469_6f6e);
    let n_materials = scene.materials.len() as u32;
    let mut b = SceneBuilder::new("<test>", scene.camera.clone());
    *b.scene_mut() = scene;
    let open = r.range(-1.0, 1.0);
    let close = if r.chance(0.15) { open } else { open + r.range(0.1, 2.0) };
    b.scene_mut().motion.shutter = octoray::scene::Shutter { open, close };
    let mut velocity = r.vec3(-1.5, 1.5);
    for _ in 0..1 + r.below(3) {
        if r.chance(0.7) {
            velocity = r.vec3(-1.5, 1.5);
        }
        b.begin_motion(velocity);
        let c = r.vec3(-2.0, 2.0) * Vec3::new(1.0, 0.5, 1.0) + Vec3::new(0.0, 1.2, 0.0);
        b.add_sphere(c, r.range(0.2, 0.8), r.below(n_materials));
        b.end_motion();
    }
    if r.chance(0.5) {
        b.begin_motion(r.vec3(-1.0, 1.0));
        let a = r.vec3(-2.0, 2.0) + Vec3::Y * 1.5;
        b.add_flat_triangle([a, a + r.vec3(-1.5, 1.5), a + r.vec3(-1.5, 1.5)], r.below(n_materials));
        b.end_motion();
    }
    if r.chance(0.4) {
        b.begin_motion(r.vec3(-1.0, 1.0));
        let c = r.vec3(-2.0, 2.0) + Vec3::Y * 1.0;
        add_uv_sphere(&mut b, c, r.range(0.3, 0.8), 4 + r.below(4), 6 + r.below(6), r.below(n_materials));
        b.end_motion();
    }
    b.finish()
}

/// A rotation about axis `axis` (unit) by `angle` radians, scaled by `scale` per object axis,
/// then moved by `t`: the rows of its object-to-world matrix.
pub fn placement(axis: Vec3, angle: f32, scale: Vec3, t: Vec3) -> octoray::scene::Transform {
    let m = glam::Mat3::from_axis_angle(axis, angle) * glam::Mat3::from_diagonal(scale);
    let (c0, c1, c2) = (m.x_axis, m.y_axis, m.z_axis);
    octoray::scene::Transform::from_rows([[c0.x, c1.x, c2.x, t.x], [c0.y, c1.y, c2.y, t.y], [c0.z, c1.z, c2.z, t.z]])
        .expect("an invertible placement")
}

/// [`random_scene`] with two prototypes placed 1 to 6 times each: a smooth mesh sphere with
/// a sphere and a few flat triangles (placed by rotations, uniform scales and moves), and a
/// mesh of flat and smooth triangles (placed by any invertible map, mirrors and non-uniform
/// scales too); one placement sometimes twice (exact ties). Same seed, same scene.
pub fn instanced_scene(seed: u64, width: u32, height: u32) -> Scene {
    let base = random_scene(seed, width, height);
    let mut r = SceneRng::new(seed ^ 0x1257);
    let mut b = SceneBuilder::new("<test>", base.camera.clone());
    *b.scene_mut() = base;
    let n_materials = b.scene().materials.len() as u32;
    let round = b.begin_prototype("round");
    add_uv_sphere(&mut b, Vec3::ZERO, 0.5, 4 + r.below(4), 6 + r.below(6), r.below(n_materials));
    b.add_sphere(Vec3::new(0.6, 0.2, 0.0), 0.2, r.below(n_materials));
    b.add_flat_triangle(
        [Vec3::new(-0.8, 0.0, 0.0), Vec3::new(-0.4, 0.6, 0.1), Vec3::new(-0.5, 0.0, 0.5)],
        r.below(n_materials),
    );
    let shard = b.begin_prototype("shard");
    for _ in 0..2 + r.below(4) {
        let a = r.vec3(-0.7, 0.7);
        let p = [a, a + r.vec3(-0.6, 0.6), a + r.vec3(-0.6, 0.6)];
        if r.chance(0.5) {
            b.add_flat_triangle(p, r.below(n_materials));
        } else {
            let pi = p.map(|v| b.add_position(v));
            let ni = [0; 3].map(|_| {
                let n = r.vec3(-1.0, 1.0).normalize_or_zero();
                b.add_normal(n)
            });
            b.add_triangle(Triangle { p: pi, n: ni, uv: [NO_INDEX; 3], material: r.below(n_materials) });
        }
    }
    b.end_prototype();
    let axis = |r: &mut SceneRng| r.vec3(-1.0, 1.0).try_normalize().unwrap_or(Vec3::Y);
    for _ in 0..1 + r.below(6) {
        let at = r.vec3(-2.5, 2.5) * Vec3::new(1.0, 0.4, 1.0) + Vec3::Y;
        let t = placement(axis(&mut r), r.range(0.0, 6.3), Vec3::splat(r.range(0.4, 1.6)), at);
        b.add_instance(round, t);
    }
    for _ in 0..1 + r.below(6) {
        let mut s = r.vec3(0.4, 1.8);
        if r.chance(0.3) {
            s.x = -s.x;
        }
        let t = placement(axis(&mut r), r.range(0.0, 6.3), s, r.vec3(-2.5, 2.5) + Vec3::Y);
        b.add_instance(shard, t);
    }
    if r.chance(0.3) {
        let again = b.scene().instances[0];
        b.add_instance(again.prototype, again.transform);
    }
    b.finish()
}

/// `scene` with every placement copied into the scene's own primitives: positions by the
/// placement's matrix, normals by its inverse transpose (not renormalised: shading interpolates
/// them and then normalises, so the copy interpolates what a placement's normals map to), spheres' centres moved
/// and radii scaled (placements of spheres must scale uniformly).
pub fn flatten(scene: &Scene) -> Scene {
    use octoray::scene::Sphere;
    let mut s = scene.clone();
    s.prototypes.clear();
    s.instances.clear();
    for inst in &scene.instances {
        let (p, tr) = (&scene.prototypes[inst.prototype as usize], &inst.transform);
        let scale = Vec3::new(tr.rows()[0][0], tr.rows()[1][0], tr.rows()[2][0]).length();
        // A mirroring placement keeps its front faces (as glTF's does): the copy's winding turns.
        let m = tr.rows();
        let lin = glam::Mat3::from_cols_array(&[
            m[0][0], m[1][0], m[2][0], m[0][1], m[1][1], m[2][1], m[0][2], m[1][2], m[2][2],
        ]);
        let turn = |mut a: [u32; 3]| {
            if lin.determinant() < 0.0 {
                a.swap(1, 2);
            }
            a
        };
        for sp in &p.spheres {
            let center = tr.point_to_world::<f32>(sp.center);
            s.spheres.push(Sphere { center, radius: sp.radius * scale, ..*sp });
        }
        for t in &p.triangles {
            let v = &mut s.vertices;
            let pos = t.p.map(|i| {
                v.positions.push(tr.point_to_world::<f32>(scene.vertices.positions[i as usize]));
                (v.positions.len() - 1) as u32
            });
            let n = if t.has_normals() {
                t.n.map(|i| {
                    v.normals.push(tr.normal_to_world::<f32>(scene.vertices.normals[i as usize]));
                    (v.normals.len() - 1) as u32
                })
            } else {
                [NO_INDEX; 3]
            };
            s.triangles.push(Triangle { p: turn(pos), n: turn(n), uv: turn(t.uv), ..*t });
        }
    }
    s
}
