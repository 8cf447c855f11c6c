//! LOD groups, speed against error: `cargo bench -p engine-render --bench lod`. A field of 400
//! spheres (20 × 20, 3 m apart) on a ground, seen from one end at 640×360 (distances 12 to
//! 70 m): every sphere at full detail (64 × 32 segments, 4,032 triangles) against the same
//! spheres as LOD groups (levels of 64 × 32, 24 × 12 and 8 × 4 segments, thresholds 0.06,
//! 0.02 and 0: about 21 and 7 pixels tall at this size), steady, and mid cross-fade (the camera
//! moved 20 m back half a fade ago: every group that changed level draws both with the dither).
//! GPU ms of the frame (timestamps) and CPU ms, median [min–max] of 15 frames after 3 warm-up
//! frames, three invocations; triangles and draws of a frame; the error: mean and 99th
//! percentile FLIP of the LOD frame against the full-detail frame. Validation off; the device
//! the loader picks (lavapipe here).

use engine_core::math::{Mat4, Vec3};
use engine_core::procedural::{ground, uv_sphere, SceneBuilder};
use engine_core::scene::SceneAsset;
use engine_render::camera::CameraSetup;
use engine_render::post_fx::PostFxSettings;
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer};

#[path = "common/mod.rs"]
mod common;
use common::{material, spread};

const W: u32 = 640;
const H: u32 = 360;
const SEGMENTS: [(u32, u32); 3] = [(64, 32), (24, 12), (8, 4)];
const THRESHOLDS: [f32; 3] = [0.06, 0.02, 0.0];

fn field(lod: bool) -> SceneAsset {
    let mut b = SceneBuilder::new(if lod { "lod" } else { "full" });
    let grey = b.material(material(0.5, 0.5, 0.5, 0.0, 0.9));
    let gold = b.material(material(0.9, 0.7, 0.3, 1.0, 0.3));
    let g = b.mesh(ground(80.0), Some(grey));
    b.node(Some(g), Mat4::IDENTITY);
    let meshes: Vec<usize> = SEGMENTS
        .iter()
        .map(|&(s, r)| b.mesh(uv_sphere(0.6, s, r), Some(gold)))
        .collect();
    for i in 0..20 {
        for j in 0..20 {
            let at = Mat4::from_translation(Vec3::new(
                i as f32 * 3.0 - 28.5,
                0.6,
                j as f32 * 3.0 - 28.5,
            ));
            if lod {
                let levels: Vec<(usize, f32)> = meshes
                    .iter()
                    .zip(THRESHOLDS)
                    .map(|(&m, c)| (b.node(Some(m), at), c))
                    .collect();
                b.lod_group(&levels, 1.0, 1.0).expect("a valid group");
            } else {
                b.node(Some(meshes[0]), at);
            }
        }
    }
    b.build()
}

fn camera(z: f32) -> CameraSetup {
    let eye = Vec3::new(0.0, 6.0, z);
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(
            eye,
            Vec3::new(0.0, 0.0, z - 40.0),
            Vec3::Y,
        ),
        proj: CameraSetup::vulkan_perspective(0.8, W as f32 / H as f32, 0.1, 200.0),
        position: eye,
    }
}

struct Run {
    gpu: Vec<f64>,
    cpu: Vec<f64>,
    triangles: u64,
    draws: u32,
    rgb: Vec<u8>,
}

/// 18 frames at `time` (the first three discarded).
fn run(r: &mut Renderer<'_>, asset: &SceneAsset, cam: &CameraSetup, time: f32) -> Run {
    let settings = FrameSettings {
        width: W,
        height: H,
        read_hdr: false,
        time,
        ..Default::default()
    };
    let scene = asset.main_scene().expect("a scene");
    let mut out = Run {
        gpu: Vec::new(),
        cpu: Vec::new(),
        triangles: 0,
        draws: 0,
        rgb: Vec::new(),
    };
    for k in 0..18 {
        let f = r.render(asset, scene, cam, &settings).expect("frame");
        if k >= 3 {
            out.gpu.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
            out.cpu.push(f.stats.cpu_ms);
        }
        out.triangles = f.stats.triangles;
        out.draws = f.stats.draws;
        out.rgb = f.ldr.rgb();
    }
    out
}

/// Mean and 99th-percentile FLIP of `a` against `b` (W × H RGB8).
fn flip(a: &[u8], b: &[u8]) -> (f32, f32) {
    let error = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(W, H, b),
        nv_flip::FlipImageRgb8::with_data(W, H, a),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let mut pool = nv_flip::FlipPool::from_image(&error);
    (pool.mean(), pool.get_percentile(0.99, false))
}

fn main() {
    let ctx = GpuContext::new(&ContextOptions::default()).expect("a Vulkan device");
    println!("Device: {}\n", ctx.device_name);
    let full = field(false);
    let lod = field(true);
    let near = camera(40.0);
    let far = camera(60.0);
    println!(
        "| scene | invocation | frame, GPU ms | CPU ms | triangles | draws | FLIP mean / p99 vs full |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|");
    for inv in 1..=3 {
        let renderer = |asset: &SceneAsset| {
            let mut r = Renderer::new(
                &ctx,
                &Pc,
                asset,
                asset.main_scene().expect("a scene"),
                Default::default(),
            )
            .expect("renderer");
            r.set_post_fx(&PostFxSettings::none());
            r
        };
        let mut rf = renderer(&full);
        let reference = run(&mut rf, &full, &near, 0.0);
        let reference_far = run(&mut rf, &full, &far, 0.0);
        drop(rf);
        let mut rl = renderer(&lod);
        let steady = run(&mut rl, &lod, &near, 0.0);
        // Back 20 m at t = 10, then frames at t = 10.5: half-way through every fade.
        run(&mut rl, &lod, &far, 10.0);
        let fading = run(&mut rl, &lod, &far, 10.5);
        let settled = run(&mut rl, &lod, &far, 20.0);
        drop(rl);
        let row = |name: &str, r: &Run, against: Option<&Run>| {
            let err = against.map_or("—".to_string(), |a| {
                let (mean, p99) = flip(&r.rgb, &a.rgb);
                format!("{mean:.4} / {p99:.3}")
            });
            println!(
                "| {name} | {inv} | {} | {} | {} | {} | {err} |",
                spread(&r.gpu, 1),
                spread(&r.cpu, 2),
                r.triangles,
                r.draws
            );
        };
        row("full detail", &reference, None);
        row("LOD", &steady, Some(&reference));
        row("full detail, 20 m back", &reference_far, None);
        row("LOD, 20 m back, mid-fade", &fading, Some(&reference_far));
        row("LOD, 20 m back, settled", &settled, Some(&reference_far));
    }
}
