//! Device memory: buffers with their own allocation (gpu-allocator), host mappings, releases,
//! and the report of what is in use by category.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::device::{vk_err, GpuError};
use super::tracker::Tracker;

/// Device memory in use, by category.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MemoryReport {
    pub render_targets: u64,
    pub buffers: u64,
    pub textures: u64,
}

impl Tracker<'_> {
    /// Device memory in use by category.
    pub fn memory_report(&self) -> MemoryReport {
        MemoryReport {
            render_targets: self.image_bytes,
            buffers: self.buffer_bytes,
            textures: self.texture_bytes,
        }
    }

    /// A buffer with its own memory; returns the buffer and its memory's index (for
    /// [`Self::mapped`]).
    pub fn buffer(
        &mut self,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<(vk::Buffer, usize), GpuError> {
        let d = &self.ctx.device;
        let info = vk::BufferCreateInfo::default()
            .size(size.max(4))
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: a valid create info; recorded and destroyed once in Drop.
        let buffer = unsafe { d.create_buffer(&info, None) }.map_err(vk_err("vkCreateBuffer"))?;
        self.buffers.push(buffer);
        // SAFETY: a live buffer.
        let req = unsafe { d.get_buffer_memory_requirements(buffer) };
        let m = self.allocate(name, req, location, true)?;
        let mem = self.memory[m].as_ref().expect("just allocated");
        self.buffer_bytes += mem.size();
        self.bound.insert(ash::vk::Handle::as_raw(buffer), m);
        // SAFETY: as for images.
        unsafe { d.bind_buffer_memory(buffer, mem.memory(), mem.offset()) }
            .map_err(vk_err("vkBindBufferMemory"))?;
        Ok((buffer, m))
    }

    /// The host mapping of a host-visible allocation.
    pub fn mapped(&mut self, memory: usize) -> Result<&mut [u8], GpuError> {
        self.memory[memory]
            .as_mut()
            .and_then(|m| m.mapped_slice_mut())
            .ok_or_else(|| GpuError::Memory("allocation is not host-visible".into()))
    }

    /// Destroys a buffer of this tracker now and frees its memory. The caller guarantees the
    /// GPU no longer uses it (its submissions have completed).
    pub fn release_buffer(&mut self, buffer: vk::Buffer) {
        let raw = ash::vk::Handle::as_raw(buffer);
        let Some(pos) = self.buffers.iter().position(|b| *b == buffer) else {
            return;
        };
        self.buffers.swap_remove(pos);
        self.buffer_bytes = self.buffer_bytes.saturating_sub(self.bound_size(raw));
        // SAFETY: created by this tracker, removed from its list so it is destroyed once; the
        // caller guarantees no pending GPU use.
        unsafe { self.ctx.device.destroy_buffer(buffer, None) };
        self.free_bound(raw);
    }
}
