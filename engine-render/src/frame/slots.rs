//! Per-frame-in-flight resources: command buffer, fence, frame constants and set 0, timestamp
//! queries, the pool of pass-local descriptor sets, the gizmo vertex buffer; and the per-draw
//! ring shared by the slots (one region each).

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::view::{DrawData, FrameData, FRAMES_IN_FLIGHT};
use crate::vk::{GpuError, Tracker};

pub(crate) const DRAW_BYTES: u64 = std::mem::size_of::<DrawData>() as u64;
pub(crate) const FRAME_UBO_BYTES: u64 = std::mem::size_of::<FrameData>() as u64;
/// Timestamps a frame can write (one before the passes, one after each).
pub(crate) const MAX_QUERIES: u32 = 32;
/// Pass-local descriptor sets a frame can allocate (full-screen inputs).
const TRANSIENT_SETS: u32 = 64;

pub(crate) struct Slot {
    pub cb: vk::CommandBuffer,
    pub fence: vk::Fence,
    pub frame_ubo: vk::Buffer,
    pub timestamps: Option<vk::QueryPool>,
    /// Pass-local sets, reset when this slot's fence has been waited.
    pub transient: vk::DescriptorPool,
    /// The gizmo vertex buffer and its capacity in bytes.
    pub gizmos: Option<(vk::Buffer, u64)>,
}

/// The timestamps a slot's last frame wrote: the first, one after each kept pass, the last
/// scene pass's, the end of the frame.
#[derive(Debug, Clone, Default)]
pub(crate) struct Queries {
    pub start: Option<u32>,
    pub passes: Vec<(&'static str, Option<u32>)>,
    pub scene_end: Option<u32>,
    pub end: Option<u32>,
    pub count: u32,
}

pub(crate) struct Slots {
    pub slots: Vec<Slot>,
    /// Per slot, the timestamps of its last frame.
    pub last_queries: Vec<Option<Queries>>,
    pub ring: vk::Buffer,
    /// Draw records per slot.
    pub capacity: u32,
    pub next: usize,
}

impl Slots {
    pub fn new(t: &mut Tracker<'_>) -> Result<Slots, GpuError> {
        let mut slots = Vec::with_capacity(FRAMES_IN_FLIGHT);
        for _ in 0..FRAMES_IN_FLIGHT {
            let cb = t.command_buffer()?;
            let fence = t.signalled_fence()?;
            let (frame_ubo, _) = t.buffer(
                "frame constants",
                FRAME_UBO_BYTES,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                MemoryLocation::CpuToGpu,
            )?;
            let timestamps = t.timestamp_pool(MAX_QUERIES)?;
            let transient = t.descriptor_pool(
                TRANSIENT_SETS,
                &[
                    vk::DescriptorPoolSize {
                        ty: vk::DescriptorType::SAMPLED_IMAGE,
                        descriptor_count: 4 * TRANSIENT_SETS,
                    },
                    vk::DescriptorPoolSize {
                        ty: vk::DescriptorType::SAMPLER,
                        descriptor_count: TRANSIENT_SETS,
                    },
                    // The luminance histogram's buffer.
                    vk::DescriptorPoolSize {
                        ty: vk::DescriptorType::STORAGE_BUFFER,
                        descriptor_count: 2,
                    },
                    // Post effects' uniform buffers (fog volumes).
                    vk::DescriptorPoolSize {
                        ty: vk::DescriptorType::UNIFORM_BUFFER,
                        descriptor_count: 8,
                    },
                ],
            )?;
            slots.push(Slot {
                cb,
                fence,
                frame_ubo,
                timestamps,
                transient,
                gizmos: None,
            });
        }
        let mut s = Slots {
            slots,
            last_queries: vec![None; FRAMES_IN_FLIGHT],
            ring: vk::Buffer::null(),
            capacity: 0,
            next: 0,
        };
        s.grow(t, 64)?;
        Ok(s)
    }

    /// (Re)creates the ring with room for `capacity` draws per slot (the caller rewrites the
    /// sets that bind it). Waits for the GPU first (the old ring may be in use).
    pub fn grow(&mut self, t: &mut Tracker<'_>, capacity: u32) -> Result<(), GpuError> {
        t.ctx.wait_idle()?;
        if self.ring != vk::Buffer::null() {
            t.release_buffer(self.ring);
        }
        let (ring, _) = t.buffer(
            "per-draw ring",
            DRAW_BYTES * capacity as u64 * FRAMES_IN_FLIGHT as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        self.ring = ring;
        self.capacity = capacity;
        Ok(())
    }

    /// Points the set 0 of frame slot `i` (one per slot: `sets[i]`) at its frame constants,
    /// the ring and `materials`. The sets are not in use (fresh, or the device is idle).
    pub fn write_set0(&self, t: &Tracker<'_>, sets: &[vk::DescriptorSet], materials: vk::Buffer) {
        for (slot, set) in self.slots.iter().zip(sets) {
            t.write_buffers(
                *set,
                &[
                    (
                        0,
                        vk::DescriptorType::UNIFORM_BUFFER,
                        slot.frame_ubo,
                        FRAME_UBO_BYTES,
                    ),
                    (
                        1,
                        vk::DescriptorType::STORAGE_BUFFER,
                        self.ring,
                        vk::WHOLE_SIZE,
                    ),
                    (
                        2,
                        vk::DescriptorType::STORAGE_BUFFER,
                        materials,
                        vk::WHOLE_SIZE,
                    ),
                    (
                        3,
                        vk::DescriptorType::STORAGE_BUFFER,
                        self.ring,
                        vk::WHOLE_SIZE,
                    ),
                ],
            );
        }
    }

    /// Writes this slot's gizmo vertices (`bytes`); returns the buffer.
    pub fn write_gizmos(
        &mut self,
        t: &mut Tracker<'_>,
        slot: usize,
        bytes: &[u8],
    ) -> Result<vk::Buffer, GpuError> {
        let need = bytes.len() as u64;
        let buffer = match self.slots[slot].gizmos {
            Some((b, cap)) if cap >= need => b,
            old => {
                // This slot's previous frame has completed (its fence was waited).
                if let Some((b, _)) = old {
                    t.release_buffer(b);
                }
                let cap = need.next_power_of_two().max(4096);
                let (b, _) = t.buffer(
                    "gizmo vertices",
                    cap,
                    vk::BufferUsageFlags::VERTEX_BUFFER,
                    MemoryLocation::CpuToGpu,
                )?;
                self.slots[slot].gizmos = Some((b, cap));
                b
            }
        };
        write(t, buffer, 0, bytes)?;
        Ok(buffer)
    }
}

/// Copies `bytes` into a host-visible buffer at `offset`.
pub(crate) fn write(
    t: &mut Tracker<'_>,
    buffer: vk::Buffer,
    offset: usize,
    bytes: &[u8],
) -> Result<(), GpuError> {
    let mem = t
        .memory_of(buffer)
        .ok_or_else(|| GpuError::Memory("a host-visible buffer was lost".into()))?;
    t.mapped(mem)?[offset..offset + bytes.len()].copy_from_slice(bytes);
    Ok(())
}
