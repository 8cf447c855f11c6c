//! Images: creation and release, the physical images of the frame graph, and texture upload: an RGBA8 image through a staging buffer into a sampled image, downsized to
//! the profile's limit on the CPU and mipmapped with linear blits on the GPU.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::device::{vk_err, GpuError};
use super::tracker::Tracker;

/// A texture ready to bind: its view and sampler (owned by the tracker that made them).
#[derive(Debug, Clone, Copy)]
pub(crate) struct GpuTexture {
    pub image: vk::Image,
    pub view: vk::ImageView,
    pub sampler: vk::Sampler,
}

/// Halves an RGBA8 image (2×2 box filter; an odd last row or column is repeated).
pub(crate) fn halve(w: u32, h: u32, px: &[u8]) -> (u32, u32, Vec<u8>) {
    let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
    let mut out = vec![0u8; (nw * nh * 4) as usize];
    for y in 0..nh {
        for x in 0..nw {
            for c in 0..4 {
                let mut sum = 0u32;
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let sx = (2 * x + dx).min(w - 1);
                    let sy = (2 * y + dy).min(h - 1);
                    sum += px[((sy * w + sx) * 4 + c) as usize] as u32;
                }
                out[((y * nw + x) * 4 + c) as usize] = ((sum + 2) / 4) as u8;
            }
        }
    }
    (nw, nh, out)
}

/// Uploads a linear HDR image (an equirectangular sky) as RGBA16F, one level, sampled
/// linearly, repeating around (U) and clamped at the poles (V).
pub(crate) fn upload_hdr(
    t: &mut Tracker<'_>,
    image: &engine_core::image::HdrImage,
    max_size: u32,
) -> Result<GpuTexture, GpuError> {
    upload_hdr_as(t, "sky", image, max_size, vk::SamplerAddressMode::REPEAT)
}

/// [`upload_hdr`] under `name`, with `wrap_u` across U (a lightmap atlas: clamped both ways).
pub(crate) fn upload_hdr_as(
    t: &mut Tracker<'_>,
    name: &str,
    image: &engine_core::image::HdrImage,
    max_size: u32,
    wrap_u: vk::SamplerAddressMode,
) -> Result<GpuTexture, GpuError> {
    let (mut w, mut h) = (image.width, image.height);
    if w == 0 || h == 0 || image.pixels.len() != (w as usize) * (h as usize) {
        return Err(GpuError::Memory(format!(
            "an HDR image of {w}x{h} with {} pixels",
            image.pixels.len()
        )));
    }
    // Down to the profile's texture limit by 2x2 averaging (a panorama can be 8k wide).
    let mut pixels = std::borrow::Cow::Borrowed(&image.pixels);
    while w > max_size.max(1) || h > max_size.max(1) {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let src = &pixels;
        let mut out = Vec::with_capacity((nw * nh) as usize);
        for y in 0..nh {
            for x in 0..nw {
                let mut sum = [0f32; 4];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let sx = (2 * x + dx).min(w - 1);
                    let sy = (2 * y + dy).min(h - 1);
                    let p = src[(sy * w + sx) as usize];
                    for c in 0..4 {
                        sum[c] += if p[c].is_finite() { p[c] } else { 0.0 };
                    }
                }
                out.push(sum.map(|v| v * 0.25));
            }
        }
        pixels = std::borrow::Cow::Owned(out);
        (w, h) = (nw, nh);
    }
    let format = vk::Format::R16G16B16A16_SFLOAT;
    let (img, view) = t.image_mips(
        name,
        format,
        w,
        h,
        1,
        vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED,
        vk::ImageAspectFlags::COLOR,
        true,
    )?;
    // Non-finite or negative radiance would poison filtering: clamp to [0, f16 max].
    let bytes: Vec<u8> = pixels
        .iter()
        .flat_map(|p| p.iter())
        .flat_map(|v| {
            let v = if v.is_finite() {
                v.clamp(0.0, 65504.0)
            } else {
                0.0
            };
            half::f16::from_f32(v).to_le_bytes()
        })
        .collect();
    let (staging, mem) = t.buffer(
        &format!("{name} staging"),
        bytes.len() as u64,
        vk::BufferUsageFlags::TRANSFER_SRC,
        MemoryLocation::CpuToGpu,
    )?;
    t.mapped(mem)?[..bytes.len()].copy_from_slice(&bytes);
    let range = full_range(vk::ImageAspectFlags::COLOR);
    let to_dst = [vk::ImageMemoryBarrier2::default()
        .dst_stage_mask(vk::PipelineStageFlags2::COPY)
        .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .old_layout(vk::ImageLayout::UNDEFINED)
        .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .image(img)
        .subresource_range(range)];
    let to_read = [vk::ImageMemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::COPY)
        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags2::FRAGMENT_SHADER)
        .dst_access_mask(vk::AccessFlags2::SHADER_READ)
        .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .new_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
        .image(img)
        .subresource_range(range)];
    let copy = [whole_image_copy(w, h)];
    t.run_once(|d, cb| {
        // SAFETY: `cb` is fresh and recorded once; the staging buffer holds the whole image; the
        // barriers order the layout change, the copy and the later shader reads.
        unsafe {
            d.cmd_pipeline_barrier2(
                cb,
                &vk::DependencyInfo::default().image_memory_barriers(&to_dst),
            );
            d.cmd_copy_buffer_to_image(
                cb,
                staging,
                img,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &copy,
            );
            d.cmd_pipeline_barrier2(
                cb,
                &vk::DependencyInfo::default().image_memory_barriers(&to_read),
            );
        }
    })?;
    t.release_buffer(staging);
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(vk::Filter::LINEAR)
        .min_filter(vk::Filter::LINEAR)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(wrap_u)
        .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .max_lod(0.25);
    let sampler = t.sampler(&info)?;
    Ok(GpuTexture {
        image: img,
        view,
        sampler,
    })
}

impl Tracker<'_> {
    /// A 2D image with its own memory and a view of all of it.
    pub fn image(
        &mut self,
        name: &str,
        format: vk::Format,
        width: u32,
        height: u32,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
    ) -> Result<(vk::Image, vk::ImageView), GpuError> {
        self.image_mips(name, format, width, height, 1, usage, aspect, false)
    }

    /// A 2D image of `levels` mip levels with its own memory and a view of all of it;
    /// `texture` counts its memory as textures rather than render targets.
    #[allow(clippy::too_many_arguments)]
    pub fn image_mips(
        &mut self,
        name: &str,
        format: vk::Format,
        width: u32,
        height: u32,
        levels: u32,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
        texture: bool,
    ) -> Result<(vk::Image, vk::ImageView), GpuError> {
        self.image_samples(
            name,
            format,
            (width, height),
            levels,
            1,
            usage,
            aspect,
            texture,
        )
    }

    /// [`Self::image_mips`] with `samples` per pixel (1, 2, 4, ...; MSAA targets have one
    /// level).
    #[allow(clippy::too_many_arguments)]
    pub fn image_samples(
        &mut self,
        name: &str,
        format: vk::Format,
        (width, height): (u32, u32),
        levels: u32,
        samples: u32,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
        texture: bool,
    ) -> Result<(vk::Image, vk::ImageView), GpuError> {
        let d = &self.ctx.device;
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })
            .mip_levels(levels)
            .array_layers(1)
            .samples(super::conv::sample_count(samples))
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: a valid create info; the image is recorded and destroyed once in Drop.
        let image = unsafe { d.create_image(&info, None) }.map_err(vk_err("vkCreateImage"))?;
        self.images.push(image);
        // SAFETY: a live image of this device.
        let req = unsafe { d.get_image_memory_requirements(image) };
        let m = self.allocate(name, req, MemoryLocation::GpuOnly, false)?;
        let mem = self.memory[m].as_ref().expect("just allocated");
        if texture {
            self.texture_bytes += mem.size();
        } else {
            self.image_bytes += mem.size();
        }
        self.bound.insert(ash::vk::Handle::as_raw(image), m);
        // SAFETY: the allocation satisfies the image's requirements and is bound once.
        unsafe { d.bind_image_memory(image, mem.memory(), mem.offset()) }
            .map_err(vk_err("vkBindImageMemory"))?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(vk::ImageSubresourceRange {
                level_count: levels,
                ..full_range(aspect)
            });
        // SAFETY: the image is live and bound.
        let view = unsafe { d.create_image_view(&view_info, None) }
            .map_err(vk_err("vkCreateImageView"))?;
        self.views.push(view);
        Ok((image, view))
    }

    /// Destroys an image and its view (render targets on resize) now. The caller guarantees
    /// the GPU no longer uses them.
    pub fn release_image(&mut self, image: vk::Image, view: vk::ImageView, texture: bool) {
        let raw = ash::vk::Handle::as_raw(image);
        let (Some(pi), Some(pv)) = (
            self.images.iter().position(|i| *i == image),
            self.views.iter().position(|v| *v == view),
        ) else {
            return;
        };
        self.images.swap_remove(pi);
        self.views.swap_remove(pv);
        let size = self.bound_size(raw);
        if texture {
            self.texture_bytes = self.texture_bytes.saturating_sub(size);
        } else {
            self.image_bytes = self.image_bytes.saturating_sub(size);
        }
        // SAFETY: both were created by this tracker and are removed from its lists, so they
        // are destroyed once, view first; the caller guarantees no pending GPU use.
        unsafe {
            self.ctx.device.destroy_image_view(view, None);
            self.ctx.device.destroy_image(image, None);
        }
        self.free_bound(raw);
    }
}

/// A copy of a whole single-level colour image to or from a tightly packed buffer.
pub(crate) fn whole_image_copy(width: u32, height: u32) -> vk::BufferImageCopy {
    vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D {
            width,
            height,
            depth: 1,
        })
}

pub(crate) fn full_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// A physical image the frame graph uses: a pooled transient or an imported persistent image
/// (the swapchain's, the offscreen output, atlases, LUTs). Handles are owned elsewhere (the
/// pool's tracker, the swapchain); this is their description for one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphImage {
    pub(crate) image: vk::Image,
    /// A view of every level.
    pub(crate) view: vk::ImageView,
    /// One view per level (empty for single-level images: `view` is that view).
    pub(crate) mip_views: Vec<vk::ImageView>,
    pub format: vk::Format,
    pub extent: (u32, u32),
    pub mips: u32,
}

impl GraphImage {
    /// An image of the given shape without Vulkan objects (pure graph tests).
    #[cfg(test)]
    pub(crate) fn detached(format: vk::Format, extent: (u32, u32), mips: u32) -> GraphImage {
        GraphImage {
            image: vk::Image::null(),
            view: vk::ImageView::null(),
            mip_views: Vec::new(),
            format,
            extent,
            mips,
        }
    }

    pub(crate) fn new(
        image: vk::Image,
        view: vk::ImageView,
        format: vk::Format,
        extent: (u32, u32),
    ) -> GraphImage {
        GraphImage {
            image,
            view,
            mip_views: Vec::new(),
            format,
            extent,
            mips: 1,
        }
    }

    pub(crate) fn aspect(&self) -> vk::ImageAspectFlags {
        if crate::graph::is_depth(self.format) {
            vk::ImageAspectFlags::DEPTH
        } else {
            vk::ImageAspectFlags::COLOR
        }
    }

    /// The view of one level (`None`: all levels).
    pub(crate) fn view_of(&self, mip: Option<u32>) -> vk::ImageView {
        match mip {
            Some(m) if !self.mip_views.is_empty() => self.mip_views[m as usize],
            _ => self.view,
        }
    }
}

/// The frame graph's pool allocates through the tracker.
pub(crate) struct PoolAlloc<'t, 'a> {
    pub t: &'t mut Tracker<'a>,
}

impl crate::graph::pool::Allocate for PoolAlloc<'_, '_> {
    type Image = GraphImage;
    type Error = GpuError;

    fn create(
        &mut self,
        image: &crate::graph::CompiledImage,
        usage: vk::ImageUsageFlags,
    ) -> Result<GraphImage, GpuError> {
        let d = image.desc;
        let aspect = if crate::graph::is_depth(d.format) {
            vk::ImageAspectFlags::DEPTH
        } else {
            vk::ImageAspectFlags::COLOR
        };
        let texture = d.category == crate::graph::Category::Textures;
        let (img, view) = self.t.image_samples(
            d.name,
            d.format,
            image.extent,
            d.mips,
            d.samples,
            usage,
            aspect,
            texture,
        )?;
        let mut mip_views = Vec::new();
        if d.mips > 1 {
            for m in 0..d.mips {
                mip_views.push(self.t.view(img, d.format, aspect, m, 1)?);
            }
        }
        Ok(GraphImage {
            image: img,
            view,
            mip_views,
            format: d.format,
            extent: image.extent,
            mips: d.mips,
        })
    }

    fn destroy(&mut self, image: GraphImage, category: crate::graph::Category) {
        // Frames in flight may still use it.
        let _ = self.t.ctx.wait_idle();
        for v in &image.mip_views {
            self.t.release_view(*v);
        }
        self.t.release_image(
            image.image,
            image.view,
            category == crate::graph::Category::Textures,
        );
    }
}

impl Tracker<'_> {
    /// A 2D view of levels `base .. base + count` of `image` (destroyed in Drop or by
    /// [`Self::release_view`]).
    pub fn view(
        &mut self,
        image: vk::Image,
        format: vk::Format,
        aspect: vk::ImageAspectFlags,
        base: u32,
        count: u32,
    ) -> Result<vk::ImageView, GpuError> {
        let info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(vk::ImageSubresourceRange {
                base_mip_level: base,
                level_count: count,
                ..full_range(aspect)
            });
        // SAFETY: the image is a live image of this tracker with at least base + count levels.
        let view = unsafe { self.ctx.device.create_image_view(&info, None) }
            .map_err(vk_err("vkCreateImageView"))?;
        self.views.push(view);
        Ok(view)
    }

    /// Destroys a view made by [`Self::view`]. The caller guarantees the GPU no longer uses it.
    pub fn release_view(&mut self, view: vk::ImageView) {
        let Some(pos) = self.views.iter().position(|v| *v == view) else {
            return;
        };
        self.views.swap_remove(pos);
        // SAFETY: created by this tracker and removed from its list, so destroyed once; no
        // pending GPU use (caller's guarantee).
        unsafe { self.ctx.device.destroy_image_view(view, None) };
    }
}

#[cfg(test)]
mod tests {
    use super::halve;

    #[test]
    fn halving_averages_2x2_blocks() {
        // 3x1 -> 1x1 (odd width: the last column repeats, so (a + b + a + b)/4 of the first
        // pair).
        let px = [0, 0, 0, 255, 100, 100, 100, 255, 200, 200, 200, 255];
        let (w, h, out) = halve(3, 1, &px);
        assert_eq!((w, h), (1, 1));
        assert_eq!(out, vec![50, 50, 50, 255]);
        let (w, h, out) = halve(
            2,
            2,
            &[
                10, 20, 30, 40, 20, 30, 40, 50, 30, 40, 50, 60, 40, 50, 60, 70,
            ],
        );
        assert_eq!((w, h, out), (1, 1, vec![25, 35, 45, 55]));
    }
}
