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
    let mut furnace_rms = Vec::new();
    for n in [16u32, 64, 256, 1024, 4096] {
        let t0 = Instant::now();
        let mut sq = 0.0f64;
        for seed in 0..32u64 {
            let m = furnace.radiance(Vec3::ZERO, Vec3::Z, n, seed, &s).mean.x;
            sq += (((m - exact) / exact) as f64).powi(2);
        }
        let ms = t0.elapsed().as_secs_f64() * 1e3 / 32.0;
        println!("| {n} | {:.4} | {ms:.3} |", (sq / 32.0).sqrt());
        furnace_rms.push((n as f64, (sq / 32.0).sqrt()));
    }
    let level = level(&s);
    let series = [
        ("furnace RMS", "#000000", furnace_rms),
        ("level median, raw", "#1f77b4", level[0].clone()),
        ("level median, denoised", "#2ca02c", level[1].clone()),
        ("level p99, raw", "#ff7f0e", level[2].clone()),
        ("level p99, denoised", "#d62728", level[3].clone()),
    ];
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bake-error.svg");
    if std::fs::write(&path, svg(&series)).is_ok() {
        println!();
        println!("plot: {}", path.display());
    }
}

/// One line of the plot: its name, its colour and its (paths, error) points.
type Series<'a> = (&'a str, &'a str, Vec<(f64, f64)>);

/// A log-log plot of relative error against paths per point, one polyline per series, with a
/// 1/√N line through the first series' first point.
fn svg(series: &[Series<'_>]) -> String {
    let (w, h, m) = (640.0, 420.0, 64.0);
    let (x0, x1) = (16f64.log10(), 4096f64.log10());
    let (y0, y1) = (-4.0f64, 0.0f64);
    let x = |v: f64| m + (v.log10() - x0) / (x1 - x0) * (w - 2.0 * m);
    let y = |v: f64| h - m - (v.max(1e-4).log10() - y0) / (y1 - y0) * (h - 2.0 * m);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    s += &format!(
        "<line x1=\"{m}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/><line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{}\" stroke=\"black\"/>\n",
        h - m,
        w - m,
        h - m,
        h - m
    );
    s += &format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">paths per point (log)</text>\n",
        w / 2.0,
        h - 22.0
    );
    s += &format!(
        "<text x=\"16\" y=\"{}\" transform=\"rotate(-90 16 {})\" text-anchor=\"middle\">relative error (log)</text>\n",
        h / 2.0,
        h / 2.0
    );
    for n in [16.0, 64.0, 256.0, 1024.0, 4096.0] {
        s += &format!(
            "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{n}</text>\n",
            x(n),
            h - m + 15.0
        );
    }
    for e in [1e-4, 1e-3, 1e-2, 1e-1, 1.0] {
        s += &format!(
            "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{e}</text>\n",
            m - 5.0,
            y(e) + 4.0
        );
    }
    if let Some(&(n, e)) = series.first().and_then(|s| s.2.first()) {
        let at = |k: f64| e * (n / k).sqrt();
        s += &format!(
            "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"#999\" stroke-dasharray=\"4 3\"/>\n",
            x(16.0),
            y(at(16.0)),
            x(4096.0),
            y(at(4096.0))
        );
    }
    for (k, (name, colour, points)) in series.iter().enumerate() {
        let line: Vec<String> = points
            .iter()
            .map(|&(n, e)| format!("{:.1},{:.1}", x(n), y(e)))
            .collect();
        s += &format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"/>\n",
            line.join(" ")
        );
        s += &format!(
            "<text x=\"{}\" y=\"{}\" fill=\"{colour}\">{name}</text>\n",
            w - m - 150.0,
            m + 14.0 * k as f64
        );
    }
    s += &format!(
        "<text x=\"{}\" y=\"{}\" fill=\"#999\">1/√N</text>\n",
        w - m - 150.0,
        m + 14.0 * series.len() as f64
    );
    s + "</svg>\n"
}

/// The Blender level's table; returns its median and p99 error against paths per texel, raw
/// and denoised: `[median raw, median denoised, p99 raw, p99 denoised]`.
fn level(s: &TraceSettings) -> [Vec<(f64, f64)>; 4] {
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
    let mut out: [Vec<(f64, f64)>; 4] = Default::default();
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
        out[denoise as usize].push((n as f64, at(0.5)));
        out[2 + denoise as usize].push((n as f64, at(0.99)));
    }
    out
}
