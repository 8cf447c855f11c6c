//! A level of several scenes, streamed: composes engine-core's `Streamer` (worker threads read,
//! parse and prepare scenes), the renderer (scenes uploaded under the profile's per-frame
//! budget, drawn as one world), the environment queries (one BVH per scene) and gravity (the
//! sources of every active scene). Streaming volumes load and unload scenes as the viewer
//! enters them; GUID references are re-resolved whenever the set of active scenes changes.

use std::collections::BTreeSet;
use std::sync::Arc;

use engine_core::level::{
    resolve_references, stream_volumes, LevelManifest, Resolution, StreamVolume,
};
use engine_core::math::Vec3;
use engine_core::scene::SceneAsset;
use engine_core::streaming::{Event, Prepare, StageTimes, Streamer, Timing};
use engine_physics::env::{BuildPreset, EnvironmentQueries, SceneGeometry, SceneSlot};
use engine_physics::gravity::{level_from_scene, GravityField, GravityLevel};
use engine_render::lighting::punctual::{lights_of, PunctualLight};
use engine_render::profile::RenderConfig;
use engine_render::{
    prepare_scene, MaterialRegistry, PreparedScene, Renderer, SceneId, WorldScene,
};

/// What a worker makes of a parsed scene.
pub struct Payload {
    /// CPU ms of the BVH build and of the renderer's preparation (within the prepare stage).
    pub bvh_ms: f64,
    pub render_prep_ms: f64,
    pub render: Option<PreparedScene>,
    pub geometry: SceneGeometry,
    pub gravity: GravityLevel,
    pub volumes: Vec<StreamVolume>,
    /// Its point and spot lights (world space), their shadow settings validated.
    pub lights: Vec<PunctualLight>,
    /// Its puzzle pieces (generators, crates, exits, checkpoints, spawn), checked. Crates move:
    /// their meshes are not in `geometry`.
    pub pieces: crate::puzzle::Pieces,
}

/// What a worker does with a parsed scene (the same for the streaming demo's world and the
/// game's simulation): volumes, gravity, lights, puzzle pieces, the BVH of its static
/// geometry, and with `render` the renderer's upload data (`config` and `kinds` must be the
/// renderer's). A mistake in any of them fails the scene with a message naming its file.
pub fn prepare(render: Option<(RenderConfig, MaterialRegistry)>) -> Prepare<Payload> {
    Arc::new(move |asset, scene| {
        let file = asset.source.clone();
        let named = |e: String| format!("{file}: {e}");
        let volumes = stream_volumes(&file, scene).map_err(|e| e.to_string())?;
        let gravity = level_from_scene(scene).map_err(|e| named(e.to_string()))?;
        let lights = lights_of(asset, scene).map_err(|e| named(e.to_string()))?;
        let pieces =
            crate::puzzle::pieces_of(asset, scene, &gravity).map_err(|e| named(e.to_string()))?;
        let t = std::time::Instant::now();
        let geometry = if pieces.crates.is_empty() {
            SceneGeometry::from_scene(asset, scene, BuildPreset::default())
        } else {
            let mut fixed = scene.clone();
            for c in &pieces.crates {
                fixed.nodes[c.node].mesh = None;
            }
            SceneGeometry::from_scene(asset, &fixed, BuildPreset::default())
        };
        let bvh_ms = t.elapsed().as_secs_f64() * 1e3;
        let t = std::time::Instant::now();
        let render = match &render {
            Some((config, kinds)) => {
                Some(prepare_scene(asset, scene, config, kinds).map_err(|e| named(e.to_string()))?)
            }
            None => None,
        };
        let render_prep_ms = t.elapsed().as_secs_f64() * 1e3;
        Ok(Payload {
            bvh_ms,
            render_prep_ms,
            render,
            geometry,
            gravity,
            volumes,
            lights,
            pieces,
        })
    })
}

pub struct ActiveScene {
    pub name: String,
    pub file: String,
    pub asset: Arc<SceneAsset>,
    pub render: Option<SceneId>,
    pub env: SceneSlot,
    pub gravity: GravityLevel,
    pub volumes: Vec<StreamVolume>,
    pub lights: Vec<PunctualLight>,
    pub times: StageTimes,
    pub bvh_ms: f64,
    pub render_prep_ms: f64,
    /// Bytes the renderer uploads for it.
    pub upload_bytes: u64,
}

pub struct World {
    pub streamer: Streamer<Payload>,
    pub active: Vec<ActiveScene>,
    pub env: EnvironmentQueries,
    pub field: GravityField,
    /// The references of the active scenes, resolved against them.
    pub references: Vec<Resolution>,
    /// Volumes the viewer is inside: (scene, volume node).
    inside: BTreeSet<(String, String)>,
}

impl World {
    /// A world for `manifest`. With `render`, workers also prepare the renderer's upload data
    /// (`config` and `kinds` must be the renderer's).
    pub fn new(
        manifest: LevelManifest,
        render: Option<(RenderConfig, MaterialRegistry)>,
        workers: usize,
        timing: Timing,
    ) -> World {
        let prepare = prepare(render);
        let start: Vec<String> = manifest
            .scenes
            .iter()
            .filter(|s| s.start)
            .map(|s| s.name.clone())
            .collect();
        let mut streamer = Streamer::with_attach(
            manifest,
            Some(crate::bake::attach_hook()),
            prepare,
            workers,
            timing,
        );
        for s in start {
            streamer.request_load(&s);
        }
        World {
            streamer,
            active: Vec::new(),
            env: EnvironmentQueries::new(),
            field: GravityField::new(),
            references: Vec::new(),
            inside: BTreeSet::new(),
        }
    }

    /// One frame: volumes the viewer entered request their loads and unloads; finished loads
    /// become active (uploaded to `renderer` under its budget, added to the queries and the
    /// field); unloaded scenes are freed everywhere. Returns the streamer's events.
    pub fn update(
        &mut self,
        viewer: Vec3,
        mut renderer: Option<&mut Renderer<'_>>,
    ) -> Result<Vec<Event>, String> {
        let volumes = self
            .active
            .iter()
            .flat_map(|a| a.volumes.iter().map(move |v| (a.name.as_str(), v)));
        crate::level::request_entered(&mut self.streamer, volumes, viewer, &mut self.inside);
        let events = self.streamer.update();
        let mut changed = false;
        for loaded in self.streamer.take_ready() {
            let p = loaded.payload;
            let upload_bytes = p.render.as_ref().map_or(0, |r| r.upload_bytes());
            let mut lights = p.lights;
            let render = match (renderer.as_deref_mut(), p.render) {
                (Some(r), Some(prepared)) => {
                    // Its lights first, so that the lit variants it needs are made in the
                    // background with the rest (the union is set again below).
                    r.lights.extend(lights.iter().cloned());
                    let id = r
                        .add_prepared(prepared, true)
                        .map_err(|e| format!("{}: {e}", loaded.name))?;
                    // Their shadow masks are this scene's bake.
                    engine_render::lighting::punctual::set_mask_scene(&mut lights, id);
                    Some(id)
                }
                _ => None,
            };
            let file = self
                .streamer
                .manifest()
                .file_of(&loaded.name)
                .map(|f| f.display().to_string())
                .unwrap_or_default();
            self.active.push(ActiveScene {
                env: self.env.add(p.geometry),
                name: loaded.name,
                file,
                asset: loaded.asset,
                render,
                gravity: p.gravity,
                volumes: p.volumes,
                lights,
                times: loaded.times,
                bvh_ms: p.bvh_ms,
                render_prep_ms: p.render_prep_ms,
                upload_bytes,
            });
            changed = true;
        }
        for name in self.streamer.unloading() {
            if let Some(i) = self.active.iter().position(|a| a.name == name) {
                let a = self.active.remove(i);
                if let (Some(r), Some(id)) = (renderer.as_deref_mut(), a.render) {
                    r.remove_scene(id);
                }
                self.env.remove(a.env);
                changed = true;
            }
            self.streamer.finished_unload(&name);
        }
        if changed {
            self.rebuild()?;
            // The renderer draws the point and spot lights of every active scene.
            if let Some(r) = renderer {
                r.lights = self.active.iter().flat_map(|a| a.lights.clone()).collect();
            }
        }
        Ok(events)
    }

    /// The field and the references of the scenes active now.
    fn rebuild(&mut self) -> Result<(), String> {
        let mut field = GravityField::new();
        for a in &self.active {
            for s in a.gravity.field.sources() {
                field.add(s.clone());
            }
            if field.global.is_none() {
                field.global = a.gravity.field.global;
            }
        }
        self.field = field;
        let scenes: Vec<(&str, &str, &engine_core::scene::Scene)> = self
            .active
            .iter()
            .filter_map(|a| {
                a.asset
                    .main_scene()
                    .map(|s| (a.name.as_str(), a.file.as_str(), s))
            })
            .collect();
        self.references = resolve_references(&scenes).map_err(|e| e.to_string())?;
        Ok(())
    }

    /// The active scenes the renderer has, to draw as one world.
    pub fn render_list(&self) -> Vec<WorldScene<'_>> {
        self.active
            .iter()
            .filter_map(|a| {
                Some(WorldScene {
                    id: a.render?,
                    asset: &a.asset,
                    scene: a.asset.main_scene()?,
                })
            })
            .collect()
    }

    #[cfg(test)]
    pub fn is_active(&self, name: &str) -> bool {
        self.active.iter().any(|a| a.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine_core::streaming::SceneState;

    fn manifest() -> LevelManifest {
        LevelManifest::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../levels/stream/level.json"),
        )
        .unwrap()
    }

    /// Every triangle of `scene` in world space (written here, independently of the BVH).
    fn triangles(asset: &SceneAsset) -> Vec<[Vec3; 3]> {
        let scene = asset.main_scene().unwrap();
        let mut out = Vec::new();
        for node in &scene.nodes {
            let Some(m) = node.mesh else { continue };
            for p in &asset.meshes[m].primitives {
                for t in p.indices.chunks_exact(3) {
                    out.push(
                        [t[0], t[1], t[2]]
                            .map(|i| node.world.transform_point3(p.positions[i as usize])),
                    );
                }
            }
        }
        out
    }

    #[test]
    fn gravity_and_queries_over_active_scenes_equal_one_merged_scene() {
        let mut world = World::new(manifest(), None, 0, Timing::Frames(1));
        // Everything active: the hub starts; ask for the others by hand.
        world.streamer.request_load("east");
        world.streamer.request_load("west");
        for _ in 0..3 {
            world.update(Vec3::new(0.0, 50.0, 0.0), None).unwrap();
        }
        for n in ["hub", "east", "west"] {
            assert_eq!(world.streamer.state(n), Some(&SceneState::Active), "{n}");
        }
        // The merged scene: every node of the three files in one scene, every triangle in one
        // soup.
        let assets: Vec<_> = world.active.iter().map(|a| a.asset.clone()).collect();
        let mut merged = engine_core::scene::Scene::default();
        let mut soup = Vec::new();
        for a in &assets {
            merged
                .nodes
                .extend(a.main_scene().unwrap().nodes.iter().cloned().map(|mut n| {
                    n.parent = None;
                    n.children.clear();
                    n
                }));
            soup.extend(triangles(a));
        }
        let field = level_from_scene(&merged).unwrap().field;
        let mut env = EnvironmentQueries::new();
        env.add(SceneGeometry::from_triangles(
            soup,
            vec![],
            BuildPreset::default(),
        ));
        let mut compared = 0;
        for i in 0..40 {
            for j in 0..5 {
                let p = Vec3::new(
                    i as f32 * 2.0 - 40.0,
                    j as f32 * 1.5 - 1.0,
                    (i * 7 % 11) as f32 - 5.0,
                );
                let (a, b) = (world.field.sample(p, Vec3::Y), field.sample(p, Vec3::Y));
                assert!(
                    (a.acceleration - b.acceleration).length() < 1e-5,
                    "{p}: {a:?} vs {b:?}"
                );
                let (a, b) = (
                    world.env.closest_point(p, 100.0),
                    env.closest_point(p, 100.0),
                );
                assert_eq!(a.is_some(), b.is_some(), "{p}");
                if let (Some(a), Some(b)) = (a, b) {
                    assert!(
                        (a.distance - b.distance).abs() < 1e-5,
                        "{p}: {} vs {}",
                        a.distance,
                        b.distance
                    );
                    compared += 1;
                }
            }
        }
        assert!(compared > 150, "{compared}");
        // East's plane source (strength 9.81, range 8) pulls down over the east floor: at 1 m,
        // 9.81 × (1 − 1/8) — the field is not trivially empty.
        let a = world
            .field
            .sample(Vec3::new(25.0, 1.0, 0.0), Vec3::Y)
            .acceleration;
        assert!((a.y + 9.81 * 7.0 / 8.0).abs() < 1e-4, "{a}");
    }

    #[test]
    fn volumes_stream_scenes_and_references_follow_them() {
        let mut world = World::new(manifest(), None, 0, Timing::Frames(1));
        world.update(Vec3::ZERO, None).unwrap();
        world.update(Vec3::ZERO, None).unwrap();
        assert!(world.is_active("hub") && !world.is_active("east"));
        // The hub's generator refers to a source in east: unresolved while east is not active.
        assert_eq!(world.references.len(), 1);
        assert_eq!(world.references[0].to, None);
        // Into the east volume: east loads, the reference resolves.
        for _ in 0..3 {
            world.update(Vec3::new(9.0, 1.0, 0.0), None).unwrap();
        }
        assert!(world.is_active("east"));
        assert_eq!(
            world.references[0].to.as_ref().map(|t| t.0.as_str()),
            Some("east")
        );
        // Walk on to the west: west loads; its volume unloads east; the reference unresolves.
        for x in [0.0, -9.0, -9.0, -9.0, -14.0, -14.0, -14.0] {
            world.update(Vec3::new(x, 1.0, 0.0), None).unwrap();
        }
        assert!(world.is_active("west") && !world.is_active("east"));
        assert_eq!(world.references[0].to, None);
        assert_eq!(world.env.scenes().count(), 2, "hub and west only");
        assert!(
            world
                .field
                .sample(Vec3::new(25.0, 1.0, 0.0), Vec3::Y)
                .acceleration
                .length()
                < 1e-6
        );
    }
}
