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
    /// The scene's lightmap atlas (halved as the profile asks), when some draw reads it.
    pub(crate) lightmap: Option<engine_core::image::HdrImage>,
    /// Its shadow mask (halved alike), when the bake has one.
    pub(crate) shadow_mask: Option<engine_core::image::HdrImage>,
}

/// What lightmap texels (photometric irradiance) are stored times on the GPU: RGBA16F holds
/// up to 65,504, and a sunlit floor under a 100,000-lux sun would not fit; at 1/683 (lux to
/// W/m² at 555 nm) it holds 44.7 million lux and still resolves 0.04 lux (f16's smallest
/// normal), 1/683 of which is what a pixel shows at the physical exposure. The shader
/// multiplies by the lights' exposure over this (`frame.exposure.z`).
pub const LIGHTMAP_STORAGE_SCALE: f32 = 1.0 / 683.0;

/// The primitives `(mesh, primitive)` of `scene` drawn with its lightmap: those with a
/// TEXCOORD_1 whose every drawing node has an atlas transform (a mesh also drawn by a node
/// the bake did not cover is drawn unbaked everywhere; `engine_bake::baked::attach` gives such
/// nodes meshes of their own).
pub(crate) fn lightmapped_prims(
    asset: &SceneAsset,
    scene: &Scene,
) -> std::collections::HashSet<(usize, usize)> {
    let mut out = std::collections::HashSet::new();
    let Some(lm) = &scene.lightmap else {
        return out;
    };
    let mut refused = std::collections::HashSet::new();
    for (ni, node) in scene.nodes.iter().enumerate() {
        let Some(mesh) = node.mesh.and_then(|m| asset.meshes.get(m).map(|x| (m, x))) else {
            continue;
        };
        for (pi, p) in mesh.1.primitives.iter().enumerate() {
            let ok = p.uv1.is_some() && lm.transforms.get(&(ni, pi)).is_some_and(|t| t.is_finite());
            if ok {
                out.insert((mesh.0, pi));
            } else {
                refused.insert((mesh.0, pi));
            }
        }
    }
    out.retain(|k| !refused.contains(k));
    out
}

/// Halves a lightmap atlas: each texel the coverage-weighted mean of its 2×2 (alpha is
/// coverage: texels no chart covers do not darken their neighbours); an odd last row or
/// column is repeated.
pub fn halve_lightmap(image: &engine_core::image::HdrImage) -> engine_core::image::HdrImage {
    halve(image, image, false)
}

/// Halves a shadow mask beside its atlas `coverage` (the atlas at the mask's resolution):
/// all four channels are lights', each the mean of its 2×2 weighted by the atlas's coverage
/// (the plain mean where none is covered).
pub fn halve_mask(
    mask: &engine_core::image::HdrImage,
    coverage: &engine_core::image::HdrImage,
) -> engine_core::image::HdrImage {
    halve(mask, coverage, true)
}

/// `halve_lightmap` (`mask` false: rgb weighted by alpha, alpha the new coverage) or
/// `halve_mask` (`mask` true: rgba weighted by `coverage`'s alpha).
fn halve(
    image: &engine_core::image::HdrImage,
    coverage: &engine_core::image::HdrImage,
    mask: bool,
) -> engine_core::image::HdrImage {
    let (w, h) = (image.width.max(1), image.height.max(1));
    let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
    let channels = if mask { 4 } else { 3 };
    let same_size = coverage.width == image.width && coverage.height == image.height;
    let mut pixels = Vec::with_capacity((nw * nh) as usize);
    for y in 0..nh {
        for x in 0..nw {
            let (mut sum, mut weight) = ([0.0f32; 4], 0.0f32);
            let (mut plain, mut count) = ([0.0f32; 4], 0.0f32);
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let sx = (2 * x + dx).min(w - 1);
                let sy = (2 * y + dy).min(h - 1);
                let at = (sy * w + sx) as usize;
                let p = image.pixels.get(at).copied().unwrap_or([0.0; 4]);
                let c = if same_size {
                    coverage.pixels.get(at).map_or(0.0, |q| q[3])
                } else {
                    1.0
                };
                let a = if c.is_finite() {
                    c.clamp(0.0, 1.0)
                } else {
                    0.0
                };
                if p[..channels].iter().all(|c| c.is_finite()) {
                    for c in 0..channels {
                        sum[c] += p[c] * a;
                        plain[c] += p[c];
                    }
                    weight += a;
                    count += 1.0;
                }
            }
            pixels.push(match (mask, weight > 0.0) {
                (false, true) => [
                    sum[0] / weight,
                    sum[1] / weight,
                    sum[2] / weight,
                    (weight / 4.0).min(1.0),
                ],
                (false, false) => [0.0; 4],
                (true, true) => sum.map(|v| v / weight),
                (true, false) if count > 0.0 => plain.map(|v| v / count),
                (true, false) => [1.0; 4],
            });
        }
    }
    engine_core::image::HdrImage {
        width: nw,
        height: nh,
        pixels,
    }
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
            + self
                .lightmap
                .iter()
                .chain(&self.shadow_mask)
                .map(|l| 8 * l.pixels.len() as u64)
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
    // Probe volumes asked for in the nodes' extras: the frames read only valid ones.
    crate::lighting::probe_volume::check_scene(scene)?;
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
    let lightmapped = lightmapped_prims(asset, scene);
    // The (material, texture mask) pairs drawn: one descriptor set each, and their textures.
    let default_material = Material::default();
    let mut set_keys: Vec<(usize, u8, [Option<usize>; TEXTURE_SLOTS])> = Vec::new();
    let mut wanted: Vec<usize> = Vec::new();
    for &(m, i) in &used {
        let p = &asset.meshes[m].primitives[i];
        let mi = Materials::index_of(asset, p);
        let mat = asset.materials.get(mi).unwrap_or(&default_material);
        let kind = kinds.get(materials[mi].kind);
        let lit_by_map = lightmapped.contains(&(m, i));
        let mask = texture_mask(variant_of(&kind.shader(), asset, mat, p, lit_by_map));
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
    // The atlas, only when some draw reads it (bit 7 of a set's mask), halved as the
    // profile says.
    let reads_lightmap = set_keys
        .iter()
        .any(|k| k.1 & (1 << crate::material::gpu::LIGHTMAP_SLOT) != 0);
    // The atlas and its shadow mask, halved together (the mask by the atlas's coverage).
    let (lightmap, shadow_mask) = match (&scene.lightmap, reads_lightmap) {
        (Some(lm), true) => {
            let mut image = lm.image.clone();
            let mut mask = lm.shadow_mask.clone();
            for _ in 0..config.lightmap_halvings {
                mask = mask.map(|m| halve_mask(&m, &image));
                image = halve_lightmap(&image);
            }
            for p in &mut image.pixels {
                for c in &mut p[..3] {
                    *c *= LIGHTMAP_STORAGE_SCALE;
                }
            }
            (Some(image), mask)
        }
        _ => (None, None),
    };
    let lightmap_hash = lightmap.as_ref().map_or(0, |l| {
        let mut h = engine_core::guid::GuidHasher::new();
        h.update(&l.width.to_le_bytes());
        h.update(&l.height.to_le_bytes());
        for p in l
            .pixels
            .iter()
            .chain(shadow_mask.iter().flat_map(|m| &m.pixels))
        {
            h.update(bytemuck::cast_slice(p));
        }
        h.finish().0
    });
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
                // Sets with the lightmap hold this scene's atlas.
                if *mask & (1 << crate::material::gpu::LIGHTMAP_SLOT) != 0 {
                    h.update(&lightmap_hash.to_le_bytes());
                }
                for r in refs.iter().flatten() {
                    h.update(&texture_hash(*r).to_le_bytes());
                }
            }
            h.finish().0
        })
        .collect();
    let geometry = PreparedGeometry::new(asset, &used, kinds, &lightmapped);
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
        lightmap,
        shadow_mask,
    })
}

#[cfg(test)]
mod tests {
    use super::{halve_lightmap, halve_mask};
    use engine_core::image::HdrImage;

    /// A 4 × 2 mask halves to 2 × 1 by the atlas's coverage: all four channels (alpha is a
    /// light's, not coverage) are the covered texels' mean; a block the atlas leaves
    /// uncovered takes the plain mean (the baker dilated into it).
    #[test]
    fn a_mask_halves_by_the_atlas_coverage_in_all_four_channels() {
        let mask = HdrImage {
            width: 4,
            height: 2,
            pixels: vec![
                [0.0, 1.0, 0.0, 1.0],
                [1.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 0.0],
                [1.0, 1.0, 1.0, 1.0],
                [0.0, 0.0, 1.0, 1.0],
                [1.0, 0.0, 0.0, 0.0],
                [1.0, 1.0, 1.0, 1.0],
                [1.0, 1.0, 1.0, 1.0],
            ],
        };
        let cover = |a: f32| [5.0, 5.0, 5.0, a];
        let atlas = HdrImage {
            width: 4,
            height: 2,
            pixels: vec![
                cover(1.0),
                cover(0.0),
                cover(0.0),
                cover(0.0),
                cover(1.0),
                cover(1.0),
                cover(0.0),
                cover(0.0),
            ],
        };
        let h = halve_mask(&mask, &atlas);
        assert_eq!((h.width, h.height), (2, 1));
        // Covered: texels 0, 4, 5 → (0 + 0 + 1, 1 + 0 + 0, 0 + 1 + 0, 1 + 1 + 0) / 3.
        let third = 1.0 / 3.0;
        for (got, want) in h.pixels[0].iter().zip([third, third, third, 2.0 * third]) {
            assert!((got - want).abs() < 1e-6, "{:?}", h.pixels[0]);
        }
        // Uncovered: the plain mean of texels 2, 3, 6, 7.
        assert_eq!(h.pixels[1], [0.75; 4]);
    }

    /// A 3 × 2 atlas halves to 1 × 1: its first 2 × 2 block, one texel of which is not finite
    /// (counted as empty), averages the other three at coverage ¾ — an empty texel does not
    /// darken the mean; a block with nothing covered stays empty; a row of three halves to one.
    #[test]
    fn halving_weights_texels_by_coverage() {
        let img = HdrImage {
            width: 3,
            height: 2,
            pixels: vec![
                [1.0, 2.0, 3.0, 1.0],
                [3.0, 2.0, 1.0, 1.0],
                [9.0, 9.0, 9.0, 0.0],
                [5.0, 5.0, 5.0, 1.0],
                [f32::NAN, 0.0, 0.0, 1.0],
                [7.0, 7.0, 7.0, 0.0],
            ],
        };
        let h = halve_lightmap(&img);
        assert_eq!((h.width, h.height), (1, 1));
        assert_eq!(h.pixels[0], [3.0, 3.0, 3.0, 0.75]);
        let empty = HdrImage {
            width: 2,
            height: 2,
            pixels: vec![[4.0, 4.0, 4.0, 0.0]; 4],
        };
        assert_eq!(halve_lightmap(&empty).pixels[0], [0.0; 4]);
        // Odd width 3 → 1 texel; height 1 stays 1.
        let row = HdrImage {
            width: 3,
            height: 1,
            pixels: vec![[2.0, 2.0, 2.0, 1.0]; 3],
        };
        let h = halve_lightmap(&row);
        assert_eq!(
            (h.width, h.height, h.pixels[0]),
            (1, 1, [2.0, 2.0, 2.0, 1.0])
        );
    }
}
