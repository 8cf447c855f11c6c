//! `game view <scene>`: a window drawing the scene with the same renderer as `game render`,
//! with a fly camera (WASD to move, Q/E down/up, Shift faster, mouse with a button held to
//! look, Escape to quit).
//!
//! For tests and scripted checks: `--frames N` quits after N presented frames and prints
//! `frame <n> <w>x<h>` per presented frame; `--resize-at FRAME:WxH`, `--minimise-at FRAME`
//! and `--zero-size-at FRAME` drive the window; `--stats file.json` writes what happened.

use std::path::Path;
use std::time::{Duration, Instant};

use engine_core::math::Vec3;
use engine_core::scene::SceneAsset;
use engine_render::camera::CameraSetup;
use engine_render::profile::Profile;
use engine_render::vk::{ContextOptions, GpuContext, WindowTarget};
use engine_render::{FrameSettings, Renderer, RendererOptions};
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{DeviceEvent, DeviceId, ElementState, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

pub struct ViewArgs<'a> {
    pub scene: &'a Path,
    pub size: (u32, u32),
    pub profile: &'a str,
    pub validation: bool,
    pub frames: Option<u64>,
    pub resize_at: Vec<(u64, (u32, u32))>,
    pub minimise_at: Option<u64>,
    pub zero_size_at: Option<u64>,
    pub frame_delay_ms: u64,
    pub pause_at: Option<u64>,
    pub stats: Option<&'a Path>,
    pub sky: bool,
    /// Post-FX settings (JSON) overriding the level's.
    pub post_fx: Option<&'a Path>,
    /// MSAA samples of the scene passes (1: none).
    pub msaa: u32,
}

/// The post-FX keys of `game view` (docs/rendering.md): B bloom, T the next tone curve,
/// F FXAA, G grading, X the physical exposure, Z auto exposure — each on or off against the
/// level's own
/// settings `level`. Returns whether `key` is one of them.
pub fn post_fx_key(
    key: KeyCode,
    now: &mut engine_render::post_fx::PostFxSettings,
    level: &engine_render::post_fx::PostFxSettings,
) -> bool {
    use engine_render::post_fx::{
        BloomMode, BloomSettings, FxaaQuality, GradingSettings, ToneMapping,
    };
    match key {
        KeyCode::KeyB => {
            now.bloom = if now.bloom.mode.is_some() {
                BloomSettings::off()
            } else if level.bloom.mode.is_some() {
                level.bloom
            } else {
                BloomSettings {
                    mode: Some(BloomMode::Scattering),
                    ..BloomSettings::modest()
                }
            }
        }
        KeyCode::KeyT => {
            let all = ToneMapping::ALL;
            let i = all.iter().position(|t| *t == now.tone_mapping).unwrap_or(0);
            now.tone_mapping = all[(i + 1) % all.len()];
        }
        KeyCode::KeyF => {
            now.fxaa = match now.fxaa {
                Some(_) => None,
                None => level.fxaa.or(Some(FxaaQuality::Medium)),
            }
        }
        KeyCode::KeyG => {
            now.grading = if now.grading.is_identity() {
                level.grading
            } else {
                GradingSettings::IDENTITY
            }
        }
        KeyCode::KeyX => {
            now.exposure.ev100 = match now.exposure.ev100 {
                Some(_) => None,
                None => level
                    .exposure
                    .ev100
                    .or(Some(engine_render::post_fx::settings::PHYSICAL_EV100)),
            }
        }
        KeyCode::KeyZ => {
            now.exposure.auto = match now.exposure.auto {
                Some(_) => None,
                None => Some(level.exposure.auto.unwrap_or_default()),
            }
        }
        _ => return false,
    }
    true
}

/// `FRAME:WxH`.
pub fn parse_resize(s: &str) -> Result<(u64, (u32, u32)), String> {
    let (f, size) = s
        .split_once(':')
        .ok_or_else(|| format!("expected FRAME:WxH, got {s:?}"))?;
    let frame = f
        .parse::<u64>()
        .map_err(|_| format!("{f:?} in {s:?} is not a frame number"))?;
    Ok((frame, crate::render::parse_size(size)?))
}

/// A camera that flies: position, yaw about +Y (0 looks along −Z), pitch.
#[derive(Debug, Clone, Copy)]
struct FlyCamera {
    position: Vec3,
    yaw: f32,
    pitch: f32,
    speed: f32,
    /// Vertical field of view (radians).
    fov: f32,
}

impl FlyCamera {
    /// The fly camera where `setup` looks from: its position, yaw and pitch of its view
    /// direction (the fly camera keeps +Y up, so a roll is dropped), and its vertical field of
    /// view when it is a perspective one (else 45°).
    fn from_setup(setup: &CameraSetup, speed: f32) -> FlyCamera {
        let world = setup.view.inverse();
        let f = (-world.z_axis.truncate()).normalize_or_zero();
        let f = if f == Vec3::ZERO { -Vec3::Z } else { f };
        let perspective = setup.proj.w_axis.w == 0.0 && setup.proj.y_axis.y != 0.0;
        FlyCamera {
            position: setup.position,
            yaw: (-f.x).atan2(-f.z),
            pitch: f.y.clamp(-1.0, 1.0).asin().clamp(-1.5, 1.5),
            speed,
            fov: if perspective {
                2.0 * (1.0 / setup.proj.y_axis.y.abs()).atan()
            } else {
                45f32.to_radians()
            },
        }
    }

    fn forward(&self) -> Vec3 {
        Vec3::new(
            -self.yaw.sin() * self.pitch.cos(),
            self.pitch.sin(),
            -self.yaw.cos() * self.pitch.cos(),
        )
    }

    fn right(&self) -> Vec3 {
        Vec3::new(self.yaw.cos(), 0.0, -self.yaw.sin())
    }

    fn setup(&self, aspect: f32, near: f32, far: f32) -> CameraSetup {
        let view = engine_core::math::camera::rh::view::look_at_mat4(
            self.position,
            self.position + self.forward(),
            Vec3::Y,
        );
        CameraSetup {
            view,
            proj: CameraSetup::vulkan_perspective(self.fov, aspect, near, far),
            position: self.position,
        }
    }
}

#[derive(Default)]
struct Keys {
    forward: bool,
    back: bool,
    left: bool,
    right: bool,
    up: bool,
    down: bool,
    fast: bool,
    looking: bool,
}

/// What the window did, for `--stats`.
#[derive(Default, serde::Serialize)]
struct ViewReport {
    device: String,
    frames_presented: u64,
    /// Redraws that drew nothing (minimised or the swapchain changed under the frame).
    frames_skipped: u64,
    swapchain_recreations: u32,
    /// The distinct extents frames were drawn at, in order.
    extents: Vec<(u32, u32)>,
    validation: bool,
    validation_messages: usize,
    mean_cpu_frame_ms: f64,
    /// The last presented frame's lights and shadows (docs/rendering.md, "Lights and
    /// shadows").
    shadowed_lights: u32,
    cascades: u32,
    shadow_units_used: u32,
    shadow_units_asked: u32,
    /// Shadow tiles (cascades + units) the last frame drew and kept from earlier frames.
    shadow_tiles_rendered: u32,
    shadow_tiles_reused: u32,
    shadow_atlas_bytes: u64,
    /// The post effects of the last frame (tone curve, bloom, FXAA, exposure).
    post_fx: String,
    /// The last frame's draws, and those of materials whose shader the renderer does not
    /// have (magenta in development builds).
    draws: u32,
    unsupported_materials: u32,
}

/// Field order is drop order: the swapchain and surface go before the window they belong to.
struct Live<'a> {
    target: WindowTarget<'a>,
    renderer: Renderer<'a>,
    window: Window,
}

struct App<'a> {
    ctx: &'a GpuContext,
    /// A multi-scene level (the path was a level.json): scenes stream around the camera.
    world: Option<crate::world::World>,
    profile: &'a dyn Profile,
    asset: &'a SceneAsset,
    args: &'a ViewArgs<'a>,
    live: Option<Live<'a>>,
    camera: FlyCamera,
    near_far: (f32, f32),
    keys: Keys,
    last: Instant,
    /// The frame clock's zero (animated shaders).
    started: Instant,
    redraws: u64,
    report: ViewReport,
    cpu_ms_sum: f64,
    error: Option<String>,
    /// The level's post-FX settings and the ones the keys made of them.
    level_post: engine_render::post_fx::PostFxSettings,
    post: engine_render::post_fx::PostFxSettings,
}

impl App<'_> {
    fn fail(&mut self, el: &ActiveEventLoop, e: String) {
        self.error.get_or_insert(e);
        el.exit();
    }

    fn redraw(&mut self, el: &ActiveEventLoop) {
        let dt = self.last.elapsed().as_secs_f32().min(0.1);
        self.last = Instant::now();
        let k = &self.keys;
        let mut v = Vec3::ZERO;
        for (on, dir) in [
            (k.forward, self.camera.forward()),
            (k.back, -self.camera.forward()),
            (k.right, self.camera.right()),
            (k.left, -self.camera.right()),
            (k.up, Vec3::Y),
            (k.down, -Vec3::Y),
        ] {
            if on {
                v += dir;
            }
        }
        let boost = if k.fast { 4.0 } else { 1.0 };
        self.camera.position += v.normalize_or_zero() * self.camera.speed * boost * dt;

        self.redraws += 1;
        let n = self.redraws;
        if let Some(live) = &self.live {
            for (frame, (w, h)) in &self.args.resize_at {
                if *frame == n {
                    let _ = live.window.request_inner_size(PhysicalSize::new(*w, *h));
                }
            }
            if let Some(m) = self.args.minimise_at {
                if m == n {
                    live.window.set_minimized(true);
                }
                if m + 10 == n {
                    live.window.set_minimized(false);
                }
            }
        }
        let Some(live) = self.live.as_mut() else {
            return;
        };
        let Some(scene) = self.asset.main_scene() else {
            return;
        };
        let size = live.window.inner_size();
        // `--zero-size-at`: for 10 redraws report the zero size a minimised window reports on
        // Windows and Wayland (an X server without a window manager ignores minimise
        // requests, so this is how the zero-extent path is exercised under Xvfb).
        let zero = self
            .args
            .zero_size_at
            .is_some_and(|z| (z..z + 10).contains(&n));
        live.target.resize(if zero {
            (0, 0)
        } else {
            (size.width, size.height)
        });
        let aspect = size.width.max(1) as f32 / size.height.max(1) as f32;
        let camera = self.camera.setup(aspect, self.near_far.0, self.near_far.1);
        let settings = FrameSettings {
            sky: self
                .args
                .sky
                .then_some(engine_render::Sky::Gradient(crate::render::SKY)),
            background: crate::render::BACKGROUND,
            read_hdr: false,
            time: self.started.elapsed().as_secs_f32(),
            ..Default::default()
        };
        let result = match self.world.as_mut() {
            Some(world) => match world.update(camera.position, Some(&mut live.renderer)) {
                Ok(_) => {
                    let list = world.render_list();
                    live.renderer.render_world_to_window(
                        &list,
                        &camera,
                        &settings,
                        &mut live.target,
                    )
                }
                Err(e) => return self.fail(el, e),
            },
            None => live.renderer.render_to_window(
                self.asset,
                scene,
                &camera,
                &settings,
                &mut live.target,
            ),
        };
        match result {
            Ok(Some(stats)) => {
                self.report.frames_presented += 1;
                self.cpu_ms_sum += stats.cpu_ms;
                let r = &mut self.report;
                r.shadowed_lights = stats.shadowed_lights;
                r.cascades = stats.cascades;
                r.shadow_units_used = stats.shadow_units_used;
                r.shadow_units_asked = stats.shadow_units_asked;
                r.shadow_tiles_rendered = stats.shadow_tiles_rendered + stats.unit_tiles_rendered;
                r.shadow_tiles_reused = stats.shadow_tiles_reused + stats.unit_tiles_reused;
                r.shadow_atlas_bytes = stats.shadow_atlas_bytes;
                r.draws = stats.draws;
                r.unsupported_materials = stats.unsupported;
                let p = &self.post;
                r.post_fx = format!(
                    "tone {} bloom {} fxaa {} graded {} ev100 {:?} passes {}",
                    p.tone_mapping.name(),
                    p.bloom.mode.is_some(),
                    p.fxaa.is_some(),
                    !p.grading.is_identity(),
                    p.exposure.ev100,
                    stats.passes.join(",")
                );
                if let Some(e) = live.target.extent() {
                    if self.report.extents.last() != Some(&e) {
                        self.report.extents.push(e);
                    }
                    if self.args.frames.is_some() {
                        println!("frame {} {}x{}", self.report.frames_presented, e.0, e.1);
                    }
                }
                if self.args.pause_at == Some(self.report.frames_presented) {
                    // The frame is on screen once the GPU is done with it; then hold still
                    // (nothing else is presented) until told to go on.
                    if let Err(e) = self.ctx.wait_idle() {
                        return self.fail(el, e.to_string());
                    }
                    use std::io::Write;
                    println!("paused at frame {}", self.report.frames_presented);
                    let _ = std::io::stdout().flush();
                    let mut line = String::new();
                    let _ = std::io::stdin().read_line(&mut line);
                }
            }
            Ok(None) => self.report.frames_skipped += 1,
            Err(e) => return self.fail(el, e.to_string()),
        }
        if self.args.frame_delay_ms > 0 {
            std::thread::sleep(Duration::from_millis(self.args.frame_delay_ms));
        }
        if let Some(limit) = self.args.frames {
            if self.report.frames_presented >= limit {
                el.exit();
            }
        }
        // Safety net for scripted runs: a window that never presents must not hang a test.
        if self.args.frames.is_some() && self.redraws > 20 * self.args.frames.unwrap_or(0) + 200 {
            self.fail(
                el,
                format!("only {} frames presented", self.report.frames_presented),
            );
        }
    }
}

impl ApplicationHandler for App<'_> {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.live.is_some() {
            return;
        }
        let (window, target) = match crate::view::open_window(
            el,
            self.ctx,
            &format!("Alone — {}", self.args.scene.display()),
            self.args.size,
        ) {
            Ok(w) => w,
            Err(e) => return self.fail(el, e),
        };
        let Some(scene) = self.asset.main_scene() else {
            return self.fail(el, "the file has no scene".into());
        };
        let options = RendererOptions {
            development: true,
            msaa: self.args.msaa,
            ..Default::default()
        };
        let made = if self.world.is_some() {
            // Scenes arrive through the world's streaming.
            Renderer::empty(self.ctx, self.profile, options)
        } else {
            Renderer::new(self.ctx, self.profile, self.asset, scene, options)
        };
        let mut renderer = match made {
            Ok(r) => r,
            Err(e) => return self.fail(el, e.to_string()),
        };
        renderer.set_post_fx(&self.post);
        self.live = Some(Live {
            target,
            renderer,
            window,
        });
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::Resized(size) => {
                if let Some(live) = self.live.as_mut() {
                    live.target.resize((size.width, size.height));
                }
            }
            WindowEvent::RedrawRequested => self.redraw(el),
            WindowEvent::MouseInput { state, .. } => {
                self.keys.looking = state == ElementState::Pressed;
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let down = event.state == ElementState::Pressed;
                if let PhysicalKey::Code(code) = event.physical_key {
                    if down && !event.repeat && post_fx_key(code, &mut self.post, &self.level_post)
                    {
                        if let Some(live) = self.live.as_mut() {
                            live.renderer.set_post_fx(&self.post);
                        }
                        let p = &self.post;
                        println!(
                            "post FX: tone curve {}, bloom {}, FXAA {}, grading {}, EV100 {}, auto exposure {}",
                            p.tone_mapping.name(),
                            if p.bloom.mode.is_some() { "on" } else { "off" },
                            if p.fxaa.is_some() { "on" } else { "off" },
                            if p.grading.is_identity() { "off" } else { "on" },
                            p.exposure
                                .ev100
                                .map_or("none".into(), |e| format!("{e:.2}")),
                            if p.exposure.auto.is_some() { "on" } else { "off" },
                        );
                    }
                    match code {
                        KeyCode::KeyW => self.keys.forward = down,
                        KeyCode::KeyS => self.keys.back = down,
                        KeyCode::KeyA => self.keys.left = down,
                        KeyCode::KeyD => self.keys.right = down,
                        KeyCode::KeyE => self.keys.up = down,
                        KeyCode::KeyQ => self.keys.down = down,
                        KeyCode::ShiftLeft | KeyCode::ShiftRight => self.keys.fast = down,
                        KeyCode::Escape => el.exit(),
                        _ => {}
                    }
                }
            }
            _ => {}
        }
    }

    fn device_event(&mut self, _el: &ActiveEventLoop, _id: DeviceId, event: DeviceEvent) {
        if let DeviceEvent::MouseMotion { delta } = event {
            if self.keys.looking {
                self.camera.yaw -= delta.0 as f32 * 0.004;
                self.camera.pitch = (self.camera.pitch - delta.1 as f32 * 0.004).clamp(-1.5, 1.5);
            }
        }
    }

    fn about_to_wait(&mut self, _el: &ActiveEventLoop) {
        if let Some(live) = &self.live {
            live.window.request_redraw();
        }
    }
}

/// A window of `size` titled `title` and the swapchain target presenting to it.
pub fn open_window<'c>(
    el: &ActiveEventLoop,
    ctx: &'c GpuContext,
    title: &str,
    size: (u32, u32),
) -> Result<(Window, WindowTarget<'c>), String> {
    let attrs = Window::default_attributes()
        .with_title(title)
        .with_inner_size(PhysicalSize::new(size.0, size.1));
    let window = el
        .create_window(attrs)
        .map_err(|e| format!("creating the window: {e}"))?;
    let (display, handle) = match (window.display_handle(), window.window_handle()) {
        (Ok(d), Ok(w)) => (d.as_raw(), w.as_raw()),
        _ => return Err("the window has no native handles".into()),
    };
    let inner = window.inner_size();
    let target = WindowTarget::new(ctx, display, handle, (inner.width, inner.height))
        .map_err(|e| e.to_string())?;
    Ok((window, target))
}

/// An event loop on the display (polling) and a GPU context that can present to it: what a
/// window of `game view` or `game play` starts from.
pub fn window_context(validation: bool) -> Result<(EventLoop<()>, GpuContext), String> {
    let event_loop =
        EventLoop::new().map_err(|e| format!("no display to open a window on: {e}"))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let display = event_loop
        .display_handle()
        .map_err(|e| e.to_string())?
        .as_raw();
    let ctx = GpuContext::new(&ContextOptions {
        validation,
        device_name: std::env::var("ALONE_GPU").ok(),
        display: Some(display),
    })
    .map_err(|e| e.to_string())?;
    Ok((event_loop, ctx))
}

pub fn run(a: ViewArgs<'_>) -> Result<(), String> {
    let profile = crate::render::profile_named(a.profile)?;
    // A level manifest: stream its scenes around the camera; frame the first start scene.
    let level = if a.scene.extension().is_some_and(|e| e == "json") {
        Some(engine_core::level::LevelManifest::load(a.scene).map_err(|e| e.to_string())?)
    } else {
        None
    };
    let first = match &level {
        Some(m) => m
            .scenes
            .iter()
            .find(|s| s.start)
            .or(m.scenes.first())
            .map(|s| m.folder.join(&s.file))
            .ok_or("the level has no scene")?,
        None => a.scene.to_path_buf(),
    };
    let asset = crate::render::load_drawable(&first)?;
    let scene = asset.main_scene().expect("checked by load_drawable");
    let has_camera = scene.nodes.iter().any(|n| n.camera.is_some());
    let level_post = crate::render::post_fx_settings(scene, has_camera.then_some(0), a.post_fx)
        .map_err(|e| format!("{}: {e}", first.display()))?;
    let (event_loop, ctx) = window_context(a.validation)?;
    let messages = ctx.validation_messages();
    // Start where `game render` looks from — the file's first camera when it has one, else
    // the automatic framing — moving at half the scene's radius a second.
    let bounds = scene.world_aabb(&asset);
    let aspect = a.size.0 as f32 / a.size.1.max(1) as f32;
    let start = match CameraSetup::from_scene(&asset, scene, 0, aspect) {
        Ok(c) if scene.nodes.iter().any(|n| n.camera.is_some()) => c,
        _ => CameraSetup::auto_checked(&bounds, aspect).map_err(|e| e.to_string())?,
    };
    let radius = if bounds.is_empty() {
        1.0
    } else {
        bounds.radius().max(1e-3)
    };
    let world = level.map(|m| {
        let config = profile.config();
        let workers = std::thread::available_parallelism().map_or(1, |n| n.get().clamp(1, 4));
        crate::world::World::new(
            m,
            Some((config, Default::default())),
            workers,
            engine_core::streaming::Timing::AsSoonAsDone,
        )
    });
    let mut app = App {
        ctx: &ctx,
        world,
        profile,
        asset: &asset,
        args: &a,
        live: None,
        camera: FlyCamera::from_setup(&start, radius * 0.5),
        near_far: (radius * 1e-3, radius * 100.0),
        keys: Keys::default(),
        last: Instant::now(),
        started: Instant::now(),
        redraws: 0,
        report: ViewReport {
            device: ctx.device_name.clone(),
            validation: a.validation,
            ..Default::default()
        },
        cpu_ms_sum: 0.0,
        error: None,
        level_post,
        post: level_post,
    };
    let run = event_loop.run_app(&mut app);
    let mut report = std::mem::take(&mut app.report);
    if let Some(live) = &app.live {
        report.swapchain_recreations = live.target.recreations;
    }
    let error = app.error.take();
    report.mean_cpu_frame_ms = app_mean(report.frames_presented, app.cpu_ms_sum);
    drop(app);
    drop(ctx);
    let validation_messages = messages.take();
    report.validation_messages = validation_messages.len();
    for m in &validation_messages {
        eprintln!("validation: {m}");
    }
    if let Some(path) = a.stats {
        std::fs::write(
            path,
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?,
        )
        .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    run.map_err(|e| e.to_string())?;
    if let Some(e) = error {
        return Err(e);
    }
    if validation_messages.is_empty() {
        Ok(())
    } else {
        Err(format!("{} validation messages", validation_messages.len()))
    }
}

fn app_mean(n: u64, sum: f64) -> f64 {
    if n == 0 {
        0.0
    } else {
        sum / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fly_camera_starts_where_a_files_camera_looks_from() {
        // A camera 16 m back and 9 m up, pitched down 27°, turned 30° about +Y (no roll).
        let eye = Vec3::new(3.0, 9.0, 16.0);
        let dir = Vec3::new(
            -(30f32.to_radians()).sin() * (27f32.to_radians()).cos(),
            -(27f32.to_radians()).sin(),
            -(30f32.to_radians()).cos() * (27f32.to_radians()).cos(),
        );
        let setup = CameraSetup {
            view: engine_core::math::camera::rh::view::look_at_mat4(eye, eye + dir, Vec3::Y),
            proj: CameraSetup::vulkan_perspective(0.4, 16.0 / 9.0, 0.1, 100.0),
            position: eye,
        };
        let fly = FlyCamera::from_setup(&setup, 1.0);
        assert!((fly.yaw - 30f32.to_radians()).abs() < 1e-5, "{}", fly.yaw);
        assert!(
            (fly.pitch + 27f32.to_radians()).abs() < 1e-5,
            "{}",
            fly.pitch
        );
        assert!((fly.fov - 0.4).abs() < 1e-5, "{}", fly.fov);
        // Its own view is the file camera's.
        let again = fly.setup(16.0 / 9.0, 0.1, 100.0);
        let (a, b) = (again.view.to_cols_array(), setup.view.to_cols_array());
        assert!(
            a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-4),
            "{a:?} vs {b:?}"
        );
        let pa = again.proj.to_cols_array();
        let pb = setup.proj.to_cols_array();
        assert!(pa.iter().zip(pb).all(|(x, y)| (x - y).abs() < 1e-4));
    }

    #[test]
    fn resize_arguments_parse() {
        assert_eq!(parse_resize("10:320x200"), Ok((10, (320, 200))));
        assert!(parse_resize("x:320x200").is_err());
        assert!(parse_resize("10").is_err());
        assert!(parse_resize("10:0x5").is_err());
    }

    #[test]
    fn the_fly_camera_basis_is_orthonormal_and_starts_down_minus_z() {
        let c = FlyCamera {
            position: Vec3::ZERO,
            yaw: 0.0,
            pitch: 0.0,
            speed: 1.0,
            fov: 45f32.to_radians(),
        };
        assert!((c.forward() - -Vec3::Z).length() < 1e-6);
        assert!((c.right() - Vec3::X).length() < 1e-6);
        for (yaw, pitch) in [(0.3f32, 0.2f32), (-2.0, 1.4), (3.0, -1.5)] {
            let c = FlyCamera { yaw, pitch, ..c };
            assert!((c.forward().length() - 1.0).abs() < 1e-5);
            assert!(c.forward().dot(c.right()).abs() < 1e-5);
            let m = c.setup(1.5, 0.1, 10.0);
            assert!(m.view.is_finite() && m.proj.is_finite());
        }
    }
}
