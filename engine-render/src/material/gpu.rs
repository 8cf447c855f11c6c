//! Materials on the GPU: the `#[repr(C)]` parameter block (one struct, checked against the
//! WGSL `MaterialData` by tests/gpu_layouts.rs), the persistent material buffer holding only
//! the materials a scene draws (written at creation and again only on edits), the texture
//! sets of set 1 and the pipeline layouts per texture mask.

use std::collections::HashMap;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use engine_core::math::Mat3;
use engine_core::scene::{AlphaMode, Material, Primitive, SceneAsset};
use gpu_allocator::MemoryLocation;

use super::kind::{KindId, MaterialRegistry, Queue};
use super::library::ShaderDesc;
use super::variant::{Keyword, Keywords};
use crate::vk::descriptor::{texture_bindings, SetEntry};
use crate::vk::image::GpuTexture;
use crate::vk::{GpuError, Tracker};

/// The parameter block of a material (`MaterialData` in shaders/common/scene.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct MaterialData {
    pub base_color: [f32; 4],
    /// rgb emission, w normal scale.
    pub emission: [f32; 4],
    /// metallic, smoothness, occlusion strength, alpha cutoff.
    pub params: [f32; 4],
    /// UV transforms (two rows of a 2×3 affine map each) of the base, normal and mask maps.
    pub uv_base0: [f32; 4],
    pub uv_base1: [f32; 4],
    pub uv_normal0: [f32; 4],
    pub uv_normal1: [f32; 4],
    pub uv_mask0: [f32; 4],
    pub uv_mask1: [f32; 4],
    /// The thickness map's UV transform (KHR_materials_volume; kinds that read it).
    pub uv_thickness0: [f32; 4],
    pub uv_thickness1: [f32; 4],
    /// Texture coordinate set (0 or 1) of the base, normal, mask and thickness maps.
    pub sets: [u32; 4],
    /// Parameters of kinds other than Lit and Unlit (each kind says what they mean; zero
    /// for those two).
    pub extra: [[f32; 4]; 8],
}

impl MaterialData {
    pub fn from_material(m: &Material) -> MaterialData {
        let rows = |r: &Option<engine_core::scene::TextureRef>| {
            let mat = r.map_or(Mat3::IDENTITY, |r| r.transform.matrix());
            let row = |v: engine_core::math::Vec3| [v.x, v.y, v.z, 0.0];
            (row(mat.row(0)), row(mat.row(1)))
        };
        let (b0, b1) = rows(&m.base_texture);
        let (n0, n1) = rows(&m.normal_texture);
        let (k0, k1) = rows(&m.mask_texture);
        let (t0, t1) = rows(&m.thickness_texture);
        let set = |r: &Option<engine_core::scene::TextureRef>| r.map_or(0, |r| r.tex_coord.min(1));
        MaterialData {
            base_color: m.base_color.to_array(),
            emission: [m.emissive.x, m.emissive.y, m.emissive.z, m.normal_scale],
            params: [
                m.metallic,
                1.0 - m.roughness,
                m.occlusion_strength,
                m.alpha_cutoff,
            ],
            uv_base0: b0,
            uv_base1: b1,
            uv_normal0: n0,
            uv_normal1: n1,
            uv_mask0: k0,
            uv_mask1: k1,
            uv_thickness0: t0,
            uv_thickness1: t1,
            sets: [
                set(&m.base_texture),
                set(&m.normal_texture),
                set(&m.mask_texture),
                set(&m.thickness_texture),
            ],
            extra: [[0.0; 4]; 8],
        }
    }
}

pub(crate) const MATERIAL_BYTES: u64 = std::mem::size_of::<MaterialData>() as u64;

/// The variant of `shader` a primitive with material `m` draws with: the keywords it needs,
/// masked by those the shader reacts to, plus the shader's `always` ones. `Uv1` comes from
/// the texture slots the variant keeps: a map the shader never reads (Lit and a thickness map
/// on TEXCOORD_1) adds no UV1 stream. `lightmapped`: the scene's lightmap covers every draw of
/// the primitive (then `Lightmap`, for shaders that read it).
pub(crate) fn variant_of(
    shader: &ShaderDesc,
    asset: &SceneAsset,
    m: &Material,
    p: &Primitive,
    lightmapped: bool,
) -> Keywords {
    let valid = |r: &Option<engine_core::scene::TextureRef>| {
        r.as_ref()
            .filter(|r| {
                asset
                    .textures
                    .get(r.texture)
                    .is_some_and(|t| t.image < asset.images.len())
            })
            .copied()
    };
    let base = valid(&m.base_texture);
    // A triplanar shader makes its own tangent frames.
    let projected = shader.always.has(Keyword::Triplanar);
    let normal = valid(&m.normal_texture).filter(|_| p.tangents.is_some() || projected);
    let mask = valid(&m.mask_texture);
    let thickness = valid(&m.thickness_texture);
    let layers = base.is_some()
        && m.layers.iter().any(Option::is_some)
        && m.layers
            .iter()
            .flatten()
            .all(|l| valid(&Some(*l)).is_some());
    let k = shader.variant(
        Keywords::NONE
            .set(Keyword::BaseMap, base.is_some())
            .set(Keyword::NormalMap, normal.is_some())
            .set(Keyword::MaskMap, mask.is_some())
            .set(Keyword::Emission, m.emissive.max_element() > 0.0)
            .set(Keyword::AlphaClip, m.alpha_mode == AlphaMode::Mask)
            .set(Keyword::VertexColor, p.colors.is_some())
            .set(Keyword::ThicknessMap, thickness.is_some())
            .set(Keyword::Layers, layers)
            .set(Keyword::Lightmap, lightmapped && p.uv1.is_some()),
    );
    let kept = [
        (Keyword::BaseMap, base),
        (Keyword::NormalMap, normal),
        (Keyword::MaskMap, mask),
        (Keyword::ThicknessMap, thickness),
    ];
    let uv1 = kept
        .iter()
        .any(|(kw, r)| k.has(*kw) && r.is_some_and(|r| r.tex_coord == 1));
    shader.variant(k.set(Keyword::Uv1, uv1))
}

/// The texture slots of set 1, in binding order (slot k at bindings 2k and 2k + 1): base,
/// normal, mask, thickness, then the three extra colour layers.
pub(crate) const TEXTURE_SLOTS: usize = 7;
const _: () = assert!(engine_core::scene::MAX_LAYERS == 3, "three layer slots");

/// A material's texture in each slot (a layer it does not name: its base map, which the
/// `LAYERS` variants show there).
pub(crate) fn slot_refs(m: &Material) -> [Option<engine_core::scene::TextureRef>; TEXTURE_SLOTS] {
    let layer = |k: usize| m.layers[k].or(m.base_texture);
    [
        m.base_texture,
        m.normal_texture,
        m.mask_texture,
        m.thickness_texture,
        layer(0),
        layer(1),
        layer(2),
    ]
}

/// The scene's lightmap atlas: set 1's slot after the material's (bindings 14 and 15, its
/// shadow mask 16 and 17 — the atlas again when the bake has none), in texture masks as
/// bit 7.
pub(crate) const LIGHTMAP_SLOT: usize = TEXTURE_SLOTS;

/// Which of the base (bit 0), normal (bit 1), mask (bit 2), thickness (bit 3) maps, the
/// three layers (bits 4–6, all or none) and the scene's lightmap (bit 7) a variant reads.
pub(crate) fn texture_mask(k: Keywords) -> u8 {
    (k.has(Keyword::Lightmap) as u8) << LIGHTMAP_SLOT
        | k.has(Keyword::BaseMap) as u8
        | (k.has(Keyword::NormalMap) as u8) << 1
        | (k.has(Keyword::MaskMap) as u8) << 2
        | (k.has(Keyword::ThicknessMap) as u8) << 3
        | (k.has(Keyword::Layers) as u8 * 0b111) << 4
}

/// What decides variants and layouts (edits that change it are refused).
type Fingerprint = (
    Option<KindId>,
    bool,
    AlphaMode,
    [Option<usize>; TEXTURE_SLOTS],
    bool,
);

fn fingerprint(kinds: &MaterialRegistry, m: &Material) -> Fingerprint {
    (
        kinds.kind_of(m),
        m.unlit,
        m.alpha_mode,
        slot_refs(m).map(|r| r.map(|t| t.texture)),
        m.emissive.max_element() > 0.0,
    )
}

/// One material of the asset (and the default material, last).
pub(crate) struct MaterialGpu {
    /// Its place in the material buffer (None: the scene does not draw it).
    pub slot: Option<u32>,
    pub kind: KindId,
    pub queue: Queue,
    pub double_sided: bool,
    /// A transparent material the fog applies to (`extras.fog`, default true): it fogs
    /// itself at its own depth ([`fog_flag`]).
    pub fog: bool,
    pub(crate) fingerprint: Fingerprint,
}

/// A transparent material the fog applies to needs a kind whose shader fogs it (lists
/// `Keyword::Fog`: Lit, Unlit, Ice); the others refuse it rather than draw it unfogged.
fn fogs_itself(shader: &ShaderDesc, fog: bool) -> Result<(), String> {
    if fog && !shader.keywords.has(Keyword::Fog) {
        return Err("this kind does not fog transparent surfaces (Lit, Unlit and Ice do): set `fog: false`, or make the material opaque".into());
    }
    Ok(())
}

/// Whether the frame's fog applies to material `m` drawn in `queue`: `extras.fog` (true or
/// false; true when absent) for transparent materials. Opaque surfaces are always fogged by
/// the fog pass from the depth texture, so `fog: false` on one is refused rather than ignored.
pub(crate) fn fog_flag(m: &Material, queue: Queue) -> Result<bool, String> {
    let fog = super::params::Params(&m.extras)
        .boolean("fog")?
        .unwrap_or(true);
    if !fog && queue != Queue::Transparent {
        return Err("`fog: false` is for transparent materials (alpha mode BLEND): opaque surfaces are fogged from the depth texture".into());
    }
    Ok(fog && queue == Queue::Transparent)
}

/// Why a material edit was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MaterialEditError {
    #[error("there is no material {0}")]
    NoSuchMaterial(usize),
    #[error("material {0}: textures, alpha mode, shader, unlit and emission on/off choose the shader variant and vertex layout; change them by rebuilding the renderer")]
    ChangesVariant(usize),
    #[error("material {0}: {1}")]
    Invalid(usize, String),
}

/// The descriptor-set and pipeline layouts every scene shares (pipelines are made against
/// them, so a pipeline serves every scene).
pub(crate) struct Layouts {
    /// Set 0: frame constants, draw ring, materials.
    pub frame_set: vk::DescriptorSetLayout,
    /// Pipeline layouts by texture mask: set 0 is the frame set; set 1, when the mask is
    /// non-zero, holds exactly those textures.
    pub by_mask: HashMap<u8, (Option<vk::DescriptorSetLayout>, vk::PipelineLayout)>,
    /// Set 2 of the variants lit by point and spot lights (the frame's lights and their tile
    /// grid), made when the first such variant is.
    pub lights_set: Option<vk::DescriptorSetLayout>,
    /// Set 3 of the variants that read shadow maps (shadow data, atlas, comparison sampler),
    /// made when the first such variant is.
    pub shadows_set: Option<vk::DescriptorSetLayout>,
    /// The pipeline layouts of variants with sets beyond 1, by (texture mask, lights,
    /// shadows): sets 0, 1 (the mask's textures, or an empty set), 2 (the lights, or an
    /// empty set) and 3 when shadowed.
    pub with_sets: HashMap<(u8, bool, bool), vk::PipelineLayout>,
    /// The empty set standing in for sets a variant does not read.
    empty_set: Option<vk::DescriptorSetLayout>,
}

impl Layouts {
    pub fn new(t: &mut Tracker<'_>) -> Result<Layouts, GpuError> {
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let binding = |b: u32, ty| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b)
                .descriptor_type(ty)
                .descriptor_count(1)
                .stage_flags(stages)
        };
        // Binding 3 is the per-draw ring again, read as vec4s by PROBES variants (their SH
        // blocks follow the frame's records): a descriptor, no memory.
        let frame_set = t.set_layout(&[
            binding(0, vk::DescriptorType::UNIFORM_BUFFER),
            binding(1, vk::DescriptorType::STORAGE_BUFFER),
            binding(2, vk::DescriptorType::STORAGE_BUFFER),
            binding(3, vk::DescriptorType::STORAGE_BUFFER),
        ])?;
        let set_layouts = [frame_set];
        let frame_layout =
            t.layout(&vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts))?;
        Ok(Layouts {
            frame_set,
            by_mask: HashMap::from([(0u8, (None, frame_layout))]),
            lights_set: None,
            shadows_set: None,
            with_sets: HashMap::new(),
            empty_set: None,
        })
    }

    /// The set layout of the frame's lights (set 2), made on first use.
    pub fn lights_set(&mut self, t: &mut Tracker<'_>) -> Result<vk::DescriptorSetLayout, GpuError> {
        if let Some(l) = self.lights_set {
            return Ok(l);
        }
        // 0: the lights; 1: the tile grid listing which light can reach which screen tile.
        let storage = |b: u32| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT)
        };
        let l = t.set_layout(&[storage(0), storage(1)])?;
        self.lights_set = Some(l);
        Ok(l)
    }

    /// The set layout of the shadow maps (set 3), made on first use: 0 the shadow data
    /// (uniform), 1 the directional atlas, 2 the comparison sampler, 3 the unit atlas.
    pub fn shadows_set(
        &mut self,
        t: &mut Tracker<'_>,
    ) -> Result<vk::DescriptorSetLayout, GpuError> {
        if let Some(l) = self.shadows_set {
            return Ok(l);
        }
        let b = |binding: u32, ty| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(binding)
                .descriptor_type(ty)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT)
        };
        let l = t.set_layout(&[
            b(0, vk::DescriptorType::UNIFORM_BUFFER),
            b(1, vk::DescriptorType::SAMPLED_IMAGE),
            b(2, vk::DescriptorType::SAMPLER),
            b(3, vk::DescriptorType::SAMPLED_IMAGE),
        ])?;
        self.shadows_set = Some(l);
        Ok(l)
    }

    fn empty(&mut self, t: &mut Tracker<'_>) -> Result<vk::DescriptorSetLayout, GpuError> {
        if let Some(e) = self.empty_set {
            return Ok(e);
        }
        let e = t.set_layout(&[])?;
        self.empty_set = Some(e);
        Ok(e)
    }

    /// The pipeline layout of a variant with `keywords`: with the frame's lights as set 2 when
    /// it has `AdditionalLights`, the shadow maps as set 3 when it has `Shadows`.
    pub fn pipeline_layout(
        &mut self,
        t: &mut Tracker<'_>,
        keywords: Keywords,
    ) -> Result<vk::PipelineLayout, GpuError> {
        let mask = texture_mask(keywords);
        let (textures, plain) = self.layout_for(t, mask)?;
        let (lights, shadows) = (
            keywords.has(Keyword::AdditionalLights),
            keywords.has(Keyword::Shadows) || keywords.has(Keyword::UnitShadows),
        );
        if !lights && !shadows {
            return Ok(plain);
        }
        if let Some(l) = self.with_sets.get(&(mask, lights, shadows)) {
            return Ok(*l);
        }
        let set1 = match textures {
            Some(s) => s,
            None => self.empty(t)?,
        };
        let set2 = if lights {
            self.lights_set(t)?
        } else {
            self.empty(t)?
        };
        let mut set_layouts = vec![self.frame_set, set1, set2];
        if shadows {
            set_layouts.push(self.shadows_set(t)?);
        }
        let layout =
            t.layout(&vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts))?;
        self.with_sets.insert((mask, lights, shadows), layout);
        Ok(layout)
    }

    /// The pipeline layout made for `keywords` by [`Self::pipeline_layout`].
    pub fn made_layout(&self, keywords: Keywords) -> vk::PipelineLayout {
        let mask = texture_mask(keywords);
        let (lights, shadows) = (
            keywords.has(Keyword::AdditionalLights),
            keywords.has(Keyword::Shadows) || keywords.has(Keyword::UnitShadows),
        );
        if lights || shadows {
            self.with_sets[&(mask, lights, shadows)]
        } else {
            self.by_mask[&mask].1
        }
    }

    /// The pipeline layout (and set-1 layout) of a texture mask, made on first use.
    pub fn layout_for(
        &mut self,
        t: &mut Tracker<'_>,
        mask: u8,
    ) -> Result<(Option<vk::DescriptorSetLayout>, vk::PipelineLayout), GpuError> {
        if let Some(l) = self.by_mask.get(&mask) {
            return Ok(*l);
        }
        let mut bindings: Vec<_> = (0..=LIGHTMAP_SLOT as u32)
            .filter(|i| mask & (1 << i) != 0)
            .flat_map(|i| texture_bindings(2 * i))
            .collect();
        if mask & (1 << LIGHTMAP_SLOT) != 0 {
            bindings.extend(texture_bindings(2 * LIGHTMAP_SLOT as u32 + 2));
        }
        let set_layout = t.set_layout(&bindings)?;
        let set_layouts = [self.frame_set, set_layout];
        let layout =
            t.layout(&vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts))?;
        self.by_mask.insert(mask, (Some(set_layout), layout));
        Ok((Some(set_layout), layout))
    }
}

/// The materials a scene draws, prepared on the CPU: one record per material of the asset (and
/// the default material, last) and the parameter blocks of the drawn ones, in slot order.
pub(crate) fn prepare_materials(
    asset: &SceneAsset,
    used: &[(usize, usize)],
    kinds: &MaterialRegistry,
) -> Result<(Vec<MaterialGpu>, Vec<MaterialData>), crate::vk::GpuError> {
    let default_material = Material::default();
    let material_at = |i: usize| asset.materials.get(i).unwrap_or(&default_material);
    let count = asset.materials.len() + 1;
    let mut slot = vec![None; count];
    let mut next = 0u32;
    for &(m, i) in used {
        let mi = Materials::index_of(asset, &asset.meshes[m].primitives[i]);
        if slot[mi].is_none() {
            slot[mi] = Some(next);
            next += 1;
        }
    }
    let mut list = Vec::with_capacity(count);
    let mut blocks = vec![MaterialData::zeroed(); next as usize];
    for (i, s) in slot.into_iter().enumerate() {
        let m = material_at(i);
        let kind = kinds.kind_of(m).unwrap_or(MaterialRegistry::ERROR);
        let queue = kinds.get(kind).queue(m);
        let mut fog = false;
        if let Some(s) = s {
            let k = kinds.get(kind);
            let named = |message| crate::vk::GpuError::Material {
                material: m.name.clone().unwrap_or_else(|| format!("#{i}")),
                kind: k.name(),
                message,
            };
            k.check(m).map_err(named)?;
            fog = fog_flag(m, queue).map_err(named)?;
            fogs_itself(&k.shader(), fog).map_err(named)?;
            blocks[s as usize] = k.parameters(m);
        }
        list.push(MaterialGpu {
            slot: s,
            kind,
            queue,
            double_sided: m.double_sided,
            fog,
            fingerprint: fingerprint(kinds, m),
        });
    }
    Ok((list, blocks))
}

/// The materials of one scene on the GPU.
pub(crate) struct Materials {
    pub list: Vec<MaterialGpu>,
    pub buffer: vk::Buffer,
    pub bytes_written: u64,
    reported: u64,
    pub sets: HashMap<(usize, u8), vk::DescriptorSet>,
    pub textures: HashMap<usize, GpuTexture>,
    /// The scene's lightmap atlas, when some draw reads it.
    pub lightmap: Option<GpuTexture>,
    /// Its shadow mask, when the bake has one.
    pub shadow_mask: Option<GpuTexture>,
}

impl Materials {
    /// The material of primitive `p` (the default material for none or a bad index).
    pub fn index_of(asset: &SceneAsset, p: &Primitive) -> usize {
        p.material
            .filter(|m| *m < asset.materials.len())
            .unwrap_or(asset.materials.len())
    }

    /// The parameter blocks in one host-visible buffer (written once here).
    pub fn new(
        t: &mut Tracker<'_>,
        list: Vec<MaterialGpu>,
        blocks: &[MaterialData],
    ) -> Result<Materials, GpuError> {
        let (buffer, mem) = t.buffer(
            "materials",
            MATERIAL_BYTES * blocks.len().max(1) as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let bytes: &[u8] = bytemuck::cast_slice(blocks);
        t.mapped(mem)?[..bytes.len()].copy_from_slice(bytes);
        Ok(Materials {
            list,
            buffer,
            bytes_written: bytes.len() as u64,
            reported: 0,
            sets: HashMap::new(),
            textures: HashMap::new(),
            lightmap: None,
            shadow_mask: None,
        })
    }

    /// Bytes written since the previous call (creation and edits), reported once.
    pub fn take_written(&mut self) -> u64 {
        let now = self.bytes_written;
        now - std::mem::replace(&mut self.reported, now)
    }

    /// Rewrites one material's parameter block. Changes that would pick another variant are
    /// refused.
    pub fn update(
        &mut self,
        t: &mut Tracker<'_>,
        kinds: &MaterialRegistry,
        id: usize,
        m: &Material,
    ) -> Result<(), MaterialEditError> {
        let g = self
            .list
            .get(id)
            .ok_or(MaterialEditError::NoSuchMaterial(id))?;
        if g.fingerprint != fingerprint(kinds, m) || g.double_sided != m.double_sided {
            return Err(MaterialEditError::ChangesVariant(id));
        }
        let Some(slot) = g.slot else {
            // Not drawn by this scene: nothing on the GPU to change.
            return Ok(());
        };
        kinds
            .get(g.kind)
            .check(m)
            .map_err(|e| MaterialEditError::Invalid(id, e))?;
        let fog = fog_flag(m, g.queue)
            .and_then(|f| fogs_itself(&kinds.get(g.kind).shader(), f).map(|_| f))
            .map_err(|e| MaterialEditError::Invalid(id, e))?;
        let block = kinds.get(g.kind).parameters(m);
        let bytes = bytemuck::bytes_of(&block);
        // Frames in flight may be reading the buffer: wait for them (material edits are
        // editor-time operations, not per-frame ones).
        let _ = t.ctx.wait_idle();
        let Some(mem) = t.memory_of(self.buffer) else {
            return Err(MaterialEditError::NoSuchMaterial(id));
        };
        if let Ok(map) = t.mapped(mem) {
            let at = slot as usize * MATERIAL_BYTES as usize;
            map[at..at + bytes.len()].copy_from_slice(bytes);
            self.bytes_written += bytes.len() as u64;
        }
        self.list[id].fog = fog;
        Ok(())
    }

    /// The set-1 descriptor set of material `mi` for `mask`, from its textures (`refs`: the
    /// texture index of each slot, [`slot_refs`]), every binding written (lavapipe 22.3
    /// crashes on bound sets with unwritten bindings, even unused ones).
    pub fn make_set(
        &mut self,
        t: &mut Tracker<'_>,
        layouts: &mut Layouts,
        pool: vk::DescriptorPool,
        mi: usize,
        mask: u8,
        refs: [Option<usize>; TEXTURE_SLOTS],
    ) -> Result<vk::DescriptorSet, GpuError> {
        let mut entries = Vec::new();
        for (slot, r) in refs.iter().enumerate() {
            if mask & (1 << slot) == 0 {
                continue;
            }
            let Some(gpu) = r.and_then(|r| self.textures.get(&r)) else {
                continue;
            };
            let b = 2 * slot as u32;
            entries.push((
                b,
                SetEntry::Image(gpu.view, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
            ));
            entries.push((b + 1, SetEntry::Sampler(gpu.sampler)));
        }
        if let Some(gpu) = self.lightmap.filter(|_| mask & (1 << LIGHTMAP_SLOT) != 0) {
            let b = 2 * LIGHTMAP_SLOT as u32;
            entries.push((
                b,
                SetEntry::Image(gpu.view, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
            ));
            entries.push((b + 1, SetEntry::Sampler(gpu.sampler)));
            // Without a mask the atlas stands in (never read: the draws say they have none).
            let m = self.shadow_mask.unwrap_or(gpu);
            entries.push((
                b + 2,
                SetEntry::Image(m.view, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
            ));
            entries.push((b + 3, SetEntry::Sampler(m.sampler)));
        }
        let (set_layout, _) = layouts.layout_for(t, mask)?;
        let set = t.allocate_set(pool, set_layout.expect("mask is non-zero"))?;
        t.write_set(set, &entries);
        self.sets.insert((mi, mask), set);
        Ok(set)
    }

    /// Frees the buffer and textures (the device is idle: the caller waited).
    pub fn release(self, t: &mut Tracker<'_>) {
        t.release_buffer(self.buffer);
        for tex in self
            .textures
            .into_values()
            .chain(self.lightmap)
            .chain(self.shadow_mask)
        {
            t.release_image(tex.image, tex.view, true);
            t.release_sampler(tex.sampler);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::ice;
    use crate::material::library::builtin::LIT;
    use engine_core::procedural::{uv_sphere, SceneBuilder};
    use engine_core::scene::{Image, TextureUse};

    /// A thickness map read through TEXCOORD_1: Ice (which reads the map) gets the UV1 stream
    /// and the map's slot; Lit (which does not) gets neither, and a base map on TEXCOORD_1
    /// gives Lit its UV1 stream back.
    #[test]
    fn uv1_comes_only_from_maps_the_variant_reads() {
        let mut b = SceneBuilder::new("uv1");
        let image = Image {
            source: "t".into(),
            width: 1,
            height: 1,
            pixels: vec![0, 255, 0, 255],
        };
        let mut map = b.texture(image.clone(), TextureUse::Thickness);
        map.tex_coord = 1;
        let m = Material {
            thickness_texture: Some(map),
            ..Default::default()
        };
        b.material(m.clone());
        let asset = b.build();
        let p = &uv_sphere(1.0, 8, 4);
        let ice = variant_of(&ice::SHADER, &asset, &m, p, false);
        assert!(
            ice.has(Keyword::Uv1) && ice.has(Keyword::ThicknessMap),
            "{ice:?}"
        );
        assert_eq!(texture_mask(ice), 0b1000);
        let lit = variant_of(&LIT, &asset, &m, p, false);
        assert!(
            !lit.has(Keyword::Uv1) && !lit.has(Keyword::ThicknessMap),
            "{lit:?}"
        );
        assert_eq!(texture_mask(lit), 0);
        let with_base = Material {
            base_texture: Some(map),
            ..m
        };
        let lit = variant_of(&LIT, &asset, &with_base, p, false);
        assert!(
            lit.has(Keyword::Uv1) && lit.has(Keyword::BaseMap),
            "{lit:?}"
        );
    }
}
