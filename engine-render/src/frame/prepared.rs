//! A scene made ready for the GPU on the CPU — which meshes and materials it draws, its
//! interleaved geometry, material blocks, textures downsized to the profile's limit — by
//! [`prepare_scene`], which needs no device and runs on any thread (a streaming worker calls
//! it after parsing). `Renderer::add_prepared` then creates the GPU objects and uploads the
//! bytes, at once or a budget per frame.

use engine_core::scene::{ColorSpace, Material, Sampler, Scene, SceneAsset};

use super::draw_list::{pipeline_key, PipelineKey};
use super::scene_gpu::PreparedGeometry;
use crate::lighting::Lighting;
use crate::material::gpu::{
    prepare_materials, slot_refs, texture_mask, variant_of, MaterialGpu, Materials, TEXTURE_SLOTS,
};
use crate::material::{MaterialData, MaterialRegistry, Queue};
use crate::profile::RenderConfig;
use crate::vk::GpuError;

/// An RGBA8 texture ready to upload.
pub(crate) struct PreparedTexture {
    pub texture: usize,
    pub name: String,
    pub srgb: bool,
    pub sampler: Sampler,
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

/// Everything `Renderer::add_prepared` needs of a scene, made without a GPU.
pub struct PreparedScene {
    pub(crate) materials: Vec<MaterialGpu>,
    pub(crate) blocks: Vec<MaterialData>,
    /// (material, texture mask, texture index per base/normal/mask slot): one set each.
    pub(crate) set_keys: Vec<(usize, u8, [Option<usize>; TEXTURE_SLOTS])>,
    pub(crate) textures: Vec<PreparedTexture>,
    pub(crate) geometry: PreparedGeometry,
    pub(crate) lighting: Lighting,
    /// Per material of the asset (default last): FNV-1a 128 of what makes it draw the same —
    /// kind, parameter block, double-sidedness, its textures' pixels and samplers.
    pub(crate) material_content: Vec<u128>,
    /// The forward pipelines its primitives draw with, and their queues.
    pub(crate) pipeline_keys: Vec<(PipelineKey, Queue)>,
}

impl PreparedScene {
    /// The scene's light (its first directional light, or the default sun), for a renderer
    /// that takes it.
    pub fn lighting(&self) -> Lighting {
        self.lighting
    }

    /// Bytes the scene uploads (geometry and texture pixels; the material blocks are written
    /// directly).
    pub fn upload_bytes(&self) -> u64 {
        let g: u64 = self
            .geometry
            .buffers
            .iter()
            .map(|(_, v, i)| (v.len() + i.len()) as u64)
            .sum();
        g + self
            .textures
            .iter()
            .map(|t| t.pixels.len() as u64)
            .sum::<u64>()
    }
}

/// Prepares what `scene` draws with `config`'s limits and `kinds`: the meshes its nodes use,
/// the materials of their primitives, the textures those materials' variants read.
pub fn prepare_scene(
    asset: &SceneAsset,
    scene: &Scene,
    config: &RenderConfig,
    kinds: &MaterialRegistry,
) -> Result<PreparedScene, GpuError> {
    // Which meshes the scene draws.
    let mut used: Vec<(usize, usize)> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for node in &scene.nodes {
        if let Some(m) = node.mesh.filter(|m| *m < asset.meshes.len()) {
            if seen.insert(m) {
                for (i, p) in asset.meshes[m].primitives.iter().enumerate() {
                    if !p.indices.is_empty() {
                        used.push((m, i));
                    }
                }
            }
        }
    }
    let (materials, blocks) = prepare_materials(asset, &used, kinds)?;
    // The (material, texture mask) pairs drawn: one descriptor set each, and their textures.
    let default_material = Material::default();
    let mut set_keys: Vec<(usize, u8, [Option<usize>; TEXTURE_SLOTS])> = Vec::new();
    let mut wanted: Vec<usize> = Vec::new();
    for &(m, i) in &used {
        let p = &asset.meshes[m].primitives[i];
        let mi = Materials::index_of(asset, p);
        let mat = asset.materials.get(mi).unwrap_or(&default_material);
        let kind = kinds.get(materials[mi].kind);
        let mask = texture_mask(variant_of(&kind.shader(), asset, mat, p));
        if mask == 0 || set_keys.iter().any(|k| (k.0, k.1) == (mi, mask)) {
            continue;
        }
        let refs = slot_refs(mat);
        let mut slots = [None; TEXTURE_SLOTS];
        for (slot, r) in refs.iter().enumerate() {
            if mask & (1 << slot) == 0 {
                continue;
            }
            let Some(r) = r else { continue };
            let valid = asset
                .textures
                .get(r.texture)
                .is_some_and(|t| t.image < asset.images.len());
            if valid {
                slots[slot] = Some(r.texture);
                if !wanted.contains(&r.texture) {
                    wanted.push(r.texture);
                }
            }
        }
        set_keys.push((mi, mask, slots));
    }
    let max = config.max_texture_size.max(1);
    let mut textures = Vec::with_capacity(wanted.len());
    for t in wanted {
        let tex = &asset.textures[t];
        let image = &asset.images[tex.image];
        let (mut w, mut h, mut px) = (
            image.width.max(1),
            image.height.max(1),
            image.pixels.clone(),
        );
        if px.len() != (w * h * 4) as usize {
            return Err(GpuError::Memory(format!(
                "image {} has {} bytes for {w}x{h}",
                image.source,
                px.len()
            )));
        }
        while w > max || h > max {
            (w, h, px) = crate::vk::image::halve(w, h, &px);
        }
        textures.push(PreparedTexture {
            texture: t,
            name: image.source.clone(),
            srgb: tex.color_space == ColorSpace::Srgb,
            sampler: tex.sampler,
            width: w,
            height: h,
            pixels: px,
        });
    }
    // Material identity for instancing across scenes.
    let texture_hash = |t: usize| -> u128 {
        let mut h = engine_core::guid::GuidHasher::new();
        if let Some(p) = textures.iter().find(|p| p.texture == t) {
            h.update(&p.width.to_le_bytes());
            h.update(&p.height.to_le_bytes());
            h.update(&[p.srgb as u8]);
            h.update(format!("{:?}", p.sampler).as_bytes());
            h.update(&p.pixels);
        }
        h.finish().0
    };
    let material_content = materials
        .iter()
        .enumerate()
        .map(|(mi, g)| {
            let mut h = engine_core::guid::GuidHasher::new();
            h.update(&g.kind.0.to_le_bytes());
            h.update(&[g.double_sided as u8]);
            if let Some(slot) = g.slot {
                h.update(bytemuck::bytes_of(&blocks[slot as usize]));
            }
            for (m, mask, refs) in set_keys.iter().filter(|k| k.0 == mi) {
                let _ = m;
                h.update(&[*mask]);
                for r in refs.iter().flatten() {
                    h.update(&texture_hash(*r).to_le_bytes());
                }
            }
            h.finish().0
        })
        .collect();
    let geometry = PreparedGeometry::new(asset, &used, kinds);
    // The pipelines its primitives draw with (so that they can be made before it is drawn).
    let mut pipeline_keys: Vec<(PipelineKey, Queue)> = Vec::new();
    for g in geometry.prims.values() {
        let mg = &materials[g.material];
        let m = asset.materials.get(g.material).unwrap_or(&default_material);
        if let Some(k) = pipeline_key(kinds, mg, g.keywords, m) {
            if !pipeline_keys.iter().any(|(x, _)| *x == k) {
                pipeline_keys.push((k, mg.queue));
            }
        }
    }
    pipeline_keys.sort();
    Ok(PreparedScene {
        materials,
        blocks,
        set_keys,
        material_content,
        textures,
        pipeline_keys,
        geometry,
        lighting: Lighting::from_scene(asset, scene)?,
    })
}
