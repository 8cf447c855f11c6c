//! Levels made of several scenes (docs/level-format.md, "Multi-scene levels"): the manifest
//! naming a level's scene files, the streaming volumes that scenes' nodes declare in their
//! `extras.stream`, GUID references from one node to another (`{"ref": "<guid>"}` anywhere in a
//! node's extras), and the checks `game check-level` runs over a whole level.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::guid::Guid;
use crate::math::{Aabb, Vec3};
use crate::scene::{Scene, SceneAsset};

/// Why a level could not be read or is inconsistent. Every variant names the file (and the
/// node, for problems in a scene).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LevelError {
    #[error("{file}: cannot read the level manifest: {message}")]
    Manifest { file: String, message: String },
    #[error("{file}: scene {scene:?} is listed twice")]
    DuplicateScene { file: String, scene: String },
    #[error("{file}: scene {scene:?} names file {path:?}, which leaves the level's folder")]
    OutsideLevel {
        file: String,
        scene: String,
        path: String,
    },
    #[error("{file}: scene {scene:?} cannot be loaded: {message}")]
    Load {
        file: String,
        scene: String,
        message: String,
    },
    #[error("{file}, node {node:?}: extras.stream: {message}")]
    Stream {
        file: String,
        node: String,
        message: String,
    },
    #[error(
        "{file}, node {node:?}: extras.stream names scene {scene:?}, which the level does not have"
    )]
    UnknownScene {
        file: String,
        node: String,
        scene: String,
    },
    #[error(
        "{file}, node {node:?}: {path} refers to {target}, which no scene of the level contains"
    )]
    MissingTarget {
        file: String,
        node: String,
        path: String,
        target: Guid,
    },
    #[error("{file}, node {node:?}: {path}: {message}")]
    BadReference {
        file: String,
        node: String,
        path: String,
        message: String,
    },
    #[error("GUID {guid} belongs to node {first_node:?} of {first_file} and to node {second_node:?} of {second_file}; GUIDs must be unique across the level")]
    DuplicateGuid {
        guid: Guid,
        first_file: String,
        first_node: String,
        second_file: String,
        second_node: String,
    },
}

/// One scene of a level.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneEntry {
    /// The name volumes use to load and unload it.
    pub name: String,
    /// The glTF file, relative to the manifest's folder.
    pub file: String,
    /// Loaded when the level starts (else only when a volume asks).
    #[serde(default)]
    pub start: bool,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestFile {
    #[serde(default)]
    name: Option<String>,
    scenes: Vec<SceneEntry>,
}

/// The largest `level.json` read (1 MiB: some ten thousand scenes).
pub const MAX_MANIFEST_BYTES: u64 = 1 << 20;

/// A level manifest (`level.json`).
#[derive(Debug, Clone, PartialEq)]
pub struct LevelManifest {
    pub name: Option<String>,
    /// The manifest's path (for messages) and its folder (where scene files are).
    pub path: PathBuf,
    pub folder: PathBuf,
    pub scenes: Vec<SceneEntry>,
}

impl LevelManifest {
    /// Reads and checks a manifest: JSON with `scenes: [{name, file, start?}]`, names unique,
    /// files inside the manifest's folder.
    pub fn load(path: &Path) -> Result<LevelManifest, LevelError> {
        let file = path.display().to_string();
        let err = |message: String| LevelError::Manifest {
            file: file.clone(),
            message,
        };
        // Its size is checked before anything is read: a manifest lists scenes, it is small.
        let len = std::fs::metadata(path)
            .map_err(|e| err(e.to_string()))?
            .len();
        if len > MAX_MANIFEST_BYTES {
            return Err(err(format!(
                "{len} bytes, more than the {MAX_MANIFEST_BYTES} a level manifest may hold"
            )));
        }
        let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
        Self::parse(&text, path)
    }

    /// [`Self::load`] from text (`path` names the file and its folder).
    pub fn parse(text: &str, path: &Path) -> Result<LevelManifest, LevelError> {
        let file = path.display().to_string();
        let m: ManifestFile = serde_json::from_str(text).map_err(|e| LevelError::Manifest {
            file: file.clone(),
            message: e.to_string(),
        })?;
        if m.scenes.is_empty() {
            return Err(LevelError::Manifest {
                file,
                message: "the level lists no scene".into(),
            });
        }
        for (i, s) in m.scenes.iter().enumerate() {
            if m.scenes[..i].iter().any(|o| o.name == s.name) {
                return Err(LevelError::DuplicateScene {
                    file,
                    scene: s.name.clone(),
                });
            }
            let p = Path::new(&s.file);
            let leaves = p.is_absolute()
                || p.components().any(|c| {
                    matches!(
                        c,
                        std::path::Component::ParentDir | std::path::Component::Prefix(_)
                    )
                });
            if leaves || s.file.is_empty() {
                return Err(LevelError::OutsideLevel {
                    file,
                    scene: s.name.clone(),
                    path: s.file.clone(),
                });
            }
        }
        Ok(LevelManifest {
            name: m.name,
            folder: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            path: path.to_path_buf(),
            scenes: m.scenes,
        })
    }

    pub fn entry(&self, name: &str) -> Option<&SceneEntry> {
        self.scenes.iter().find(|s| s.name == name)
    }

    /// The file of scene `name`.
    pub fn file_of(&self, name: &str) -> Option<PathBuf> {
        self.entry(name).map(|s| self.folder.join(&s.file))
    }
}

/// A box that loads and unloads scenes while a viewer is inside it (a node's
/// `extras.stream = {"size": [x, y, z], "load": [...], "unload": [...]}`; the box is the
/// node's world transform applied to a box of that size centred on the node).
#[derive(Debug, Clone, PartialEq)]
pub struct StreamVolume {
    pub node: String,
    pub bounds: Aabb,
    pub load: Vec<String>,
    pub unload: Vec<String>,
}

impl StreamVolume {
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.bounds.min).all() && p.cmple(self.bounds.max).all()
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StreamExtras {
    size: [f32; 3],
    #[serde(default)]
    load: Vec<String>,
    #[serde(default)]
    unload: Vec<String>,
}

fn node_label(scene: &Scene, i: usize) -> String {
    scene.nodes[i]
        .name
        .clone()
        .unwrap_or_else(|| format!("#{}", scene.nodes[i].gltf_index))
}

/// The streaming volumes of `scene` (from file `file`, for messages).
pub fn stream_volumes(file: &str, scene: &Scene) -> Result<Vec<StreamVolume>, LevelError> {
    let mut out = Vec::new();
    for (i, node) in scene.nodes.iter().enumerate() {
        let Some(spec) = node.extras.as_ref().and_then(|e| e.get("stream")) else {
            continue;
        };
        let err = |message: String| LevelError::Stream {
            file: file.to_string(),
            node: node_label(scene, i),
            message,
        };
        let s: StreamExtras =
            serde_json::from_value(spec.clone()).map_err(|e| err(e.to_string()))?;
        if !s.size.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(err(format!(
                "size {:?} must be three positive numbers",
                s.size
            )));
        }
        if s.load.is_empty() && s.unload.is_empty() {
            return Err(err("neither load nor unload lists a scene".into()));
        }
        let h = Vec3::from(s.size) * 0.5;
        let b = Aabb::from_points((0..8).map(|corner| {
            let c = Vec3::new(
                if corner & 1 == 0 { -h.x } else { h.x },
                if corner & 2 == 0 { -h.y } else { h.y },
                if corner & 4 == 0 { -h.z } else { h.z },
            );
            node.world.transform_point3(c)
        }));
        if !(b.min.is_finite() && b.max.is_finite()) {
            return Err(err("the node's transform makes the box infinite".into()));
        }
        out.push(StreamVolume {
            node: node_label(scene, i),
            bounds: b,
            load: s.load,
            unload: s.unload,
        });
    }
    Ok(out)
}

/// A reference from a node to another node, by GUID.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Index of the referring node in its scene.
    pub node: usize,
    /// Where in its extras, e.g. `extras.generator.toggles[1]`.
    pub path: String,
    pub target: Guid,
}

/// The references of `scene`'s nodes: every `{"ref": "<guid>"}` object in their extras.
pub fn references(file: &str, scene: &Scene) -> Result<Vec<Reference>, LevelError> {
    fn walk(
        v: &serde_json::Value,
        path: String,
        out: &mut Vec<(String, Result<Guid, String>)>,
        depth: u32,
    ) {
        // Files cannot nest deeper than the JSON reader's 128 levels; a scene built in code
        // could: rather than recurse without bound, say so (a reference is never skipped).
        if depth > 256 {
            out.push((path, Err("nested over 256 levels deep".into())));
            return;
        }
        match v {
            serde_json::Value::Object(map) => {
                if let (Some(r), 1) = (map.get("ref"), map.len()) {
                    let g = r
                        .as_str()
                        .ok_or_else(|| "the ref is not a string".to_string())
                        .and_then(|s| s.parse::<Guid>().map_err(|e| e.to_string()));
                    out.push((path, g));
                    return;
                }
                for (k, v) in map {
                    walk(v, format!("{path}.{k}"), out, depth + 1);
                }
            }
            serde_json::Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    walk(v, format!("{path}[{i}]"), out, depth + 1);
                }
            }
            _ => {}
        }
    }
    let mut refs = Vec::new();
    for (i, node) in scene.nodes.iter().enumerate() {
        let Some(extras) = &node.extras else { continue };
        let mut found = Vec::new();
        walk(extras, "extras".into(), &mut found, 0);
        for (path, g) in found {
            match g {
                Ok(target) => refs.push(Reference {
                    node: i,
                    path,
                    target,
                }),
                Err(message) => {
                    return Err(LevelError::BadReference {
                        file: file.to_string(),
                        node: node_label(scene, i),
                        path,
                        message,
                    })
                }
            }
        }
    }
    Ok(refs)
}

/// Where a GUID lives: (scene name, node index).
pub type GuidIndex = HashMap<Guid, (String, usize)>;

/// Adds `scene`'s node GUIDs (scene `name`, file `file`) to `index`; a GUID already there is a
/// [`LevelError::DuplicateGuid`] naming both files and nodes (`lookup` gives the file and node
/// label of an indexed (scene, node)).
pub fn index_guids(
    index: &mut GuidIndex,
    name: &str,
    file: &str,
    scene: &Scene,
    lookup: &dyn Fn(&str, usize) -> (String, String),
) -> Result<(), LevelError> {
    for (i, node) in scene.nodes.iter().enumerate() {
        if let Some((other, j)) = index.get(&node.guid) {
            let (first_file, first_node) = lookup(other, *j);
            return Err(LevelError::DuplicateGuid {
                guid: node.guid,
                first_file,
                first_node,
                second_file: file.to_string(),
                second_node: node_label(scene, i),
            });
        }
        index.insert(node.guid, (name.to_string(), i));
    }
    Ok(())
}

/// Every problem of a whole level, found by loading each of its scenes: files that do not
/// load, bad streaming volumes or ones naming unknown scenes, references whose target no scene
/// contains, GUIDs shared by two scenes. (`game check-level` prints these.)
pub fn check_level(manifest: &LevelManifest) -> Vec<LevelError> {
    let mut errors = Vec::new();
    let mut loaded: Vec<(String, String, SceneAsset)> = Vec::new();
    for s in &manifest.scenes {
        let path = manifest.folder.join(&s.file);
        let file = path.display().to_string();
        match crate::gltf::load_file(&path) {
            Ok(asset) if asset.main_scene().is_some() => loaded.push((s.name.clone(), file, asset)),
            Ok(_) => errors.push(LevelError::Load {
                file,
                scene: s.name.clone(),
                message: "the file has no scene".into(),
            }),
            Err(e) => errors.push(LevelError::Load {
                file,
                scene: s.name.clone(),
                message: e.to_string(),
            }),
        }
    }
    let mut index = GuidIndex::new();
    let lookup = |name: &str, node: usize| {
        loaded
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, f, a)| {
                let sc = a.main_scene().expect("checked");
                (f.clone(), node_label(sc, node))
            })
            .unwrap_or_default()
    };
    for (name, file, asset) in &loaded {
        let scene = asset.main_scene().expect("checked");
        if let Err(e) = index_guids(&mut index, name, file, scene, &lookup) {
            errors.push(e);
        }
        match stream_volumes(file, scene) {
            Ok(vs) => {
                for v in vs {
                    for n in v.load.iter().chain(&v.unload) {
                        if manifest.entry(n).is_none() {
                            errors.push(LevelError::UnknownScene {
                                file: file.clone(),
                                node: v.node.clone(),
                                scene: n.clone(),
                            });
                        }
                    }
                }
            }
            Err(e) => errors.push(e),
        }
    }
    for (_, file, asset) in &loaded {
        let scene = asset.main_scene().expect("checked");
        match references(file, scene) {
            Ok(refs) => {
                for r in refs {
                    if !index.contains_key(&r.target) {
                        errors.push(LevelError::MissingTarget {
                            file: file.clone(),
                            node: node_label(scene, r.node),
                            path: r.path,
                            target: r.target,
                        });
                    }
                }
            }
            Err(e) => errors.push(e),
        }
    }
    errors
}

/// One reference and what it points at now.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolution {
    /// (scene name, node index) of the referring node.
    pub from: (String, usize),
    pub path: String,
    pub target: Guid,
    /// (scene name, node index) of the target while its scene is active; None (unresolved,
    /// not dangling) while it is not.
    pub to: Option<(String, usize)>,
}

/// The references of the active scenes `(name, file, scene)`, resolved against the active
/// scenes only. A GUID in two active scenes is an error naming both.
pub fn resolve_references(active: &[(&str, &str, &Scene)]) -> Result<Vec<Resolution>, LevelError> {
    let mut index = GuidIndex::new();
    let lookup = |name: &str, node: usize| {
        active
            .iter()
            .find(|(n, _, _)| *n == name)
            .map(|(_, f, s)| (f.to_string(), node_label(s, node)))
            .unwrap_or_default()
    };
    for (name, file, scene) in active {
        index_guids(&mut index, name, file, scene, &lookup)?;
    }
    let mut out = Vec::new();
    for (name, file, scene) in active {
        for r in references(file, scene)? {
            out.push(Resolution {
                from: (name.to_string(), r.node),
                to: index.get(&r.target).cloned(),
                path: r.path,
                target: r.target,
            });
        }
    }
    Ok(out)
}
