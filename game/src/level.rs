//! A level in the simulation: its scenes streamed by engine-core's `Streamer` (worker threads
//! read, parse and prepare them; `world::prepare`) with `Timing::Frames(STREAM_STEPS)`, so a
//! scene a volume asks for becomes part of the simulation exactly `STREAM_STEPS` steps later
//! whatever the threads do (the update waits for a load that is late): the same level and
//! inputs give the same states on a fast machine and a slow one.
//!
//! What a scene brings: its static geometry (one BVH slot in the queries), its gravity sources,
//! its volumes, lights and puzzle pieces. What the player changed is kept by GUID while a scene
//! is away: a flipped source or generator is still flipped when its scene comes back, a crate
//! is where it was left.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::Arc;

use engine_core::guid::Guid;
use engine_core::level::{LevelManifest, SceneEntry, StreamVolume};
use engine_core::scene::SceneAsset;
use engine_core::streaming::{Loaded, SceneState, Streamer, Timing};
use engine_physics::env::SceneSlot;
use engine_physics::gravity::GravityLevel;
use engine_physics::player::Player;
use engine_render::lighting::punctual::PunctualLight;
use engine_render::profile::RenderConfig;
use engine_render::{MaterialRegistry, PreparedScene};

use crate::puzzle::Pieces;
use crate::world::Payload;

/// Steps from a volume's request to its scene taking part (a third of a second at 60 Hz).
pub const STREAM_STEPS: u64 = 20;

/// A scene taking part in the simulation.
pub struct LiveScene {
    pub name: String,
    pub asset: Arc<SceneAsset>,
    pub slot: SceneSlot,
    pub gravity: GravityLevel,
    pub volumes: Vec<StreamVolume>,
    pub lights: Vec<PunctualLight>,
    pub pieces: Pieces,
}

/// The streamed part of a simulation.
pub struct LevelStream {
    pub streamer: Streamer<Payload>,
    /// Active scenes, in the order they came.
    pub scenes: Vec<LiveScene>,
    /// Volumes the robot is inside: (scene, volume node).
    inside: BTreeSet<(String, String)>,
    /// The GUIDs of sources and generators whose state is the opposite of the authored one.
    pub flipped: BTreeSet<Guid>,
    /// Crates of scenes that went away, by GUID: where they were.
    pub parked: BTreeMap<Guid, Player>,
    /// For whoever draws: scenes that came (with the renderer's upload data when the level
    /// was made with a render configuration) and scenes that went, since last taken.
    pub came: Vec<(String, Option<PreparedScene>)>,
    pub went: Vec<String>,
    /// Scenes that failed to load (file and reason); the level goes on without them.
    pub failures: Vec<String>,
}

/// What changed in one update.
pub struct Changes {
    pub came: Vec<Loaded<Payload>>,
    pub went: Vec<String>,
}

impl LevelStream {
    /// The level of `manifest` with its start scenes loaded. `render`: the renderer's
    /// configuration and material kinds, to prepare its upload data on the workers too.
    pub fn start(
        manifest: LevelManifest,
        render: Option<(RenderConfig, MaterialRegistry)>,
        workers: usize,
    ) -> Result<(LevelStream, Vec<Loaded<Payload>>), String> {
        let start: Vec<String> = manifest
            .scenes
            .iter()
            .filter(|s| s.start)
            .map(|s| s.name.clone())
            .collect();
        if start.is_empty() {
            return Err(format!(
                "{}: no scene is marked \"start\": true",
                manifest.path.display()
            ));
        }
        let mut streamer = Streamer::with_attach(
            manifest,
            Some(crate::bake::attach_hook()),
            crate::world::prepare(render),
            workers,
            Timing::Frames(STREAM_STEPS),
        );
        for s in &start {
            streamer.request_load(s);
        }
        let mut came = Vec::new();
        for _ in 0..=STREAM_STEPS {
            streamer.update();
            came.extend(streamer.take_ready());
        }
        for s in &start {
            if let Some(SceneState::Failed(e)) = streamer.state(s) {
                return Err(e.to_string());
            }
            if !came.iter().any(|c| &c.name == s) {
                return Err(format!("the start scene {s:?} did not load"));
            }
        }
        Ok((
            LevelStream {
                streamer,
                scenes: Vec::new(),
                inside: BTreeSet::new(),
                flipped: BTreeSet::new(),
                parked: BTreeMap::new(),
                came: Vec::new(),
                went: Vec::new(),
                failures: Vec::new(),
            },
            came,
        ))
    }

    /// One step's streaming at the robot's position `at`: volumes it entered ask for their
    /// loads and unloads (in scene and volume order); loads that are due come; unloads go.
    pub fn update(&mut self, at: engine_core::math::Vec3) -> Changes {
        let volumes = self
            .scenes
            .iter()
            .flat_map(|s| s.volumes.iter().map(move |v| (s.name.as_str(), v)));
        request_entered(&mut self.streamer, volumes, at, &mut self.inside);
        for e in self.streamer.update() {
            if let engine_core::streaming::Event::Failed(name) = e {
                let why = match self.streamer.state(&name) {
                    Some(SceneState::Failed(err)) => err.to_string(),
                    _ => "failed".into(),
                };
                self.failures.push(why);
            }
        }
        let came = self.streamer.take_ready();
        let went = self.streamer.unloading();
        for n in &went {
            self.streamer.finished_unload(n);
        }
        Changes { came, went }
    }
}

/// Asks `streamer` for the loads and unloads of the volumes (scene, volume) that `at` entered
/// since the last call (`inside`: the volumes it was in then, updated), in the order given;
/// staying inside a volume asks nothing more.
pub fn request_entered<'a, P: Send + 'static>(
    streamer: &mut Streamer<P>,
    volumes: impl Iterator<Item = (&'a str, &'a StreamVolume)>,
    at: engine_core::math::Vec3,
    inside: &mut BTreeSet<(String, String)>,
) {
    let mut now = BTreeSet::new();
    let mut requests: Vec<(bool, String)> = Vec::new();
    for (scene, v) in volumes {
        if v.contains(at) {
            let key = (scene.to_string(), v.node.clone());
            if !inside.contains(&key) {
                requests.extend(v.load.iter().map(|n| (true, n.clone())));
                requests.extend(v.unload.iter().map(|n| (false, n.clone())));
            }
            now.insert(key);
        }
    }
    *inside = now;
    for (load, name) in requests {
        if load {
            streamer.request_load(&name);
        } else {
            streamer.request_unload(&name);
        }
    }
}

/// A level from a path: a manifest (`level.json`), or one glTF file (a level of one scene).
pub fn manifest_of(path: &Path) -> Result<LevelManifest, String> {
    let is_manifest = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if is_manifest {
        return LevelManifest::load(path).map_err(|e| e.to_string());
    }
    let file = path
        .file_name()
        .and_then(|f| f.to_str())
        .ok_or_else(|| format!("{}: not a file name", path.display()))?;
    if !path.is_file() {
        return Err(format!("{}: no such file", path.display()));
    }
    Ok(LevelManifest {
        name: None,
        path: path.to_path_buf(),
        folder: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        scenes: vec![SceneEntry {
            name: file
                .trim_end_matches(".gltf")
                .trim_end_matches(".glb")
                .into(),
            file: file.into(),
            start: true,
        }],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay::Replay;
    use crate::sim::{Sim, StepInput, CAMERA_RATE, STEP};
    use engine_core::math::Vec3;

    fn levels() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../levels")
    }

    /// The committed replay's inputs, step by step.
    fn complete_inputs() -> Vec<StepInput> {
        Replay::load(&levels().join("level1/complete.replay.json"))
            .unwrap()
            .each()
            .collect()
    }

    /// What a run of level 1 measured, every step, against the level's geometry (the
    /// queries, the robot's own triangles... it has none: crates' are there, they are level).
    #[derive(Default, Debug)]
    struct Watch {
        /// Least clearance of the body's spheres (distance to a surface minus radius) and of
        /// the legs' joints but the feet (minus the joint radius).
        body: f32,
        legs: f32,
        /// Bones crossed by a surface (a ray along the bone, stopping 1 cm short of a foot).
        crossed: u32,
        /// The camera's largest turn in a step, and the largest angle from the robot's up
        /// once that up had been still long enough for the camera to reach it.
        camera_rate: f32,
        settled_error: f32,
        upside_down_steps: u32,
        /// How far the body fell behind the sphere: the largest distance, across the sphere's
        /// up, between the body's origin and the sphere's ground point.
        lag: f32,
        /// Steps where the body did not move while the sphere did.
        still: u32,
    }

    fn run(sim: &mut Sim, inputs: &[StepInput]) -> Watch {
        let mut w = Watch {
            body: f32::INFINITY,
            legs: f32::INFINITY,
            ..Default::default()
        };
        let catch_up = (std::f32::consts::PI / (CAMERA_RATE * STEP)).ceil() as u32 + 1;
        let (mut still, mut last_up, mut cam_up) = (0u32, sim.player.up, sim.camera.up);
        for i in inputs {
            let (body, sphere) = (sim.robot.body_position, sim.player.position);
            sim.step(i);
            assert!(sim.is_finite(), "step {}", sim.steps);
            if sim.robot.body_position.distance(body) < 1e-6
                && sim.player.position.distance(sphere) > 1e-4
            {
                w.still += 1;
            }
            let rig = &sim.robot.rig;
            for (c, r) in &rig.body {
                let p = sim.robot.body_position + sim.robot.body_rotation * *c;
                let d = sim.env.closest_point(p, 5.0).map_or(5.0, |h| h.distance);
                w.body = w.body.min(d - r);
            }
            for leg in &sim.robot.legs {
                let j = &leg.pose.joints;
                for p in &j[..j.len() - 1] {
                    let d = sim.env.closest_point(*p, 5.0).map_or(5.0, |h| h.distance);
                    w.legs = w.legs.min(d - rig.joint_radius);
                }
                for (k, b) in j.windows(2).enumerate() {
                    let v = b[1] - b[0];
                    let len = v.length() - if k == j.len() - 2 { 0.01 } else { 0.0 };
                    if len > 0.0 && sim.env.ray_any(b[0], v.normalize(), len) {
                        w.crossed += 1;
                    }
                }
            }
            w.camera_rate = w
                .camera_rate
                .max(cam_up.angle_between(sim.camera.up) / STEP);
            cam_up = sim.camera.up;
            still = if sim.player.up.angle_between(last_up) < 1e-6 {
                still + 1
            } else {
                0
            };
            last_up = sim.player.up;
            if still > catch_up {
                w.settled_error = w
                    .settled_error
                    .max(sim.camera.up.angle_between(sim.player.up));
            }
            if sim.player.up.y < -0.99 {
                w.upside_down_steps += 1;
            }
            let up = sim.player.up;
            let d = sim.robot.body_position - (sim.player.position - up * sim.player.config.radius);
            w.lag = w.lag.max((d - up * d.dot(up)).length());
        }
        w
    }

    #[test]
    fn the_committed_replay_completes_level_1_and_the_robot_keeps_clear_all_the_way() {
        let mut sim = Sim::from_level(&levels().join("level1/level.json"), None, None, 0).unwrap();
        let w = run(&mut sim, &complete_inputs());
        println!("{w:?}");
        assert!(sim.completed, "the exit was reached");
        assert_eq!(sim.respawns, 0);
        // Both scenes took part: the hall streamed in on the way.
        let names: Vec<&str> = sim
            .level
            .as_ref()
            .unwrap()
            .scenes
            .iter()
            .map(|s| s.name.as_str())
            .collect();
        assert_eq!(names, ["entry", "hall"]);
        assert!(w.upside_down_steps > 60, "it walked under the slab");
        // The crate fell into the trench and rests on its bottom (y = -1.6): its clearance,
        // measured with its own triangles out of the queries, is its half height 0.8 m (its
        // top flush with the floor).
        let c = sim.props[0].body;
        assert!(c.velocity.length() < 1e-3, "{}", c.velocity);
        let own = sim.env.remove(sim.props[0].slot).unwrap();
        let h = sim.env.closest_point(c.position, 5.0).unwrap();
        assert!((h.point.y + 1.6).abs() < 1e-3, "{}", h.point);
        assert!((h.distance - 0.8).abs() < 0.01, "{}", h.distance);
        sim.props[0].slot = sim.env.add(own);
        // Measured every step with the queries: the body's spheres keep the stated 5 mm from
        // the level; a leg's joints may rest against a surface (a knee against the wall as the
        // leg wraps the top edge comes within 0.3 mm) but never enter one, and no bone
        // crosses a surface.
        assert!(w.body >= 0.005, "body clearance {}", w.body);
        assert!(w.legs >= 0.0, "leg clearance {}", w.legs);
        assert_eq!(w.crossed, 0, "bones through a surface");
        // Where the legs hold it back (wrapping an edge) the body lags behind the sphere, but
        // never by more than its own length (front to back of its spheres, 36 cm): measured
        // 34.8 cm at the slab's near end (64 cm at the wall's top before swings went round
        // convex edges; the simulation is bit-identical across builds, so this is no flake).
        let z = sim.robot.rig.body.iter().map(|(c, r)| (c.z - r, c.z + r));
        let length = z.clone().map(|z| z.1).fold(f32::MIN, f32::max)
            - z.map(|z| z.0).fold(f32::MAX, f32::min);
        assert!(w.lag < length, "lag {} of a {length} m body", w.lag);
        // The camera turned at its rate at most and sat on the robot's up once it could.
        assert!(w.camera_rate <= CAMERA_RATE + 1e-3, "{}", w.camera_rate);
        assert!(w.settled_error < 1e-3, "{}", w.settled_error);
    }

    #[test]
    fn without_the_crate_the_trench_stops_the_robot() {
        // The hall as written, its crate taken out of the scene: the same inputs never reach
        // the exit (the crate is what the robot needs).
        let dir = std::env::temp_dir().join(format!("alone-level1-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["level.json", "entry.gltf"] {
            std::fs::copy(levels().join("level1").join(f), dir.join(f)).unwrap();
        }
        let text = std::fs::read_to_string(levels().join("level1/hall.gltf")).unwrap();
        let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
        let crate_node = doc["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .position(|n| n["name"] == "crate")
            .unwrap() as u64;
        let roots = doc["scenes"][0]["nodes"].as_array_mut().unwrap();
        roots.retain(|n| n.as_u64() != Some(crate_node));
        std::fs::write(dir.join("hall.gltf"), doc.to_string()).unwrap();
        let mut sim = Sim::from_level(&dir.join("level.json"), None, None, 0).unwrap();
        assert!(sim.props.is_empty());
        run(&mut sim, &complete_inputs());
        assert!(!sim.completed);
        assert!(
            sim.player.position.y < -0.2 && (sim.player.position.z + 30.0).abs() < 2.1,
            "in the trench: {}",
            sim.player.position
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn the_same_level_and_inputs_give_the_same_state_with_or_without_worker_threads() {
        let inputs = complete_inputs();
        let path = levels().join("level1/level.json");
        let hashes: Vec<u64> = [0, 2]
            .iter()
            .map(|&workers| {
                let mut s = Sim::from_level(&path, None, None, workers).unwrap();
                for i in &inputs[..700] {
                    s.step(i);
                }
                s.hash()
            })
            .collect();
        assert_eq!(hashes[0], hashes[1]);
    }

    #[test]
    fn a_flip_is_kept_while_its_scene_is_away_and_comes_back_with_it() {
        // levels/stream: the hub's generator drives a source in `east` by GUID. The robot is
        // put where it needs to be (a teleport, the test's hand), the scenes stream.
        let path = levels().join("stream/level.json");
        let at_generator = Vec3::new(0.0, 0.5, -3.2);
        let spawn = crate::puzzle::Spawn {
            position: at_generator,
            forward: Vec3::NEG_Z,
        };
        let go = |s: &mut Sim, p: Vec3, steps: u64| {
            for _ in 0..steps {
                s.player.position = p;
                s.player.velocity = Vec3::ZERO;
                s.step(&StepInput::default());
            }
        };
        let east_pull = |s: &Sim| {
            s.field
                .sample(Vec3::new(25.0, 1.0, 0.0), Vec3::Y)
                .acceleration
                .length()
        };
        let active =
            |s: &Sim, n: &str| s.level.as_ref().unwrap().scenes.iter().any(|x| x.name == n);
        let due = STREAM_STEPS + 2;
        let mut s = Sim::from_level(&path, Some(spawn), None, 0).unwrap();
        go(&mut s, Vec3::new(9.0, 1.0, 0.0), due);
        assert!(active(&s, "east"));
        assert!(
            (east_pull(&s) - 9.81 * 7.0 / 8.0).abs() < 1e-3,
            "east's plane pulls"
        );
        // Interact by the generator: east's source turns off.
        go(&mut s, at_generator, 2);
        s.step(&StepInput {
            interact: true,
            ..Default::default()
        });
        assert!(!s.generators[0].on);
        assert!(east_pull(&s) < 1e-6);
        // West, then on to where east is unloaded.
        go(&mut s, Vec3::new(-9.0, 1.0, 0.0), due);
        go(&mut s, Vec3::new(-14.0, 1.0, 0.0), due);
        assert!(!active(&s, "east") && active(&s, "west"));
        // Back east: it loads again with its source still off, the generator still off.
        go(&mut s, Vec3::new(9.0, 1.0, 0.0), due);
        assert!(active(&s, "east"));
        assert!(east_pull(&s) < 1e-6, "the flip was kept");
        assert!(!s.generators[0].on);
        // A second press turns it back on.
        go(&mut s, at_generator, 2);
        s.step(&StepInput {
            interact: true,
            ..Default::default()
        });
        assert!((east_pull(&s) - 9.81 * 7.0 / 8.0).abs() < 1e-3);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 4, ..Default::default() })]
        /// Long random sessions of level 1 (any stick, turns, jumps and presses, NaN and
        /// infinities among them): the state stays finite, the robot never leaves the level
        /// for good (it respawns), and the camera never outruns its rate.
        #[test]
        fn random_sessions_of_level_1_stay_finite(
            segments in proptest::collection::vec(
                (0u32..40, -1.5f32..1.5, -1.5f32..1.5, -0.3f32..0.3, 0u8..8, 0u8..6),
                15..30,
            )
        ) {
            let mut inputs = Vec::new();
            for (k, (repeat, f, r, t, jump, interact)) in segments.iter().enumerate() {
                let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30];
                let input = StepInput {
                    forward: if k % 7 == 3 { bad[k % 4] } else { *f },
                    right: *r,
                    turn: if k % 11 == 5 { f32::NAN } else { *t },
                    jump: *jump == 0,
                    interact: *interact == 0,
                };
                inputs.extend(std::iter::repeat_n(input, *repeat as usize + 1));
            }
            let mut sim = Sim::from_level(&levels().join("level1/level.json"), None, None, 0).unwrap();
            let mut cam = sim.camera.up;
            for i in &inputs {
                sim.step(i);
                proptest::prop_assert!(sim.is_finite(), "step {}", sim.steps);
                proptest::prop_assert!(cam.angle_between(sim.camera.up) <= CAMERA_RATE * STEP + 1e-4);
                cam = sim.camera.up;
                let near = sim.env.closest_point(sim.player.position, 100.0);
                proptest::prop_assert!(near.is_some(), "{} is 100 m from everything", sim.player.position);
            }
        }
    }

    #[test]
    fn a_crate_is_where_it_was_left_when_its_scene_comes_back() {
        // Level 1 with one more volume in `entry`, behind the spawn, that unloads the hall.
        let dir = std::env::temp_dir().join(format!("alone-level1-park-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["level.json", "hall.gltf"] {
            std::fs::copy(levels().join("level1").join(f), dir.join(f)).unwrap();
        }
        let text = std::fs::read_to_string(levels().join("level1/entry.gltf")).unwrap();
        let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
        let nodes = doc["nodes"].as_array_mut().unwrap();
        nodes.push(
            serde_json::json!({"name": "leave-hall", "translation": [0.0, 1.0, 2.5],
            "extras": {"stream": {"size": [6.0, 3.0, 1.0], "unload": ["hall"]}}}),
        );
        let n = nodes.len() - 1;
        doc["scenes"][0]["nodes"]
            .as_array_mut()
            .unwrap()
            .push(n.into());
        std::fs::write(dir.join("entry.gltf"), doc.to_string()).unwrap();
        let mut s = Sim::from_level(&dir.join("level.json"), None, None, 0).unwrap();
        let go = |s: &mut Sim, p: Vec3| {
            for _ in 0..STREAM_STEPS + 2 {
                s.player.position = p;
                s.player.velocity = Vec3::ZERO;
                s.step(&StepInput::default());
            }
        };
        let (to_hall, leave) = (Vec3::new(0.0, 0.26, -6.0), Vec3::new(0.0, 0.26, 2.5));
        go(&mut s, to_hall);
        assert_eq!(s.props.len(), 1, "the hall came with its crate");
        // The test's hand moves the crate (no gravity reaches it: it stays there).
        let moved = Vec3::new(1.0, 1.5, -25.0);
        s.props[0].body.position = moved;
        go(&mut s, leave);
        assert!(s.props.is_empty(), "the hall went, its crate parked");
        go(&mut s, to_hall);
        assert_eq!(s.props.len(), 1);
        assert!(
            s.props[0].body.position.distance(moved) < 1e-4,
            "{}",
            s.props[0].body.position
        );
        // Its triangles are in the queries where it is: a ray down from above finds its top.
        let hit = s
            .env
            .ray_cast(moved + Vec3::Y * 1.5, Vec3::NEG_Y, 3.0)
            .unwrap();
        assert!((hit.t - (1.5 - 0.8)).abs() < 1e-3, "{}", hit.t);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_level_without_a_start_scene_or_a_spawn_is_a_clear_error() {
        let dir = std::env::temp_dir().join(format!("alone-level-err-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::copy(levels().join("stream/hub.gltf"), dir.join("hub.gltf")).unwrap();
        std::fs::write(
            dir.join("level.json"),
            r#"{"scenes": [{"name": "hub", "file": "hub.gltf"}]}"#,
        )
        .unwrap();
        let e = Sim::from_level(&dir.join("level.json"), None, None, 0)
            .err()
            .unwrap();
        assert!(e.contains("start"), "{e}");
        // The hub has no spawn node and none is given.
        let e = Sim::from_level(&dir.join("hub.gltf"), None, None, 0)
            .err()
            .unwrap();
        assert!(e.contains("spawn"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
