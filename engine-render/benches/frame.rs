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

use engine_core::math::{Mat4, Vec3};
use engine_core::procedural::{cuboid, SceneBuilder};
use engine_core::scene::SceneAsset;
use engine_render::camera::CameraSetup;
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer, RendererOptions, Sky, SkyGradient};

#[path = "common/mod.rs"]
mod common;
use common::{material, median, peak_rss_mb, reference_scene, spread};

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
    let camera = common::reference_camera();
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

    // Lights and shadows on this scene: benches/shadows.rs.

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
