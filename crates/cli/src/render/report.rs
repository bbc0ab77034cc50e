//! What `render` reports: the `--stats` JSON, the summary on stderr and `--check-reference`.

use super::RenderArgs;
use octoray::Result;
use octoray::engine::estimate::short;
use octoray::engine::{self, Engine, RayEstimate, RenderOptions, RenderOutput};
use octoray::film::StageTimes;
use octoray::metrics;
use octoray::scene::Light;
use octoray::scene::Scene;
use octoray::sweep::SampleChoice;
use octoray_intersect::accel::BuildStages;
use std::path::Path;

/// Wall seconds of the phases the command times itself (build and render come from the engine).
pub(super) struct Seconds {
    pub load: f64,
    /// Estimating the rays before the render (part of the engine's preview time).
    pub estimate: f64,
    /// Whether a preview was rendered before the render (a job's band is chosen from one).
    pub preview: bool,
    pub write: f64,
    pub total: f64,
}

/// One finished render and what it was asked to do.
pub(super) struct Report<'a> {
    pub args: &'a RenderArgs,
    pub scene: &'a Scene,
    pub output: &'a Path,
    pub opts: &'a RenderOptions,
    pub out: &'a RenderOutput,
    pub seconds: Seconds,
    /// The rays estimated before the render.
    pub estimate: Option<&'a RayEstimate>,
}

impl Report<'_> {
    /// The `--stats` document.
    pub fn json(&self, choice: Option<&SampleChoice>) -> serde_json::Value {
        let (a, scene, st) = (self.args, self.scene, &self.out.stats);
        let r = &st.trace.rays;
        let region = self.opts.region;
        serde_json::json!({
            "scene": a.scene.display().to_string(),
            "output": self.output.display().to_string(),
            "engine": self.opts.engine.name(),
            "triangle_test": self.opts.triangle_test.name(),
            "width": scene.camera.width,
            "height": scene.camera.height,
            "region": region.map(|r| [r.x0, r.y0, r.x1, r.y1]),
            "samples": self.opts.samples.map(|s| [s.start, s.end]),
            "threads": a.overrides.threads.unwrap_or_else(rayon::current_num_threads),
            "isa": isa_json(),
            "settings": {
                "aa": scene.settings.aa,
                "light_samples": light_samples(scene),
                "gloss_samples": gloss_samples(scene),
                "translucency_samples": translucency_samples(scene),
                "gloss_budget": scene.settings.gloss_budget,
                "lens": scene.camera.lens.is_thin_lens().then(|| serde_json::json!({
                    "aperture": f32_json(scene.camera.lens.radius),
                    "focus_distance": f32_json(scene.camera.lens.focus_distance),
                })),
                "shutter": scene.motion.has_moving().then(|| serde_json::json!({
                    "open": f32_json(scene.motion.shutter.open),
                    "close": f32_json(scene.motion.shutter.close),
                    "moving_primitives": scene.motion.primitive_count(),
                })),
                "max_depth": scene.settings.max_depth,
                "cutoff": f32_json(scene.settings.cutoff),
                "seed": scene.settings.seed,
                "pattern": scene.settings.pattern.name(),
            },
            "estimate": self.estimate.map(estimate_json),
            "rays": {
                "camera": r.camera, "shadow": r.shadow, "reflection": r.reflection,
                "gloss": r.gloss, "refraction": r.refraction, "translucency": r.translucency,
                "total": r.total(),
            },
            "camera_hits": st.trace.camera_hits,
            "lens_rays": st.trace.lens_rays,
            "moving_rays": st.trace.moving_rays,
            "cutoff_rays": st.trace.cutoff_rays,
            "nonfinite_samples": st.trace.nonfinite_samples,
            "self_hits": scene.settings.count_self_hits.then_some(st.trace.self_hits),
            "seconds": {
                "load": self.seconds.load, "build": st.build_seconds, "estimate": self.seconds.estimate,
                "preview": self.seconds.preview.then(|| (st.preview_seconds - self.seconds.estimate).max(0.0)),
                "render": st.render_seconds,
                "write": self.seconds.write, "total": self.seconds.total,
            },
            "stage_seconds": stage_json(&st.stages),
            "build_stage_seconds": build_stage_json(&st.build_stages),
            "mrays_per_second": st.mrays_per_second(),
            "bvh": {
                "nodes": st.bvh_nodes, "bytes": st.bvh_bytes, "layout": self.opts.layout.name(),
                "bytes_per_primitive": st.bvh_bytes as f64 / scene.primitive_count().max(1) as f64,
            },
            "geometry": scene.geometry_sizes(),
            "queues": {
                "peak_rays": st.queues.peak_queue_rays,
                "arena_bytes": st.queues.arena_bytes,
                "ray_queues": st.queues.ray_queues,
            },
            "primitives": { "spheres": scene.spheres.len(), "triangles": scene.triangles.len() },
            "instances": scene.is_instanced().then(|| serde_json::json!({
                "placements": scene.instances.len(),
                "shared_meshes": scene.prototypes.len(),
                "unique_triangles": scene.triangles.len()
                    + scene.prototypes.iter().map(|p| p.triangles.len()).sum::<usize>(),
                "placed_triangles": scene.instanced_triangle_count(),
            })),
            "effects": scene.effects().names(),
            "target_psnr": choice.map(|c| serde_json::json!({
                "target_db": a.target_psnr,
                "settings": c.settings.iter().map(|(n, v)| (n.to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
                "preview_psnr_db": json_db(c.psnr),
                "regions": c.regions.iter().map(|r| serde_json::json!({
                    "effect": r.effect, "pixels": r.pixels, "psnr_db": json_db(r.psnr),
                })).collect::<Vec<_>>(),
                "reached": c.reached,
                "preview": [c.preview_width, c.preview_height],
                "reference": c.reference.iter().map(|(n, v)| (n.to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
                "reference_multiple": c.reference_multiple,
            })),
        })
    }

    /// The summary: time per phase, rays per kind, stages, and warnings.
    pub fn print_summary(&self) {
        let (st, s) = (&self.out.stats, &self.seconds);
        let r = &st.trace.rays;
        let preview = st.preview_seconds - s.estimate;
        eprintln!(
            "{}: {}x{} in {:.3} s (load {:.3}, build {:.3}, estimate {:.3}, {}render {:.3}, write {:.3})",
            self.output.display(),
            self.out.image.width,
            self.out.image.height,
            s.total,
            s.load,
            st.build_seconds,
            s.estimate,
            if s.preview { format!("preview {:.3}, ", preview.max(0.0)) } else { String::new() },
            st.render_seconds,
            s.write
        );
        let lens =
            if st.trace.lens_rays > 0 { format!(" ({} through the lens)", st.trace.lens_rays) } else { String::new() };
        let translucency =
            if r.translucency > 0 { format!(", {} translucency", r.translucency) } else { String::new() };
        let moving = if st.trace.moving_rays > 0 {
            format!(" ({} tested against moving primitives)", st.trace.moving_rays)
        } else {
            String::new()
        };
        eprintln!(
            "rays: {} camera{lens}, {} shadow, {} reflection, {} gloss, {} refraction{translucency}{moving}; {:.2} Mrays/s",
            r.camera,
            r.shadow,
            r.reflection,
            r.gloss,
            r.refraction,
            st.mrays_per_second()
        );
        if let Some(e) = self.estimate {
            let traced = r.total() as f64;
            eprintln!(
                "estimated before the render: {}; traced {} ({:.2}x the estimate)",
                e.describe(),
                short(traced),
                traced / e.total().max(1.0)
            );
        }
        if let Some(line) = stage_summary(&st.stages) {
            eprintln!("{line}");
        }
        if st.trace.nonfinite_samples > 0 {
            eprintln!("warning: {} non-finite samples were dropped", st.trace.nonfinite_samples);
        }
        if self.scene.settings.count_self_hits {
            let n = st.trace.self_hits;
            let what = if n == 1 { "ray" } else { "rays" };
            let line = format!("{n} secondary {what} hit their own surface (self-intersection)");
            eprintln!("{}{line}", if n > 0 { "warning: " } else { "self hits: " });
        }
    }

    /// `--check-reference`: renders again with the reference engine and prints how the images
    /// differ.
    pub fn check_reference(&self) -> Result<()> {
        let (engine, st) = (self.opts.engine, &self.out.stats);
        let reference = if engine == Engine::Scalar { Engine::Packet } else { Engine::Scalar };
        let other = engine::render(self.scene, &RenderOptions { engine: reference, ..*self.opts }, &|_| {})?;
        let image = &self.out.image;
        let d = metrics::compare(image, &other.image);
        let q = metrics::compare_8bit(image, &other.image);
        println!("{} vs {}:", engine.name(), reference.name());
        println!(
            "  identical pixels (8-bit)  {:.4}% ({} of {} differ)",
            100.0 * (1.0 - q.differing_pixels as f64 / q.pixels.max(1) as f64),
            q.differing_pixels,
            q.pixels
        );
        println!("  max channel difference    {:.0}/255 (8-bit), {:.3e} (float)", q.max_abs * 255.0, d.max_abs);
        println!("  float pixels differing    {}", d.differing_pixels);
        println!("  RMSE                      {:.3e}", d.rmse);
        println!(
            "  pixels off by > 1/255     {:.4}% ({})",
            100.0 * d.pixels_over_1_255 as f64 / d.pixels.max(1) as f64,
            d.pixels_over_1_255
        );
        if d.psnr.is_finite() {
            println!("  PSNR                      {:.2} dB", d.psnr);
        } else {
            println!("  PSNR                      inf (identical)");
        }
        println!(
            "  render time               {:.3} s vs {:.3} s ({:.2}x)",
            st.render_seconds,
            other.stats.render_seconds,
            other.stats.render_seconds / st.render_seconds.max(1e-9)
        );
        println!("  rays                      {} vs {}", st.trace.rays.total(), other.stats.trace.rays.total());
        Ok(())
    }
}

/// Each sphere light's N (of its N×N shadow rays), in the scene's order of lights.
fn light_samples(scene: &Scene) -> Vec<u32> {
    scene
        .lights
        .iter()
        .filter_map(|l| if let Light::Sphere { samples, .. } = l { Some(*samples) } else { None })
        .collect()
}

/// Each glossy material's N (of its N×N gloss rays) by name, the unused ones left out.
fn gloss_samples(scene: &Scene) -> serde_json::Map<String, serde_json::Value> {
    let used = scene.used_materials();
    scene
        .materials
        .iter()
        .zip(used)
        .filter(|(m, u)| *u && m.is_glossy())
        .map(|(m, _)| (m.name.clone(), m.gloss.samples.into()))
        .collect()
}

/// Each translucent material's N (of its N×N translucency rays) by name, the unused ones left
/// out.
fn translucency_samples(scene: &Scene) -> serde_json::Map<String, serde_json::Value> {
    let used = scene.used_materials();
    scene
        .materials
        .iter()
        .zip(used)
        .filter(|(m, u)| *u && m.is_translucent())
        .map(|(m, _)| (m.name.clone(), m.translucency.samples.into()))
        .collect()
}

/// An f32 as JSON in its shortest form (0.003921569, not the f64 0.003921568859368563).
fn f32_json(v: f32) -> serde_json::Value {
    format!("{v}").parse::<f64>().map_or(serde_json::Value::Null, serde_json::Value::from)
}

/// dB as JSON: a number, or the string "inf" (JSON has no infinity).
fn json_db(v: f64) -> serde_json::Value {
    if v.is_finite() { v.into() } else { format!("{v}").into() }
}

/// The estimate as JSON: rays per kind and in all (whole numbers), their standard error, per
/// depth; the probes walked, planned and cut short, and whether the counts are a lower bound.
fn estimate_json(e: &RayEstimate) -> serde_json::Value {
    let c = e.counts();
    let whole = |v: f64| v.round() as u64;
    serde_json::json!({
        "rays": {
            "camera": c.camera, "shadow": c.shadow, "reflection": c.reflection,
            "gloss": c.gloss, "refraction": c.refraction, "translucency": c.translucency,
            "total": whole(e.total()),
        },
        "std_error": e.std_error,
        "lower_bound": e.is_lower_bound(),
        "probes": e.probes,
        "probes_planned": e.planned,
        "probes_cut": e.cut,
        "work": e.work,
        "by_depth": e.by_depth.iter().map(|d| {
            RayEstimate::KINDS.iter().zip(d).map(|(k, v)| (k.to_string(), serde_json::json!(whole(*v)))).collect::<serde_json::Map<_, _>>()
        }).collect::<Vec<_>>(),
    })
}

/// Writes JSON atomically, like images.
pub(super) fn write_json(path: &Path, v: &serde_json::Value) -> Result<()> {
    octoray::formats::write_atomically(path, |w| serde_json::to_writer_pretty(w, v).map_err(std::io::Error::other))
}

/// Seconds per stage as JSON, summed over workers (all 0 for the scalar engine).
pub(crate) fn stage_json(t: &StageTimes) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (name, v) in StageTimes::NAMES.iter().zip(t.as_array()) {
        m.insert((*name).to_string(), v.into());
    }
    m.insert("total".into(), t.total().into());
    serde_json::Value::Object(m)
}

/// The BVH build's seconds per stage and their total; null for the scalar engine (no stages).
pub(crate) fn build_stage_json(s: &BuildStages) -> serde_json::Value {
    if s.total() <= 0.0 {
        return serde_json::Value::Null;
    }
    let mut m = serde_json::Map::new();
    for (name, v) in s.stages() {
        m.insert(name.to_string(), v.into());
    }
    m.insert("total".into(), s.total().into());
    serde_json::Value::Object(m)
}

/// "stages (worker-seconds): camera 0.01 (1%), ..." or None when the engine has no stages.
pub(crate) fn stage_summary(t: &StageTimes) -> Option<String> {
    let total = t.total();
    if total <= 0.0 {
        return None;
    }
    let parts: Vec<String> = StageTimes::NAMES
        .iter()
        .zip(t.as_array())
        .map(|(n, v)| format!("{} {:.3} ({:.0}%)", n.replace('_', " "), v, 100.0 * v / total))
        .collect();
    Some(format!("stages (worker-seconds): {}", parts.join(", ")))
}

/// The instruction set the kernels ran with, and the widest this CPU has.
fn isa_json() -> serde_json::Value {
    use octoray_intersect::simd::isa;
    serde_json::json!({ "kernels": isa::in_use().map(|i| i.name()), "cpu": isa::detected().name() })
}
