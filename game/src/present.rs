//! What the player sees of a simulation: the level's active scenes as the renderer has them
//! (crates where their bodies are, generators glowing when on), the robot's model posed from
//! the locomotion, the third-person camera, and the HUD. It reads the simulation and never
//! writes its state (only takes the scenes the streaming handed over for drawing).

use std::sync::Arc;

use engine_core::guid::Guid;
use engine_core::math::Vec3;
use engine_core::scene::{Material, Scene, SceneAsset};
use engine_render::camera::CameraSetup;
use engine_render::{GizmoLine, Renderer, SceneId, WorldScene};

use crate::robot::{RobotModel, RobotPose};
use crate::sim::Sim;
#[cfg(test)]
use crate::sim::StepInput;

/// How bright an off generator's materials glow against their authored emission.
pub const OFF_GLOW: f32 = 0.05;

/// A generator's GUID, its mesh's materials (id, as authored) and the state they show (None
/// before the first frame).
type Lamp = (Guid, Vec<(usize, Material)>, Option<bool>);

/// The frame clock the renderer's animated shaders read (`FrameSettings::time`): the
/// simulation's time, `alpha` of the way from the previous step to the current one.
pub fn clock(sim: &Sim, alpha: f32) -> f32 {
    ((sim.steps as f64 - 1.0 + alpha.clamp(0.0, 1.0) as f64) * crate::sim::STEP as f64).max(0.0)
        as f32
}

/// `authored` showing a generator `on`, switched at `at` seconds of the frame clock (None:
/// settled, as when the level loads): a GeneratorEnergy material takes the state as its `on`
/// and `switched_at` parameters (its shader fades over its transition); any other keeps
/// `OFF_GLOW` of its emission when off.
pub fn lamp_material(authored: &Material, on: bool, at: Option<f32>) -> Material {
    let mut m = authored.clone();
    if m.shader.as_deref() == Some("GeneratorEnergy") {
        m.extras.insert("on".into(), serde_json::Value::Bool(on));
        let at = at.map_or(-1.0e6, f64::from);
        m.extras.insert("switched_at".into(), serde_json::json!(at));
    } else if !on {
        m.emissive *= OFF_GLOW;
    }
    m
}

struct Drawn {
    name: String,
    id: SceneId,
    asset: Arc<SceneAsset>,
    scene: Scene,
    /// Per generator of the scene: its GUID, its materials (id, as authored), what it shows.
    lamps: Vec<Lamp>,
}

pub struct Presenter {
    drawn: Vec<Drawn>,
    robot: RobotModel,
    robot_id: SceneId,
    robot_scene: Scene,
    /// Whether the level's lighting has been taken from a scene yet.
    lit: bool,
    /// The robot's pose and the camera before the last step, and that step's number.
    previous: Option<(RobotPose, u64)>,
    previous_camera: Option<(CameraSetup, u64)>,
}

impl Presenter {
    /// Uploads the robot's model.
    pub fn new(renderer: &mut Renderer<'_>) -> Result<Presenter, String> {
        let robot = RobotModel::load()?;
        let robot_id = renderer
            .add_scene(&robot.asset, robot.scene())
            .map_err(|e| format!("robot.gltf: {e}"))?;
        let robot_scene = robot.scene().clone();
        Ok(Presenter {
            drawn: Vec::new(),
            robot,
            robot_id,
            robot_scene,
            lit: false,
            previous: None,
            previous_camera: None,
        })
    }

    /// Keeps what the robot and camera look like before `sim` steps (for frames in between).
    pub fn before_step(&mut self, sim: &Sim, aspect: f32) {
        self.previous = Some((RobotPose::of(&sim.robot), sim.steps));
        self.previous_camera = Some((follow_camera(sim, aspect), sim.steps));
    }

    /// The camera between the previous step and the current one (`alpha` as in `world`):
    /// eye and target lerped, up slerped.
    pub fn camera(&self, sim: &Sim, aspect: f32, alpha: f32) -> CameraSetup {
        let now = follow_camera(sim, aspect);
        match &self.previous_camera {
            Some((prev, at)) if *at + 1 == sim.steps && alpha < 1.0 => {
                let t = alpha.clamp(0.0, 1.0);
                let (a, b) = (prev.view.inverse(), now.view.inverse());
                let eye = prev.position.lerp(now.position, t);
                let fwd = (-a.z_axis.truncate()).lerp(-b.z_axis.truncate(), t);
                let up = a.y_axis.truncate().lerp(b.y_axis.truncate(), t);
                let (fwd, up) = match (fwd.try_normalize(), up.try_normalize()) {
                    (Some(f), Some(u)) => (f, u),
                    _ => return now,
                };
                CameraSetup {
                    view: engine_core::math::camera::rh::view::look_at_mat4(eye, eye + fwd, up),
                    proj: now.proj,
                    position: eye,
                }
            }
            _ => now,
        }
    }

    /// Takes the scenes the level streamed in and out since last time into the renderer:
    /// uploaded at once (`at_once`, the start) or under the profile's budget per frame. The
    /// renderer draws the point and spot lights of every active scene; the sun, ambient and
    /// post effects are the first scene's that has them.
    pub fn sync(
        &mut self,
        sim: &mut Sim,
        renderer: &mut Renderer<'_>,
        at_once: bool,
    ) -> Result<(), String> {
        let Some(level) = sim.level.as_mut() else {
            return Ok(());
        };
        let came = std::mem::take(&mut level.came);
        let went = std::mem::take(&mut level.went);
        if came.is_empty() && went.is_empty() {
            return Ok(());
        }
        for name in went {
            if let Some(i) = self.drawn.iter().position(|d| d.name == name) {
                let d = self.drawn.remove(i);
                renderer.remove_scene(d.id);
            }
        }
        for (name, prepared) in came {
            let Some(live) = level.scenes.iter().find(|s| s.name == name) else {
                continue;
            };
            let asset = live.asset.clone();
            let scene = asset
                .main_scene()
                .ok_or("a streamed scene has no scene")?
                .clone();
            let id = match prepared {
                Some(p) => renderer.add_prepared(p, !at_once),
                None => renderer.add_scene(&asset, &scene),
            }
            .map_err(|e| format!("{name}: {e}"))?;
            if !self.lit {
                let mut lighting = engine_render::lighting::Lighting::from_scene(&asset, &scene)
                    .map_err(|e| format!("{name}: {e}"))?;
                lighting.set_mask_scene(id);
                renderer.lighting = lighting;
                let post = crate::render::post_fx_settings(&scene, None, None)?;
                renderer.set_post_fx(&post);
                self.lit = true;
            }
            let lamps = live
                .pieces
                .generators
                .iter()
                .map(|g| {
                    let node = scene.nodes.iter().find(|n| n.guid == g.guid);
                    let mats = node
                        .and_then(|n| n.mesh)
                        .and_then(|m| asset.meshes.get(m))
                        .map(|m| {
                            m.primitives
                                .iter()
                                .filter_map(|p| p.material)
                                .map(|k| (k, asset.materials[k].clone()))
                                .collect()
                        })
                        .unwrap_or_default();
                    (g.guid, mats, None)
                })
                .collect();
            self.drawn.push(Drawn {
                name,
                id,
                asset,
                scene,
                lamps,
            });
        }
        // Each scene's lights, their shadow masks marked as that scene's bake.
        renderer.lights = level
            .scenes
            .iter()
            .flat_map(|s| {
                let mut lights = s.lights.clone();
                if let Some(d) = self.drawn.iter().find(|d| d.name == s.name) {
                    engine_render::lighting::punctual::set_mask_scene(&mut lights, d.id);
                }
                lights
            })
            .collect();
        Ok(())
    }

    /// The world to draw now: each scene with its crates moved and its generators' glow set
    /// (materials rewritten only when a generator's state changed), and the posed robot.
    ///
    /// `alpha` in 0..=1: how far the frame is from the previous step (kept with
    /// [`Presenter::before_step`]) to the simulation's current one; the robot and the camera
    /// are drawn in between (1: at the current step).
    pub fn world(
        &mut self,
        sim: &Sim,
        renderer: &mut Renderer<'_>,
        alpha: f32,
    ) -> Result<Vec<WorldScene<'_>>, String> {
        for d in &mut self.drawn {
            for p in &sim.props {
                if p.scene.as_deref() == Some(d.name.as_str()) {
                    d.scene.nodes[p.node].world = p.world();
                }
            }
            for (guid, mats, shown) in &mut d.lamps {
                let on = sim
                    .generators
                    .iter()
                    .find(|g| g.guid == *guid)
                    .map(|g| g.on);
                let Some(on) = on else { continue };
                if Some(on) == *shown {
                    continue;
                }
                // A change seen after the first frame is a switch now; the first frame shows
                // the state settled.
                let at = shown.map(|_| sim.steps as f32 * crate::sim::STEP);
                for (k, authored) in mats.iter() {
                    let m = lamp_material(authored, on, at);
                    renderer
                        .update_material_in(d.id, *k, &m)
                        .map_err(|e| format!("{}: generator material {k}: {e}", d.name))?;
                }
                *shown = Some(on);
            }
        }
        let pose = match &self.previous {
            Some((prev, at)) if *at + 1 == sim.steps => {
                prev.lerp(&RobotPose::of(&sim.robot), alpha)
            }
            _ => RobotPose::of(&sim.robot),
        };
        self.robot.pose(&mut self.robot_scene, &pose);
        let mut out: Vec<WorldScene<'_>> = self
            .drawn
            .iter()
            .map(|d| WorldScene {
                id: d.id,
                asset: &d.asset,
                scene: &d.scene,
            })
            .collect();
        out.push(WorldScene {
            id: self.robot_id,
            asset: &self.robot.asset,
            scene: &self.robot_scene,
        });
        Ok(out)
    }
}

/// The third-person camera: behind and above the robot in its own frame, looking at it, and
/// pulled in where a wall would come between (`Sim::camera_eye`).
pub fn follow_camera(sim: &Sim, aspect: f32) -> CameraSetup {
    let up = sim.camera.up;
    let target = sim.camera_target();
    let eye = sim.camera_eye(3.0, 1.2);
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, target, up),
        proj: CameraSetup::vulkan_perspective(50f32.to_radians(), aspect, 0.05, 200.0),
        position: eye,
    }
}

/// What the HUD says now: a prompt while a generator is in reach, "level complete" once an
/// exit was reached.
pub fn hud_text(sim: &Sim) -> Vec<&'static str> {
    let mut out = Vec::new();
    if crate::puzzle::reached(&sim.generators, sim.player.position).is_some() {
        out.push("E  SWITCH GRAVITY");
    }
    if sim.completed {
        out.push("LEVEL COMPLETE");
    }
    out
}

/// The HUD as lines drawn after post effects (undepth-tested, exposure-free): each line of
/// `text` in a stroke font, centred, a little below the middle of the view of `camera`, in
/// white with a dark drop shadow.
pub fn hud_lines(text: &[&str], camera: &CameraSetup) -> Vec<GizmoLine> {
    let inv = camera.view.inverse();
    let (right, up, back) = (
        inv.x_axis.truncate(),
        inv.y_axis.truncate(),
        inv.z_axis.truncate(),
    );
    // A plane 1 m in front of the eye; the projection's vertical half-size there.
    let half_h = 1.0 / camera.proj.y_axis.y.abs().max(1e-6);
    let centre = camera.position - back;
    let size = half_h * 0.06; // letter height: 3 % of the view's height
    let mut lines = Vec::new();
    for (row, t) in text.iter().enumerate() {
        let width = t.chars().count() as f32 * size * 0.8;
        let origin =
            centre - right * (width * 0.5) - up * (half_h * 0.35 + row as f32 * size * 1.6);
        for (shadow, colour) in [(true, [0.0, 0.0, 0.0, 0.8]), (false, [1.0, 0.95, 0.8, 1.0])] {
            let offset = if shadow {
                (right - up) * size * 0.06
            } else {
                Vec3::ZERO
            };
            for (k, c) in t.chars().enumerate() {
                let at = origin + right * (k as f32 * size * 0.8) + offset;
                for (a, b) in glyph(c) {
                    let p = |(x, y): (f32, f32)| at + right * (x * size * 0.5) + up * (y * size);
                    lines.push(GizmoLine {
                        a: p(*a),
                        b: p(*b),
                        color: colour,
                    });
                }
            }
        }
    }
    lines
}

type Stroke = ((f32, f32), (f32, f32));

/// Strokes of a capital letter in a 1 × 1 box (x right, y up); a space is empty, an unknown
/// character a box.
fn glyph(c: char) -> &'static [Stroke] {
    const B: (f32, f32) = (0.0, 0.0);
    const BR: (f32, f32) = (1.0, 0.0);
    const T: (f32, f32) = (0.0, 1.0);
    const TR: (f32, f32) = (1.0, 1.0);
    const ML: (f32, f32) = (0.0, 0.5);
    const MR: (f32, f32) = (1.0, 0.5);
    const BM: (f32, f32) = (0.5, 0.0);
    const TM: (f32, f32) = (0.5, 1.0);
    match c {
        ' ' => &[],
        'A' => &[(B, TM), (TM, BR), ((0.25, 0.5), (0.75, 0.5))],
        'C' => &[(TR, T), (T, B), (B, BR)],
        'E' => &[(TR, T), (T, B), (B, BR), (ML, (0.7, 0.5))],
        'G' => &[(TR, T), (T, B), (B, BR), (BR, MR), (MR, (0.5, 0.5))],
        'H' => &[(T, B), (TR, BR), (ML, MR)],
        'I' => &[(TM, BM), ((0.2, 1.0), (0.8, 1.0)), ((0.2, 0.0), (0.8, 0.0))],
        'L' => &[(T, B), (B, BR)],
        'M' => &[(B, T), (T, (0.5, 0.4)), ((0.5, 0.4), TR), (TR, BR)],
        'O' => &[(T, TR), (TR, BR), (BR, B), (B, T)],
        'P' => &[(B, T), (T, TR), (TR, MR), (MR, ML)],
        'R' => &[(B, T), (T, TR), (TR, MR), (MR, ML), (ML, BR)],
        'S' => &[(TR, T), (T, ML), (ML, MR), (MR, BR), (BR, B)],
        'T' => &[(T, TR), (TM, BM)],
        'V' => &[(T, BM), (BM, TR)],
        'W' => &[
            (T, (0.25, 0.0)),
            ((0.25, 0.0), (0.5, 0.6)),
            ((0.5, 0.6), (0.75, 0.0)),
            ((0.75, 0.0), TR),
        ],
        'Y' => &[(T, (0.5, 0.5)), (TR, (0.5, 0.5)), ((0.5, 0.5), BM)],
        _ => &[(T, TR), (TR, BR), (BR, B), (B, T)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_generator_glows_when_on_and_dims_when_off() {
        use engine_render::vk::{ContextOptions, GpuContext};
        let ctx = GpuContext::new(&ContextOptions {
            validation: true,
            ..Default::default()
        })
        .unwrap();
        let messages = ctx.validation_messages();
        let profile = crate::render::profile_named("pc").unwrap();
        let mut r =
            Renderer::empty(&ctx, profile, engine_render::RendererOptions::default()).unwrap();
        let render = Some((r.config().clone(), r.kinds().clone()));
        // The robot on T1 by G1 (off when the level loads).
        let spawn = crate::puzzle::Spawn {
            position: Vec3::new(0.0, 3.29, -16.8),
            forward: Vec3::NEG_Z,
        };
        let level =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../levels/level1/level.json");
        let mut sim = Sim::from_level(&level, Some(spawn), render, 0).unwrap();
        let mut p = Presenter::new(&mut r).unwrap();
        p.sync(&mut sim, &mut r, true).unwrap();
        let lamp = sim
            .generators
            .iter()
            .find(|g| g.name == "G1")
            .unwrap()
            .position;
        // Looking at the lamp from 0.7 m, 30° off its face (off the centre zone, where its
        // shader shows stars): the centre pixel is its face.
        let eye = lamp + Vec3::new(-0.6, 0.05, 0.35);
        let camera = CameraSetup {
            view: engine_core::math::camera::rh::view::look_at_mat4(eye, lamp, Vec3::Y),
            proj: CameraSetup::vulkan_perspective(30f32.to_radians(), 1.0, 0.05, 50.0),
            position: eye,
        };
        let settings = engine_render::FrameSettings {
            width: 32,
            height: 32,
            read_hdr: true,
            ..Default::default()
        };
        let luma = |c: [f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        // The level's post effects (set when its first scene loads), for the displayed frames.
        let _ = p.world(&sim, &mut r, 1.0).unwrap();
        let level_post = *r.post_fx_settings();
        // At shader time `at` (the lamp's shader fades over its transition, 0.5 s by default):
        // the mean displayed colour of the middle 12 x 12 pixels (all on the lamp's face)
        // through the level's post effects, and their mean linear luminance as the scene drew
        // it (no post effects: bloom would mix in light from around the face).
        let mut centre = |sim: &Sim, r: &mut Renderer<'_>, at: f32| {
            let world = p.world(sim, r, 1.0).unwrap();
            let settings = engine_render::FrameSettings {
                time: at,
                ..settings
            };
            r.set_post_fx(&level_post);
            let f = r.render_world(&world, &camera, &settings).unwrap();
            r.set_post_fx(&engine_render::post_fx::PostFxSettings::none());
            let scene = r.render_world(&world, &camera, &settings).unwrap();
            let (mut shown, mut linear) = ([0.0f32; 3], 0.0f32);
            for y in 10..22 {
                for x in 10..22 {
                    let c = f.ldr.pixel(x, y);
                    for k in 0..3 {
                        shown[k] += c[k] as f32 / 144.0;
                    }
                    let h = scene.hdr.texel(x, y);
                    linear += luma([h[0], h[1], h[2]]) / 144.0;
                }
            }
            (shown, linear)
        };
        // The lamp's noise moves with the time, and its glow is the noise times the switch's
        // level: each state is compared with the off state at the same shader time.
        let before = clock(&sim, 1.0);
        let dt = 1.0 / 60.0;
        let times = [before + dt, before + dt + 0.25, before + dt + 1.0];
        let off_at: Vec<f32> = times.iter().map(|t| centre(&sim, &mut r, *t).1).collect();
        let (off, _) = centre(&sim, &mut r, before);
        assert!(!sim.generators.iter().find(|g| g.name == "G1").unwrap().on);
        sim.step(&StepInput {
            interact: true,
            ..Default::default()
        });
        assert!(sim.generators.iter().find(|g| g.name == "G1").unwrap().on);
        assert!((clock(&sim, 1.0) - times[0]).abs() < 1e-4);
        // Just switched: still at the off state's glow; half-way up after a quarter second (in
        // linear light: the tone curve compresses the top); on once the transition is over.
        let (_, switched) = centre(&sim, &mut r, times[0]);
        let (_, half) = centre(&sim, &mut r, times[1]);
        let (on, on_linear) = centre(&sim, &mut r, times[2]);
        let gain = [switched, half, on_linear]
            .iter()
            .zip(&off_at)
            .map(|(a, b)| a / b)
            .collect::<Vec<_>>();
        println!("lamp off {off:?}, on {on:?}; over the off state at the same time: just switched {:.3}, half-way {:.3}, on {:.3}", gain[0], gain[1], gain[2]);
        assert!((gain[0] - 1.0).abs() < 0.01, "{gain:?}");
        // The lamp is GeneratorEnergy alone (unlit emission): on it is 1 / off_glow of off at
        // the same time, the shader's default off_glow 0.03 (level 1 does not change it).
        assert!(
            (gain[2] * 0.03 - 1.0).abs() < 0.01,
            "on / off = {}",
            gain[2]
        );
        // level = off_glow + (1 − off_glow) k: half-way (k = 1/2) is half of on's gain over off.
        let share = (gain[1] - 1.0) / (gain[2] - 1.0);
        assert!((share - 0.5).abs() < 0.01, "half-way at {share} of the way");
        // Displayed, on is bright cyan through the tone curve, off a dim cyan.
        assert!(luma(on) > luma(off) + 60.0, "off {off:?}, on {on:?}");
        assert!(off[0] < off[1] && off[0] < off[2], "a dim cyan: {off:?}");
        drop(p);
        drop(r);
        assert!(messages.take().is_empty());
    }

    #[test]
    fn hud_text_lies_in_the_view_below_its_middle_and_is_centred() {
        let eye = Vec3::new(1.0, 2.0, 3.0);
        let camera = CameraSetup {
            view: engine_core::math::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::Y),
            proj: CameraSetup::vulkan_perspective(50f32.to_radians(), 16.0 / 9.0, 0.05, 200.0),
            position: eye,
        };
        let lines = hud_lines(&["LEVEL COMPLETE"], &camera);
        // 13 letters' strokes (L E V E L C O M P L E T E), twice (shadow and text).
        let strokes: usize = "LEVELCOMPLETE".chars().map(|c| glyph(c).len()).sum();
        assert_eq!(lines.len(), 2 * strokes);
        // Projected independently with the camera's matrices: every end on screen, below the
        // middle, and the text's extent centred on the middle column.
        let vp = camera.proj * camera.view;
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for l in &lines {
            for p in [l.a, l.b] {
                let c = vp * p.extend(1.0);
                assert!(c.w > 0.0, "in front of the eye");
                let (x, y) = (c.x / c.w, c.y / c.w);
                assert!(x.abs() < 1.0 && y.abs() < 1.0, "on screen: {x} {y}");
                // Vulkan's clip y points down: below the middle is y > 0.
                assert!(y > 0.2, "below the middle: {y}");
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        assert!((lo + hi).abs() < 0.05, "centred: {lo} .. {hi}");
    }
}
