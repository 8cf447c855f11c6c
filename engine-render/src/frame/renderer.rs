//! The camera renderer. It owns the subsystems (scene geometry, materials, pipelines, frame
//! slots, the frame graph's image pool, the post stack) and each frame plans one camera's
//! graph in the source's order — opaque → sky → transparent → unsupported (development) →
//! gizmos before FX → post effects (the last writes the output) → gizmos after FX — then
//! compiles it (barriers, load/store ops, dead passes), records it and submits it.
//!
//! Only what the frame needs exists: a shader variant is compiled and a pipeline created the
//! first time a visible draw needs it; passes with nothing to draw are not added; an image
//! only dropped passes use is never allocated; a texture is uploaded only if a material of a
//! drawn primitive reads it; only drawn materials occupy the material buffer; the HDR
//! readback exists once a frame asks.

use std::collections::HashMap;
use std::time::Instant;

use ash::vk;
use engine_core::image::HdrImage;
use engine_core::math::Vec3;
use engine_core::scene::{Material, Scene, SceneAsset};

use super::draw_list::{self, Item, PipelineKey, Resolved};
use super::passes::{self, gizmos::GizmoDraw, sky::SkyDraw, SceneSet};
use super::scene_gpu::SceneGpu;
use super::slots::{self, Slots, DRAW_BYTES, MAX_QUERIES};
use super::view::{
    Frame, FrameData, FrameSettings, FrameStats, Sky, SkyGradient, SkyPush, FRAMES_IN_FLIGHT,
};
use crate::camera::CameraSetup;
use crate::graph::{self, pool::Pool, FrameGraph, ImageDesc, Prior, Use};
use crate::lighting::Lighting;
use crate::material::gpu::{keywords_of, texture_mask, MaterialEditError, Materials};
use crate::material::library::{builtin, ShaderDesc, ShaderLibrary};
use crate::material::vertex::VertexLayout;
use crate::material::{Blend, Keywords, MaterialRegistry, Queue, VertexInputs};
use crate::post_fx::{FullscreenKey, GpuCache, PostStack, ViewInfo};
use crate::profile::{Profile, RenderConfig};
use crate::vk::descriptor::{texture_bindings, SetEntry};
use crate::vk::image::{upload_hdr, GpuTexture, PoolAlloc};
use crate::vk::pipeline::PipelineDesc;
use crate::vk::readback::{Readback, OUTPUT};
use crate::vk::swapchain::{Acquired, WindowTarget};
use crate::vk::{
    FullscreenPipeline, GpuContext, GpuError, GraphImage, MemoryReport, Recorder, Tracker,
};

const DEPTH: vk::Format = vk::Format::D32_SFLOAT;

/// How the renderer is built.
#[derive(Debug, Clone, Default)]
pub struct RendererOptions {
    /// Development build: unsupported materials are drawn magenta (release skips them).
    pub development: bool,
    /// Seed data for the Vulkan pipeline cache (from [`Renderer::pipeline_cache_data`] of an
    /// earlier run).
    pub pipeline_cache: Vec<u8>,
    /// The material kinds (Lit, Unlit and whatever the caller registered).
    pub materials: MaterialRegistry,
}

/// Pipelines of the scene passes, made on first use.
#[derive(Default)]
struct Pipelines {
    scene: HashMap<PipelineKey, vk::Pipeline>,
    sky: Option<(vk::PipelineLayout, vk::Pipeline)>,
    sky_equirect: Option<(vk::PipelineLayout, vk::Pipeline, vk::DescriptorSetLayout)>,
    gizmos: HashMap<(vk::Format, bool), vk::Pipeline>,
    fullscreen: HashMap<FullscreenKey, FullscreenPipeline>,
}

impl Pipelines {
    fn count(&self) -> u32 {
        (self.scene.len()
            + self.sky.is_some() as usize
            + self.sky_equirect.is_some() as usize
            + self.gizmos.len()
            + self.fullscreen.len()) as u32
    }
}

/// A scene on the GPU, ready to draw frames of.
pub struct Renderer<'a> {
    t: Tracker<'a>,
    config: RenderConfig,
    hdr_format: vk::Format,
    development: bool,
    kinds: MaterialRegistry,
    shaders: ShaderLibrary,
    materials: Materials,
    scene: SceneGpu,
    pipelines: Pipelines,
    slots: Slots,
    images: Pool<GraphImage>,
    readback: Option<Readback>,
    /// The persistent descriptor pool (set 0 per slot, material textures, the panorama).
    pool: vk::DescriptorPool,
    /// The panorama's descriptor set and image (only after `set_sky_texture`).
    panorama: Option<(vk::DescriptorSet, GpuTexture)>,
    sampler: vk::Sampler,
    post_fx: PostStack,
    /// The scene's light; edit freely between frames.
    pub lighting: Lighting,
    /// Lines for the gizmo hooks; edit freely between frames.
    pub gizmos: super::view::Gizmos,
}

impl<'a> Renderer<'a> {
    /// Uploads what `scene` draws: the meshes its nodes use, the textures their materials
    /// read, the materials they draw. Nothing is compiled until a frame needs it.
    pub fn new(
        ctx: &'a GpuContext,
        profile: &'a dyn Profile,
        asset: &SceneAsset,
        scene: &Scene,
        options: RendererOptions,
    ) -> Result<Renderer<'a>, GpuError> {
        let config = profile.config();
        let hdr_format = crate::vk::conv::hdr_info(config.hdr_format).vk;
        if !ctx.supports_attachment(hdr_format) {
            return Err(GpuError::Unsupported(format!(
                "the {} profile's HDR format {hdr_format:?} as a colour attachment",
                profile.name()
            )));
        }
        let mut t = Tracker::new(ctx);
        t.create_pipeline_cache(&options.pipeline_cache)?;
        let kinds = options.materials;

        // Which meshes the scene draws.
        let mut used: Vec<(usize, usize)> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for node in &scene.nodes {
            if let Some(m) = node.mesh.filter(|m| *m < asset.meshes.len()) {
                if seen.insert(m) {
                    for (i, p) in asset.meshes[m].primitives.iter().enumerate() {
                        if !p.indices.is_empty() {
                            used.push((m, i));
                        }
                    }
                }
            }
        }
        let mut materials = Materials::new(&mut t, asset, &used, &kinds, config.max_texture_size)?;
        // The (material, texture mask) pairs drawn: one descriptor set each.
        let default_material = Material::default();
        let mut set_keys: Vec<(usize, u8)> = Vec::new();
        for &(m, i) in &used {
            let p = &asset.meshes[m].primitives[i];
            let mi = Materials::index_of(asset, p);
            let mat = asset.materials.get(mi).unwrap_or(&default_material);
            let kind = kinds.get(materials.list[mi].kind);
            let mask = texture_mask(keywords_of(asset, mat, p).masked(kind.shader().keywords));
            if mask != 0 && !set_keys.contains(&(mi, mask)) {
                set_keys.push((mi, mask));
            }
        }
        let textured = set_keys.len() as u32;
        // Sets: a frame set per slot, the sky panorama's, the materials'.
        let pool = t.descriptor_pool(
            FRAMES_IN_FLIGHT as u32 + 1 + textured,
            &[
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::UNIFORM_BUFFER,
                    descriptor_count: FRAMES_IN_FLIGHT as u32,
                },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::STORAGE_BUFFER,
                    descriptor_count: 2 * FRAMES_IN_FLIGHT as u32,
                },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::SAMPLED_IMAGE,
                    descriptor_count: 3 * textured + 1,
                },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::SAMPLER,
                    descriptor_count: 3 * textured + 1,
                },
            ],
        )?;
        for (mi, mask) in set_keys {
            materials.material_set(&mut t, pool, asset, mi, mask)?;
        }
        let scene_gpu = SceneGpu::upload(&mut t, asset, &used, &kinds)?;
        let slots = Slots::new(&mut t, pool, materials.frame_set_layout, materials.buffer)?;
        let sampler = t.sampler(
            &vk::SamplerCreateInfo::default()
                .mag_filter(vk::Filter::LINEAR)
                .min_filter(vk::Filter::LINEAR)
                .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .max_lod(0.25),
        )?;
        let post_fx = profile.post_effects(&config);
        Ok(Renderer {
            t,
            shaders: ShaderLibrary::new(config.shader_globals.clone()),
            config,
            hdr_format,
            development: options.development,
            kinds,
            materials,
            scene: scene_gpu,
            pipelines: Pipelines::default(),
            slots,
            images: Pool::default(),
            readback: None,
            pool,
            panorama: None,
            sampler,
            post_fx,
            lighting: Lighting::from_scene(asset, scene),
            gizmos: Default::default(),
        })
    }

    /// The post-effect stack (insert, remove or configure effects between frames).
    pub fn post_fx(&mut self) -> &mut PostStack {
        &mut self.post_fx
    }

    /// The profile's configuration this renderer was built with.
    pub fn config(&self) -> &RenderConfig {
        &self.config
    }

    /// Rewrites one material's GPU data (the only time material data is written after
    /// creation). Changes that would pick another shader variant are refused.
    pub fn update_material(&mut self, id: usize, m: &Material) -> Result<(), MaterialEditError> {
        self.materials.update(&mut self.t, &self.kinds, id, m)
    }

    /// Total material bytes written to the GPU since creation.
    pub fn material_bytes_written(&self) -> u64 {
        self.materials.bytes_written
    }

    /// The shader variants compiled so far: (shader file, material keywords), sorted.
    pub fn variants(&self) -> Vec<(&'static str, Keywords)> {
        self.shaders.variants()
    }

    /// The pipeline cache's contents, to pass as [`RendererOptions::pipeline_cache`] next run.
    pub fn pipeline_cache_data(&self) -> Result<Vec<u8>, GpuError> {
        self.t.pipeline_cache_data()
    }

    /// Device memory in use by category.
    pub fn memory(&self) -> MemoryReport {
        self.t.memory_report()
    }

    /// Images the frame graph's pool has created over the renderer's life (a steady frame
    /// creates none).
    pub fn graph_images_created(&self) -> u64 {
        self.images.created
    }

    fn scene_pipeline(&mut self, key: PipelineKey) -> Result<vk::Pipeline, GpuError> {
        if let Some(p) = self.pipelines.scene.get(&key) {
            return Ok(*p);
        }
        let kind = self.kinds.get(key.kind);
        let shader = kind.shader();
        let inputs = kind.vertex_inputs();
        let k = key.keywords.masked(shader.keywords);
        let compiled = self.shaders.get(&shader, k)?;
        let module = self.t.shader(&compiled.spirv)?;
        let layout = VertexLayout::of(k);
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: 4 * layout.floats() as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let (_, pipeline_layout) = self.materials.layout_for(&mut self.t, texture_mask(k))?;
        let mut attributes = layout.attributes();
        if inputs == VertexInputs::PositionOnly {
            attributes.truncate(1);
        }
        let p = self.t.simple_pipeline(&PipelineDesc {
            bindings: &bindings,
            attributes: &attributes,
            blend: key.state.blend,
            depth_write: key.state.depth_write,
            dynamic_cull: true,
            ..PipelineDesc::new(module, pipeline_layout, self.hdr_format, Some(DEPTH))
        })?;
        self.pipelines.scene.insert(key, p);
        Ok(p)
    }

    /// Uploads an equirectangular HDR panorama for [`Sky::Equirect`] (replacing an earlier
    /// one; waits for the GPU), halved down to the profile's maximum texture size.
    pub fn set_sky_texture(&mut self, image: &HdrImage) -> Result<(), GpuError> {
        self.t.ctx.wait_idle()?;
        let (_, _, set_layout) = self.sky_equirect_pipeline()?;
        let tex = upload_hdr(&mut self.t, image, self.config.max_texture_size)?;
        let set = match &self.panorama {
            Some((s, _)) => *s,
            None => self.t.allocate_set(self.pool, set_layout)?,
        };
        self.t.write_set(
            set,
            &[
                (
                    0,
                    SetEntry::Image(tex.view, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
                ),
                (1, SetEntry::Sampler(tex.sampler)),
            ],
        );
        // The previous panorama is no longer referenced (the set now points at the new one and
        // the device is idle): free its memory.
        if let Some((_, old)) = self.panorama.replace((set, tex)) {
            self.t.release_image(old.image, old.view, true);
        }
        Ok(())
    }

    fn sky_equirect_pipeline(
        &mut self,
    ) -> Result<(vk::PipelineLayout, vk::Pipeline, vk::DescriptorSetLayout), GpuError> {
        if let Some(s) = self.pipelines.sky_equirect {
            return Ok(s);
        }
        let set_layout = self.t.set_layout(&texture_bindings(0))?;
        let (layout, pipeline) =
            self.background_pipeline(&builtin::SKY_EQUIRECT, Some(set_layout))?;
        self.pipelines.sky_equirect = Some((layout, pipeline, set_layout));
        Ok((layout, pipeline, set_layout))
    }

    fn sky_pipeline(&mut self) -> Result<(vk::PipelineLayout, vk::Pipeline), GpuError> {
        if let Some(s) = self.pipelines.sky {
            return Ok(s);
        }
        let made = self.background_pipeline(&builtin::SKY, None)?;
        self.pipelines.sky = Some(made);
        Ok(made)
    }

    /// A full-screen pipeline drawn at the far plane behind the opaque pass (the skies):
    /// [`SkyPush`] as fragment push constants, an optional set 0, depth test LESS_OR_EQUAL
    /// without writes.
    fn background_pipeline(
        &mut self,
        shader: &ShaderDesc,
        set_layout: Option<vk::DescriptorSetLayout>,
    ) -> Result<(vk::PipelineLayout, vk::Pipeline), GpuError> {
        let compiled = self.shaders.get(shader, Keywords::NONE)?;
        let module = self.t.shader(&compiled.spirv)?;
        let ranges = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::FRAGMENT,
            offset: 0,
            size: std::mem::size_of::<SkyPush>() as u32,
        }];
        let set_layouts: Vec<_> = set_layout.into_iter().collect();
        let layout = self.t.layout(
            &vk::PipelineLayoutCreateInfo::default()
                .set_layouts(&set_layouts)
                .push_constant_ranges(&ranges),
        )?;
        let pipeline = self.t.simple_pipeline(&PipelineDesc {
            depth_write: false,
            depth_compare: vk::CompareOp::LESS_OR_EQUAL,
            ..PipelineDesc::new(module, layout, self.hdr_format, Some(DEPTH))
        })?;
        Ok((layout, pipeline))
    }

    /// The gizmo line pipeline into `format`, depth-tested when `depth` (made on first use).
    fn gizmo_pipeline(
        &mut self,
        format: vk::Format,
        depth: bool,
    ) -> Result<vk::Pipeline, GpuError> {
        if let Some(p) = self.pipelines.gizmos.get(&(format, depth)) {
            return Ok(*p);
        }
        let compiled = self.shaders.get(&builtin::GIZMO, Keywords::NONE)?;
        let module = self.t.shader(&compiled.spirv)?;
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: 28,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attributes = [
            vk::VertexInputAttributeDescription {
                location: 0,
                binding: 0,
                format: vk::Format::R32G32B32_SFLOAT,
                offset: 0,
            },
            vk::VertexInputAttributeDescription {
                location: 1,
                binding: 0,
                format: vk::Format::R32G32B32A32_SFLOAT,
                offset: 12,
            },
        ];
        let layout = self.materials.layouts[&0].1;
        let p = self.t.simple_pipeline(&PipelineDesc {
            bindings: &bindings,
            attributes: &attributes,
            blend: Blend::Alpha,
            depth_write: false,
            depth_compare: vk::CompareOp::LESS_OR_EQUAL,
            topology: vk::PrimitiveTopology::LINE_LIST,
            ..PipelineDesc::new(module, layout, format, depth.then_some(DEPTH))
        })?;
        self.pipelines.gizmos.insert((format, depth), p);
        Ok(p)
    }

    /// The gizmo vertices of this frame (before-FX lines first) and the two counts.
    fn gizmo_bytes(&self) -> Option<(Vec<u8>, u32, u32)> {
        let (before, after) = (self.gizmos.before_fx.len(), self.gizmos.after_fx.len());
        if before + after == 0 {
            return None;
        }
        let mut bytes: Vec<u8> = Vec::with_capacity((before + after) * 56);
        for l in self.gizmos.before_fx.iter().chain(&self.gizmos.after_fx) {
            for p in [l.a, l.b] {
                for f in p.to_array().iter().chain(&l.color) {
                    let f = if f.is_finite() { *f } else { 0.0 };
                    bytes.extend_from_slice(&f.to_le_bytes());
                }
            }
        }
        Some((bytes, 2 * before as u32, 2 * after as u32))
    }

    /// The offscreen output and readbacks for `width` × `height` (remade when the size
    /// changes), with the HDR readback when `read_hdr`.
    fn ensure_readback(&mut self, width: u32, height: u32, read_hdr: bool) -> Result<(), GpuError> {
        if self
            .readback
            .as_ref()
            .is_some_and(|r| r.extent() != (width, height))
        {
            self.t.ctx.wait_idle()?;
            if let Some(r) = self.readback.take() {
                r.release(&mut self.t);
            }
        }
        if self.readback.is_none() {
            self.readback = Some(Readback::new(&mut self.t, width, height)?);
        }
        if read_hdr {
            let format = self.config.hdr_format;
            let r = self.readback.as_mut().expect("made above");
            r.hdr_buffer(&mut self.t, format)?;
        }
        Ok(())
    }

    /// Renders `scene` into a window: acquires a swapchain image, draws the frame at the
    /// swapchain's extent (the settings' size is ignored), presents. Returns None, drawing
    /// nothing, while the window has nothing to present to (minimised). Does not wait for the
    /// GPU: up to [`FRAMES_IN_FLIGHT`] frames are in flight.
    pub fn render_to_window(
        &mut self,
        asset: &SceneAsset,
        scene: &Scene,
        camera: &CameraSetup,
        settings: &FrameSettings,
        window: &mut WindowTarget<'_>,
    ) -> Result<Option<FrameStats>, GpuError> {
        let Some((mut stats, _slot, acquired)) =
            self.frame(asset, scene, camera, settings, Some(window))?
        else {
            return Ok(None);
        };
        if let Some(a) = acquired {
            window.present(&a)?;
        }
        stats.memory = self.memory();
        Ok(Some(stats))
    }

    /// Renders `scene` (the one this renderer was built for; node transforms may have changed)
    /// from `camera` into the offscreen output and reads the result back.
    pub fn render(
        &mut self,
        asset: &SceneAsset,
        scene: &Scene,
        camera: &CameraSetup,
        settings: &FrameSettings,
    ) -> Result<Frame, GpuError> {
        let (width, height) = (settings.width.max(1), settings.height.max(1));
        let (mut stats, slot, _) = self
            .frame(asset, scene, camera, settings, None)?
            .ok_or_else(|| GpuError::Unsupported("an offscreen frame drew nothing".into()))?;
        // Offscreen: the caller wants the pixels, so wait for this frame.
        self.t.wait_fence(self.slots.slots[slot].fence)?;
        self.read_timestamps(slot, &mut stats)?;
        let rb = self
            .readback
            .as_ref()
            .expect("offscreen frames have readbacks");
        let hdr_format = settings.read_hdr.then_some(self.config.hdr_format);
        let (ldr, hdr_pixels) = rb.read(&mut self.t, hdr_format)?;
        stats.memory = self.memory();
        Ok(Frame {
            hdr: HdrImage {
                width: if settings.read_hdr { width } else { 0 },
                height: if settings.read_hdr { height } else { 0 },
                pixels: hdr_pixels,
            },
            ldr,
            stats,
        })
    }

    /// Per-pass GPU times of the frame in `slot` (its fence was waited).
    fn read_timestamps(&mut self, slot: usize, stats: &mut FrameStats) -> Result<(), GpuError> {
        let Some(pool) = self.slots.slots[slot].timestamps else {
            return Ok(());
        };
        let Some(last) = self.slots.last_queries.get(slot).cloned().flatten() else {
            return Ok(());
        };
        let ticks = self.t.query_ticks(pool, last.count)?;
        let period = self.t.timestamp_period();
        let ms = |a: u32, b: u32| {
            ticks[b as usize].saturating_sub(ticks[a as usize]) as f64 * period / 1e6
        };
        let Some(start) = last.start else {
            return Ok(());
        };
        let mut prev = start;
        for (name, q) in &last.passes {
            if let Some(q) = *q {
                stats.pass_gpu_ms.push((name, ms(prev, q)));
                prev = q;
            }
        }
        if let Some(q) = last.scene_end {
            stats.gpu_ms = Some(ms(start, q));
        }
        if let Some(q) = last.end {
            stats.gpu_frame_ms = Some(ms(start, q));
        }
        Ok(())
    }

    /// Builds, records and submits one frame into the offscreen output (`window` None) or an
    /// acquired swapchain image. Returns the stats, the frame slot used and the acquired
    /// image, or None when the window has nothing to present to.
    #[allow(clippy::type_complexity)]
    fn frame(
        &mut self,
        asset: &SceneAsset,
        scene: &Scene,
        camera: &CameraSetup,
        settings: &FrameSettings,
        mut window: Option<&mut WindowTarget<'_>>,
    ) -> Result<Option<(FrameStats, usize, Option<Acquired>)>, GpuError> {
        let started = Instant::now();
        let (width, height) = match window.as_deref_mut() {
            // Remade first if the window changed; minimised: nothing to do.
            Some(w) => match w.refresh()? {
                Some(e) => e,
                None => return Ok(None),
            },
            None => (settings.width.max(1), settings.height.max(1)),
        };
        if window.is_none() {
            self.ensure_readback(width, height, settings.read_hdr)?;
        }
        let mut stats = FrameStats {
            material_bytes_written: self.materials.take_written(),
            ..Default::default()
        };
        let items = draw_list::collect(
            asset,
            scene,
            camera,
            &self.scene.prims,
            &self.materials.list,
            &self.kinds,
            self.development,
            &mut stats,
        );
        if items.len() as u32 > self.slots.capacity {
            let capacity = (items.len() as u32).next_power_of_two();
            self.slots
                .grow(&mut self.t, capacity, self.materials.buffer)?;
        }
        let slot = self.slots.next;
        self.slots.next = (self.slots.next + 1) % FRAMES_IN_FLIGHT;
        let base_instance = slot as u32 * self.slots.capacity;

        // Pipelines (created on first use) and batches. The resolver borrows the renderer
        // mutably; the geometry tables it does not touch are moved out meanwhile.
        let prims = std::mem::take(&mut self.scene.prims);
        let geometry = std::mem::take(&mut self.scene.geometry);
        let batched = {
            let mut resolve = |item: &Item| -> Result<Resolved, GpuError> {
                let pipeline = self.scene_pipeline(item.key)?;
                let shader = self.kinds.get(item.key.kind).shader();
                let mask = texture_mask(item.key.keywords.masked(shader.keywords));
                Ok(Resolved {
                    pipeline,
                    layout: self.materials.layouts[&mask].1,
                    material_set: self.materials.sets.get(&(item.material, mask)).copied(),
                    gpu_material: self.materials.list[item.material].slot.unwrap_or(0),
                })
            };
            draw_list::batch(&items, base_instance, &prims, &geometry, &mut resolve)
        };
        self.scene.prims = prims;
        self.scene.geometry = geometry;
        let (batches, records) = batched?;
        // A camera that is not finite sees nothing: no objects (culled) and no sky.
        let camera_ok = (camera.proj * camera.view).is_finite() && camera.position.is_finite();
        let sky = match settings.sky.filter(|_| camera_ok) {
            Some(Sky::Gradient(g)) => {
                let (layout, pipeline) = self.sky_pipeline()?;
                Some(SkyDraw {
                    pipeline,
                    layout,
                    panorama: None,
                    push: sky_push(camera, g),
                })
            }
            Some(Sky::Equirect) => {
                let set = self.panorama.as_ref().map(|p| p.0).ok_or_else(|| {
                    GpuError::Unsupported(
                        "Sky::Equirect before Renderer::set_sky_texture gave a panorama".into(),
                    )
                })?;
                let (layout, pipeline, _) = self.sky_equirect_pipeline()?;
                let black = SkyGradient {
                    zenith: [0.0; 3],
                    horizon: [0.0; 3],
                    ground: [0.0; 3],
                };
                Some(SkyDraw {
                    pipeline,
                    layout,
                    panorama: Some(set),
                    push: sky_push(camera, black),
                })
            }
            None => None,
        };
        stats.textures = self.materials.textures.len() as u32;
        stats.draws = batches.len() as u32;
        stats.instances = items.len() as u32;

        // The slot's previous frame must be done before its memory is rewritten.
        let (cb, fence, frame_ubo, set0, timestamps, transient) = {
            let s = &self.slots.slots[slot];
            (
                s.cb,
                s.fence,
                s.frame_ubo,
                s.set0,
                s.timestamps,
                s.transient,
            )
        };
        self.t.wait_fence(fence)?;
        let acquired = match window.as_deref_mut() {
            Some(w) => match w.acquire(slot)? {
                Some(a) if w.extent() == Some((width, height)) => Some(a),
                // Remade at another size while acquiring (or minimised): draw next time.
                _ => return Ok(None),
            },
            None => None,
        };
        self.t.reset_pool(transient)?;
        slots::write(
            &mut self.t,
            self.slots.ring,
            (base_instance as u64 * DRAW_BYTES) as usize,
            bytemuck::cast_slice(&records),
        )?;
        let constants = frame_data(camera, &self.lighting);
        slots::write(&mut self.t, frame_ubo, 0, bytemuck::bytes_of(&constants))?;
        let gizmos = match self.gizmo_bytes() {
            Some((bytes, before, after)) => {
                let vb = self.slots.write_gizmos(&mut self.t, slot, &bytes)?;
                Some((vb, before, after))
            }
            None => None,
        };

        let (output, output_format) = match (&acquired, window.as_deref()) {
            (Some(a), Some(w)) => (
                GraphImage::new(a.image, a.view, w.format, (width, height)),
                w.format,
            ),
            _ => (
                self.readback
                    .as_ref()
                    .expect("offscreen readback")
                    .output
                    .clone(),
                OUTPUT,
            ),
        };
        let frame_layout = self.materials.layouts[&0].1;
        let gizmo_before = match gizmos {
            Some((vb, n, _)) if n > 0 => Some(GizmoDraw {
                pipeline: self.gizmo_pipeline(self.hdr_format, true)?,
                layout: frame_layout,
                set0,
                vertices: vb,
                first: 0,
                count: n,
            }),
            _ => None,
        };
        let gizmo_after = match gizmos {
            Some((vb, before, n)) if n > 0 => Some(GizmoDraw {
                pipeline: self.gizmo_pipeline(output_format, false)?,
                layout: frame_layout,
                set0,
                vertices: vb,
                first: before,
                count: n,
            }),
            _ => None,
        };

        // The frame graph, in the design's order.
        let mut g = FrameGraph::new((width, height));
        let hdr = g.create(ImageDesc::view("hdr colour", self.hdr_format));
        let depth = g.create(ImageDesc::view("depth", DEPTH));
        let scene_set = SceneSet {
            set0,
            layout: frame_layout,
        };
        let mut queues: [Vec<_>; 3] = Default::default();
        for b in batches {
            let q = match b.queue {
                Queue::Opaque => 0,
                Queue::Transparent => 1,
                Queue::Unsupported => 2,
            };
            queues[q].push(b);
        }
        let [opaque, transparent, unsupported] = queues;
        passes::opaque::add(&mut g, hdr, depth, settings.background, opaque, scene_set);
        if let Some(sky) = sky {
            passes::sky::add(&mut g, hdr, depth, sky);
        }
        passes::transparent::add(&mut g, hdr, depth, transparent, scene_set);
        passes::unsupported::add(&mut g, hdr, depth, unsupported, scene_set);
        if let Some(d) = gizmo_before {
            passes::gizmos::before_fx(&mut g, hdr, depth, d);
        }
        let scene_passes = g.passes.len();
        let prior = if acquired.is_some() {
            // The acquire semaphore is waited at colour output.
            Prior::discard(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
        } else {
            // Read by the previous frame's copy.
            Prior::discard(vk::PipelineStageFlags2::COPY)
        };
        let out = g.import("output", output, prior);
        let view = ViewInfo {
            width,
            height,
            exposure: if settings.exposure.is_finite() {
                settings.exposure
            } else {
                1.0
            },
            hdr_format: self.hdr_format,
            output_format,
            encode_srgb: !crate::vk::conv::is_srgb(output_format),
        };
        {
            let mut gpu = GpuCache {
                t: &mut self.t,
                shaders: &mut self.shaders,
                pipelines: &mut self.pipelines.fullscreen,
            };
            self.post_fx
                .plan(&mut g, &mut gpu, &view, hdr, depth, out)?;
        }
        if let Some(d) = gizmo_after {
            passes::gizmos::after_fx(&mut g, out, d);
        }
        let readback = acquired.is_none();
        if readback {
            g.output(out, Use::CopySrc);
            if settings.read_hdr {
                g.output(hdr, Use::CopySrc);
            }
        } else {
            g.output(out, Use::Present);
        }
        let compile_start = Instant::now();
        let compiled = g.compile()?;
        stats.graph_ms = compile_start.elapsed().as_secs_f64() * 1e3;
        stats.passes = compiled.pass_names();
        stats.culled_passes = compiled.culled.clone();
        stats.pipelines = self.pipelines.count();
        stats.variants = self.shaders.compiles();

        let pooled = self
            .images
            .acquire(&compiled.transients, &mut PoolAlloc { t: &mut self.t })?;
        let images = graph::resolve(&g, pooled);
        self.t
            .begin_frame(cb, timestamps.map(|p| (p, MAX_QUERIES)))?;
        let mut rec = Recorder {
            t: &self.t,
            cb,
            sets: transient,
            sampler: self.sampler,
            timestamps,
            max_queries: MAX_QUERIES,
            queries: 0,
        };
        let (start, timed) = graph::execute(g, &compiled, &images, &mut rec)?;
        if readback {
            let rb = self.readback.as_ref().expect("offscreen readback");
            if let Some(img) = images[out.0 as usize].as_ref() {
                rec.copy_to_buffer(img, rb.buffer);
            }
            if let (true, Some(b), Some(img)) =
                (settings.read_hdr, rb.hdr, images[hdr.0 as usize].as_ref())
            {
                rec.copy_to_buffer(img, b);
            }
        }
        let end = rec.timestamp();
        if readback {
            rec.copies_to_host();
        }
        let count = rec.queries;
        let scene_end = compiled
            .passes
            .iter()
            .zip(&timed)
            .filter(|(p, _)| p.index < scene_passes)
            .filter_map(|(_, (_, q))| *q)
            .next_back();
        self.slots.last_queries[slot] = Some(super::slots::Queries {
            start,
            passes: timed,
            scene_end,
            end,
            count,
        });
        // Reset only now: an error anywhere above leaves the fence signalled, so the next
        // frame on this slot does not wait forever.
        self.t.reset_fence(fence)?;
        self.t.submit_frame(
            cb,
            fence,
            acquired.as_ref().map(|a| a.ready),
            acquired.as_ref().map(|a| a.done),
        )?;
        stats.cpu_ms = started.elapsed().as_secs_f64() * 1e3;
        Ok(Some((stats, slot, acquired)))
    }
}

/// The sky's push constants: the inverse view-projection and the gradient's colours.
fn sky_push(camera: &CameraSetup, g: SkyGradient) -> SkyPush {
    let c = |v: [f32; 3]| [v[0], v[1], v[2], 1.0];
    SkyPush {
        inv_view_proj: (camera.proj * camera.view).inverse().to_cols_array(),
        zenith: c(g.zenith),
        horizon: c(g.horizon),
        ground: c(g.ground),
    }
}

/// The frame constants of `camera` under `lighting`.
fn frame_data(camera: &CameraSetup, lighting: &Lighting) -> FrameData {
    let (to_light, radiance) = match lighting.sun {
        Some(s) => (s.to_light(), s.radiance_scale()),
        None => (Vec3::Y, Vec3::ZERO),
    };
    let mut sh = [[0.0; 4]; 9];
    for (o, c) in sh.iter_mut().zip(lighting.ambient.coefficients) {
        let c = if c.is_finite() { c } else { Vec3::ZERO };
        *o = c.extend(0.0).to_array();
    }
    FrameData {
        view_proj: (camera.proj * camera.view).to_cols_array(),
        camera_pos: camera.position.extend(1.0).to_array(),
        to_light: to_light.extend(0.0).to_array(),
        light: radiance.extend(0.0).to_array(),
        sh,
    }
}
