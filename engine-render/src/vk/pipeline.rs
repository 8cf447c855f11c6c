//! Pipelines: shader modules, layouts, the pipeline cache, and one builder for the
//! fixed-function state every pipeline here shares (dynamic rendering, dynamic viewport).

use ash::vk;

use super::device::{vk_err, GpuError};
use super::tracker::Tracker;
use crate::material::Blend;

impl Tracker<'_> {
    pub fn shader(&mut self, spirv: &[u32]) -> Result<vk::ShaderModule, GpuError> {
        let info = vk::ShaderModuleCreateInfo::default().code(spirv);
        // SAFETY: `spirv` comes from naga, which wrote and validated it.
        let m = unsafe { self.ctx.device.create_shader_module(&info, None) }
            .map_err(vk_err("vkCreateShaderModule"))?;
        self.modules.push(m);
        Ok(m)
    }

    pub fn layout(
        &mut self,
        info: &vk::PipelineLayoutCreateInfo<'_>,
    ) -> Result<vk::PipelineLayout, GpuError> {
        // SAFETY: the info's pointers are the caller's, alive for the call.
        let l = unsafe { self.ctx.device.create_pipeline_layout(info, None) }
            .map_err(vk_err("vkCreatePipelineLayout"))?;
        self.layouts.push(l);
        Ok(l)
    }

    /// Creates the pipeline cache, seeded with `initial` data (from an earlier run; data the
    /// driver does not recognise is ignored by Vulkan's rules, so stale files are harmless).
    pub fn create_pipeline_cache(&mut self, initial: &[u8]) -> Result<(), GpuError> {
        let info = vk::PipelineCacheCreateInfo::default().initial_data(initial);
        // SAFETY: `initial` lives for the call; implementations validate the header and
        // ignore incompatible data; destroyed once in Drop.
        let cache = unsafe { self.ctx.device.create_pipeline_cache(&info, None) };
        self.pipeline_cache = match cache {
            Ok(c) => c,
            // Corrupt data the driver refused: start empty.
            Err(_) => {
                let empty = vk::PipelineCacheCreateInfo::default();
                // SAFETY: as above, no initial data.
                unsafe { self.ctx.device.create_pipeline_cache(&empty, None) }
                    .map_err(vk_err("vkCreatePipelineCache"))?
            }
        };
        Ok(())
    }

    /// The pipeline cache's data, to save for the next run.
    pub fn pipeline_cache_data(&self) -> Result<Vec<u8>, GpuError> {
        if self.pipeline_cache == vk::PipelineCache::null() {
            return Ok(Vec::new());
        }
        // SAFETY: a live cache of this device; the cache is internally synchronised, so a
        // pipeline the background compiler creates through it meanwhile is allowed.
        unsafe { self.ctx.device.get_pipeline_cache_data(self.pipeline_cache) }
            .map_err(vk_err("vkGetPipelineCacheData"))
    }

    pub fn simple_pipeline(&mut self, p: &PipelineDesc<'_>) -> Result<vk::Pipeline, GpuError> {
        let pipeline = create_pipeline(&self.ctx.device, self.pipeline_cache, p)?;
        self.pipelines.push(pipeline);
        self.pipelines_made += 1;
        Ok(pipeline)
    }

    /// Takes ownership of a pipeline made elsewhere (the background compiler) from this
    /// tracker's device: destroyed once, in Drop.
    pub fn adopt_pipeline(&mut self, p: vk::Pipeline) {
        self.pipelines.push(p);
    }
}

/// Creates the pipeline `p` describes through `cache` (null: none). The caller owns it.
pub(super) fn create_pipeline(
    device: &ash::Device,
    cache: vk::PipelineCache,
    p: &PipelineDesc<'_>,
) -> Result<vk::Pipeline, GpuError> {
    {
        let all_stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(p.module)
                .name(c"vs_main"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(p.module)
                .name(c"fs_main"),
        ];
        // Depth-only pipelines without fragment work: the vertex stage alone.
        let stages = if p.depth_only && !p.fragment {
            &all_stages[..1]
        } else {
            &all_stages[..]
        };
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(p.bindings)
            .vertex_attribute_descriptions(p.attributes);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(p.topology);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .depth_clamp_enable(p.depth_clamp)
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(super::conv::sample_count(p.samples));
        let depth_state = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(p.depth.is_some())
            .depth_write_enable(p.depth.is_some() && p.depth_write)
            .depth_compare_op(p.depth_compare);
        let mut attachment = vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(vk::ColorComponentFlags::RGBA);
        let (src, dst, src_a, dst_a) = match p.blend {
            Blend::Opaque => (None, None, None, None),
            Blend::Alpha => (
                Some(vk::BlendFactor::SRC_ALPHA),
                Some(vk::BlendFactor::ONE_MINUS_SRC_ALPHA),
                Some(vk::BlendFactor::ONE),
                Some(vk::BlendFactor::ONE_MINUS_SRC_ALPHA),
            ),
            Blend::Premultiplied => (
                Some(vk::BlendFactor::ONE),
                Some(vk::BlendFactor::ONE_MINUS_SRC_ALPHA),
                Some(vk::BlendFactor::ONE),
                Some(vk::BlendFactor::ONE_MINUS_SRC_ALPHA),
            ),
            Blend::Additive => (
                Some(vk::BlendFactor::SRC_ALPHA),
                Some(vk::BlendFactor::ONE),
                Some(vk::BlendFactor::ZERO),
                Some(vk::BlendFactor::ONE),
            ),
        };
        if let (Some(src), Some(dst), Some(src_a), Some(dst_a)) = (src, dst, src_a, dst_a) {
            attachment = attachment
                .blend_enable(true)
                .src_color_blend_factor(src)
                .dst_color_blend_factor(dst)
                .color_blend_op(vk::BlendOp::ADD)
                .src_alpha_blend_factor(src_a)
                .dst_alpha_blend_factor(dst_a)
                .alpha_blend_op(vk::BlendOp::ADD);
        }
        let blend_attachments = [attachment];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(if p.depth_only {
            &[]
        } else {
            &blend_attachments[..]
        });
        let dynamic_states: &[vk::DynamicState] = if p.dynamic_cull {
            &[
                vk::DynamicState::VIEWPORT,
                vk::DynamicState::SCISSOR,
                vk::DynamicState::CULL_MODE,
                vk::DynamicState::FRONT_FACE,
            ]
        } else {
            &[vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR]
        };
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(dynamic_states);
        let formats = [p.colour];
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(if p.depth_only { &[] } else { &formats[..] })
            .depth_attachment_format(p.depth.unwrap_or(vk::Format::UNDEFINED));
        let mut info = vk::GraphicsPipelineCreateInfo::default()
            .stages(stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(p.layout);
        if p.depth.is_some() {
            info = info.depth_stencil_state(&depth_state);
        }
        let info = info.push_next(&mut rendering);
        // SAFETY: every pointer of `info` points at locals of this function, alive for the
        // call; dynamic rendering (which it uses) is enabled on the device; the pipeline
        // cache is internally synchronised (created without EXTERNALLY_SYNCHRONIZED), so
        // the render thread and the background compiler may use it at once.
        unsafe { device.create_graphics_pipelines(cache, &[info], None) }
            .map_err(|(_, e)| vk_err("vkCreateGraphicsPipelines")(e))
            .map(|v| v[0])
    }
}

/// A pipeline's description with owned vertex inputs and no module yet: what a scene
/// pipeline needs, built once for the render thread and the background compiler alike.
#[derive(Clone)]
pub(crate) struct PipelineSpec {
    pub layout: vk::PipelineLayout,
    pub colour: vk::Format,
    pub depth: Option<vk::Format>,
    pub bindings: Vec<vk::VertexInputBindingDescription>,
    pub attributes: Vec<vk::VertexInputAttributeDescription>,
    pub blend: Blend,
    pub depth_write: bool,
    pub dynamic_cull: bool,
    pub depth_only: bool,
    /// With `depth_only`: a fragment stage all the same (an alpha test).
    pub fragment: bool,
    pub depth_clamp: bool,
    /// Samples per pixel of the attachments it draws into.
    pub samples: u32,
}

impl PipelineSpec {
    pub fn desc(&self, module: vk::ShaderModule) -> PipelineDesc<'_> {
        PipelineDesc {
            bindings: &self.bindings,
            attributes: &self.attributes,
            blend: self.blend,
            depth_write: self.depth_write,
            dynamic_cull: self.dynamic_cull,
            depth_only: self.depth_only,
            fragment: self.fragment,
            depth_clamp: self.depth_clamp,
            samples: self.samples,
            ..PipelineDesc::new(module, self.layout, self.colour, self.depth)
        }
    }
}

/// The fixed-function state of a pipeline here: `vs_main` / `fs_main` of one module, one
/// colour attachment (optionally alpha-blended), optional depth test, dynamic viewport and
/// scissor (and cull mode / front face when `dynamic_cull`), dynamic rendering.
pub(crate) struct PipelineDesc<'a> {
    pub module: vk::ShaderModule,
    pub layout: vk::PipelineLayout,
    pub colour: vk::Format,
    pub depth: Option<vk::Format>,
    pub bindings: &'a [vk::VertexInputBindingDescription],
    pub attributes: &'a [vk::VertexInputAttributeDescription],
    /// Colour blending.
    pub blend: Blend,
    /// Depth writes (when `depth` is set).
    pub depth_write: bool,
    pub depth_compare: vk::CompareOp,
    /// Cull mode and front face are dynamic state (set per draw) instead of "no culling".
    pub dynamic_cull: bool,
    pub topology: vk::PrimitiveTopology,
    /// No colour attachment (shadow casters; `colour` is ignored) and, unless `fragment`,
    /// no fragment stage.
    pub depth_only: bool,
    /// With `depth_only`: keep the fragment stage (an alpha test that discards).
    pub fragment: bool,
    /// Depth clamp instead of clipping at the near and far planes (the device must have
    /// the feature enabled: `GpuContext::depth_clamp`).
    pub depth_clamp: bool,
    /// Samples per pixel of the attachments (1 unless MSAA).
    pub samples: u32,
}

impl<'a> PipelineDesc<'a> {
    /// Opaque triangles, depth test LESS with writes when `depth` is set, no culling.
    pub fn new(
        module: vk::ShaderModule,
        layout: vk::PipelineLayout,
        colour: vk::Format,
        depth: Option<vk::Format>,
    ) -> Self {
        PipelineDesc {
            module,
            layout,
            colour,
            depth,
            bindings: &[],
            attributes: &[],
            blend: Blend::Opaque,
            depth_write: true,
            depth_compare: vk::CompareOp::LESS,
            dynamic_cull: false,
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            depth_only: false,
            fragment: true,
            depth_clamp: false,
            samples: 1,
        }
    }
}
