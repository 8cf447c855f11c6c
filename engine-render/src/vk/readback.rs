//! Offscreen output: the sRGB output image frames are drawn into when there is no window, the
//! buffers its pixels (and on request the HDR target's) are copied into, and their decoding
//! (through the format table in `conv`).

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::device::GpuError;
use super::image::GraphImage;
use super::offscreen::RgbaImage;
use super::tracker::Tracker;
use crate::profile::HdrFormat;

/// The offscreen output's format.
pub(crate) const OUTPUT: vk::Format = vk::Format::R8G8B8A8_SRGB;

pub(crate) struct Readback {
    pub output: GraphImage,
    pub buffer: vk::Buffer,
    /// Only once a frame asks for the HDR pixels.
    pub hdr: Option<vk::Buffer>,
}

impl Readback {
    pub fn new(t: &mut Tracker<'_>, width: u32, height: u32) -> Result<Readback, GpuError> {
        let (image, view) = t.image(
            "output",
            OUTPUT,
            width,
            height,
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            vk::ImageAspectFlags::COLOR,
        )?;
        let (buffer, _) = t.buffer(
            "output readback",
            width as u64 * height as u64 * 4,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        Ok(Readback {
            output: GraphImage::new(image, view, OUTPUT, (width, height)),
            buffer,
            hdr: None,
        })
    }

    pub fn extent(&self) -> (u32, u32) {
        self.output.extent
    }

    /// The HDR readback buffer, made on first request.
    pub fn hdr_buffer(
        &mut self,
        t: &mut Tracker<'_>,
        format: HdrFormat,
    ) -> Result<vk::Buffer, GpuError> {
        if let Some(b) = self.hdr {
            return Ok(b);
        }
        let (w, h) = self.extent();
        let (b, _) = t.buffer(
            "hdr readback",
            w as u64 * h as u64 * format.bytes_per_pixel(),
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        self.hdr = Some(b);
        Ok(b)
    }

    /// Frees everything (the device is idle: the caller waited).
    pub fn release(self, t: &mut Tracker<'_>) {
        t.release_image(self.output.image, self.output.view, false);
        t.release_buffer(self.buffer);
        if let Some(b) = self.hdr {
            t.release_buffer(b);
        }
    }

    /// The output's pixels and, with `hdr`, the HDR target's decoded (the frame's fence was
    /// waited).
    pub fn read(
        &self,
        t: &mut Tracker<'_>,
        hdr: Option<HdrFormat>,
    ) -> Result<(RgbaImage, Vec<[f32; 4]>), GpuError> {
        let (width, height) = self.extent();
        let pixels = (width * height) as usize;
        let lost = || GpuError::Memory("a readback buffer was lost".into());
        let mem = t.memory_of(self.buffer).ok_or_else(lost)?;
        let ldr = RgbaImage {
            width,
            height,
            pixels: t.mapped(mem)?[..pixels * 4].to_vec(),
        };
        let decoded = match (hdr, self.hdr) {
            (Some(f), Some(b)) => {
                let mem = t.memory_of(b).ok_or_else(lost)?;
                super::conv::decode_hdr(f, t.mapped(mem)?, pixels)
            }
            _ => Vec::new(),
        };
        Ok((ldr, decoded))
    }
}
