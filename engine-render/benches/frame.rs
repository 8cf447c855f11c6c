//! Frame benchmark: `cargo bench -p engine-render --bench frame`.
//!
//! 1. The design's reference scene (§9: ground, a 20×20 grid of boxes, 48 spheres, 4
//!    materials, ~54k triangles) at 640×360: time to the first frame (renderer creation,
//!    uploads, variant compilation, pipelines), then per frame the CPU time (draw list,
//!    recording, submission), the GPU time of the scene passes and of the whole frame
//!    (timestamps), and the wall time including readback.
//! 2. CPU cost per draw of 10,000 objects: all the same mesh and material (instanced: one
//!    draw), and 10,000 distinct meshes (10,000 draws).
//!
//! Validation off; the device the loader picks (lavapipe in CI). The error side of this
//! benchmark is the BRDF test (tests/renderer.rs): max 0.19% relative against the CPU
//! reference.

use std::time::Instant;

use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, uv_sphere, SceneBuilder};
use engine_core::scene::{Material, SceneAsset};
use engine_render::camera::CameraSetup;
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer, RendererOptions, Sky, SkyGradient};

/// The process's peak resident memory so far (VmHWM), in MB, where /proc says it.
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// "median [min–max]".
fn spread(v: &[f64], digits: usize) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    format!("{:.d$} [{lo:.d$}–{hi:.d$}]", median(v.to_vec()), d = digits)
}

fn material(r: f32, g: f32, b: f32, metallic: f32, roughness: f32) -> Material {
    Material {
        base_color: Vec4::new(r, g, b, 1.0),
        metallic,
        roughness,
        ..Default::default()
    }
}

/// Ground 40 m, 20×20 boxes of 1 m on a 1.5 m grid, 48 spheres of 1,040 triangles in a ring
/// above them; 4 materials.
fn reference_scene() -> SceneAsset {
    let mut b = SceneBuilder::new("reference");
    let m_ground = b.material(material(0.5, 0.5, 0.5, 0.0, 0.9));
    let m_box_a = b.material(material(0.8, 0.3, 0.2, 0.0, 0.5));
    let m_box_b = b.material(material(0.2, 0.4, 0.8, 0.0, 0.3));
    let m_sphere = b.material(material(0.9, 0.8, 0.5, 1.0, 0.2));
    let g = b.mesh(ground(40.0), Some(m_ground));
    b.node(Some(g), Mat4::IDENTITY);
    let box_a = b.mesh(cuboid(Vec3::splat(0.5)), Some(m_box_a));
    let box_b = b.mesh(cuboid(Vec3::splat(0.5)), Some(m_box_b));
    for i in 0..20 {
        for j in 0..20 {
            let p = Vec3::new(i as f32 * 1.5 - 14.25, 0.5, j as f32 * 1.5 - 14.25);
            let mesh = if (i + j) % 2 == 0 { box_a } else { box_b };
            b.node(Some(mesh), Mat4::from_translation(p));
        }
    }
    let sphere = b.mesh(uv_sphere(0.6, 32, 17), Some(m_sphere));
    for k in 0..48 {
        let a = k as f32 / 48.0 * std::f32::consts::TAU;
        let p = Vec3::new(a.cos() * 12.0, 2.5 + (k % 3) as f32, a.sin() * 12.0);
        b.node(Some(sphere), Mat4::from_translation(p));
    }
    b.build()
}

/// 10,000 unit cubes on a 100×100 grid: one shared mesh, or one mesh each.
fn many(distinct: bool) -> SceneAsset {
    let mut b = SceneBuilder::new("many");
    let m = b.material(material(0.7, 0.7, 0.7, 0.0, 0.5));
    let shared = b.mesh(cuboid(Vec3::splat(0.4)), Some(m));
    for i in 0..100 {
        for j in 0..100 {
            let mesh = if distinct {
                b.mesh(cuboid(Vec3::splat(0.4)), Some(m))
            } else {
                shared
            };
            let p = Vec3::new(i as f32 - 49.5, j as f32 - 49.5, 0.0);
            b.node(Some(mesh), Mat4::from_translation(p));
        }
    }
    b.build()
}

fn main() {
    let ctx = GpuContext::new(&ContextOptions::default()).expect("a Vulkan device");
    println!("Device: {}\n", ctx.device_name);

    let asset = reference_scene();
    let scene = asset.main_scene().expect("a scene");
    let settings = FrameSettings {
        width: 640,
        height: 360,
        sky: Some(Sky::Gradient(SkyGradient {
            zenith: [0.10, 0.22, 0.55],
            horizon: [0.60, 0.66, 0.75],
            ground: [0.06, 0.05, 0.04],
        })),
        read_hdr: false,
        ..Default::default()
    };
    let camera = CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(
            Vec3::new(0.0, 14.0, 26.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::Y,
        ),
        proj: CameraSetup::vulkan_perspective(0.8, 640.0 / 360.0, 0.1, 200.0),
        position: Vec3::new(0.0, 14.0, 26.0),
    };
    let t = Instant::now();
    let mut r =
        Renderer::new(&ctx, &Pc, &asset, scene, RendererOptions::default()).expect("renderer");
    let first = r.render(&asset, scene, &camera, &settings).expect("frame");
    let first_ms = t.elapsed().as_secs_f64() * 1e3;
    // Two warm-up frames, then 15 measured.
    for _ in 0..2 {
        r.render(&asset, scene, &camera, &settings).expect("frame");
    }
    let (mut cpu, mut gpu_scene, mut gpu_frame, mut wall, mut graph) =
        (vec![], vec![], vec![], vec![], vec![]);
    let mut passes: Vec<(&'static str, Vec<f64>)> = Vec::new();
    for _ in 0..15 {
        let t = Instant::now();
        let f = r.render(&asset, scene, &camera, &settings).expect("frame");
        wall.push(t.elapsed().as_secs_f64() * 1e3);
        cpu.push(f.stats.cpu_ms);
        graph.push(f.stats.graph_ms);
        gpu_scene.push(f.stats.gpu_ms.unwrap_or(f64::NAN));
        gpu_frame.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
        for (name, ms) in &f.stats.pass_gpu_ms {
            match passes.iter_mut().find(|(n, _)| n == name) {
                Some((_, v)) => v.push(*ms),
                None => passes.push((name, vec![*ms])),
            }
        }
    }
    let s = &first.stats;
    println!(
        "Reference scene at 640x360 (median [min–max] of 15 frames after 2 warm-up frames):\n"
    );
    println!("| objects | draws | triangles | first frame ms | CPU ms | graph compile ms | GPU scene ms | GPU frame ms | wall ms | GPU memory MB |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mb = (s.memory.buffers + s.memory.textures + s.memory.render_targets) as f64 / 1e6;
    println!(
        "| {} | {} | {} | {:.0} | {} | {} | {} | {} | {} | {:.1} |",
        s.instances,
        s.draws,
        s.triangles,
        first_ms,
        spread(&cpu, 3),
        spread(&graph, 4),
        spread(&gpu_scene, 1),
        spread(&gpu_frame, 1),
        spread(&wall, 1),
        mb
    );
    println!("\nGPU ms per pass (timestamps after each pass of the frame graph):\n");
    println!("| pass | GPU ms |");
    println!("|---|---:|");
    for (name, v) in &passes {
        println!("| {name} | {} |", spread(v, 2));
    }
    drop(r);
    // Everything so far is the reference scene: the context, its renderer and ten frames.
    if let Some(mb) = peak_rss_mb() {
        println!("\nPeak process memory (VmHWM) after the reference scene: {mb:.0} MB");
    }

    // Point lights on the reference scene (unshadowed; per-object light lists): the frame with
    // none, 9 of 6 m range and 64 of 4 m range over the grid.
    println!("\nPoint lights on the reference scene at 640x360 (median [min–max] of 9 frames after 2 warm-up frames):\n");
    println!("| point lights | light-object pairs | GPU frame ms | wall ms | × no lights (GPU) |");
    println!("|---:|---:|---:|---:|---:|");
    let mut base = f64::NAN;
    for (n, range) in [(0usize, 0.0f32), (9, 6.0), (64, 4.0)] {
        let mut r =
            Renderer::new(&ctx, &Pc, &asset, scene, RendererOptions::default()).expect("renderer");
        let side = (n as f32).sqrt().ceil().max(1.0) as usize;
        r.lights = (0..n)
            .map(|k| engine_render::lighting::punctual::PunctualLight {
                node: k,
                position: Vec3::new(
                    ((k % side) as f32 + 0.5) / side as f32 * 30.0 - 15.0,
                    2.0,
                    ((k / side) as f32 + 0.5) / side as f32 * 30.0 - 15.0,
                ),
                direction: Vec3::ZERO,
                color: Vec3::new(1.0, 0.8, 0.6),
                intensity: 8.0,
                range: Some(range),
                cone: None,
                shadows: Default::default(),
            })
            .collect();
        let mut refs = 0;
        for _ in 0..2 {
            refs = r
                .render(&asset, scene, &camera, &settings)
                .expect("frame")
                .stats
                .light_refs;
        }
        let (mut g, mut w) = (vec![], vec![]);
        for _ in 0..9 {
            let t = Instant::now();
            let f = r.render(&asset, scene, &camera, &settings).expect("frame");
            w.push(t.elapsed().as_secs_f64() * 1e3);
            g.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
        }
        let gm = median(g.clone());
        if n == 0 {
            base = gm;
        }
        println!(
            "| {n} | {refs} | {} | {} | {:.2} |",
            spread(&g, 1),
            spread(&w, 1),
            gm / base
        );
    }

    println!("\n10,000 cubes at 320x180, CPU time to build the draw list, record and submit:\n");
    println!("| case | draws | CPU ms per frame | CPU µs per object | GPU frame ms |");
    println!("|---|---:|---:|---:|---:|");
    for (label, distinct) in [("instanced (one mesh)", false), ("10,000 meshes", true)] {
        let asset = many(distinct);
        let scene = asset.main_scene().expect("a scene");
        let camera = CameraSetup::auto(&scene.world_aabb(&asset), 16.0 / 9.0);
        let settings = FrameSettings {
            width: 320,
            height: 180,
            read_hdr: false,
            ..Default::default()
        };
        let mut r =
            Renderer::new(&ctx, &Pc, &asset, scene, RendererOptions::default()).expect("renderer");
        let mut cpu = Vec::new();
        let mut gpu = Vec::new();
        let mut draws = 0;
        for _ in 0..7 {
            let f = r.render(&asset, scene, &camera, &settings).expect("frame");
            cpu.push(f.stats.cpu_ms);
            gpu.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
            draws = f.stats.draws;
        }
        let c = median(cpu);
        println!(
            "| {label} | {draws} | {c:.2} | {:.3} | {:.1} |",
            c * 1e3 / 10_000.0,
            median(gpu)
        );
    }
}
