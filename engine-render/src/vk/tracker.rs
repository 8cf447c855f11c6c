//! Ownership of the Vulkan objects one piece of work creates: everything made through a
//! `Tracker` is destroyed exactly once, children before parents, when it drops — on success
//! and on every error path alike.

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::device::{vk_err, GpuContext, GpuError};

pub(crate) struct Tracker<'a> {
    pub ctx: &'a GpuContext,
    pub(super) images: Vec<vk::Image>,
    pub(super) views: Vec<vk::ImageView>,
    pub(super) buffers: Vec<vk::Buffer>,
    pub(super) memory: Vec<Option<Allocation>>,
    /// Which allocation each image and buffer is bound to (for releases).
    pub(super) bound: std::collections::HashMap<u64, usize>,
    pub(super) modules: Vec<vk::ShaderModule>,
    pub(super) layouts: Vec<vk::PipelineLayout>,
    pub(super) pipelines: Vec<vk::Pipeline>,
    pub(super) fences: Vec<vk::Fence>,
    pub(super) command_buffers: Vec<vk::CommandBuffer>,
    pub(super) set_layouts: Vec<vk::DescriptorSetLayout>,
    pub(super) pools: Vec<vk::DescriptorPool>,
    /// Bytes of device memory allocated for images (render targets so far) and buffers.
    pub image_bytes: u64,
    pub buffer_bytes: u64,
    pub texture_bytes: u64,
    pub(super) samplers: Vec<vk::Sampler>,
    pub(super) query_pools: Vec<vk::QueryPool>,
    pub(super) timestamp_period: f64,
    /// The pipeline cache pipelines are created through (null: none).
    pub pipeline_cache: vk::PipelineCache,
    /// Pipelines created through this tracker on its own thread so far (adopted ones from
    /// the background compiler not counted).
    pub pipelines_made: u64,
}

impl<'a> Tracker<'a> {
    pub fn new(ctx: &'a GpuContext) -> Self {
        Tracker {
            ctx,
            images: Vec::new(),
            views: Vec::new(),
            buffers: Vec::new(),
            memory: Vec::new(),
            bound: Default::default(),
            modules: Vec::new(),
            layouts: Vec::new(),
            pipelines: Vec::new(),
            fences: Vec::new(),
            command_buffers: Vec::new(),
            set_layouts: Vec::new(),
            pools: Vec::new(),
            image_bytes: 0,
            buffer_bytes: 0,
            texture_bytes: 0,
            samplers: Vec::new(),
            query_pools: Vec::new(),
            timestamp_period: 1.0,
            pipeline_cache: vk::PipelineCache::null(),
            pipelines_made: 0,
        }
    }

    pub(super) fn allocate(
        &mut self,
        name: &str,
        requirements: vk::MemoryRequirements,
        location: MemoryLocation,
        linear: bool,
    ) -> Result<usize, GpuError> {
        let mem = self
            .ctx
            .allocator
            .lock()
            .map_err(|_| GpuError::Memory("allocator lock poisoned".into()))?
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location,
                linear,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|e| GpuError::Memory(format!("{name}: {e}")))?;
        self.memory.push(Some(mem));
        Ok(self.memory.len() - 1)
    }

    pub fn sampler(&mut self, info: &vk::SamplerCreateInfo<'_>) -> Result<vk::Sampler, GpuError> {
        // SAFETY: a plain create info; destroyed once in Drop.
        let smp = unsafe { self.ctx.device.create_sampler(info, None) }
            .map_err(vk_err("vkCreateSampler"))?;
        self.samplers.push(smp);
        Ok(smp)
    }

    /// Size in bytes of the allocation bound to `handle` (an image or buffer of this tracker).
    pub(super) fn bound_size(&self, handle: u64) -> u64 {
        self.bound
            .get(&handle)
            .and_then(|m| self.memory[*m].as_ref())
            .map_or(0, |m| m.size())
    }

    /// Destroys a sampler of this tracker. The caller guarantees no pending GPU use.
    pub fn release_sampler(&mut self, sampler: vk::Sampler) {
        let Some(pos) = self.samplers.iter().position(|s| *s == sampler) else {
            return;
        };
        self.samplers.swap_remove(pos);
        // SAFETY: created by this tracker and removed from its list, so destroyed once.
        unsafe { self.ctx.device.destroy_sampler(sampler, None) };
    }

    /// The memory index of a buffer made by [`Self::buffer`] (for [`Self::mapped`]).
    pub fn memory_of(&self, buffer: vk::Buffer) -> Option<usize> {
        self.bound.get(&ash::vk::Handle::as_raw(buffer)).copied()
    }

    pub(super) fn free_bound(&mut self, handle: u64) {
        if let Some(m) = self.bound.remove(&handle) {
            if let Some(mem) = self.memory[m].take() {
                if let Ok(mut a) = self.ctx.allocator.lock() {
                    let _ = a.free(mem);
                }
            }
        }
    }
}

impl Drop for Tracker<'_> {
    fn drop(&mut self) {
        let d = &self.ctx.device;
        // SAFETY: every handle was created from this device by this tracker and is destroyed
        // here once; waiting for idle first guarantees the GPU no longer uses any of them;
        // objects go before the memory bound to them.
        unsafe {
            let _ = d.device_wait_idle();
            for f in self.fences.drain(..) {
                d.destroy_fence(f, None);
            }
            if !self.command_buffers.is_empty() {
                d.free_command_buffers(self.ctx.command_pool, &self.command_buffers);
            }
            for p in self.pipelines.drain(..) {
                d.destroy_pipeline(p, None);
            }
            for l in self.layouts.drain(..) {
                d.destroy_pipeline_layout(l, None);
            }
            if self.pipeline_cache != vk::PipelineCache::null() {
                d.destroy_pipeline_cache(self.pipeline_cache, None);
            }
            for p in self.pools.drain(..) {
                d.destroy_descriptor_pool(p, None);
            }
            for l in self.set_layouts.drain(..) {
                d.destroy_descriptor_set_layout(l, None);
            }
            for m in self.modules.drain(..) {
                d.destroy_shader_module(m, None);
            }
            for q in self.query_pools.drain(..) {
                d.destroy_query_pool(q, None);
            }
            for smp in self.samplers.drain(..) {
                d.destroy_sampler(smp, None);
            }
            for v in self.views.drain(..) {
                d.destroy_image_view(v, None);
            }
            for i in self.images.drain(..) {
                d.destroy_image(i, None);
            }
            for b in self.buffers.drain(..) {
                d.destroy_buffer(b, None);
            }
        }
        if let Ok(mut a) = self.ctx.allocator.lock() {
            for m in self.memory.drain(..).flatten() {
                let _ = a.free(m);
            }
        }
    }
}
