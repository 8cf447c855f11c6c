//! Per-scene counts, bounds and warnings: what `game inspect` prints.
//!
//! Definitions (also in docs/inspect.md): counts are per scene. `nodes` counts the scene's
//! node tree; `primitives`, `vertices` and `triangles` are summed over every mesh instance
//! (a mesh used by two nodes counts twice, as it is drawn twice); `materials` and `textures`
//! count distinct engine materials and textures those instances use; `lights` and `cameras`
//! count nodes carrying one. `aabb` is the exact world-space box of all instanced vertices.

use std::collections::BTreeSet;

use crate::math::Aabb;
use crate::scene::{LightKind, Scene, SceneAsset};

#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct LightCounts {
    pub directional: usize,
    pub point: usize,
    pub spot: usize,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SceneSummary {
    pub name: Option<String>,
    pub nodes: usize,
    pub primitives: usize,
    pub vertices: usize,
    pub triangles: usize,
    pub materials: usize,
    pub textures: usize,
    pub lights: LightCounts,
    pub cameras: usize,
    /// `None` when the scene has no geometry.
    pub aabb: Option<[[f32; 3]; 2]>,
}

impl SceneSummary {
    pub fn of(asset: &SceneAsset, scene: &Scene) -> SceneSummary {
        let mut s = SceneSummary {
            name: scene.name.clone(),
            nodes: scene.nodes.len(),
            primitives: 0,
            vertices: 0,
            triangles: 0,
            materials: 0,
            textures: 0,
            lights: LightCounts::default(),
            cameras: 0,
            aabb: None,
        };
        let mut materials = BTreeSet::new();
        let mut textures = BTreeSet::new();
        for node in &scene.nodes {
            if let Some(mesh) = node.mesh.and_then(|m| asset.meshes.get(m)) {
                for p in &mesh.primitives {
                    s.primitives += 1;
                    s.vertices += p.vertex_count();
                    s.triangles += p.triangle_count();
                    if let Some(m) = p.material {
                        materials.insert(m);
                        for t in asset.materials[m].texture_refs() {
                            textures.insert(t.texture);
                        }
                    }
                }
            }
            if node.camera.is_some() {
                s.cameras += 1;
            }
            if let Some(l) = node.light.and_then(|l| asset.lights.get(l)) {
                match l.kind {
                    LightKind::Directional => s.lights.directional += 1,
                    LightKind::Point => s.lights.point += 1,
                    LightKind::Spot { .. } => s.lights.spot += 1,
                }
            }
        }
        s.materials = materials.len();
        s.textures = textures.len();
        let b: Aabb = scene.world_aabb(asset);
        if !b.is_empty() {
            s.aabb = Some([b.min.to_array(), b.max.to_array()]);
        }
        s
    }
}
