//! Gravity sources authored in a level's glTF: a node whose `extras` has a `gravity` object
//! becomes a source placed by the node's world transform. The schema is in
//! `docs/level-format.md`; every mistake is a typed [`AuthoringError`] naming the node.

use std::collections::HashMap;

use engine_core::guid::Guid;
use engine_core::math::{Vec2, Vec3};
use engine_core::scene::{NodeId, Scene};
use serde::Deserialize;
use serde_json::{Map, Value};

use super::{Faces, GravityField, GravitySource, LSide, Shape, SourceId, Tier};

/// The `extras` key that marks a gravity source.
pub const EXTRAS_KEY: &str = "gravity";

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AuthoringError {
    #[error("node {node}: extras.gravity must be a JSON object")]
    NotAnObject { node: String },
    #[error("node {node}: extras.gravity: {problem}")]
    Invalid { node: String, problem: String },
    #[error("node {node}: gravity sources need a uniform, unmirrored scale; the world scale is {scale:?}")]
    NonUniformScale { node: String, scale: [f32; 3] },
    #[error("node {node}: the world transform is not finite")]
    NonFiniteTransform { node: String },
    #[error("node {node}: zero scale on axis {axis} (world scale {scale:?}); a gravity source needs a uniform scale above zero")]
    ZeroScale {
        node: String,
        axis: char,
        scale: [f32; 3],
    },
    #[error(
        "two gravity sources are named {name:?} (nodes {first} and {second}); names must be unique"
    )]
    DuplicateName {
        name: String,
        first: String,
        second: String,
    },
    #[error("two global gravities (nodes {first} and {second}); a level has at most one")]
    DuplicateGlobal { first: String, second: String },
}

/// Where an authored source came from.
#[derive(Debug, Clone, PartialEq)]
pub struct AuthoredSource {
    pub id: SourceId,
    /// `gravity.name`, else the node's name, else `node<index>`.
    pub name: String,
    pub node: NodeId,
    pub guid: Guid,
}

/// A level's gravity: the field and the names that puzzles toggle sources by.
#[derive(Debug, Clone, Default)]
pub struct GravityLevel {
    pub field: GravityField,
    pub sources: Vec<AuthoredSource>,
    /// Name of the node that set the global gravity, if any.
    pub global_from: Option<String>,
}

impl GravityLevel {
    pub fn find(&self, name: &str) -> Option<SourceId> {
        self.sources.iter().find(|s| s.name == name).map(|s| s.id)
    }

    pub fn name_of(&self, id: SourceId) -> Option<&str> {
        self.sources
            .iter()
            .find(|s| s.id == id)
            .map(|s| s.name.as_str())
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SphereSpec {
    #[serde(default)]
    inner_falloff: f32,
    #[serde(default)]
    inner: f32,
    outer: f32,
    outer_falloff: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxSpec {
    half: [f32; 3],
    #[serde(default)]
    inner: f32,
    #[serde(default)]
    inner_falloff: f32,
    #[serde(default)]
    outer: f32,
    outer_falloff: f32,
    faces: Option<Vec<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlaneSpec {
    range: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FinitePlaneSpec {
    half: [f32; 2],
    range: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CylinderSpec {
    radius: f32,
    half_height: f32,
    #[serde(default)]
    outer: f32,
    outer_falloff: f32,
    #[serde(default = "yes")]
    caps: bool,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LSpec {
    radius: f32,
    floor: f32,
    wall: f32,
    half_depth: f32,
    range: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GlobalSpec {}

fn parse<T: for<'de> Deserialize<'de>>(rest: Map<String, Value>) -> Result<T, String> {
    serde_json::from_value(Value::Object(rest)).map_err(|e| e.to_string())
}

fn parse_faces(names: &[String]) -> Result<Faces, String> {
    let mut faces = Faces::NONE;
    for n in names {
        let bit = Faces::NAMES
            .iter()
            .position(|f| f == n)
            .ok_or_else(|| format!("unknown face {n:?}; faces are {:?}", Faces::NAMES))?;
        faces = faces.union(Faces(1 << bit));
    }
    Ok(faces)
}

/// What a `gravity` object says, before placement.
enum Spec {
    Source(Shape),
    Global,
}

/// The largest |strength| an authored source may have, m/s² (1,000 g). Bounded so that a sum of
/// sources cannot overflow f32 (it would lose its direction).
pub const MAX_STRENGTH: f32 = 1e4;

struct Common {
    strength: f32,
    tier: Tier,
    enabled: bool,
    name: Option<String>,
}

fn take_common(obj: &mut Map<String, Value>) -> Result<Common, String> {
    let strength = match obj.remove("strength") {
        Some(Value::Number(n)) => n.as_f64().unwrap_or(f64::NAN) as f32,
        Some(other) => return Err(format!("strength must be a number, got {other}")),
        None => return Err("missing field `strength` (m/s²)".into()),
    };
    if !strength.is_finite() || strength.abs() > MAX_STRENGTH {
        return Err(format!(
            "strength must be a finite number of m/s² within ±{MAX_STRENGTH}, got {strength}"
        ));
    }
    let tier = match obj.remove("tier") {
        None => Tier::Normal,
        Some(Value::String(s)) if s == "normal" => Tier::Normal,
        Some(Value::String(s)) if s == "last_resort" => Tier::LastResort,
        Some(other) => {
            return Err(format!(
                "tier must be \"normal\" or \"last_resort\", got {other}"
            ))
        }
    };
    let enabled = match obj.remove("enabled") {
        None => true,
        Some(Value::Bool(b)) => b,
        Some(other) => return Err(format!("enabled must be true or false, got {other}")),
    };
    let name = match obj.remove("name") {
        None => None,
        Some(Value::String(s)) if !s.is_empty() => Some(s),
        Some(other) => return Err(format!("name must be a non-empty string, got {other}")),
    };
    Ok(Common {
        strength,
        tier,
        enabled,
        name,
    })
}

fn parse_spec(mut obj: Map<String, Value>) -> Result<(Common, Spec), String> {
    let common = take_common(&mut obj)?;
    let kind = match obj.remove("shape") {
        Some(Value::String(s)) => s,
        Some(other) => return Err(format!("shape must be a string, got {other}")),
        None => return Err("missing field `shape`".into()),
    };
    let shape = match kind.as_str() {
        "plane" => {
            let s: PlaneSpec = parse(obj)?;
            Shape::Plane { range: s.range }
        }
        "sphere" => {
            let s: SphereSpec = parse(obj)?;
            Shape::Sphere {
                inner_falloff: s.inner_falloff,
                inner: s.inner,
                outer: s.outer,
                outer_falloff: s.outer_falloff,
            }
        }
        "box" => {
            let s: BoxSpec = parse(obj)?;
            Shape::Box {
                half: Vec3::from(s.half),
                inner: s.inner,
                inner_falloff: s.inner_falloff,
                outer: s.outer,
                outer_falloff: s.outer_falloff,
                faces: match &s.faces {
                    None => Faces::ALL,
                    Some(f) => parse_faces(f)?,
                },
            }
        }
        "finite_plane" => {
            let s: FinitePlaneSpec = parse(obj)?;
            Shape::FinitePlane {
                half: Vec2::from(s.half),
                range: s.range,
            }
        }
        "cylinder" => {
            let s: CylinderSpec = parse(obj)?;
            Shape::Cylinder {
                radius: s.radius,
                half_height: s.half_height,
                outer: s.outer,
                outer_falloff: s.outer_falloff,
                caps: s.caps,
            }
        }
        "l_inside" | "l_outside" => {
            let s: LSpec = parse(obj)?;
            Shape::LShape {
                radius: s.radius,
                floor: s.floor,
                wall: s.wall,
                half_depth: s.half_depth,
                range: s.range,
                side: if kind == "l_inside" {
                    LSide::Inside
                } else {
                    LSide::Outside
                },
            }
        }
        "global" => {
            let _: GlobalSpec = parse(obj)?;
            return Ok((common, Spec::Global));
        }
        other => {
            return Err(format!(
                "unknown shape {other:?}; shapes are plane, sphere, box, finite_plane, cylinder, l_inside, l_outside, global"
            ))
        }
    };
    shape.validate()?;
    Ok((common, Spec::Source(shape)))
}

/// Reads every gravity source of `scene` (nodes in index order) into a field.
pub fn level_from_scene(scene: &Scene) -> Result<GravityLevel, AuthoringError> {
    let mut sources = Vec::new();
    let mut authored = Vec::new();
    let mut global: Option<(Vec3, String)> = None;
    let mut names: HashMap<String, String> = HashMap::new();
    for (index, node) in scene.nodes.iter().enumerate() {
        let Some(spec) = node.extras.as_ref().and_then(|e| e.get(EXTRAS_KEY)) else {
            continue;
        };
        let label = match &node.name {
            Some(n) => format!("{n:?} (#{index})"),
            None => format!("#{index}"),
        };
        let Value::Object(obj) = spec.clone() else {
            return Err(AuthoringError::NotAnObject { node: label });
        };
        let (common, spec) = parse_spec(obj).map_err(|problem| AuthoringError::Invalid {
            node: label.clone(),
            problem,
        })?;
        // A zero scale is its own mistake, said as such (the decomposition below divides by
        // the scale and would report it as a non-finite transform).
        let axes = [node.world.x_axis, node.world.y_axis, node.world.z_axis];
        let lengths = axes.map(|a| a.truncate().length());
        if lengths.iter().all(|l| l.is_finite()) {
            if let Some(k) = lengths.iter().position(|&l| l == 0.0) {
                return Err(AuthoringError::ZeroScale {
                    node: label,
                    axis: ['X', 'Y', 'Z'][k],
                    scale: lengths,
                });
            }
        }
        let (scale, rotation, translation) = node.world.to_scale_rotation_translation();
        if !(scale.is_finite() && rotation.is_finite() && translation.is_finite()) {
            return Err(AuthoringError::NonFiniteTransform { node: label });
        }
        let s = scale.x;
        let uniform = s > 0.0 && (scale.y - s).abs() <= 1e-4 * s && (scale.z - s).abs() <= 1e-4 * s;
        if !uniform {
            return Err(AuthoringError::NonUniformScale {
                node: label,
                scale: scale.to_array(),
            });
        }
        match spec {
            Spec::Global => {
                if let Some((_, first)) = &global {
                    return Err(AuthoringError::DuplicateGlobal {
                        first: first.clone(),
                        second: label,
                    });
                }
                global = Some((rotation * Vec3::NEG_Y * common.strength, label));
            }
            Spec::Source(shape) => {
                let name = common
                    .name
                    .or_else(|| node.name.clone())
                    .unwrap_or_else(|| format!("node{index}"));
                if let Some(first) = names.insert(name.clone(), label.clone()) {
                    return Err(AuthoringError::DuplicateName {
                        name,
                        first,
                        second: label,
                    });
                }
                // The node's scale multiplies every length; a product that overflows is an
                // authoring error, like an authored infinite length.
                let shape = shape.scaled(s);
                shape
                    .validate()
                    .map_err(|problem| AuthoringError::Invalid {
                        node: label.clone(),
                        problem: format!("after the node's scale {s}: {problem}"),
                    })?;
                let mut source = GravitySource::new(shape, common.strength)
                    .at(translation, rotation.normalize());
                source.tier = common.tier;
                source.enabled = common.enabled;
                authored.push(AuthoredSource {
                    id: SourceId(sources.len() as u32),
                    name,
                    node: index,
                    guid: node.guid,
                });
                sources.push(source);
            }
        }
    }
    let global_from = global.as_ref().map(|g| g.1.clone());
    Ok(GravityLevel {
        field: GravityField::from_sources(sources, global.map(|g| g.0)),
        sources: authored,
        global_from,
    })
}
