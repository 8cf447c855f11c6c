//! `game check-level <manifest>` and `game stream-demo <manifest> --out dir/`: a camera walks
//! through a multi-scene level headless while its scenes stream in and out (docs/level-format.md,
//! docs/benchmarks.md). The demo writes frames every `--every` frames, `frames.csv` (frame, CPU
//! and wall ms, bytes uploaded, resident GPU memory, scenes drawn, pipelines the render thread
//! created and the background compiler is making, events) and `timeline.png`
//! (frame ms and GPU memory over time, loads and unloads marked).

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use engine_core::canvas::{Canvas, BLACK};
use engine_core::level::{check_level, LevelManifest};
use engine_core::math::{Vec2, Vec3};
use engine_core::streaming::{Event, Timing};
use engine_render::camera::CameraSetup;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer, RendererOptions};

use crate::world::World;

/// Prints every problem of the level; an error (non-zero exit) when there is one.
pub fn check(manifest: &Path) -> Result<(), String> {
    let m = LevelManifest::load(manifest).map_err(|e| e.to_string())?;
    let errors = check_level(&m);
    for e in &errors {
        println!("{e}");
    }
    if errors.is_empty() {
        println!(
            "{}: {} scenes, no problems",
            manifest.display(),
            m.scenes.len()
        );
        Ok(())
    } else {
        Err(format!(
            "{} problem(s) in {}",
            errors.len(),
            manifest.display()
        ))
    }
}

pub struct DemoArgs<'a> {
    pub manifest: &'a Path,
    pub out: &'a Path,
    pub frames: u32,
    pub every: u32,
    pub size: (u32, u32),
    pub profile: &'a str,
    pub validation: bool,
}

/// Where the walk is at frame `k` of `n`: from the hub east to x = 30, back west to x = −30,
/// back to the hub.
fn viewer_at(k: u32, n: u32) -> Vec3 {
    let t = k as f32 / n.max(1) as f32;
    let x = if t < 0.25 {
        t / 0.25 * 30.0
    } else if t < 0.75 {
        30.0 - (t - 0.25) / 0.5 * 60.0
    } else {
        -30.0 + (t - 0.75) / 0.25 * 30.0
    };
    Vec3::new(x, 1.0, 0.0)
}

pub fn run(a: DemoArgs<'_>) -> Result<(), String> {
    if a.frames == 0 || a.every == 0 {
        return Err("--frames and --every must be at least 1".into());
    }
    crate::out_folder(a.out)?;
    if !a.out.is_dir() {
        return Err(format!("{} is not a folder", a.out.display()));
    }
    let manifest = LevelManifest::load(a.manifest).map_err(|e| e.to_string())?;
    let profile = crate::render::profile_named(a.profile)?;
    let ctx = GpuContext::new(&ContextOptions {
        validation: a.validation,
        ..Default::default()
    })
    .map_err(|e| e.to_string())?;
    let messages = ctx.validation_messages();
    let mut renderer = Renderer::empty(
        &ctx,
        profile,
        RendererOptions {
            development: true,
            ..Default::default()
        },
    )
    .map_err(|e| e.to_string())?;
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get().clamp(1, 4));
    let mut world = World::new(
        manifest,
        Some((renderer.config().clone(), renderer.kinds().clone())),
        workers,
        Timing::AsSoonAsDone,
    );
    let mut csv = std::fs::File::create(a.out.join("frames.csv")).map_err(|e| e.to_string())?;
    writeln!(
        csv,
        "frame,cpu_ms,wall_ms,uploaded_bytes,gpu_memory_bytes,scenes_drawn,pipelines_created,pipelines_compiling,events"
    )
    .map_err(|e| e.to_string())?;
    let settings = FrameSettings {
        width: a.size.0,
        height: a.size.1,
        read_hdr: false,
        ..Default::default()
    };
    let aspect = a.size.0 as f32 / a.size.1 as f32;
    let mut rows: Vec<(f64, u64, Vec<Event>)> = Vec::new();
    let mut scenes = SceneLog::default();
    for k in 0..a.frames {
        let viewer = viewer_at(k, a.frames);
        let events = world.update(viewer, Some(&mut renderer))?;
        let eye = viewer + Vec3::new(0.0, 7.0, 14.0);
        let camera = CameraSetup {
            view: engine_core::math::camera::rh::view::look_at_mat4(eye, viewer, Vec3::Y),
            proj: CameraSetup::vulkan_perspective(0.9, aspect, 0.1, 200.0),
            position: eye,
        };
        let t = Instant::now();
        let list = world.render_list();
        let frame = renderer
            .render_world(&list, &camera, &settings)
            .map_err(|e| e.to_string())?;
        let wall = t.elapsed().as_secs_f64() * 1e3;
        scenes.note(k, &events, &world, &renderer);
        let s = &frame.stats;
        let memory = s.memory.buffers + s.memory.textures + s.memory.render_targets;
        let names: Vec<String> = events.iter().map(|e| format!("{e:?}")).collect();
        writeln!(
            csv,
            "{k},{:.3},{wall:.3},{},{memory},{},{},{},{}",
            s.cpu_ms,
            s.uploaded_bytes,
            s.scenes_drawn,
            s.pipelines_created,
            s.pipelines_compiling,
            names.join(" ")
        )
        .map_err(|e| e.to_string())?;
        if k % a.every == 0 {
            let img = crate::render::canvas_of(&frame.ldr);
            img.save_png(a.out.join(format!("frame_{k:04}.png")))?;
        }
        rows.push((wall, memory, events));
    }
    plot(&rows, &a.out.join("timeline.png"))?;
    scenes.write(&a.out.join("scenes.csv"))?;
    drop(world);
    drop(renderer);
    let n = messages.count();
    drop(ctx);
    if a.validation && n > 0 {
        return Err(format!("{n} validation message(s)"));
    }
    eprintln!(
        "wrote {} frames' rows, {} pictures and timeline.png to {}",
        a.frames,
        a.frames.div_ceil(a.every),
        a.out.display()
    );
    Ok(())
}

/// Per scene load: when it was asked for, became ready, was first drawn, and its stage times.
#[derive(Default)]
struct SceneLog {
    queued: std::collections::HashMap<String, u32>,
    rows: Vec<String>,
    waiting: Vec<(String, u32, u32, engine_render::SceneId, String)>,
}

impl SceneLog {
    fn note(&mut self, k: u32, events: &[Event], world: &World, renderer: &Renderer<'_>) {
        for e in events {
            match e {
                Event::Queued(n) => {
                    self.queued.insert(n.clone(), k);
                }
                Event::Ready(n) => {
                    if let Some(a) = world.active.iter().find(|a| &a.name == n) {
                        if let Some(id) = a.render {
                            let times = format!(
                                "{},{:.2},{:.2},{:.2},{:.2},{}",
                                a.times.bytes,
                                a.times.read_ms,
                                a.times.parse_ms,
                                a.bvh_ms,
                                a.render_prep_ms,
                                a.upload_bytes
                            );
                            let q = self.queued.get(n).copied().unwrap_or(k);
                            self.waiting.push((n.clone(), q, k, id, times));
                        }
                    }
                }
                _ => {}
            }
        }
        let mut i = 0;
        while i < self.waiting.len() {
            let (name, q, ready, id, times) = &self.waiting[i];
            if renderer.is_ready(*id) {
                self.rows.push(format!("{name},{times},{q},{ready},{k}"));
                self.waiting.swap_remove(i);
            } else {
                i += 1;
            }
        }
    }

    fn write(&self, path: &Path) -> Result<(), String> {
        let mut text = String::from(
            "scene,file_bytes,read_ms,parse_ms,bvh_ms,render_prep_ms,upload_bytes,queued_frame,ready_frame,drawn_frame\n",
        );
        for r in &self.rows {
            text.push_str(r);
            text.push('\n');
        }
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// Frame ms (red) and GPU memory (blue) over the frames; green ticks mark scenes becoming
/// ready, orange ticks unloads.
fn plot(rows: &[(f64, u64, Vec<Event>)], path: &Path) -> Result<(), String> {
    let (w, h) = (800u32, 300u32);
    let mut c = Canvas::new(w, h, [255, 255, 255]);
    let n = rows.len().max(2) as f32;
    let max_ms = rows.iter().map(|r| r.0).fold(1.0, f64::max) as f32;
    let max_mem = rows.iter().map(|r| r.1).max().unwrap_or(1).max(1) as f32;
    let x = |i: usize| 40.0 + i as f32 / (n - 1.0) * (w as f32 - 60.0);
    let y = |v: f32, max: f32| h as f32 - 30.0 - v / max * (h as f32 - 60.0);
    for (i, r) in rows.iter().enumerate() {
        for e in &r.2 {
            let col = match e {
                Event::Ready(_) => [40, 160, 40],
                Event::Unloaded(_) | Event::Cancelled(_) => [230, 140, 0],
                _ => continue,
            };
            c.line(Vec2::new(x(i), 20.0), Vec2::new(x(i), h as f32 - 30.0), col);
        }
    }
    for i in 1..rows.len() {
        c.line(
            Vec2::new(x(i - 1), y(rows[i - 1].0 as f32, max_ms)),
            Vec2::new(x(i), y(rows[i].0 as f32, max_ms)),
            [200, 30, 30],
        );
        c.line(
            Vec2::new(x(i - 1), y(rows[i - 1].1 as f32, max_mem)),
            Vec2::new(x(i), y(rows[i].1 as f32, max_mem)),
            [30, 60, 200],
        );
    }
    c.text(
        40,
        4,
        &format!(
            "frame ms (red, max {max_ms:.1}) / GPU MB (blue, max {:.1})",
            max_mem / 1e6
        ),
        1,
        BLACK,
    );
    c.save_png(path)
}

/// A scene of `triangles` triangles (a grid) with a 1024² PNG texture, written as one GLB
/// (`dir/name.glb`), so that the read stage reads every byte.
fn write_grid_scene(dir: &Path, name: &str, triangles: u32) -> Result<(), String> {
    let quads = (triangles / 2).max(1);
    let side = (quads as f32).sqrt().ceil() as u32;
    let n = side + 1;
    let mut bin: Vec<u8> = Vec::new();
    let size = 20.0f32;
    for j in 0..n {
        for i in 0..n {
            let (x, z) = (
                i as f32 / side as f32 * size - size / 2.0,
                j as f32 / side as f32 * size,
            );
            let y = ((i as f32 * 0.3).sin() + (j as f32 * 0.2).cos()) * 0.05;
            for v in [x + 40.0, y, z - size / 2.0] {
                bin.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    let normals_at = bin.len();
    for _ in 0..n * n {
        for v in [0.0f32, 1.0, 0.0] {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let uv_at = bin.len();
    for j in 0..n {
        for i in 0..n {
            for v in [i as f32 / side as f32, j as f32 / side as f32] {
                bin.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    let idx_at = bin.len();
    let mut count = 0u32;
    'grid: for j in 0..side {
        for i in 0..side {
            if count >= triangles {
                break 'grid;
            }
            let a = j * n + i;
            for v in [a, a + 1, a + n + 1, a, a + n + 1, a + n] {
                bin.extend_from_slice(&v.to_le_bytes());
            }
            count += 2;
        }
    }
    let verts = n * n;
    let indices = count * 3;
    let mut tex = Canvas::new(1024, 1024, [0, 0, 0]);
    for y in 0..1024 {
        for x in 0..1024 {
            tex.put(x, y, [(x / 4) as u8, (y / 4) as u8, ((x ^ y) & 255) as u8]);
        }
    }
    let png_path = dir.join(format!("{name}-texture.png"));
    tex.save_png(&png_path)?;
    let png = std::fs::read(&png_path).map_err(|e| e.to_string())?;
    std::fs::remove_file(&png_path).ok();
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let png_at = bin.len();
    bin.extend_from_slice(&png);
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": name, "mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}}],
        "textures": [{"source": 0}],
        "images": [{"bufferView": 4, "mimeType": "image/png"}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": normals_at},
            {"buffer": 0, "byteOffset": normals_at, "byteLength": uv_at - normals_at},
            {"buffer": 0, "byteOffset": uv_at, "byteLength": idx_at - uv_at},
            {"buffer": 0, "byteOffset": idx_at, "byteLength": indices as usize * 4},
            {"buffer": 0, "byteOffset": png_at, "byteLength": png.len()}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": verts, "type": "VEC3",
             "min": [30.0, -0.1, -10.0], "max": [50.0, 0.1, 10.0]},
            {"bufferView": 1, "componentType": 5126, "count": verts, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": verts, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5125, "count": indices, "type": "SCALAR"}
        ]
    });
    let glb = engine_core::gltf::glb_bytes(doc.to_string().as_bytes(), &bin);
    std::fs::write(dir.join(format!("{name}.glb")), glb).map_err(|e| e.to_string())
}

/// `game stream-bench`: time from request to drawn for scenes of 10k, 100k and 1M triangles
/// (each with a 1024² texture), by stage, and the worst frame while streaming against the
/// steady frame (docs/benchmarks.md). Runs the example level's hub as the steady world.
pub fn bench(profile: &str, runs: u32) -> Result<(), String> {
    let profile = crate::render::profile_named(profile)?;
    let ctx = GpuContext::new(&ContextOptions::default()).map_err(|e| e.to_string())?;
    println!("Device: {}\n", ctx.device_name);
    println!("| triangles | file MB | read ms | parse + decode ms | BVH ms | render prep ms | upload MB | upload frames | request → drawn ms | steady frame ms | worst frame while loading ms | worst frame while uploading ms | steady frame with the scene ms | worst render-thread CPU ms while streaming | pipelines made on the render thread while streaming |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for triangles in [10_000u32, 100_000, 1_000_000] {
        let dir = std::env::temp_dir().join(format!(
            "alone-stream-bench-{triangles}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
        write_grid_scene(&dir, "big", triangles)?;
        let hub = Path::new(env!("CARGO_MANIFEST_DIR")).join("../levels/stream/hub.gltf");
        std::fs::copy(&hub, dir.join("hub.gltf")).map_err(|e| e.to_string())?;
        std::fs::write(
            dir.join("level.json"),
            r#"{"scenes": [{"name": "hub", "file": "hub.gltf", "start": true}, {"name": "big", "file": "big.glb"}]}"#,
        )
        .map_err(|e| e.to_string())?;
        let mut results: Vec<[f64; 14]> = Vec::new();
        for _ in 0..runs.max(1) {
            let manifest =
                LevelManifest::load(&dir.join("level.json")).map_err(|e| e.to_string())?;
            let mut renderer =
                Renderer::empty(&ctx, profile, Default::default()).map_err(|e| e.to_string())?;
            let mut world = World::new(
                manifest,
                Some((renderer.config().clone(), renderer.kinds().clone())),
                2,
                Timing::AsSoonAsDone,
            );
            let eye = Vec3::new(40.0, 12.0, 18.0);
            let camera = CameraSetup {
                view: engine_core::math::camera::rh::view::look_at_mat4(
                    eye,
                    Vec3::new(20.0, 0.0, 0.0),
                    Vec3::Y,
                ),
                proj: CameraSetup::vulkan_perspective(0.9, 16.0 / 9.0, 0.1, 200.0),
                position: eye,
            };
            let settings = FrameSettings {
                width: 320,
                height: 180,
                read_hdr: false,
                ..Default::default()
            };
            // (wall ms of the frame, render-thread CPU ms, pipelines it created).
            let frame = |world: &mut World,
                         renderer: &mut Renderer<'_>|
             -> Result<(f64, f64, u32), String> {
                world.update(Vec3::ZERO, Some(renderer))?;
                let t = Instant::now();
                let list = world.render_list();
                let f = renderer
                    .render_world(&list, &camera, &settings)
                    .map_err(|e| e.to_string())?;
                Ok((
                    t.elapsed().as_secs_f64() * 1e3,
                    f.stats.cpu_ms,
                    f.stats.pipelines_created,
                ))
            };
            // Steady: the hub alone, after warm-up.
            let mut steady = Vec::new();
            for k in 0..30 {
                let (ms, _, _) = frame(&mut world, &mut renderer)?;
                if k >= 10 {
                    steady.push(ms);
                }
            }
            steady.sort_by(f64::total_cmp);
            let steady_ms = steady[steady.len() / 2];
            let start = Instant::now();
            world.streamer.request_load("big");
            let (mut worst_loading, mut worst, mut worst_cpu) = (0.0f64, 0.0f64, 0.0f64);
            let (mut upload_frames, mut created) = (0, 0);
            loop {
                let loading = !world.active.iter().any(|a| a.name == "big");
                let (ms, cpu, made) = frame(&mut world, &mut renderer)?;
                worst_cpu = worst_cpu.max(cpu);
                created += made;
                if loading {
                    worst_loading = worst_loading.max(ms);
                } else {
                    worst = worst.max(ms);
                }
                if let Some(a) = world.active.iter().find(|a| a.name == "big") {
                    upload_frames += 1;
                    if a.render.is_some_and(|id| renderer.is_ready(id)) {
                        let t = start.elapsed().as_secs_f64() * 1e3;
                        // The steady frame with the new scene in it, for comparison.
                        let mut after = Vec::new();
                        for _ in 0..7 {
                            after.push(frame(&mut world, &mut renderer)?.0);
                        }
                        after.sort_by(f64::total_cmp);
                        let after_ms = after[after.len() / 2];
                        let a = world
                            .active
                            .iter()
                            .find(|a| a.name == "big")
                            .expect("active");
                        results.push([
                            a.times.bytes as f64 / 1e6,
                            a.times.read_ms,
                            a.times.parse_ms,
                            a.bvh_ms,
                            a.render_prep_ms,
                            a.upload_bytes as f64 / 1e6,
                            upload_frames as f64,
                            t,
                            steady_ms,
                            worst_loading,
                            worst,
                            after_ms,
                            worst_cpu,
                            created as f64,
                        ]);
                        break;
                    }
                }
                if start.elapsed().as_secs() > 300 {
                    return Err("the scene never became drawn".into());
                }
            }
        }
        let med = |k: usize| {
            let mut v: Vec<f64> = results.iter().map(|r| r[k]).collect();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        println!(
            "| {triangles} | {:.1} | {:.1} | {:.0} | {:.0} | {:.0} | {:.1} | {:.0} | {:.0} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {:.0} |",
            med(0), med(1), med(2), med(3), med(4), med(5), med(6), med(7), med(8), med(9), med(10), med(11), med(12), med(13)
        );
        std::fs::remove_dir_all(&dir).ok();
    }
    Ok(())
}
