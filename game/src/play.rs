//! `game play <level>`: the game in a window. The simulation steps at a fixed 60 Hz from real
//! time (at most `MAX_STEPS_PER_FRAME` a frame: a slow frame slows the game rather than
//! spiralling); each frame draws the robot and camera between the last two steps. Input comes
//! from the keyboard and mouse and from gamepads (gilrs), or from a replay file; `--record`
//! writes every step's input as a replay that `game play --replay … --headless` runs to the
//! same final state.

use std::path::Path;
use std::time::Instant;

use engine_render::profile::Profile;
use engine_render::vk::{GpuContext, WindowTarget};
use engine_render::{FrameSettings, Renderer, RendererOptions};
use winit::application::ApplicationHandler;
use winit::event::{DeviceEvent, DeviceId, ElementState, MouseButton, WindowEvent};
use winit::event_loop::ActiveEventLoop;
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

use crate::present::Presenter;
use crate::replay::{Held, Replay};
use crate::sim::{Sim, StepInput, STEP};

/// The most simulation steps one frame runs (a frame slower than 5/60 s slows the game).
pub const MAX_STEPS_PER_FRAME: u32 = 5;

/// Radians the camera turns per mouse count, and per second with the keys or a full stick.
pub const MOUSE_TURN: f32 = 0.004;
pub const TURN_RATE: f32 = 2.5;

/// Sticks read as centred inside this.
pub const DEAD_ZONE: f32 = 0.15;

pub struct PlayArgs<'a> {
    /// The level (a level.json or a glTF file); None with a replay (it names its level).
    pub level: Option<&'a Path>,
    pub size: (u32, u32),
    pub profile: &'a str,
    pub validation: bool,
    /// Write every step's input here on exit.
    pub record: Option<&'a Path>,
    /// Inputs from this replay instead of the devices (the window closes when they end).
    pub replay: Option<&'a Path>,
    /// Close after this many frames (tests, benchmarks).
    pub frames: Option<u64>,
}

/// What the keyboard, mouse and pads hold now.
#[derive(Default)]
struct Devices {
    forward: bool,
    back: bool,
    left: bool,
    right: bool,
    turn_left: bool,
    turn_right: bool,
    jump: bool,
    interact: bool,
    /// Mouse counts not yet turned (consumed by the next step).
    mouse_x: f64,
    dragging: bool,
}

/// One step's input from the devices: keys and the left stick move (the larger of the two on
/// each axis), the mouse (while the left button is held), the arrow keys and the right stick
/// turn; Space or the pad's South button jumps; E or the pad's West button interacts.
fn device_input(d: &mut Devices, pads: Option<&gilrs::Gilrs>) -> StepInput {
    let axis = |pos: bool, neg: bool| (pos as i32 - neg as i32) as f32;
    let mut forward = axis(d.forward, d.back);
    let mut right = axis(d.right, d.left);
    let mut turn = axis(d.turn_right, d.turn_left) * TURN_RATE * STEP;
    turn += (d.mouse_x as f32) * MOUSE_TURN;
    d.mouse_x = 0.0;
    let (mut jump, mut interact) = (d.jump, d.interact);
    if let Some(g) = pads {
        for (_, pad) in g.gamepads() {
            let v = |a: gilrs::Axis| {
                let x = pad.value(a);
                if x.abs() < DEAD_ZONE {
                    0.0
                } else {
                    x
                }
            };
            let (lx, ly, rx) = (
                v(gilrs::Axis::LeftStickX),
                v(gilrs::Axis::LeftStickY),
                v(gilrs::Axis::RightStickX),
            );
            if ly.abs() > forward.abs() {
                forward = ly;
            }
            if lx.abs() > right.abs() {
                right = lx;
            }
            turn += rx * TURN_RATE * STEP;
            jump |= pad.is_pressed(gilrs::Button::South);
            interact |= pad.is_pressed(gilrs::Button::West);
        }
    }
    StepInput {
        forward,
        right,
        turn,
        jump,
        interact,
    }
}

/// Consecutive equal inputs as `repeat`s.
pub fn compress(inputs: &[StepInput]) -> Vec<Held> {
    let mut out: Vec<Held> = Vec::new();
    for i in inputs {
        match out.last_mut() {
            Some(h) if h.input() == *i && h.repeat < u32::MAX => h.repeat += 1,
            _ => out.push(Held {
                repeat: 1,
                forward: i.forward,
                right: i.right,
                turn: i.turn,
                jump: i.jump,
                interact: i.interact,
            }),
        }
    }
    out
}

struct Live<'a> {
    target: WindowTarget<'a>,
    renderer: Renderer<'a>,
    presenter: Presenter,
    window: Window,
}

struct App<'a> {
    ctx: &'a GpuContext,
    profile: &'a dyn Profile,
    args: &'a PlayArgs<'a>,
    sim: Option<Sim>,
    live: Option<Live<'a>>,
    devices: Devices,
    pads: Option<gilrs::Gilrs>,
    scripted: Option<Vec<StepInput>>,
    recorded: Vec<StepInput>,
    /// Real seconds not yet simulated.
    owed: f64,
    last: Instant,
    frames: u64,
    error: Option<String>,
    was_completed: bool,
}

impl App<'_> {
    fn fail(&mut self, el: &ActiveEventLoop, e: String) {
        self.error.get_or_insert(e);
        el.exit();
    }

    fn frame(&mut self, el: &ActiveEventLoop) -> Result<(), String> {
        let (Some(live), Some(sim)) = (self.live.as_mut(), self.sim.as_mut()) else {
            return Ok(());
        };
        if let Some(g) = self.pads.as_mut() {
            while g.next_event().is_some() {}
        }
        let size = live.window.inner_size();
        let aspect = size.width.max(1) as f32 / size.height.max(1) as f32;
        self.owed = (self.owed + self.last.elapsed().as_secs_f64()).min(1.0);
        self.last = Instant::now();
        let mut steps = 0;
        while self.owed >= STEP as f64 && steps < MAX_STEPS_PER_FRAME {
            let input = match &mut self.scripted {
                Some(s) => match s.get(self.recorded.len()) {
                    Some(i) => *i,
                    None => {
                        el.exit();
                        break;
                    }
                },
                None => device_input(&mut self.devices, self.pads.as_ref()),
            };
            live.presenter.before_step(sim, aspect);
            sim.step(&input);
            self.recorded.push(input);
            self.owed -= STEP as f64;
            steps += 1;
        }
        if steps == MAX_STEPS_PER_FRAME {
            self.owed = self.owed.min(STEP as f64);
        }
        if sim.completed && !self.was_completed {
            println!("level complete after {} steps", sim.steps);
            self.was_completed = true;
        }
        let alpha = (self.owed / STEP as f64).clamp(0.0, 1.0) as f32;
        live.presenter.sync(sim, &mut live.renderer, false)?;
        let camera = live.presenter.camera(sim, aspect, alpha);
        live.renderer.gizmos.after_fx =
            crate::present::hud_lines(&crate::present::hud_text(sim), &camera);
        let settings = FrameSettings {
            width: size.width,
            height: size.height,
            background: crate::render::BACKGROUND,
            sky: Some(engine_render::Sky::Gradient(crate::render::SKY)),
            time: crate::present::clock(sim, alpha),
            ..Default::default()
        };
        let world = live.presenter.world(sim, &mut live.renderer, alpha)?;
        live.renderer
            .render_world_to_window(&world, &camera, &settings, &mut live.target)
            .map_err(|e| e.to_string())?;
        self.frames += 1;
        if self.args.frames.is_some_and(|n| self.frames >= n) {
            el.exit();
        }
        Ok(())
    }
}

impl ApplicationHandler for App<'_> {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.live.is_some() {
            return;
        }
        let (window, target) = match crate::view::open_window(el, self.ctx, "Alone", self.args.size)
        {
            Ok(w) => w,
            Err(e) => return self.fail(el, e),
        };
        let made = (|| -> Result<(Renderer<'_>, Presenter, Sim), String> {
            let mut renderer = Renderer::empty(self.ctx, self.profile, RendererOptions::default())
                .map_err(|e| e.to_string())?;
            let render = Some((renderer.config().clone(), renderer.kinds().clone()));
            let mut sim = match self.args.replay {
                Some(r) => crate::replay::sim_of(&Replay::load(r)?, r, render)?,
                None => Sim::from_level(
                    self.args
                        .level
                        .ok_or("game play needs a level or --replay")?,
                    None,
                    render,
                    1,
                )?,
            };
            let mut presenter = Presenter::new(&mut renderer)?;
            presenter.sync(&mut sim, &mut renderer, true)?;
            Ok((renderer, presenter, sim))
        })();
        match made {
            Ok((renderer, presenter, sim)) => {
                self.sim = Some(sim);
                self.live = Some(Live {
                    target,
                    renderer,
                    presenter,
                    window,
                });
                self.last = Instant::now();
            }
            Err(e) => self.fail(el, e),
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::Resized(size) => {
                if let Some(live) = self.live.as_mut() {
                    live.target.resize((size.width, size.height));
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.frame(el) {
                    self.fail(el, e);
                }
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                self.devices.dragging = state == ElementState::Pressed;
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let down = event.state == ElementState::Pressed;
                let d = &mut self.devices;
                if let PhysicalKey::Code(code) = event.physical_key {
                    match code {
                        KeyCode::KeyW | KeyCode::ArrowUp => d.forward = down,
                        KeyCode::KeyS | KeyCode::ArrowDown => d.back = down,
                        KeyCode::KeyA => d.left = down,
                        KeyCode::KeyD => d.right = down,
                        KeyCode::ArrowLeft | KeyCode::KeyQ => d.turn_left = down,
                        KeyCode::ArrowRight | KeyCode::KeyR => d.turn_right = down,
                        KeyCode::Space => d.jump = down,
                        KeyCode::KeyE => d.interact = down,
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
            if self.devices.dragging {
                self.devices.mouse_x += delta.0;
            }
        }
    }

    fn about_to_wait(&mut self, _el: &ActiveEventLoop) {
        if let Some(live) = &self.live {
            live.window.request_redraw();
        }
    }
}

pub fn run(a: PlayArgs<'_>) -> Result<(), String> {
    if a.record.is_some() && (a.level.is_none() || a.replay.is_some()) {
        return Err("--record records a level played from the devices (not a replay)".into());
    }
    let profile = crate::render::profile_named(a.profile)?;
    let scripted = match a.replay {
        Some(r) => Some(Replay::load(r)?.each().collect::<Vec<_>>()),
        None => None,
    };
    let (event_loop, ctx) = crate::view::window_context(a.validation)?;
    let messages = ctx.validation_messages();
    // No pads (no evdev access, a container): the keyboard and mouse still work.
    let pads = match gilrs::Gilrs::new() {
        Ok(g) => Some(g),
        Err(e) => {
            eprintln!("gamepads unavailable ({e}); keyboard and mouse only");
            None
        }
    };
    let mut app = App {
        ctx: &ctx,
        profile,
        args: &a,
        sim: None,
        live: None,
        devices: Devices::default(),
        pads,
        scripted,
        recorded: Vec::new(),
        owed: 0.0,
        last: Instant::now(),
        frames: 0,
        error: None,
        was_completed: false,
    };
    let run = event_loop.run_app(&mut app);
    let error = app.error.take();
    let summary = app.sim.as_ref().map(|s| (s.hash(), s.steps, s.completed));
    if let (Some(path), Some(level)) = (a.record, a.level) {
        let level =
            std::fs::canonicalize(level).map_err(|e| format!("{}: {e}", level.display()))?;
        let replay = Replay {
            level: level.display().to_string(),
            spawn: None,
            forward: None,
            inputs: compress(&app.recorded),
        };
        std::fs::write(
            path,
            serde_json::to_string_pretty(&replay).map_err(|e| e.to_string())?,
        )
        .map_err(|e| format!("{}: {e}", path.display()))?;
        eprintln!(
            "recorded {} steps to {}",
            app.recorded.len(),
            path.display()
        );
    }
    drop(app);
    drop(ctx);
    let said = messages.take();
    for m in &said {
        eprintln!("validation: {m}");
    }
    run.map_err(|e| e.to_string())?;
    if let Some(e) = error {
        return Err(e);
    }
    if let Some((hash, steps, completed)) = summary {
        println!(
            "{steps} steps, {}; final state hash {hash:016x}",
            if completed {
                "level complete"
            } else {
                "not complete"
            }
        );
    }
    if said.is_empty() {
        Ok(())
    } else {
        Err(format!("{} validation messages", said.len()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorded_inputs_compress_into_repeats_and_expand_back_the_same() {
        let a = StepInput {
            forward: 1.0,
            ..Default::default()
        };
        let b = StepInput {
            forward: 1.0,
            interact: true,
            ..Default::default()
        };
        let inputs = vec![a, a, a, b, a, StepInput::default()];
        let held = compress(&inputs);
        assert_eq!(held.len(), 4);
        assert_eq!(held[0].repeat, 3);
        let replay = Replay {
            level: "l".into(),
            spawn: None,
            forward: None,
            inputs: held,
        };
        // Through the file format and back: the same inputs, step for step.
        let text = serde_json::to_string(&replay).unwrap();
        let back: Replay = serde_json::from_str(&text).unwrap();
        assert_eq!(back.each().collect::<Vec<_>>(), inputs);
        // An odd float survives the round trip bit for bit.
        let odd = StepInput {
            turn: 0.1 + 0.2,
            ..Default::default()
        };
        let text = serde_json::to_string(&compress(&[odd])).unwrap();
        let back: Vec<Held> = serde_json::from_str(&text).unwrap();
        assert_eq!(back[0].turn.to_bits(), odd.turn.to_bits());
    }

    #[test]
    fn device_input_maps_keys_and_consumes_the_mouse() {
        let mut d = Devices {
            forward: true,
            left: true,
            turn_right: true,
            interact: true,
            mouse_x: 100.0,
            ..Default::default()
        };
        let i = device_input(&mut d, None);
        assert_eq!((i.forward, i.right), (1.0, -1.0));
        assert!((i.turn - (TURN_RATE * STEP + 100.0 * MOUSE_TURN)).abs() < 1e-6);
        assert!(i.interact && !i.jump);
        // The mouse's counts were used once.
        let again = device_input(&mut d, None);
        assert!((again.turn - TURN_RATE * STEP).abs() < 1e-6);
    }
}
