//! The frame's point and spot lights on the GPU: set 2 of the variants lit by them — per frame
//! slot, one host-visible storage buffer of lights (binding 0), one of the tile grid listing the
//! lights that can reach each screen tile (binding 1, `lighting/tiles.rs`), and their descriptor
//! set; made the first time a frame draws an object such a light reaches. A renderer whose
//! frames never do has none of it. (The pool and buffers belong to the renderer's tracker, which
//! frees them.)

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::view::FRAMES_IN_FLIGHT;
use crate::lighting::punctual::LightData;
use crate::vk::{GpuError, Tracker};

/// One growable host-visible storage buffer bound at `binding` of a slot's set.
#[derive(Clone, Copy)]
struct Region {
    buffer: vk::Buffer,
    bytes: u64,
}

pub(crate) struct LightsGpu {
    /// Per slot: lights, tiles, set.
    slots: Vec<(Region, Region, vk::DescriptorSet)>,
}

fn region(
    t: &mut Tracker<'_>,
    set: vk::DescriptorSet,
    binding: u32,
    bytes: u64,
    name: &str,
) -> Result<Region, GpuError> {
    let (buffer, _) = t.buffer(
        name,
        bytes,
        vk::BufferUsageFlags::STORAGE_BUFFER,
        MemoryLocation::CpuToGpu,
    )?;
    t.write_buffers(
        set,
        &[(
            binding,
            vk::DescriptorType::STORAGE_BUFFER,
            buffer,
            vk::WHOLE_SIZE,
        )],
    );
    Ok(Region { buffer, bytes })
}

/// Writes `bytes` at the start of `r`, remade bigger first if they do not fit.
fn fill(
    t: &mut Tracker<'_>,
    r: &mut Region,
    set: vk::DescriptorSet,
    binding: u32,
    bytes: &[u8],
    name: &str,
) -> Result<(), GpuError> {
    if bytes.len() as u64 > r.bytes {
        t.release_buffer(r.buffer);
        *r = region(
            t,
            set,
            binding,
            (bytes.len() as u64).next_power_of_two(),
            name,
        )?;
    }
    super::slots::write(t, r.buffer, 0, bytes)
}

impl LightsGpu {
    pub fn new(t: &mut Tracker<'_>, set_layout: vk::DescriptorSetLayout) -> Result<Self, GpuError> {
        let pool = t.descriptor_pool(
            FRAMES_IN_FLIGHT as u32,
            &[vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: 2 * FRAMES_IN_FLIGHT as u32,
            }],
        )?;
        let mut slots = Vec::with_capacity(FRAMES_IN_FLIGHT);
        for _ in 0..FRAMES_IN_FLIGHT {
            let set = t.allocate_set(pool, set_layout)?;
            let lights = region(t, set, 0, 1024, "point and spot lights")?;
            let tiles = region(t, set, 1, 4096, "light tiles")?;
            slots.push((lights, tiles, set));
        }
        Ok(LightsGpu { slots })
    }

    /// Writes `lights` and the tile grid `tiles` for frame slot `slot` (whose previous frame
    /// has completed: its fence was waited) and returns the slot's set.
    pub fn write(
        &mut self,
        t: &mut Tracker<'_>,
        slot: usize,
        lights: &[LightData],
        tiles: &[u32],
    ) -> Result<vk::DescriptorSet, GpuError> {
        let (mut l, mut g, set) = self.slots[slot];
        fill(
            t,
            &mut l,
            set,
            0,
            bytemuck::cast_slice(lights),
            "point and spot lights",
        )?;
        fill(
            t,
            &mut g,
            set,
            1,
            bytemuck::cast_slice(tiles),
            "light tiles",
        )?;
        self.slots[slot] = (l, g, set);
        Ok(set)
    }
}
