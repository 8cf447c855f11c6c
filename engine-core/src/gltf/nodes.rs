//! The node hierarchy: tree checks, transforms, GUIDs, and one flattened tree per scene.

use std::collections::HashMap;

use gltf::json;

use crate::error::{ImportError, ImportWarning};
use crate::guid::Guid;
use crate::math::{Mat4, Quat, Transform, Vec3};

pub(crate) struct NodeInfo {
    pub parent: Option<usize>,
    pub transform: Transform,
    pub local: Mat4,
    pub guid: Guid,
    pub extras: Option<serde_json::Value>,
}

fn name_of(node: &json::Node) -> String {
    node.name.clone().unwrap_or_default()
}

/// Checks that the nodes form a forest (one parent at most, no cycles) and returns each node's
/// parent, transform, GUID and extras.
pub(crate) fn analyse(
    root: &json::Root,
    identity: &str,
    warnings: &mut Vec<ImportWarning>,
) -> Result<Vec<NodeInfo>, ImportError> {
    let n = root.nodes.len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for (p, node) in root.nodes.iter().enumerate() {
        for c in node.children.iter().flatten() {
            let c = c.value();
            if c >= n {
                return Err(ImportError::Validation {
                    path: format!("nodes[{p}].children"),
                    problem: format!("node {c}: there is no such node"),
                });
            }
            if c == p {
                return Err(ImportError::NodeCycle {
                    node: c,
                    name: name_of(&root.nodes[c]),
                });
            }
            if parent[c] == Some(p) {
                return Err(ImportError::DuplicateChild {
                    node: c,
                    name: name_of(&root.nodes[c]),
                    parent: p,
                });
            }
            if let Some(first) = parent[c] {
                return Err(ImportError::NodeHasTwoParents {
                    node: c,
                    name: name_of(&root.nodes[c]),
                    first,
                    second: p,
                });
            }
            parent[c] = Some(p);
        }
    }
    // With one parent each, a node is in a cycle (or below one) iff no parentless node reaches it.
    let mut reached = vec![false; n];
    let mut stack: Vec<usize> = (0..n).filter(|&i| parent[i].is_none()).collect();
    while let Some(i) = stack.pop() {
        reached[i] = true;
        stack.extend(root.nodes[i].children.iter().flatten().map(|c| c.value()));
    }
    if let Some(i) = reached.iter().position(|r| !r) {
        return Err(ImportError::NodeCycle {
            node: i,
            name: name_of(&root.nodes[i]),
        });
    }

    // Path labels: name (or "node"), with "[k]" for the k-th sibling of the same label. `\`,
    // `/` and `[` in names are escaped, so labels are injective: siblings named `a`, `a` and
    // `a[1]` get `a`, `a[1]` and `a\[1]`.
    let mut labels = vec![String::new(); n];
    let mut label_siblings = |siblings: &mut dyn Iterator<Item = usize>| {
        let mut seen: HashMap<String, usize> = HashMap::new();
        for i in siblings {
            let base = root.nodes[i]
                .name
                .as_deref()
                .unwrap_or("node")
                .replace('\\', "\\\\")
                .replace('/', "\\/")
                .replace('[', "\\[");
            let k = seen.entry(base.clone()).or_insert(0);
            labels[i] = if *k == 0 {
                base
            } else {
                format!("{base}[{k}]")
            };
            *k += 1;
        }
    };
    label_siblings(&mut (0..n).filter(|&i| parent[i].is_none()));
    for node in &root.nodes {
        label_siblings(&mut node.children.iter().flatten().map(|c| c.value()));
    }

    // The hash state after each node's path (root first, `/`-joined): a child continues its
    // parent's, so deriving every GUID is linear in the labels' length, however deep the tree.
    let mut file = crate::guid::GuidHasher::new();
    file.update(identity.as_bytes());
    file.end_part();
    let mut path_states: Vec<Option<crate::guid::GuidHasher>> = vec![None; n];
    let mut stack: Vec<usize> = (0..n).filter(|&i| parent[i].is_none()).collect();
    while let Some(i) = stack.pop() {
        let mut h = match parent[i] {
            Some(p) => {
                let mut h = path_states[p].expect("parents are visited first");
                h.update(b"/");
                h
            }
            None => file,
        };
        h.update(labels[i].as_bytes());
        path_states[i] = Some(h);
        stack.extend(root.nodes[i].children.iter().flatten().map(|c| c.value()));
    }

    let mut infos = Vec::with_capacity(n);
    let mut guids: HashMap<Guid, usize> = HashMap::new();
    for (i, node) in root.nodes.iter().enumerate() {
        let (transform, local) = transform_of(i, node, warnings)?;
        // Extras that do not parse (nested deeper than the JSON reader's 128 levels, say) are
        // an error naming the node: dropping them would lose a gravity source or a GUID.
        let extras: Option<serde_json::Value> = match node.extras.as_ref() {
            Some(raw) => Some(serde_json::from_str(raw.get()).map_err(|e| {
                let message = if e.to_string().starts_with("recursion limit exceeded") {
                    "they are nested deeper than the 128 levels the JSON reader allows".to_string()
                } else {
                    e.to_string()
                };
                ImportError::InvalidExtras {
                    what: format!("node {i} ('{}')", name_of(node)),
                    message,
                }
            })?),
            None => None,
        };
        let authored = extras.as_ref().and_then(|e| e.get("guid"));
        let guid = match authored {
            Some(serde_json::Value::String(s)) => {
                s.parse::<Guid>().map_err(|e| ImportError::InvalidGuid {
                    node: i,
                    name: name_of(node),
                    message: e.to_string(),
                })?
            }
            Some(other) => {
                return Err(ImportError::InvalidGuid {
                    node: i,
                    name: name_of(node),
                    message: format!("must be a string, found {other}"),
                })
            }
            None => path_states[i]
                .expect("every node is reached from a root")
                .finish(),
        };
        if let Some(&first) = guids.get(&guid) {
            return Err(ImportError::DuplicateGuid {
                guid: guid.to_string(),
                first,
                second: i,
            });
        }
        guids.insert(guid, i);
        infos.push(NodeInfo {
            parent: parent[i],
            transform,
            local,
            guid,
            extras,
        });
    }
    Ok(infos)
}

fn transform_of(
    i: usize,
    node: &json::Node,
    warnings: &mut Vec<ImportWarning>,
) -> Result<(Transform, Mat4), ImportError> {
    let non_finite = |field| ImportError::NonFiniteTransform {
        node: i,
        name: name_of(node),
        field,
    };
    if let Some(m) = node.matrix {
        let local = Mat4::from_cols_array(&m);
        if !local.is_finite() {
            return Err(non_finite("matrix"));
        }
        let (scale, rotation, translation) = local.to_scale_rotation_translation();
        let t = Transform {
            translation,
            rotation,
            scale,
        };
        let back = t.to_matrix();
        let tol = 1e-4
            * local
                .to_cols_array()
                .iter()
                .fold(1.0f32, |a, v| a.max(v.abs()));
        let sheared = !t.is_finite()
            || back
                .to_cols_array()
                .iter()
                .zip(m.iter())
                .any(|(a, b)| (a - b).abs() > tol);
        if sheared {
            warnings.push(ImportWarning::MatrixNotTrs { node: i });
        }
        let t = if t.is_finite() {
            t
        } else {
            Transform {
                translation: local.w_axis.truncate(),
                ..Transform::IDENTITY
            }
        };
        return Ok((t, local));
    }
    let translation = Vec3::from_array(node.translation.unwrap_or([0.0; 3]));
    let scale = Vec3::from_array(node.scale.unwrap_or([1.0; 3]));
    let q = Quat::from_array(node.rotation.as_ref().map_or([0.0, 0.0, 0.0, 1.0], |r| r.0));
    for (field, finite) in [
        ("translation", translation.is_finite()),
        ("rotation", q.is_finite()),
        ("scale", scale.is_finite()),
    ] {
        if !finite {
            return Err(non_finite(field));
        }
    }
    // Scale by the largest component first: |q|² overflows f32 for components above ~1.8e19,
    // and the direction of q is what matters.
    let len = q.length();
    let big = abs_max(q);
    let rotation = if big == 0.0 || (len.is_finite() && len < 1e-6) {
        warnings.push(ImportWarning::NormalisedRotation { node: i });
        Quat::IDENTITY
    } else {
        if !len.is_finite() || (len - 1.0).abs() > 1e-3 {
            warnings.push(ImportWarning::NormalisedRotation { node: i });
        }
        let scaled = q / big;
        scaled / scaled.length()
    };
    let t = Transform {
        translation,
        rotation,
        scale,
    };
    Ok((t, t.to_matrix()))
}

/// The largest |component| of a quaternion.
fn abs_max(q: Quat) -> f32 {
    q.to_array().iter().fold(0.0f32, |m, c| m.max(c.abs()))
}
