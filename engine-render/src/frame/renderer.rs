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

use std::collections::{HashMap, VecDeque};
use std::time::Instant;

use ash::vk;
use engine_core::image::HdrImage;
use engine_core::math::Vec3;
use engine_core::scene::{Material, Scene, SceneAsset};

use super::draw_list::{self, Item, PipelineKey, Resolved};
use super::lights_gpu::LightsGpu;
use super::passes::{self, gizmos::GizmoDraw, sky::SkyDraw, SceneSet};
use super::prepared::{prepare_scene, PreparedScene};
use super::scene_gpu::SceneGpu;
use super::shadow_plan::{self, PlanInput, ShadowedSun};
use super::shadows_gpu::{CasterKey, ShadowData, ShadowsGpu, SHADOW_FORMAT};
use super::slots::{self, Slots, DRAW_BYTES, MAX_QUERIES};
use super::view::{
    Frame, FrameData, FrameSettings, FrameStats, Sky, SkyGradient, SkyPush, FRAMES_IN_FLIGHT,
};
use crate::camera::CameraSetup;
use crate::graph::{self, pool::Pool, FrameGraph, ImageDesc, Prior, Use};
use crate::lighting::punctual::{PunctualLight, MAX_LIGHTS};
use crate::lighting::shadow_units::{importance, ShadowUnits, UnitRequest};
use crate::lighting::Lighting;
use crate::material::gpu::{texture_mask, Layouts, MaterialEditError, Materials, LIGHTMAP_SLOT};
use crate::material::library::{builtin, ShaderDesc, ShaderLibrary};
use crate::material::vertex::VertexLayout;
use crate::material::{Blend, Keyword, Keywords, MaterialRegistry, Queue, VertexInputs};
use crate::post_fx::{
    FullscreenKey, GpuCache, PersistentImages, PostFxSettings, PostStack, ViewInfo,
};
use crate::profile::{Profile, RenderConfig};
use crate::vk::background::{PipelineDone, PipelineQueue, PipelineRequest};
use crate::vk::descriptor::{texture_bindings, SetEntry};
use crate::vk::image::{upload_hdr, upload_hdr_as, GpuTexture, PoolAlloc};
use crate::vk::pipeline::{PipelineDesc, PipelineSpec};
use crate::vk::readback::{Readback, OUTPUT};
use crate::vk::swapchain::{Acquired, WindowTarget};
use crate::vk::upload::{fill, Job, Recorded};
use crate::vk::{
    FullscreenPipeline, GpuContext, GpuError, GraphImage, MemoryReport, Recorder, Tracker,
};

const DEPTH: vk::Format = vk::Format::D32_SFLOAT;

/// The post effects' view of the renderer's GPU objects for frame slot `$slot` (a macro: it
/// borrows the renderer's fields one by one, so `self.post_fx` stays usable beside it).
macro_rules! post_gpu {
    ($r:ident, $slot:expr) => {
        GpuCache {
            t: &mut $r.t,
            shaders: &mut $r.shaders,
            pipelines: &mut $r.pipelines.fullscreen,
            persistent: &mut $r.post_images,
            buffers: &mut $r.post_buffers,
            slot: $slot,
        }
    };
}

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
    /// MSAA samples per pixel of the scene passes (0 or 1: none; 2 or 4), resolved before
    /// the post effects. The profile caps it (`RenderConfig::max_msaa`: pc 4, switch 2) and
    /// the device must support it (lavapipe: 4), else `Renderer::new` says so.
    pub msaa: u32,
}

/// Pipelines of the scene passes, made on first use.
#[derive(Default)]
struct Pipelines {
    scene: HashMap<PipelineKey, vk::Pipeline>,
    sky: Option<(vk::PipelineLayout, vk::Pipeline)>,
    sky_equirect: Option<(vk::PipelineLayout, vk::Pipeline, vk::DescriptorSetLayout)>,
    sky_backdrop: Option<(vk::PipelineLayout, vk::Pipeline)>,
    /// The set layout of the sky image (a texture and its sampler), shared by both skies
    /// that sample it.
    sky_texture_layout: Option<vk::DescriptorSetLayout>,
    gizmos: HashMap<(vk::Format, bool), vk::Pipeline>,
    fullscreen: HashMap<FullscreenKey, FullscreenPipeline>,
}

impl Pipelines {
    fn count(&self) -> u32 {
        (self.scene.len()
            + self.sky.is_some() as usize
            + self.sky_equirect.is_some() as usize
            + self.sky_backdrop.is_some() as usize
            + self.gizmos.len()
            + self.fullscreen.len()) as u32
    }
}

/// A scene slot of a renderer (returned by `add_scene` / `add_prepared`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SceneId(pub(crate) u32);

/// One scene of a frame: the renderer's slot, and the asset and scene whose node transforms
/// are drawn (the ones the slot was made from).
#[derive(Clone, Copy)]
pub struct WorldScene<'s> {
    pub id: SceneId,
    pub asset: &'s SceneAsset,
    pub scene: &'s Scene,
}

/// A (primitive, material) of a scene slot: (slot, (mesh, primitive), material).
type DrawRef = (u32, (usize, usize), usize);

/// One scene's GPU data.
struct SceneSlot {
    materials: Materials,
    gpu: SceneGpu,
    /// Its set-1 (material textures) and set-0 sets.
    pool: vk::DescriptorPool,
    /// Set 0 per frame slot: frame constants, ring, this scene's materials.
    set0: Vec<vk::DescriptorSet>,
    /// Uploads still to do (a streamed scene is drawn once they are done).
    jobs: VecDeque<Job>,
    /// Per material of its asset: its content identity (see `PreparedScene`).
    material_content: Vec<u128>,
    /// Primitives whose content (geometry and material) another scene slot also has: drawn
    /// from that slot's data, so that equal objects of different scenes are one instanced draw.
    aliases: HashMap<((usize, usize), usize), DrawRef>,
    /// Pipelines of a streamed scene the background compiler is still making (it is drawn
    /// once they and its uploads are done).
    awaiting: Vec<Pending>,
    /// Why a pipeline it needs could not be made (it is then never drawn; the others are).
    failed: Option<GpuError>,
    /// Its LOD groups' levels and cross-fades between frames.
    lod: super::lod::LodStates,
}

impl SceneSlot {
    /// Uploads done and pipelines made: the scene is drawn.
    fn drawable(&self) -> bool {
        self.jobs.is_empty() && self.awaiting.is_empty() && self.failed.is_none()
    }
}

/// Scenes on the GPU, ready to draw frames of.
pub struct Renderer<'a> {
    /// Requests to the background pipeline compiler (first: it drops before the tracker, so
    /// that the pipeline cache outlives every request that uses it).
    background: PipelineQueue<'a>,
    /// Background requests in flight: tag → pipeline.
    compiling: HashMap<u64, Pending>,
    next_tag: u64,
    t: Tracker<'a>,
    config: RenderConfig,
    hdr_format: vk::Format,
    development: bool,
    kinds: MaterialRegistry,
    shaders: ShaderLibrary,
    layouts: Layouts,
    scenes: Vec<Option<SceneSlot>>,
    pipelines: Pipelines,
    slots: Slots,
    images: Pool<GraphImage>,
    readback: Option<Readback>,
    /// The renderer's own descriptor pool (the panorama's set, set 0 for gizmos without scenes).
    pool: vk::DescriptorPool,
    /// The panorama's descriptor set and image (only after `set_sky_texture`).
    panorama: Option<(vk::DescriptorSet, GpuTexture)>,
    /// Set 0 per frame slot for frames with no scene (gizmos), with its one-block material
    /// buffer; made when first needed.
    fallback_set0: Option<(Vec<vk::DescriptorSet>, vk::Buffer)>,
    /// The staging ring of streamed uploads (per frame: the budget, or what is pending if less;
    /// × frames in flight) and its per-frame size, made when first needed and freed once no
    /// frame in flight uses it.
    staging: Option<(vk::Buffer, usize, u64)>,
    /// Frames since the ring was last used.
    staging_idle: usize,
    sampler: vk::Sampler,
    post_fx: PostStack,
    /// MSAA samples of the scene passes (1: none).
    msaa: u32,
    /// The post-FX settings the stack was last configured with (exposure included).
    post_settings: PostFxSettings,
    /// Images post effects keep across frames (the colour LUT).
    post_images: PersistentImages,
    post_buffers: crate::post_fx::PostBuffers,
    /// Auto exposure's histogram pipeline and per-slot buffers (made when it is first on),
    /// and the EV100 the adaptation stands at.
    auto_exposure: Option<crate::post_fx::auto_exposure::AutoExposureGpu>,
    adapted_ev: Option<f32>,
    last_frame_at: Option<Instant>,
    /// The seconds auto exposure adapts by per frame: None measures the time between
    /// frames; Some makes it deterministic (tests, replays, a fixed-step game loop).
    pub exposure_dt: Option<f32>,
    /// The scene's light; edit freely between frames.
    pub lighting: Lighting,
    /// The frame's point and spot lights, world space (the scene's, for a renderer made with
    /// `new`); edit freely between frames. Objects they reach draw with a variant that adds
    /// them; at most `MAX_LIGHTS` are drawn.
    pub lights: Vec<PunctualLight>,
    /// Their GPU side, made at the first frame that draws an object they reach.
    lights_gpu: Option<LightsGpu>,
    /// How directional shadows are cascaded (the count starts at the profile's); edit
    /// freely between frames.
    pub shadow_cascades: crate::lighting::cascades::CascadeSettings,
    /// Where the directional shadows' tiles go (the profile's `shadow_fit`); replace freely
    /// between frames.
    pub shadow_fit: std::sync::Arc<dyn crate::lighting::cascades::ShadowFit>,
    /// Fit the directional cascades to this camera instead of the frame's (freezes them
    /// while the view moves: for debugging a fit, or for seeing one fit from elsewhere).
    pub shadow_camera: Option<CameraSetup>,
    /// The directional shadow atlas and what goes with it, made at the first frame that
    /// draws a receiver under a shadowed directional light.
    shadows_gpu: Option<ShadowsGpu>,
    /// Frames since the directional and the unit atlas were last used (each is freed after
    /// a few).
    shadow_idle: [usize; 2],
    /// Who holds which of the 16 shadow units, between frames.
    shadow_units: ShadowUnits,
    /// Lines for the gizmo hooks; edit freely between frames.
    pub gizmos: super::view::Gizmos,
}

impl<'a> Renderer<'a> {
    /// A renderer for `scene`, uploaded at once: the meshes its nodes use, the textures their
    /// materials read, the materials they draw. Nothing is compiled until a frame needs it.
    pub fn new(
        ctx: &'a GpuContext,
        profile: &'a dyn Profile,
        asset: &SceneAsset,
        scene: &Scene,
        options: RendererOptions,
    ) -> Result<Renderer<'a>, GpuError> {
        let mut r = Renderer::empty(ctx, profile, options)?;
        r.add_scene(asset, scene)?;
        r.lighting = Lighting::from_scene(asset, scene)?;
        r.lights = crate::lighting::punctual::lights_of(asset, scene)?;
        Ok(r)
    }

    /// A renderer with no scene (add them with `add_scene` or `add_prepared`).
    pub fn empty(
        ctx: &'a GpuContext,
        profile: &'a dyn Profile,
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
        let layouts = Layouts::new(&mut t)?;
        let slots = Slots::new(&mut t)?;
        // The frame-global sets (one per frame in flight) and one image-and-sampler set.
        let pool = t.descriptor_pool(1 + FRAMES_IN_FLIGHT as u32, &pool_sizes(1, 1))?;
        let sampler = t.sampler(
            &vk::SamplerCreateInfo::default()
                .mag_filter(vk::Filter::LINEAR)
                .min_filter(vk::Filter::LINEAR)
                .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .max_lod(0.25),
        )?;
        let msaa = options.msaa.max(1);
        if !matches!(msaa, 1 | 2 | 4) || msaa > config.max_msaa.max(1) {
            return Err(GpuError::Unsupported(format!(
                "{msaa}x MSAA: the {} profile allows 1x{}",
                profile.name(),
                match config.max_msaa {
                    4 => " to 4x (2x, 4x)",
                    2 => " or 2x",
                    _ => " only",
                }
            )));
        }
        if !ctx.supports_samples(msaa) {
            return Err(GpuError::Unsupported(format!(
                "{msaa}x MSAA on {} (its attachments do not allow that sample count)",
                ctx.device_name
            )));
        }
        let mut post_fx = profile.post_effects(&config);
        post_fx.configure(&PostFxSettings::none(), &config.post);
        Ok(Renderer {
            background: PipelineQueue::new(ctx),
            compiling: HashMap::new(),
            next_tag: 0,
            t,
            shaders: ShaderLibrary::new(config.globals().map_err(|e| {
                GpuError::Unsupported(format!("the {} profile's {e}", profile.name()))
            })?),
            shadow_cascades: crate::lighting::cascades::CascadeSettings {
                count: config.shadows.cascades,
                ..Default::default()
            },
            shadow_fit: profile.shadow_fit(&config),
            shadows_gpu: None,
            shadow_camera: None,
            shadow_idle: [0; 2],
            shadow_units: ShadowUnits::new(),
            config,
            hdr_format,
            development: options.development,
            kinds: options.materials,
            layouts,
            scenes: Vec::new(),
            pipelines: Pipelines::default(),
            slots,
            images: Pool::default(),
            readback: None,
            pool,
            panorama: None,
            fallback_set0: None,
            staging: None,
            staging_idle: 0,
            sampler,
            post_fx,
            msaa,
            post_settings: PostFxSettings::none(),
            post_images: PersistentImages::default(),
            post_buffers: Default::default(),
            auto_exposure: None,
            adapted_ev: None,
            last_frame_at: None,
            exposure_dt: None,
            lighting: Lighting {
                sun: Some(crate::lighting::brdf::DirectionalLight::default_sun()),
                more_suns: [None; crate::lighting::MAX_DIRECTIONAL - 1],
                shadows: [crate::lighting::punctual::ShadowSettings::none();
                    crate::lighting::MAX_DIRECTIONAL],
                ambient: crate::lighting::brdf::AmbientSh::constant(Vec3::splat(
                    crate::lighting::DEFAULT_AMBIENT,
                )),
                masks: [None; crate::lighting::MAX_DIRECTIONAL],
            },
            gizmos: Default::default(),
            lights: Vec::new(),
            lights_gpu: None,
        })
    }

    /// The material kinds this renderer was built with (to prepare scenes for it).
    pub fn kinds(&self) -> &MaterialRegistry {
        &self.kinds
    }

    /// Uploads `scene` at once (one submission; waits for it) and returns its slot.
    pub fn add_scene(&mut self, asset: &SceneAsset, scene: &Scene) -> Result<SceneId, GpuError> {
        let p = prepare_scene(asset, scene, &self.config, &self.kinds)?;
        self.add_prepared(p, false)
    }

    /// Creates the GPU objects of a prepared scene and uploads its bytes: at once (`streamed`
    /// false), or at most the profile's `upload_budget` bytes per frame through the staging
    /// ring, recorded in the frames themselves. A streamed scene's pipelines that do not exist
    /// yet are made by the background compiler meanwhile (its first frame compiles nothing);
    /// it is drawn from the frame that records its last upload on, once they are made.
    pub fn add_prepared(&mut self, p: PreparedScene, streamed: bool) -> Result<SceneId, GpuError> {
        let textured = p.set_keys.len() as u32;
        // One image and one sampler per texture a set holds (its mask's bits).
        let images = p
            .set_keys
            .iter()
            .map(|k| k.1.count_ones() + (k.1 >> LIGHTMAP_SLOT & 1) as u32)
            .sum::<u32>()
            .max(1);
        let pool = self.t.descriptor_pool(
            FRAMES_IN_FLIGHT as u32 + textured,
            &pool_sizes(images, images),
        )?;
        let mut jobs = VecDeque::new();
        let mut materials = Materials::new(&mut self.t, p.materials, &p.blocks)?;
        for tex in p.textures {
            let (g, levels) =
                self.t
                    .texture(&tex.name, tex.width, tex.height, tex.srgb, &tex.sampler)?;
            materials.textures.insert(tex.texture, g);
            jobs.push_back(Job::Texture {
                image: g.image,
                width: tex.width,
                height: tex.height,
                levels,
                pixels: tex.pixels,
                rows_done: 0,
            });
        }
        if let Some(image) = &p.lightmap {
            materials.lightmap = Some(upload_hdr_as(
                &mut self.t,
                "lightmap",
                image,
                self.config.max_texture_size,
                vk::SamplerAddressMode::CLAMP_TO_EDGE,
            )?);
        }
        if let Some(image) = &p.shadow_mask {
            materials.shadow_mask = Some(upload_hdr_as(
                &mut self.t,
                "shadow mask",
                image,
                self.config.max_texture_size,
                vk::SamplerAddressMode::CLAMP_TO_EDGE,
            )?);
        }
        for (mi, mask, refs) in p.set_keys {
            materials.make_set(&mut self.t, &mut self.layouts, pool, mi, mask, refs)?;
        }
        // The caster pipelines its primitives would draw with (the alpha-clipped ones by their
        // material's forward keywords).
        let mut caster_keys: Vec<CasterKey> = p
            .geometry
            .prims
            .values()
            .map(|g| {
                let kind = materials
                    .list
                    .get(g.material)
                    .map(|m| self.kinds.get(m.kind).shader().keywords)
                    .unwrap_or(Keywords::NONE);
                CasterKey::of(g.layout, g.keywords.masked(kind))
            })
            .collect();
        caster_keys.sort();
        caster_keys.dedup();
        let gpu = SceneGpu::create(&mut self.t, p.geometry, &mut jobs)?;
        let mut set0 = Vec::with_capacity(FRAMES_IN_FLIGHT);
        for _ in 0..FRAMES_IN_FLIGHT {
            set0.push(self.t.allocate_set(pool, self.layouts.frame_set)?);
        }
        self.slots.write_set0(&self.t, &set0, materials.buffer);
        let mut awaiting = Vec::new();
        if streamed {
            // With point or spot lights in the world, each lit kind's variant with them too
            // (which objects they reach is known only per frame); with shadowed directional
            // lights, the shadowed variants; with shadowed point or spot lights, the variants
            // with their units.
            let mut keys = p.pipeline_keys.clone();
            let lights = !self.lights.is_empty();
            let sun_shadows = !self.shadowed_suns().is_empty();
            let unit_shadows = self.lights.iter().any(|l| l.shadows.casts());
            let shadows = sun_shadows || unit_shadows;
            // With fog, transparent kinds' fogged variant (over-approximated: also for a
            // transparent material whose `fog` is false).
            let fog = self.post_settings.fog.is_on();
            for &(key, queue) in &p.pipeline_keys {
                let shader = self.kinds.get(key.kind).shader();
                let lit = lights && shader.keywords.has(Keyword::AdditionalLights);
                let receives = queue != Queue::Unsupported;
                let sun = sun_shadows && receives && shader.keywords.has(Keyword::Shadows);
                let units = unit_shadows && receives && shader.keywords.has(Keyword::UnitShadows);
                let fogged =
                    fog && queue == Queue::Transparent && shader.keywords.has(Keyword::Fog);
                for bits in 1..16u8 {
                    let (l, s, u, f) = (bits & 1 != 0, bits & 2 != 0, bits & 4 != 0, bits & 8 != 0);
                    // Units only with the lights they shadow.
                    if (l && !lit) || (s && !sun) || (u && (!units || !l)) || (f && !fogged) {
                        continue;
                    }
                    let mut k = key;
                    k.keywords = k
                        .keywords
                        .set(Keyword::AdditionalLights, l)
                        .set(Keyword::Shadows, s)
                        .set(Keyword::UnitShadows, u)
                        .set(Keyword::Fog, f);
                    keys.push((k, queue));
                }
            }
            for (key, queue) in keys {
                if queue == Queue::Unsupported && !self.development {
                    continue;
                }
                if self.pipelines.scene.contains_key(&key) {
                    continue;
                }
                let asked = self.compiling.values().any(|k| *k == Pending::Scene(key));
                if !asked {
                    self.request_pipeline(key)?;
                }
                awaiting.push(Pending::Scene(key));
            }
            // With shadows in the world, its caster pipelines too.
            if shadows {
                self.ensure_shadows_gpu()?;
                for key in caster_keys {
                    let made = self
                        .shadows_gpu
                        .as_ref()
                        .is_some_and(|g| g.caster(&key).is_some());
                    let pending = Pending::Caster(key);
                    if made || awaiting.contains(&pending) {
                        continue;
                    }
                    if !self.compiling.values().any(|k| *k == pending) {
                        self.request_caster(key)?;
                    }
                    awaiting.push(pending);
                }
            }
        } else {
            self.t.run_jobs(&mut jobs)?;
        }
        let slot = SceneSlot {
            materials,
            gpu,
            pool,
            set0,
            jobs,
            material_content: p.material_content,
            aliases: HashMap::new(),
            awaiting,
            failed: None,
            lod: Default::default(),
        };
        let id = match self.scenes.iter().position(|s| s.is_none()) {
            Some(i) => {
                self.scenes[i] = Some(slot);
                i
            }
            None => {
                self.scenes.push(Some(slot));
                self.scenes.len() - 1
            }
        };
        self.relink_aliases();
        Ok(SceneId(id as u32))
    }

    /// Recomputes which primitives are drawn from another scene slot: for each (geometry,
    /// material) content, the lowest slot that has it owns it, and the others alias to it.
    fn relink_aliases(&mut self) {
        let mut owner: HashMap<(u128, u128), DrawRef> = HashMap::new();
        let mut keys: Vec<(DrawRef, (u128, u128))> = Vec::new();
        for (si, s) in self.scenes.iter().enumerate() {
            let Some(s) = s else { continue };
            let mut prims: Vec<_> = s.gpu.prims.iter().collect();
            prims.sort_by_key(|(k, _)| **k);
            for (&pk, p) in prims {
                if let Some(mc) = s.material_content.get(p.material) {
                    keys.push(((si as u32, pk, p.material), (p.content, *mc)));
                }
            }
        }
        for &(r, c) in &keys {
            owner.entry(c).or_insert(r);
        }
        for (si, s) in self.scenes.iter_mut().enumerate() {
            let Some(s) = s else { continue };
            s.aliases.clear();
            for &((ki, pk, mi), c) in keys.iter().filter(|k| k.0 .0 == si as u32) {
                let o = owner[&c];
                if o.0 != ki {
                    s.aliases.insert((pk, mi), o);
                }
            }
        }
    }

    /// Whether the scene's uploads are done and its pipelines made (it is drawn), as of the
    /// last frame.
    pub fn is_ready(&self, id: SceneId) -> bool {
        self.scene(id).is_some_and(|s| s.drawable())
    }

    /// Pipelines the background compiler is making for streamed scenes.
    pub fn pipelines_compiling(&self) -> usize {
        self.compiling.len()
    }

    /// Waits for the background compiler to finish every pipeline asked of it and takes them
    /// (for a fixed timeline in tests and captures; a game loop never needs to call it).
    pub fn finish_pipelines(&mut self) {
        let done = self.background.wait();
        self.take_pipelines(done);
    }

    /// Why a streamed scene is not drawn although its uploads are done: a pipeline it needs
    /// could not be made (a shader that does not compile, a driver error). None otherwise.
    pub fn scene_error(&self, id: SceneId) -> Option<&GpuError> {
        self.scene(id).and_then(|s| s.failed.as_ref())
    }

    /// Takes the background compiler's replies: pipelines into the tracker and the cache,
    /// variants into the library; scenes stop waiting for what was answered, and a scene
    /// that needed a pipeline that failed keeps the error and is not drawn.
    fn take_pipelines(&mut self, done: Vec<PipelineDone>) {
        for d in done {
            let Some(key) = self.compiling.remove(&d.tag) else {
                continue;
            };
            if let Some((variant, compiled)) = d.compiled {
                self.shaders.insert(variant, compiled);
            }
            match d.result {
                Ok(p) => {
                    self.t.adopt_pipeline(p);
                    match key {
                        Pending::Scene(k) => {
                            self.pipelines.scene.entry(k).or_insert(p);
                        }
                        Pending::Caster(key) => {
                            if let Some(g) = self.shadows_gpu.as_mut() {
                                g.adopt_caster(key, p);
                            }
                        }
                    }
                }
                Err(e) => {
                    for s in self.scenes.iter_mut().flatten() {
                        if s.awaiting.contains(&key) && s.failed.is_none() {
                            s.failed = Some(e.clone());
                        }
                    }
                }
            }
            for s in self.scenes.iter_mut().flatten() {
                s.awaiting.retain(|k| *k != key);
            }
        }
    }

    /// Asks the background compiler for the scene pipeline `key`.
    fn request_pipeline(&mut self, key: PipelineKey) -> Result<(), GpuError> {
        let (shader, k, spec) = self.scene_spec(key)?;
        let job = self.shaders.job(&shader, k)?;
        self.submit(job, spec, Pending::Scene(key))
    }

    /// Asks the background compiler for the shadow caster pipeline `key`.
    fn request_caster(&mut self, key: CasterKey) -> Result<(), GpuError> {
        let job = self.shaders.job(&builtin::SHADOW_CASTER, key.keywords)?;
        let gpu = self.shadows_gpu.as_mut().expect("made by the caller");
        let layout = gpu.caster_layout(&mut self.t, &mut self.layouts, key.mask)?;
        let spec = gpu.caster_spec(&key, layout, self.t.ctx.depth_clamp);
        self.submit(job, spec, Pending::Caster(key))
    }

    /// Hands one pipeline to the background compiler and remembers what its reply is for.
    fn submit(
        &mut self,
        shader: crate::material::library::VariantJob,
        spec: PipelineSpec,
        pending: Pending,
    ) -> Result<(), GpuError> {
        let tag = self.next_tag;
        self.next_tag += 1;
        self.background.submit(PipelineRequest {
            tag,
            cache: self.t.pipeline_cache,
            shader,
            spec,
        })?;
        self.compiling.insert(tag, pending);
        Ok(())
    }

    /// The shadow GPU objects (sets, sampler, caster layout; no atlas), made on first need.
    fn ensure_shadows_gpu(&mut self) -> Result<(), GpuError> {
        if self.shadows_gpu.is_none() {
            let set_layout = self.layouts.shadows_set(&mut self.t)?;
            self.shadows_gpu = Some(ShadowsGpu::new(
                &mut self.t,
                set_layout,
                self.layouts.frame_set,
            )?);
        }
        Ok(())
    }

    /// The directional lights casting shadows: those whose settings cast and that shine,
    /// each with its index in the frame's packed order (the sun 0, then the others as
    /// `frame_data` packs them).
    fn shadowed_suns(&self) -> Vec<ShadowedSun> {
        let l = &self.lighting;
        let mut out = Vec::new();
        let mut packed = 1;
        let all = std::iter::once((0, l.sun, l.shadows[0])).chain(
            l.more_suns
                .iter()
                .enumerate()
                .map(|(k, s)| (k + 1, *s, l.shadows[k + 1])),
        );
        for (slot, sun, settings) in all {
            let Some(sun) = sun else { continue };
            let omit = shadow_plan::Omit::of(l.masks[slot]);
            let index = if slot == 0 {
                0
            } else {
                packed += 1;
                packed - 1
            };
            let to_light = sun.to_light();
            if settings.casts() && to_light != Vec3::ZERO && sun.radiance_scale() != Vec3::ZERO {
                out.push(ShadowedSun {
                    index,
                    to_light,
                    settings,
                    omit,
                });
            }
        }
        out
    }

    /// Upload bytes still to do, over every scene.
    pub fn pending_upload_bytes(&self) -> u64 {
        self.scenes
            .iter()
            .flatten()
            .map(|s| crate::vk::upload::total(&s.jobs))
            .sum()
    }

    /// Frees everything of the scene: buffers, textures, samplers, descriptor sets (waits for
    /// the GPU). False for an unknown slot.
    pub fn remove_scene(&mut self, id: SceneId) -> bool {
        let Some(slot) = self.scenes.get_mut(id.0 as usize).and_then(|s| s.take()) else {
            return false;
        };
        let _ = self.t.ctx.wait_idle();
        slot.materials.release(&mut self.t);
        slot.gpu.release(&mut self.t);
        self.t.release_pool(slot.pool);
        // Scenes that drew from this one draw from their own data (or a new owner) again.
        self.relink_aliases();
        true
    }

    fn scene(&self, id: SceneId) -> Option<&SceneSlot> {
        self.scenes.get(id.0 as usize).and_then(|s| s.as_ref())
    }

    /// The first scene slot (what `render` draws).
    fn first_scene(&self) -> Option<SceneId> {
        self.scenes
            .iter()
            .position(|s| s.is_some())
            .map(|i| SceneId(i as u32))
    }

    /// The post-effect stack (insert, remove or configure effects between frames).
    /// Configures the engine's post effects and the exposure: bloom, grading and tone
    /// mapping, FXAA, and the physical camera exposure (lights are pre-exposed by
    /// `settings.light_exposure()` before shading, so the HDR target holds display-relative
    /// values; emission, ambient light and skies are authored display-relative). Takes
    /// effect at the next frame; a LUT is re-baked only if its settings changed.
    pub fn set_post_fx(&mut self, settings: &PostFxSettings) {
        let was_auto = self.post_settings.exposure.auto.is_some();
        if settings.exposure.auto.is_none() {
            self.adapted_ev = None;
            // Off: its buffers go (once no frame in flight may still write them).
            if let Some(a) = self.auto_exposure.take() {
                let _ = self.t.ctx.wait_idle();
                a.release(&mut self.t);
            }
        } else if !was_auto {
            self.adapted_ev = None;
        }
        self.post_settings = *settings;
        self.post_fx.configure(settings, &self.config.post);
    }

    /// The EV100 auto exposure has adapted to (None when it is off or has not run).
    pub fn adapted_ev100(&self) -> Option<f32> {
        self.adapted_ev
    }

    /// The settings given to [`Self::set_post_fx`] (none: [`PostFxSettings::none`]).
    pub fn post_fx_settings(&self) -> &PostFxSettings {
        &self.post_settings
    }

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
        let scene = self
            .first_scene()
            .ok_or(MaterialEditError::NoSuchMaterial(id))?;
        self.update_material_in(scene, id, m)
    }

    /// [`Self::update_material`] for the material `id` of scene `scene`.
    pub fn update_material_in(
        &mut self,
        scene: SceneId,
        id: usize,
        m: &Material,
    ) -> Result<(), MaterialEditError> {
        let slot = self
            .scenes
            .get_mut(scene.0 as usize)
            .and_then(|s| s.as_mut())
            .ok_or(MaterialEditError::NoSuchMaterial(id))?;
        slot.materials.update(&mut self.t, &self.kinds, id, m)?;
        // An edited material is its own from now on: no scene draws through it, and it draws
        // through no other scene's.
        if let Some(c) = slot.material_content.get_mut(id) {
            let mut h = engine_core::guid::GuidHasher::new();
            h.update(b"edited");
            h.update(&scene.0.to_le_bytes());
            h.update(&(id as u64).to_le_bytes());
            *c = h.finish().0;
        }
        self.relink_aliases();
        Ok(())
    }

    /// Total material bytes written to the GPU since creation, over every scene present.
    pub fn material_bytes_written(&self) -> u64 {
        self.scenes
            .iter()
            .flatten()
            .map(|s| s.materials.bytes_written)
            .sum()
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

    /// What the scene pipeline `key` is made of: its shader, the variant's keywords, the
    /// fixed-function state (its pipeline layout is made here if it is new).
    fn scene_spec(
        &mut self,
        key: PipelineKey,
    ) -> Result<(ShaderDesc, Keywords, PipelineSpec), GpuError> {
        let kind = self.kinds.get(key.kind);
        let shader = kind.shader();
        let inputs = kind.vertex_inputs();
        let k = key.keywords.masked(shader.keywords);
        let layout = VertexLayout::of(k);
        let pipeline_layout = self.layouts.pipeline_layout(&mut self.t, k)?;
        let mut attributes = layout.attributes();
        if inputs == VertexInputs::PositionOnly {
            attributes.truncate(1);
        }
        let spec = PipelineSpec {
            layout: pipeline_layout,
            colour: self.hdr_format,
            depth: Some(DEPTH),
            bindings: vec![vk::VertexInputBindingDescription {
                binding: 0,
                stride: 4 * layout.floats() as u32,
                input_rate: vk::VertexInputRate::VERTEX,
            }],
            attributes,
            blend: key.state.blend,
            depth_write: key.state.depth_write,
            dynamic_cull: true,
            depth_only: false,
            fragment: true,
            depth_clamp: false,
            samples: self.msaa,
        };
        Ok((shader, k, spec))
    }

    /// The scene pipeline `key`, made here (on this thread) if neither an earlier frame nor
    /// the background compiler made it.
    fn scene_pipeline(&mut self, key: PipelineKey) -> Result<vk::Pipeline, GpuError> {
        if let Some(p) = self.pipelines.scene.get(&key) {
            return Ok(*p);
        }
        let (shader, k, spec) = self.scene_spec(key)?;
        let compiled = self.shaders.get(&shader, k)?;
        let module = self.t.shader(&compiled.spirv)?;
        let p = self.t.simple_pipeline(&spec.desc(module))?;
        self.pipelines.scene.insert(key, p);
        Ok(p)
    }

    /// Uploads an equirectangular HDR panorama for [`Sky::Equirect`] (replacing an earlier
    /// one; waits for the GPU), halved down to the profile's maximum texture size.
    pub fn set_sky_texture(&mut self, image: &HdrImage) -> Result<(), GpuError> {
        self.t.ctx.wait_idle()?;
        let set_layout = self.sky_texture_layout()?;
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
        let set_layout = self.sky_texture_layout()?;
        let (layout, pipeline) =
            self.background_pipeline(&builtin::SKY_EQUIRECT, Some(set_layout))?;
        self.pipelines.sky_equirect = Some((layout, pipeline, set_layout));
        Ok((layout, pipeline, set_layout))
    }

    fn sky_texture_layout(&mut self) -> Result<vk::DescriptorSetLayout, GpuError> {
        if let Some(l) = self.pipelines.sky_texture_layout {
            return Ok(l);
        }
        let l = self.t.set_layout(&texture_bindings(0))?;
        self.pipelines.sky_texture_layout = Some(l);
        Ok(l)
    }

    fn sky_backdrop_pipeline(&mut self) -> Result<(vk::PipelineLayout, vk::Pipeline), GpuError> {
        if let Some(s) = self.pipelines.sky_backdrop {
            return Ok(s);
        }
        let set_layout = self.sky_texture_layout()?;
        let made = self.background_pipeline(&builtin::SKY_BACKDROP, Some(set_layout))?;
        self.pipelines.sky_backdrop = Some(made);
        Ok(made)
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
            samples: self.msaa,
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
        let layout = self.layouts.by_mask[&0].1;
        let p = self.t.simple_pipeline(&PipelineDesc {
            // Before FX it draws into the scene's (multisampled) target.
            samples: if depth { self.msaa } else { 1 },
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
    /// GPU: up to [`FRAMES_IN_FLIGHT`] frames are in flight. `scene` is the renderer's first
    /// scene (the one `new` was given); `render_world_to_window` draws several.
    pub fn render_to_window(
        &mut self,
        asset: &SceneAsset,
        scene: &Scene,
        camera: &CameraSetup,
        settings: &FrameSettings,
        window: &mut WindowTarget<'_>,
    ) -> Result<Option<FrameStats>, GpuError> {
        let world: Vec<WorldScene<'_>> = self
            .first_scene()
            .map(|id| WorldScene { id, asset, scene })
            .into_iter()
            .collect();
        self.render_world_to_window(&world, camera, settings, window)
    }

    /// Renders the union of `world`'s scenes into a window (see `render_to_window`).
    pub fn render_world_to_window(
        &mut self,
        world: &[WorldScene<'_>],
        camera: &CameraSetup,
        settings: &FrameSettings,
        window: &mut WindowTarget<'_>,
    ) -> Result<Option<FrameStats>, GpuError> {
        let Some((mut stats, _slot, acquired)) =
            self.frame(world, camera, settings, Some(window))?
        else {
            return Ok(None);
        };
        if let Some(a) = acquired {
            window.present(&a)?;
        }
        stats.memory = self.memory();
        Ok(Some(stats))
    }

    /// Renders `scene` (the renderer's first scene, the one `new` was given; node transforms
    /// may have changed) from `camera` into the offscreen output and reads the result back.
    pub fn render(
        &mut self,
        asset: &SceneAsset,
        scene: &Scene,
        camera: &CameraSetup,
        settings: &FrameSettings,
    ) -> Result<Frame, GpuError> {
        let world: Vec<WorldScene<'_>> = self
            .first_scene()
            .map(|id| WorldScene { id, asset, scene })
            .into_iter()
            .collect();
        self.render_world(&world, camera, settings)
    }

    /// Renders the union of `world`'s scenes (one draw list) offscreen and reads it back. A
    /// scene whose uploads are not done is not drawn yet.
    pub fn render_world(
        &mut self,
        world: &[WorldScene<'_>],
        camera: &CameraSetup,
        settings: &FrameSettings,
    ) -> Result<Frame, GpuError> {
        let (width, height) = (settings.width.max(1), settings.height.max(1));
        let (mut stats, slot, _) = self
            .frame(world, camera, settings, None)?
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

    /// Set 0 per frame slot for frames without a scene (gizmos still read the frame
    /// constants), made on first use.
    fn fallback_set0(&mut self) -> Result<Vec<vk::DescriptorSet>, GpuError> {
        if let Some((sets, _)) = &self.fallback_set0 {
            return Ok(sets.clone());
        }
        let (buffer, _) = self.t.buffer(
            "materials (none)",
            crate::material::gpu::MATERIAL_BYTES,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            gpu_allocator::MemoryLocation::CpuToGpu,
        )?;
        let mut sets = Vec::new();
        for _ in 0..FRAMES_IN_FLIGHT {
            sets.push(self.t.allocate_set(self.pool, self.layouts.frame_set)?);
        }
        self.slots.write_set0(&self.t, &sets, buffer);
        self.fallback_set0 = Some((sets.clone(), buffer));
        Ok(sets)
    }

    /// Stages this frame's share of streamed uploads (at most the profile's budget) into the
    /// slot's region of the staging ring; returns what to record and the bytes staged.
    fn stage_uploads(
        &mut self,
        slot: usize,
    ) -> Result<(Vec<Recorded>, u64, Option<vk::Buffer>), GpuError> {
        if self.scenes.iter().flatten().all(|s| s.jobs.is_empty()) {
            // Every frame that used the ring has had its slot's fence waited once this many
            // frames have started since: nothing streams, so the ring costs nothing.
            self.staging_idle += 1;
            if self.staging_idle > FRAMES_IN_FLIGHT {
                if let Some((b, _, _)) = self.staging.take() {
                    let _ = self.t.ctx.wait_idle();
                    self.t.release_buffer(b);
                }
            }
            return Ok((Vec::new(), 0, None));
        }
        self.staging_idle = 0;
        if self.staging.is_none() {
            // Per frame: the budget, or less when less is pending (a small scene does not pay
            // for the whole budget); the ring is remade at the next burst after going idle.
            let pending: u64 = self.pending_upload_bytes();
            let budget = self
                .config
                .upload_budget
                .max(4096)
                .min(pending.next_power_of_two().max(64 * 1024));
            let (b, m) = self.t.buffer(
                "upload staging ring",
                budget * FRAMES_IN_FLIGHT as u64 + 4096,
                vk::BufferUsageFlags::TRANSFER_SRC,
                gpu_allocator::MemoryLocation::CpuToGpu,
            )?;
            self.staging = Some((b, m, budget));
        }
        let (ring, mem, budget) = self.staging.expect("made above");
        let base = slot as u64 * budget;
        let mut out = Vec::new();
        let mut used = 0u64;
        // Rows of a texture wider than the budget still go one at a time: the region has
        // room for one extra row up to 1024 px (4 KiB).
        let map = self.t.mapped(mem)?;
        let region = &mut map[base as usize..(base + budget) as usize + 4096];
        for scene in self.scenes.iter_mut().flatten() {
            if used >= budget {
                break;
            }
            let n = fill(
                &mut scene.jobs,
                &mut region[used as usize..],
                base + used,
                budget - used,
                &mut out,
            );
            used += n;
        }
        Ok((out, used, Some(ring)))
    }

    /// Plans this frame's shadows (None when no shadowed light shines on a drawn receiver):
    /// the directional cascades, the 16 units handed to point and spot lights by importance,
    /// the casters. Makes the shadow GPU objects and the atlases on first need, marks the
    /// receivers' variants shadowed, and makes the caster pipelines the plan draws with.
    fn plan_shadows(
        &mut self,
        world: &[WorldScene<'_>],
        lods: &[Vec<super::lod::NodeLod>],
        camera: &CameraSetup,
        items: &mut [Item],
    ) -> Result<Option<ShadowFrame>, GpuError> {
        let receives = |kinds: &MaterialRegistry, i: &Item| {
            let k = kinds.get(i.key.kind).shader().keywords;
            i.queue != Queue::Unsupported
                && (k.has(Keyword::Shadows) || k.has(Keyword::UnitShadows))
        };
        if !items.iter().any(|i| receives(&self.kinds, i)) {
            return Ok(None);
        }
        let suns = self.shadowed_suns();
        // Point and spot lights that cast and whose range reaches the view ask for units.
        let frustum = crate::camera::Frustum::from_clip(camera.proj * camera.view);
        let lit_receiver = items
            .iter()
            .any(|i| i.light_count > 0 && receives(&self.kinds, i));
        let shadow_eye = {
            let c = self.shadow_camera.as_ref().unwrap_or(camera);
            (c.position, shadow_plan::forward_of(c))
        };
        let requests: Vec<UnitRequest> = self
            .lights
            .iter()
            .take(MAX_LIGHTS)
            .enumerate()
            .filter(|_| lit_receiver)
            .filter(|(_, l)| l.shadows.casts() && l.units() > 0)
            // A masked light wholly beyond the shadow distance takes its shadows from the mask.
            .filter(|(_, l)| {
                !shadow_plan::wholly_beyond(l, shadow_eye.0, shadow_eye.1, &self.shadow_cascades)
            })
            .map(|(i, l)| UnitRequest {
                light: light_key(i, l),
                units: l.units(),
                importance: importance(l, camera.position, &frustum),
            })
            .collect();
        let assignment = self.shadow_units.assign(&requests);
        if suns.is_empty() && assignment.used == 0 {
            return Ok(None);
        }
        let mut casters = Vec::new();
        for (w, lod) in world.iter().zip(lods) {
            let Some(s) = self.scene(w.id).filter(|s| s.drawable()) else {
                continue;
            };
            // The levels the view draws cast (with the view's cross-fade).
            shadow_plan::collect_casters(
                &mut casters,
                w.id.0,
                w.asset,
                w.scene,
                lod,
                &s.gpu.prims,
                &s.materials,
                &self.kinds,
            );
        }
        shadow_plan::sort_casters(&mut casters);
        let cfg = self.config.shadows;
        let holds = |a: Option<&super::shadows_gpu::Atlas>| {
            a.filter(|a| a.written).map(|a| a.holds.clone())
        };
        let gpu = self.shadows_gpu.as_ref();
        let sun_holds = holds(gpu.and_then(|g| g.atlas.as_ref()));
        let unit_holds = holds(gpu.and_then(|g| g.units.as_ref()));
        let mut data = ShadowData::zeroed_data();
        let sun = if suns.is_empty() {
            None
        } else {
            shadow_plan::plan(
                &suns,
                &casters,
                &PlanInput {
                    camera: self.shadow_camera.as_ref().unwrap_or(camera),
                    settings: &self.shadow_cascades,
                    fit: self.shadow_fit.as_ref(),
                    tile: cfg.directional_tile,
                    pcf: cfg.pcf,
                    depth_clamp: self.t.ctx.depth_clamp,
                    holds: sun_holds.as_deref(),
                },
                &mut data,
            )
        };
        let units = if assignment.used > 0 {
            let keys: Vec<u64> = self
                .lights
                .iter()
                .take(MAX_LIGHTS)
                .enumerate()
                .map(|(i, l)| light_key(i, l))
                .collect();
            let u = shadow_plan::plan_units(
                &self.lights[..self.lights.len().min(MAX_LIGHTS)],
                &keys,
                &assignment,
                &casters,
                cfg.unit_tile,
                cfg.pcf,
                unit_holds.as_deref(),
            );
            data.unit_view_proj = u.view_proj;
            data.units = [
                1.0 / (4 * cfg.unit_tile) as f32,
                cfg.unit_tile as f32,
                0.0,
                0.0,
            ];
            Some(u).filter(|u| !u.lights.is_empty())
        } else {
            None
        };
        // The shadow distance's fade, for the units' lights' shadow masks too.
        if sun.is_none() {
            shadow_plan::distance_data(
                &mut data,
                self.shadow_camera.as_ref().unwrap_or(camera),
                &self.shadow_cascades,
            );
        }
        if sun.is_none() && units.is_none() {
            return Ok(None);
        }
        self.ensure_shadows_gpu()?;
        let gpu = self.shadows_gpu.as_mut().expect("made above");
        if let Some(p) = &sun {
            gpu.ensure_atlas(&mut self.t, p.tiles, cfg.directional_tile)?;
        }
        if units.is_some() {
            gpu.ensure_units(&mut self.t, cfg.unit_tile)?;
        }
        for c in &casters {
            gpu.caster_pipeline(&mut self.t, &mut self.layouts, &mut self.shaders, &c.key)?;
        }
        // Receivers: the cascades' variant where a sun is shadowed, the units' where a light
        // holding units reaches the object (each only if the kind's shader has it). Only
        // those: the units' variant looks a unit up for each of its pixels' lights, and
        // lavapipe pays that lookup on every light's iteration, units or not.
        let unit_lights: Vec<&PunctualLight> = units
            .iter()
            .flat_map(|u| u.lights.iter().filter_map(|l| self.lights.get(l.0)))
            .collect();
        for i in items.iter_mut().filter(|i| receives(&self.kinds, i)) {
            let k = self.kinds.get(i.key.kind).shader().keywords;
            let sun_on = sun.is_some() && k.has(Keyword::Shadows);
            let units_on = i.light_count > 0
                && k.has(Keyword::UnitShadows)
                && unit_lights
                    .iter()
                    .any(|l| l.reaches_box(i.bounds.0, i.bounds.1));
            i.key.keywords = i
                .key
                .keywords
                .set(Keyword::Shadows, sun_on)
                .set(Keyword::UnitShadows, units_on);
        }
        Ok(Some(ShadowFrame {
            casters,
            data,
            sun,
            units,
        }))
    }

    /// A shadow pass drawing `draws` into `atlas`: per tile, its casters merged into
    /// instanced draws (the frame's casters lie in the ring from instance `first` on).
    fn shadow_pass(
        &self,
        casters: &[shadow_plan::Caster],
        draws: &[shadow_plan::TileDraw],
        atlas: &super::shadows_gpu::Atlas,
        clear_all: bool,
        first: u32,
        set0: vk::DescriptorSet,
    ) -> Result<passes::shadows::ShadowPass, GpuError> {
        let gpu = self.shadows_gpu.as_ref().expect("made by plan_shadows");
        let mut tiles = Vec::with_capacity(draws.len());
        for d in draws {
            let mut batches: Vec<passes::shadows::CasterBatch> = Vec::new();
            let mut last: Option<u32> = None;
            for &j in &d.casters {
                let c = &casters[j as usize];
                let same = last.is_some_and(|l| {
                    let p = &casters[l as usize];
                    l + 1 == j
                        && (p.scene, p.prim, p.cull, p.mirrored, p.key, p.material_set)
                            == (c.scene, c.prim, c.cull, c.mirrored, c.key, c.material_set)
                });
                last = Some(j);
                if same {
                    if let Some(b) = batches.last_mut() {
                        b.count += 1;
                        continue;
                    }
                }
                let Some(s) = self.scenes[c.scene as usize].as_ref() else {
                    continue;
                };
                let Some(p) = s.gpu.prims.get(&c.prim) else {
                    continue;
                };
                let (vertices, indices) = s.gpu.geometry[&p.layout];
                let (pipeline, layout) = gpu.caster(&c.key).ok_or_else(|| {
                    GpuError::Unsupported("a shadow caster without its pipeline".into())
                })?;
                batches.push(passes::shadows::CasterBatch {
                    pipeline,
                    layout,
                    material_set: c.material_set,
                    vertices,
                    indices,
                    index_count: p.index_count,
                    first_index: p.first_index,
                    vertex_offset: p.vertex_offset,
                    first_instance: first + j,
                    count: 1,
                    cull: c.cull,
                    front: if c.mirrored {
                        vk::FrontFace::CLOCKWISE
                    } else {
                        vk::FrontFace::COUNTER_CLOCKWISE
                    },
                });
            }
            tiles.push(passes::shadows::TileRecord {
                origin: atlas.origin(d.tile),
                size: atlas.tile,
                push: d.push,
                batches,
            });
        }
        Ok(passes::shadows::ShadowPass {
            set0,
            layout: gpu.caster_layout,
            clear_all,
            tiles,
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
        world: &[WorldScene<'_>],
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
        let slot = self.slots.next;
        // The slot's previous frame must be done before its memory is rewritten.
        let (cb, fence, frame_ubo, timestamps, transient) = {
            let s = &self.slots.slots[slot];
            (s.cb, s.fence, s.frame_ubo, s.timestamps, s.transient)
        };
        self.t.wait_fence(fence)?;
        // Auto exposure: the histogram of this slot's last frame (done: its fence was waited)
        // moves the adaptation on.
        let now = Instant::now();
        let dt = self.exposure_dt.unwrap_or_else(|| {
            self.last_frame_at
                .map_or(0.0, |t| now.duration_since(t).as_secs_f32())
        });
        self.last_frame_at = Some(now);
        if let Some(auto) = self.post_settings.exposure.auto {
            let start = self.post_settings.exposure.ev100.unwrap_or(REFERENCE_EV100);
            let current = *self
                .adapted_ev
                .get_or_insert(start.clamp(auto.min_ev100, auto.max_ev100.max(auto.min_ev100)));
            if let Some((bins, k)) = self
                .auto_exposure
                .as_mut()
                .and_then(|a| a.take(&mut self.t, slot))
            {
                if let Some(target) = crate::post_fx::auto_exposure::target_ev100(&bins, k, &auto) {
                    self.adapted_ev = Some(crate::post_fx::auto_exposure::adapt(
                        current, target, dt, &auto,
                    ));
                }
            }
        }
        let acquired = match window.as_deref_mut() {
            Some(w) => match w.acquire(slot)? {
                Some(a) if w.extent() == Some((width, height)) => Some(a),
                // Remade at another size while acquiring (or minimised): draw next time.
                _ => return Ok(None),
            },
            None => None,
        };
        self.slots.next = (self.slots.next + 1) % FRAMES_IN_FLIGHT;
        let mut stats = FrameStats::default();
        for s in self.scenes.iter_mut().flatten() {
            stats.material_bytes_written += s.materials.take_written();
        }
        // Pipelines the background compiler finished since the last frame.
        let done = self.background.poll();
        self.take_pipelines(done);
        let made_before = self.t.pipelines_made;
        // This frame's share of streamed uploads; a scene whose last bytes go now is drawn now
        // (the copies are recorded before the passes).
        let (uploads, uploaded, staging) = self.stage_uploads(slot)?;
        stats.uploaded_bytes = uploaded;
        // Each drawn scene's LOD levels for this view (one list per entry of `world`).
        let lods: Vec<Vec<super::lod::NodeLod>> = world
            .iter()
            .map(|w| match self.scenes.get_mut(w.id.0 as usize) {
                Some(Some(s)) if s.drawable() => {
                    s.lod
                        .update(w.scene, camera, self.config.lod_bias, settings.time)
                }
                _ => Vec::new(),
            })
            .collect();
        let mut items = Vec::new();
        // The probe grids of the frame's scenes, and each probe-lit draw's blended SH.
        let grids: Vec<(u32, &engine_core::scene::SceneProbes)> = world
            .iter()
            .filter_map(|w| Some((w.id.0, w.scene.probes.as_ref()?)))
            .collect();
        let mut probe_blocks = draw_list::ProbeBlocks::default();
        for (w, lod) in world.iter().zip(&lods) {
            let Some(s) = self.scene(w.id).filter(|s| s.drawable()) else {
                continue;
            };
            stats.scenes_drawn += 1;
            draw_list::collect(
                &mut items,
                w.id.0,
                w.asset,
                w.scene,
                lod,
                camera,
                &s.gpu.prims,
                &s.materials.list,
                &self.kinds,
                self.development,
                &self.lights,
                self.post_settings.fog.is_on(),
                &grids,
                &mut probe_blocks,
                &mut stats,
            );
        }
        stats.probe_draws = probe_blocks.blocks.len() as u32;
        stats.probe_volume_cells = probe_blocks.volume_cells;
        stats.lights = self.lights.len() as u32;
        {
            let l = &self.lighting;
            stats.directional_lights =
                l.sun.is_some() as u32 + l.more_suns.iter().flatten().count() as u32;
            stats.spot_lights = self.lights.iter().filter(|l| l.cone.is_some()).count() as u32;
            stats.point_lights = stats.lights - stats.spot_lights;
            let frustum = crate::camera::Frustum::from_clip(camera.proj * camera.view);
            stats.lights_culled = self
                .lights
                .iter()
                .filter(|l| match l.reach() {
                    Some(r) => {
                        let r = Vec3::splat(r);
                        r.x <= 0.0 || !frustum.intersects_box(l.position - r, l.position + r)
                    }
                    None => !l.position.is_finite(),
                })
                .count() as u32;
        }
        // Shadows: planned when a shadowed light shines on a drawn receiver. An atlas no
        // frame has used since every frame in flight finished is freed.
        let mut plan = self.plan_shadows(world, &lods, camera, &mut items)?;
        // Where each directional light's baked occlusion is (its shadow-mask code, read by
        // lightmapped and probe-lit draws), with its strength (also for a masked light that got
        // no cascade).
        if let Some(p) = plan.as_mut() {
            for (k, m) in self.lighting.masks.iter().enumerate() {
                if let Some(m) = m {
                    p.data.suns[k][3] = m.code();
                    p.data.strength[k] = self.lighting.shadows[k].strength.clamp(0.0, 1.0);
                }
            }
        }
        let used = [
            plan.as_ref().is_some_and(|p| p.sun.is_some()),
            plan.as_ref().is_some_and(|p| p.units.is_some()),
        ];
        for (k, u) in used.iter().enumerate() {
            self.shadow_idle[k] = if *u { 0 } else { self.shadow_idle[k] + 1 };
        }
        let free = self.shadow_idle.map(|n| n == FRAMES_IN_FLIGHT + 1);
        if let Some(g) = self.shadows_gpu.as_mut() {
            let present = [g.atlas.is_some(), g.units.is_some()];
            if (free[0] && present[0]) || (free[1] && present[1]) {
                self.t.ctx.wait_idle()?;
                g.release(&mut self.t, free[0], free[1]);
            }
        }
        // The frame's point and spot lights, for the objects they reach (made at the first
        // frame that has such an object), with their shadow units.
        // The exposure: manual (the settings' EV100, or 1), or where auto exposure stands;
        // display-relative sources scale by its ratio to the reference exposure.
        let reference = self.post_settings.light_exposure();
        let (light_exposure, relative) = match (self.post_settings.exposure.auto, self.adapted_ev) {
            (Some(_), Some(ev)) => {
                let k = crate::post_fx::settings::ev100_to_exposure(ev);
                (k, k / reference)
            }
            _ => (reference, 1.0),
        };
        stats.exposure_ev100 = match (self.post_settings.exposure.auto, self.adapted_ev) {
            (Some(_), Some(ev)) => Some(ev),
            _ => self.post_settings.exposure.ev100,
        };
        let lights_set = if items.iter().any(|i| i.light_count > 0) {
            if self.lights_gpu.is_none() {
                let layout = self.layouts.lights_set(&mut self.t)?;
                self.lights_gpu = Some(LightsGpu::new(&mut self.t, layout)?);
            }
            let mut data: Vec<_> = self
                .lights
                .iter()
                .take(MAX_LIGHTS)
                .map(|l| {
                    let mut d = l.gpu();
                    for c in &mut d.color[..3] {
                        *c *= light_exposure;
                    }
                    d
                })
                .collect();
            let mut with_units = vec![false; data.len()];
            if let Some(u) = plan.as_ref().and_then(|p| p.units.as_ref()) {
                for &(li, first, count) in &u.lights {
                    data[li].spot[1] = first as f32 + 1.0;
                    data[li].spot[2] = count as f32;
                    with_units[li] = true;
                }
            }
            let tiles = crate::lighting::tiles::light_tiles(
                &self.lights,
                &with_units,
                camera.view,
                camera.proj,
                width,
                height,
            );
            let gpu = self.lights_gpu.as_mut().expect("made above");
            Some(gpu.write(&mut self.t, slot, &data, &tiles.words)?)
        } else {
            None
        };
        // Equal objects of different scenes: draw them from one owner's data, so they merge.
        for item in items.iter_mut() {
            let aliased = self.scenes[item.scene as usize]
                .as_ref()
                .and_then(|s| s.aliases.get(&(item.prim, item.material)));
            if let Some(&(owner, prim, material)) = aliased {
                let ready = self.scenes[owner as usize]
                    .as_ref()
                    .is_some_and(|o| o.drawable());
                if ready {
                    item.scene = owner;
                    item.prim = prim;
                    item.material = material;
                }
            }
        }
        draw_list::sort(&mut items);
        let casters = plan.as_ref().map_or(0, |p| p.casters.len());
        // The ring per frame: the items' records, the casters', the probe blocks'.
        let records_needed = (items.len() + casters) as u32 + probe_blocks.records;
        if records_needed > self.slots.capacity {
            let capacity = records_needed.next_power_of_two();
            self.slots.grow(&mut self.t, capacity)?;
            for s in self.scenes.iter().flatten() {
                self.slots.write_set0(&self.t, &s.set0, s.materials.buffer);
            }
            if let Some((sets, buffer)) = &self.fallback_set0 {
                self.slots.write_set0(&self.t, sets, *buffer);
            }
        }
        let base_instance = slot as u32 * self.slots.capacity;

        // Pipelines (created on first use), then batches.
        let mut keys: Vec<PipelineKey> = items.iter().map(|i| i.key).collect();
        keys.sort();
        keys.dedup();
        for k in keys {
            self.scene_pipeline(k)?;
        }
        let shadow_set = match &plan {
            Some(p) => {
                let gpu = self.shadows_gpu.as_ref().expect("made by plan_shadows");
                Some(gpu.write(&mut self.t, slot, &p.data)?)
            }
            None => None,
        };
        let (batches, mut records) = {
            let (scenes, layouts, pipelines, kinds) =
                (&self.scenes, &self.layouts, &self.pipelines, &self.kinds);
            let scene_of = |i: &Item| {
                scenes[i.scene as usize]
                    .as_ref()
                    .expect("drawn scenes exist")
            };
            draw_list::batch(
                &items,
                base_instance,
                base_instance + (items.len() + casters) as u32,
                |item: &Item| {
                    let s = scene_of(item);
                    let shader = kinds.get(item.key.kind).shader();
                    let k = item.key.keywords.masked(shader.keywords);
                    let mask = texture_mask(k);
                    Resolved {
                        set0: s.set0[slot],
                        pipeline: pipelines.scene[&item.key],
                        layout: layouts.made_layout(k),
                        material_set: s.materials.sets.get(&(item.material, mask)).copied(),
                        lights_set: lights_set.filter(|_| item.light_count > 0),
                        shadow_set: shadow_set
                            .filter(|_| k.has(Keyword::Shadows) || k.has(Keyword::UnitShadows)),
                        gpu_material: s.materials.list[item.material].slot.unwrap_or(0),
                    }
                },
                |item: &Item| {
                    let s = scene_of(item);
                    let p = &s.gpu.prims[&item.prim];
                    let (vb, ib) = s.gpu.geometry[&p.layout];
                    (vb, ib, p.index_count, p.first_index, p.vertex_offset)
                },
            )
        };
        // A camera that is not finite sees nothing: no objects (culled) and no sky.
        let camera_ok = (camera.proj * camera.view).is_finite() && camera.position.is_finite();
        let sky = match settings.sky.filter(|_| camera_ok) {
            Some(Sky::Gradient(g)) => {
                let (layout, pipeline) = self.sky_pipeline()?;
                Some(SkyDraw {
                    pipeline,
                    layout,
                    panorama: None,
                    push: sky_push(camera, g, relative),
                })
            }
            Some(Sky::Backdrop) => {
                let set = self.panorama.as_ref().map(|p| p.0).ok_or_else(|| {
                    GpuError::Unsupported(
                        "Sky::Backdrop before Renderer::set_sky_texture gave an image".into(),
                    )
                })?;
                let (layout, pipeline) = self.sky_backdrop_pipeline()?;
                let size = SkyGradient {
                    zenith: [width as f32, height as f32, 0.0],
                    horizon: [0.0; 3],
                    ground: [0.0; 3],
                };
                Some(SkyDraw {
                    pipeline,
                    layout,
                    panorama: Some(set),
                    push: sky_push(camera, size, relative),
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
                    push: sky_push(camera, black, relative),
                })
            }
            None => None,
        };
        stats.textures = self
            .scenes
            .iter()
            .flatten()
            .map(|s| s.materials.textures.len() as u32)
            .sum();
        stats.draws = batches.len() as u32;
        stats.instances = items.len() as u32;
        // Gizmos read set 0's frame constants: any scene's set, or the renderer's own.
        let set0 = match self.scenes.iter().flatten().next() {
            Some(s) => s.set0[slot],
            None if !(self.gizmos.before_fx.is_empty() && self.gizmos.after_fx.is_empty()) => {
                self.fallback_set0()?[slot]
            }
            None => vk::DescriptorSet::null(),
        };
        // The shadow casters' records follow the camera's items in the ring.
        let mut shadow_passes = (None, None);
        if let Some(p) = &plan {
            let first = base_instance + items.len() as u32;
            records.extend(p.casters.iter().map(|c| c.record()));
            let set0 = set0_for_casters(&self.scenes, slot);
            let gpu = self.shadows_gpu.as_ref().expect("made by plan_shadows");
            if let (Some(sp), Some(atlas)) = (&p.sun, gpu.atlas.as_ref()) {
                let clear = sp.reused == 0;
                shadow_passes.0 =
                    Some(self.shadow_pass(&p.casters, &sp.draws, atlas, clear, first, set0)?);
            }
            if let (Some(up), Some(atlas)) = (&p.units, gpu.units.as_ref()) {
                // Units no light holds are never read: clear the atlas when nothing is kept.
                let clear = up.reused == 0;
                shadow_passes.1 =
                    Some(self.shadow_pass(&p.casters, &up.draws, atlas, clear, first, set0)?);
            }
            stats.shadowed_lights = p.data.suns.iter().filter(|s| s[1] > 0).count() as u32
                + p.units.as_ref().map_or(0, |u| u.lights.len() as u32);
            if let Some(sp) = &p.sun {
                stats.cascades = sp.tiles;
                stats.shadow_tiles_rendered = sp.draws.len() as u32;
                stats.shadow_tiles_reused = sp.reused;
            }
            if let Some(up) = &p.units {
                stats.shadow_units_used = up.used;
                stats.shadow_units_asked = up.asked;
                stats.unit_tiles_rendered = up.draws.len() as u32;
                stats.unit_tiles_reused = up.reused;
            }
            stats.shadow_casters = p.casters.len() as u32;
            stats.shadow_draws = [&shadow_passes.0, &shadow_passes.1]
                .iter()
                .flat_map(|s| s.iter())
                .map(|s| s.tiles.iter().map(|t| t.batches.len() as u32).sum::<u32>())
                .sum();
        }
        stats.shadow_atlas_bytes = self.shadows_gpu.as_ref().map_or(0, |g| {
            g.atlas.as_ref().map_or(0, |a| a.bytes()) + g.units.as_ref().map_or(0, |a| a.bytes())
        });
        // The probe blocks after the casters' records (the shadow pass appended those only
        // when there is a plan: pad to where `batch` placed the blocks), pre-exposed like the
        // lights (`ProbeBlock::write` says their layout).
        if !probe_blocks.blocks.is_empty() {
            let first = items.len() + casters;
            records.resize(first, bytemuck::Zeroable::zeroed());
            let mut words = Vec::with_capacity(probe_blocks.records as usize * 8);
            for b in &probe_blocks.blocks {
                b.write(light_exposure, &mut words);
            }
            records.extend_from_slice(bytemuck::cast_slice::<[f32; 4], draw_list::DrawData>(
                &words,
            ));
        }
        self.t.reset_pool(transient)?;
        slots::write(
            &mut self.t,
            self.slots.ring,
            (base_instance as u64 * DRAW_BYTES) as usize,
            bytemuck::cast_slice(&records),
        )?;
        let constants = frame_data(
            camera,
            &self.lighting,
            light_exposure,
            relative,
            settings.time,
            &self.post_settings.fog,
        );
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
        let frame_layout = self.layouts.by_mask[&0].1;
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
        // With MSAA the scene passes draw into multisampled targets, resolved into `hdr` and
        // `depth` (the depth only when a later pass reads it: its resolve pass is culled
        // otherwise).
        let (scene_hdr, scene_depth) = if self.msaa > 1 {
            (
                g.create(ImageDesc::view("hdr colour (msaa)", self.hdr_format).samples(self.msaa)),
                g.create(ImageDesc::view("depth (msaa)", DEPTH).samples(self.msaa)),
            )
        } else {
            (hdr, depth)
        };
        let scene_set = SceneSet {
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
        // The atlases: kept across frames (tiles are reused), imported each frame.
        let import = |g: &mut FrameGraph<'_>, name, a: &super::shadows_gpu::Atlas| {
            let prior = if a.written {
                Prior::after(Use::Sampled, true)
            } else {
                Prior::discard(vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS)
            };
            g.import(
                name,
                GraphImage::new(a.image, a.view, SHADOW_FORMAT, a.extent()),
                prior,
            )
        };
        let mut atlases = Vec::new();
        if let (Some(p), Some(gpu)) = (&plan, self.shadows_gpu.as_ref()) {
            if let (Some(_), Some(a)) = (&p.sun, gpu.atlas.as_ref()) {
                let img = import(&mut g, "shadow atlas", a);
                if let Some(pass) = shadow_passes.0.take() {
                    passes::shadows::add(&mut g, "shadows", img, pass);
                }
                atlases.push(img);
            }
            if let (Some(_), Some(a)) = (&p.units, gpu.units.as_ref()) {
                let img = import(&mut g, "shadow units", a);
                if let Some(pass) = shadow_passes.1.take() {
                    passes::shadows::add(&mut g, "shadow units", img, pass);
                }
                atlases.push(img);
            }
        }
        passes::opaque::add(
            &mut g,
            scene_hdr,
            scene_depth,
            settings.background.map(|c| c * relative),
            opaque,
            scene_set,
            &atlases,
        );
        if let Some(sky) = sky {
            passes::sky::add(&mut g, scene_hdr, scene_depth, sky);
        }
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
            inv_view_proj: (camera.proj * camera.view).inverse().to_cols_array(),
            camera: camera.position.to_array(),
            samples: self.msaa,
        };
        // Scene-stage post effects (the fog) onto the opaque scene and the sky, before the
        // transparent queue draws over them.
        if self.post_fx.scene_stage_active(&view) {
            let mut gpu = post_gpu!(self, slot);
            self.post_fx
                .plan_scene(&mut g, &mut gpu, &view, scene_hdr, scene_depth)?;
        }
        passes::transparent::add(
            &mut g,
            scene_hdr,
            scene_depth,
            transparent,
            scene_set,
            &atlases,
        );
        passes::unsupported::add(&mut g, scene_hdr, scene_depth, unsupported, scene_set);
        if let Some(d) = gizmo_before {
            passes::gizmos::before_fx(&mut g, scene_hdr, scene_depth, d);
        }
        if self.msaa > 1 {
            passes::resolve::add(&mut g, scene_hdr, scene_depth, hdr, depth);
        }
        let scene_passes = g.passes.len();
        // Auto exposure's histogram of the scene (before bloom), read back in a later frame.
        if self.post_settings.exposure.auto.is_some() {
            if self.auto_exposure.is_none() {
                self.auto_exposure = Some(crate::post_fx::auto_exposure::AutoExposureGpu::new(
                    &mut self.t,
                    &mut self.shaders,
                    FRAMES_IN_FLIGHT,
                )?);
            }
            let a = self.auto_exposure.as_mut().expect("made above");
            a.add(&mut g, hdr, slot, light_exposure);
        }
        let prior = if acquired.is_some() {
            // The acquire semaphore is waited at colour output.
            Prior::discard(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
        } else {
            // Read by the previous frame's copy.
            Prior::discard(vk::PipelineStageFlags2::COPY)
        };
        let out = g.import("output", output, prior);
        let hdr_read;
        {
            let mut gpu = post_gpu!(self, slot);
            hdr_read = self
                .post_fx
                .plan(&mut g, &mut gpu, &view, hdr, depth, out)?;
        }
        if let Some(d) = gizmo_after {
            passes::gizmos::after_fx(&mut g, out, d);
        }
        let readback = acquired.is_none();
        if readback {
            g.output(out, Use::CopySrc);
            if settings.read_hdr {
                g.output(hdr_read, Use::CopySrc);
            }
        } else {
            g.output(out, Use::Present);
        }
        let compile_start = Instant::now();
        let compiled = g.compile()?;
        stats.graph_ms = compile_start.elapsed().as_secs_f64() * 1e3;
        stats.passes = compiled.pass_names();
        stats.culled_passes = compiled.culled.clone();
        stats.pipelines = self.pipelines.count()
            + self
                .shadows_gpu
                .as_ref()
                .map_or(0, |g| g.pipelines() as u32);
        stats.pipelines_created = (self.t.pipelines_made - made_before) as u32;
        stats.pipelines_compiling = self.compiling.len() as u32;
        self.post_images
            .end_frame(&mut self.t, FRAMES_IN_FLIGHT + 1);
        self.post_buffers
            .end_frame(&mut self.t, FRAMES_IN_FLIGHT + 1);
        stats.post_persistent_bytes = self.post_images.bytes() + self.post_buffers.bytes();
        stats.post_persistent = self.post_images.names();
        stats.post_persistent.extend(self.post_buffers.names());
        if let Some(a) = &self.auto_exposure {
            stats.post_persistent_bytes += a.bytes();
            stats.post_persistent.push("luminance histogram");
        }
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
        if let Some(ring) = staging {
            rec.uploads(ring, &uploads);
        }
        let (start, timed) = graph::execute(g, &compiled, &images, &mut rec)?;
        if readback {
            let rb = self.readback.as_ref().expect("offscreen readback");
            if let Some(img) = images[out.0 as usize].as_ref() {
                rec.copy_to_buffer(img, rb.buffer);
            }
            if let (true, Some(b), Some(img)) = (
                settings.read_hdr,
                rb.hdr,
                images[hdr_read.0 as usize].as_ref(),
            ) {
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
        // The atlases hold what this frame drew into them.
        if let (Some(p), Some(g)) = (plan, self.shadows_gpu.as_mut()) {
            if let (Some(sp), Some(a)) = (p.sun, g.atlas.as_mut()) {
                a.holds = sp.holds;
                a.written = true;
            }
            if let (Some(up), Some(a)) = (p.units, g.units.as_mut()) {
                a.holds = up.holds;
                a.written = true;
            }
        }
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

/// A pipeline the background compiler is making: a scene pipeline, or the shadow caster of
/// a vertex stride.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pending {
    Scene(PipelineKey),
    Caster(CasterKey),
}

/// A frame's shadows: its casters (ring order), the data the lit shaders read, the
/// directional plan and the units plan (either may be absent, not both).
struct ShadowFrame {
    casters: Vec<shadow_plan::Caster>,
    data: ShadowData,
    sun: Option<shadow_plan::Plan>,
    units: Option<shadow_plan::UnitPlan>,
}

/// The key a light holds its shadow units by across frames: its node and its place in the
/// renderer's list (a light added or removed before it counts as another light).
fn light_key(index: usize, light: &PunctualLight) -> u64 {
    (index as u64) << 32 | light.node as u64 & 0xffff_ffff
}

/// Set 0 of slot `slot` of any scene (shadow casters read only the frame constants and the
/// draw ring, which every scene's set 0 binds).
fn set0_for_casters(scenes: &[Option<SceneSlot>], slot: usize) -> vk::DescriptorSet {
    scenes
        .iter()
        .flatten()
        .next()
        .map_or(vk::DescriptorSet::null(), |s| s.set0[slot])
}

/// The sky's push constants: the inverse view-projection and the gradient's colours.
/// `relative`: the display-relative factor of auto exposure (ground.w; 1 otherwise).
fn sky_push(camera: &CameraSetup, g: SkyGradient, relative: f32) -> SkyPush {
    let c = |v: [f32; 3]| [v[0], v[1], v[2], 1.0];
    let ground = g.ground;
    SkyPush {
        inv_view_proj: (camera.proj * camera.view).inverse().to_cols_array(),
        zenith: c(g.zenith),
        horizon: c(g.horizon),
        ground: [ground[0], ground[1], ground[2], relative],
    }
}

/// The EV100 of exposure 1 (1.2 × 2^EV = 1): where auto exposure starts without one.
const REFERENCE_EV100: f32 = -0.263_034_4;

/// The frame constants of `camera` under `lighting`.
fn frame_data(
    camera: &CameraSetup,
    lighting: &Lighting,
    light_exposure: f32,
    relative: f32,
    time: f32,
    fog: &crate::post_fx::FogSettings,
) -> FrameData {
    let (to_light, radiance) = match lighting.sun {
        Some(s) => (s.to_light(), s.radiance_scale() * light_exposure),
        None => (Vec3::Y, Vec3::ZERO),
    };
    let mut sh = [[0.0; 4]; 9];
    for (o, c) in sh.iter_mut().zip(lighting.ambient.coefficients) {
        let c = if c.is_finite() {
            c * relative
        } else {
            Vec3::ZERO
        };
        *o = c.extend(0.0).to_array();
    }
    // The fog pass's own rows (the same numbers).
    let [fog_color, fog_distance, fog_height] = crate::post_fx::FogPush::rows(fog);
    let mut more = [[0.0; 4]; 6];
    let mut count = 0u32;
    for s in lighting.more_suns.iter().flatten() {
        more[2 * count as usize] = s.to_light().extend(0.0).to_array();
        more[2 * count as usize + 1] = (s.radiance_scale() * light_exposure).extend(0.0).to_array();
        count += 1;
    }
    FrameData {
        view_proj: (camera.proj * camera.view).to_cols_array(),
        camera_pos: camera.position.extend(1.0).to_array(),
        to_light: to_light.extend(0.0).to_array(),
        light: radiance.extend(0.0).to_array(),
        sh,
        more_suns: more,
        more_sun_count: [count, 0, 0, 0],
        exposure: [
            relative,
            if time.is_finite() { time } else { 0.0 },
            light_exposure / super::prepared::LIGHTMAP_STORAGE_SCALE,
            0.0,
        ],
        fog_color,
        fog_distance: if fog.is_on() { fog_distance } else { [0.0; 4] },
        fog_height: [fog_height[0], fog_height[1], fog_height[2], 0.0],
        fog_volumes: if fog.is_on() {
            crate::post_fx::fog::FogVolumesData::new(fog)
        } else {
            bytemuck::Zeroable::zeroed()
        },
    }
}

/// Descriptor pool sizes of a frame-global or per-scene pool: the frame uniforms and the three
/// storage buffers (draws, materials, the draws again as probe SH) per frame in flight, plus
/// `images` sampled images and `samplers` samplers.
fn pool_sizes(images: u32, samplers: u32) -> [vk::DescriptorPoolSize; 4] {
    let size = |ty, descriptor_count| vk::DescriptorPoolSize {
        ty,
        descriptor_count,
    };
    [
        size(vk::DescriptorType::UNIFORM_BUFFER, FRAMES_IN_FLIGHT as u32),
        size(
            vk::DescriptorType::STORAGE_BUFFER,
            3 * FRAMES_IN_FLIGHT as u32,
        ),
        size(vk::DescriptorType::SAMPLED_IMAGE, images),
        size(vk::DescriptorType::SAMPLER, samplers),
    ]
}
