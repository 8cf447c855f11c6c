//! Level geometry baked for queries: one BVH (obvhs) per scene over its world-space
//! triangles, degenerate triangles filtered, each triangle remembering where it came from, and
//! angle-weighted pseudo-normals for edges and vertices (Bærentzen & Aanæs), so that a closest
//! point on an edge or corner has a meaningful normal.

use std::collections::HashMap;
use std::time::Duration;

use engine_core::math::{Aabb, Vec3};
use engine_core::scene::{MaterialId, MeshId, NodeId, Scene, SceneAsset};
use obvhs::aabb::Aabb as ObAabb;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::BvhBuildParams;

use super::tri::{face_normal, Feature};

/// Where a triangle came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TriangleSource {
    pub node: NodeId,
    pub mesh: MeshId,
    pub primitive: usize,
    pub material: Option<MaterialId>,
    /// Index of the triangle in its primitive.
    pub index: u32,
}

/// A stored triangle: corners, face normal, pseudo-normals of its edges and corners.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tri {
    pub normal: Vec3,
    pub edge_normals: [Vec3; 3],
    pub vertex_normals: [Vec3; 3],
}

impl Tri {
    pub fn feature_normal(&self, f: Feature) -> Vec3 {
        match f {
            Feature::Face => self.normal,
            Feature::Edge(k) => self.edge_normals[k as usize],
            Feature::Vertex(k) => self.vertex_normals[k as usize],
        }
    }
}

/// BVH build presets (obvhs). `Slow` is the default for level geometry: measured in
/// `benches/env.rs` it answers closest-point queries 1.4-1.8× faster than `Fast` on 100k-1M
/// triangles for 1.2-1.4× the build time, and levels are baked once, off the main thread
/// (docs/environment.md). `Fast` suits geometry rebuilt at run time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BuildPreset {
    Fastest,
    Fast,
    Medium,
    #[default]
    Slow,
}

impl BuildPreset {
    fn params(self) -> BvhBuildParams {
        match self {
            BuildPreset::Fastest => BvhBuildParams::very_fast_build(),
            BuildPreset::Fast => BvhBuildParams {
                // Closest-point queries test every triangle of a visited leaf: smaller leaves
                // than obvhs's ray-tracing default of 8 (measured in benches/env.rs).
                max_prims_per_leaf: 4,
                collapse_traversal_cost: 1.0,
                ..BvhBuildParams::fast_build()
            },
            BuildPreset::Medium => BvhBuildParams::medium_build(),
            BuildPreset::Slow => BvhBuildParams::slow_build(),
        }
    }
}

/// One scene's triangles in BVH order with the BVH's nodes.
///
/// A triangle's id is its index among the kept (non-degenerate) input triangles, in input
/// order. The BVH's leaf order may hold a triangle more than once (the `Slow` preset
/// pre-splits large triangles' boxes, so one triangle can sit in several leaves); `original`
/// maps each leaf entry back to its id so that every query reports each triangle under one id.
#[derive(Debug, Clone)]
pub struct SceneGeometry {
    /// Corners, in BVH leaf order (the hot data of every query, kept compact).
    pub(crate) corners: Vec<[Vec3; 3]>,
    /// Normals, same order (read once per answer).
    pub(crate) tris: Vec<Tri>,
    /// Leaf entry -> triangle id.
    pub(crate) original: Vec<u32>,
    /// Triangle id -> one leaf entry holding it.
    pub(crate) first: Vec<u32>,
    /// Sources, by triangle id.
    pub(crate) sources: Vec<TriangleSource>,
    pub(crate) nodes: Vec<Bvh2Node>,
    /// obvhs's traversal stack bound for this BVH.
    pub max_depth: usize,
    pub bounds: Aabb,
    /// Degenerate or non-finite triangles left out.
    pub filtered: usize,
}

/// Twice the area must exceed this fraction of the squared longest edge (a sliver thinner
/// than this has no usable normal).
const DEGENERATE: f32 = 1e-7;

fn is_degenerate(a: Vec3, b: Vec3, c: Vec3) -> bool {
    if !(a.is_finite() && b.is_finite() && c.is_finite()) {
        return true;
    }
    let cross = (b - a).cross(c - a).length();
    let longest = (b - a)
        .length_squared()
        .max((c - b).length_squared())
        .max((a - c).length_squared());
    // NaN (an overflowing cross product) counts as degenerate.
    cross.is_nan() || cross <= DEGENERATE * longest
}

impl SceneGeometry {
    /// Bakes every mesh primitive of `scene` in world space.
    pub fn from_scene(asset: &SceneAsset, scene: &Scene, preset: BuildPreset) -> SceneGeometry {
        let mut corners = Vec::new();
        let mut sources = Vec::new();
        for (node_id, node) in scene.nodes.iter().enumerate() {
            let Some(mesh_id) = node.mesh else {
                continue;
            };
            let Some(mesh) = asset.meshes.get(mesh_id) else {
                continue;
            };
            for (pi, prim) in mesh.primitives.iter().enumerate() {
                for (ti, idx) in prim.indices.chunks_exact(3).enumerate() {
                    let get = |i: u32| {
                        prim.positions
                            .get(i as usize)
                            .map(|p| node.world.transform_point3(*p))
                            .unwrap_or(Vec3::NAN)
                    };
                    corners.push([get(idx[0]), get(idx[1]), get(idx[2])]);
                    sources.push(TriangleSource {
                        node: node_id,
                        mesh: mesh_id,
                        primitive: pi,
                        material: prim.material,
                        index: ti as u32,
                    });
                }
            }
        }
        SceneGeometry::from_triangles(corners, sources, preset)
    }

    /// Bakes world-space triangles (with their sources; `sources` may be empty, then each
    /// source is the triangle's index as node 0, mesh 0).
    pub fn from_triangles(
        corners: Vec<[Vec3; 3]>,
        mut sources: Vec<TriangleSource>,
        preset: BuildPreset,
    ) -> SceneGeometry {
        if sources.len() != corners.len() {
            sources = (0..corners.len())
                .map(|i| TriangleSource {
                    node: 0,
                    mesh: 0,
                    primitive: 0,
                    material: None,
                    index: i as u32,
                })
                .collect();
        }
        let total = corners.len();
        let mut kept = Vec::with_capacity(corners.len());
        let mut kept_sources = Vec::with_capacity(corners.len());
        for (c, s) in corners.into_iter().zip(sources) {
            if !is_degenerate(c[0], c[1], c[2]) {
                kept.push(c);
                kept_sources.push(s);
            }
        }
        let filtered = total - kept.len();
        let tris = with_pseudo_normals(&kept);
        let mut bounds = Aabb::EMPTY;
        for c in &kept {
            for v in c {
                bounds.grow(*v);
            }
        }
        if tris.is_empty() {
            return SceneGeometry {
                corners: Vec::new(),
                tris,
                original: Vec::new(),
                first: Vec::new(),
                sources: kept_sources,
                nodes: Vec::new(),
                max_depth: 0,
                bounds,
                filtered,
            };
        }
        let ob: Vec<obvhs::triangle::Triangle> = kept
            .iter()
            .map(|c| obvhs::triangle::Triangle {
                v0: c[0].into(),
                v1: c[1].into(),
                v2: c[2].into(),
            })
            .collect();
        let mut build_time = Duration::ZERO;
        let bvh = obvhs::bvh2::builder::build_bvh2_from_tris(&ob, preset.params(), &mut build_time);
        // Store triangles in the BVH's leaf order so that a leaf's range indexes them directly.
        let order = bvh.primitive_indices;
        let tris_ordered = order.iter().map(|&i| tris[i as usize]).collect();
        let corners_ordered = order.iter().map(|&i| kept[i as usize]).collect();
        let mut first = vec![u32::MAX; kept.len()];
        for (entry, &id) in order.iter().enumerate() {
            let f = &mut first[id as usize];
            if *f == u32::MAX {
                *f = entry as u32;
            }
        }
        debug_assert!(
            first.iter().all(|&f| f != u32::MAX),
            "every triangle in a leaf"
        );
        SceneGeometry {
            corners: corners_ordered,
            tris: tris_ordered,
            original: order,
            first,
            sources: kept_sources,
            nodes: bvh.nodes,
            max_depth: bvh.max_depth,
            bounds,
            filtered,
        }
    }

    /// Depth of the deepest leaf (the root is depth 1; 0 for no geometry).
    pub fn depth(&self) -> usize {
        if self.nodes.is_empty() {
            return 0;
        }
        let mut deepest = 0;
        let mut stack = vec![(0usize, 1usize)];
        while let Some((n, d)) = stack.pop() {
            deepest = deepest.max(d);
            let node = &self.nodes[n];
            if !node.is_leaf() {
                let first = node.first_index as usize;
                stack.push((first, d + 1));
                stack.push((first + 1, d + 1));
            }
        }
        deepest
    }

    /// Triangles kept (ids are `0..triangle_count()`).
    pub fn triangle_count(&self) -> usize {
        self.first.len()
    }

    /// BVH leaf entries (at least [`Self::triangle_count`]; more where the build split boxes).
    pub fn leaf_entries(&self) -> usize {
        self.original.len()
    }

    /// Corners of triangle `i` (the id queries report).
    pub fn triangle(&self, i: u32) -> [Vec3; 3] {
        self.corners[self.first[i as usize] as usize]
    }

    /// Normals of triangle `i`.
    pub(crate) fn tri(&self, i: u32) -> &Tri {
        &self.tris[self.first[i as usize] as usize]
    }

    pub fn source(&self, i: u32) -> TriangleSource {
        self.sources[i as usize]
    }

    /// Heap bytes held (triangles, id maps, sources, nodes).
    pub fn heap_bytes(&self) -> usize {
        self.corners.capacity() * std::mem::size_of::<[Vec3; 3]>()
            + self.tris.capacity() * std::mem::size_of::<Tri>()
            + (self.original.capacity() + self.first.capacity()) * std::mem::size_of::<u32>()
            + self.sources.capacity() * std::mem::size_of::<TriangleSource>()
            + self.nodes.capacity() * std::mem::size_of::<Bvh2Node>()
    }

    pub(crate) fn node_aabb(&self, i: usize) -> (Vec3, Vec3) {
        let b: &ObAabb = self.nodes[i].aabb();
        (Vec3::from(b.min), Vec3::from(b.max))
    }
}

/// A vertex position's exact bits (welding key).
type Key = (u32, u32, u32);

/// Face normals plus angle-weighted vertex normals and edge normals over vertices welded by
/// exact position (non-manifold edges sum every face that shares them).
fn with_pseudo_normals(corners: &[[Vec3; 3]]) -> Vec<Tri> {
    let key = |v: Vec3| (v.x.to_bits(), v.y.to_bits(), v.z.to_bits());
    let mut vertex_sum: HashMap<(u32, u32, u32), Vec3> = HashMap::with_capacity(corners.len());
    let mut edge_sum: HashMap<(Key, Key), Vec3> = HashMap::with_capacity(corners.len() * 2);
    let normals: Vec<Vec3> = corners
        .iter()
        .map(|c| face_normal(c[0], c[1], c[2]))
        .collect();
    for (c, n) in corners.iter().zip(&normals) {
        for k in 0..3 {
            let (p, q, r) = (c[k], c[(k + 1) % 3], c[(k + 2) % 3]);
            let angle = (q - p).angle_between(r - p);
            *vertex_sum.entry(key(p)).or_default() += *n * angle;
            let (e0, e1) = (key(p), key(q));
            let e = if e0 <= e1 { (e0, e1) } else { (e1, e0) };
            *edge_sum.entry(e).or_default() += *n;
        }
    }
    corners
        .iter()
        .zip(&normals)
        .map(|(c, n)| {
            let mut t = Tri {
                normal: *n,
                edge_normals: [*n; 3],
                vertex_normals: [*n; 3],
            };
            for k in 0..3 {
                let (p, q) = (c[k], c[(k + 1) % 3]);
                let (e0, e1) = (key(p), key(q));
                let e = if e0 <= e1 { (e0, e1) } else { (e1, e0) };
                t.edge_normals[k] = edge_sum[&e].try_normalize().unwrap_or(*n);
                t.vertex_normals[k] = vertex_sum[&key(p)].try_normalize().unwrap_or(*n);
            }
            t
        })
        .collect()
}
