//! LOD groups as authored: glTF's `MSFT_lod` on a node (with `extras.MSFT_screencoverage`) or a
//! node's `extras.lod` (its children are the levels). Checked here with errors naming the node
//! and field; the group itself is built by `crate::lod`.

use gltf::json;

use crate::error::{ImportError, ImportWarning};
use crate::lod::{LodGroup, LodLevel, LodSpec, DEFAULT_FADE_SECONDS, MAX_LOD_LEVELS};
use crate::scene::{Mesh, Scene};

fn invalid(path: String, problem: impl Into<String>) -> ImportError {
    ImportError::Validation {
        path,
        problem: problem.into(),
    }
}

/// The node indices of a node's `MSFT_lod.ids` (coarser levels, in order), checked against
/// the file's node count. None without the extension.
pub(crate) fn msft_ids(root: &json::Root, i: usize) -> Result<Option<Vec<usize>>, ImportError> {
    let Some(ext) = root.nodes[i]
        .extensions
        .as_ref()
        .and_then(|e| e.others.get("MSFT_lod"))
    else {
        return Ok(None);
    };
    let path = format!("nodes[{i}].extensions.MSFT_lod.ids");
    let ids = ext
        .get("ids")
        .and_then(|v| v.as_array())
        .ok_or_else(|| invalid(path.clone(), "must be an array of node indices"))?;
    if ids.len() + 1 > MAX_LOD_LEVELS {
        return Err(invalid(
            path,
            format!(
                "{} levels (a group has 1 to {MAX_LOD_LEVELS})",
                ids.len() + 1
            ),
        ));
    }
    let mut out = Vec::with_capacity(ids.len());
    for (k, v) in ids.iter().enumerate() {
        let id = v
            .as_u64()
            .filter(|&id| (id as usize) < root.nodes.len())
            .ok_or_else(|| {
                invalid(
                    format!("{path}[{k}]"),
                    format!("{v}: there is no such node"),
                )
            })? as usize;
        if id == i || out.contains(&id) {
            return Err(invalid(
                format!("{path}[{k}]"),
                format!("node {id} is already a level of this group"),
            ));
        }
        out.push(id);
    }
    Ok(Some(out))
}

/// `extras.lod`'s optional bias and fade (and coverage for the extras form).
struct Settings {
    coverage: Option<Vec<f32>>,
    bias: f32,
    fade_seconds: f32,
}

fn number(v: &serde_json::Value, path: &str) -> Result<f32, ImportError> {
    v.as_f64()
        .map(|x| x as f32)
        .ok_or_else(|| invalid(path.to_string(), format!("{v}: must be a number")))
}

fn coverage_list(v: &serde_json::Value, path: &str) -> Result<Vec<f32>, ImportError> {
    let list = v
        .as_array()
        .ok_or_else(|| invalid(path.to_string(), "must be an array of numbers"))?;
    if list.len() > MAX_LOD_LEVELS {
        return Err(invalid(
            path.to_string(),
            format!("{} levels (a group has 1 to {MAX_LOD_LEVELS})", list.len()),
        ));
    }
    list.iter()
        .enumerate()
        .map(|(k, x)| number(x, &format!("{path}[{k}]")))
        .collect()
}

fn settings(extras: Option<&serde_json::Value>, at: &str) -> Result<Option<Settings>, ImportError> {
    let Some(lod) = extras.and_then(|e| e.get("lod")) else {
        return Ok(None);
    };
    let path = format!("{at}.extras.lod");
    let obj = lod
        .as_object()
        .ok_or_else(|| invalid(path.clone(), "must be an object"))?;
    for key in obj.keys() {
        if !["coverage", "bias", "fade_seconds"].contains(&key.as_str()) {
            return Err(invalid(
                format!("{path}.{key}"),
                "unknown field (coverage, bias, fade_seconds)",
            ));
        }
    }
    Ok(Some(Settings {
        coverage: obj
            .get("coverage")
            .map(|v| coverage_list(v, &format!("{path}.coverage")))
            .transpose()?,
        bias: obj
            .get("bias")
            .map(|v| number(v, &format!("{path}.bias")))
            .transpose()?
            .unwrap_or(1.0),
        fade_seconds: obj
            .get("fade_seconds")
            .map(|v| number(v, &format!("{path}.fade_seconds")))
            .transpose()?
            .unwrap_or(DEFAULT_FADE_SECONDS),
    }))
}

/// The scene's LOD groups: for each node (scene index `k`, glTF index `gltf_of[k]`) with
/// `MSFT_lod` or `extras.lod`. `local_of` maps glTF indices to the scene's node indices.
pub(crate) fn groups(
    root: &json::Root,
    scene: &Scene,
    meshes: &[Mesh],
    local_of: &std::collections::HashMap<usize, usize>,
    warnings: &mut Vec<ImportWarning>,
) -> Result<Vec<LodGroup>, ImportError> {
    let mut out = Vec::new();
    for (k, node) in scene.nodes.iter().enumerate() {
        let g = node.gltf_index;
        let at = format!("nodes[{g}]");
        let name = node.name.clone().unwrap_or_default();
        let extras = node.extras.as_ref();
        let ids = msft_ids(root, g)?;
        let s = settings(extras, &at)?;
        let spec = match (ids, s) {
            (None, None) => continue,
            (Some(ids), s) => {
                if s.as_ref().is_some_and(|s| s.coverage.is_some()) {
                    return Err(invalid(
                        format!("{at}.extras.lod.coverage"),
                        "a node with MSFT_lod gives its thresholds in extras.MSFT_screencoverage",
                    ));
                }
                let mut levels = vec![k];
                for (j, id) in ids.iter().enumerate() {
                    // Adopted by the scene when not in it (see `adopt`).
                    let local = local_of.get(id).copied().ok_or_else(|| {
                        invalid(
                            format!("{at}.extensions.MSFT_lod.ids[{j}]"),
                            format!("node {id} is not in this scene"),
                        )
                    })?;
                    levels.push(local);
                }
                let path = format!("{at}.extras.MSFT_screencoverage");
                let coverage = match extras.and_then(|e| e.get("MSFT_screencoverage")) {
                    Some(v) => {
                        let c = coverage_list(v, &path)?;
                        if c.len() != levels.len() {
                            return Err(invalid(
                                path,
                                format!(
                                    "{} thresholds for {} levels (the host and its {} ids)",
                                    c.len(),
                                    levels.len(),
                                    ids.len()
                                ),
                            ));
                        }
                        c
                    }
                    None => {
                        // The extension leaves thresholds optional: halve per level, never cull.
                        warnings.push(ImportWarning::LodCoverageDefaulted { node: g });
                        (0..levels.len())
                            .map(|l| {
                                if l + 1 == levels.len() {
                                    0.0
                                } else {
                                    0.5f32.powi(l as i32 + 1)
                                }
                            })
                            .collect()
                    }
                };
                let (bias, fade_seconds) =
                    s.map_or((1.0, DEFAULT_FADE_SECONDS), |s| (s.bias, s.fade_seconds));
                LodSpec {
                    name,
                    anchor: node.parent,
                    levels: levels
                        .into_iter()
                        .zip(coverage)
                        .map(|(node, coverage)| LodLevel { node, coverage })
                        .collect(),
                    bias,
                    fade_seconds,
                }
            }
            (None, Some(s)) => {
                let path = format!("{at}.extras.lod.coverage");
                let coverage = s
                    .coverage
                    .ok_or_else(|| invalid(path.clone(), "missing (one threshold per child)"))?;
                if coverage.len() != node.children.len() {
                    return Err(invalid(
                        path,
                        format!(
                            "{} thresholds for {} children (each child is a level, in order)",
                            coverage.len(),
                            node.children.len()
                        ),
                    ));
                }
                LodSpec {
                    name,
                    anchor: Some(k),
                    levels: node
                        .children
                        .iter()
                        .zip(coverage)
                        .map(|(&node, coverage)| LodLevel { node, coverage })
                        .collect(),
                    bias: s.bias,
                    fade_seconds: s.fade_seconds,
                }
            }
        };
        let group = LodGroup::build(scene, meshes, spec)
            .map_err(|p| invalid(format!("{at} (LOD group)"), p))?;
        out.push(group);
    }
    crate::lod::check_disjoint(scene, &out)
        .map_err(|(g, why)| invalid(format!("LOD group '{}'", out[g].name), why))?;
    Ok(out)
}
