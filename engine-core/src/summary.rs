//! Per-scene counts, bounds and warnings: what `game inspect` prints.
//!
//! Definitions (also in docs/inspect.md): counts are per scene. `nodes` counts the scene's
//! node tree; `primitives`, `vertices` and `triangles` are summed over every mesh instance
//! (a mesh used by two nodes counts twice, as it is drawn twice); `materials` and `textures`
//! count distinct engine materials and textures those instances use; `lights` and `cameras`
//! count nodes carrying one. `aabb` is the exact world-space box of all instanced vertices.
//! `lod_groups` lists the scene's LOD groups with each level's triangles (the counts above
//! include every level: they are what the file holds, not what one frame draws).

use std::collections::BTreeSet;

use crate::math::Aabb;
use crate::scene::{LightKind, Scene, SceneAsset};

#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct LightCounts {
    pub directional: usize,
    pub point: usize,
    pub spot: usize,
}

/// One LOD level: its node's name, its coverage threshold, the triangles of its subtree.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LodLevelSummary {
    pub node: Option<String>,
    pub coverage: f32,
    pub triangles: usize,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LodGroupSummary {
    pub name: String,
    pub bias: f32,
    pub fade_seconds: f32,
    pub levels: Vec<LodLevelSummary>,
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
    pub lod_groups: Vec<LodGroupSummary>,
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
            lod_groups: Vec::new(),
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
        let triangles = |root: usize| -> usize {
            crate::lod::subtree(scene, root)
                .into_iter()
                .filter_map(|i| scene.nodes[i].mesh.and_then(|m| asset.meshes.get(m)))
                .flat_map(|m| &m.primitives)
                .map(|p| p.triangle_count())
                .sum()
        };
        s.lod_groups = scene
            .lod_groups
            .iter()
            .map(|g| LodGroupSummary {
                name: g.name.clone(),
                bias: g.bias,
                fade_seconds: g.fade_seconds,
                levels: g
                    .levels
                    .iter()
                    .map(|l| LodLevelSummary {
                        node: scene.nodes.get(l.node).and_then(|n| n.name.clone()),
                        coverage: l.coverage,
                        triangles: triangles(l.node),
                    })
                    .collect(),
            })
            .collect();
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat4, Vec3};
    use crate::procedural::{cuboid, uv_sphere, SceneBuilder};

    #[test]
    fn lod_groups_list_each_levels_triangles() {
        let mut b = SceneBuilder::new("lod");
        let sphere = b.mesh(uv_sphere(1.0, 8, 4), None);
        let cube = b.mesh(cuboid(Vec3::ONE), None);
        let n0 = b.node(Some(sphere), Mat4::IDENTITY);
        let n1 = b.node(Some(cube), Mat4::IDENTITY);
        b.lod_group(&[(n0, 0.3), (n1, 0.05)], 2.0, 0.25).unwrap();
        let asset = b.build();
        let s = SceneSummary::of(&asset, &asset.scenes[0]);
        let sphere_triangles = asset.meshes[sphere].primitives[0].triangle_count();
        // A cube is 12 triangles; the file's count holds both levels.
        assert_eq!(s.triangles, sphere_triangles + 12);
        assert_eq!(s.lod_groups.len(), 1);
        let g = &s.lod_groups[0];
        assert_eq!((g.bias, g.fade_seconds), (2.0, 0.25));
        let levels: Vec<_> = g
            .levels
            .iter()
            .map(|l| (l.node.as_deref(), l.coverage, l.triangles))
            .collect();
        assert_eq!(
            levels,
            [
                (Some("node0"), 0.3, sphere_triangles),
                (Some("node1"), 0.05, 12)
            ]
        );
    }
}
