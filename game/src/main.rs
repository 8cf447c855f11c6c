//! `game`: the Alone binary. It composes the engine crates and adds little code of its own.

mod bake;
mod gravity;
mod ik_demo;
mod inspect;
mod level;
mod play;
mod play_bench;
mod player_demo;
mod present;
mod puzzle;
mod render;
mod replay;
mod robot;
mod sim;
mod stream_demo;
mod surfaces;
mod view;
mod vignette;
mod world;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "game",
    version,
    about = "Alone: a gravity-puzzle game on the Alone engine"
)]
struct Cli {
    /// Folder external files (buffers, textures) of the scenes read must lie in (default: each
    /// scene file's own folder). Paths leaving it are refused.
    #[arg(long, global = true)]
    asset_root: Option<std::path::PathBuf>,
    #[command(subcommand)]
    command: Command,
}

/// The `--asset-root` of this run.
static ASSET_ROOT: std::sync::OnceLock<Option<std::path::PathBuf>> = std::sync::OnceLock::new();

/// Imports a scene file inside this run's asset root.
pub fn load_scene_file(
    path: &std::path::Path,
) -> Result<engine_core::scene::SceneAsset, engine_core::ImportError> {
    let root = ASSET_ROOT.get().and_then(|r| r.as_deref());
    engine_core::gltf::load_file_in(path, root)
}

#[derive(Subcommand)]
enum Command {
    /// Print what a glTF/GLB file contains, scene by scene (counts, bounds, warnings).
    Inspect {
        /// The .gltf or .glb file.
        file: std::path::PathBuf,
        /// Print JSON (keys documented in docs/inspect.md) instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Bake lightmaps for every scene of a glTF/GLB file, or of every file of a level
    /// (level.json): 32-bit float OpenEXR atlases of the irradiance and <stem>.bake.json,
    /// beside each file (where `render`, `view` and `play` find them) or in --out
    /// (docs/baking.md). Unchanged scenes are skipped.
    Bake {
        /// The .gltf or .glb file, or a level.json.
        file: std::path::PathBuf,
        /// Folder for the .exr files (created if missing; default: the file's folder).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Lightmap texels per metre (lowered if the atlas would exceed 4096 texels a side).
        #[arg(long, default_value_t = 8.0)]
        density: f32,
        /// Paths per texel.
        #[arg(long, default_value_t = 64)]
        samples: u32,
        /// The random seed (the same seed gives the same bytes).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The sky's constant radiance, linear RGB, display-relative like the renderer's
        /// ambient term (default: that term, 0.1).
        #[arg(long, num_args = 3)]
        sky: Option<Vec<f32>>,
        /// Bake every scene, even those whose inputs did not change since the last bake.
        #[arg(long)]
        force: bool,
        /// Metres between light probes over the static geometry (0: no probes).
        #[arg(long, default_value_t = 1.0)]
        probe_spacing: f32,
        /// Directions traced per light probe.
        #[arg(long, default_value_t = 256)]
        probe_samples: u32,
        /// Keep the lightmap's Monte Carlo noise (no bilateral denoising).
        #[arg(long)]
        no_denoise: bool,
    },
    /// Draw the robot walking over a box edge onto its side (PNG frames and an overview).
    IkDemo {
        /// Folder for frame_NNN.png and overview.png (created if missing).
        #[arg(long)]
        out: std::path::PathBuf,
        /// Seconds to simulate.
        #[arg(long, default_value_t = 8.0)]
        seconds: f32,
        /// Seconds between frames written.
        #[arg(long, default_value_t = 0.25)]
        every: f32,
    },
    /// Render one frame of a scene headless to a PNG (docs/rendering.md).
    Render {
        /// The .gltf or .glb file.
        scene: std::path::PathBuf,
        /// The PNG to write (sRGB).
        #[arg(long)]
        out: std::path::PathBuf,
        /// Also write the linear HDR frame as OpenEXR.
        #[arg(long)]
        exr: Option<std::path::PathBuf>,
        /// Frame size WxH.
        #[arg(long, value_parser = render::parse_size, default_value = "640x360")]
        size: (u32, u32),
        /// Write draws, triangles, pipelines and validation messages as JSON.
        #[arg(long)]
        stats: Option<std::path::PathBuf>,
        /// Run with VK_LAYER_KHRONOS_validation (fails on any warning or error).
        #[arg(long)]
        validation: bool,
        /// Platform profile: pc or switch.
        #[arg(long, default_value = "pc")]
        profile: String,
        /// `auto` (framing the scene's bounds; the default when the file has no camera) or the
        /// index of a camera node of the scene (the default is camera 0 when it has one).
        #[arg(long)]
        camera: Option<String>,
        /// Draw a sky gradient behind the scene instead of the constant background.
        #[arg(long)]
        sky: bool,
        /// Draw this equirectangular OpenEXR panorama as the skybox.
        #[arg(long)]
        sky_exr: Option<std::path::PathBuf>,
        /// Release build behaviour: skip unsupported materials instead of drawing magenta.
        #[arg(long)]
        release: bool,
        /// Darken the corners (0 to 1): the example post effect in game/src/vignette.rs.
        #[arg(long, default_value_t = 0.0)]
        vignette: f32,
        /// Seconds on the frame's clock (animated shaders such as GeneratorEnergy).
        #[arg(long, default_value_t = 0.0)]
        time: f32,
        /// Post-FX settings (JSON, a `post_fx` object) overriding the level's.
        #[arg(long)]
        post_fx: Option<std::path::PathBuf>,
        /// No post effects: exposure 1, clamp and encode only.
        #[arg(long)]
        no_post_fx: bool,
        /// MSAA samples of the scene passes: 1 (none, the default), 2 or 4 (what the profile
        /// and the device allow).
        #[arg(long, default_value_t = 1)]
        msaa: u32,
    },
    /// Open a window on a scene with a fly camera (WASD, Q/E, Shift, mouse button + drag to
    /// look, Escape).
    View {
        /// The .gltf or .glb file.
        scene: std::path::PathBuf,
        /// Window size WxH.
        #[arg(long, value_parser = render::parse_size, default_value = "960x540")]
        size: (u32, u32),
        /// Platform profile: pc or switch.
        #[arg(long, default_value = "pc")]
        profile: String,
        /// Run with VK_LAYER_KHRONOS_validation (fails on any warning or error).
        #[arg(long)]
        validation: bool,
        /// Quit after this many presented frames (prints `frame N WxH` for each).
        #[arg(long)]
        frames: Option<u64>,
        /// Resize the window at a frame: FRAME:WxH (repeatable).
        #[arg(long, value_parser = view::parse_resize)]
        resize_at: Vec<(u64, (u32, u32))>,
        /// Minimise the window at this frame and restore it 10 frames later.
        #[arg(long)]
        minimise_at: Option<u64>,
        /// From this redraw on, report a zero window size for 10 redraws (what a minimised
        /// window reports on Windows and Wayland).
        #[arg(long)]
        zero_size_at: Option<u64>,
        /// Sleep this long after each frame (scripted runs).
        #[arg(long, default_value_t = 0)]
        frame_delay_ms: u64,
        /// After presenting this frame, wait for the GPU, print `paused at frame N` and wait
        /// for a line on standard input before going on (tests take screenshots there).
        #[arg(long)]
        pause_at: Option<u64>,
        /// Write frames presented, swapchain recreations, extents and validation messages.
        #[arg(long)]
        stats: Option<std::path::PathBuf>,
        /// Draw the sky gradient.
        #[arg(long)]
        sky: bool,
        /// Post-FX settings (JSON, a `post_fx` object) overriding the level's.
        #[arg(long)]
        post_fx: Option<std::path::PathBuf>,
        /// MSAA samples of the scene passes: 1 (none), 2 or 4 (what the profile and device
        /// allow).
        #[arg(long, default_value_t = 1)]
        msaa: u32,
    },
    /// Play a level in a window (docs/game.md: controls), e.g. `game play
    /// levels/level1/level.json`; `--record inputs.json` saves every step's input. With
    /// `--replay inputs.json --headless --out dir/` a replay runs without a window, writing a
    /// frame every --every steps, a contact sheet, state.json and the final state's hash.
    Play {
        /// The level: a level.json manifest or one glTF file (not needed with --replay).
        level: Option<std::path::PathBuf>,
        /// Save every step's input to this replay file on exit.
        #[arg(long)]
        record: Option<std::path::PathBuf>,
        /// Close the window after this many frames.
        #[arg(long)]
        frames: Option<u64>,
        /// The replay to run (it names its level, spawn and every step's input).
        #[arg(long)]
        replay: Option<std::path::PathBuf>,
        /// Without a window.
        #[arg(long)]
        headless: bool,
        /// Folder for the frames and state.json (created if missing).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Steps between frames written (60 a second).
        #[arg(long, default_value_t = 30)]
        every: u64,
        /// Frame size WxH (default 320x180 headless, 1280x720 in a window).
        #[arg(long, value_parser = render::parse_size)]
        size: Option<(u32, u32)>,
        /// Platform profile: pc or switch.
        #[arg(long, default_value = "pc")]
        profile: String,
        /// Run with VK_LAYER_KHRONOS_validation (fails on any warning or error).
        #[arg(long)]
        validation: bool,
        /// Draw the robot's bones and axes as lines over its model.
        #[arg(long)]
        lines: bool,
    },
    /// Check a multi-scene level: every scene loads, volumes name real scenes, references find
    /// their targets, no GUID is in two scenes (docs/level-format.md). Exit 1 on a problem.
    CheckLevel {
        /// The level manifest (level.json).
        manifest: std::path::PathBuf,
    },
    /// Walk a camera through a multi-scene level headless while scenes stream in and out:
    /// frames, frames.csv and timeline.png in --out.
    StreamDemo {
        /// The level manifest (level.json).
        manifest: std::path::PathBuf,
        /// Folder for the output (created if missing).
        #[arg(long)]
        out: std::path::PathBuf,
        /// Frames to draw.
        #[arg(long, default_value_t = 240)]
        frames: u32,
        /// Write a picture every this many frames.
        #[arg(long, default_value_t = 30)]
        every: u32,
        /// Frame size WxH.
        #[arg(long, value_parser = render::parse_size, default_value = "320x180")]
        size: (u32, u32),
        /// Platform profile: pc or switch.
        #[arg(long, default_value = "pc")]
        profile: String,
        /// Enable the Vulkan validation layer (fails on any message).
        #[arg(long)]
        validation: bool,
    },
    /// Time streaming scenes of 10k, 100k and 1M triangles in, by stage (build with --release).
    StreamBench {
        /// Platform profile: pc or switch.
        #[arg(long, default_value = "pc")]
        profile: String,
        /// Runs per size (the table gives medians).
        #[arg(long, default_value_t = 3)]
        runs: u32,
    },
    /// CPU ms per frame of level 1 by part (streaming, world, locomotion; presenter, render
    /// submission, whole frame) over the committed replay (docs/benchmarks.md).
    PlayBench {
        /// The replay to time.
        #[arg(long, default_value = "levels/level1/complete.replay.json")]
        replay: std::path::PathBuf,
        /// Runs after a warm-up run (the table gives medians and ranges).
        #[arg(long, default_value_t = 5)]
        runs: u32,
        /// Frame size WxH of the rendered phase.
        #[arg(long, value_parser = render::parse_size, default_value = "640x360")]
        size: (u32, u32),
        /// A frame every this many steps in the rendered phase.
        #[arg(long, default_value_t = 10)]
        every: u64,
        /// Platform profile: pc or switch.
        #[arg(long, default_value = "pc")]
        profile: String,
    },
    /// Plot the sphere player walking round a box planet (trajectory.png).
    PlayerDemo {
        /// Folder for trajectory.png (created if missing).
        #[arg(long)]
        out: std::path::PathBuf,
        /// Seconds to simulate.
        #[arg(long, default_value_t = 7.0)]
        seconds: f32,
    },
    /// Probe a level's gravity field: JSON at points, and/or a picture of a slice.
    Gravity {
        /// The level (.gltf or .glb) whose nodes carry extras.gravity (docs/level-format.md).
        level: std::path::PathBuf,
        /// A point x,y,z to sample (repeat for several).
        #[arg(long, value_parser = gravity::parse_vec3, allow_hyphen_values = true)]
        at: Vec<engine_core::math::Vec3>,
        /// The up to report where the field is zero (the caller's previous up).
        #[arg(long, value_parser = gravity::parse_vec3, allow_hyphen_values = true, default_value = "0,1,0")]
        up: engine_core::math::Vec3,
        /// The plane to draw: x=<offset>, y=<offset> or z=<offset>.
        #[arg(long, value_parser = gravity::parse_slice, allow_hyphen_values = true, requires = "out")]
        slice: Option<(engine_physics::gravity::slice::Axis, f32)>,
        /// The PNG to write the slice to.
        #[arg(long, requires = "slice")]
        out: Option<std::path::PathBuf>,
        /// Pixels along the picture's longer side.
        #[arg(long, default_value_t = 512)]
        size: u32,
        /// Plane coordinates u0,v0,u1,v1 to draw (default: frame every source crossing it).
        #[arg(long, value_parser = gravity::parse_extent, allow_hyphen_values = true)]
        extent: Option<(engine_core::math::Vec2, engine_core::math::Vec2)>,
    },
}

/// Makes `--out`'s folder (and its parents), or says plainly why not: a path naming an existing
/// file is not taken as a folder.
/// A text file of at most `limit` bytes (its size checked before anything is read).
pub(crate) fn read_text(path: &std::path::Path, limit: u64) -> Result<String, String> {
    let len = std::fs::metadata(path)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .len();
    if len > limit {
        return Err(format!(
            "{}: {len} bytes, more than the {limit} this file may have",
            path.display()
        ));
    }
    std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))
}

pub(crate) fn out_folder(path: &std::path::Path) -> Result<(), String> {
    if path.exists() && !path.is_dir() {
        return Err(format!(
            "--out {}: that is a file; --out names a folder (created if missing)",
            path.display()
        ));
    }
    std::fs::create_dir_all(path)
        .map_err(|e| format!("--out {}: cannot create the folder: {e}", path.display()))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let _ = ASSET_ROOT.set(cli.asset_root.clone());
    let result = match cli.command {
        Command::Inspect { file, json } => inspect::run(&file, json),
        Command::Bake {
            file,
            out,
            density,
            samples,
            seed,
            sky,
            force,
            probe_spacing,
            probe_samples,
            no_denoise,
        } => bake::run_level(
            &file,
            &bake::Options {
                out,
                density,
                samples,
                seed,
                sky: sky.map(|s| [s[0], s[1], s[2]]),
                force,
                probe_spacing,
                probe_samples,
                no_denoise,
            },
        )
        .map(|o| {
            eprintln!(
                "wrote {} lightmap(s), {} scene(s) unchanged",
                o.written.len(),
                o.unchanged.len()
            );
        }),
        Command::IkDemo {
            out,
            seconds,
            every,
        } => ik_demo::run(&out, seconds, every).map(|files| {
            eprintln!("wrote {} files to {}", files.len(), out.display());
        }),
        Command::Render {
            scene,
            out,
            exr,
            size,
            stats,
            validation,
            profile,
            camera,
            sky,
            sky_exr,
            release,
            vignette,
            time,
            post_fx,
            no_post_fx,
            msaa,
        } => render::run(render::RenderArgs {
            scene: &scene,
            out: &out,
            exr: exr.as_deref(),
            size,
            stats: stats.as_deref(),
            validation,
            profile: &profile,
            camera: camera.as_deref(),
            sky,
            sky_exr: sky_exr.as_deref(),
            release,
            vignette,
            time,
            post_fx: post_fx.as_deref(),
            no_post_fx,
            msaa,
        }),
        Command::View {
            scene,
            size,
            profile,
            validation,
            frames,
            resize_at,
            minimise_at,
            zero_size_at,
            frame_delay_ms,
            pause_at,
            stats,
            sky,
            post_fx,
            msaa,
        } => view::run(view::ViewArgs {
            scene: &scene,
            size,
            profile: &profile,
            validation,
            frames,
            resize_at,
            minimise_at,
            zero_size_at,
            frame_delay_ms,
            pause_at,
            stats: stats.as_deref(),
            sky,
            post_fx: post_fx.as_deref(),
            msaa,
        }),
        Command::Play {
            replay,
            headless,
            out,
            every,
            size,
            profile,
            validation,
            lines,
            level,
            record,
            frames,
        } => match (replay, headless, out) {
            (Some(replay), true, Some(out)) => replay::headless(replay::HeadlessArgs {
                replay: &replay,
                out: &out,
                every,
                size: size.unwrap_or((320, 180)),
                profile: &profile,
                validation,
                lines,
            })
            .map(|_| ()),
            (replay, false, None) => play::run(play::PlayArgs {
                level: level.as_deref(),
                size: size.unwrap_or((1280, 720)),
                profile: &profile,
                validation,
                record: record.as_deref(),
                replay: replay.as_deref(),
                frames,
            }),
            (None, true, _) => Err("--headless runs a replay: give --replay FILE".into()),
            (_, true, None) => Err("--headless needs --out DIR for its frames".into()),
            (_, false, Some(_)) => Err("--out is for --headless runs".into()),
        },
        Command::CheckLevel { manifest } => stream_demo::check(&manifest),
        Command::StreamBench { profile, runs } => stream_demo::bench(&profile, runs),
        Command::PlayBench {
            replay,
            runs,
            size,
            every,
            profile,
        } => play_bench::run(&replay, runs, size, every, &profile),
        Command::StreamDemo {
            manifest,
            out,
            frames,
            every,
            size,
            profile,
            validation,
        } => stream_demo::run(stream_demo::DemoArgs {
            manifest: &manifest,
            out: &out,
            frames,
            every,
            size,
            profile: &profile,
            validation,
        }),
        Command::PlayerDemo { out, seconds } => player_demo::run(&out, seconds).map(|file| {
            eprintln!("wrote {}", file.display());
        }),
        Command::Gravity {
            level,
            at,
            up,
            slice,
            out,
            size,
            extent,
        } => gravity::run(
            &level,
            &at,
            up,
            slice
                .zip(out)
                .map(|((axis, offset), out)| gravity::SliceArgs {
                    axis,
                    offset,
                    out,
                    size,
                    extent,
                }),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
