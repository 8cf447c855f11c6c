//! Lights and shadows, speed against error: `cargo bench -p engine-render --bench shadows`.
//!
//! 1. The design's §9 reference scene at 640×360, pc profile (1024² cascade tiles, 5 × 5
//!    tent, 512² units): the sun without shadows; the sun with four cascades; that and 9
//!    point lights, unshadowed and shadowed (54 units asked of the 16); 64 point lights
//!    without shadows, from the reference camera and from a low one along the grid (what the
//!    clusters' depth slices are for); and the two shadowed sun set-ups on the switch profile
//!    (512² tiles, two cascades, 3 × 3 tent, 256² units). Each set-up runs in a process of its
//!    own (so that its peak memory is its own), twice: first-frame time (renderer creation to the first frame's
//!    pixels), GPU frame ms (timestamps) as the median of 9 frames after 2 warm-up frames
//!    (the scene is static, so after the first frame the shadow tiles are reused: the
//!    steady-state cost), the same with every tile drawn each frame (a moving camera or
//!    caster), and the process's peak memory.
//! 2. The error: a box on a plane under the sun, every ground pixel's lit/shadowed state
//!    against a CPU ray cast through the same box (a pixel is shadowed when its shadow term
//!    is below one half), for tent widths 2, 3, 5, 7 and tile sizes 256 to 2048, against the
//!    GPU ms of the frame and of the shadow pass (tiles drawn every frame). Also writes the
//!    table as an SVG plot to target/shadow-error.svg.
//!
//! Validation off; the device the loader picks (lavapipe here).

use std::time::Instant;

use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, SceneBuilder};
use engine_core::scene::Material;
use engine_render::camera::CameraSetup;
use engine_render::lighting::punctual::{PunctualLight, ShadowSettings};
use engine_render::profile::{Pc, Profile, RenderConfig, ShadowConfig};
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer, RendererOptions};

#[path = "common/mod.rs"]
mod common;
use common::{median, peak_rss_mb, reference_camera, reference_scene, spread};

const CASES: [&str; 8] = [
    "sun",
    "sun+cascades",
    "sun+cascades+9 points",
    "sun+cascades+9 shadowed points",
    "64 points",
    "sun+cascades (switch)",
    "sun+cascades+9 shadowed points (switch)",
    "64 points (low camera)",
];

/// One set-up in this process: prints `RESULT first_ms steady... | redraw... | peak_mb`.
fn run_case(case: &str) {
    let ctx = GpuContext::new(&ContextOptions::default()).expect("a Vulkan device");
    let asset = reference_scene();
    let scene = asset.main_scene().expect("a scene");
    let settings = FrameSettings {
        width: 640,
        height: 360,
        read_hdr: false,
        ..Default::default()
    };
    let mut camera = reference_camera();
    if case.contains("(low camera)") {
        // Along the grid, 1.5 m up: lights at every depth share the screen's tiles.
        let eye = Vec3::new(0.0, 1.5, 18.0);
        camera.view = engine_core::math::camera::rh::view::look_at_mat4(
            eye,
            Vec3::new(0.0, 1.0, -15.0),
            Vec3::Y,
        );
        camera.position = eye;
    }
    let t = Instant::now();
    let profile: &dyn Profile = if case.ends_with("(switch)") {
        &engine_render::profile::Switch
    } else {
        &Pc
    };
    let mut r =
        Renderer::new(&ctx, profile, &asset, scene, RendererOptions::default()).expect("renderer");
    let shadowed_sun = case.contains("cascades");
    r.lighting.shadows[0] = if shadowed_sun {
        ShadowSettings::default()
    } else {
        ShadowSettings::none()
    };
    let (n, range, shadows) = match case
        .trim_end_matches(" (switch)")
        .trim_end_matches(" (low camera)")
    {
        "sun+cascades+9 shadowed points" => (9, 6.0, ShadowSettings::default()),
        "sun+cascades+9 points" => (9, 6.0, ShadowSettings::none()),
        "64 points" => (64, 4.0, ShadowSettings::none()),
        _ => (0, 0.0, ShadowSettings::none()),
    };
    let side = (n as f32).sqrt().ceil().max(1.0) as usize;
    r.lights = (0..n)
        .map(|k| PunctualLight {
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
            shadows,
            mask: None,
        })
        .collect();
    let first = r.render(&asset, scene, &camera, &settings).expect("frame");
    let first_ms = t.elapsed().as_secs_f64() * 1e3;
    for _ in 0..2 {
        r.render(&asset, scene, &camera, &settings).expect("frame");
    }
    let mut steady = Vec::new();
    for _ in 0..9 {
        let f = r.render(&asset, scene, &camera, &settings).expect("frame");
        steady.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
    }
    // Every tile drawn each frame: a camera moving by a hair (the cascades move with it; the
    // point lights' units stay, so move their casters' scene a hair too).
    let mut redraw = Vec::new();
    let mut moved = scene.clone();
    for k in 0..11 {
        let dx = 1e-3 * (k + 1) as f32;
        for node in moved.nodes.iter_mut().skip(1) {
            node.world = Mat4::from_translation(Vec3::new(dx, 0.0, 0.0)) * node.world;
        }
        let mut cam = camera;
        cam.position.x += dx * 50.0;
        cam.view = engine_core::math::camera::rh::view::look_at_mat4(
            cam.position,
            Vec3::new(dx * 50.0, 0.0, 0.0),
            Vec3::Y,
        );
        let f = r.render(&asset, &moved, &cam, &settings).expect("frame");
        if k >= 2 {
            redraw.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
        }
    }
    let s = &first.stats;
    println!(
        "RESULT {first_ms:.1} {} {} | {} | {:.0} | {} {} {} {}",
        steady
            .iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(","),
        s.shadow_units_used,
        redraw
            .iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(","),
        peak_rss_mb().unwrap_or(f64::NAN),
        s.shadow_units_asked,
        s.cascades,
        s.light_refs,
        s.shadow_atlas_bytes,
    );
}

/// A profile with the pc configuration but another shadow filter and tile size.
struct Variant(RenderConfig);

impl Profile for Variant {
    fn name(&self) -> &'static str {
        "bench variant"
    }
    fn config(&self) -> RenderConfig {
        self.0.clone()
    }
}

fn ray_box(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> bool {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        let (o, d, lo, hi) = (o[a] as f64, d[a] as f64, lo[a] as f64, hi[a] as f64);
        if d.abs() < 1e-12 {
            if o < lo || o > hi {
                return false;
            }
            continue;
        }
        let (a0, a1) = ((lo - o) / d, (hi - o) / d);
        t0 = t0.max(a0.min(a1));
        t1 = t1.min(a0.max(a1));
    }
    t1 >= t0
}

/// The error table: (pcf, tile, mismatched %, mean |term − truth|, frame ms, shadow pass ms).
fn error_table(ctx: &GpuContext) -> Vec<(u32, u32, f64, f64, f64, f64)> {
    let mut b = SceneBuilder::new("box on plane");
    let m = b.material(Material {
        base_color: Vec4::new(0.8, 0.8, 0.8, 1.0),
        roughness: 1.0,
        ..Default::default()
    });
    let g = b.mesh(ground(20.0), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    let c = b.mesh(cuboid(Vec3::splat(0.5)), Some(m));
    b.node(Some(c), Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0)));
    let asset = b.build();
    let scene = asset.main_scene().expect("scene");
    let (lo, hi) = (Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5));
    let sun = Vec3::new(0.6, -1.0, 0.25).normalize();
    let eye = Vec3::new(2.6, 2.4, 2.8);
    let camera = CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(
            eye,
            Vec3::new(0.6, 0.0, 0.2),
            Vec3::Y,
        ),
        proj: CameraSetup::vulkan_perspective(0.8, 1.0, 0.1, 100.0),
        position: eye,
    };
    let (w, h) = (256u32, 256u32);
    let inv = (camera.proj * camera.view).inverse();
    // Each pixel's ground point (None: the box or beyond) and the truth there.
    let truth: Vec<Option<bool>> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let nx = (x as f32 + 0.5) / w as f32 * 2.0 - 1.0;
            let ny = (y as f32 + 0.5) / h as f32 * 2.0 - 1.0;
            let a = inv * Vec4::new(nx, ny, 0.0, 1.0);
            let e = inv * Vec4::new(nx, ny, 1.0, 1.0);
            let (o, e) = (a.truncate() / a.w, e.truncate() / e.w);
            let d = (e - o).normalize();
            let t = -o.y / d.y;
            let p = o + d * t;
            let ground_hit = t > 0.0 && p.x.abs() < 9.5 && p.z.abs() < 9.5;
            // Seen past the box: not a ground pixel.
            let blocked = {
                let q = o;
                let mut tt = 0.0;
                let mut hit = false;
                while tt < t {
                    let r = q + d * tt;
                    if r.cmpge(lo).all() && r.cmple(hi).all() {
                        hit = true;
                        break;
                    }
                    tt += 0.005;
                }
                hit
            };
            (ground_hit && !blocked).then(|| ray_box(p - sun * 1e-4, -sun, lo, hi))
        })
        .collect();
    let settings = FrameSettings {
        width: w,
        height: h,
        background: [0.0; 3],
        ..Default::default()
    };
    let mut out = Vec::new();
    for tile in [256u32, 512, 1024, 2048] {
        for pcf in [2u32, 3, 5, 7] {
            let profile = Variant(RenderConfig {
                shadows: ShadowConfig {
                    directional_tile: tile,
                    pcf,
                    ..Pc.config().shadows
                },
                ..Pc.config()
            });
            let mut r = Renderer::new(ctx, &profile, &asset, scene, RendererOptions::default())
                .expect("renderer");
            r.lighting.sun = Some(engine_render::brdf::DirectionalLight {
                direction: sun,
                color: Vec3::ONE,
                intensity: 3.0,
            });
            r.lighting.ambient = engine_render::brdf::AmbientSh::constant(Vec3::ZERO);
            r.lighting.shadows[0] = ShadowSettings::none();
            let off = r.render(&asset, scene, &camera, &settings).expect("frame");
            r.lighting.shadows[0] = ShadowSettings::default();
            let on = r.render(&asset, scene, &camera, &settings).expect("frame");
            let (mut wrong, mut n, mut abs) = (0u32, 0u32, 0.0f64);
            for (i, t) in truth.iter().enumerate() {
                let Some(t) = *t else { continue };
                let luma = |p: [f32; 4]| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
                let (a, b) = (luma(on.hdr.pixels[i]), luma(off.hdr.pixels[i]));
                if b < 1e-3 {
                    continue;
                }
                let term = (a / b).clamp(0.0, 1.0) as f64;
                n += 1;
                wrong += ((term < 0.5) != t) as u32;
                abs += (term - if t { 0.0 } else { 1.0 }).abs();
            }
            // Timing with every tile drawn: move the camera by 5 cm (several texels of every
            // cascade) each frame.
            let (mut frame, mut pass) = (Vec::new(), Vec::new());
            for k in 0..9 {
                let mut cam = camera;
                cam.position.x += 0.05 * (k + 1) as f32;
                cam.view = engine_core::math::camera::rh::view::look_at_mat4(
                    cam.position,
                    Vec3::new(0.6, 0.0, 0.2),
                    Vec3::Y,
                );
                let f = r.render(&asset, scene, &cam, &settings).expect("frame");
                if k >= 2 {
                    frame.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
                    let p = f.stats.pass_gpu_ms.iter().find(|(n, _)| *n == "shadows");
                    pass.push(p.map_or(0.0, |p| p.1));
                }
            }
            out.push((
                pcf,
                tile,
                100.0 * wrong as f64 / n as f64,
                abs / n as f64,
                median(frame),
                median(pass),
            ));
        }
    }
    out
}

/// The error table as an SVG scatter plot: x frame ms, y mismatched %, one colour per PCF.
fn svg(rows: &[(u32, u32, f64, f64, f64, f64)]) -> String {
    let (w, h, m) = (640.0, 400.0, 60.0);
    let xmax = rows.iter().map(|r| r.4).fold(0.0, f64::max) * 1.1;
    let ymax = rows.iter().map(|r| r.2).fold(0.0, f64::max) * 1.1;
    let x = |v: f64| m + v / xmax * (w - 2.0 * m);
    let y = |v: f64| h - m - v / ymax * (h - 2.0 * m);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    s += &format!(
        "<line x1=\"{m}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/><line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{}\" stroke=\"black\"/>\n",
        h - m, w - m, h - m, h - m
    );
    s += &format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">GPU frame ms (256×256, lavapipe)</text>\n",
        w / 2.0,
        h - 20.0
    );
    s += &format!("<text x=\"15\" y=\"{}\" transform=\"rotate(-90 15 {})\" text-anchor=\"middle\">mismatched ground pixels %</text>\n", h / 2.0, h / 2.0);
    for k in 0..=4 {
        let v = xmax * k as f64 / 4.0;
        s += &format!(
            "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{v:.0}</text>\n",
            x(v),
            h - m + 15.0
        );
        let u = ymax * k as f64 / 4.0;
        s += &format!(
            "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{u:.2}</text>\n",
            m - 5.0,
            y(u) + 4.0
        );
    }
    let colour = |pcf: u32| match pcf {
        2 => "#d62728",
        3 => "#ff7f0e",
        5 => "#2ca02c",
        _ => "#1f77b4",
    };
    for r in rows {
        s += &format!(
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"4\" fill=\"{}\"/><text x=\"{:.1}\" y=\"{:.1}\">{}</text>\n",
            x(r.4),
            y(r.2),
            colour(r.0),
            x(r.4) + 6.0,
            y(r.2) - 4.0,
            r.1
        );
    }
    for (i, pcf) in [2, 3, 5, 7].iter().enumerate() {
        s += &format!(
            "<circle cx=\"{}\" cy=\"{}\" r=\"4\" fill=\"{}\"/><text x=\"{}\" y=\"{}\">PCF {pcf}×{pcf} (labels: tile texels)</text>\n",
            w - 230.0,
            m + 16.0 * i as f64,
            colour(*pcf),
            w - 222.0,
            m + 16.0 * i as f64 + 4.0
        );
    }
    s + "</svg>\n"
}

fn main() {
    if let Ok(case) = std::env::var("ALONE_SHADOW_CASE") {
        run_case(&case);
        return;
    }
    let ctx = GpuContext::new(&ContextOptions::default()).expect("a Vulkan device");
    println!("Device: {}\n", ctx.device_name);
    println!("Reference scene at 640x360, pc profile unless marked; per set-up two processes (invocations), each: GPU frame ms as median [min–max] of 9 frames after 2 warm-up frames.\n");
    println!("| set-up | cascades | units used / asked | light-object pairs | first frame ms | GPU frame ms, tiles reused | × sun | GPU frame ms, every tile drawn | × sun | peak memory MB | shadow atlases MB |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut base = (f64::NAN, f64::NAN);
    for case in CASES {
        for _ in 0..2 {
            let line = match common::case_in_process("ALONE_SHADOW_CASE", case) {
                Ok(l) => l,
                Err(e) => {
                    println!("| {case} | failed: {e} |");
                    continue;
                }
            };
            let parts: Vec<&str> = line.split(" | ").collect();
            let head: Vec<&str> = parts[0].split(' ').collect();
            let first: f64 = head[0].parse().unwrap_or(f64::NAN);
            let steady: Vec<f64> = head[1].split(',').filter_map(|v| v.parse().ok()).collect();
            let used = head[2];
            let redraw: Vec<f64> = parts[1].split(',').filter_map(|v| v.parse().ok()).collect();
            let peak = parts[2];
            let tail: Vec<&str> = parts[3].split(' ').collect();
            let (asked, cascades, refs, atlas) = (tail[0], tail[1], tail[2], tail[3]);
            let (ms, rd) = (median(steady.clone()), median(redraw.clone()));
            if case == "sun" && base.0.is_nan() {
                base = (ms, rd);
            }
            let atlas_mb = atlas.parse::<f64>().unwrap_or(f64::NAN) / (1 << 20) as f64;
            println!(
                "| {case} | {cascades} | {used} / {asked} | {refs} | {first:.0} | {} | {:.2} | {} | {:.2} | {peak} | {atlas_mb:.0} |",
                spread(&steady, 1),
                ms / base.0,
                spread(&redraw, 1),
                rd / base.1,
            );
        }
    }
    println!("\nShadow error against cost: a box on a plane under the sun at 256x256, every ground pixel against a CPU ray cast (shadowed when the term is below 1/2); GPU ms are medians of 7 frames with every tile drawn.\n");
    println!("| tile texels | PCF | mismatched ground pixels % | mean abs. error of the term | GPU frame ms | shadow pass ms |");
    println!("|---:|---:|---:|---:|---:|---:|");
    let rows = error_table(&ctx);
    for r in &rows {
        println!(
            "| {} | {}×{} | {:.3} | {:.4} | {:.1} | {:.2} |",
            r.1, r.0, r.0, r.2, r.3, r.4, r.5
        );
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/shadow-error.svg");
    if std::fs::write(&path, svg(&rows)).is_ok() {
        println!("\nPlot: {}", path.display());
    }
}
