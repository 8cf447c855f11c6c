//! Shadows on the GPU: the directional atlas (one square tile per cascade of each shadowed
//! directional light, D32), the unit atlas (16 tiles for point and spot lights), set 3 of the
//! shadowed variants (per frame slot: the shadow data uniform, both atlases, a comparison
//! sampler), the depth-only caster pipelines (one per vertex
//! stride) and what each tile holds, so that a tile whose projection and casters did not
//! change is not drawn again (static shadow caching).
//!
//! Everything here is made the first time a frame draws a receiver under a shadowed light; a
//! renderer whose frames never do has none of it (no image, no set, no pipeline). The atlas
//! is sized for the tiles the frame needs and remade only when that count or the profile's
//! tile size changes. (Every object belongs to the renderer's tracker, which frees it.)

use std::collections::HashMap;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use gpu_allocator::MemoryLocation;

use super::view::FRAMES_IN_FLIGHT;
use crate::lighting::shadow_units::SHADOW_UNITS;
use crate::material::library::{builtin, ShaderLibrary};
use crate::material::vertex::VertexLayout;
use crate::material::{Keyword, Keywords};
use crate::vk::descriptor::SetEntry;
use crate::vk::pipeline::PipelineSpec;
use crate::vk::{GpuError, Tracker};

/// Tiles of the directional atlas: 4 directional lights × 4 cascades.
pub(crate) const MAX_CASCADE_TILES: usize = 16;

/// The atlas depth format.
pub(crate) const SHADOW_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// `ShadowData` in shaders/common/shadows.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct ShadowData {
    pub cascade_view_proj: [[f32; 16]; MAX_CASCADE_TILES],
    /// xyz centre, w radius².
    pub cascade_sphere: [[f32; 4]; MAX_CASCADE_TILES],
    /// xy first texel in the atlas, z size in texels.
    pub cascade_tile: [[f32; 4]; MAX_CASCADE_TILES],
    /// Per directional light: x first cascade, y cascade count (0: unshadowed).
    pub suns: [[u32; 4]; 4],
    pub strength: [f32; 4],
    /// 1 / atlas width, 1 / atlas height, 1 / shadow distance, 1 / distance fade fraction.
    pub atlas: [f32; 4],
    /// Forward of the camera the cascades were fitted to, cascade fade fraction.
    pub view: [f32; 4],
    /// Position of that camera (w 1).
    pub origin: [f32; 4],
    /// x cascade blend code.
    pub mode: [u32; 4],
    /// Per shadow unit (point and spot lights): world → clip.
    pub unit_view_proj: [[f32; 16]; SHADOW_UNITS],
    /// 1 / unit atlas size, a unit's size in texels.
    pub units: [f32; 4],
}

/// `Caster` in shaders/shadow_caster.wgsl (vertex push constants).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct CasterPush {
    pub view_proj: [f32; 16],
    /// xyz towards the light (w 0), or the light's position (w 1).
    pub light: [f32; 4],
    /// x depth bias (m), y normal bias (m), z 1: clamp depth at 0 in the vertex shader, w 1:
    /// the biases are per metre from the light.
    pub bias: [f32; 4],
}

/// Columns and rows of an atlas of `n` square tiles (as square as it gets).
pub(crate) fn atlas_grid(n: u32) -> (u32, u32) {
    let n = n.max(1);
    let cols = (n as f64).sqrt().ceil() as u32;
    (cols, n.div_ceil(cols))
}

/// The directional atlas.
pub(crate) struct Atlas {
    pub image: vk::Image,
    pub view: vk::ImageView,
    pub tile: u32,
    pub cols: u32,
    pub rows: u32,
    /// Whether a frame has drawn into it (before that its contents are undefined).
    pub written: bool,
    /// Per tile: the identity of what it holds (projection and casters), None when nothing
    /// valid.
    pub holds: Vec<Option<u64>>,
}

impl Atlas {
    fn new(
        t: &mut Tracker<'_>,
        name: &str,
        tile: u32,
        cols: u32,
        rows: u32,
    ) -> Result<Atlas, GpuError> {
        let (image, view) = t.image(
            name,
            SHADOW_FORMAT,
            tile * cols,
            tile * rows,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
            vk::ImageAspectFlags::DEPTH,
        )?;
        Ok(Atlas {
            image,
            view,
            tile,
            cols,
            rows,
            written: false,
            holds: vec![None; (cols * rows) as usize],
        })
    }

    pub fn extent(&self) -> (u32, u32) {
        (self.tile * self.cols, self.tile * self.rows)
    }

    /// The first texel of tile `i`.
    pub fn origin(&self, i: u32) -> (u32, u32) {
        ((i % self.cols) * self.tile, (i / self.cols) * self.tile)
    }

    pub fn bytes(&self) -> u64 {
        let (w, h) = self.extent();
        w as u64 * h as u64 * 4
    }
}

pub(crate) struct ShadowsGpu {
    /// Per frame slot: the shadow data buffer and set 3.
    slots: Vec<(vk::Buffer, vk::DescriptorSet)>,
    pub atlas: Option<Atlas>,
    /// The 16 shadow units of point and spot lights (4 × 4 tiles), made when a light first
    /// gets one.
    pub units: Option<Atlas>,
    /// Set 0 (frame constants and the draw ring) + the caster push constants.
    pub caster_layout: vk::PipelineLayout,
    /// Caster pipelines.
    casters: HashMap<CasterKey, vk::Pipeline>,
    /// Caster pipeline layouts whose set 1 holds a material's textures, by texture mask.
    masked_layouts: HashMap<u8, vk::PipelineLayout>,
}

/// What selects a caster pipeline: vertex stride for plain casters (position and normal lie
/// at the start of every layout); for alpha-clipped ones also the vertex layout, the caster
/// keywords (`ALPHA_CLIP` with `BASE_MAP`, `UV1`, `VERTEX_COLOR` as the material has them) and
/// the texture mask of the material's set 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) struct CasterKey {
    pub stride: u32,
    pub clip: Option<VertexLayout>,
    pub keywords: Keywords,
    pub mask: u8,
}

impl CasterKey {
    /// The key of a primitive drawn with `keywords` (its forward variant's) in `layout`.
    pub fn of(layout: VertexLayout, keywords: Keywords) -> CasterKey {
        let stride = 4 * layout.floats() as u32;
        if !keywords.has(Keyword::AlphaClip) {
            return CasterKey {
                stride,
                clip: None,
                keywords: Keywords::NONE,
                mask: 0,
            };
        }
        CasterKey {
            stride,
            clip: Some(layout),
            keywords: keywords.masked(builtin::SHADOW_CASTER.keywords),
            mask: crate::material::gpu::texture_mask(keywords),
        }
    }

    /// The same caster mid LOD cross-fade: a fragment stage keeps its share of the dither.
    pub fn fading(self) -> CasterKey {
        CasterKey {
            keywords: self.keywords.with(Keyword::LodFade),
            ..self
        }
    }
}

impl ShadowsGpu {
    pub fn new(
        t: &mut Tracker<'_>,
        set_layout: vk::DescriptorSetLayout,
        frame_set: vk::DescriptorSetLayout,
    ) -> Result<Self, GpuError> {
        let n = FRAMES_IN_FLIGHT as u32;
        let size = |ty, descriptor_count| vk::DescriptorPoolSize {
            ty,
            descriptor_count,
        };
        let pool = t.descriptor_pool(
            n,
            &[
                size(vk::DescriptorType::UNIFORM_BUFFER, n),
                size(vk::DescriptorType::SAMPLED_IMAGE, 2 * n),
                size(vk::DescriptorType::SAMPLER, n),
            ],
        )?;
        // Gathers of depth comparisons: the filter is the shader's (no linear filtering of
        // depth formats is assumed).
        let sampler = t.sampler(
            &vk::SamplerCreateInfo::default()
                .mag_filter(vk::Filter::NEAREST)
                .min_filter(vk::Filter::NEAREST)
                .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .compare_enable(true)
                .compare_op(vk::CompareOp::LESS_OR_EQUAL)
                .max_lod(0.0),
        )?;
        let mut slots = Vec::with_capacity(FRAMES_IN_FLIGHT);
        for _ in 0..FRAMES_IN_FLIGHT {
            let set = t.allocate_set(pool, set_layout)?;
            let (buffer, _) = t.buffer(
                "shadow data",
                std::mem::size_of::<ShadowData>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                MemoryLocation::CpuToGpu,
            )?;
            t.write_buffers(
                set,
                &[(
                    0,
                    vk::DescriptorType::UNIFORM_BUFFER,
                    buffer,
                    vk::WHOLE_SIZE,
                )],
            );
            t.write_set(set, &[(2, SetEntry::Sampler(sampler))]);
            slots.push((buffer, set));
        }
        let ranges = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::VERTEX,
            offset: 0,
            size: std::mem::size_of::<CasterPush>() as u32,
        }];
        let set_layouts = [frame_set];
        let caster_layout = t.layout(
            &vk::PipelineLayoutCreateInfo::default()
                .set_layouts(&set_layouts)
                .push_constant_ranges(&ranges),
        )?;
        Ok(ShadowsGpu {
            slots,
            atlas: None,
            units: None,
            caster_layout,
            casters: HashMap::new(),
            masked_layouts: HashMap::new(),
        })
    }

    /// Makes sure the atlas has `tiles` tiles of `tile` texels (remade, waiting for the GPU,
    /// when the shape changes; its tiles then hold nothing). True when it was (re)made.
    pub fn ensure_atlas(
        &mut self,
        t: &mut Tracker<'_>,
        tiles: u32,
        tile: u32,
    ) -> Result<bool, GpuError> {
        let (cols, rows) = atlas_grid(tiles);
        if let Some(a) = &self.atlas {
            if a.tile == tile && a.cols == cols && a.rows == rows {
                return Ok(false);
            }
        }
        t.ctx.wait_idle()?;
        if let Some(old) = self.atlas.take() {
            t.release_image(old.image, old.view, false);
        }
        self.atlas = Some(Atlas::new(t, "directional shadow atlas", tile, cols, rows)?);
        Ok(true)
    }

    /// Makes sure the unit atlas exists with units of `tile` texels (remade, waiting for
    /// the GPU, when the size changes). True when it was (re)made.
    pub fn ensure_units(&mut self, t: &mut Tracker<'_>, tile: u32) -> Result<bool, GpuError> {
        if self.units.as_ref().is_some_and(|a| a.tile == tile) {
            return Ok(false);
        }
        t.ctx.wait_idle()?;
        if let Some(old) = self.units.take() {
            t.release_image(old.image, old.view, false);
        }
        self.units = Some(Atlas::new(t, "shadow unit atlas", tile, 4, 4)?);
        Ok(true)
    }

    /// Frees the atlases no frame uses any more (`sun`, `units`: which to free). The caller
    /// guarantees no frame in flight reads them.
    pub fn release(&mut self, t: &mut Tracker<'_>, sun: bool, units: bool) {
        for (free, a) in [(sun, &mut self.atlas), (units, &mut self.units)] {
            if free {
                if let Some(a) = a.take() {
                    t.release_image(a.image, a.view, false);
                }
            }
        }
    }

    /// Writes this frame's shadow data into slot `slot` (its previous frame is done), points
    /// the slot's set 3 at the atlases (one stands in for the other where a frame has only
    /// one: the shader then never reads it) and returns the set.
    pub fn write(
        &self,
        t: &mut Tracker<'_>,
        slot: usize,
        data: &ShadowData,
    ) -> Result<vk::DescriptorSet, GpuError> {
        let (buffer, set) = self.slots[slot];
        super::slots::write(t, buffer, 0, bytemuck::bytes_of(data))?;
        let view = |a: &Option<Atlas>| a.as_ref().map(|a| a.view);
        let (Some(sun), Some(units)) = (
            view(&self.atlas).or(view(&self.units)),
            view(&self.units).or(view(&self.atlas)),
        ) else {
            return Err(GpuError::Unsupported(
                "shadow data for a frame without a shadow atlas".into(),
            ));
        };
        let layout = crate::graph::access_of(crate::graph::Use::Sampled, true).layout;
        t.write_set(
            set,
            &[
                (1, SetEntry::Image(sun, layout)),
                (3, SetEntry::Image(units, layout)),
            ],
        );
        Ok(set)
    }

    /// The pipeline layout of casters whose set 1 has the textures of `mask` (0: none).
    pub fn caster_layout(
        &mut self,
        t: &mut Tracker<'_>,
        layouts: &mut crate::material::gpu::Layouts,
        mask: u8,
    ) -> Result<vk::PipelineLayout, GpuError> {
        if mask == 0 {
            return Ok(self.caster_layout);
        }
        if let Some(l) = self.masked_layouts.get(&mask) {
            return Ok(*l);
        }
        let (set1, _) = layouts.layout_for(t, mask)?;
        let set1 = set1.expect("a non-zero mask has a set");
        let ranges = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::VERTEX,
            offset: 0,
            size: std::mem::size_of::<CasterPush>() as u32,
        }];
        let set_layouts = [layouts.frame_set, set1];
        let l = t.layout(
            &vk::PipelineLayoutCreateInfo::default()
                .set_layouts(&set_layouts)
                .push_constant_ranges(&ranges),
        )?;
        self.masked_layouts.insert(mask, l);
        Ok(l)
    }

    /// The caster pipeline's description for `key` with pipeline layout `layout`: depth only
    /// (a fragment stage only for the alpha test and the LOD dither), culling dynamic, depth clamp where the
    /// device has it.
    pub fn caster_spec(
        &self,
        key: &CasterKey,
        layout: vk::PipelineLayout,
        depth_clamp: bool,
    ) -> PipelineSpec {
        let attributes = match key.clip {
            // Position and normal: the first two streams of every layout.
            None => VertexLayout::default().attributes(),
            Some(v) => {
                let wanted = |loc: u32| match loc {
                    0 | 1 => true,
                    2 => key.keywords.has(Keyword::BaseMap),
                    3 => key.keywords.has(Keyword::Uv1),
                    5 => key.keywords.has(Keyword::VertexColor),
                    _ => false,
                };
                v.attributes()
                    .into_iter()
                    .filter(|a| wanted(a.location))
                    .collect()
            }
        };
        PipelineSpec {
            samples: 1,
            layout,
            colour: vk::Format::UNDEFINED,
            depth: Some(SHADOW_FORMAT),
            bindings: vec![vk::VertexInputBindingDescription {
                binding: 0,
                stride: key.stride,
                input_rate: vk::VertexInputRate::VERTEX,
            }],
            attributes,
            blend: crate::material::Blend::Opaque,
            depth_write: true,
            dynamic_cull: true,
            depth_only: true,
            fragment: key.clip.is_some() || key.keywords.has(Keyword::LodFade),
            depth_clamp,
        }
    }

    /// The caster pipeline for `key`, made here (on this thread) if the background compiler
    /// has not made it.
    pub fn caster_pipeline(
        &mut self,
        t: &mut Tracker<'_>,
        layouts: &mut crate::material::gpu::Layouts,
        shaders: &mut ShaderLibrary,
        key: &CasterKey,
    ) -> Result<vk::Pipeline, GpuError> {
        if let Some(p) = self.casters.get(key) {
            return Ok(*p);
        }
        let compiled = shaders.get(&builtin::SHADOW_CASTER, key.keywords)?;
        let module = t.shader(&compiled.spirv)?;
        let layout = self.caster_layout(t, layouts, key.mask)?;
        let spec = self.caster_spec(key, layout, t.ctx.depth_clamp);
        let p = t.simple_pipeline(&spec.desc(module))?;
        self.casters.insert(*key, p);
        Ok(p)
    }

    /// Takes a caster pipeline the background compiler made (the tracker owns it).
    pub fn adopt_caster(&mut self, key: CasterKey, p: vk::Pipeline) {
        self.casters.entry(key).or_insert(p);
    }

    /// The caster pipeline made for `key`, if any, and its layout.
    pub fn caster(&self, key: &CasterKey) -> Option<(vk::Pipeline, vk::PipelineLayout)> {
        let layout = if key.mask == 0 {
            self.caster_layout
        } else {
            *self.masked_layouts.get(&key.mask)?
        };
        self.casters.get(key).map(|p| (*p, layout))
    }

    /// Caster pipelines made so far.
    pub fn pipelines(&self) -> usize {
        self.casters.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atlas_grids_hold_their_tiles_and_stay_square_ish() {
        for n in 1..=16u32 {
            let (c, r) = atlas_grid(n);
            assert!(c * r >= n, "{n}");
            assert!(c * (r - 1) < n, "{n}: a row too many");
            assert!(c >= r && c - r <= 1, "{n}: {c}x{r}");
        }
        assert_eq!(atlas_grid(1), (1, 1));
        assert_eq!(atlas_grid(2), (2, 1));
        assert_eq!(atlas_grid(4), (2, 2));
        assert_eq!(atlas_grid(16), (4, 4));
    }
}
