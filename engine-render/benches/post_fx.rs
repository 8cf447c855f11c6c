//! The post-FX stack, speed against error: `cargo bench -p engine-render --bench post_fx`.
//!
//! 1. The design's §9 reference scene (54k triangles, ~450 objects) under a shadowed sun with
//!    the level defaults (scattering bloom, AgX through a LUT, FXAA medium), pc and switch, at
//!    640×360 and 1280×720: GPU ms per effect (timestamps summed over each effect's passes)
//!    and of the whole frame, and the frame without post effects; pc at 640×360 also with
//!    MSAA 4× (the resolve counts as a scene pass). Each set-up runs in its own
//!    process, twice; per process the median [min–max] of 9 frames after 2 warm-up frames
//!    (the LUT bake happens in the first frame only and is timed separately).
//! 2. LUT size against error: the LUT-graded image of an HDR colour chart (64×64, hues ×
//!    saturations × 13 stops) against the CPU reference (`post_fx::reference`) grading the
//!    same HDR values directly, mean and max CIEDE2000, for 16³, 32³ and 64³, with the bake's
//!    GPU ms (median of 7 re-bakes). Writes target/lut-error.svg.
//! 3. Bloom's level count against GPU ms on the reference frame at 640×360.
//!
//! Validation off; the device the loader picks (lavapipe here).

use engine_core::image::HdrImage;
use engine_core::math::{Mat4, Vec3};
use engine_render::camera::CameraSetup;
use engine_render::lighting::punctual::ShadowSettings;
use engine_render::post_fx::reference as cpu;
use engine_render::post_fx::{Bloom, FinalPass, GradingSettings, PostFxSettings, ToneMapping};
use engine_render::profile::{Pc, Profile, Switch};
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{Frame, FrameSettings, Renderer, RendererOptions, Sky};

#[path = "common/mod.rs"]
mod common;
use common::{reference_camera, reference_scene, spread};

const CASES: [&str; 5] = [
    "pc 640x360",
    "pc 640x360 msaa 4x",
    "pc 1280x720",
    "switch 640x360",
    "switch 1280x720",
];
const GROUPS: [&str; 4] = ["bloom", "final", "fxaa", "scene"];

/// The effect a pass belongs to (the scene's passes are "scene").
fn group(pass: &str) -> &'static str {
    if pass.starts_with("bloom") {
        "bloom"
    } else if pass.starts_with("lut bake") {
        "lut bake"
    } else if pass == "final" {
        "final"
    } else if pass == "fxaa" {
        "fxaa"
    } else {
        "scene"
    }
}

fn ms_of(f: &Frame, g: &str) -> f64 {
    f.stats
        .pass_gpu_ms
        .iter()
        .filter(|(p, _)| group(p) == g)
        .map(|(_, ms)| ms)
        .sum()
}

/// One set-up: prints `RESULT frame,.. | bloom,.. | final,.. | fxaa,.. | scene,.. | bake | bare,..`.
fn run_case(case: &str) {
    let ctx = GpuContext::new(&ContextOptions::default()).expect("a Vulkan device");
    let (profile, size): (&dyn Profile, (u32, u32)) = match case {
        "pc 640x360" | "pc 640x360 msaa 4x" => (&Pc, (640, 360)),
        "pc 1280x720" => (&Pc, (1280, 720)),
        "switch 640x360" => (&Switch, (640, 360)),
        _ => (&Switch, (1280, 720)),
    };
    let asset = reference_scene();
    let scene = asset.main_scene().expect("a scene");
    let mut camera = reference_camera();
    camera.proj = CameraSetup::vulkan_perspective(0.8, size.0 as f32 / size.1 as f32, 0.1, 200.0);
    let settings = FrameSettings {
        width: size.0,
        height: size.1,
        read_hdr: false,
        ..Default::default()
    };
    let options = RendererOptions {
        msaa: if case.ends_with("msaa 4x") { 4 } else { 1 },
        ..Default::default()
    };
    let mut r = Renderer::new(&ctx, profile, &asset, scene, options).expect("renderer");
    r.lighting.shadows[0] = ShadowSettings::default();
    r.set_post_fx(&PostFxSettings::level_default(false));
    let first = r.render(&asset, scene, &camera, &settings).expect("frame");
    let bake = ms_of(&first, "lut bake");
    for _ in 0..2 {
        r.render(&asset, scene, &camera, &settings).expect("frame");
    }
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); 1 + GROUPS.len()];
    for _ in 0..9 {
        let f = r.render(&asset, scene, &camera, &settings).expect("frame");
        columns[0].push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
        for (i, g) in GROUPS.iter().enumerate() {
            columns[i + 1].push(ms_of(&f, g));
        }
    }
    r.set_post_fx(&PostFxSettings::none());
    let mut bare = Vec::new();
    for k in 0..11 {
        let f = r.render(&asset, scene, &camera, &settings).expect("frame");
        if k >= 2 {
            bare.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
        }
    }
    let join = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let cols: Vec<String> = columns.iter().map(|c| join(c)).collect();
    println!("RESULT {} | {bake:.3} | {}", cols.join(" | "), join(&bare));
}

/// The chart of tests/post_fx.rs: hue along x, saturation bands, 13 stops up y.
fn chart() -> HdrImage {
    let mut pixels = Vec::new();
    for y in 0..64u32 {
        for x in 0..64u32 {
            let hue = x as f64 / 64.0;
            let sat = [0.0, 0.35, 0.7, 1.0][(x % 4) as usize];
            let v = 2f64.powf(-8.0 + 13.0 * y as f64 / 63.0);
            let c = cpu::hsv_to_rgb([hue, sat, v]);
            pixels.push([c[0] as f32, c[1] as f32, c[2] as f32, 1.0]);
        }
    }
    HdrImage {
        width: 64,
        height: 64,
        pixels,
    }
}

fn delta_e(f: &Frame, g: &GradingSettings, t: ToneMapping) -> (f64, f64) {
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    for (h, px) in f.hdr.pixels.iter().zip(f.ldr.pixels.chunks_exact(4)) {
        let c = cpu::tonemap(cpu::grade([h[0] as f64, h[1] as f64, h[2] as f64], g), t);
        let want = c.map(|v| (cpu::srgb_encode(v) * 255.0).round() as u8);
        let d = cpu::delta_e_srgb8([px[0], px[1], px[2]], want);
        sum += d;
        max = max.max(d);
    }
    (sum / f.hdr.pixels.len() as f64, max)
}

fn lut_table(ctx: &GpuContext) -> Vec<(String, u32, f64, f64, Vec<f64>)> {
    let input = chart();
    let camera = CameraSetup {
        view: Mat4::IDENTITY,
        proj: CameraSetup::vulkan_perspective(1.0, 1.0, 0.1, 10.0),
        position: Vec3::ZERO,
    };
    let settings = FrameSettings {
        width: 64,
        height: 64,
        sky: Some(Sky::Backdrop),
        read_hdr: true,
        ..Default::default()
    };
    let mut typical = GradingSettings::IDENTITY;
    typical.contrast = 20.0;
    typical.temperature = 15.0;
    typical.saturation = 10.0;
    typical.split_toning.shadows = [0.4, 0.45, 0.6];
    typical.split_toning.highlights = [0.6, 0.55, 0.45];
    let mut hue = typical;
    hue.hue_shift = 75.0;
    let mut rows = Vec::new();
    for (name, g) in [
        ("typical grade + ACES", typical),
        ("with a 75° hue shift", hue),
    ] {
        for n in [16u32, 32, 64] {
            let mut r = Renderer::empty(ctx, &Pc, RendererOptions::default()).expect("renderer");
            r.set_sky_texture(&input).expect("backdrop");
            let mut post = PostFxSettings::none();
            post.grading = g;
            post.tone_mapping = ToneMapping::Aces;
            r.set_post_fx(&post);
            r.post_fx()
                .get_mut::<FinalPass>("final")
                .expect("final")
                .lut_size = n;
            let f = r.render_world(&[], &camera, &settings).expect("frame");
            let (mean, max) = delta_e(&f, &g, ToneMapping::Aces);
            // Re-bakes: a setting nudged by nothing visible each frame.
            let mut bakes = Vec::new();
            for k in 0..7 {
                let mut p = post;
                p.grading.post_exposure = 1e-4 * (k + 1) as f32;
                r.set_post_fx(&p);
                r.post_fx()
                    .get_mut::<FinalPass>("final")
                    .expect("final")
                    .lut_size = n;
                let f = r.render_world(&[], &camera, &settings).expect("frame");
                bakes.push(ms_of(&f, "lut bake"));
            }
            rows.push((name.to_string(), n, mean, max, bakes));
        }
    }
    rows
}

fn svg(rows: &[(String, u32, f64, f64, Vec<f64>)]) -> String {
    let (w, h, m) = (520.0, 300.0, 50.0);
    let x_of = |n: u32| m + ((n as f64).log2() - 4.0) / 2.0 * (w - 2.0 * m);
    let y_max = rows.iter().map(|r| r.3).fold(1.0f64, f64::max).ceil();
    let y_of = |v: f64| h - m - v / y_max * (h - 2.0 * m);
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    s += &format!("<line x1=\"{m}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n<line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{}\" stroke=\"black\"/>\n", h - m, w - m, h - m, h - m);
    for n in [16u32, 32, 64] {
        s += &format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{n}³</text>\n",
            x_of(n),
            h - m + 16.0
        );
    }
    for k in 0..=y_max as u32 {
        s += &format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{k}</text>\n",
            m - 6.0,
            y_of(k as f64) + 4.0
        );
    }
    s += &format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">LUT size</text>\n",
        w / 2.0,
        h - 12.0
    );
    s += &format!("<text x=\"14\" y=\"{}\" transform=\"rotate(-90 14 {})\" text-anchor=\"middle\">CIEDE2000 (solid mean, dashed max)</text>\n", h / 2.0, h / 2.0);
    for (i, name) in ["typical grade + ACES", "with a 75° hue shift"]
        .iter()
        .enumerate()
    {
        let colour = ["#1f77b4", "#d62728"][i];
        let pts: Vec<_> = rows.iter().filter(|r| r.0 == *name).collect();
        for (dash, pick) in [("", 0), ("4 3", 1)] {
            let path: Vec<String> = pts
                .iter()
                .map(|r| {
                    format!(
                        "{:.1},{:.1}",
                        x_of(r.1),
                        y_of(if pick == 0 { r.2 } else { r.3 })
                    )
                })
                .collect();
            s += &format!("<polyline fill=\"none\" stroke=\"{colour}\" stroke-dasharray=\"{dash}\" points=\"{}\"/>\n", path.join(" "));
        }
        s += &format!(
            "<text x=\"{}\" y=\"{}\" fill=\"{colour}\">{name}</text>\n",
            w - m - 150.0,
            m + 14.0 * i as f64
        );
    }
    s + "</svg>\n"
}

/// Auto exposure's cost: the histogram pass over the reference frame (sun unshadowed, no
/// other effect) at two sizes.
fn histogram_table(ctx: &GpuContext) {
    println!("Auto exposure: the luminance histogram pass (compute, 16x16 groups) on the reference scene, pc, median [min–max] of 9 frames after 2 warm-up frames.\n");
    println!("| size | histogram GPU ms | frame GPU ms | frame without auto exposure |");
    println!("|---|---:|---:|---:|");
    let asset = reference_scene();
    let scene = asset.main_scene().expect("a scene");
    for (w, h) in [(640u32, 360u32), (1280, 720)] {
        let mut camera = reference_camera();
        camera.proj = CameraSetup::vulkan_perspective(0.8, w as f32 / h as f32, 0.1, 200.0);
        let settings = FrameSettings {
            width: w,
            height: h,
            read_hdr: false,
            ..Default::default()
        };
        let mut r =
            Renderer::new(ctx, &Pc, &asset, scene, RendererOptions::default()).expect("renderer");
        r.exposure_dt = Some(1.0 / 30.0);
        let measure = |r: &mut Renderer<'_>| {
            let (mut hist, mut frame) = (Vec::new(), Vec::new());
            for k in 0..11 {
                let f = r.render(&asset, scene, &camera, &settings).expect("frame");
                if k >= 2 {
                    hist.push(
                        f.stats
                            .pass_gpu_ms
                            .iter()
                            .filter(|(p, _)| *p == "luminance histogram")
                            .map(|(_, ms)| ms)
                            .sum::<f64>(),
                    );
                    frame.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
                }
            }
            (hist, frame)
        };
        let (_, bare) = measure(&mut r);
        let mut post = PostFxSettings::none();
        post.exposure.auto = Some(Default::default());
        r.set_post_fx(&post);
        let (hist, frame) = measure(&mut r);
        println!(
            "| {w}x{h} | {} | {} | {} |",
            spread(&hist, 2),
            spread(&frame, 1),
            spread(&bare, 1)
        );
    }
}

fn main() {
    if let Ok(case) = std::env::var("ALONE_POST_FX_CASE") {
        run_case(&case);
        return;
    }
    let ctx = GpuContext::new(&ContextOptions::default()).expect("a Vulkan device");
    println!("Device: {}\n", ctx.device_name);
    let only = std::env::var("ALONE_POST_FX_ONLY").ok();
    if only.as_deref() == Some("histogram") {
        histogram_table(&ctx);
        return;
    }
    println!("Reference scene, shadowed sun, level-default post FX (scattering bloom, AgX LUT, FXAA medium); two processes per set-up, each the median [min–max] of 9 frames after 2 warm-up frames; GPU ms from timestamps.\n");
    println!("| set-up | frame | bloom | final (LUT) | FXAA | scene passes | LUT bake (first frame) | frame without post FX |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for case in CASES {
        for _ in 0..2 {
            let line = match common::case_in_process("ALONE_POST_FX_CASE", case) {
                Ok(l) => l,
                Err(e) => {
                    println!("| {case} | failed: {e} |");
                    continue;
                }
            };
            let parts: Vec<Vec<f64>> = line
                .split(" | ")
                .map(|p| p.split(',').filter_map(|v| v.parse().ok()).collect())
                .collect();
            println!(
                "| {case} | {} | {} | {} | {} | {} | {:.2} | {} |",
                spread(&parts[0], 1),
                spread(&parts[1], 2),
                spread(&parts[2], 2),
                spread(&parts[3], 2),
                spread(&parts[4], 1),
                parts[5][0],
                spread(&parts[6], 1),
            );
        }
    }
    println!("\nLUT size against error: a 64x64 HDR chart graded through the LUT vs the CPU reference on the same HDR values (CIEDE2000 of the 8-bit outputs; 8-bit rounding alone is ~0.2 mean); bake GPU ms median [min–max] of 7 re-bakes.\n");
    println!("| grading | LUT | mean ΔE2000 | max ΔE2000 | bake GPU ms |");
    println!("|---|---:|---:|---:|---:|");
    let rows = lut_table(&ctx);
    for (name, n, mean, max, bakes) in &rows {
        println!(
            "| {name} | {n}³ | {mean:.3} | {max:.2} | {} |",
            spread(bakes, 3)
        );
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/lut-error.svg");
    if std::fs::write(&path, svg(&rows)).is_ok() {
        println!("\n(plot: {})", path.display());
    }
    println!("\nBloom levels against GPU ms (reference scene, 640x360, pc, scattering bloom only): median [min–max] of 9 frames after 2 warm-up frames, bloom passes summed.\n");
    println!("| levels | bloom GPU ms | frame GPU ms |");
    println!("|---:|---:|---:|");
    let asset = reference_scene();
    let scene = asset.main_scene().expect("a scene");
    let camera = reference_camera();
    let settings = FrameSettings {
        width: 640,
        height: 360,
        read_hdr: false,
        ..Default::default()
    };
    for levels in 2..=6u32 {
        let mut r =
            Renderer::new(&ctx, &Pc, &asset, scene, RendererOptions::default()).expect("renderer");
        let mut post = PostFxSettings::none();
        post.bloom = engine_render::post_fx::BloomSettings::modest();
        r.set_post_fx(&post);
        r.post_fx().get_mut::<Bloom>("bloom").expect("bloom").levels = levels;
        let (mut bloom, mut frame) = (Vec::new(), Vec::new());
        for k in 0..11 {
            let f = r.render(&asset, scene, &camera, &settings).expect("frame");
            if k >= 2 {
                bloom.push(ms_of(&f, "bloom"));
                frame.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
            }
        }
        println!(
            "| {levels} | {} | {} |",
            spread(&bloom, 2),
            spread(&frame, 1)
        );
    }
}
