//! The game's fixed-step simulation (design §2): each 60 Hz step runs input → player (gravity
//! field and environment queries) → robot locomotion (engine-ik through `LevelSurfaces`) →
//! camera rig, in that order and nothing else, so that the same level and the same inputs give
//! bit-identical states ([`Sim::hash`]). Rendering reads the state between steps; it never
//! writes it.
//!
//! A level's scenes stream in and out of it (`level.rs`) at the start of a step, at steps
//! that depend only on where the robot went.

use engine_core::math::{Quat, Vec3};
use engine_ik::{GaitMatrix, Input, Locomotion, MoveState, Rig};
use engine_physics::env::EnvironmentQueries;
use engine_physics::gravity::GravityField;
use engine_physics::player::{CameraRig, Player, PlayerConfig, PlayerInput};

use crate::surfaces::LevelSurfaces;

/// The robot's top speed (m/s). What its legs carry: at this speed, with the quicker steps of
/// engine-ik's run style, the body keeps within 7 cm of the sphere's ground point; at the
/// player's default 3 m/s it fell up to 40 cm behind and caught up in jumps (measured over
/// the box planet's edges, docs/game.md).
pub const ROBOT_SPEED: f32 = 1.2;

/// Above this speed (m/s) the legs take the run style's quicker steps.
pub const RUN_ABOVE: f32 = 0.6;

/// Seconds a step simulates.
pub const STEP: f32 = 1.0 / 60.0;

/// How fast the camera may turn to follow the robot's up (radians a second): a 90° change of
/// gravity takes the camera about half a second.
pub const CAMERA_RATE: f32 = 3.0;

/// The camera's collision sphere (metres) and how far short of a hit it stops.
pub const CAMERA_RADIUS: f32 = 0.15;
pub const CAMERA_MARGIN: f32 = 0.02;

/// One step's input, in the camera's frame (what a keyboard, mouse or pad gives).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepInput {
    /// Along the camera's forward on the robot's tangent plane, −1 ..= 1.
    #[serde(default)]
    pub forward: f32,
    /// Along the camera's right on that plane, −1 ..= 1.
    #[serde(default)]
    pub right: f32,
    /// The camera's turn about the robot's up this step (radians; mouse or right stick).
    #[serde(default)]
    pub turn: f32,
    #[serde(default)]
    pub jump: bool,
    #[serde(default)]
    pub interact: bool,
}

impl StepInput {
    /// Clamped to its ranges; NaN and infinities read as 0 (a bad pad reading or a hand-edited
    /// replay cannot put a NaN into the state).
    pub fn sanitized(&self) -> StepInput {
        let c = |v: f32, r: f32| if v.is_finite() { v.clamp(-r, r) } else { 0.0 };
        StepInput {
            forward: c(self.forward, 1.0),
            right: c(self.right, 1.0),
            turn: c(self.turn, std::f32::consts::PI),
            ..*self
        }
    }
}

/// The simulated world of one level: its gravity and geometry, the player sphere, the robot's
/// legs, the camera rig.
pub struct Sim {
    pub field: GravityField,
    pub env: EnvironmentQueries,
    pub player: Player,
    pub robot: Locomotion,
    pub camera: CameraRig,
    /// Where the robot faces (the last direction it was told to move).
    pub heading: Vec3,
    pub steps: u64,
    /// The level's generators (`puzzle.rs`); an interaction reaches the nearest in range.
    pub generators: Vec<crate::puzzle::Generator>,
    /// Whether interact was held last step (an interaction is a press, not a hold).
    pub interact_held: bool,
    /// Crates: bodies that fall along the field; their triangles are in `env`.
    pub props: Vec<crate::puzzle::Prop>,
    /// Reaching an exit completes the level; a checkpoint moves where the robot respawns.
    pub exits: Vec<crate::puzzle::Marker>,
    pub checkpoints: Vec<crate::puzzle::Marker>,
    pub completed: bool,
    pub respawn_at: Vec3,
    pub respawns: u32,
    /// Seconds in the air with no gravity source reaching the robot.
    pub lost: f32,
    /// The streamed level, when the simulation was made from one (`Sim::from_level`).
    pub level: Option<crate::level::LevelStream>,
    /// What the last step cost (measured, not part of the state).
    pub times: StepTimes,
}

/// CPU milliseconds of one step, by part.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StepTimes {
    /// Streaming: volumes, the streamer's update, scenes coming and going.
    pub stream_ms: f64,
    /// Of `stream_ms`, the streamer's update waiting for a load that was due and not done
    /// (`Timing::Frames`: a load not finished by its step, as when a replay runs its steps
    /// back to back).
    pub stream_wait_ms: f64,
    /// Generators, the player, crates, exits and respawn.
    pub world_ms: f64,
    /// The camera rig and the robot's locomotion (IK).
    pub locomotion_ms: f64,
}

/// Seconds adrift (airborne, no source applying) before the robot respawns.
pub const LOST_AFTER: f32 = 1.5;
/// Beyond this distance from every surface the robot respawns at once.
pub const LOST_DISTANCE: f32 = 100.0;

impl Sim {
    /// The robot standing at `spawn` (its sphere's centre), facing along `forward` as seen
    /// from the camera behind it.
    pub fn new(field: GravityField, env: EnvironmentQueries, spawn: Vec3, forward: Vec3) -> Sim {
        let player = Player::new(
            PlayerConfig {
                speed: ROBOT_SPEED,
                ..PlayerConfig::default()
            },
            spawn,
        );
        let up = field.sample(spawn, Vec3::Y).up;
        let camera = CameraRig::new(up, forward, CAMERA_RATE);
        let heading = camera.forward;
        let ground = spawn - up * player.config.radius;
        let robot = Locomotion::new(
            Rig::robot(),
            GaitMatrix::walk(4),
            ground,
            up,
            heading,
            &LevelSurfaces(&env),
        );
        let mut sim = Sim {
            field,
            env,
            player,
            robot,
            camera,
            heading,
            steps: 0,
            generators: Vec::new(),
            interact_held: false,
            props: Vec::new(),
            exits: Vec::new(),
            checkpoints: Vec::new(),
            completed: false,
            respawn_at: spawn,
            respawns: 0,
            lost: 0.0,
            level: None,
            times: StepTimes::default(),
        };
        sim.player.up = up;
        sim
    }

    /// The level at `path` (a `level.json` manifest, or one glTF file) with its start scenes
    /// loaded, the robot at `spawn` (else the level's `spawn` node). `render`: the renderer's
    /// configuration and kinds, so that the workers prepare its upload data too (taken from
    /// `level.came`).
    pub fn from_level(
        path: &std::path::Path,
        spawn: Option<crate::puzzle::Spawn>,
        render: Option<(
            engine_render::profile::RenderConfig,
            engine_render::MaterialRegistry,
        )>,
        workers: usize,
    ) -> Result<Sim, String> {
        let manifest = crate::level::manifest_of(path)?;
        let (stream, came) = crate::level::LevelStream::start(manifest, render, workers)?;
        let found = came.iter().find_map(|c| c.payload.pieces.spawn);
        let spawn = spawn.or(found).ok_or_else(|| {
            format!(
                "{}: no spawn (a node with \"spawn\": {{}} in a start scene) and none given",
                path.display()
            )
        })?;
        let mut sim = Sim::new(
            GravityField::new(),
            EnvironmentQueries::new(),
            spawn.position,
            spawn.forward,
        );
        sim.level = Some(stream);
        for c in came {
            sim.activate(c);
        }
        sim.rebuild_field();
        sim.place(spawn.position, spawn.forward);
        Ok(sim)
    }

    /// Streaming, at the start of a step: what the robot's volumes asked for and is due.
    fn stream(&mut self) {
        let Some(level) = self.level.as_mut() else {
            return;
        };
        let changes = level.update(self.player.position);
        if changes.came.is_empty() && changes.went.is_empty() {
            return;
        }
        for name in changes.went {
            self.deactivate(&name);
        }
        for c in changes.came {
            self.activate(c);
        }
        self.rebuild_field();
    }

    /// A scene comes: its geometry into the queries, its pieces into the puzzle (crates where
    /// they were left, when they were here before). The field is rebuilt after.
    fn activate(&mut self, loaded: engine_core::streaming::Loaded<crate::world::Payload>) {
        let Some(level) = self.level.as_mut() else {
            return;
        };
        let p = loaded.payload;
        let slot = self.env.add(p.geometry);
        level.came.push((loaded.name.clone(), p.render));
        let pieces = p.pieces;
        self.generators.extend(pieces.generators.iter().cloned());
        self.exits.extend(pieces.exits.iter().copied());
        self.checkpoints.extend(pieces.checkpoints.iter().copied());
        for c in &pieces.crates {
            self.add_prop(c.name.clone(), c.node, c.triangles.clone(), c.world);
            let level = self.level.as_mut().expect("checked above");
            let prop = self.props.last_mut().expect("just added");
            prop.guid = c.guid;
            prop.scene = Some(loaded.name.clone());
            if let Some(body) = level.parked.remove(&c.guid) {
                prop.body = body;
                self.env.remove(prop.slot);
                prop.slot = self
                    .env
                    .add(prop_geometry(&prop.triangles, prop.body.position));
            }
        }
        let level = self.level.as_mut().expect("checked above");
        level.scenes.push(crate::level::LiveScene {
            name: loaded.name,
            asset: loaded.asset,
            slot,
            gravity: p.gravity,
            volumes: p.volumes,
            lights: p.lights,
            pieces,
        });
    }

    /// A scene goes: its geometry, pieces and sources leave (its crates parked by GUID).
    fn deactivate(&mut self, name: &str) {
        let Some(level) = self.level.as_mut() else {
            return;
        };
        let Some(i) = level.scenes.iter().position(|s| s.name == name) else {
            return;
        };
        let gone = level.scenes.remove(i);
        level.went.push(name.to_string());
        self.env.remove(gone.slot);
        let mut kept = Vec::with_capacity(self.props.len());
        for p in self.props.drain(..) {
            if p.scene.as_deref() == Some(name) {
                self.env.remove(p.slot);
                level.parked.insert(p.guid, p.body);
            } else {
                kept.push(p);
            }
        }
        self.props = kept;
        let pieces = &gone.pieces;
        self.generators
            .retain(|g| !pieces.generators.iter().any(|o| o.guid == g.guid));
        self.exits.retain(|m| !pieces.exits.contains(m));
        self.checkpoints.retain(|m| !pieces.checkpoints.contains(m));
    }

    /// The field of the active scenes' sources (each flipped source flipped), and every
    /// generator's sources and state resolved against it.
    fn rebuild_field(&mut self) {
        let Some(level) = self.level.as_ref() else {
            return;
        };
        let mut sources = Vec::new();
        let mut global = None;
        let mut ids = std::collections::BTreeMap::new();
        for s in &level.scenes {
            for a in &s.gravity.sources {
                let Some(src) = s.gravity.field.source(a.id) else {
                    continue;
                };
                let mut src = src.clone();
                if level.flipped.contains(&a.guid) {
                    src.enabled = !src.enabled;
                }
                ids.insert(
                    a.guid,
                    engine_physics::gravity::SourceId(sources.len() as u32),
                );
                sources.push(src);
            }
            global = global.or(s.gravity.field.global);
        }
        self.field = GravityField::from_sources(sources, global);
        for g in &mut self.generators {
            g.sources = g
                .targets
                .iter()
                .filter_map(|t| ids.get(t).copied())
                .collect();
            g.on = g.authored_on ^ level.flipped.contains(&g.guid);
        }
    }

    /// The robot at rest at `at` facing `forward`, legs planted (a start or a respawn).
    pub fn place(&mut self, at: Vec3, forward: Vec3) {
        let up = self.field.sample(at, self.camera.up).up;
        self.player = Player::new(self.player.config, at);
        self.player.up = up;
        self.camera = CameraRig::new(up, forward, CAMERA_RATE);
        self.heading = self.camera.forward;
        self.robot = Locomotion::new(
            Rig::robot(),
            GaitMatrix::walk(4),
            at - up * self.player.config.radius,
            up,
            self.heading,
            &LevelSurfaces(&self.env),
        );
        self.lost = 0.0;
    }

    /// Where a move of `input` points: the camera's forward and right on the robot's tangent
    /// plane, at most unit length.
    pub fn move_direction(&self, input: &StepInput) -> Vec3 {
        let up = self.player.up;
        let f = (self.camera.forward - up * self.camera.forward.dot(up))
            .try_normalize()
            .unwrap_or_else(|| up.any_orthonormal_vector());
        let r = f.cross(up);
        let d = f * input.forward + r * input.right;
        if d.length_squared() > 1.0 {
            d.normalize()
        } else {
            d
        }
    }

    /// With exits and checkpoints.
    #[cfg(test)]
    pub fn with_markers(
        mut self,
        exits: Vec<crate::puzzle::Marker>,
        checkpoints: Vec<crate::puzzle::Marker>,
    ) -> Sim {
        self.exits = exits;
        self.checkpoints = checkpoints;
        self
    }

    /// Adds a crate of these world-space triangles (its node `node`, world matrix `world`).
    pub fn add_prop(
        &mut self,
        name: String,
        node: usize,
        triangles: Vec<[Vec3; 3]>,
        world: engine_core::math::Mat4,
    ) {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for t in &triangles {
            for p in t {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
        }
        let centre = (lo + hi) * 0.5;
        let half = ((hi - lo) * 0.5).min_element().max(0.01);
        let config = PlayerConfig {
            radius: half,
            ..PlayerConfig::default()
        };
        let mut body = Player::new(config, centre);
        body.up = self.field.sample(centre, Vec3::Y).up;
        let local: Vec<[Vec3; 3]> = triangles
            .iter()
            .map(|t| [t[0] - centre, t[1] - centre, t[2] - centre])
            .collect();
        let slot = self.env.add(prop_geometry(&local, centre));
        self.props.push(crate::puzzle::Prop {
            name,
            guid: engine_core::guid::Guid::NIL,
            scene: None,
            node,
            body,
            triangles: local,
            slot,
            start_world: world,
            start_centre: centre,
        });
    }

    /// With the level's generators.
    #[cfg(test)]
    pub fn with_generators(mut self, generators: Vec<crate::puzzle::Generator>) -> Sim {
        self.generators = generators;
        self
    }

    /// One step.
    pub fn step(&mut self, input: &StepInput) {
        let t0 = std::time::Instant::now();
        self.stream();
        let t_stream = t0.elapsed();
        let i = input.sanitized();
        if i.interact && !self.interact_held {
            if let Some(k) = crate::puzzle::reached(&self.generators, self.player.position) {
                let g = &mut self.generators[k];
                g.flip(&mut self.field);
                if let Some(level) = self.level.as_mut() {
                    // Kept by GUID: a target whose scene is away is flipped when it comes.
                    for t in g.targets.iter().chain([&g.guid]) {
                        if !level.flipped.remove(t) {
                            level.flipped.insert(*t);
                        }
                    }
                }
            }
        }
        self.interact_held = i.interact;
        if i.turn != 0.0 {
            let q = Quat::from_axis_angle(self.camera.up, -i.turn);
            self.camera.forward = (q * self.camera.forward).normalize_or_zero();
        }
        let move_dir = self.move_direction(&i);
        self.player.step(
            STEP,
            PlayerInput {
                move_dir,
                jump: i.jump,
            },
            &self.field,
            &self.env,
        );
        // Crates, each against the level without its own triangles, then put back where it is
        // (its BVH rebuilt only when it moved: a crate at rest costs no build).
        for prop in &mut self.props {
            let own = self.env.remove(prop.slot);
            let before = prop.body.position;
            prop.body.step(
                STEP,
                PlayerInput {
                    move_dir: Vec3::ZERO,
                    jump: false,
                },
                &self.field,
                &self.env,
            );
            let geometry = match own {
                Some(g) if prop.body.position == before => g,
                _ => prop_geometry(&prop.triangles, prop.body.position),
            };
            prop.slot = self.env.add(geometry);
        }
        self.markers_and_respawn();
        let t_world = t0.elapsed();
        self.camera.update(self.player.up, STEP);
        let up = self.player.up;
        if move_dir.length_squared() > 0.01 {
            self.heading = move_dir.normalize();
        }
        // Keep the heading on the (possibly turned) tangent plane.
        self.heading = (self.heading - up * self.heading.dot(up))
            .try_normalize()
            .unwrap_or(self.camera.forward);
        let surfaces = LevelSurfaces(&self.env);
        self.robot.update(
            STEP,
            Input {
                position: self.player.position - up * self.player.config.radius,
                forward: self.heading,
                up,
                state: if !self.player.grounded {
                    MoveState::Jump
                } else if self.player.velocity.length() > RUN_ABOVE {
                    MoveState::Run
                } else {
                    MoveState::Walk
                },
                airborne: !self.player.grounded,
            },
            &surfaces,
        );
        self.steps += 1;
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        let total = t0.elapsed();
        let waited = self
            .level
            .as_ref()
            .map_or(std::time::Duration::ZERO, |l| l.streamer.waited());
        self.times = StepTimes {
            stream_ms: ms(t_stream),
            stream_wait_ms: ms(waited),
            world_ms: ms(t_world - t_stream),
            locomotion_ms: ms(total - t_world),
        };
    }

    /// Exits, checkpoints, and the respawn when the robot is adrift (airborne with no source
    /// reaching it for `LOST_AFTER`) or far from everything (`LOST_DISTANCE`).
    fn markers_and_respawn(&mut self) {
        let p = self.player.position;
        if self
            .exits
            .iter()
            .any(|m| m.position.distance(p) <= m.radius)
        {
            self.completed = true;
        }
        if let Some(c) = self
            .checkpoints
            .iter()
            .find(|m| m.position.distance(p) <= m.radius)
        {
            self.respawn_at = c.position;
        }
        let sample = self.field.sample(p, self.player.up);
        let adrift = !self.player.grounded && sample.applying == 0 && self.field.global.is_none();
        self.lost = if adrift { self.lost + STEP } else { 0.0 };
        let far = self.env.closest_point(p, LOST_DISTANCE).is_none();
        if self.lost >= LOST_AFTER || far || !p.is_finite() {
            self.respawn();
        }
    }

    /// Back to the last checkpoint (or the spawn), at rest, legs re-planted.
    pub fn respawn(&mut self) {
        self.place(self.respawn_at, self.camera.forward);
        self.respawns += 1;
    }

    /// Where the third-person camera looks at: a little above the robot along its up.
    pub fn camera_target(&self) -> Vec3 {
        self.player.position + self.camera.up * 0.3
    }

    /// Where the camera sits: `back` metres behind the target along the rig's forward and
    /// `above` metres up its up — or nearer, where a sphere of `CAMERA_RADIUS` swept from the
    /// target towards that point meets the level first (a wall is never between the camera
    /// and the robot, and the camera never inside one).
    pub fn camera_eye(&self, back: f32, above: f32) -> Vec3 {
        let target = self.camera_target();
        let wanted = target - self.camera.forward * back + self.camera.up * above;
        let offset = wanted - target;
        let length = offset.length();
        if !(length > 1e-6 && length.is_finite()) {
            return wanted;
        }
        let dir = offset / length;
        match self.env.sphere_sweep(target, CAMERA_RADIUS, dir, length) {
            Some(hit) => target + dir * (hit.t - CAMERA_MARGIN).max(0.0),
            None => wanted,
        }
    }

    /// A hash of the whole state, from the bit patterns of its numbers (FNV-1a): equal for
    /// equal runs, different when any of them differs.
    pub fn hash(&self) -> u64 {
        let mut h = Fnv::default();
        h.u64(self.steps);
        for v in [
            self.player.position,
            self.player.velocity,
            self.player.up,
            self.player.ground_normal,
            self.camera.up,
            self.camera.forward,
            self.heading,
        ] {
            h.vec3(v);
        }
        h.u64(self.player.grounded as u64);
        h.u64(self.interact_held as u64);
        for g in &self.generators {
            h.u64(g.on as u64);
        }
        for p in &self.props {
            h.vec3(p.body.position);
            h.vec3(p.body.velocity);
        }
        h.u64(self.completed as u64);
        h.u64(self.respawns as u64);
        h.bytes(&self.lost.to_bits().to_le_bytes());
        for i in 0..self.robot.legs.len() {
            h.vec3(self.robot.legs[i].foot);
            h.vec3(self.robot.hip(i));
        }
        h.vec3(self.robot.body_up());
        if let Some(level) = &self.level {
            for s in &level.scenes {
                h.bytes(s.name.as_bytes());
            }
            for g in &level.flipped {
                h.bytes(&g.0.to_le_bytes());
            }
        }
        h.0
    }

    /// Whether every number of the state is finite.
    pub fn is_finite(&self) -> bool {
        let p = &self.player;
        [
            p.position,
            p.velocity,
            p.up,
            self.camera.up,
            self.camera.forward,
            self.heading,
        ]
        .iter()
        .all(|v| v.is_finite())
            && self.robot.legs.iter().all(|l| l.foot.is_finite())
            && self.robot.body_up().is_finite()
            && self
                .props
                .iter()
                .all(|c| c.body.position.is_finite() && c.body.velocity.is_finite())
    }
}

/// A crate's triangles placed at `centre`.
fn prop_geometry(local: &[[Vec3; 3]], centre: Vec3) -> engine_physics::env::SceneGeometry {
    engine_physics::env::SceneGeometry::from_triangles(
        local
            .iter()
            .map(|t| [t[0] + centre, t[1] + centre, t[2] + centre])
            .collect(),
        Vec::new(),
        engine_physics::env::BuildPreset::Fastest,
    )
}

/// FNV-1a, 64 bits.
struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= x as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    fn vec3(&mut self, v: Vec3) {
        for c in v.to_array() {
            self.bytes(&c.to_bits().to_le_bytes());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine_physics::env::shapes::cube;
    use engine_physics::env::{BuildPreset, SceneGeometry};
    use engine_physics::gravity::{GravitySource, Shape};

    fn box_world() -> (GravityField, EnvironmentQueries) {
        crate::player_demo::box_planet()
    }

    fn sim() -> Sim {
        let (field, env) = box_world();
        Sim::new(field, env, Vec3::new(-1.0, 2.26, 0.0), Vec3::X)
    }

    /// A scripted run: forward with a turn now and then and a jump.
    fn inputs(n: usize, twist: usize) -> Vec<StepInput> {
        (0..n)
            .map(|k| StepInput {
                forward: 1.0,
                right: if k % 97 < 20 { 0.5 } else { 0.0 },
                turn: if k == twist { 0.01 } else { 0.0 },
                jump: k == 150,
                interact: false,
            })
            .collect()
    }

    fn run(inputs: &[StepInput]) -> (u64, Sim) {
        let mut s = sim();
        for i in inputs {
            s.step(i);
        }
        (s.hash(), s)
    }

    #[test]
    fn the_same_inputs_give_the_same_state_and_one_changed_input_another() {
        let a = run(&inputs(400, usize::MAX)).0;
        let b = run(&inputs(400, usize::MAX)).0;
        assert_eq!(a, b, "bit-identical");
        let c = run(&inputs(400, 200)).0;
        assert_ne!(a, c, "a 0.01 rad turn at step 200");
    }

    #[test]
    fn walking_forward_goes_round_two_edges_with_the_camera_following_at_its_rate() {
        let mut s = sim();
        let mut max_rate: f32 = 0.0;
        let mut prev_up = s.camera.up;
        let mut on_side = false;
        let (mut body_min, mut leg_min) = (f32::INFINITY, f32::INFINITY);
        for _ in 0..480 {
            s.step(&StepInput {
                forward: 1.0,
                ..Default::default()
            });
            let a = prev_up.angle_between(s.camera.up);
            max_rate = max_rate.max(a / STEP);
            prev_up = s.camera.up;
            // The sphere never sinks into the box.
            let h = s.env.closest_point(s.player.position, 10.0).unwrap();
            assert!(h.distance > s.player.config.radius - 0.01, "{}", h.distance);
            on_side |= s.player.up.dot(Vec3::X) > 0.95 && s.camera.up.dot(Vec3::X) > 0.9;
            // The robot's body spheres, leg joints (but the feet) and bones stay out of the
            // box, measured against the box itself (its exact signed distance), not the IK's
            // own clearance estimate.
            let sdf = |p: Vec3| {
                let q = p.abs() - Vec3::splat(2.0);
                q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
            };
            let rig = &s.robot.rig;
            for (c, r) in &rig.body {
                let p = s.robot.body_position + s.robot.body_rotation * *c;
                body_min = body_min.min(sdf(p) - r);
            }
            for leg in &s.robot.legs {
                let j = &leg.pose.joints;
                for p in &j[..j.len() - 1] {
                    leg_min = leg_min.min(sdf(*p) - rig.joint_radius);
                }
                for w in j.windows(2) {
                    for k in 1..4 {
                        leg_min = leg_min.min(sdf(w[0].lerp(w[1], k as f32 / 4.0)));
                    }
                }
            }
        }
        println!("least clearance: body {body_min} m, legs {leg_min} m");
        assert!(body_min >= 0.0, "the body entered the box: {body_min}");
        assert!(leg_min >= 0.0, "a leg entered the box: {leg_min}");
        // 9.6 m in 8 s (at the robot's 1.2 m/s) from 1 m before the +X edge: down the +X face (up +X, the camera's
        // following) and over the next edge onto the bottom (up -Y).
        assert!(on_side, "never stood on the +X face");
        assert!(s.player.up.dot(-Vec3::Y) > 0.95, "up {}", s.player.up);
        assert!(s.camera.up.dot(-Vec3::Y) > 0.9, "camera up {}", s.camera.up);
        assert!(max_rate <= CAMERA_RATE + 1e-3, "{max_rate}");
        assert!(s.is_finite());
    }

    #[test]
    fn the_camera_stops_in_front_of_a_wall_between_it_and_the_robot() {
        let (field, mut env) = box_world();
        // A wall 1.5 m behind the robot (which faces +X from x = -1 on the top face).
        env.add(SceneGeometry::from_triangles(
            cube(Vec3::new(-2.5, 3.0, 0.0), Vec3::new(0.05, 1.0, 1.0)),
            vec![],
            BuildPreset::Fast,
        ));
        let s = Sim::new(field, env, Vec3::new(-1.0, 2.26, 0.0), Vec3::X);
        let target = s.camera_target();
        let eye = s.camera_eye(3.0, 1.2);
        // Measured with the queries: the eye keeps its radius from every surface, and nothing
        // lies between it and the robot.
        let h = s.env.closest_point(eye, 10.0).unwrap();
        assert!(h.distance >= CAMERA_RADIUS - 1e-3, "{}", h.distance);
        let to = eye - target;
        assert!(!s.env.ray_any(target, to.normalize(), to.length()));
        // It stopped at the wall (its face at x = -2.45), not 3 m back.
        assert!(eye.x > -2.45 && eye.x < -2.2, "{eye}");
        // Without the wall: the full distance.
        let (field, env) = box_world();
        let open = Sim::new(field, env, Vec3::new(-1.0, 2.26, 0.0), Vec3::X);
        let e = open.camera_eye(3.0, 1.2);
        let want = open.camera_target() - open.camera.forward * 3.0 + open.camera.up * 1.2;
        assert!((e - want).length() < 1e-5, "{e} vs {want}");
    }

    /// A 6 m square room: floor at y = 0, ceiling at y = 3, a plane source on each pulling
    /// towards it (the ceiling's off at first), and a generator by the spawn that flips both.
    fn room() -> Sim {
        use crate::puzzle::Generator;
        use engine_core::math::Quat;
        let mut field = GravityField::new();
        let floor = field.add(GravitySource::new(Shape::Plane { range: 3.0 }, 9.81));
        let mut ceiling_source = GravitySource::new(Shape::Plane { range: 3.0 }, 9.81).at(
            Vec3::new(0.0, 3.0, 0.0),
            Quat::from_rotation_x(std::f32::consts::PI),
        );
        ceiling_source.enabled = false;
        let ceiling = field.add(ceiling_source);
        let mut env = EnvironmentQueries::new();
        for y in [-0.05, 3.05] {
            env.add(SceneGeometry::from_triangles(
                cube(Vec3::new(0.0, y, 0.0), Vec3::new(3.0, 0.05, 3.0)),
                vec![],
                BuildPreset::Fast,
            ));
        }
        let generator = Generator {
            name: "gen".into(),
            guid: engine_core::guid::Guid::NIL,
            position: Vec3::new(0.5, 0.5, 0.0),
            radius: 1.5,
            sources: vec![floor, ceiling],
            targets: vec![],
            on: true,
            authored_on: true,
        };
        Sim::new(field, env, Vec3::new(0.0, 0.26, 0.0), Vec3::X).with_generators(vec![generator])
    }

    #[test]
    fn a_generator_swaps_floor_for_ceiling_and_the_robot_falls_up_onto_it() {
        let mut s = room();
        let idle = StepInput::default();
        for _ in 0..30 {
            s.step(&idle);
        }
        assert!(s.player.grounded && s.player.up.dot(Vec3::Y) > 0.99);
        // Interact (held for 10 steps: one press, one flip).
        let press = StepInput {
            interact: true,
            ..Default::default()
        };
        for _ in 0..10 {
            s.step(&press);
        }
        assert!(!s.generators[0].on, "flipped once");
        let mut max_rate: f32 = 0.0;
        let mut prev = s.camera.up;
        for _ in 0..150 {
            s.step(&idle);
            max_rate = max_rate.max(prev.angle_between(s.camera.up) / STEP);
            prev = s.camera.up;
        }
        // On the ceiling, up -Y, resting: its clearance from the ceiling is its radius,
        // measured with the queries.
        assert!(s.player.up.dot(-Vec3::Y) > 0.99, "up {}", s.player.up);
        assert!(s.player.grounded);
        let h = s.env.closest_point(s.player.position, 5.0).unwrap();
        assert!(
            (h.point.y - 3.0).abs() < 1e-3,
            "on the ceiling: {}",
            h.point
        );
        assert!(
            (h.distance - s.player.config.radius).abs() < 0.01,
            "{}",
            h.distance
        );
        assert!(
            s.camera.up.dot(-Vec3::Y) > 0.99,
            "the camera turned over too"
        );
        assert!(max_rate <= CAMERA_RATE + 1e-3, "{max_rate}");
        // Out of range, interacting does nothing.
        let before = s.generators[0].on;
        for k in 0..4 {
            s.step(&StepInput {
                interact: k % 2 == 0,
                ..Default::default()
            });
        }
        assert_eq!(s.generators[0].on, before, "3 m away: out of reach");
    }

    #[test]
    fn a_generator_toggled_in_mid_air_sends_the_robot_to_the_ceiling() {
        let mut s = room();
        for _ in 0..30 {
            s.step(&StepInput::default());
        }
        s.step(&StepInput {
            jump: true,
            ..Default::default()
        });
        for _ in 0..6 {
            s.step(&StepInput::default());
        }
        assert!(!s.player.grounded, "in the air");
        // Still within the generator's 1.5 m: the press flips it there.
        s.step(&StepInput {
            interact: true,
            ..Default::default()
        });
        assert!(!s.generators[0].on && !s.player.grounded);
        for _ in 0..150 {
            s.step(&StepInput::default());
        }
        assert!(s.player.grounded && s.player.up.dot(-Vec3::Y) > 0.99);
        let h = s.env.closest_point(s.player.position, 5.0).unwrap();
        assert!(
            (h.point.y - 3.0).abs() < 1e-3,
            "on the ceiling: {}",
            h.point
        );
    }

    #[test]
    fn walking_over_a_convex_edge_onto_a_wall_and_back() {
        let mut s = sim();
        let ahead = StepInput {
            forward: 1.0,
            ..Default::default()
        };
        let mut steps = 0;
        while s.player.up.dot(Vec3::X) < 0.99 {
            s.step(&ahead);
            steps += 1;
            assert!(steps < 200, "never reached the +X face");
        }
        // On the wall (the box's +X face), a little way down it.
        for _ in 0..20 {
            s.step(&ahead);
        }
        let h = s.env.closest_point(s.player.position, 5.0).unwrap();
        assert!(
            (h.point.x - 2.0).abs() < 1e-3,
            "on the +X face: {}",
            h.point
        );
        // Back: the stick pulled the other way walks up the wall and over the edge again.
        let back = StepInput {
            forward: -1.0,
            ..Default::default()
        };
        let mut steps = 0;
        while s.player.up.dot(Vec3::Y) < 0.99 {
            s.step(&back);
            steps += 1;
            assert!(steps < 200, "never came back over the edge");
        }
        for _ in 0..20 {
            s.step(&back);
        }
        let h = s.env.closest_point(s.player.position, 5.0).unwrap();
        assert!((h.point.y - 2.0).abs() < 1e-3, "back on top: {}", h.point);
        for _ in 0..10 {
            s.step(&StepInput::default());
        }
        assert!(s.player.grounded && s.is_finite());
        assert!(s.camera.up.dot(Vec3::Y) > 0.95, "the camera came back too");
    }

    #[test]
    fn a_crate_falls_after_a_toggle_and_comes_to_rest_on_the_ceiling() {
        let mut s = room();
        // A 0.4 m crate standing on the floor 1.5 m from the robot.
        let c = Vec3::new(1.5, 0.2, 1.0);
        let tris = cube(c, Vec3::splat(0.2));
        s.add_prop("crate".into(), 0, tris, engine_core::math::Mat4::IDENTITY);
        let idle = StepInput::default();
        for _ in 0..30 {
            s.step(&idle);
        }
        let rest = s.props[0].body.position;
        assert!((rest - c).length() < 0.01, "it stays on the floor: {rest}");
        s.step(&StepInput {
            interact: true,
            ..Default::default()
        });
        for _ in 0..180 {
            s.step(&idle);
        }
        let body = s.props[0].body;
        assert!(body.velocity.length() < 0.01, "at rest: {}", body.velocity);
        // Its clearance from the level (its own triangles out of the queries): its half size,
        // from the ceiling.
        let slot = s.props[0].slot;
        let own = s.env.remove(slot).unwrap();
        let h = s.env.closest_point(body.position, 5.0).unwrap();
        assert!(
            (h.point.y - 3.0).abs() < 1e-3,
            "against the ceiling: {}",
            h.point
        );
        assert!((h.distance - 0.2).abs() < 0.01, "{}", h.distance);
        s.props[0].slot = s.env.add(own);
        // The robot can stand on it: its triangles are in the queries where the body is.
        let top = s
            .env
            .ray_cast(body.position + Vec3::Y * -1.0, Vec3::Y, 2.0)
            .unwrap();
        assert!((top.t - (1.0 - 0.2)).abs() < 1e-3, "{}", top.t);
    }

    #[test]
    fn the_robot_respawns_after_falling_out_of_every_source_and_an_exit_completes() {
        // A 4 m platform with a 1 m-range plane source; an exit 1.5 m ahead on it.
        let mut field = GravityField::new();
        field.add(GravitySource::new(Shape::Plane { range: 1.0 }, 9.81));
        let mut env = EnvironmentQueries::new();
        env.add(SceneGeometry::from_triangles(
            cube(Vec3::new(0.0, -0.05, 0.0), Vec3::new(2.0, 0.05, 2.0)),
            vec![],
            BuildPreset::Fast,
        ));
        let spawn = Vec3::new(0.0, 0.26, 0.0);
        let exit = crate::puzzle::Marker {
            position: Vec3::new(1.5, 0.26, 0.0),
            radius: 0.5,
        };
        let mut s = Sim::new(field, env, spawn, Vec3::X).with_markers(vec![exit], vec![]);
        let ahead = StepInput {
            forward: 1.0,
            ..Default::default()
        };
        for _ in 0..75 {
            s.step(&ahead);
        }
        assert!(s.completed, "reached the exit");
        // On off the edge and beyond the source's reach: adrift, then back at the spawn.
        let mut furthest: f32 = 0.0;
        let mut respawned_at = None;
        for k in 0..400 {
            s.step(&ahead);
            furthest = furthest.max(s.player.position.x);
            if s.respawns > 0 && respawned_at.is_none() {
                respawned_at = Some(k);
                assert!(
                    (s.player.position - spawn).length() < 0.1,
                    "{}",
                    s.player.position
                );
            }
            assert!(s.is_finite());
        }
        assert!(furthest > 2.5, "it left the platform: {furthest}");
        assert!(respawned_at.is_some(), "it came back");
        assert!(s.completed, "completion is kept");
    }

    #[test]
    fn wild_inputs_never_put_a_nan_in_the_state() {
        // A seeded xorshift: the same "random" inputs every run.
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut s = sim();
        for k in 0..1500 {
            let r = next();
            let v = |shift: u32| ((r >> shift) & 0xff) as f32 / 127.5 - 1.0;
            let bad = [f32::NAN, f32::INFINITY, -1e30, 1e-40];
            let input = StepInput {
                forward: if k % 301 == 7 {
                    bad[(r % 4) as usize]
                } else {
                    v(0) * 1.5
                },
                right: v(8) * 1.5,
                turn: if k % 211 == 3 { f32::NAN } else { v(16) * 0.2 },
                jump: (r >> 24) & 0x1f == 0,
                interact: (r >> 30) & 1 == 1,
            };
            s.step(&input);
            assert!(s.is_finite(), "step {k}: {input:?}");
        }
        // Still on (or near) the box: no escape through a face.
        let h = s.env.closest_point(s.player.position, 100.0).unwrap();
        assert!(h.distance < 5.0, "{}", h.distance);
    }
}
