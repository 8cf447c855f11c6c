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
        let mut streamer = Streamer::new(
            manifest,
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
        let mut now = BTreeSet::new();
        let mut requests: Vec<(bool, String)> = Vec::new();
        for s in &self.scenes {
            for v in &s.volumes {
                if v.contains(at) {
                    let key = (s.name.clone(), v.node.clone());
                    if !self.inside.contains(&key) {
                        requests.extend(v.load.iter().map(|n| (true, n.clone())));
                        requests.extend(v.unload.iter().map(|n| (false, n.clone())));
                    }
                    now.insert(key);
                }
            }
        }
        self.inside = now;
        for (load, name) in requests {
            if load {
                self.streamer.request_load(&name);
            } else {
                self.streamer.request_unload(&name);
            }
        }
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
            name: file.trim_end_matches(".gltf").trim_end_matches(".glb").into(),
            file: file.into(),
            start: true,
        }],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Sim, StepInput};

    fn level1() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../levels/level1/level.json")
    }

    #[test]
    fn explore() {
        let mut s = Sim::from_level(&level1(), None, None, 0).unwrap();
        let script: Vec<(u32, StepInput)> = vec![
            (20, StepInput::default()),
            (440, StepInput { forward: 1.0, ..Default::default() }),
            (1, StepInput { forward: 1.0, interact: true, ..Default::default() }),
            (184, StepInput { forward: 1.0, ..Default::default() }),
            (1, StepInput { interact: true, ..Default::default() }),
            (90, StepInput::default()),
            (250, StepInput { forward: 1.0, ..Default::default() }),
        ];
        for (n, i) in script {
            for _ in 0..n {
                s.step(&i);
                if s.steps % 15 == 0 {
                    println!("{} p {:.2} up {:.2} g {} c {:.2?} done {} gens {:?} scenes {:?} resp {}", s.steps, s.player.position, s.player.up, s.player.grounded, s.props.first().map(|p| p.body.position), s.completed,
                        s.generators.iter().map(|g| (g.name.clone(), g.on, g.position.distance(s.player.position))).collect::<Vec<_>>(),
                        s.level.as_ref().unwrap().scenes.iter().map(|x| x.name.clone()).collect::<Vec<_>>(), s.respawns);
                }
            }
        }
    }
}
