//! The frame's point and spot lights on the GPU: set 2 of the variants lit by them — one
//! host-visible storage buffer and descriptor set per frame slot, made the first time a frame
//! draws an object such a light reaches. A renderer whose frames never do has none of it.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::view::FRAMES_IN_FLIGHT;
use crate::lighting::punctual::LightData;
use crate::vk::{GpuError, Tracker};

const LIGHT_BYTES: u64 = std::mem::size_of::<LightData>() as u64;

/// (The descriptor pool and buffers belong to the renderer's tracker, which frees them.)
pub(crate) struct LightsGpu {
    /// Per slot: buffer, capacity in lights, set.
    slots: Vec<(vk::Buffer, usize, vk::DescriptorSet)>,
}

impl LightsGpu {
    pub fn new(t: &mut Tracker<'_>, set_layout: vk::DescriptorSetLayout) -> Result<Self, GpuError> {
        let pool = t.descriptor_pool(
            FRAMES_IN_FLIGHT as u32,
            &[vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: FRAMES_IN_FLIGHT as u32,
            }],
        )?;
        let mut slots = Vec::with_capacity(FRAMES_IN_FLIGHT);
        for _ in 0..FRAMES_IN_FLIGHT {
            let set = t.allocate_set(pool, set_layout)?;
            let buffer = Self::buffer(t, set, 16)?;
            slots.push((buffer, 16, set));
        }
        Ok(LightsGpu { slots })
    }

    fn buffer(
        t: &mut Tracker<'_>,
        set: vk::DescriptorSet,
        capacity: usize,
    ) -> Result<vk::Buffer, GpuError> {
        let (b, _) = t.buffer(
            "point and spot lights",
            LIGHT_BYTES * capacity as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        t.write_buffers(
            set,
            &[(0, vk::DescriptorType::STORAGE_BUFFER, b, vk::WHOLE_SIZE)],
        );
        Ok(b)
    }

    /// Writes `lights` for frame slot `slot` (whose previous frame has completed: its fence
    /// was waited) and returns the slot's set.
    pub fn write(
        &mut self,
        t: &mut Tracker<'_>,
        slot: usize,
        lights: &[LightData],
    ) -> Result<vk::DescriptorSet, GpuError> {
        let (buffer, capacity, set) = self.slots[slot];
        let buffer = if lights.len() > capacity {
            t.release_buffer(buffer);
            let capacity = lights.len().next_power_of_two();
            let b = Self::buffer(t, set, capacity)?;
            self.slots[slot] = (b, capacity, set);
            b
        } else {
            buffer
        };
        super::slots::write(t, buffer, 0, bytemuck::cast_slice(lights))?;
        Ok(set)
    }
}
