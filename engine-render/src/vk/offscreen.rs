//! An offscreen render with readback: the smallest complete use of the context (image,
//! pipeline with dynamic rendering, synchronization2 barriers, copy to a host buffer).

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::device::{GpuContext, GpuError};
use super::image::{full_range, whole_image_copy};
use super::pipeline::PipelineDesc;
use super::tracker::Tracker;

/// RGBA8 pixels, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbaImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

impl RgbaImage {
    /// The pixels as tightly packed RGB8 (alpha dropped): what PNG writers and FLIP take.
    pub fn rgb(&self) -> Vec<u8> {
        self.pixels
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect()
    }

    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let o = ((y * self.width + x) * 4) as usize;
        [
            self.pixels[o],
            self.pixels[o + 1],
            self.pixels[o + 2],
            self.pixels[o + 3],
        ]
    }
}

const FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// Renders `shaders/test_triangle.wgsl` over `clear` into a `width` × `height` RGBA8 image
/// and reads it back.
pub fn render_test_triangle(
    ctx: &GpuContext,
    width: u32,
    height: u32,
    clear: [f32; 4],
) -> Result<RgbaImage, GpuError> {
    let mut t = Tracker::new(ctx);
    let (image, view) = t.image(
        "offscreen colour",
        FORMAT,
        width,
        height,
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        vk::ImageAspectFlags::COLOR,
    )?;
    let range = full_range(vk::ImageAspectFlags::COLOR);
    let size = (width * height * 4) as u64;
    let (buffer, memory) = t.buffer(
        "readback",
        size,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )?;

    let compiled = crate::material::shader::compile(
        "shaders/test_triangle.wgsl",
        include_str!("../../../shaders/test_triangle.wgsl"),
    )?;
    let module = t.shader(&compiled.spirv)?;
    let layout = t.layout(&vk::PipelineLayoutCreateInfo::default())?;
    let pipeline = t.simple_pipeline(&PipelineDesc {
        bindings: &[],
        attributes: &[],
        ..PipelineDesc::new(module, layout, FORMAT, None)
    })?;
    let to_attachment = [vk::ImageMemoryBarrier2::default()
        .dst_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
        .dst_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
        .old_layout(vk::ImageLayout::UNDEFINED)
        .new_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .image(image)
        .subresource_range(range)];
    let to_transfer = [vk::ImageMemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
        .src_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags2::COPY)
        .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)
        .old_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
        .image(image)
        .subresource_range(range)];
    let to_host = [vk::MemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::COPY)
        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags2::HOST)
        .dst_access_mask(vk::AccessFlags2::HOST_READ)];
    let attachments = [vk::RenderingAttachmentInfo::default()
        .image_view(view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue { float32: clear },
        })];
    let area = vk::Rect2D {
        offset: vk::Offset2D { x: 0, y: 0 },
        extent: vk::Extent2D { width, height },
    };
    let rendering_info = vk::RenderingInfo::default()
        .render_area(area)
        .layer_count(1)
        .color_attachments(&attachments);
    let copy = [whole_image_copy(width, height)];
    t.run_once(|d, cb| {
        // SAFETY: the command buffer is fresh and recorded once on this thread; every handle used
        // is live and owned by `t`; barriers order attachment writes before the copy and the copy
        // before the host read.
        unsafe {
            d.cmd_pipeline_barrier2(
                cb,
                &vk::DependencyInfo::default().image_memory_barriers(&to_attachment),
            );
            d.cmd_begin_rendering(cb, &rendering_info);
            d.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline);
            d.cmd_set_viewport(
                cb,
                0,
                &[vk::Viewport {
                    x: 0.0,
                    y: 0.0,
                    width: width as f32,
                    height: height as f32,
                    min_depth: 0.0,
                    max_depth: 1.0,
                }],
            );
            d.cmd_set_scissor(cb, 0, &[area]);
            d.cmd_draw(cb, 3, 1, 0, 0);
            d.cmd_end_rendering(cb);
            d.cmd_pipeline_barrier2(
                cb,
                &vk::DependencyInfo::default().image_memory_barriers(&to_transfer),
            );
            d.cmd_copy_image_to_buffer(
                cb,
                image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer,
                &copy,
            );
            d.cmd_pipeline_barrier2(cb, &vk::DependencyInfo::default().memory_barriers(&to_host));
        }
    })?;
    let mapped = t.mapped(memory)?;
    Ok(RgbaImage {
        width,
        height,
        pixels: mapped[..size as usize].to_vec(),
    })
}
