//! Baked light against real-time light, speed and error: `cargo bench -p game --bench baked`.
//! The Blender level (test-assets/blender: a sun, a point and a spot light, shadowed) at
//! 640×360 from its camera, four ways: every light real time and unbaked (the ambient SH
//! only); every light mixed with a lightmap, shadow mask and probes (real-time direct light and
//! shadows, baked bounced light), in the mask's Distance mode and in its Always mode (static
//! shadows from the mask, shadow maps drawing only what moves: nothing here); every light
//! baked (the lightmap and probes carry it all: no light, no shadow map at run time). Baked at 8 texels/m with 256 paths a texel, probes 1 m apart with
//! 256 directions. GPU ms of the frame (timestamps) and CPU ms, median [min–max] of 15 frames
//! after 3 warm-up frames, three invocations; the error: mean and 99th-percentile FLIP of the
//! fully baked frame and of Always mode against the mixed (Distance) one (the same bounced
//! light: what differs is the direct light, or the static shadows, at lightmap resolution
//! instead of per pixel). Level default
//! post effects (AgX, bloom, FXAA); validation off; the device the loader picks.

use std::path::Path;

use engine_bake::lightmap::{bake_with, Quality};
use engine_bake::scene::SceneOptions;
use engine_bake::TraceSettings;
use engine_core::math::Vec3;
use engine_core::scene::SceneAsset;
use engine_render::camera::CameraSetup;
use engine_render::post_fx::PostFxSettings;
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer};

const W: u32 = 640;
const H: u32 = 360;

fn level() -> SceneAsset {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../test-assets/blender/blender_level.gltf");
    engine_core::gltf::load_file(&path).expect("the Blender level")
}

/// The level with every light's `extras.mode` set to `mode` (and `extras.shadow_mask` to
/// `mask`), baked when not "realtime": lightmap, shadow mask, probes with occlusion.
fn prepared(mode: &str, mask: &str) -> (SceneAsset, f64) {
    let mut asset = level();
    for node in &mut asset.scenes[0].nodes {
        if node.light.is_some() {
            let mut extras = node.extras.clone().unwrap_or_else(|| serde_json::json!({}));
            extras["mode"] = mode.into();
            extras["shadow_mask"] = mask.into();
            node.extras = Some(extras);
        }
    }
    if mode == "realtime" {
        return (asset, 0.0);
    }
    let start = std::time::Instant::now();
    let scene = &asset.scenes[0];
    let exposure = PostFxSettings::from_scene(scene, None)
        .expect("settings")
        .light_exposure();
    let options = SceneOptions {
        sky: Vec3::splat(engine_render::DEFAULT_AMBIENT),
        display_to_physical: 1.0 / exposure,
    };
    let built = engine_bake::scene::from_scene_with(&asset, scene, &options).expect("bake scene");
    let geometry = engine_bake::scene::static_geometry(&asset, scene);
    let layout = engine_bake::uv::generate_grouped(
        &geometry.triangles,
        &geometry.group_of,
        &geometry.authored,
        8.0,
        2,
        4096,
    )
    .expect("layout");
    let quality = Quality {
        samples: 256,
        seed: 1,
        threads: 0,
        denoise: true,
    };
    let settings = TraceSettings::default();
    let map = bake_with(
        &built.scene,
        &built.triangles,
        &layout,
        quality,
        &settings,
        &|_, _| {},
    );
    let (lo, hi) = engine_bake::baked::bounds(&built.triangles);
    let spec = engine_bake::baked::probe_grid_spec(lo, hi, 1.0, 32_768).expect("a grid");
    let grid =
        engine_bake::ProbeGrid::bake(&built.scene, spec, 256, 1, 0, &settings).expect("probes");
    let lights = engine_bake::scene::mask_lights(&asset, scene);
    let shadow_mask = (!lights.is_empty()).then(|| {
        engine_bake::lightmap::bake_shadow_mask(&built.scene, &built.triangles, &layout, &lights)
    });
    let occlusion = engine_bake::baked::probe_occlusion(&built.scene, &grid, &lights);
    engine_bake::baked::attach(&mut asset, 0, &geometry, &layout, map.to_image()).expect("attach");
    if let Some(lm) = asset.scenes[0].lightmap.as_mut() {
        lm.shadow_mask = shadow_mask;
    }
    let occlusion = if lights.is_empty() {
        Vec::new()
    } else {
        occlusion
    };
    asset.scenes[0].probes = Some(engine_bake::baked::probes_of(&grid, &occlusion).0);
    (asset, start.elapsed().as_secs_f64())
}

struct Run {
    gpu: Vec<f64>,
    cpu: Vec<f64>,
    rgb: Vec<u8>,
    lights: u32,
    casters: u32,
    caster_draws: u32,
}

fn run(ctx: &GpuContext, asset: &SceneAsset) -> Run {
    let scene = asset.main_scene().expect("a scene");
    let mut r = Renderer::new(ctx, &Pc, asset, scene, Default::default()).expect("renderer");
    r.set_post_fx(&PostFxSettings::from_scene(scene, Some(0)).expect("settings"));
    let camera = CameraSetup::from_scene(asset, scene, 0, W as f32 / H as f32).expect("camera");
    let settings = FrameSettings {
        width: W,
        height: H,
        ..Default::default()
    };
    let mut out = Run {
        gpu: Vec::new(),
        cpu: Vec::new(),
        rgb: Vec::new(),
        lights: 0,
        casters: 0,
        caster_draws: 0,
    };
    for k in 0..18 {
        let f = r.render(asset, scene, &camera, &settings).expect("frame");
        if k >= 3 {
            out.gpu.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
            out.cpu.push(f.stats.cpu_ms);
        }
        out.rgb = f.ldr.rgb();
        out.lights = f.stats.directional_lights + f.stats.point_lights + f.stats.spot_lights;
        out.casters = f.stats.shadow_casters;
        if k == 0 {
            // The first frame draws every tile (later ones keep what did not change).
            out.caster_draws = f.stats.shadow_draws;
        }
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn spread(v: &[f64], digits: usize) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    format!("{:.d$} [{lo:.d$}–{hi:.d$}]", median(v.to_vec()), d = digits)
}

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
    let cases: Vec<(&str, SceneAsset, f64)> = [
        ("realtime", "realtime", "distance"),
        ("mixed", "mixed", "distance"),
        ("mixed, Always", "mixed", "always"),
        ("baked", "baked", "distance"),
    ]
    .into_iter()
    .map(|(name, m, mask)| {
        let (a, t) = prepared(m, mask);
        (name, a, t)
    })
    .collect();
    for (m, _, t) in &cases {
        if *t > 0.0 {
            println!("bake ({m} lights): lightmap and probes in {t:.1} s");
        }
    }
    println!();
    println!("| lights | invocation | frame, GPU ms | CPU ms | real-time lights | shadow casters | caster draws (first frame) | FLIP mean / p99 vs mixed |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for inv in 1..=3 {
        let runs: Vec<Run> = cases.iter().map(|(_, a, _)| run(&ctx, a)).collect();
        for ((m, _, _), r) in cases.iter().zip(&runs) {
            let err = if *m == "baked" || *m == "mixed, Always" {
                let (mean, p99) = flip(&r.rgb, &runs[1].rgb);
                format!("{mean:.4} / {p99:.3}")
            } else {
                "—".into()
            };
            println!(
                "| {m} | {inv} | {} | {} | {} | {} | {} | {err} |",
                spread(&r.gpu, 2),
                spread(&r.cpu, 2),
                r.lights,
                r.casters,
                r.caster_draws
            );
        }
    }
}
