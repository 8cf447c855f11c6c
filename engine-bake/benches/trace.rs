//! The path tracer's speed against its error: `cargo bench -p engine-bake --bench trace`.
//! Rays per second per core in two scenes (the 12-triangle white furnace, a = 0.7; a field of
//! 400 boxes on a floor under a sky, 4,802 triangles, irradiance at points on the floor), and
//! the furnace's error against samples per point (RMS over 32 seeds against E / (1 − a)). Median
//! [min–max] of 5 runs after one warm-up, one thread; then all cores. Last, the lightmap of
//! the Blender level (test-assets/blender, 8 texels/m, its sun, point and spot lights baked,
//! its emissive generator sampled) at 16, 64 and 256 paths a texel, raw and denoised: bake
//! time on all cores and the relative error of its texels against a raw 4,096-path bake of the
//! same atlas. "Rays" count primary and bounce rays, not shadow rays (each vertex also casts
//! one per light and one to a sampled emitter).

use engine_bake::lightmap::{bake_with, Quality};
use engine_bake::{BakeScene, TraceSettings};
use engine_core::math::Vec3;
use std::time::Instant;

#[path = "../tests/common/mod.rs"]
mod common;
use common::{cuboid, furnace, quad, surfaces};

fn field() -> BakeScene {
    let mut t = Vec::new();
    quad(&mut t, Vec3::ZERO, Vec3::X * 40.0, Vec3::Z * 40.0);
    for i in 0..20 {
        for j in 0..20 {
            let c = Vec3::new(i as f32 * 3.0 - 28.5, 0.5, j as f32 * 3.0 - 28.5);
            cuboid(&mut t, c, Vec3::splat(0.5));
        }
    }
    let n = t.len();
    BakeScene::new(t, surfaces(n, 0.6, Vec3::ZERO), Vec3::new(0.3, 0.5, 1.0))
        .expect("a valid scene")
}

fn spread(v: &mut [f64]) -> String {
    v.sort_by(|a, b| a.total_cmp(b));
    format!("{:.2} [{:.2}–{:.2}]", v[v.len() / 2], v[0], v[v.len() - 1])
}

fn main() {
    let s = TraceSettings::default();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("| scene | threads | Mrays/s | rays per path |");
    println!("|---|---:|---:|---:|");
    let furnace = furnace(0.7, Vec3::ONE);
    let field = field();
    let points: Vec<(Vec3, Vec3)> = (0..64)
        .map(|k| {
            let (i, j) = ((k % 8) as f32, (k / 8) as f32);
            (
                Vec3::new(i * 3.0 - 10.0 + 1.5, 0.0, j * 3.0 - 10.0 + 1.5),
                Vec3::Y,
            )
        })
        .collect();
    let inside: Vec<(Vec3, Vec3)> = points
        .iter()
        .map(|&(p, _)| (p * 0.04, Vec3::new(p.x, 1.0, p.z).normalize()))
        .collect();
    for (name, scene, pts) in [
        ("furnace (12 triangles, a = 0.7)", &furnace, &inside),
        ("field (4,802 triangles, a = 0.6)", &field, &points),
    ] {
        for threads in [1, cores] {
            let mut rates = Vec::new();
            let mut per_path = 0.0;
            for run in 0..6 {
                let t0 = Instant::now();
                let est = scene.irradiance_many(pts, 2_000, run, threads, &s);
                let secs = t0.elapsed().as_secs_f64();
                let rays: u64 = est.iter().map(|e| e.rays).sum();
                per_path = rays as f64 / (pts.len() as f64 * 2_000.0);
                if run > 0 {
                    rates.push(rays as f64 / secs / 1e6);
                }
            }
            println!(
                "| {name} | {threads} | {} | {per_path:.2} |",
                spread(&mut rates)
            );
        }
    }
    println!();
    println!("| samples per point | furnace RMS relative error | time per point, ms (1 thread) |");
    println!("|---:|---:|---:|");
    let exact = 1.0 / 0.3;
    for n in [16u32, 64, 256, 1024, 4096] {
        let t0 = Instant::now();
        let mut sq = 0.0f64;
        for seed in 0..32u64 {
            let m = furnace.radiance(Vec3::ZERO, Vec3::Z, n, seed, &s).mean.x;
            sq += (((m - exact) / exact) as f64).powi(2);
        }
        let ms = t0.elapsed().as_secs_f64() * 1e3 / 32.0;
        println!("| {n} | {:.4} | {ms:.3} |", (sq / 32.0).sqrt());
    }
    level(&s);
}

fn level(s: &TraceSettings) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../test-assets/blender/blender_level.gltf");
    let mut asset = engine_core::gltf::load_file(&path).expect("the Blender level");
    // Every light baked (direct and bounced light in the texels, as the error table has
    // always measured; the level's default, mixed, would bake bounced light only).
    for node in &mut asset.scenes[0].nodes {
        if node.light.is_some() {
            let mut extras = node.extras.clone().unwrap_or_else(|| serde_json::json!({}));
            extras["mode"] = "baked".into();
            node.extras = Some(extras);
        }
    }
    let scene = asset.main_scene().expect("a scene");
    let built = engine_bake::scene::from_scene(&asset, scene, Vec3::ZERO).expect("a bake scene");
    let layout = engine_bake::uv::generate(&built.triangles, 8.0, 2, 4096).expect("a layout");
    let run = |samples: u32, seed: u64, denoise: bool| {
        let q = Quality {
            samples,
            seed,
            threads: 0,
            denoise,
        };
        let t0 = Instant::now();
        let map = bake_with(&built.scene, &built.triangles, &layout, q, s, &|_, _| {});
        (map, t0.elapsed().as_secs_f64())
    };
    let (reference, ref_secs) = run(4096, 99, false);
    let baked = reference.state.iter().filter(|&&s| s == 2).count();
    println!();
    println!(
        "Blender level: {} triangles, {} charts, {}x{} atlas, {baked} texels baked; \
         4,096-path reference in {ref_secs:.1} s",
        built.triangles.len(),
        layout.charts.len(),
        layout.size.x,
        layout.size.y
    );
    println!();
    println!(
        "| paths per texel | denoised | bake, s (all cores) | relative error: RMS | median | p99 |"
    );
    println!("|---:|---|---:|---:|---:|---:|");
    for (n, denoise) in [16u32, 64, 256]
        .into_iter()
        .flat_map(|n| [(n, false), (n, true)])
    {
        let (map, secs) = run(n, 1, denoise);
        let mut rel = Vec::new();
        for ((a, b), &st) in map
            .texels
            .iter()
            .zip(&reference.texels)
            .zip(&reference.state)
        {
            // Texels the reference sees lit at all (relative error means nothing at 0).
            if st == 2 && b.x + b.y + b.z > 1e-3 {
                let r = ((a.x + a.y + a.z) - (b.x + b.y + b.z)) / (b.x + b.y + b.z);
                rel.push(r.abs() as f64);
            }
        }
        let rms = (rel.iter().map(|r| r * r).sum::<f64>() / rel.len().max(1) as f64).sqrt();
        rel.sort_by(|a, b| a.total_cmp(b));
        let at = |q: f64| rel[((rel.len() - 1) as f64 * q) as usize];
        println!(
            "| {n} | {} | {secs:.2} | {rms:.4} | {:.4} | {:.4} |",
            if denoise { "yes" } else { "no" },
            at(0.5),
            at(0.99)
        );
    }
}
