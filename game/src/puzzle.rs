//! Puzzle pieces authored in node `extras` (docs/level-format.md): **generators** switch
//! gravity sources (by name in their scene, or by GUID in any scene of the level) when the
//! robot interacts within their radius (each source flips; the generator's own on/off state,
//! what it shows, flips with them); **crates**, bodies that fall along the field; **exits**,
//! **checkpoints** and the **spawn**.

use engine_core::guid::Guid;
use engine_core::math::{Mat4, Vec3};
use engine_core::scene::{Scene, SceneAsset};
use engine_physics::gravity::{GravityField, GravityLevel, SourceId};

/// A generator: where it is, how near the robot must be, the sources it drives and whether it
/// shows on or off.
#[derive(Debug, Clone, PartialEq)]
pub struct Generator {
    pub name: String,
    /// Its node's GUID (its state is kept by it while its scene is unloaded).
    pub guid: Guid,
    pub position: Vec3,
    pub radius: f32,
    /// The sources it drives that are in the field now (re-resolved from `targets` whenever
    /// the level's active scenes change).
    pub sources: Vec<SourceId>,
    /// The GUIDs of the source nodes it drives, in whichever scene they are.
    pub targets: Vec<Guid>,
    pub on: bool,
    /// What it showed when the level loaded.
    pub authored_on: bool,
}

impl Generator {
    /// An interaction: every source it drives switches (on to off, off to on — so one
    /// generator can swap a floor's pull for a ceiling's), and so does its own state.
    pub fn flip(&mut self, field: &mut GravityField) {
        for &s in &self.sources {
            let enabled = field.source(s).is_some_and(|g| g.enabled);
            field.set_enabled(s, !enabled);
        }
        self.on = !self.on;
    }
}

/// A generator that is not valid, naming the node and the field.
#[derive(Debug, Clone, PartialEq)]
pub struct PuzzleError {
    pub node: String,
    pub field: &'static str,
    pub problem: String,
}

impl std::fmt::Display for PuzzleError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "node {:?}: extras.generator.{}: {}",
            self.node, self.field, self.problem
        )
    }
}

impl std::error::Error for PuzzleError {}

/// The generators of `scene`: nodes whose extras hold
/// `"generator": {"toggles": ["source name", {"ref": "<guid>"}, ...], "radius": 1.5, "on": true}`
/// (radius in metres, default 1.5, in (0, 100]; `on` default true), the sources named as the
/// gravity level names them (`gravity.name`, else the node's name) or referred to by their
/// node's GUID (possibly in another scene; `toggles` may be one such reference alone).
pub fn generators_of(scene: &Scene, gravity: &GravityLevel) -> Result<Vec<Generator>, PuzzleError> {
    let mut out = Vec::new();
    for (i, node) in scene.nodes.iter().enumerate() {
        let Some(g) = node.extras.as_ref().and_then(|e| e.get("generator")) else {
            continue;
        };
        let name = node.name.clone().unwrap_or_else(|| format!("node{i}"));
        let err = |field: &'static str, problem: String| PuzzleError {
            node: name.clone(),
            field,
            problem,
        };
        let obj = g
            .as_object()
            .ok_or_else(|| err("(itself)", format!("{g} is not an object")))?;
        for k in obj.keys() {
            if !["toggles", "radius", "on"].contains(&k.as_str()) {
                return Err(PuzzleError {
                    node: name.clone(),
                    field: "(unknown)",
                    problem: format!("unknown setting {k:?} (toggles, radius, on)"),
                });
            }
        }
        let toggles: Vec<&serde_json::Value> = match obj.get("toggles") {
            Some(serde_json::Value::Array(a)) => a.iter().collect(),
            Some(r @ serde_json::Value::Object(_)) => vec![r],
            _ => {
                return Err(err(
                    "toggles",
                    "must be a list of gravity source names or {\"ref\": guid}".into(),
                ))
            }
        };
        let mut sources = Vec::new();
        let mut targets = Vec::new();
        for t in toggles {
            if let Some(r) = t.as_object().and_then(|o| o.get("ref")) {
                let g = r
                    .as_str()
                    .and_then(|s| s.parse::<Guid>().ok())
                    .ok_or_else(|| err("toggles", format!("{t} is not a GUID reference")))?;
                if let Some(s) = gravity.sources.iter().find(|s| s.guid == g) {
                    sources.push(s.id);
                }
                targets.push(g);
                continue;
            }
            let n = t
                .as_str()
                .ok_or_else(|| err("toggles", format!("{t} is not a source name")))?;
            let s = gravity
                .sources
                .iter()
                .find(|s| s.name == n)
                .ok_or_else(|| {
                    err(
                        "toggles",
                        format!("no gravity source is named {n:?} in this scene"),
                    )
                })?;
            sources.push(s.id);
            targets.push(s.guid);
        }
        let radius = match obj.get("radius") {
            None => 1.5,
            Some(v) => match v.as_f64() {
                Some(r) if r > 0.0 && r <= 100.0 => r as f32,
                _ => return Err(err("radius", format!("{v} must be a number in (0, 100]"))),
            },
        };
        let on = match obj.get("on") {
            None => true,
            Some(serde_json::Value::Bool(b)) => *b,
            Some(v) => return Err(err("on", format!("{v} must be true or false"))),
        };
        let position = node.world.w_axis.truncate();
        if !position.is_finite() {
            return Err(err("(itself)", "its node's position is not finite".into()));
        }
        out.push(Generator {
            name,
            guid: node.guid,
            position,
            radius,
            sources,
            targets,
            on,
            authored_on: on,
        });
    }
    Ok(out)
}

/// The generator an interaction at `p` reaches: the nearest within its radius.
pub fn reached(generators: &[Generator], p: Vec3) -> Option<usize> {
    generators
        .iter()
        .enumerate()
        .filter(|(_, g)| g.position.distance(p) <= g.radius)
        .min_by(|a, b| {
            a.1.position
                .distance(p)
                .total_cmp(&b.1.position.distance(p))
        })
        .map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine_core::math::Mat4;
    use engine_core::procedural::SceneBuilder;
    use serde_json::json;

    fn scene_with(extras: serde_json::Value) -> engine_core::scene::SceneAsset {
        let mut b = SceneBuilder::new("g");
        let floor = b.node(None, Mat4::IDENTITY);
        let gen = b.node(None, Mat4::from_translation(Vec3::new(1.0, 0.5, 0.0)));
        let mut a = b.build();
        let s = &mut a.scenes[0];
        s.nodes[floor].name = Some("floor".into());
        s.nodes[floor].extras =
            Some(json!({"gravity": {"shape": "plane", "strength": 9.81, "range": 3.0}}));
        s.nodes[gen].name = Some("gen".into());
        s.nodes[gen].extras = Some(extras);
        a
    }

    #[test]
    fn exits_checkpoints_and_crates_are_read_and_their_mistakes_named() {
        let a = scene_with(json!({"exit": {"radius": 2.0}, "checkpoint": {}}));
        let s = a.main_scene().unwrap();
        let (exits, checkpoints) = markers_of(s).unwrap();
        assert_eq!(exits[0].radius, 2.0);
        assert_eq!(checkpoints[0].radius, 1.0, "the default");
        assert_eq!(exits[0].position, Vec3::new(1.0, 0.5, 0.0));
        let e = markers_of(
            scene_with(json!({"exit": {"radius": 0}}))
                .main_scene()
                .unwrap(),
        );
        assert_eq!(e.unwrap_err().field, "exit");
        let e = markers_of(
            scene_with(json!({"checkpoint": {"size": 1}}))
                .main_scene()
                .unwrap(),
        );
        assert_eq!(e.unwrap_err().field, "checkpoint");
        // A crate needs a mesh (the test node has none) and takes no settings.
        let e = crate_nodes(scene_with(json!({"crate": {}})).main_scene().unwrap()).unwrap_err();
        assert!(e.problem.contains("mesh"), "{e}");
        let e = crate_nodes(
            scene_with(json!({"crate": {"mass": 3}}))
                .main_scene()
                .unwrap(),
        );
        assert!(e.unwrap_err().problem.contains("no settings"));
    }

    #[test]
    fn generators_read_their_sources_and_name_their_mistakes() {
        let a =
            scene_with(json!({"generator": {"toggles": ["floor"], "radius": 2.0, "on": false}}));
        let s = a.main_scene().unwrap();
        let level = engine_physics::gravity::level_from_scene(s).unwrap();
        let g = generators_of(s, &level).unwrap();
        assert_eq!(g.len(), 1);
        assert_eq!((g[0].radius, g[0].on), (2.0, false));
        assert_eq!(g[0].sources, vec![level.find("floor").unwrap()]);
        assert_eq!(g[0].targets, vec![level.sources[0].guid]);
        assert_eq!(g[0].position, Vec3::new(1.0, 0.5, 0.0));
        assert_eq!(reached(&g, Vec3::new(2.5, 0.5, 0.0)), Some(0));
        assert_eq!(reached(&g, Vec3::new(3.5, 0.5, 0.0)), None);
        for (extras, field) in [
            (json!({"generator": {"toggles": ["ceiling"]}}), "toggles"),
            (json!({"generator": {"toggles": "floor"}}), "toggles"),
            (
                json!({"generator": {"toggles": ["floor"], "radius": -1}}),
                "radius",
            ),
            (
                json!({"generator": {"toggles": ["floor"], "on": "yes"}}),
                "on",
            ),
            (
                json!({"generator": {"toggles": ["floor"], "range": 2}}),
                "(unknown)",
            ),
        ] {
            let a = scene_with(extras.clone());
            let s = a.main_scene().unwrap();
            let level = engine_physics::gravity::level_from_scene(s).unwrap();
            let e = generators_of(s, &level).unwrap_err();
            assert_eq!(e.field, field, "{extras}: {e}");
            assert_eq!(e.node, "gen");
        }
    }
}

/// A dynamic prop (a crate): a body that falls along the current field and rests on surfaces,
/// and whose triangles the robot walks on and bumps into. Its body is the sphere inscribed in
/// its box (radius: the smallest half extent), so it rests a face's distance from a floor; it
/// does not turn.
pub struct Prop {
    pub name: String,
    /// Its node's GUID, and the scene it came with (None: added in code).
    pub guid: Guid,
    pub scene: Option<String>,
    /// Its node in the scene (the renderer moves that node).
    pub node: usize,
    pub body: engine_physics::player::Player,
    /// Its triangles relative to the body's centre.
    pub triangles: Vec<[Vec3; 3]>,
    /// Its slot in the environment queries (its triangles where the body is).
    pub slot: engine_physics::env::SceneSlot,
    /// The node's world matrix at load, and the body's centre then.
    pub start_world: engine_core::math::Mat4,
    pub start_centre: Vec3,
}

impl Prop {
    /// The node's world matrix for the body's position now.
    pub fn world(&self) -> engine_core::math::Mat4 {
        engine_core::math::Mat4::from_translation(self.body.position - self.start_centre)
            * self.start_world
    }
}

/// A node the robot completes the level at or saves its progress at: within `radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    pub position: Vec3,
    pub radius: f32,
}

/// Reads `{"radius": r}` (default 1, in (0, 100]) of a marker key, naming the node.
fn marker(
    name: &str,
    key: &'static str,
    v: &serde_json::Value,
    position: Vec3,
) -> Result<Marker, PuzzleError> {
    let err = |problem: String| PuzzleError {
        node: name.to_string(),
        field: key,
        problem,
    };
    let obj = v
        .as_object()
        .ok_or_else(|| err(format!("{v} is not an object")))?;
    if let Some(k) = obj.keys().find(|k| k.as_str() != "radius") {
        return Err(err(format!("unknown setting {k:?} (radius)")));
    }
    let radius = match obj.get("radius") {
        None => 1.0,
        Some(r) => match r.as_f64() {
            Some(x) if x > 0.0 && x <= 100.0 => x as f32,
            _ => return Err(err(format!("radius {r} must be a number in (0, 100]"))),
        },
    };
    Ok(Marker { position, radius })
}

/// The exits and checkpoints of a scene (`"exit": {"radius": 1}`, `"checkpoint": {...}`).
pub fn markers_of(scene: &Scene) -> Result<(Vec<Marker>, Vec<Marker>), PuzzleError> {
    let (mut exits, mut checkpoints) = (Vec::new(), Vec::new());
    for (i, node) in scene.nodes.iter().enumerate() {
        let Some(extras) = node.extras.as_ref() else {
            continue;
        };
        let name = node.name.clone().unwrap_or_else(|| format!("node{i}"));
        let p = node.world.w_axis.truncate();
        if let Some(v) = extras.get("exit") {
            exits.push(marker(&name, "exit", v, p)?);
        }
        if let Some(v) = extras.get("checkpoint") {
            checkpoints.push(marker(&name, "checkpoint", v, p)?);
        }
    }
    Ok((exits, checkpoints))
}

/// The nodes of `scene` marked `"crate": {}` (their meshes become props), checked.
pub fn crate_nodes(scene: &Scene) -> Result<Vec<usize>, PuzzleError> {
    let mut out = Vec::new();
    for (i, node) in scene.nodes.iter().enumerate() {
        let Some(v) = node.extras.as_ref().and_then(|e| e.get("crate")) else {
            continue;
        };
        let name = node.name.clone().unwrap_or_else(|| format!("node{i}"));
        if !v.as_object().is_some_and(|o| o.is_empty()) {
            return Err(PuzzleError {
                node: name,
                field: "(crate)",
                problem: format!("{v}: a crate takes no settings yet ({{}})"),
            });
        }
        if node.mesh.is_none() {
            return Err(PuzzleError {
                node: name,
                field: "(crate)",
                problem: "a crate needs a mesh".into(),
            });
        }
        out.push(i);
    }
    Ok(out)
}

/// The world-space triangles of a node's mesh.
pub fn node_triangles(
    asset: &engine_core::scene::SceneAsset,
    node: &engine_core::scene::Node,
) -> Vec<[Vec3; 3]> {
    let mut out = Vec::new();
    let Some(mesh) = node.mesh.and_then(|m| asset.meshes.get(m)) else {
        return out;
    };
    for prim in &mesh.primitives {
        for idx in prim.indices.chunks_exact(3) {
            let get = |i: u32| {
                prim.positions
                    .get(i as usize)
                    .map(|p| node.world.transform_point3(*p))
                    .unwrap_or(Vec3::NAN)
            };
            out.push([get(idx[0]), get(idx[1]), get(idx[2])]);
        }
    }
    out
}

/// A crate as authored: its node, and its mesh's world-space triangles.
#[derive(Debug, Clone)]
pub struct CrateSpec {
    pub name: String,
    pub node: usize,
    pub guid: Guid,
    pub triangles: Vec<[Vec3; 3]>,
    pub world: Mat4,
}

/// Where the robot starts in a level: its sphere's centre and the way it faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spawn {
    pub position: Vec3,
    pub forward: Vec3,
}

/// Every puzzle piece of one scene, read (and checked) where the scene is prepared.
#[derive(Debug, Clone, Default)]
pub struct Pieces {
    pub generators: Vec<Generator>,
    pub crates: Vec<CrateSpec>,
    pub exits: Vec<Marker>,
    pub checkpoints: Vec<Marker>,
    pub spawn: Option<Spawn>,
}

/// The pieces of `scene`, its gravity `level` read: a mistake names the node and the key.
pub fn pieces_of(
    asset: &SceneAsset,
    scene: &Scene,
    gravity: &GravityLevel,
) -> Result<Pieces, PuzzleError> {
    let generators = generators_of(scene, gravity)?;
    let (exits, checkpoints) = markers_of(scene)?;
    let crates = crate_nodes(scene)?
        .into_iter()
        .map(|i| {
            let node = &scene.nodes[i];
            CrateSpec {
                name: node.name.clone().unwrap_or_else(|| format!("node{i}")),
                node: i,
                guid: node.guid,
                triangles: node_triangles(asset, node),
                world: node.world,
            }
        })
        .collect();
    Ok(Pieces {
        generators,
        crates,
        exits,
        checkpoints,
        spawn: spawn_of(scene)?,
    })
}

/// The node marked `"spawn": {}`: the robot's sphere starts at its position, facing its −Z
/// (a glTF camera's view direction) projected on the plane normal to its +Y; at most one.
pub fn spawn_of(scene: &Scene) -> Result<Option<Spawn>, PuzzleError> {
    let mut found: Option<(String, Spawn)> = None;
    for (i, node) in scene.nodes.iter().enumerate() {
        let Some(v) = node.extras.as_ref().and_then(|e| e.get("spawn")) else {
            continue;
        };
        let name = node.name.clone().unwrap_or_else(|| format!("node{i}"));
        let err = |problem: String| PuzzleError {
            node: name.clone(),
            field: "(spawn)",
            problem,
        };
        if !v.as_object().is_some_and(|o| o.is_empty()) {
            return Err(err(format!("{v}: a spawn takes no settings ({{}})")));
        }
        if let Some((first, _)) = &found {
            return Err(err(format!("a second spawn ({first:?} is the first)")));
        }
        let position = node.world.w_axis.truncate();
        let up = node.world.y_axis.truncate();
        let back = node.world.z_axis.truncate();
        let forward =
            (-back + up * back.dot(up) / up.length_squared().max(1e-30)).normalize_or_zero();
        if !position.is_finite() || forward == Vec3::ZERO || !forward.is_finite() {
            return Err(err(
                "its node's transform gives no position and facing".into()
            ));
        }
        found = Some((name.clone(), Spawn { position, forward }));
    }
    Ok(found.map(|(_, s)| s))
}
