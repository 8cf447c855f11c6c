//! Descriptor sets: layouts, pools, allocation and the writes the renderer makes, plus the
//! per-frame-slot pool of pass-local sets (reset when the slot's fence has been waited).

use ash::vk;

use super::device::{vk_err, GpuError};
use super::tracker::Tracker;

impl Tracker<'_> {
    pub fn set_layout(
        &mut self,
        bindings: &[vk::DescriptorSetLayoutBinding<'_>],
    ) -> Result<vk::DescriptorSetLayout, GpuError> {
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(bindings);
        // SAFETY: `bindings` lives for the call; destroyed once in Drop.
        let l = unsafe { self.ctx.device.create_descriptor_set_layout(&info, None) }
            .map_err(vk_err("vkCreateDescriptorSetLayout"))?;
        self.set_layouts.push(l);
        Ok(l)
    }

    /// A descriptor pool for `max_sets` sets drawing on `sizes` (destroyed in Drop with its
    /// sets).
    pub fn descriptor_pool(
        &mut self,
        max_sets: u32,
        sizes: &[vk::DescriptorPoolSize],
    ) -> Result<vk::DescriptorPool, GpuError> {
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(max_sets.max(1))
            .pool_sizes(sizes);
        // SAFETY: `sizes` lives for the call; destroyed once in Drop.
        let pool = unsafe { self.ctx.device.create_descriptor_pool(&info, None) }
            .map_err(vk_err("vkCreateDescriptorPool"))?;
        self.pools.push(pool);
        Ok(pool)
    }

    /// One set of `layout` from `pool` (a pool of this tracker sized for it).
    pub fn allocate_set(
        &self,
        pool: vk::DescriptorPool,
        layout: vk::DescriptorSetLayout,
    ) -> Result<vk::DescriptorSet, GpuError> {
        let layouts = [layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        // SAFETY: the pool and layout are live objects of this device.
        Ok(unsafe { self.ctx.device.allocate_descriptor_sets(&alloc) }
            .map_err(vk_err("vkAllocateDescriptorSets"))?[0])
    }

    /// Writes `image` views (with their layout) and samplers into bindings of `set`: each entry
    /// is (binding, view or sampler).
    pub fn write_set(&self, set: vk::DescriptorSet, entries: &[(u32, SetEntry)]) {
        let infos: Vec<([vk::DescriptorImageInfo; 1], vk::DescriptorType)> = entries
            .iter()
            .map(|(_, e)| match *e {
                SetEntry::Image(view, layout) => (
                    [vk::DescriptorImageInfo::default()
                        .image_view(view)
                        .image_layout(layout)],
                    vk::DescriptorType::SAMPLED_IMAGE,
                ),
                SetEntry::Sampler(s) => (
                    [vk::DescriptorImageInfo::default().sampler(s)],
                    vk::DescriptorType::SAMPLER,
                ),
            })
            .collect();
        let writes: Vec<_> = entries
            .iter()
            .zip(&infos)
            .map(|((binding, _), (info, ty))| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(*binding)
                    .descriptor_type(*ty)
                    .image_info(info)
            })
            .collect();
        // SAFETY: the callers write sets that no pending command buffer uses (made for this
        // frame from a pool reset after its fence, or written while the device is idle); the
        // views and samplers are live objects of this device.
        unsafe { self.ctx.device.update_descriptor_sets(&writes, &[]) };
    }

    /// Writes buffers into bindings of `set` (same conditions as [`Self::write_set`]).
    pub fn write_buffers(
        &self,
        set: vk::DescriptorSet,
        entries: &[(u32, vk::DescriptorType, vk::Buffer, u64)],
    ) {
        let infos: Vec<[vk::DescriptorBufferInfo; 1]> = entries
            .iter()
            .map(|&(_, _, buffer, range)| {
                [vk::DescriptorBufferInfo {
                    buffer,
                    offset: 0,
                    range,
                }]
            })
            .collect();
        let writes: Vec<_> = entries
            .iter()
            .zip(&infos)
            .map(|(&(binding, ty, _, _), info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(binding)
                    .descriptor_type(ty)
                    .buffer_info(info)
            })
            .collect();
        // SAFETY: as for write_set.
        unsafe { self.ctx.device.update_descriptor_sets(&writes, &[]) };
    }

    /// Destroys a pool of this tracker and its sets. The caller guarantees no pending command
    /// buffer uses them.
    pub fn release_pool(&mut self, pool: vk::DescriptorPool) {
        let Some(pos) = self.pools.iter().position(|p| *p == pool) else {
            return;
        };
        self.pools.swap_remove(pos);
        // SAFETY: created by this tracker and removed from its list, so destroyed once; no
        // pending use (caller's guarantee).
        unsafe { self.ctx.device.destroy_descriptor_pool(pool, None) };
    }

    /// Returns every set of `pool` to it. The caller guarantees no pending command buffer uses
    /// them (the frame slot's fence was waited).
    pub fn reset_pool(&self, pool: vk::DescriptorPool) -> Result<(), GpuError> {
        // SAFETY: the pool belongs to this device; its sets are unused (caller's guarantee).
        unsafe {
            self.ctx
                .device
                .reset_descriptor_pool(pool, vk::DescriptorPoolResetFlags::empty())
        }
        .map_err(vk_err("vkResetDescriptorPool"))
    }
}

/// One binding's content for [`Tracker::write_set`].
#[derive(Debug, Clone, Copy)]
pub(crate) enum SetEntry {
    Image(vk::ImageView, vk::ImageLayout),
    Sampler(vk::Sampler),
}

/// Sampled images at bindings `0..images` and one sampler after them, read by fragment
/// shaders (the layout of pass-local sets of full-screen passes and of material textures).
pub(crate) fn sampled_bindings(
    images: u32,
    sampler: bool,
) -> Vec<vk::DescriptorSetLayoutBinding<'static>> {
    let mut out: Vec<_> = (0..images)
        .map(|i| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(i)
                .descriptor_type(vk::DescriptorType::SAMPLED_IMAGE)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT)
        })
        .collect();
    if sampler {
        out.push(
            vk::DescriptorSetLayoutBinding::default()
                .binding(images)
                .descriptor_type(vk::DescriptorType::SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT),
        );
    }
    out
}

/// A sampled image at `binding` and its sampler at `binding + 1`, read by fragment shaders.
pub(crate) fn texture_bindings(binding: u32) -> [vk::DescriptorSetLayoutBinding<'static>; 2] {
    [
        vk::DescriptorSetLayoutBinding::default()
            .binding(binding)
            .descriptor_type(vk::DescriptorType::SAMPLED_IMAGE)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT),
        vk::DescriptorSetLayoutBinding::default()
            .binding(binding + 1)
            .descriptor_type(vk::DescriptorType::SAMPLER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT),
    ]
}
