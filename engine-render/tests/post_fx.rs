//! The post-FX stack on lavapipe with validation: exact HDR inputs (a screen-space backdrop of
//! the test's own image) through the LUT (every grading operation and tone curve against the
//! CPU reference of `post_fx::reference`, ΔE2000), bloom (symmetry, energy, fireflies, the
//! threshold formula), FXAA (against a supersampled coverage reference), what inactive
//! effects cost (nothing), and the LUT re-baked only when its settings change.

mod common;

use engine_core::image::{linear_to_srgb, srgb_to_linear, HdrImage};
use engine_core::math::{Mat4, Vec3};
use engine_render::camera::CameraSetup;
use engine_render::post_fx::reference as cpu;
use engine_render::post_fx::{
    Bloom, BloomMode, BloomSettings, FxaaQuality, GradingSettings, PostFxSettings, ToneMapping,
};
use engine_render::profile::{Pc, Profile, Switch};
use engine_render::vk::GpuContext;
use engine_render::{Frame, FrameSettings, Renderer, RendererOptions, Sky};

fn camera() -> CameraSetup {
    CameraSetup {
        view: Mat4::IDENTITY,
        proj: CameraSetup::vulkan_perspective(1.0, 1.0, 0.1, 10.0),
        position: Vec3::ZERO,
    }
}

/// Renders `input` as the whole frame through the post stack configured by `post`.
fn renderer<'a>(ctx: &'a GpuContext, profile: &'a dyn Profile, input: &HdrImage) -> Renderer<'a> {
    let mut r = Renderer::empty(ctx, profile, RendererOptions::default()).unwrap();
    r.set_sky_texture(input).unwrap();
    r
}

fn frame(r: &mut Renderer<'_>, input: &HdrImage) -> Frame {
    r.render_world(
        &[],
        &camera(),
        &FrameSettings {
            width: input.width,
            height: input.height,
            sky: Some(Sky::Backdrop),
            read_hdr: true,
            ..Default::default()
        },
    )
    .unwrap()
}

fn run(ctx: &GpuContext, profile: &dyn Profile, post: &PostFxSettings, input: &HdrImage) -> Frame {
    let mut r = renderer(ctx, profile, input);
    r.set_post_fx(post);
    frame(&mut r, input)
}

/// f16 as the backdrop stores it.
fn f16(v: f32) -> f32 {
    half::f16::from_f32(v).to_f32()
}

fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 3]) -> HdrImage {
    let mut pixels = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let c = f(x, y);
            pixels.push([c[0], c[1], c[2], 1.0]);
        }
    }
    HdrImage {
        width: w,
        height: h,
        pixels,
    }
}

/// A chart of HDR colours: hue along x, saturation in bands, luminance from 2^-8 to 2^5 up y.
fn chart() -> HdrImage {
    image(64, 64, |x, y| {
        let hue = x as f64 / 64.0;
        let sat = [0.0, 0.35, 0.7, 1.0][(x % 4) as usize];
        let v = 2f64.powf(-8.0 + 13.0 * y as f64 / 63.0);
        cpu::hsv_to_rgb([hue, sat, v]).map(|c| c as f32)
    })
}

/// The frame's passes after the scene's (the opaque pass clears, the sky is the input).
fn post_passes(f: &Frame) -> Vec<&'static str> {
    f.stats
        .passes
        .iter()
        .copied()
        .filter(|p| !matches!(*p, "opaque" | "sky"))
        .collect()
}

fn rgb8(px: &[u8]) -> [u8; 3] {
    [px[0], px[1], px[2]]
}

/// Mean and max ΔE2000 of the frame's output against `reference` applied to the HDR the
/// final pass read.
fn delta_e(frame: &Frame, reference: impl Fn(cpu::Rgb) -> cpu::Rgb) -> (f64, f64) {
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    for (h, px) in frame
        .hdr
        .pixels
        .iter()
        .zip(frame.ldr.pixels.chunks_exact(4))
    {
        let c = reference([h[0] as f64, h[1] as f64, h[2] as f64]);
        let want = c.map(|v| (cpu::srgb_encode(v.clamp(0.0, 1.0)) * 255.0).round() as u8);
        let d = cpu::delta_e_srgb8(rgb8(px), want);
        if d > 4.0 && std::env::var_os("POST_FX_DEBUG").is_some() {
            println!("{h:?} -> {:?} vs {want:?} ({d})", rgb8(px));
        }
        sum += d;
        max = max.max(d);
    }
    (sum / frame.hdr.pixels.len() as f64, max)
}

#[test]
fn without_effects_the_frame_is_exposure_clamp_and_encode() {
    common::validated(|ctx| {
        let input = chart();
        let f = run(ctx, &Pc, &PostFxSettings::none(), &input);
        for (h, px) in f.hdr.pixels.iter().zip(f.ldr.pixels.chunks_exact(4)) {
            for c in 0..3 {
                let want = linear_to_srgb(h[c].clamp(0.0, 1.0)) * 255.0;
                assert!((px[c] as f32 - want).abs() <= 1.0, "{h:?}: {px:?}");
            }
        }
        // The backdrop is the input, texel for texel (f16).
        for (h, i) in f.hdr.pixels.iter().zip(&input.pixels) {
            assert_eq!(h[0], f16(i[0]));
        }
        // Only the bare final pass: no LUT, no bloom, no FXAA, nothing kept.
        assert_eq!(post_passes(&f), ["final"]);
        assert!(f.stats.post_persistent.is_empty());
        assert_eq!(f.stats.post_persistent_bytes, 0);
        // Two pipelines: the backdrop and the bare final pass (none for bloom, LUT or FXAA).
        assert_eq!(f.stats.pipelines, 2);
    });
}

#[test]
fn every_grading_operation_and_tone_curve_matches_the_cpu_reference() {
    common::validated(|ctx| {
        let input = chart();
        let id = GradingSettings::IDENTITY;
        let mut cases: Vec<(String, GradingSettings, ToneMapping)> = Vec::new();
        let mut add = |name: &str, f: &dyn Fn(&mut GradingSettings)| {
            let mut g = id;
            f(&mut g);
            cases.push((name.to_string(), g, ToneMapping::Aces));
        };
        add("post exposure", &|g| g.post_exposure = 1.5);
        add("white balance", &|g| {
            g.temperature = 40.0;
            g.tint = -25.0
        });
        add("contrast", &|g| g.contrast = 45.0);
        add("colour filter", &|g| g.color_filter = [1.0, 0.6, 0.3]);
        add("split toning", &|g| {
            g.split_toning.shadows = [0.3, 0.45, 0.7];
            g.split_toning.highlights = [0.8, 0.6, 0.3];
            g.split_toning.balance = 20.0;
        });
        add("channel mixer", &|g| {
            g.channel_mixer = [[0.8, 0.3, -0.1], [0.1, 0.9, 0.0], [0.2, -0.2, 1.1]]
        });
        add("shadows midtones highlights", &|g| {
            g.smh.shadows = [0.6, 0.8, 1.3];
            g.smh.midtones = [1.1, 1.0, 0.9];
            g.smh.highlights = [1.2, 1.1, 0.7];
        });
        add("hue shift", &|g| g.hue_shift = 75.0);
        add("saturation", &|g| g.saturation = -60.0);
        for t in ToneMapping::ALL {
            cases.push((format!("tone curve {}", t.name()), id, t));
        }
        let mut r = renderer(ctx, &Pc, &input);
        let mut report = String::new();
        let mut failures = Vec::new();
        for (name, g, t) in &cases {
            let mut post = PostFxSettings::none();
            post.grading = *g;
            post.tone_mapping = *t;
            r.set_post_fx(&post);
            if let Some(n) = std::env::var("POST_FX_LUT")
                .ok()
                .and_then(|v| v.parse().ok())
            {
                r.post_fx()
                    .get_mut::<engine_render::post_fx::FinalPass>("final")
                    .unwrap()
                    .lut_size = n;
            }
            let f = frame(&mut r, &input);
            let baked = f.stats.passes.contains(&"lut bake");
            assert_eq!(baked, post.needs_lut(), "{name}: {:?}", f.stats.passes);
            let (mean, max) = delta_e(&f, |c| cpu::tonemap(cpu::grade(c, g), *t));
            report += &format!("{name}: mean ΔE2000 {mean:.3}, max {max:.2}\n");
            // Hue rotation is piecewise linear in RGB with kinks where the channels' order
            // changes: trilinear interpolation across a kink misses saturated colours by up to
            // ~9 ΔE at 32³ (~5 at 64³); every other operation stays within 2.
            let max_allowed = if name == "hue shift" { 12.0 } else { 2.5 };
            if mean > 0.6 || max > max_allowed {
                failures.push(name.clone());
            }
        }
        println!("{report}");
        assert!(
            failures.is_empty(),
            "{failures:?} over the bound:\n{report}"
        );
        drop(r);
    });
}

#[test]
fn the_lut_is_baked_only_when_its_settings_change_and_freed_when_unused() {
    common::validated(|ctx| {
        let input = chart();
        let mut r = renderer(ctx, &Pc, &input);
        let mut post = PostFxSettings::none();
        post.tone_mapping = ToneMapping::Agx;
        r.set_post_fx(&post);
        let first = frame(&mut r, &input);
        assert_eq!(
            post_passes(&first),
            ["lut bake (linear)", "lut bake", "final"]
        );
        // 32³ RGBA16F on pc.
        assert_eq!(first.stats.post_persistent, ["colour grading lut"]);
        assert_eq!(first.stats.post_persistent_bytes, 32 * 32 * 32 * 8);
        let again = frame(&mut r, &input);
        assert_eq!(post_passes(&again), ["final"]);
        assert_eq!(again.ldr.pixels, first.ldr.pixels);
        post.grading.saturation = 20.0;
        r.set_post_fx(&post);
        assert!(frame(&mut r, &input).stats.passes.contains(&"lut bake"));
        assert_eq!(post_passes(&frame(&mut r, &input)), ["final"]);
        // Back to no tone curve: the LUT goes unused and is freed a few frames later.
        r.set_post_fx(&PostFxSettings::none());
        let mut last = frame(&mut r, &input);
        for _ in 0..4 {
            last = frame(&mut r, &input);
        }
        assert!(last.stats.post_persistent.is_empty());
        assert_eq!(last.stats.post_persistent_bytes, 0);
        // switch: a 16³ LUT.
        let mut s = renderer(ctx, &Switch, &input);
        s.set_post_fx(&post);
        let f = frame(&mut s, &input);
        assert_eq!(f.stats.post_persistent_bytes, 16 * 16 * 16 * 8);
        drop((r, s));
    });
}

fn bloom_only(settings: BloomSettings) -> PostFxSettings {
    PostFxSettings {
        bloom: settings,
        ..PostFxSettings::none()
    }
}

fn additive(threshold: f32, knee: f32) -> BloomSettings {
    BloomSettings {
        mode: Some(BloomMode::Additive),
        intensity: 1.0,
        threshold,
        knee,
        scatter: 0.7,
        fireflies: false,
        bicubic: false,
    }
}

#[test]
fn bloom_spreads_a_bright_spot_symmetrically_and_monotonically() {
    common::validated(|ctx| {
        // A 2 x 2 spot centred on (32, 32): one prefilter texel, on every level's grid.
        let input = image(64, 64, |x, y| {
            if (31..=32).contains(&x) && (31..=32).contains(&y) {
                [100.0; 3]
            } else {
                [0.0; 3]
            }
        });
        for bicubic in [false, true] {
            let mut s = additive(1.0, 0.0);
            s.bicubic = bicubic;
            let f = run(ctx, &Pc, &bloom_only(s), &input);
            assert!(f.stats.passes.contains(&"bloom"), "{:?}", f.stats.passes);
            let at = |x: u32, y: u32| f.hdr.texel(x, y)[0];
            let mut worst: f32 = 0.0;
            let mut where_ = (0, 0, 0.0, 0.0);
            // Inside 4 px of the border: the two blur directions clamp at the edge differently
            // (the horizontal pass samples the finer level), a 1 % difference there.
            for y in 4..60 {
                for x in 4..60 {
                    let v = at(x, y);
                    for m in [at(63 - x, y), at(x, 63 - y), at(y, x)] {
                        let e = (v - m).abs() / (v.abs() + 1e-3);
                        if e > worst {
                            worst = e;
                            where_ = (x, y, v, m);
                        }
                    }
                }
            }
            println!("bicubic {bicubic}: worst asymmetry {worst} at {where_:?}");
            assert!(worst < 2e-3, "bicubic {bicubic}: asymmetry {worst}");
            // Falls off from the spot along a row.
            for x in 33..63 {
                assert!(at(x, 32) >= at(x + 1, 32) - 1e-4, "x {x}");
            }
            assert!(at(40, 32) > 0.01, "the glow reaches 8 px");
        }
    });
}

#[test]
fn scattering_bloom_keeps_the_energy_additive_adds_it() {
    common::validated(|ctx| {
        let input = image(128, 128, |x, y| {
            let d = ((x as f32 - 64.0).powi(2) + (y as f32 - 60.0).powi(2)).sqrt();
            if d < 2.5 {
                [30.0, 20.0, 10.0]
            } else {
                [0.2, 0.2, 0.2]
            }
        });
        let total = |img: &HdrImage| -> f64 { img.pixels.iter().map(|p| p[0] as f64).sum() };
        let sum_in: f64 = input.pixels.iter().map(|p| f16(p[0]) as f64).sum();
        let mut s = additive(1.0, 0.5);
        s.mode = Some(BloomMode::Scattering);
        s.intensity = 0.8;
        let mut r = renderer(ctx, &Pc, &input);
        r.set_post_fx(&bloom_only(s));
        r.post_fx().get_mut::<Bloom>("bloom").unwrap().levels = 4;
        let f = frame(&mut r, &input);
        let kept = total(&f.hdr) / sum_in;
        println!(
            "scattering kept {kept}: centre {} -> {}, 6 px off {}",
            input.texel(64, 60)[0],
            f.hdr.texel(64, 60)[0],
            f.hdr.texel(64, 66)[0]
        );
        // It did move light: the spot is dimmer, its surroundings brighter.
        assert!(f.hdr.texel(64, 60)[0] < 0.6 * 30.0);
        assert!(f.hdr.texel(64, 66)[0] > 0.3);
        assert!((kept - 1.0).abs() < 0.01, "scattering kept {kept}");
        s.mode = Some(BloomMode::Additive);
        s.intensity = 0.8;
        r.set_post_fx(&bloom_only(s));
        r.post_fx().get_mut::<Bloom>("bloom").unwrap().levels = 4;
        // Additive: the blur of what passes the threshold, which keeps its total, × intensity.
        let share = |b: f32| {
            let (t, k) = (1.0f32, 0.5f32);
            let soft = (b - t + t * k).clamp(0.0, 2.0 * t * k).powi(2) / (4.0 * t * k + 1e-4);
            soft.max(b - t) / b.max(1e-5)
        };
        let above: f64 = input
            .pixels
            .iter()
            .map(|p| {
                let c = [f16(p[0]), f16(p[1]), f16(p[2])];
                (c[0] * share(c[0].max(c[1]).max(c[2]))) as f64
            })
            .sum();
        let added = total(&frame(&mut r, &input).hdr) - sum_in;
        println!(
            "additive added {added}, 0.8 x the light above the threshold {}",
            0.8 * above
        );
        // The coarsest levels (8 px here) blur across the border, where clamped taps lose a
        // little of the tail: ~3 % of the bloom, 0.4 % of the frame in the scattering case.
        assert!(
            (added / (0.8 * above) - 1.0).abs() < 0.05,
            "{added} vs {}",
            0.8 * above
        );
        drop(r);
    });
}

#[test]
fn firefly_suppression_bounds_a_lone_bright_pixel() {
    common::validated(|ctx| {
        let input = image(64, 64, |x, y| {
            if (x, y) == (20, 37) {
                [1000.0; 3]
            } else {
                [0.5; 3]
            }
        });
        let glow = |fireflies: bool| {
            let mut s = additive(1.0, 0.5);
            s.fireflies = fireflies;
            let f = run(ctx, &Pc, &bloom_only(s), &input);
            // The brightest the bloom made any other pixel.
            let mut max: f32 = 0.0;
            for y in 0..64 {
                for x in 0..64 {
                    if (x, y) != (20, 37) {
                        max = max.max(f.hdr.texel(x, y)[0] - 0.5);
                    }
                }
            }
            max
        };
        let (on, off) = (glow(true), glow(false));
        println!("firefly glow: {on} with suppression, {off} without");
        // With 1 / (1 + l) weights a prefilter block holding one very bright sample among three
        // dark ones averages to at most l / (1 + l) / 3 < 1/3, and the blur only spreads that.
        assert!(on < 1.0 / 3.0, "{on}");
        assert!(off > 5.0, "{off}");
    });
}

#[test]
fn the_threshold_and_knee_follow_the_formula() {
    common::validated(|ctx| {
        let (t, k) = (1.0f32, 0.5f32);
        // The formula (design §3), with b the brightest channel.
        let share = |b: f32| {
            let soft = (b - t + t * k).clamp(0.0, 2.0 * t * k).powi(2) / (4.0 * t * k + 1e-4);
            soft.max(b - t) / b.max(1e-5)
        };
        let mut r = renderer(ctx, &Pc, &image(16, 16, |_, _| [0.0; 3]));
        for b in [0.3f32, 0.5, 0.6, 0.8, 1.0, 1.2, 1.5, 3.0, 8.0] {
            let b = f16(b);
            let input = image(16, 16, |_, _| [b, 0.5 * b, 0.25 * b]);
            r.set_sky_texture(&input).unwrap();
            r.set_post_fx(&bloom_only(additive(t, k)));
            let f = frame(&mut r, &input);
            // Uniform input: every level is uniform, so the bloom is exactly the prefilter.
            let got = f.hdr.texel(8, 8);
            let want = share(b);
            for (c, base) in [b, 0.5 * b, 0.25 * b].into_iter().enumerate() {
                let added = got[c] - base;
                assert!(
                    (added - base * want).abs() <= 2e-3 * (1.0 + base),
                    "b {b} channel {c}: added {added}, formula {}",
                    base * want
                );
            }
        }
        drop(r);
    });
}

/// A polygon's coverage of pixel (x, y) with `n` × `n` samples: a dark wedge edge at ~17°.
fn coverage(x: u32, y: u32, n: u32) -> f32 {
    let mut inside = 0;
    for j in 0..n {
        for i in 0..n {
            let (px, py) = (
                x as f32 + (i as f32 + 0.5) / n as f32,
                y as f32 + (j as f32 + 0.5) / n as f32,
            );
            if py > 20.0 + 0.3 * px && py < 44.0 + 0.3 * px {
                inside += 1;
            }
        }
    }
    inside as f32 / (n * n) as f32
}

#[test]
fn fxaa_softens_a_staircase_towards_the_supersampled_edge_and_leaves_flat_areas() {
    common::validated(|ctx| {
        // One sample per pixel (aliased), white shape on black.
        let input = image(64, 64, |x, y| [coverage(x, y, 1); 3]);
        let truth: Vec<f32> = (0..64 * 64).map(|i| coverage(i % 64, i / 64, 16)).collect();
        let error = |f: &Frame| {
            let mut e = 0.0;
            let mut n = 0;
            for (i, px) in f.ldr.pixels.chunks_exact(4).enumerate() {
                let t = truth[i];
                if t > 0.0 && t < 1.0 {
                    e += (srgb_to_linear(px[0] as f32 / 255.0) - t).abs();
                    n += 1;
                }
            }
            e / n as f32
        };
        let plain = run(ctx, &Pc, &PostFxSettings::none(), &input);
        let before = error(&plain);
        for q in [FxaaQuality::Low, FxaaQuality::Medium, FxaaQuality::High] {
            let mut post = PostFxSettings::none();
            post.fxaa = Some(q);
            let f = run(ctx, &Pc, &post, &input);
            assert_eq!(post_passes(&f), ["final", "fxaa"]);
            let after = error(&f);
            println!("fxaa {q:?}: edge error {after:.4} (aliased {before:.4})");
            assert!(after < 0.75 * before, "{q:?}: {after} vs {before}");
            // Pixels whose 3 x 3 neighbourhood is flat are returned as they were.
            for y in 1..63u32 {
                for x in 1..63u32 {
                    let flat = (0..9).all(|k| {
                        input.texel(x + k % 3 - 1, y + k / 3 - 1)[0] == input.texel(x, y)[0]
                    });
                    if flat {
                        let i = ((y * 64 + x) * 4) as usize;
                        assert_eq!(
                            f.ldr.pixels[i..i + 3],
                            plain.ldr.pixels[i..i + 3],
                            "{x},{y}"
                        );
                    }
                }
            }
        }
    });
}

fn blender_level() -> engine_core::scene::SceneAsset {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../test-assets/blender/blender_level.gltf"
    );
    engine_core::gltf::load_file(path).unwrap()
}

/// The Blender level from its own camera, square, with `post`.
fn render_level(
    ctx: &GpuContext,
    asset: &engine_core::scene::SceneAsset,
    post: &PostFxSettings,
    size: u32,
) -> Frame {
    let scene = asset.main_scene().unwrap();
    let camera = CameraSetup::from_scene(asset, scene, 0, 1.0).unwrap();
    let mut r = Renderer::new(ctx, &Pc, asset, scene, RendererOptions::default()).unwrap();
    r.set_post_fx(post);
    r.finish_pipelines();
    r.render(
        asset,
        scene,
        &camera,
        &FrameSettings {
            width: size,
            height: size,
            ..Default::default()
        },
    )
    .unwrap()
}

/// Rec. 709 luma of the sRGB-decoded output, and the share of pixels with a clipped channel.
fn brightness(f: &Frame) -> (f32, f32) {
    let n = f.ldr.pixels.len() / 4;
    let mut luma = 0.0;
    let mut clipped = 0;
    for px in f.ldr.pixels.chunks_exact(4) {
        let lin = [0, 1, 2].map(|c| srgb_to_linear(px[c] as f32 / 255.0));
        luma += 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2];
        clipped += px[..3].contains(&255) as usize;
    }
    (luma / n as f32, clipped as f32 / n as f32)
}

#[test]
fn a_blender_level_in_physical_units_is_exposed_like_its_raw_export() {
    common::validated(|ctx| {
        let physical = blender_level();
        let scene = physical.main_scene().unwrap();
        let level = PostFxSettings::from_scene(scene, Some(0)).unwrap();
        assert_eq!(
            level.exposure.ev100,
            Some(engine_render::post_fx::settings::PHYSICAL_EV100),
            "glTF lights: the physical default"
        );
        // Today's failure: the photometric sun (2,049 lux) at exposure 1 is white.
        let mut unexposed = PostFxSettings::none();
        unexposed.tone_mapping = ToneMapping::None;
        let white = render_level(ctx, &physical, &unexposed, 96);
        let (_, clipped) = brightness(&white);
        assert!(
            clipped > 0.5,
            "{clipped} of the pixels clip without exposure"
        );
        // The level's defaults: exposed, tone-mapped, not white.
        let exposed = render_level(ctx, &physical, &level, 96);
        let (luma, clipped) = brightness(&exposed);
        println!("physical level: mean luma {luma}, clipped {clipped}");
        assert!(
            (0.03..0.5).contains(&luma) && clipped < 0.02,
            "{luma} {clipped}"
        );
        // Blender's non-physical export divides by 683 lm/W (sun 3, point 500 W / 4π): with
        // exposure 1 it must be the same image.
        let mut raw = physical.clone();
        for l in &mut raw.lights {
            l.intensity /= 683.0;
        }
        let mut unit = level;
        unit.exposure.ev100 = None;
        let same = render_level(ctx, &raw, &unit, 96);
        let worst = same
            .ldr
            .pixels
            .iter()
            .zip(&exposed.ldr.pixels)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap();
        let flip = common::mean_flip(&same.ldr.rgb(), &exposed.ldr.rgb(), 96);
        println!("raw export vs physical: {worst} steps at worst, mean FLIP {flip}");
        // f32 rounding of 1/683 against 1.2 x 2^9.1527, amplified where FXAA's edge test flips.
        assert!(worst <= 3 && flip < 0.002, "{worst} steps, FLIP {flip}");
    });
}

#[test]
fn goldens_of_bloom_and_grading_under_each_tone_curve() {
    const SIZE: u32 = 128;
    common::validated(|ctx| {
        let asset = blender_level();
        let scene = asset.main_scene().unwrap();
        let mut post = PostFxSettings::from_scene(scene, Some(0)).unwrap();
        post.bloom.intensity = 0.4;
        post.grading.contrast = 15.0;
        post.grading.saturation = 10.0;
        post.grading.split_toning.shadows = [0.4, 0.45, 0.6];
        post.grading.split_toning.highlights = [0.6, 0.55, 0.45];
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let failures_dir = std::env::temp_dir().join("alone-post-fx-goldens");
        let mut failures = Vec::new();
        let mut images = Vec::new();
        for t in ToneMapping::ALL {
            post.tone_mapping = t;
            let f = render_level(ctx, &asset, &post, SIZE);
            let rgb = f.ldr.rgb();
            let name = format!("post_fx_{}", t.name());
            let golden = root.join(format!("tests/goldens/{name}.png"));
            failures.extend(common::check_golden(
                &name,
                &golden,
                &rgb,
                0.01,
                SIZE,
                &failures_dir,
            ));
            images.push(rgb);
        }
        // The curves differ visibly from one another (a curve ignored would match its neighbour).
        for i in 1..images.len() {
            let d = common::mean_flip(&images[i - 1], &images[i], SIZE);
            assert!(
                d > 0.02,
                "{:?} vs {:?}: {d}",
                ToneMapping::ALL[i - 1],
                ToneMapping::ALL[i]
            );
        }
        assert!(failures.is_empty(), "{failures:#?}");
    });
}

#[test]
fn extreme_inputs_stay_finite_black_stays_black_and_the_largest_half_maps_to_white() {
    common::validated(|ctx| {
        // Black, the largest half, a tiny value and saturated red, in 16 x 16 blocks.
        let input = image(32, 32, |x, y| match (x / 16, y / 16) {
            (0, 0) => [0.0; 3],
            (1, 0) => [65504.0; 3],
            (0, 1) => [1e-7; 3],
            _ => [1.0, 0.0, 0.0],
        });
        for t in ToneMapping::ALL {
            let mut post = PostFxSettings::level_default(false);
            post.tone_mapping = t;
            post.bloom.knee = 0.0;
            let f = run(ctx, &Pc, &post, &input);
            assert!(
                f.hdr.pixels.iter().all(|p| p.iter().all(|v| v.is_finite())),
                "{t:?}: a non-finite value after bloom"
            );
            let px = |x: u32, y: u32| {
                let i = ((y * 32 + x) * 4) as usize;
                [f.ldr.pixels[i], f.ldr.pixels[i + 1], f.ldr.pixels[i + 2]]
            };
            // (Bloom spreads the largest half over the whole image, as it should.)
            assert!(
                px(0, 31).iter().all(|&c| c > 0),
                "{t:?}: the glow reaches the corner"
            );
            // Without bloom: black in, black out, and 1e-7 is black too.
            post.bloom.mode = None;
            let f = run(ctx, &Pc, &post, &input);
            for (x, y) in [(0, 0), (0, 31)] {
                let i = ((y * 32 + x) * 4) as usize;
                assert_eq!(f.ldr.pixels[i..i + 3], [0, 0, 0], "{t:?} at {x},{y}");
            }
            // The largest half: white under every curve but Khronos Neutral's and AgX's
            // desaturated near-white, so at least 250 in every channel.
            assert!(
                px(24, 8).iter().all(|&c| c >= 250),
                "{t:?}: {:?}",
                px(24, 8)
            );
        }
    });
}

#[test]
fn auto_exposure_converges_to_the_expected_ev_and_stays_there() {
    use engine_render::post_fx::auto_exposure::AutoExposureSettings;
    common::validated(|ctx| {
        let auto = AutoExposureSettings {
            speed_dark_to_light: 4.0,
            speed_light_to_dark: 4.0,
            ..Default::default()
        };
        let mut converged = Vec::new();
        for v in [0.05f32, 0.5] {
            // A uniform display-relative backdrop authored at the reference EV100 5: its scene
            // luminance is v / k(5) = v × 1.2 × 2^5, so the eye should settle at
            // EV100 = log2(8 × v × 38.4).
            let input = image(32, 32, |_, _| [v; 3]);
            let want = (8.0 * f16(v) * 1.2 * 32.0).log2();
            let mut r = renderer(ctx, &Pc, &input);
            let mut post = PostFxSettings::none();
            post.exposure.ev100 = Some(5.0);
            post.exposure.auto = Some(auto);
            r.set_post_fx(&post);
            r.exposure_dt = Some(1.0 / 30.0);
            let mut evs = Vec::new();
            let mut last = None;
            for _ in 0..90 {
                let f = frame(&mut r, &input);
                assert!(f.stats.passes.contains(&"luminance histogram"));
                evs.push(f.stats.exposure_ev100.unwrap());
                last = Some(f);
            }
            // Within a bin (0.094 EV) plus the dead band (0.057).
            let first_close = evs.iter().position(|e| (e - want).abs() < 0.1);
            println!(
            "v {v}: target EV100 {want:.3}, frame 1 {:.3}, frame 60 {:.3}, within 0.1 at frame {first_close:?}",
            evs[0], evs[59]
        );
            let n = first_close.expect("converges");
            assert!(n <= 60, "took {n} frames");
            // Stable: the last 30 frames do not move.
            let tail = &evs[60..];
            let spread = tail.iter().cloned().fold(f32::MIN, f32::max)
                - tail.iter().cloned().fold(f32::MAX, f32::min);
            assert!(spread < 1e-6, "{spread}");
            // What the eye sees at that exposure: the mean scene luminance at 1 / 9.6 of white.
            let f = last.unwrap();
            let shown = (linear_to_srgb(1.0 / 9.6) * 255.0).round();
            // (0.15 EV is 11 %: 4 steps of 8 bits around there.)
            assert!(
                (f.ldr.pixels[0] as f32 - shown).abs() <= 4.0,
                "{} vs {shown}",
                f.ldr.pixels[0]
            );
            converged.push(*evs.last().unwrap());
            assert!(f.stats.post_persistent.contains(&"luminance histogram"));
        }
        // Ten times brighter: log2(10) stops higher.
        assert!(
            (converged[1] - converged[0] - 10f32.log2()).abs() < 0.2,
            "{converged:?}"
        );
        // Every pixel counted once, at a size that is no multiple of the 64 x 64 pixels a
        // workgroup bins: half the pixels at 0.02, half at 0.6. Between the 40th and 95th
        // percentiles lie 10 % of the dark ones and 45 % of the bright ones, so the mean log
        // luminance is (0.10 log2 a + 0.45 log2 b) / 0.55.
        let (a, b) = (f16(0.02), f16(0.6));
        let input = image(70, 30, |x, _| if x < 35 { [a; 3] } else { [b; 3] });
        let scene = |v: f32| (v * 1.2 * 32.0).log2();
        let want = (0.10 * scene(a) + 0.45 * scene(b)) / 0.55 + 3.0;
        let mut r = renderer(ctx, &Pc, &input);
        let mut post = PostFxSettings::none();
        post.exposure.ev100 = Some(5.0);
        post.exposure.auto = Some(auto);
        r.set_post_fx(&post);
        r.exposure_dt = Some(1.0 / 30.0);
        let mut ev = 0.0;
        for _ in 0..90 {
            ev = frame(&mut r, &input).stats.exposure_ev100.unwrap();
        }
        println!("split frame: EV100 {ev:.3}, from the percentiles {want:.3}");
        assert!((ev - want).abs() < 0.15, "{ev} vs {want}");
        // Without the percentiles the dark half would pull it down by a stop and more.
        let mean_all = (scene(a) + scene(b)) / 2.0 + 3.0;
        assert!(want - mean_all > 1.0);
    });
}

/// A dark box turned 30° on a bright ground, from above: long diagonal edges.
fn edge_scene() -> engine_core::scene::SceneAsset {
    use engine_core::math::{Quat, Vec4};
    use engine_core::procedural::{cuboid, ground, SceneBuilder};
    use engine_core::scene::Material;
    let mut b = SceneBuilder::new("edges");
    let light = b.material(Material {
        base_color: Vec4::new(0.9, 0.9, 0.9, 1.0),
        ..Default::default()
    });
    let dark = b.material(Material {
        base_color: Vec4::new(0.05, 0.05, 0.08, 1.0),
        ..Default::default()
    });
    let g = b.mesh(ground(10.0), Some(light));
    b.node(Some(g), Mat4::IDENTITY);
    let c = b.mesh(cuboid(Vec3::new(0.8, 0.3, 0.5)), Some(dark));
    b.node(
        Some(c),
        Mat4::from_rotation_translation(Quat::from_rotation_y(0.52), Vec3::new(0.0, 0.3, 0.0)),
    );
    b.build()
}

fn edge_frame(ctx: &GpuContext, profile: &dyn Profile, msaa: u32, size: u32) -> Vec<[f32; 3]> {
    let asset = edge_scene();
    let scene = asset.main_scene().unwrap();
    let eye = Vec3::new(0.0, 4.0, 0.01);
    let camera = CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, -Vec3::Z),
        proj: CameraSetup::vulkan_perspective(0.5, 1.0, 0.1, 50.0),
        position: eye,
    };
    let mut r = Renderer::new(
        ctx,
        profile,
        &asset,
        scene,
        RendererOptions {
            msaa,
            ..Default::default()
        },
    )
    .unwrap();
    r.finish_pipelines();
    let f = r
        .render(
            &asset,
            scene,
            &camera,
            &FrameSettings {
                width: size,
                height: size,
                ..Default::default()
            },
        )
        .unwrap();
    assert_eq!(
        f.stats.passes.contains(&"msaa resolve"),
        msaa > 1,
        "{:?}",
        f.stats.passes
    );
    // Nothing reads the resolved depth: its resolve is culled.
    assert!(!f.stats.passes.contains(&"msaa depth resolve"));
    f.ldr
        .pixels
        .chunks_exact(4)
        .map(|p| [0, 1, 2].map(|c| srgb_to_linear(p[c] as f32 / 255.0)))
        .collect()
}

#[test]
fn msaa_4x_approaches_a_4x_supersampled_frame() {
    common::validated(|ctx| {
        const N: u32 = 64;
        // The reference: twice the resolution, each 2 x 2 block averaged in linear light.
        let big = edge_frame(ctx, &Pc, 1, 2 * N);
        let mut reference = Vec::new();
        for y in 0..N {
            for x in 0..N {
                let mut c = [0.0f32; 3];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = big[((2 * y + dy) * 2 * N + 2 * x + dx) as usize];
                    for k in 0..3 {
                        c[k] += p[k] / 4.0;
                    }
                }
                reference.push(c);
            }
        }
        let to8 = |img: &[[f32; 3]]| -> Vec<u8> {
            img.iter()
                .flat_map(|c| c.map(|v| (linear_to_srgb(v) * 255.0).round() as u8))
                .collect()
        };
        let reference8 = to8(&reference);
        let plain = common::mean_flip(&to8(&edge_frame(ctx, &Pc, 1, N)), &reference8, N);
        let msaa = common::mean_flip(&to8(&edge_frame(ctx, &Pc, 4, N)), &reference8, N);
        println!("FLIP against 4x supersampling: no MSAA {plain:.4}, MSAA 4x {msaa:.4}");
        assert!(msaa < 0.5 * plain, "{msaa} vs {plain}");
        assert!(msaa < 0.02, "{msaa}");
    });
}

#[test]
fn msaa_beyond_what_the_profile_or_device_allows_is_a_clear_error() {
    let ctx = &common::context();
    let asset = edge_scene();
    let scene = asset.main_scene().unwrap();
    let make = |profile: &dyn Profile, msaa: u32| {
        Renderer::new(
            ctx,
            profile,
            &asset,
            scene,
            RendererOptions {
                msaa,
                ..Default::default()
            },
        )
        .err()
        .map(|e| e.to_string())
    };
    let e = make(&Switch, 4).expect("switch allows 2x at most");
    assert!(e.contains("switch profile allows 1x or 2x"), "{e}");
    let e = make(&Pc, 3).expect("3x is no sample count");
    assert!(e.contains("3x MSAA"), "{e}");
    assert!(make(&Pc, 0).is_none() && make(&Pc, 1).is_none());
    // 2x on a device without it (lavapipe has 1x and 4x) says so rather than failing later.
    if !ctx.supports_samples(2) {
        let e = make(&Pc, 2).unwrap();
        assert!(e.contains("2x MSAA on"), "{e}");
    }
}

/// The Blender level as Cycles renders it (test-assets/blender/render_reference.py: direct
/// light only, Standard view transform, exposure 0, no world, the generator hidden) against
/// the engine at the physical default EV100 9.15 with no tone curve, no ambient, a black
/// background: the exposure of photometric glTF lights must make the image as bright as
/// Blender's radiometric render of the same scene.
#[test]
fn the_physical_exposure_matches_blenders_own_render_of_the_level() {
    common::validated(|ctx| {
        let asset = blender_level();
        let scene = asset.main_scene().unwrap();
        let (w, h) = (160u32, 90u32);
        let camera = CameraSetup::from_scene(&asset, scene, 0, w as f32 / h as f32).unwrap();
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, RendererOptions::default()).unwrap();
        r.lighting.ambient = engine_render::lighting::brdf::AmbientSh::constant(Vec3::ZERO);
        let mut post = PostFxSettings::none();
        post.exposure.ev100 = Some(engine_render::post_fx::settings::PHYSICAL_EV100);
        r.set_post_fx(&post);
        r.finish_pipelines();
        let f = r
            .render(
                &asset,
                scene,
                &camera,
                &FrameSettings {
                    width: w,
                    height: h,
                    background: [0.0; 3],
                    ..Default::default()
                },
            )
            .unwrap();
        let blender = image::open(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../test-assets/blender/reference_cycles.png"
        ))
        .unwrap()
        .to_rgb8();
        assert_eq!(blender.dimensions(), (w, h));
        let luma = |rgb: [u8; 3]| {
            let l = rgb.map(|c| srgb_to_linear(c as f32 / 255.0));
            0.2126 * l[0] + 0.7152 * l[1] + 0.0722 * l[2]
        };
        let (mut ours, mut theirs) = (0.0f64, 0.0f64);
        for (i, px) in f.ldr.pixels.chunks_exact(4).enumerate() {
            let (x, y) = (i as u32 % w, i as u32 / w);
            ours += luma([px[0], px[1], px[2]]) as f64;
            theirs += luma(blender.get_pixel(x, y).0) as f64;
        }
        let stops = (ours / theirs).log2();
        println!(
            "mean luminance: engine {:.4}, Cycles {:.4}: {stops:+.3} stops",
            ours / (w * h) as f64,
            theirs / (w * h) as f64
        );
        assert!(
            stops.abs() < 0.25,
            "{stops:+.3} stops from Blender's render"
        );
        // An exposure off by the 683 lm/W Blender converts by would be 9.4 stops away.
        drop(r);
    });
}
