//! The frame's draw list: visible primitives (frustum-culled), sorted by queue — opaque by
//! state then front to back, transparent back to front, unsupported by mesh — and merged into
//! instanced batches whose per-draw records go to the ring (indexed by the instance index).

use std::collections::HashMap;

use ash::vk;
use engine_core::math::{Mat3, Mat4, Vec3};
use engine_core::scene::{Scene, SceneAsset};

use super::lod::NodeLod;
use super::scene_gpu::PrimGpu;
pub(crate) use super::view::DrawData;
use super::view::FrameStats;
use crate::camera::{transform_box, CameraSetup, Frustum};
use crate::lighting::punctual::{PunctualLight, MAX_LIGHTS};
use crate::material::gpu::MaterialGpu;
use crate::material::{
    Cull, Keyword, Keywords, KindId, MaterialRegistry, PassTag, PipelineState, Queue,
};

/// What selects a scene pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) struct PipelineKey {
    pub kind: KindId,
    pub keywords: Keywords,
    pub pass: PassTag,
    pub state: PipelineState,
}

/// The forward pipeline a primitive with `keywords` and material `m` (prepared as `mg`)
/// draws with; None when its kind has no forward pass for it.
pub(crate) fn pipeline_key(
    kinds: &MaterialRegistry,
    mg: &MaterialGpu,
    keywords: Keywords,
    m: &engine_core::scene::Material,
) -> Option<PipelineKey> {
    let state = kinds.get(mg.kind).state(PassTag::Forward, m)?;
    Some(PipelineKey {
        kind: mg.kind,
        keywords,
        pass: PassTag::Forward,
        state,
    })
}

/// One item of the frame's draw list.
#[derive(Clone, Copy)]
pub(crate) struct Item {
    pub queue: Queue,
    /// The renderer's scene slot the item belongs to.
    pub scene: u32,
    pub key: PipelineKey,
    pub material: usize,
    pub prim: (usize, usize),
    pub mirrored: bool,
    pub cull: vk::CullModeFlags,
    pub depth: f32,
    pub world: Mat4,
    pub normal: Mat3,
    /// How many point and spot lights reach it (its variant draws them if any).
    pub light_count: u8,
    /// Its world-space box (what lights reach).
    pub bounds: (Vec3, Vec3),
    /// Its share of a LOD cross-fade (frame/lod.rs; 0: none), in its record.
    pub fade: f32,
    /// TEXCOORD_1 → the scene's lightmap atlas (scale xy, offset xy) for LIGHTMAP variants.
    pub lightmap: [f32; 4],
    /// 1 + the record (from the frame's first probe record) where its probe block starts
    /// (PROBES variants), 0: none.
    pub probe: u32,
    /// A LIGHTMAP draw whose scene has a shadow mask: 1 + its scene's slot (the mask's
    /// owner, matched against the lights' `LightMask::scene`); 0 none.
    pub mask: u32,
}

/// A probe-lit draw's light: one blend at its centre, or a probe volume's cells
/// (`lighting::probe_volume`), and the slot of the scene whose grid it came from.
pub(crate) struct ProbeBlock {
    pub light: ProbeLight,
    pub owner: u32,
}

/// What a probe block holds.
pub(crate) enum ProbeLight {
    /// The SH (irradiance over π, photometric) and the four mask channels' occlusion.
    Blend([engine_core::math::Vec3; 9], [f32; 4]),
    Volume(crate::lighting::probe_volume::Volume),
}

impl ProbeBlock {
    /// Its vec4s in the ring (shaders/common/lighting.wgsl `load_probes`), the coefficients
    /// times `exposure`, padded to whole records: a blend is nine vec4s (xyz a coefficient,
    /// the first four w the mask channels' occlusion, the fifth 1 + the owner's slot); a
    /// volume three header vec4s (xyz scale, offset, 0; w the cell counts) and a blend's nine
    /// per cell, x fastest.
    pub fn write(&self, exposure: f32, out: &mut Vec<[f32; 4]>) {
        let start = out.len();
        let cell = |out: &mut Vec<[f32; 4]>, sh: &[engine_core::math::Vec3; 9], o: &[f32; 4]| {
            let first = out.len();
            out.extend(sh.iter().map(|c| (*c * exposure).extend(0.0).to_array()));
            for (v, o) in out[first..].iter_mut().zip(o) {
                v[3] = *o;
            }
            out[first + 4][3] = (self.owner + 1) as f32;
        };
        match &self.light {
            ProbeLight::Blend(sh, o) => cell(out, sh, o),
            ProbeLight::Volume(v) => {
                let n = v.cells.as_vec3();
                out.push(v.scale.extend(n.x).to_array());
                out.push(v.offset.extend(n.y).to_array());
                out.push([0.0, 0.0, 0.0, n.z]);
                for (sh, o) in &v.sh {
                    cell(out, sh, o);
                }
            }
        }
        let records = (out.len() - start).div_ceil(8);
        out.resize(start + records * 8, [0.0; 4]);
    }

    /// How many ring records it takes.
    pub fn records(&self) -> u32 {
        let vec4s = match &self.light {
            ProbeLight::Blend(..) => 9,
            ProbeLight::Volume(v) => 3 + 9 * v.sh.len(),
        };
        vec4s.div_ceil(8) as u32
    }
}

/// The frame's probe blocks and the records they take.
#[derive(Default)]
pub(crate) struct ProbeBlocks {
    pub blocks: Vec<ProbeBlock>,
    pub records: u32,
    /// Cells of the frame's probe volumes.
    pub volume_cells: u32,
}

impl ProbeBlocks {
    /// Adds a block: 1 + its first record.
    fn push(&mut self, b: ProbeBlock) -> u32 {
        let at = self.records + 1;
        self.records += b.records();
        if let ProbeLight::Volume(v) = &b.light {
            self.volume_cells += v.sh.len() as u32;
        }
        self.blocks.push(b);
        at
    }
}

/// The probe grid of the frame's scenes (each with its scene's slot) whose box (one spacing
/// beyond its outer probes) holds `p`: the first such, in world order.
pub(crate) fn probes_at<'a>(
    grids: &[(u32, &'a engine_core::scene::SceneProbes)],
    p: engine_core::math::Vec3,
) -> Option<(u32, &'a engine_core::scene::SceneProbes)> {
    grids.iter().copied().find(|(_, g)| {
        let lo = g.origin - g.spacing;
        let hi = g.origin + g.spacing * g.counts.as_vec3();
        p.cmpge(lo).all() && p.cmple(hi).all()
    })
}

/// Appends the visible primitives of `scene` (the renderer's scene slot `slot`) seen by
/// `camera` to `items` (unsupported kinds only in development builds).
#[allow(clippy::too_many_arguments)]
pub(crate) fn collect(
    items: &mut Vec<Item>,
    slot: u32,
    asset: &SceneAsset,
    scene: &Scene,
    lod: &[NodeLod],
    camera: &CameraSetup,
    prims: &HashMap<(usize, usize), PrimGpu>,
    materials: &[MaterialGpu],
    kinds: &MaterialRegistry,
    development: bool,
    lights: &[PunctualLight],
    fog: bool,
    probes: &[(u32, &engine_core::scene::SceneProbes)],
    probe_blocks: &mut ProbeBlocks,
    stats: &mut FrameStats,
) {
    let frustum = Frustum::from_clip(camera.proj * camera.view);
    for (ni, node) in scene.nodes.iter().enumerate() {
        let level = lod.get(ni).copied().unwrap_or(NodeLod::Draw);
        if level == NodeLod::Hidden {
            // A LOD level not selected: not evaluated at all.
            continue;
        }
        let Some(mesh) = node.mesh.and_then(|m| asset.meshes.get(m).map(|x| (m, x))) else {
            continue;
        };
        let Some((normal, mirrored)) = node_frame(node.world) else {
            continue;
        };
        for (pi, p) in mesh.1.primitives.iter().enumerate() {
            let Some(gpu) = prims.get(&(mesh.0, pi)) else {
                continue;
            };
            let (lo, hi) = transform_box(node.world, gpu.local_min, gpu.local_max);
            if !frustum.intersects_box(lo, hi) {
                stats.culled += 1;
                continue;
            }
            let material = crate::material::gpu::Materials::index_of(asset, p);
            let mg = &materials[material];
            if mg.queue == Queue::Unsupported {
                stats.unsupported += 1;
                if !development {
                    continue;
                }
            }
            let default_material = engine_core::scene::Material::default();
            let m = asset.materials.get(material).unwrap_or(&default_material);
            let Some(mut key) = pipeline_key(kinds, mg, gpu.keywords, m) else {
                continue;
            };
            let shader_keywords = kinds.get(mg.kind).shader().keywords;
            let Some(fade) = super::lod::draw_of(level, shader_keywords.has(Keyword::LodFade))
            else {
                continue;
            };
            if fade != 0.0 {
                key.keywords = key.keywords.with(Keyword::LodFade);
            }
            // Whether point or spot lights reach it, for shaders that draw them: then the
            // variant with them (which loops over its pixels' screen tiles' lights).
            let mut light_count = 0u8;
            let lit = kinds
                .get(mg.kind)
                .shader()
                .keywords
                .has(Keyword::AdditionalLights);
            if lit && !lights.is_empty() && lo.is_finite() && hi.is_finite() {
                // Only how many (the pixels loop over their tiles' lists): no list is built.
                let n = lights
                    .iter()
                    .take(MAX_LIGHTS)
                    .filter(|l| l.reaches_box(lo, hi))
                    .count();
                if n > 0 {
                    light_count = n.min(u8::MAX as usize) as u8;
                    key.keywords = key.keywords.with(Keyword::AdditionalLights);
                    stats.light_refs += n as u32;
                }
            }
            // A transparent material the frame's fog applies to: the variant that fogs it at
            // its own depth (only such draws pay for it).
            if fog && mg.fog && kinds.get(mg.kind).shader().keywords.has(Keyword::Fog) {
                key.keywords = key.keywords.with(Keyword::Fog);
            }
            // Lightmapped primitives (frame/prepared.rs `lightmapped_prims`): where this node's
            // TEXCOORD_1 lies in the atlas.
            let lightmap = if gpu.keywords.has(Keyword::Lightmap) {
                scene
                    .lightmap
                    .as_ref()
                    .and_then(|l| l.transforms.get(&(ni, pi)))
                    .map_or([0.0; 4], |t| t.to_array())
            } else {
                [0.0; 4]
            };
            let centre = (lo + hi) * 0.5;
            // What moves (no lightmap) where a scene has probes: their blend at its centre.
            let mut probe = 0;
            let reacts = shader_keywords.has(Keyword::Probes);
            if reacts && !gpu.keywords.has(Keyword::Lightmap) && centre.is_finite() {
                if let Some((owner, grid)) = probes_at(probes, centre) {
                    // A probe volume where the node asks for one (checked when the scene was
                    // prepared) and the kind draws it; else the blend at the centre.
                    let volume = crate::lighting::probe_volume::of_node("", node.extras.as_ref())
                        .ok()
                        .flatten()
                        .filter(|_| shader_keywords.has(Keyword::ProbeVolume));
                    let light = match volume {
                        Some(res) => {
                            key.keywords = key.keywords.with(Keyword::ProbeVolume);
                            let cells = res.cells(hi - lo, grid.spacing);
                            ProbeLight::Volume(crate::lighting::probe_volume::Volume::sample(
                                grid, lo, hi, cells,
                            ))
                        }
                        None => {
                            ProbeLight::Blend(grid.sample(centre), grid.sample_occlusion(centre))
                        }
                    };
                    probe = probe_blocks.push(ProbeBlock { light, owner });
                    key.keywords = key.keywords.with(Keyword::Probes);
                }
            }
            let cull = cull_mode(key.state.cull, mg.double_sided);
            items.push(Item {
                queue: mg.queue,
                scene: slot,
                key,
                material,
                prim: (mesh.0, pi),
                mirrored,
                cull,
                depth: -(camera.view * centre.extend(1.0)).z,
                world: node.world,
                normal,
                light_count,
                bounds: (lo, hi),
                fade,
                lightmap,
                probe,
                mask: if gpu.keywords.has(Keyword::Lightmap)
                    && scene
                        .lightmap
                        .as_ref()
                        .is_some_and(|l| l.shadow_mask.is_some())
                {
                    slot + 1
                } else {
                    0
                },
            });
            stats.triangles += gpu.index_count as u64 / 3;
        }
    }
}

/// The Vulkan cull mode of a kind's `cull` for a material that is or is not double-sided.
pub(crate) fn cull_mode(cull: Cull, double_sided: bool) -> vk::CullModeFlags {
    match cull {
        Cull::Material if double_sided => vk::CullModeFlags::NONE,
        Cull::Material | Cull::Back => vk::CullModeFlags::BACK,
        Cull::Front => vk::CullModeFlags::FRONT,
        Cull::None => vk::CullModeFlags::NONE,
    }
}

/// What drawing a node with transform `world` needs besides it: the normal matrix (identity
/// when the inverse is not finite) and whether it mirrors (front faces swap). None for a
/// transform that is not finite (the node is not drawn).
pub(crate) fn node_frame(world: Mat4) -> Option<(Mat3, bool)> {
    if !world.is_finite() {
        return None;
    }
    let normal = Mat3::from_mat4(world).inverse().transpose();
    let normal = if normal.is_finite() {
        normal
    } else {
        Mat3::IDENTITY
    };
    Some((normal, Mat3::from_mat4(world).determinant() < 0.0))
}

/// Sorts the draw list: opaque by state (pipeline, scene, material, mesh) then front to back;
/// transparent back to front; unsupported by mesh.
pub(crate) fn sort(items: &mut [Item]) {
    items.sort_by(|a, b| {
        a.queue.cmp(&b.queue).then_with(|| match a.queue {
            Queue::Opaque => (a.key, a.scene, a.material, a.prim, a.mirrored)
                .cmp(&(b.key, b.scene, b.material, b.prim, b.mirrored))
                .then(a.depth.total_cmp(&b.depth)),
            Queue::Transparent => b.depth.total_cmp(&a.depth),
            Queue::Unsupported => (a.scene, a.prim, a.mirrored).cmp(&(b.scene, b.prim, b.mirrored)),
        })
    });
}

/// A recorded draw: `count` instances from ring slot `first_instance`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Batch {
    pub queue: Queue,
    /// Set 0 of the item's scene (its material buffer).
    pub set0: vk::DescriptorSet,
    pub pipeline: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub material_set: Option<vk::DescriptorSet>,
    /// Set 2 (the frame's lights) for variants lit by them.
    pub lights_set: Option<vk::DescriptorSet>,
    /// Set 3 (the shadow maps) for shadowed variants.
    pub shadow_set: Option<vk::DescriptorSet>,
    pub cull: vk::CullModeFlags,
    pub front: vk::FrontFace,
    pub prim: (usize, usize),
    pub vertices: vk::Buffer,
    pub indices: vk::Buffer,
    pub index_count: u32,
    pub first_index: u32,
    pub vertex_offset: i32,
    pub first_instance: u32,
    pub count: u32,
}

/// What batching needs to know of an item beyond the list: its pipeline, layout and set.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Resolved {
    pub set0: vk::DescriptorSet,
    pub pipeline: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub material_set: Option<vk::DescriptorSet>,
    pub lights_set: Option<vk::DescriptorSet>,
    pub shadow_set: Option<vk::DescriptorSet>,
    pub gpu_material: u32,
}

/// Merges consecutive equal draws (same queue, pipeline, mesh, set and state; not
/// transparent, whose order matters per object) into instanced batches, and writes each
/// item's ring record.
/// `probe_first`: the ring record where the frame's probe blocks start.
pub(crate) fn batch(
    items: &[Item],
    base_instance: u32,
    probe_first: u32,
    mut resolve: impl FnMut(&Item) -> Resolved,
    geometry: impl Fn(&Item) -> (vk::Buffer, vk::Buffer, u32, u32, i32),
) -> (Vec<Batch>, Vec<DrawData>) {
    let mut batches: Vec<Batch> = Vec::new();
    let mut records = Vec::with_capacity(items.len());
    // Items are sorted by pipeline, scene and material: consecutive items mostly resolve alike.
    let mut last: Option<((PipelineKey, u32, usize), Resolved)> = None;
    for (i, item) in items.iter().enumerate() {
        let key = (item.key, item.scene, item.material);
        let r = match last {
            Some((k, r)) if k == key => r,
            _ => {
                let r = resolve(item);
                last = Some((key, r));
                r
            }
        };
        let n = item.normal;
        // The lightmap transform rides in the normal matrix's unused w and material.z.
        let [sx, sy, ox, oy] = item.lightmap;
        records.push(DrawData {
            world: item.world.to_cols_array(),
            n0: n.x_axis.extend(sx).to_array(),
            n1: n.y_axis.extend(sy).to_array(),
            n2: n.z_axis.extend(ox).to_array(),
            // w: where its SH block starts in the ring, in vec4s (PROBES variants).
            material: [
                r.gpu_material,
                item.fade.to_bits(),
                oy.to_bits(),
                // (LIGHTMAP draws, never PROBES ones: their `mask`.)
                if item.probe > 0 {
                    (probe_first + item.probe - 1) * 8
                } else {
                    item.mask
                },
            ],
        });
        let front = if item.mirrored {
            vk::FrontFace::CLOCKWISE
        } else {
            vk::FrontFace::COUNTER_CLOCKWISE
        };
        let instance = base_instance + i as u32;
        let mergeable = item.queue != Queue::Transparent;
        match batches.last_mut() {
            Some(b)
                if mergeable
                    && b.queue == item.queue
                    && b.set0 == r.set0
                    && b.pipeline == r.pipeline
                    && b.prim == item.prim
                    && b.material_set == r.material_set
                    && b.lights_set == r.lights_set
                    && b.shadow_set == r.shadow_set
                    && b.layout == r.layout
                    && b.cull == item.cull
                    && b.front == front
                    && b.first_instance + b.count == instance =>
            {
                b.count += 1;
            }
            _ => {
                let (vertices, indices, index_count, first_index, vertex_offset) = geometry(item);
                batches.push(Batch {
                    queue: item.queue,
                    set0: r.set0,
                    pipeline: r.pipeline,
                    layout: r.layout,
                    material_set: r.material_set,
                    lights_set: r.lights_set,
                    shadow_set: r.shadow_set,
                    cull: item.cull,
                    front,
                    prim: item.prim,
                    vertices,
                    indices,
                    index_count,
                    first_index,
                    vertex_offset,
                    first_instance: instance,
                    count: 1,
                })
            }
        }
    }
    (batches, records)
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine_core::math::{UVec3, Vec3};

    /// A blend's block is nine vec4s padded to two records: xyz each coefficient times the
    /// exposure, w of the first four the mask channels' occlusion, of the fifth 1 + the
    /// owner's slot. A 2 × 1 × 1 volume is three header vec4s (scale, offset, counts in w)
    /// and nine per cell: 21 vec4s in three records. Blocks follow each other by records.
    #[test]
    fn probe_blocks_lay_out_as_the_shader_reads_them() {
        let sh: [Vec3; 9] = std::array::from_fn(|i| Vec3::splat(i as f32 + 1.0));
        let blend = ProbeBlock {
            light: ProbeLight::Blend(sh, [0.25, 0.5, 0.75, 1.0]),
            owner: 6,
        };
        let mut out = Vec::new();
        blend.write(2.0, &mut out);
        assert_eq!((out.len(), blend.records()), (16, 2));
        for (i, v) in out[..9].iter().enumerate() {
            assert_eq!(v[..3], [2.0 * (i as f32 + 1.0); 3]);
        }
        let w: Vec<f32> = out[..9].iter().map(|v| v[3]).collect();
        assert_eq!(w, [0.25, 0.5, 0.75, 1.0, 7.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(out[9..].iter().all(|v| *v == [0.0; 4]));
        let volume = ProbeBlock {
            light: ProbeLight::Volume(crate::lighting::probe_volume::Volume {
                cells: UVec3::new(2, 1, 1),
                scale: Vec3::new(0.5, 0.0, 0.0),
                offset: Vec3::new(-1.0, 0.0, 0.0),
                sh: vec![(sh, [1.0; 4]), (sh, [0.0; 4])],
            }),
            owner: 0,
        };
        let mut out = Vec::new();
        volume.write(1.0, &mut out);
        assert_eq!((out.len(), volume.records()), (24, 3));
        assert_eq!(out[0], [0.5, 0.0, 0.0, 2.0]);
        assert_eq!(out[1], [-1.0, 0.0, 0.0, 1.0]);
        assert_eq!(out[2], [0.0, 0.0, 0.0, 1.0]);
        // The second cell's first coefficient and its owner.
        assert_eq!(out[3 + 9], [1.0, 1.0, 1.0, 0.0]);
        assert_eq!(out[3 + 9 + 4][3], 1.0);
        let mut blocks = ProbeBlocks::default();
        assert_eq!(blocks.push(blend), 1);
        assert_eq!(blocks.push(volume), 3);
        assert_eq!((blocks.records, blocks.volume_cells), (5, 2));
    }
}
