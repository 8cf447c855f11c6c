//! Compute work: pipelines and the one dispatch the renderer records today, the luminance
//! histogram of auto exposure (post_fx/auto_exposure.rs).

use ash::vk;

use super::device::{vk_err, GpuError};
use super::{GraphImage, Recorder, Tracker};

/// A compute pipeline reading one sampled image (binding 0) and writing one storage buffer
/// (binding 1), with `push_bytes` of push constants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ComputePipeline {
    pub(crate) pipeline: vk::Pipeline,
    pub(crate) layout: vk::PipelineLayout,
    pub(crate) set_layout: vk::DescriptorSetLayout,
    pub(crate) push_bytes: u32,
}

impl Tracker<'_> {
    /// The compute pipeline of `spirv`'s `cs_main` over an image and a storage buffer.
    pub(crate) fn image_to_buffer_pipeline(
        &mut self,
        spirv: &[u32],
        push_bytes: u32,
    ) -> Result<ComputePipeline, GpuError> {
        let module = self.shader(spirv)?;
        let bindings = [
            vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::SAMPLED_IMAGE)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::COMPUTE),
            vk::DescriptorSetLayoutBinding::default()
                .binding(1)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::COMPUTE),
        ];
        let set_layout = self.set_layout(&bindings)?;
        let set_layouts = [set_layout];
        let ranges = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::COMPUTE,
            offset: 0,
            size: push_bytes,
        }];
        let mut info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        if push_bytes > 0 {
            info = info.push_constant_ranges(&ranges);
        }
        let layout = self.layout(&info)?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"cs_main");
        let create = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout)];
        // SAFETY: the module and layout are live objects of this tracker and match (one set of
        // the bindings above, the push range declared); the result is recorded and destroyed
        // once in Drop.
        let pipeline = unsafe {
            self.ctx
                .device
                .create_compute_pipelines(self.pipeline_cache, &create, None)
        }
        .map_err(|(_, e)| vk_err("vkCreateComputePipelines")(e))?[0];
        self.pipelines.push(pipeline);
        self.pipelines_made += 1;
        Ok(ComputePipeline {
            pipeline,
            layout,
            set_layout,
            push_bytes,
        })
    }
}

impl Recorder<'_> {
    /// Zeroes the first `bytes` of `buffer`, dispatches `p` over `groups` workgroups reading
    /// `image` (the graph has put it in SHADER_READ_ONLY for compute) and accumulating into
    /// `buffer`, and makes the buffer's contents visible to the host once the frame's fence
    /// signals.
    pub(crate) fn image_to_buffer(
        &mut self,
        p: &ComputePipeline,
        image: &GraphImage,
        buffer: vk::Buffer,
        bytes: u64,
        groups: (u32, u32),
        push: &[u8],
    ) -> Result<(), GpuError> {
        if push.len() as u32 != p.push_bytes {
            return Err(GpuError::Unsupported(format!(
                "a compute pipeline of {} push-constant bytes given {}",
                p.push_bytes,
                push.len()
            )));
        }
        let set = self.t.allocate_set(self.sets, p.set_layout)?;
        self.t.write_set(
            set,
            &[(
                0,
                super::descriptor::SetEntry::Image(
                    image.view,
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                ),
            )],
        );
        self.t.write_buffers(
            set,
            &[(1, vk::DescriptorType::STORAGE_BUFFER, buffer, bytes)],
        );
        let d = &self.t.ctx.device;
        let to_compute = [vk::BufferMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::COMPUTE_SHADER)
            .dst_access_mask(vk::AccessFlags2::SHADER_READ | vk::AccessFlags2::SHADER_WRITE)
            .buffer(buffer)
            .offset(0)
            .size(bytes)];
        let to_host = [vk::BufferMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COMPUTE_SHADER)
            .src_access_mask(vk::AccessFlags2::SHADER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)
            .buffer(buffer)
            .offset(0)
            .size(bytes)];
        // SAFETY: the buffer is this renderer's storage buffer of at least `bytes` (its slot's:
        // the frame that last used it has completed, its fence was waited); the pipeline,
        // layout and set are this tracker's and compatible; the set is fully written; the
        // barriers order the clear before the dispatch and the dispatch before host reads; no
        // rendering instance is open (the pass has no attachments).
        unsafe {
            d.cmd_fill_buffer(self.cb, buffer, 0, bytes, 0);
            d.cmd_pipeline_barrier2(
                self.cb,
                &vk::DependencyInfo::default().buffer_memory_barriers(&to_compute),
            );
            d.cmd_bind_pipeline(self.cb, vk::PipelineBindPoint::COMPUTE, p.pipeline);
            d.cmd_bind_descriptor_sets(
                self.cb,
                vk::PipelineBindPoint::COMPUTE,
                p.layout,
                0,
                &[set],
                &[],
            );
            if !push.is_empty() {
                d.cmd_push_constants(self.cb, p.layout, vk::ShaderStageFlags::COMPUTE, 0, push);
            }
            d.cmd_dispatch(self.cb, groups.0.max(1), groups.1.max(1), 1);
            d.cmd_pipeline_barrier2(
                self.cb,
                &vk::DependencyInfo::default().buffer_memory_barriers(&to_host),
            );
        }
        Ok(())
    }
}
