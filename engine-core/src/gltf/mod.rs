//! glTF 2.0 import (`.gltf` with external or embedded resources, and `.glb`).
//!
//! The JSON is parsed and validated by the `gltf` crate; everything that touches binary data
//! (buffers, accessors, images) is read here with explicit range checks, so a malformed file
//! gives an [`ImportError`] and never a panic or an unbounded allocation. Only what the file's
//! scenes use is imported: meshes, materials, textures, images, cameras and lights that no
//! scene node reaches are skipped, and buffers are read on first use.
//!
//! Supported required extensions: [`SUPPORTED_EXTENSIONS`].

mod accessor;
mod buffers;
mod lod;
mod material;
mod mesh;
mod nodes;

pub use accessor::{MAX_DATALESS_ELEMENTS, MAX_DECODED_BYTES};

use std::collections::HashMap;
use std::path::Path;

use gltf::json;
use gltf::json::validation::Checked;

use crate::error::{ImportError, ImportWarning};
use crate::math::Mat4;
use crate::scene::{Camera, Light, LightKind, Mesh, Node, Scene, SceneAsset};

/// Extensions this importer implements (a file that requires any other is refused).
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_texture_transform",
    "KHR_materials_unlit",
    "KHR_materials_volume",
    "MSFT_lod",
];

/// Imports a `.gltf` or `.glb` file. External buffers and images are resolved relative to the
/// file's folder and must stay inside it (the asset root); the file name is the identity used
/// for derived GUIDs.
pub fn load_file(path: impl AsRef<Path>) -> Result<SceneAsset, ImportError> {
    load_file_in(path, None)
}

/// [`load_file`] with another asset root (a project's shared textures folder): external files
/// may be anywhere inside `asset_root`, nowhere else. `None`: the file's folder.
pub fn load_file_in(
    path: impl AsRef<Path>,
    asset_root: Option<&Path>,
) -> Result<SceneAsset, ImportError> {
    let path = path.as_ref();
    if path.is_dir() {
        return Err(ImportError::Io {
            path: path.to_path_buf(),
            message: "it is a folder, not a glTF or GLB file".into(),
        });
    }
    let bytes = std::fs::read(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => ImportError::FileNotFound {
            path: path.to_path_buf(),
        },
        _ => ImportError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        },
    })?;
    let identity = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let base = path.parent().map(|p| {
        if p.as_os_str().is_empty() {
            Path::new(".")
        } else {
            p
        }
    });
    load_slice_in(&bytes, base, asset_root, &identity)
}

/// Imports glTF or GLB bytes. `base_dir` resolves relative URIs (none: only embedded data is
/// allowed); `identity` names the file for derived GUIDs.
pub fn load_slice(
    bytes: &[u8],
    base_dir: Option<&Path>,
    identity: &str,
) -> Result<SceneAsset, ImportError> {
    load_slice_in(bytes, base_dir, None, identity)
}

/// [`load_slice`] with external files confined to `asset_root` (`None`: `base_dir`).
pub fn load_slice_in(
    bytes: &[u8],
    base_dir: Option<&Path>,
    asset_root: Option<&Path>,
    identity: &str,
) -> Result<SceneAsset, ImportError> {
    // gltf 1.4 subtracts the 12-byte header from the GLB's declared length unchecked (an
    // overflow panic in debug builds, found by the fuzz target): check the header first.
    if bytes.starts_with(b"glTF") {
        let declared = bytes
            .get(8..12)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        match declared {
            None => {
                return Err(ImportError::InvalidGlb {
                    message: format!(
                        "the file is {} bytes, shorter than the 12-byte GLB header",
                        bytes.len()
                    ),
                })
            }
            Some(n) if n < 12 => {
                return Err(ImportError::InvalidGlb {
                    message: format!(
                    "the header declares a total length of {n} bytes, less than the header itself"
                ),
                })
            }
            Some(n) if n as usize != bytes.len() => {
                let what = if (n as usize) > bytes.len() {
                    "truncated"
                } else {
                    "data after the declared end"
                };
                return Err(ImportError::InvalidGlb {
                    message: format!(
                        "the header declares a total length of {n} bytes but the file has {} ({what})",
                        bytes.len()
                    ),
                });
            }
            Some(_) => {}
        }
    }
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(parse_error)?;
    let blob = gltf.blob;
    let root = gltf.document.into_json();
    for name in &root.extensions_required {
        if !SUPPORTED_EXTENSIONS.contains(&name.as_str()) {
            return Err(ImportError::UnsupportedRequiredExtension {
                name: name.clone(),
                supported: SUPPORTED_EXTENSIONS.join(", "),
            });
        }
    }
    // gltf-json 1.4's validation indexes the POSITION accessor without a bounds check (a
    // panic on a bad index, found by our mutation test): check that one index first.
    for (mi, mesh) in root.meshes.iter().enumerate() {
        for (pi, p) in mesh.primitives.iter().enumerate() {
            if let Some(a) = p
                .attributes
                .get(&Checked::Valid(json::mesh::Semantic::Positions))
            {
                if a.value() >= root.accessors.len() {
                    return Err(ImportError::Validation {
                        path: format!("meshes[{mi}].primitives[{pi}].attributes.POSITION"),
                        problem: format!("accessor {}: there is no such accessor", a.value()),
                    });
                }
            }
        }
    }
    // The crate's validator, except one rule the specification does not have: an accessor
    // without a bufferView (and without sparse) is valid glTF — all zeros — and is read as such
    // (within the accessor module's cap), not refused as "a required property is missing".
    {
        use gltf::json::validation::Validate;
        let mut errors = Vec::new();
        root.validate(&root, json::Path::new, &mut |path, error| {
            errors.push((path(), error))
        });
        errors.retain(|(path, error)| {
            let p = path.as_str();
            let zeros = *error == json::validation::Error::Missing
                && p.starts_with("accessors[")
                && p.ends_with("].bufferView");
            !zeros
        });
        if !errors.is_empty() {
            return Err(parse_error(gltf::Error::Validation(errors)));
        }
    }
    let root = gltf::Document::from_json_without_validation(root).into_json();
    Importer::new(&root, base_dir, asset_root, blob.as_deref(), identity).run()
}

/// Packs a JSON document and a binary buffer into a GLB container (glTF 2.0 section 4.4):
/// 12-byte header, a JSON chunk padded with spaces and a BIN chunk padded with zeros (omitted
/// when `bin` is empty). For tools and tests that write levels.
pub fn glb_bytes(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let json_len = json.len() + pad(json.len());
    let bin_len = bin.len() + pad(bin.len());
    let total = 12 + 8 + json_len + if bin.is_empty() { 0 } else { 8 + bin_len };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_len as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(json);
    out.resize(out.len() + pad(json.len()), b' ');
    if !bin.is_empty() {
        out.extend_from_slice(&(bin_len as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
        out.resize(out.len() + pad(bin.len()), 0);
    }
    out
}

/// A validator path as the file writes it: the glTF crate names an extension object by its
/// Rust field (`extensions.khrLightsPunctual`); the file says `KHR_lights_punctual`.
fn as_written(path: &str) -> String {
    const NAMES: &[(&str, &str)] = &[
        ("emissiveStrength", "KHR_materials_emissive_strength"),
        ("ior", "KHR_materials_ior"),
        ("khrLightsPunctual", "KHR_lights_punctual"),
        ("khrMaterialsVariants", "KHR_materials_variants"),
        (
            "pbrSpecularGlossiness",
            "KHR_materials_pbrSpecularGlossiness",
        ),
        ("specular", "KHR_materials_specular"),
        ("textureTransform", "KHR_texture_transform"),
        ("transmission", "KHR_materials_transmission"),
        ("unlit", "KHR_materials_unlit"),
        ("volume", "KHR_materials_volume"),
    ];
    let mut out = String::with_capacity(path.len() + 16);
    let mut rest = path;
    // Only the segment right after `extensions.` is an extension's name.
    while let Some(i) = rest.find("extensions.") {
        let (head, tail) = rest.split_at(i + "extensions.".len());
        out.push_str(head);
        let end = tail.find(['.', '[']).unwrap_or(tail.len());
        let (seg, after) = tail.split_at(end);
        out.push_str(
            NAMES
                .iter()
                .find(|(rust, _)| *rust == seg)
                .map_or(seg, |(_, json)| json),
        );
        rest = after;
    }
    out.push_str(rest);
    out
}

fn parse_error(e: gltf::Error) -> ImportError {
    match e {
        gltf::Error::Deserialize(e) => {
            // serde_json ends its message with the position the variant already gives.
            let full = e.to_string();
            let tail = format!(" at line {} column {}", e.line(), e.column());
            ImportError::InvalidJson {
                message: full.strip_suffix(&tail).unwrap_or(&full).to_string(),
                line: e.line(),
                column: e.column(),
            }
        }
        gltf::Error::Validation(errors) => {
            let Some((path, err)) = errors
                .into_iter()
                .next()
                .map(|(p, e)| (as_written(&p.to_string()), e))
            else {
                return ImportError::InvalidGlb {
                    message: "validation failed".into(),
                };
            };
            let problem = match err {
                json::validation::Error::IndexOutOfBounds => "that index is out of range",
                json::validation::Error::Invalid => "the value is invalid",
                json::validation::Error::Missing => "a required property is missing",
                json::validation::Error::Oversize => {
                    "the size exceeds what this machine can address"
                }
                json::validation::Error::Unsupported => "it is not supported",
            };
            ImportError::Validation {
                path,
                problem: problem.into(),
            }
        }
        gltf::Error::Binary(e) => ImportError::InvalidGlb {
            message: e.to_string(),
        },
        other => ImportError::InvalidGlb {
            message: other.to_string(),
        },
    }
}

struct Importer<'a> {
    root: &'a json::Root,
    base_dir: Option<&'a Path>,
    buffers: buffers::Buffers<'a>,
    identity: &'a str,
    warnings: Vec<ImportWarning>,
}

/// Interns glTF indices into dense engine ids, in first-use order.
#[derive(Default)]
struct Interner {
    map: HashMap<usize, usize>,
    order: Vec<usize>,
}

impl Interner {
    fn get(&mut self, gltf_index: usize) -> usize {
        *self.map.entry(gltf_index).or_insert_with(|| {
            self.order.push(gltf_index);
            self.order.len() - 1
        })
    }
}

impl<'a> Importer<'a> {
    fn new(
        root: &'a json::Root,
        base_dir: Option<&'a Path>,
        asset_root: Option<&'a Path>,
        blob: Option<&'a [u8]>,
        identity: &'a str,
    ) -> Self {
        Self {
            root,
            base_dir,
            buffers: buffers::Buffers::new(root, base_dir, asset_root, blob),
            identity,
            warnings: Vec::new(),
        }
    }

    fn run(mut self) -> Result<SceneAsset, ImportError> {
        let root = self.root;
        for name in &root.extensions_used {
            if !SUPPORTED_EXTENSIONS.contains(&name.as_str()) {
                self.warnings
                    .push(ImportWarning::UnsupportedExtension { name: name.clone() });
            }
        }
        let infos = nodes::analyse(root, self.identity, &mut self.warnings)?;

        // Which meshes, cameras and lights the scenes reach.
        let mut meshes = Interner::default();
        let mut cameras = Interner::default();
        let mut lights = Interner::default();
        // Per scene: its nodes in traversal order, and the MSFT_lod levels it adopted.
        type Adopted = HashMap<usize, Option<usize>>;
        let mut scene_nodes: Vec<(Vec<usize>, Adopted)> = Vec::with_capacity(root.scenes.len());
        for (si, scene) in root.scenes.iter().enumerate() {
            let mut order = Vec::new();
            // MSFT_lod's coarser levels outside the scene's tree, with the parent they take
            // (the host's: a level stands in for the host).
            let mut adopted: Adopted = HashMap::new();
            let mut stack: Vec<usize> = scene.nodes.iter().rev().map(|i| i.value()).collect();
            for (k, &r) in stack.iter().enumerate() {
                // Listed twice, the node would be imported twice (and its gravity source, say,
                // counted twice).
                if stack[..k].contains(&r) {
                    return Err(ImportError::Validation {
                        path: format!("scenes[{si}].nodes"),
                        problem: format!("node {r} is listed twice as a root of the scene"),
                    });
                }
                if infos.get(r).is_some_and(|i| i.parent.is_some()) {
                    return Err(ImportError::Validation {
                        path: format!("scenes[{si}].nodes"),
                        problem: format!("node {r}: a scene's root node must not have a parent"),
                    });
                }
            }
            while let Some(i) = stack.pop() {
                order.push(i);
                let node = &root.nodes[i];
                if let Some(m) = node.mesh {
                    meshes.get(m.value());
                }
                if let Some(c) = node.camera {
                    cameras.get(c.value());
                }
                if let Some(l) = node
                    .extensions
                    .as_ref()
                    .and_then(|e| e.khr_lights_punctual.as_ref())
                {
                    lights.get(l.light.value());
                }
                stack.extend(node.children.iter().flatten().rev().map(|c| c.value()));
                if let Some(ids) = lod::msft_ids(root, i)? {
                    let host_parent = adopted.get(&i).copied().unwrap_or(infos[i].parent);
                    for id in ids {
                        let in_tree = infos[id].parent.is_some()
                            || scene.nodes.iter().any(|r| r.value() == id);
                        if !in_tree && !adopted.contains_key(&id) {
                            adopted.insert(id, host_parent);
                            stack.push(id);
                        }
                    }
                }
            }
            scene_nodes.push((order, adopted));
        }

        // Materials used by those meshes' triangle primitives.
        let mut materials = Interner::default();
        let mut morph_targets = 0;
        for &m in &meshes.order {
            let mesh = root
                .meshes
                .get(m)
                .ok_or_else(|| missing("nodes[].mesh", "mesh", m))?;
            for p in &mesh.primitives {
                if let Some(mat) = p.material {
                    if root.materials.get(mat.value()).is_none() {
                        return Err(missing(
                            "meshes[].primitives[].material",
                            "material",
                            mat.value(),
                        ));
                    }
                    materials.get(mat.value());
                }
                morph_targets += p.targets.as_ref().map_or(0, |t| t.len());
            }
        }
        for (what, count) in [
            ("morph targets", morph_targets),
            ("skins", root.skins.len()),
            ("animations", root.animations.len()),
        ] {
            if count > 0 {
                self.warnings.push(ImportWarning::Ignored {
                    what: what.into(),
                    count,
                });
            }
        }

        // Decode exactly the images those materials sample, in parallel.
        let mut needed_images: Vec<usize> = Vec::new();
        for &m in &materials.order {
            let s = material::slots(m, &root.materials[m])?;
            for slot in [
                s.base,
                s.normal,
                s.metallic_roughness,
                s.occlusion,
                s.emissive,
                s.thickness,
            ]
            .into_iter()
            .chain(s.layers)
            .flatten()
            {
                let img = material::texture_image(root, slot.texture)?;
                if !needed_images.contains(&img) {
                    needed_images.push(img);
                }
            }
        }
        let mut encoded = Vec::with_capacity(needed_images.len());
        for &i in &needed_images {
            let (bytes, source) = material::image_bytes(root, &mut self.buffers, self.base_dir, i)?;
            encoded.push((i, bytes, source));
        }
        let decoded: HashMap<usize, crate::scene::Image> =
            material::decode_all(encoded)?.into_iter().collect();
        let mut mb = material::MaterialBuilder::new(root, decoded);
        let mut out_materials = Vec::with_capacity(materials.order.len());
        for &m in &materials.order {
            out_materials.push(mb.build(m, &mut self.warnings)?);
        }

        // Meshes.
        let mut out_meshes = Vec::with_capacity(meshes.order.len());
        for &m in &meshes.order {
            let mesh = &root.meshes[m];
            let name = mesh.name.clone().unwrap_or_default();
            let mut prims = Vec::with_capacity(mesh.primitives.len());
            for (pi, p) in mesh.primitives.iter().enumerate() {
                let mat = p.material.map(|i| materials.get(i.value()));
                let needs = mesh::MaterialNeeds {
                    normal_map_uv: mat
                        .and_then(|i| out_materials[i].normal_texture.map(|t| t.tex_coord)),
                };
                let ctx = mesh::PrimitiveContext {
                    mesh: m,
                    mesh_name: &name,
                    primitive: pi,
                };
                if let Some(mut prim) = mesh::build_primitive(
                    root,
                    &mut self.buffers,
                    p,
                    ctx,
                    &needs,
                    &mut self.warnings,
                )? {
                    prim.material = mat;
                    prims.push(prim);
                }
            }
            out_meshes.push(Mesh {
                name: mesh.name.clone(),
                primitives: prims,
            });
        }

        let out_cameras = cameras
            .order
            .iter()
            .map(|&c| camera(root, c))
            .collect::<Result<Vec<_>, _>>()?;
        let out_lights = lights
            .order
            .iter()
            .map(|&l| light(root, l))
            .collect::<Result<Vec<_>, _>>()?;

        // Scenes: flattened trees with world matrices.
        let mut scenes = Vec::with_capacity(root.scenes.len());
        for (scene, (order, adopted)) in root.scenes.iter().zip(scene_nodes) {
            let local_id: HashMap<usize, usize> =
                order.iter().enumerate().map(|(k, &g)| (g, k)).collect();
            let mut out_nodes: Vec<Node> = Vec::with_capacity(order.len());
            for &g in &order {
                let node = &root.nodes[g];
                let info = &infos[g];
                let parent = adopted
                    .get(&g)
                    .copied()
                    .unwrap_or(info.parent)
                    .and_then(|p| local_id.get(&p).copied());
                let world = parent.map_or(Mat4::IDENTITY, |p| out_nodes[p].world) * info.local;
                if !world.is_finite() {
                    return Err(ImportError::WorldTransformOverflow {
                        node: g,
                        name: node.name.clone().unwrap_or_default(),
                    });
                }
                out_nodes.push(Node {
                    name: node.name.clone(),
                    guid: info.guid,
                    gltf_index: g,
                    parent,
                    children: node
                        .children
                        .iter()
                        .flatten()
                        .filter_map(|c| local_id.get(&c.value()).copied())
                        .collect(),
                    transform: info.transform,
                    local: info.local,
                    world,
                    mesh: node.mesh.map(|m| meshes.get(m.value())),
                    camera: node.camera.map(|c| cameras.get(c.value())),
                    light: node
                        .extensions
                        .as_ref()
                        .and_then(|e| e.khr_lights_punctual.as_ref())
                        .map(|l| lights.get(l.light.value())),
                    extras: info.extras.clone(),
                });
            }
            let mut roots: Vec<usize> = scene
                .nodes
                .iter()
                .filter_map(|r| local_id.get(&r.value()).copied())
                .collect();
            // Adopted levels join their new parent's children (or the roots).
            for (k, &g) in order.iter().enumerate() {
                if adopted.contains_key(&g) {
                    match out_nodes[k].parent {
                        Some(p) => out_nodes[p].children.push(k),
                        None => roots.push(k),
                    }
                }
            }
            // Extras that do not parse are an error naming the scene (as for nodes).
            let extras = match scene.extras.as_ref() {
                Some(raw) => Some(serde_json::from_str(raw.get()).map_err(|e| {
                    ImportError::InvalidExtras {
                        what: format!("scene '{}'", scene.name.as_deref().unwrap_or("")),
                        message: e.to_string(),
                    }
                })?),
                None => None,
            };
            let mut out = Scene {
                name: scene.name.clone(),
                nodes: out_nodes,
                roots,
                extras,
                lod_groups: Vec::new(),
                lightmap: None,
                probes: None,
            };
            out.lod_groups = lod::groups(root, &out, &out_meshes, &local_id, &mut self.warnings)?;
            scenes.push(out);
        }

        Ok(SceneAsset {
            source: self.identity.to_string(),
            scenes,
            default_scene: root.scene.map(|s| s.value()),
            meshes: out_meshes,
            materials: out_materials,
            textures: mb.textures,
            images: mb.images,
            cameras: out_cameras,
            lights: out_lights,
            warnings: self.warnings,
        })
    }
}

fn missing(path: &str, what: &str, index: usize) -> ImportError {
    ImportError::Validation {
        path: path.into(),
        problem: format!("{what} {index}: there is no such {what}"),
    }
}

fn invalid_value(path: String, problem: &str) -> ImportError {
    ImportError::Validation {
        path,
        problem: problem.into(),
    }
}

fn camera(root: &json::Root, i: usize) -> Result<Camera, ImportError> {
    let c = root
        .cameras
        .get(i)
        .ok_or_else(|| missing("nodes[].camera", "camera", i))?;
    let path = format!("cameras[{i}]");
    match (&c.type_, &c.perspective, &c.orthographic) {
        (Checked::Valid(json::camera::Type::Perspective), Some(p), _) => {
            // Written positively so that NaN fails every test.
            let valid = p.yfov > 0.0
                && p.yfov < std::f32::consts::PI
                && p.znear > 0.0
                && p.znear.is_finite()
                && p.zfar.is_none_or(|f| f > p.znear)
                && p.aspect_ratio.is_none_or(|a| a > 0.0 && a.is_finite());
            if !valid {
                return Err(invalid_value(path, "a perspective camera needs 0 < yfov < pi, a finite znear > 0, zfar > znear and aspectRatio > 0"));
            }
            Ok(Camera::Perspective {
                yfov: p.yfov,
                aspect_ratio: p.aspect_ratio,
                znear: p.znear,
                zfar: p.zfar.filter(|f| f.is_finite()),
            })
        }
        (Checked::Valid(json::camera::Type::Orthographic), _, Some(o)) => {
            let valid = o.xmag != 0.0
                && o.ymag != 0.0
                && o.xmag.is_finite()
                && o.ymag.is_finite()
                && o.zfar > o.znear
                && o.znear >= 0.0
                && o.zfar.is_finite();
            if !valid {
                return Err(invalid_value(path, "an orthographic camera needs non-zero xmag and ymag, znear >= 0 and a finite zfar > znear"));
            }
            Ok(Camera::Orthographic {
                xmag: o.xmag,
                ymag: o.ymag,
                znear: o.znear,
                zfar: o.zfar,
            })
        }
        _ => Err(invalid_value(
            path,
            "the camera's type has no matching perspective or orthographic object",
        )),
    }
}

fn light(root: &json::Root, i: usize) -> Result<Light, ImportError> {
    use json::extensions::scene::khr_lights_punctual::Type;
    let l = root
        .extensions
        .as_ref()
        .and_then(|e| e.khr_lights_punctual.as_ref())
        .and_then(|k| k.lights.get(i))
        .ok_or_else(|| missing("nodes[].extensions.KHR_lights_punctual.light", "light", i))?;
    let path = format!("extensions.KHR_lights_punctual.lights[{i}]");
    let valid = l.range.is_none_or(|r| r > 0.0)
        && l.intensity >= 0.0
        && l.intensity.is_finite()
        && l.color.iter().all(|c| *c >= 0.0 && c.is_finite());
    if !valid {
        return Err(invalid_value(
            path,
            "a light needs range > 0, intensity >= 0 and a non-negative colour",
        ));
    }
    let kind = match l.type_ {
        Checked::Valid(Type::Directional) => LightKind::Directional,
        Checked::Valid(Type::Point) => LightKind::Point,
        Checked::Valid(Type::Spot) => {
            let (inner, outer) = l
                .spot
                .as_ref()
                .map_or((0.0, std::f32::consts::FRAC_PI_4), |s| {
                    (s.inner_cone_angle, s.outer_cone_angle)
                });
            if !(0.0 <= inner && inner < outer && outer <= std::f32::consts::FRAC_PI_2) {
                return Err(invalid_value(
                    path,
                    "a spot light needs 0 <= innerConeAngle < outerConeAngle <= pi/2",
                ));
            }
            LightKind::Spot {
                inner_cone_angle: inner,
                outer_cone_angle: outer,
            }
        }
        Checked::Invalid => return Err(invalid_value(path, "unknown light type")),
    };
    Ok(Light {
        name: l.name.clone(),
        kind,
        color: l.color,
        intensity: l.intensity,
        range: l.range,
    })
}

#[cfg(test)]
mod path_tests {
    use super::as_written;

    #[test]
    fn only_the_segment_after_extensions_is_renamed() {
        assert_eq!(
            as_written("materials[0].extensions.emissiveStrength.emissiveStrength"),
            "materials[0].extensions.KHR_materials_emissive_strength.emissiveStrength"
        );
        assert_eq!(
            as_written("materials[1].pbrMetallicRoughness.baseColorTexture.extensions.textureTransform.offset"),
            "materials[1].pbrMetallicRoughness.baseColorTexture.extensions.KHR_texture_transform.offset"
        );
        assert_eq!(
            as_written("nodes[0].extensions.khrLightsPunctual"),
            "nodes[0].extensions.KHR_lights_punctual"
        );
        assert_eq!(
            as_written("accessors[2].bufferView"),
            "accessors[2].bufferView"
        );
        assert_eq!(
            as_written("extensions.unknownThing[0]"),
            "extensions.unknownThing[0]"
        );
    }
}
