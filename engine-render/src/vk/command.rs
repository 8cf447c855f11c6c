//! Command buffers and submissions, and the [`Recorder`]: the safe face of a command buffer
//! that frame-graph passes record into (no pass, built-in or user, contains `unsafe`).

use ash::vk;

use super::device::{vk_err, GpuError};
use super::tracker::Tracker;

impl<'a> Tracker<'a> {
    /// A timestamp query pool of `count` queries, or None when the graphics queue cannot
    /// write timestamps.
    pub fn timestamp_pool(&mut self, count: u32) -> Result<Option<vk::QueryPool>, GpuError> {
        // SAFETY: plain queries on the context's physical device.
        let (bits, period) = unsafe {
            let families = self
                .ctx
                .instance
                .get_physical_device_queue_family_properties(self.ctx.physical);
            let limits = self
                .ctx
                .instance
                .get_physical_device_properties(self.ctx.physical)
                .limits;
            (
                families
                    .get(self.ctx.queue_family as usize)
                    .map_or(0, |f| f.timestamp_valid_bits),
                limits.timestamp_period,
            )
        };
        if bits == 0 || period.is_nan() || period <= 0.0 {
            return Ok(None);
        }
        self.timestamp_period = period as f64;
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(count);
        // SAFETY: a plain create info; destroyed once in Drop.
        let pool = unsafe { self.ctx.device.create_query_pool(&info, None) }
            .map_err(vk_err("vkCreateQueryPool"))?;
        self.query_pools.push(pool);
        Ok(Some(pool))
    }

    /// A primary command buffer and an unsignalled fence for one submission.
    pub fn submission(&mut self) -> Result<(vk::CommandBuffer, vk::Fence), GpuError> {
        let d = &self.ctx.device;
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.ctx.command_pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool belongs to this device; freed in Drop.
        let cb = unsafe { d.allocate_command_buffers(&info) }
            .map_err(vk_err("vkAllocateCommandBuffers"))?[0];
        self.command_buffers.push(cb);
        // SAFETY: a default fence.
        let fence = unsafe { d.create_fence(&vk::FenceCreateInfo::default(), None) }
            .map_err(vk_err("vkCreateFence"))?;
        self.fences.push(fence);
        Ok((cb, fence))
    }

    /// Records one command buffer with `record` (given the device and the buffer, already
    /// begun), submits it and waits for it to complete.
    pub fn run_once(
        &mut self,
        record: impl FnOnce(&ash::Device, vk::CommandBuffer),
    ) -> Result<(), GpuError> {
        let (cb, fence) = self.submission()?;
        let d = &self.ctx.device;
        // SAFETY: `cb` was just allocated from this device's pool and is recorded once, on this
        // thread, between this begin and the end below.
        unsafe {
            d.begin_command_buffer(
                cb,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .map_err(vk_err("vkBeginCommandBuffer"))?;
        }
        record(d, cb);
        // SAFETY: as above; recording is complete.
        unsafe { d.end_command_buffer(cb) }.map_err(vk_err("vkEndCommandBuffer"))?;
        self.submit_and_wait(cb, fence)
    }

    /// Submits `cb` (recorded and ended) and waits for it.
    pub fn submit_and_wait(&self, cb: vk::CommandBuffer, fence: vk::Fence) -> Result<(), GpuError> {
        let d = &self.ctx.device;
        let cbs = [vk::CommandBufferSubmitInfo::default().command_buffer(cb)];
        let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cbs)];
        // SAFETY: `cb` is a recorded primary buffer of this device and the fence is unsignalled;
        // the queue is only used from this thread (the context is not shared across threads).
        unsafe {
            d.queue_submit2(self.ctx.queue, &submit, fence)
                .map_err(vk_err("vkQueueSubmit2"))?;
            d.wait_for_fences(&[fence], true, u64::MAX)
                .map_err(vk_err("vkWaitForFences"))
        }
    }

    /// A signalled fence (for frame slots whose first wait must not block).
    pub fn signalled_fence(&mut self) -> Result<vk::Fence, GpuError> {
        let info = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
        // SAFETY: a plain create info; destroyed once in Drop.
        let f = unsafe { self.ctx.device.create_fence(&info, None) }
            .map_err(vk_err("vkCreateFence"))?;
        self.fences.push(f);
        Ok(f)
    }

    /// A primary command buffer that can be reset and re-recorded (freed in Drop).
    pub fn command_buffer(&mut self) -> Result<vk::CommandBuffer, GpuError> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.ctx.command_pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool belongs to this device (created with RESET_COMMAND_BUFFER).
        let cb = unsafe { self.ctx.device.allocate_command_buffers(&info) }
            .map_err(vk_err("vkAllocateCommandBuffers"))?[0];
        self.command_buffers.push(cb);
        Ok(cb)
    }
}

/// A pipeline drawing one full-screen triangle from sampled inputs (post effects), made by
/// `post_fx::GpuCache::fullscreen_pipeline`. Its handles belong to the renderer that made it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FullscreenPipeline {
    pub(crate) pipeline: vk::Pipeline,
    pub(crate) layout: vk::PipelineLayout,
    pub(crate) set_layout: vk::DescriptorSetLayout,
    /// Sampled inputs at bindings 0.. (a linear clamp sampler follows them).
    pub(crate) inputs: u32,
    /// Bytes of fragment push constants.
    pub(crate) push_bytes: u32,
    /// A uniform buffer at the binding after the sampler (`post_fx::GpuCache::uniform`).
    pub(crate) uniform: bool,
}

/// A range of a per-frame uniform buffer a full-screen pass reads
/// (`post_fx::GpuCache::uniform`): written for this frame, the buffer's memory host-coherent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UniformRange {
    pub(crate) buffer: vk::Buffer,
    pub(crate) bytes: u64,
}

impl FullscreenPipeline {
    pub fn inputs(&self) -> u32 {
        self.inputs
    }
    pub fn push_bytes(&self) -> u32 {
        self.push_bytes
    }
}

/// The frame's command buffer as passes see it. Every handle it accepts was made by this
/// renderer's tracker (crate-internal methods) or is a typed handle only the crate constructs
/// ([`FullscreenPipeline`], [`super::GraphImage`]), so recording needs no `unsafe` outside
/// this module; the graph has put every image in the layout its pass declared.
pub struct Recorder<'r> {
    pub(crate) t: &'r Tracker<'r>,
    pub(crate) cb: vk::CommandBuffer,
    /// Pass-local descriptor sets come from here (reset when this frame slot's fence is
    /// waited).
    pub(crate) sets: vk::DescriptorPool,
    /// The linear clamp sampler of full-screen inputs.
    pub(crate) sampler: vk::Sampler,
    pub(crate) timestamps: Option<vk::QueryPool>,
    pub(crate) max_queries: u32,
    pub(crate) queries: u32,
}

impl<'r> Recorder<'r> {
    fn d(&self) -> &ash::Device {
        &self.t.ctx.device
    }

    /// Draws one full-screen triangle with `pipeline`, sampling `inputs` (bound in order at
    /// bindings 0..) and with `push` as its fragment push constants.
    pub fn draw_fullscreen(
        &mut self,
        pipeline: &FullscreenPipeline,
        inputs: &[&super::GraphImage],
        push: &[u8],
    ) -> Result<(), GpuError> {
        self.draw_fullscreen_with(pipeline, inputs, push, None)
    }

    /// [`Self::draw_fullscreen`] with the uniform buffer of a pipeline made to read one
    /// (bound after the sampler).
    pub fn draw_fullscreen_with(
        &mut self,
        pipeline: &FullscreenPipeline,
        inputs: &[&super::GraphImage],
        push: &[u8],
        uniform: Option<UniformRange>,
    ) -> Result<(), GpuError> {
        if uniform.is_some() != pipeline.uniform {
            return Err(GpuError::Unsupported(format!(
                "a full-screen pipeline {} a uniform buffer given {}",
                if pipeline.uniform {
                    "reading"
                } else {
                    "without"
                },
                if uniform.is_some() { "one" } else { "none" }
            )));
        }
        if inputs.len() as u32 != pipeline.inputs {
            return Err(GpuError::Unsupported(format!(
                "a full-screen pipeline of {} inputs given {}",
                pipeline.inputs,
                inputs.len()
            )));
        }
        if push.len() as u32 != pipeline.push_bytes {
            return Err(GpuError::Unsupported(format!(
                "a full-screen pipeline of {} push-constant bytes given {}",
                pipeline.push_bytes,
                push.len()
            )));
        }
        let set = if pipeline.inputs > 0 || pipeline.uniform {
            let set = self.t.allocate_set(self.sets, pipeline.set_layout)?;
            let mut entries: Vec<(u32, super::descriptor::SetEntry)> = inputs
                .iter()
                .enumerate()
                .map(|(i, img)| {
                    let layout = crate::graph::access_of(
                        crate::graph::Use::Sampled,
                        crate::graph::is_depth(img.format),
                    )
                    .layout;
                    (
                        i as u32,
                        super::descriptor::SetEntry::Image(img.view, layout),
                    )
                })
                .collect();
            entries.push((
                pipeline.inputs,
                super::descriptor::SetEntry::Sampler(self.sampler),
            ));
            self.t.write_set(set, &entries);
            if let Some(u) = uniform {
                self.t.write_buffers(
                    set,
                    &[(
                        pipeline.inputs + 1,
                        vk::DescriptorType::UNIFORM_BUFFER,
                        u.buffer,
                        u.bytes,
                    )],
                );
            }
            Some(set)
        } else {
            None
        };
        self.bind_pipeline(pipeline.pipeline);
        if let Some(set) = set {
            self.bind_sets(pipeline.layout, 0, &[set]);
        }
        if !push.is_empty() {
            self.push_constants(pipeline.layout, vk::ShaderStageFlags::FRAGMENT, push);
        }
        self.draw(3, 1, 0, 0);
        Ok(())
    }

    pub(crate) fn bind_pipeline(&mut self, p: vk::Pipeline) {
        // SAFETY: `p` is a graphics pipeline made by this renderer's tracker (crate-internal
        // callers, or a FullscreenPipeline); the command buffer is recording.
        unsafe {
            self.d()
                .cmd_bind_pipeline(self.cb, vk::PipelineBindPoint::GRAPHICS, p)
        };
    }

    pub(crate) fn bind_sets(
        &mut self,
        layout: vk::PipelineLayout,
        first: u32,
        sets: &[vk::DescriptorSet],
    ) {
        // SAFETY: the layout and sets are this renderer's and compatible (made together); the
        // sets are fully written (lavapipe requires it) and not updated while in use.
        unsafe {
            self.d().cmd_bind_descriptor_sets(
                self.cb,
                vk::PipelineBindPoint::GRAPHICS,
                layout,
                first,
                sets,
                &[],
            )
        };
    }

    pub(crate) fn push_constants(
        &mut self,
        layout: vk::PipelineLayout,
        stages: vk::ShaderStageFlags,
        bytes: &[u8],
    ) {
        // SAFETY: callers push exactly the range their layout declares for `stages`.
        unsafe {
            self.d()
                .cmd_push_constants(self.cb, layout, stages, 0, bytes)
        };
    }

    pub(crate) fn bind_geometry(&mut self, vb: vk::Buffer, ib: Option<vk::Buffer>) {
        // SAFETY: live buffers of this renderer with VERTEX / INDEX usage.
        unsafe {
            self.d().cmd_bind_vertex_buffers(self.cb, 0, &[vb], &[0]);
            if let Some(ib) = ib {
                self.d()
                    .cmd_bind_index_buffer(self.cb, ib, 0, vk::IndexType::UINT32);
            }
        }
    }

    pub(crate) fn set_cull(&mut self, cull: vk::CullModeFlags, front: vk::FrontFace) {
        // SAFETY: the scene pipelines bound before these calls declare both as dynamic state.
        unsafe {
            self.d().cmd_set_cull_mode(self.cb, cull);
            self.d().cmd_set_front_face(self.cb, front);
        }
    }

    pub(crate) fn draw(&mut self, vertices: u32, instances: u32, first: u32, first_instance: u32) {
        // SAFETY: a pipeline is bound; its vertex inputs (if any) are bound to buffers holding
        // `first + vertices` vertices (the callers' geometry records).
        unsafe {
            self.d()
                .cmd_draw(self.cb, vertices, instances, first, first_instance)
        };
    }

    pub(crate) fn draw_indexed(
        &mut self,
        indices: u32,
        instances: u32,
        first_index: u32,
        vertex_offset: i32,
        first_instance: u32,
    ) {
        // SAFETY: as for draw; the index range and vertex offset come from the upload that
        // laid the buffers out, and the ring holds `first_instance + instances` records.
        unsafe {
            self.d().cmd_draw_indexed(
                self.cb,
                indices,
                instances,
                first_index,
                vertex_offset,
                first_instance,
            )
        };
    }

    /// Records the graph's barriers (`images` resolves their virtual images).
    pub(crate) fn barriers(
        &mut self,
        barriers: &[crate::graph::Barrier],
        images: &[Option<super::GraphImage>],
    ) {
        if barriers.is_empty() {
            return;
        }
        let list: Vec<vk::ImageMemoryBarrier2> = barriers
            .iter()
            .filter_map(|b| {
                let img = images.get(b.image.0 as usize)?.as_ref()?;
                Some(
                    vk::ImageMemoryBarrier2::default()
                        .src_stage_mask(b.src.stage)
                        .src_access_mask(b.src.access)
                        .dst_stage_mask(b.dst.stage)
                        .dst_access_mask(b.dst.access)
                        .old_layout(b.src.layout)
                        .new_layout(b.dst.layout)
                        .image(img.image)
                        .subresource_range(vk::ImageSubresourceRange {
                            aspect_mask: img.aspect(),
                            base_mip_level: b.base_mip,
                            level_count: b.mip_count,
                            base_array_layer: 0,
                            layer_count: 1,
                        }),
                )
            })
            .collect();
        // SAFETY: every image is live for this frame (pool or import); the graph derived the
        // old layouts from the images' actual states.
        unsafe {
            self.d().cmd_pipeline_barrier2(
                self.cb,
                &vk::DependencyInfo::default().image_memory_barriers(&list),
            )
        };
    }

    /// Begins a rendering instance (and sets viewport and scissor to its area).
    pub(crate) fn begin_rendering(
        &mut self,
        r: &crate::graph::Rendering,
        images: &[Option<super::GraphImage>],
    ) -> Result<(), GpuError> {
        let attachment = |a: &crate::graph::Attachment, layout: vk::ImageLayout| {
            let img = images
                .get(a.image.0 as usize)
                .and_then(|i| i.as_ref())
                .ok_or_else(|| GpuError::Unsupported("an attachment without an image".into()))?;
            let (load, clear) = super::conv::load_op(a.load);
            Ok::<_, GpuError>(
                vk::RenderingAttachmentInfo::default()
                    .image_view(img.view_of(Some(a.mip)))
                    .image_layout(layout)
                    .load_op(load)
                    .store_op(super::conv::store_op(a.store))
                    .clear_value(clear),
            )
        };
        let view_of = |img: crate::graph::Img| {
            images
                .get(img.0 as usize)
                .and_then(|i| i.as_ref())
                .map(|i| i.view)
                .ok_or_else(|| GpuError::Unsupported("a resolve target without an image".into()))
        };
        let mut colors: Vec<_> = r
            .color
            .iter()
            .map(|a| attachment(a, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL))
            .collect::<Result<_, _>>()?;
        if let (Some(c), Some(target)) = (colors.first_mut(), r.color_resolve) {
            *c = c
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(view_of(target)?)
                .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        }
        let mut depth = r
            .depth
            .as_ref()
            .map(|a| attachment(a, vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL))
            .transpose()?;
        if let (Some(d), Some(target)) = (depth.as_mut(), r.depth_resolve) {
            *d = d
                .resolve_mode(vk::ResolveModeFlags::SAMPLE_ZERO)
                .resolve_image_view(view_of(target)?)
                .resolve_image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL);
        }
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: vk::Extent2D {
                width: r.extent.0,
                height: r.extent.1,
            },
        };
        let mut info = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&colors);
        if let Some(d) = depth.as_ref() {
            info = info.depth_attachment(d);
        }
        let viewport = [vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: r.extent.0 as f32,
            height: r.extent.1 as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        // SAFETY: the views are live and in the attachment layouts (the graph's barriers were
        // recorded before; resolve targets are single-sampled images of the attachments'
        // size and format in the layouts given); viewport and scissor are dynamic in every
        // pipeline here.
        unsafe {
            self.d().cmd_begin_rendering(self.cb, &info);
            self.d().cmd_set_viewport(self.cb, 0, &viewport);
            self.d().cmd_set_scissor(self.cb, 0, &[area]);
        }
        Ok(())
    }

    /// Points viewport and scissor at the `size` × `size` square at (`x`, `y`) of the current
    /// rendering's attachments (one shadow tile).
    pub(crate) fn set_tile(&mut self, x: u32, y: u32, size: u32) {
        let viewport = [vk::Viewport {
            x: x as f32,
            y: y as f32,
            width: size as f32,
            height: size as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        let rect = square(x, y, size);
        // SAFETY: inside a rendering instance (the pass records between begin and end);
        // viewport and scissor are dynamic in every pipeline here.
        unsafe {
            self.d().cmd_set_viewport(self.cb, 0, &viewport);
            self.d().cmd_set_scissor(self.cb, 0, &[rect]);
        }
    }

    /// Clears the depth attachment of the current rendering to `depth` inside the square
    /// at (`x`, `y`) (a shadow tile drawn again while the others are kept).
    pub(crate) fn clear_depth_square(&mut self, x: u32, y: u32, size: u32, depth: f32) {
        let attachment = [vk::ClearAttachment {
            aspect_mask: vk::ImageAspectFlags::DEPTH,
            color_attachment: 0,
            clear_value: vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue { depth, stencil: 0 },
            },
        }];
        let rect = [vk::ClearRect {
            rect: square(x, y, size),
            base_array_layer: 0,
            layer_count: 1,
        }];
        // SAFETY: inside a rendering instance with a depth attachment (the shadow pass
        // declares one); the caller keeps the square inside the attachment.
        unsafe { self.d().cmd_clear_attachments(self.cb, &attachment, &rect) };
    }

    pub(crate) fn end_rendering(&mut self) {
        // SAFETY: called only after begin_rendering, once.
        unsafe { self.d().cmd_end_rendering(self.cb) };
    }

    /// Writes the next timestamp (after all earlier commands); returns its index, None when
    /// there are no timestamps or the pool is full.
    pub(crate) fn timestamp(&mut self) -> Option<u32> {
        let pool = self.timestamps?;
        if self.queries >= self.max_queries {
            return None;
        }
        let q = self.queries;
        // SAFETY: the query was reset at the start of this command buffer and is written once.
        unsafe {
            self.d()
                .cmd_write_timestamp2(self.cb, vk::PipelineStageFlags2::ALL_COMMANDS, pool, q)
        };
        self.queries += 1;
        Some(q)
    }

    /// Copies a whole single-level colour image (in TRANSFER_SRC_OPTIMAL) into a buffer.
    pub(crate) fn copy_to_buffer(&mut self, img: &super::GraphImage, buffer: vk::Buffer) {
        let copy = [super::image::whole_image_copy(img.extent.0, img.extent.1)];
        // SAFETY: the graph left the image in TRANSFER_SRC_OPTIMAL (an output with CopySrc);
        // the buffer is a readback buffer sized for the whole image.
        unsafe {
            self.d().cmd_copy_image_to_buffer(
                self.cb,
                img.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer,
                &copy,
            )
        };
    }

    /// Records staged upload chunks (before the passes that read what they fill).
    pub(crate) fn uploads(&mut self, staging: vk::Buffer, chunks: &[super::upload::Recorded]) {
        super::upload::record(&self.t.ctx.device, self.cb, staging, chunks);
    }

    /// Makes copies visible to the host (before it maps the readback buffers).
    pub(crate) fn copies_to_host(&mut self) {
        let b = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)];
        // SAFETY: a plain memory barrier.
        unsafe {
            self.d()
                .cmd_pipeline_barrier2(self.cb, &vk::DependencyInfo::default().memory_barriers(&b))
        };
    }
}

impl Tracker<'_> {
    /// Waits for a fence of this device.
    pub fn wait_fence(&self, fence: vk::Fence) -> Result<(), GpuError> {
        // SAFETY: the fence belongs to this device; waiting has no other precondition.
        unsafe {
            self.ctx
                .device
                .wait_for_fences(&[fence], true, u64::MAX)
                .map_err(vk_err("vkWaitForFences"))
        }
    }

    /// Resets a fence that is signalled and not used by a pending submission.
    pub fn reset_fence(&self, fence: vk::Fence) -> Result<(), GpuError> {
        // SAFETY: callers reset only fences they waited for, before reusing them.
        unsafe { self.ctx.device.reset_fences(&[fence]) }.map_err(vk_err("vkResetFences"))
    }

    /// Resets and begins a frame slot's command buffer (its previous submission completed: the
    /// slot's fence was waited), resetting the timestamp queries first.
    pub fn begin_frame(
        &self,
        cb: vk::CommandBuffer,
        timestamps: Option<(vk::QueryPool, u32)>,
    ) -> Result<(), GpuError> {
        let d = &self.ctx.device;
        // SAFETY: the command buffer's last submission completed (fence waited by the caller),
        // so it may be reset and re-recorded; the query pool is this slot's.
        unsafe {
            d.reset_command_buffer(cb, vk::CommandBufferResetFlags::empty())
                .map_err(vk_err("vkResetCommandBuffer"))?;
            d.begin_command_buffer(
                cb,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .map_err(vk_err("vkBeginCommandBuffer"))?;
            if let Some((pool, count)) = timestamps {
                d.cmd_reset_query_pool(cb, pool, 0, count);
            }
        }
        Ok(())
    }

    /// Ends and submits a frame, waiting on `wait` at colour output (a swapchain image's
    /// acquire) and signalling `signal` (its present), `fence` when done.
    pub fn submit_frame(
        &self,
        cb: vk::CommandBuffer,
        fence: vk::Fence,
        wait: Option<vk::Semaphore>,
        signal: Option<vk::Semaphore>,
    ) -> Result<(), GpuError> {
        let d = &self.ctx.device;
        let cbs = [vk::CommandBufferSubmitInfo::default().command_buffer(cb)];
        let waits: Vec<_> = wait
            .iter()
            .map(|s| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(*s)
                    .stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            })
            .collect();
        let signals: Vec<_> = signal
            .iter()
            .map(|s| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(*s)
                    .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            })
            .collect();
        let submit = [vk::SubmitInfo2::default()
            .command_buffer_infos(&cbs)
            .wait_semaphore_infos(&waits)
            .signal_semaphore_infos(&signals)];
        // SAFETY: `cb` was begun by begin_frame and is complete; the fence is unsignalled
        // (reset by the caller); the semaphores belong to the swapchain's acquired image.
        unsafe {
            d.end_command_buffer(cb)
                .map_err(vk_err("vkEndCommandBuffer"))?;
            d.queue_submit2(self.ctx.queue, &submit, fence)
                .map_err(vk_err("vkQueueSubmit2"))
        }
    }

    /// The first `n` timestamps of `pool` (written by a submission the caller waited for).
    pub fn query_ticks(&self, pool: vk::QueryPool, n: u32) -> Result<Vec<u64>, GpuError> {
        let mut ticks = vec![0u64; n as usize];
        if n == 0 {
            return Ok(ticks);
        }
        // SAFETY: the queries were written by a submission that completed (fence waited).
        unsafe {
            self.ctx.device.get_query_pool_results(
                pool,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .map_err(vk_err("vkGetQueryPoolResults"))?;
        Ok(ticks)
    }

    /// Nanoseconds per timestamp tick.
    pub fn timestamp_period(&self) -> f64 {
        // SAFETY: a plain query on the context's physical device.
        unsafe {
            self.ctx
                .instance
                .get_physical_device_properties(self.ctx.physical)
                .limits
                .timestamp_period as f64
        }
    }
}

/// The `size` × `size` square at (`x`, `y`).
fn square(x: u32, y: u32, size: u32) -> vk::Rect2D {
    vk::Rect2D {
        offset: vk::Offset2D {
            x: x as i32,
            y: y as i32,
        },
        extent: vk::Extent2D {
            width: size,
            height: size,
        },
    }
}
