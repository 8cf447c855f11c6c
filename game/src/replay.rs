//! Replays: a level, where the robot starts, and the inputs of every step — what
//! `game play --replay file --headless --out dir` runs without a window, writing a frame every
//! k steps and the final state's hash (docs/game.md). The same file gives the same hash on
//! every machine that computes f32 the same way (the simulation is one thread, fixed order).

use std::path::{Path, PathBuf};

use engine_core::math::Vec3;
use engine_render::{FrameSettings, GizmoLine, Renderer, RendererOptions};

use crate::sim::{Sim, StepInput};

/// The largest replay file read (its size checked before it is read).
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// The most frames the contact sheet shows (the first ones).
pub const MAX_SHEET_FRAMES: usize = 64;

/// The most steps a replay may hold (an hour at 60 Hz): checked before anything is run.
pub const MAX_STEPS: u64 = 60 * 60 * 60;

/// One entry of a replay's inputs: a step input held for `repeat` steps. Its fields are
/// `StepInput`'s written out again: `#[serde(flatten)]` would not refuse an unknown key (a
/// typo such as `fwd` must be an error, not an input of nothing; tested).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Held {
    #[serde(default = "one")]
    pub repeat: u32,
    #[serde(default)]
    pub forward: f32,
    #[serde(default)]
    pub right: f32,
    #[serde(default)]
    pub turn: f32,
    #[serde(default)]
    pub jump: bool,
    #[serde(default)]
    pub interact: bool,
}

fn one() -> u32 {
    1
}

impl Held {
    pub fn input(&self) -> StepInput {
        StepInput {
            forward: self.forward,
            right: self.right,
            turn: self.turn,
            jump: self.jump,
            interact: self.interact,
        }
    }
}

/// A replay file.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Replay {
    /// The level's glTF, relative to the replay file.
    pub level: String,
    /// The robot sphere's centre at the start, and the camera's forward (default: the level's
    /// `spawn` node; `forward` default −Z).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spawn: Option<[f32; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forward: Option<[f32; 3]>,
    pub inputs: Vec<Held>,
}

impl Replay {
    pub fn load(path: &Path) -> Result<Replay, String> {
        let text = crate::read_text(path, MAX_FILE_BYTES)?;
        let r: Replay =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let steps: u64 = r.inputs.iter().map(|h| h.repeat as u64).sum();
        if steps > MAX_STEPS {
            return Err(format!(
                "{}: {steps} steps, more than the {MAX_STEPS} a replay may hold",
                path.display()
            ));
        }
        let finite = r
            .spawn
            .iter()
            .chain(&r.forward)
            .flatten()
            .all(|v| v.is_finite());
        let zero = r
            .forward
            .is_some_and(|f| Vec3::from(f).length_squared() < 1e-12);
        if !finite || zero {
            return Err(format!(
                "{}: spawn and forward must be finite, forward not zero",
                path.display()
            ));
        }
        Ok(r)
    }

    pub fn steps(&self) -> u64 {
        self.inputs.iter().map(|h| h.repeat as u64).sum()
    }

    /// Every step's input, in order.
    pub fn each(&self) -> impl Iterator<Item = StepInput> + '_ {
        self.inputs
            .iter()
            .flat_map(|h| std::iter::repeat_n(h.input(), h.repeat as usize))
    }
}

/// What a headless replay did.
#[derive(Debug, serde::Serialize)]
pub struct Outcome {
    pub steps: u64,
    pub hash: String,
    pub position: [f32; 3],
    pub up: [f32; 3],
    pub frames: Vec<PathBuf>,
    /// Whether the robot reached an exit, and how often it respawned.
    pub completed: bool,
    pub respawns: u32,
    /// Where each crate ended.
    pub props: Vec<(String, [f32; 3])>,
    /// CPU ms of a simulation step (player, locomotion and IK, camera): median and max over
    /// the run (rendering not included).
    pub step_ms_median: f64,
    pub step_ms_p99: f64,
    pub step_ms_max: f64,
    /// The step that took `step_ms_max` (1-based).
    pub slowest_step: u64,
}

/// The simulation of the replay's level (a `level.json` or one glTF file, relative to the
/// replay) at the replay's spawn, else the level's. `render`: the renderer's configuration
/// and kinds, for the workers to prepare its upload data.
pub fn sim_of(
    replay: &Replay,
    replay_path: &Path,
    render: Option<(
        engine_render::profile::RenderConfig,
        engine_render::MaterialRegistry,
    )>,
) -> Result<Sim, String> {
    let level = replay_path
        .parent()
        .unwrap_or(Path::new("."))
        .join(&replay.level);
    let spawn = replay.spawn.map(|p| crate::puzzle::Spawn {
        position: Vec3::from(p),
        forward: Vec3::from(replay.forward.unwrap_or([0.0, 0.0, -1.0])),
    });
    Sim::from_level(&level, spawn, render, 1)
}

/// The robot as lines (legs, the body's up and heading): what `--lines` draws over its model.
pub fn robot_lines(sim: &Sim) -> Vec<GizmoLine> {
    let mut lines = Vec::new();
    let leg = [1.0, 0.55, 0.1, 1.0];
    for l in &sim.robot.legs {
        for w in l.pose.joints.windows(2) {
            lines.push(GizmoLine {
                a: w[0],
                b: w[1],
                color: leg,
            });
        }
    }
    let body = sim.robot.body_position;
    let up = sim.robot.body_up();
    lines.push(GizmoLine {
        a: body,
        b: body + up * 0.25,
        color: [0.2, 1.0, 0.3, 1.0],
    });
    lines.push(GizmoLine {
        a: body,
        b: body + sim.heading * 0.25,
        color: [0.2, 0.5, 1.0, 1.0],
    });
    lines
}

pub struct HeadlessArgs<'a> {
    pub replay: &'a Path,
    pub out: &'a Path,
    pub every: u64,
    pub size: (u32, u32),
    pub profile: &'a str,
    pub validation: bool,
    /// Draw the legs' bones and the body's axes as lines over the model.
    pub lines: bool,
}

/// Runs a replay without a window: a frame every `every` steps (and the last), the state
/// hash at the end (printed, and in `state.json`).
pub fn headless(a: HeadlessArgs<'_>) -> Result<Outcome, String> {
    let replay = Replay::load(a.replay)?;
    crate::out_folder(a.out)?;
    let profile = crate::render::profile_named(a.profile)?;
    let ctx = engine_render::vk::GpuContext::new(&engine_render::vk::ContextOptions {
        validation: a.validation,
        device_name: std::env::var("ALONE_GPU").ok(),
        ..Default::default()
    })
    .map_err(|e| e.to_string())?;
    let messages = ctx.validation_messages();
    let mut renderer =
        Renderer::empty(&ctx, profile, RendererOptions::default()).map_err(|e| e.to_string())?;
    let render = Some((renderer.config().clone(), renderer.kinds().clone()));
    let mut sim = sim_of(&replay, a.replay, render)?;
    let mut presenter = crate::present::Presenter::new(&mut renderer)?;
    presenter.sync(&mut sim, &mut renderer, true)?;
    let (w, h) = a.size;
    let settings = FrameSettings {
        width: w,
        height: h,
        background: crate::render::BACKGROUND,
        sky: Some(engine_render::Sky::Gradient(crate::render::SKY)),
        read_hdr: false,
        ..Default::default()
    };
    let aspect = w as f32 / h as f32;
    let lines = a.lines;
    let mut frames = Vec::new();
    let mut thumbs = Vec::new();
    let mut draw = |sim: &mut Sim, renderer: &mut Renderer<'_>| -> Result<(), String> {
        presenter.sync(sim, renderer, false)?;
        let camera = crate::present::follow_camera(sim, aspect);
        renderer.gizmos.before_fx = if lines { robot_lines(sim) } else { Vec::new() };
        renderer.gizmos.after_fx =
            crate::present::hud_lines(&crate::present::hud_text(sim), &camera);
        let world = presenter.world(sim, renderer, 1.0)?;
        let settings = FrameSettings {
            time: crate::present::clock(sim, 1.0),
            ..settings
        };
        let f = renderer
            .render_world(&world, &camera, &settings)
            .map_err(|e| e.to_string())?;
        let file = a.out.join(format!("frame_{:06}.png", sim.steps));
        let canvas = crate::render::canvas_of(&f.ldr);
        canvas.save_png(&file)?;
        frames.push(file);
        if thumbs.len() < MAX_SHEET_FRAMES {
            thumbs.push((format!("step {}", sim.steps), canvas));
        }
        Ok(())
    };
    draw(&mut sim, &mut renderer)?;
    let total = replay.steps();
    let every = a.every.max(1);
    let mut step_ms = Vec::with_capacity(total as usize);
    for (k, input) in replay.each().enumerate() {
        let t = std::time::Instant::now();
        sim.step(&input);
        step_ms.push(t.elapsed().as_secs_f64() * 1e3);
        let n = k as u64 + 1;
        if !sim.is_finite() {
            return Err(format!(
                "the simulation's state is not finite after step {n}"
            ));
        }
        if n % every == 0 || n == total {
            draw(&mut sim, &mut renderer)?;
            eprintln!("replay: step {n} of {total}");
        }
    }
    let sheet = a.out.join("contact_sheet.png");
    crate::render::contact_sheet(&thumbs, 4).save_png(&sheet)?;
    drop(presenter);
    drop(renderer);
    drop(ctx);
    let said = messages.take();
    if !said.is_empty() {
        return Err(format!("{} validation messages: {said:?}", said.len()));
    }
    let mut sorted = step_ms.clone();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let outcome = Outcome {
        step_ms_median: sorted.get(sorted.len() / 2).copied().unwrap_or(0.0),
        step_ms_p99: sorted
            .get((sorted.len() * 99 / 100).min(sorted.len().saturating_sub(1)))
            .copied()
            .unwrap_or(0.0),
        step_ms_max: sorted.last().copied().unwrap_or(0.0),
        slowest_step: step_ms
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(i, _)| i as u64 + 1),
        completed: sim.completed,
        respawns: sim.respawns,
        props: sim
            .props
            .iter()
            .map(|p| (p.name.clone(), p.body.position.to_array()))
            .collect(),
        steps: sim.steps,
        hash: format!("{:016x}", sim.hash()),
        position: sim.player.position.to_array(),
        up: sim.player.up.to_array(),
        frames,
    };
    std::fs::write(
        a.out.join("state.json"),
        serde_json::to_string_pretty(&outcome).map_err(|e| e.to_string())?,
    )
    .map_err(|e| format!("{}: {e}", a.out.display()))?;
    println!("final state hash {}", outcome.hash);
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replay_files_expand_their_repeats_and_refuse_what_they_cannot_hold() {
        let dir = std::env::temp_dir().join(format!("alone-replay-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("r.json");
        std::fs::write(
            &file,
            r#"{"level": "l.gltf", "spawn": [0, 1, 0], "forward": [0, 0, -1],
                "inputs": [{"repeat": 3, "forward": 1}, {"jump": true}]}"#,
        )
        .unwrap();
        let r = Replay::load(&file).unwrap();
        assert_eq!(r.steps(), 4);
        let all: Vec<StepInput> = r.each().collect();
        assert_eq!(all[2].forward, 1.0);
        assert!(all[3].jump && all[3].forward == 0.0);
        // Larger than a replay may be: refused from its size, before it is read.
        let big = dir.join("big.json");
        let f = std::fs::File::create(&big).unwrap();
        f.set_len(MAX_FILE_BYTES + 1).unwrap();
        let e = Replay::load(&big).unwrap_err();
        assert!(e.contains("more than the"), "{e}");
        for bad in [
            r#"{"level": "l", "spawn": [0, 1, 0], "forward": [0, 0, 0], "inputs": []}"#,
            r#"{"level": "l", "spawn": [0, 1, 0], "forward": [0, 0, 1], "inputs": [{"fwd": 1}]}"#,
            r#"{"level": "l", "spawn": [0, 1, 0], "forward": [0, 0, 1], "inputs": [{"repeat": 4294967295}, {"repeat": 4294967295}]}"#,
        ] {
            std::fs::write(&file, bad).unwrap();
            assert!(Replay::load(&file).is_err(), "{bad}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
