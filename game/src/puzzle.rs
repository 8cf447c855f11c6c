//! Puzzle pieces authored in node `extras` (docs/level-format.md): **generators** switch named
//! gravity sources when the robot interacts within their radius (each source flips; the
//! generator's own on/off state, what it shows, flips with them). (Crates, exit
//! triggers and checkpoints come next, issue 18.)

use engine_core::math::Vec3;
use engine_core::scene::Scene;
use engine_physics::gravity::{GravityField, GravityLevel, SourceId};

/// A generator: where it is, how near the robot must be, the sources it drives and whether it
/// shows on or off.
#[derive(Debug, Clone, PartialEq)]
pub struct Generator {
    pub name: String,
    pub position: Vec3,
    pub radius: f32,
    pub sources: Vec<SourceId>,
    pub on: bool,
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
/// `"generator": {"toggles": ["source name", ...], "radius": 1.5, "on": true}` (radius in
/// metres, default 1.5, in (0, 100]; `on` default true), the sources named as the gravity
/// level names them (`gravity.name`, else the node's name).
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
        let toggles = obj
            .get("toggles")
            .and_then(|t| t.as_array())
            .ok_or_else(|| err("toggles", "must be a list of gravity source names".into()))?;
        let mut sources = Vec::new();
        for t in toggles {
            let n = t
                .as_str()
                .ok_or_else(|| err("toggles", format!("{t} is not a source name")))?;
            let id = gravity.find(n).ok_or_else(|| {
                err(
                    "toggles",
                    format!("no gravity source is named {n:?} in this scene"),
                )
            })?;
            sources.push(id);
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
            position,
            radius,
            sources,
            on,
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
    fn generators_read_their_sources_and_name_their_mistakes() {
        let a =
            scene_with(json!({"generator": {"toggles": ["floor"], "radius": 2.0, "on": false}}));
        let s = a.main_scene().unwrap();
        let level = engine_physics::gravity::level_from_scene(s).unwrap();
        let g = generators_of(s, &level).unwrap();
        assert_eq!(g.len(), 1);
        assert_eq!((g[0].radius, g[0].on), (2.0, false));
        assert_eq!(g[0].sources, vec![level.find("floor").unwrap()]);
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
