//! Uploads as jobs: bytes bound for a device-local buffer or for an image's first mip level,
//! copied through a staging buffer in chunks. A scene added synchronously runs all its jobs in
//! one submission; a streamed scene runs them a budget of bytes per frame through a staging ring
//! (one region per frame in flight), recorded into the frame's own command buffer before its
//! passes, so no frame's work jumps. Both paths record the same copies and the same mip blits,
//! so a streamed scene looks exactly like one added at once.

use std::collections::VecDeque;

use ash::vk;
use engine_core::scene::{Filter, Sampler, Wrap};

use super::device::GpuError;
use super::image::{full_range, GpuTexture};
use super::tracker::Tracker;

/// One upload.
pub(crate) enum Job {
    /// `data` into `dst` from byte 0.
    Buffer {
        dst: vk::Buffer,
        data: Vec<u8>,
        done: usize,
    },
    /// `pixels` (RGBA8, tightly packed) into level 0 of `image`, then its mip chain by blits.
    Texture {
        image: vk::Image,
        width: u32,
        height: u32,
        levels: u32,
        pixels: Vec<u8>,
        rows_done: u32,
    },
}

impl Job {
    pub fn remaining(&self) -> u64 {
        match self {
            Job::Buffer { data, done, .. } => (data.len() - done) as u64,
            Job::Texture {
                width,
                height,
                rows_done,
                ..
            } => (*height - *rows_done) as u64 * *width as u64 * 4,
        }
    }
}

/// The bytes of every job in `jobs`.
pub(crate) fn total(jobs: &VecDeque<Job>) -> u64 {
    jobs.iter().map(Job::remaining).sum()
}

fn filter(f: Filter) -> vk::Filter {
    match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    }
}

fn wrap(w: Wrap) -> vk::SamplerAddressMode {
    match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    }
}

impl Tracker<'_> {
    /// An RGBA8 texture of `width` × `height` (sRGB or linear) with a full mip chain when the
    /// sampler mipmaps and the format can be blitted, and its sampler; its pixels come later
    /// through a [`Job::Texture`]. Returns the texture and its level count.
    pub fn texture(
        &mut self,
        name: &str,
        width: u32,
        height: u32,
        srgb: bool,
        sampler: &Sampler,
    ) -> Result<(GpuTexture, u32), GpuError> {
        let format = if srgb {
            vk::Format::R8G8B8A8_SRGB
        } else {
            vk::Format::R8G8B8A8_UNORM
        };
        // SAFETY: a plain query on the context's physical device.
        let features = unsafe {
            self.ctx
                .instance
                .get_physical_device_format_properties(self.ctx.physical, format)
        }
        .optimal_tiling_features;
        let blit = features.contains(
            vk::FormatFeatureFlags::BLIT_SRC
                | vk::FormatFeatureFlags::BLIT_DST
                | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR,
        );
        let levels = if sampler.mipmap_filter.is_some() && blit {
            32 - width.max(height).leading_zeros()
        } else {
            1
        };
        let (img, view) = self.image_mips(
            name,
            format,
            width,
            height,
            levels,
            vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::SAMPLED,
            vk::ImageAspectFlags::COLOR,
            true,
        )?;
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(filter(sampler.mag_filter))
            .min_filter(filter(sampler.min_filter))
            .mipmap_mode(match sampler.mipmap_filter {
                Some(Filter::Linear) => vk::SamplerMipmapMode::LINEAR,
                _ => vk::SamplerMipmapMode::NEAREST,
            })
            .address_mode_u(wrap(sampler.wrap_u))
            .address_mode_v(wrap(sampler.wrap_v))
            .address_mode_w(vk::SamplerAddressMode::REPEAT)
            .min_lod(0.0)
            .max_lod(if sampler.mipmap_filter.is_some() {
                levels as f32
            } else {
                0.25
            });
        let smp = self.sampler(&info)?;
        Ok((
            GpuTexture {
                image: img,
                view,
                sampler: smp,
            },
            levels,
        ))
    }

    /// Runs every job at once through one staging buffer, one submission (synchronous adds).
    pub fn run_jobs(&mut self, jobs: &mut VecDeque<Job>) -> Result<(), GpuError> {
        let bytes = total(jobs);
        if jobs.is_empty() {
            return Ok(());
        }
        // Room for every job, each rounded up to whole words.
        let room = bytes + 4 * jobs.len() as u64;
        let (staging, mem) = self.buffer(
            "upload staging",
            room,
            vk::BufferUsageFlags::TRANSFER_SRC,
            gpu_allocator::MemoryLocation::CpuToGpu,
        )?;
        let mut recorded: Vec<Recorded> = Vec::new();
        let map = self.mapped(mem)?;
        fill(jobs, &mut map[..room as usize], 0, u64::MAX, &mut recorded);
        self.run_once(|d, cb| record(d, cb, staging, &recorded))?;
        self.release_buffer(staging);
        Ok(())
    }
}

/// A chunk staged for recording.
pub(crate) enum Recorded {
    Buffer {
        dst: vk::Buffer,
        src_offset: u64,
        dst_offset: u64,
        size: u64,
    },
    Rows {
        image: vk::Image,
        width: u32,
        first_row: u32,
        rows: u32,
        src_offset: u64,
        /// The first chunk of the image: transition every level for transfers first.
        first: bool,
        /// After this chunk the image is complete: blit the mips, make it sampled.
        last: Option<(u32, u32, u32)>,
    },
}

/// Stages up to `budget` bytes of `jobs` (in order) into `staging` (which sits at byte `base` of
/// the staging buffer), popping finished jobs; appends what to record; returns the bytes used.
/// A frame always makes progress: at least one texture row, even past the budget.
pub(crate) fn fill(
    jobs: &mut VecDeque<Job>,
    staging: &mut [u8],
    base: u64,
    budget: u64,
    out: &mut Vec<Recorded>,
) -> u64 {
    let mut used = 0u64;
    while let Some(job) = jobs.front_mut() {
        let left = budget.saturating_sub(used);
        if left == 0 {
            break;
        }
        match job {
            Job::Buffer { dst, data, done } => {
                let n = (left as usize).min(data.len() - *done);
                // Whole words (copies need 4-byte sizes except at the end of the data).
                let n = if n < data.len() - *done { n & !3 } else { n };
                if n == 0 {
                    break;
                }
                let at = used as usize;
                staging[at..at + n].copy_from_slice(&data[*done..*done + n]);
                out.push(Recorded::Buffer {
                    dst: *dst,
                    src_offset: base + used,
                    dst_offset: *done as u64,
                    size: n as u64,
                });
                *done += n;
                used += (n as u64 + 3) & !3;
                if *done == data.len() {
                    jobs.pop_front();
                }
            }
            Job::Texture {
                image,
                width,
                height,
                levels,
                pixels,
                rows_done,
            } => {
                let row = *width as u64 * 4;
                let fit = (left / row).max(if used == 0 { 1 } else { 0 });
                let rows = (fit as u32).min(*height - *rows_done);
                if rows == 0 {
                    break;
                }
                let from = (*rows_done as u64 * row) as usize;
                let n = (rows as u64 * row) as usize;
                let at = used as usize;
                staging[at..at + n].copy_from_slice(&pixels[from..from + n]);
                let first = *rows_done == 0;
                *rows_done += rows;
                let last = (*rows_done == *height).then_some((*width, *height, *levels));
                out.push(Recorded::Rows {
                    image: *image,
                    width: *width,
                    first_row: *rows_done - rows,
                    rows,
                    src_offset: base + used,
                    first,
                    last,
                });
                used += n as u64;
                if last.is_some() {
                    jobs.pop_front();
                }
            }
        }
    }
    used
}

/// Records staged chunks: buffer copies, image row copies (the first transitions the image,
/// later ones wait for the earlier copies), the mip chain after an image's last chunk, and a
/// barrier making every copied buffer visible to vertex input.
pub(crate) fn record(
    d: &ash::Device,
    cb: vk::CommandBuffer,
    staging: vk::Buffer,
    chunks: &[Recorded],
) {
    use vk::AccessFlags2 as A;
    use vk::ImageLayout as L;
    use vk::PipelineStageFlags2 as S;
    let layers = |i: u32| vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: i,
        base_array_layer: 0,
        layer_count: 1,
    };
    let level = |i: u32, n: u32| vk::ImageSubresourceRange {
        base_mip_level: i,
        level_count: n,
        ..full_range(vk::ImageAspectFlags::COLOR)
    };
    let barrier = |img, range, old, new, ss, sa, ds, da| {
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(ss)
            .src_access_mask(sa)
            .dst_stage_mask(ds)
            .dst_access_mask(da)
            .old_layout(old)
            .new_layout(new)
            .image(img)
            .subresource_range(range)
    };
    let images = |d: &ash::Device, b: &[vk::ImageMemoryBarrier2]| {
        // SAFETY: barriers on live images of this renderer, in the layouts the job sequence
        // leaves them in; the command buffer is recording.
        unsafe {
            d.cmd_pipeline_barrier2(cb, &vk::DependencyInfo::default().image_memory_barriers(b))
        };
    };
    let mut any_buffer = false;
    for c in chunks {
        match *c {
            Recorded::Buffer {
                dst,
                src_offset,
                dst_offset,
                size,
            } => {
                any_buffer = true;
                let region = [vk::BufferCopy {
                    src_offset,
                    dst_offset,
                    size,
                }];
                // SAFETY: the staging range holds `size` bytes written for this copy; the
                // destination was created with `size + dst_offset` bytes or more.
                unsafe { d.cmd_copy_buffer(cb, staging, dst, &region) };
            }
            Recorded::Rows {
                image,
                width,
                first_row,
                rows,
                src_offset,
                first,
                last,
            } => {
                if first {
                    // Every level becomes a transfer destination before the copies (level 0)
                    // and the blits (the others).
                    images(
                        d,
                        &[barrier(
                            image,
                            level(0, vk::REMAINING_MIP_LEVELS),
                            L::UNDEFINED,
                            L::TRANSFER_DST_OPTIMAL,
                            S::NONE,
                            A::NONE,
                            S::COPY | S::BLIT,
                            A::TRANSFER_WRITE,
                        )],
                    );
                } else {
                    // Earlier chunks (earlier frames) wrote other rows: order after them.
                    images(
                        d,
                        &[barrier(
                            image,
                            level(0, 1),
                            L::TRANSFER_DST_OPTIMAL,
                            L::TRANSFER_DST_OPTIMAL,
                            S::COPY,
                            A::TRANSFER_WRITE,
                            S::COPY,
                            A::TRANSFER_WRITE,
                        )],
                    );
                }
                let copy = [vk::BufferImageCopy::default()
                    .buffer_offset(src_offset)
                    .image_subresource(layers(0))
                    .image_offset(vk::Offset3D {
                        x: 0,
                        y: first_row as i32,
                        z: 0,
                    })
                    .image_extent(vk::Extent3D {
                        width,
                        height: rows,
                        depth: 1,
                    })];
                // SAFETY: the staging range holds these rows, tightly packed; the image is in
                // TRANSFER_DST_OPTIMAL (barrier above).
                unsafe {
                    d.cmd_copy_buffer_to_image(cb, staging, image, L::TRANSFER_DST_OPTIMAL, &copy)
                };
                let Some((w, h, levels)) = last else { continue };
                let (mut lw, mut lh) = (w as i32, h as i32);
                for i in 1..levels {
                    images(
                        d,
                        &[barrier(
                            image,
                            level(i - 1, 1),
                            L::TRANSFER_DST_OPTIMAL,
                            L::TRANSFER_SRC_OPTIMAL,
                            S::COPY | S::BLIT,
                            A::TRANSFER_WRITE,
                            S::BLIT,
                            A::TRANSFER_READ,
                        )],
                    );
                    let (nw, nh) = ((lw / 2).max(1), (lh / 2).max(1));
                    let region = [vk::ImageBlit::default()
                        .src_subresource(layers(i - 1))
                        .src_offsets([
                            vk::Offset3D { x: 0, y: 0, z: 0 },
                            vk::Offset3D { x: lw, y: lh, z: 1 },
                        ])
                        .dst_subresource(layers(i))
                        .dst_offsets([
                            vk::Offset3D { x: 0, y: 0, z: 0 },
                            vk::Offset3D { x: nw, y: nh, z: 1 },
                        ])];
                    // SAFETY: level i-1 is TRANSFER_SRC, level i TRANSFER_DST (barriers above);
                    // the format supports linear blits (checked when the image was made).
                    unsafe {
                        d.cmd_blit_image(
                            cb,
                            image,
                            L::TRANSFER_SRC_OPTIMAL,
                            image,
                            L::TRANSFER_DST_OPTIMAL,
                            &region,
                            vk::Filter::LINEAR,
                        )
                    };
                    images(
                        d,
                        &[barrier(
                            image,
                            level(i - 1, 1),
                            L::TRANSFER_SRC_OPTIMAL,
                            L::SHADER_READ_ONLY_OPTIMAL,
                            S::BLIT,
                            A::TRANSFER_READ,
                            S::FRAGMENT_SHADER,
                            A::SHADER_READ,
                        )],
                    );
                    (lw, lh) = (nw, nh);
                }
                images(
                    d,
                    &[barrier(
                        image,
                        level(levels - 1, 1),
                        L::TRANSFER_DST_OPTIMAL,
                        L::SHADER_READ_ONLY_OPTIMAL,
                        S::COPY | S::BLIT,
                        A::TRANSFER_WRITE,
                        S::FRAGMENT_SHADER,
                        A::SHADER_READ,
                    )],
                );
            }
        }
    }
    if any_buffer {
        let barrier = [vk::MemoryBarrier2::default()
            .src_stage_mask(S::COPY)
            .src_access_mask(A::TRANSFER_WRITE)
            .dst_stage_mask(S::VERTEX_INPUT)
            .dst_access_mask(A::VERTEX_ATTRIBUTE_READ | A::INDEX_READ)];
        // SAFETY: a plain memory barrier.
        unsafe {
            d.cmd_pipeline_barrier2(cb, &vk::DependencyInfo::default().memory_barriers(&barrier))
        };
    }
}
