//! `game render <scene> --out frame.png`: one headless frame (docs/rendering.md).

use std::path::Path;

use engine_core::canvas::Canvas;
use engine_render::camera::CameraSetup;
use engine_render::profile;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer, RendererOptions, Sky, SkyGradient};

/// The sky of `--sky` (linear RGB): a pale horizon under a blue zenith over a dark ground.
pub const SKY: SkyGradient = SkyGradient {
    zenith: [0.10, 0.22, 0.55],
    horizon: [0.60, 0.66, 0.75],
    ground: [0.06, 0.05, 0.04],
};

/// The background when the scene has no skybox: a dark blue-grey (linear), the renderer's
/// documented default.
pub const BACKGROUND: [f32; 3] = engine_render::DEFAULT_BACKGROUND;

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WxH, got {s:?}"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| (1..=8192).contains(v))
            .ok_or_else(|| format!("{v:?} in {s:?} is not a size in 1..=8192"))
    };
    Ok((parse(w)?, parse(h)?))
}

pub struct RenderArgs<'a> {
    pub scene: &'a Path,
    pub out: &'a Path,
    pub exr: Option<&'a Path>,
    pub size: (u32, u32),
    pub stats: Option<&'a Path>,
    pub validation: bool,
    pub profile: &'a str,
    pub camera: Option<&'a str>,
    pub sky: bool,
    pub sky_exr: Option<&'a Path>,
    pub release: bool,
    /// Strength of the example vignette effect (0: off).
    pub vignette: f32,
    /// Seconds on the frame's clock.
    pub time: f32,
    /// A JSON file of post-FX settings overriding the level's (docs/level-format.md).
    pub post_fx: Option<&'a Path>,
    /// No post effects at all: exposure 1, clamp, encode (the engine's bare final pass).
    pub no_post_fx: bool,
    /// MSAA samples of the scene passes (1: none).
    pub msaa: u32,
}

/// The post-FX settings of a frame of `scene` seen from camera `camera` (an index among its
/// camera nodes, None for an automatic camera): the level's (defaults, the scene's
/// `extras.post_fx`, the camera node's), then the file `overrides` gives.
pub fn post_fx_settings(
    scene: &engine_core::scene::Scene,
    camera: Option<usize>,
    overrides: Option<&Path>,
) -> Result<engine_render::post_fx::PostFxSettings, String> {
    let mut s = engine_render::post_fx::PostFxSettings::from_scene(scene, camera)
        .map_err(|e| e.to_string())?;
    if let Some(path) = overrides {
        // A settings file is a few hundred bytes; a megabyte is a mistake.
        let text = crate::read_text(path, 1 << 20)?;
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        // The file is a `post_fx` object, or a document holding one under "post_fx".
        let v = value.get("post_fx").unwrap_or(&value);
        s = engine_render::post_fx::PostFxSettings::from_json(v, s, &path.display().to_string())
            .map_err(|e| e.to_string())?;
    }
    Ok(s)
}

/// The named platform profile, or an error listing the profiles.
pub fn profile_named(name: &str) -> Result<&'static dyn engine_render::profile::Profile, String> {
    profile::by_name(name)
        .ok_or_else(|| format!("unknown profile {name:?}: the profiles are pc and switch"))
}

/// Writes a frame's output as an RGB PNG (alpha dropped).
pub fn save_png(ldr: &engine_render::vk::RgbaImage, path: &Path) -> Result<(), String> {
    let mut canvas = Canvas::new(ldr.width, ldr.height, [0, 0, 0]);
    for (i, px) in ldr.pixels.chunks_exact(4).enumerate() {
        canvas.put(
            (i as u32 % ldr.width.max(1)) as i64,
            (i as u32 / ldr.width.max(1)) as i64,
            [px[0], px[1], px[2]],
        );
    }
    canvas.save_png(path)
}

/// A scene file that must have a scene to draw.
/// Its baked lightmaps (`<stem>.bake.json` beside it, from `game bake`) are attached.
pub fn load_drawable(path: &Path) -> Result<engine_core::scene::SceneAsset, String> {
    let mut asset = crate::load_scene_file(path).map_err(|e| format!("{}: {e}", path.display()))?;
    crate::bake::attach_baked(&mut asset, path)?;
    if asset.main_scene().is_none() {
        return Err(format!("{}: the file has no scene", path.display()));
    }
    Ok(asset)
}

pub fn run(a: RenderArgs<'_>) -> Result<(), String> {
    let profile = profile_named(a.profile)?;
    let asset = load_drawable(a.scene)?;
    let scene = asset.main_scene().expect("checked by load_drawable");
    let ctx = GpuContext::new(&ContextOptions {
        validation: a.validation,
        device_name: std::env::var("ALONE_GPU").ok(),
        ..Default::default()
    })
    .map_err(|e| e.to_string())?;
    let messages = ctx.validation_messages();
    let (w, h) = a.size;
    let aspect = w as f32 / h as f32;
    let has_camera = scene.nodes.iter().any(|n| n.camera.is_some());
    let camera_index = match a.camera {
        Some("auto") => None,
        None if !has_camera => None,
        None => Some(0),
        Some(n) => n.parse::<usize>().ok(),
    };
    let post = if a.no_post_fx {
        engine_render::post_fx::PostFxSettings::none()
    } else {
        post_fx_settings(scene, camera_index, a.post_fx)
            .map_err(|e| format!("{}: {e}", a.scene.display()))?
    };
    let camera = match a.camera {
        Some("auto") => CameraSetup::auto_checked(&scene.world_aabb(&asset), aspect)
            .map_err(|e| e.to_string())?,
        None if !has_camera => CameraSetup::auto_checked(&scene.world_aabb(&asset), aspect)
            .map_err(|e| e.to_string())?,
        None => CameraSetup::from_scene(&asset, scene, 0, aspect).map_err(|e| e.to_string())?,
        Some(n) => {
            let index = n
                .parse::<usize>()
                .map_err(|_| format!("--camera {n:?}: expected auto or a camera index"))?;
            CameraSetup::from_scene(&asset, scene, index, aspect).map_err(|e| e.to_string())?
        }
    };
    let start = std::time::Instant::now();
    let settings = FrameSettings {
        width: w,
        height: h,
        background: BACKGROUND,
        sky: match (a.sky_exr, a.sky) {
            (Some(_), _) => Some(Sky::Equirect),
            (None, true) => Some(Sky::Gradient(SKY)),
            (None, false) => None,
        },
        exposure: 1.0,
        read_hdr: a.exr.is_some(),
        time: a.time,
    };
    let mut renderer = Renderer::new(
        &ctx,
        profile,
        &asset,
        scene,
        RendererOptions {
            development: !a.release,
            msaa: a.msaa,
            ..Default::default()
        },
    )
    .map_err(|e| e.to_string())?;
    renderer.set_post_fx(&post);
    renderer
        .post_fx()
        .insert(
            engine_render::post_fx::Position::Before("final"),
            Box::new(crate::vignette::Vignette::new(a.vignette)),
        )
        .map_err(|e| e.to_string())?;
    if let Some(path) = a.sky_exr {
        let panorama = engine_core::image::HdrImage::load_exr(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        renderer
            .set_sky_texture(&panorama)
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    // Auto exposure adapts over frames: a still frame is rendered once the eye has settled
    // (at most 120 frames of 1/30 s, reported every 10).
    if post.exposure.auto.is_some() {
        renderer.exposure_dt = Some(1.0 / 30.0);
        let mut last = f32::NAN;
        for n in 0..120 {
            let f = renderer
                .render(&asset, scene, &camera, &settings)
                .map_err(|e| e.to_string())?;
            let ev = f.stats.exposure_ev100.unwrap_or(f32::NAN);
            if n % 10 == 9 {
                eprintln!("auto exposure: frame {}, EV100 {ev:.2}", n + 1);
            }
            if n > 4 && (ev - last).abs() < 1e-4 {
                break;
            }
            last = ev;
        }
    }
    let frame = renderer
        .render(&asset, scene, &camera, &settings)
        .map_err(|e| e.to_string())?;
    let first_frame_ms = start.elapsed().as_secs_f64() * 1e3;
    drop(renderer);
    // The final pass's output (exposure, clamp, sRGB encode on the GPU); alpha dropped.
    save_png(&frame.ldr, a.out)?;
    if let Some(exr) = a.exr {
        frame
            .hdr
            .save_exr(exr)
            .map_err(|e| format!("{}: {e}", exr.display()))?;
    }
    let device = ctx.device_name.clone();
    drop(ctx);
    let validation_messages = messages.take();
    if let Some(path) = a.stats {
        let json = serde_json::json!({
            "device": device,
            "width": w,
            "height": h,
            "draws": frame.stats.draws,
            "lights": frame.stats.lights,
            "light_refs": frame.stats.light_refs,
            "probe_draws": frame.stats.probe_draws,
            "probe_volume_cells": frame.stats.probe_volume_cells,
            "lights_by_kind": {
                "directional": frame.stats.directional_lights,
                "point": frame.stats.point_lights,
                "spot": frame.stats.spot_lights,
                "culled": frame.stats.lights_culled,
                "shadowed": frame.stats.shadowed_lights,
            },
            "shadows": {
                "cascades": frame.stats.cascades,
                "cascade_tiles_rendered": frame.stats.shadow_tiles_rendered,
                "cascade_tiles_reused": frame.stats.shadow_tiles_reused,
                "units_used": frame.stats.shadow_units_used,
                "units_asked": frame.stats.shadow_units_asked,
                "unit_tiles_rendered": frame.stats.unit_tiles_rendered,
                "unit_tiles_reused": frame.stats.unit_tiles_reused,
                "casters": frame.stats.shadow_casters,
                "caster_draws": frame.stats.shadow_draws,
                "atlas_bytes": frame.stats.shadow_atlas_bytes,
            },
            "pass_gpu_ms": frame.stats.pass_gpu_ms.iter().map(|(n, ms)| serde_json::json!({"pass": n, "ms": ms})).collect::<Vec<_>>(),
            "post_fx": {
                "tone_mapping": post.tone_mapping.name(),
                "ev100": post.exposure.ev100,
                "auto_exposure": post.exposure.auto.is_some(),
                "exposed_at_ev100": frame.stats.exposure_ev100,
                "light_exposure": post.light_exposure(),
                "bloom": post.bloom.mode.map(|m| format!("{m:?}").to_lowercase()),
                "fxaa": post.fxaa.map(|q| format!("{q:?}").to_lowercase()),
                "graded": !post.grading.is_identity(),
                "persistent_bytes": frame.stats.post_persistent_bytes,
            },
            "instances": frame.stats.instances,
            "triangles": frame.stats.triangles,
            "pipelines_created": frame.stats.pipelines,
            "shader_variants_compiled": frame.stats.variants,
            "passes": frame.stats.passes,
            "culled": frame.stats.culled,
            "unsupported_materials": frame.stats.unsupported,
            "profile": profile.name(),
            "msaa": a.msaa.max(1),
            "gpu_memory": {
                "render_targets": frame.stats.memory.render_targets,
                "buffers": frame.stats.memory.buffers,
                "textures": frame.stats.memory.textures,
            },
            "textures": frame.stats.textures,
            "validation": a.validation,
            "validation_messages": validation_messages.len(),
            "first_frame_ms_including_setup": first_frame_ms,
            "cpu_frame_ms": frame.stats.cpu_ms,
            "gpu_scene_ms": frame.stats.gpu_ms,
            "gpu_frame_ms": frame.stats.gpu_frame_ms,
        });
        std::fs::write(
            path,
            serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?,
        )
        .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    for m in &validation_messages {
        eprintln!("validation: {m}");
    }
    eprintln!(
        "wrote {} ({w}x{h}, {} draws, {} triangles, on {device})",
        a.out.display(),
        frame.stats.draws,
        frame.stats.triangles
    );
    if validation_messages.is_empty() {
        Ok(())
    } else {
        Err(format!("{} validation messages", validation_messages.len()))
    }
}

/// An LDR frame as a canvas (to draw on or tile).
pub fn canvas_of(img: &engine_render::vk::RgbaImage) -> engine_core::canvas::Canvas {
    let mut c = engine_core::canvas::Canvas::new(img.width, img.height, [0, 0, 0]);
    for y in 0..img.height {
        for x in 0..img.width {
            let p = img.pixel(x, y);
            c.put(x as i64, y as i64, [p[0], p[1], p[2]]);
        }
    }
    c
}

/// A contact sheet: `frames` (each with its caption) tiled `columns` wide at half their size,
/// captions below each.
pub fn contact_sheet(
    frames: &[(String, engine_core::canvas::Canvas)],
    columns: u32,
) -> engine_core::canvas::Canvas {
    use engine_core::canvas::Canvas;
    let columns = columns.max(1);
    let (w, h) = frames.first().map_or((1, 1), |(_, c)| {
        ((c.width / 2).max(1), (c.height / 2).max(1))
    });
    let label = 12;
    let rows = (frames.len() as u32).div_ceil(columns).max(1);
    let mut sheet = Canvas::new(columns * w, rows * (h + label), [20, 20, 24]);
    for (i, (caption, c)) in frames.iter().enumerate() {
        let (cx, cy) = ((i as u32 % columns) * w, (i as u32 / columns) * (h + label));
        for y in 0..h {
            for x in 0..w {
                // A 2x2 box filter.
                let mut sum = [0u32; 3];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = c.pixel(
                        (2 * x + dx).min(c.width - 1),
                        (2 * y + dy).min(c.height - 1),
                    );
                    for k in 0..3 {
                        sum[k] += p[k] as u32;
                    }
                }
                sheet.put((cx + x) as i64, (cy + y) as i64, sum.map(|v| (v / 4) as u8));
            }
        }
        sheet.text(
            cx as i64 + 2,
            (cy + h + 2) as i64,
            caption,
            1,
            [230, 230, 230],
        );
    }
    sheet
}
