//! The post-effect stack: effects are plug-ins ([`PostEffect`]), each adding its passes to the
//! frame graph from an input image to an output, ordered by name with insertion points. The
//! engine's own effects — bloom (`bloom.rs`), the final pass with grading and tone mapping
//! (`final_pass.rs`, `color_grading.rs`) and FXAA (`fxaa.rs`) — are registered exactly as a
//! user's effect is; tests/extend.rs adds effects from outside the crate, and
//! game/src/vignette.rs is one file and one registration line. Settings: `settings.rs`; the
//! CPU reference of every colour operation: `reference.rs`; auto exposure (a renderer feature,
//! not an effect: it pre-exposes the lights): `auto_exposure.rs`.
//!
//! Order: every [`PostStage::Hdr`] effect (linear HDR in, HDR out) comes before every
//! [`PostStage::Ldr`] one; the first LDR effect is the one that turns HDR into display values
//! (`final` by default). The last *active* effect is handed the frame's output as its target,
//! so no copy is made; an inactive effect ([`PostEffect::active`] false) costs nothing — no
//! pass, no image, no pipeline.

pub mod auto_exposure;
mod bloom;
mod color_grading;
mod final_pass;
pub mod fog;
mod fxaa;
pub mod reference;
pub mod settings;

pub use bloom::{Bloom, BloomPush};
pub use color_grading::{lut_bake_pushes, BakeLinearPush, BakePush};
pub use final_pass::{FinalLutPush, FinalPass, FinalPush};
pub use fog::{Fog, FogPush};
pub use fxaa::{Fxaa, FxaaPush};
pub use settings::{
    fog_volumes, BloomMode, BloomSettings, FogMode, FogSettings, FogShape, FogVolume,
    FogVolumeMode, FogVolumes, FxaaQuality, GradingSettings, HeightFog, PostFxSettings,
    PostFxSettingsError, ToneMapping, MAX_FOG_VOLUMES,
};

use std::any::Any;
use std::collections::HashMap;

use ash::vk;

use crate::graph::{FrameGraph, ImageDesc, Img, Load, Use};
use crate::material::library::{ShaderDesc, ShaderLibrary};
use crate::vk::descriptor::sampled_bindings;
use crate::vk::pipeline::PipelineDesc;
use crate::vk::{FullscreenPipeline, GpuError, GraphImage, Tracker, UniformRange};

/// Where an effect runs (in this order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum PostStage {
    /// Drawn onto the scene's own HDR target after the opaque queue and the sky, before the
    /// transparent queue, blending over what is there (not replacing it): it reads the scene
    /// depth (multisampled with MSAA, `ViewInfo::samples`) and its `add` gets the scene's
    /// colour as `target` and must return it. The fog, so that transparent surfaces drawn
    /// afterwards are not fogged as what is behind them.
    Scene,
    /// Reads and writes linear HDR colour (bloom, a user's grade).
    Hdr,
    /// Reads display values (after the final pass) and writes them (a vignette on the output,
    /// dithering, UI-space effects); the first LDR effect converts from HDR.
    Ldr,
}

/// What effects know of the frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewInfo {
    pub width: u32,
    pub height: u32,
    /// `FrameSettings::exposure` (1.0 where it was not finite).
    pub exposure: f32,
    /// The HDR colour format (intermediate HDR images use it).
    pub hdr_format: vk::Format,
    /// The frame's output format (intermediate LDR images use it).
    pub output_format: vk::Format,
    /// The output is UNORM: the converting effect must apply the sRGB curve itself.
    pub encode_srgb: bool,
    /// The camera: the inverse of its view-projection (clip to world) and its position, for
    /// effects that rebuild world positions from depth (fog).
    pub inv_view_proj: [f32; 16],
    pub camera: [f32; 3],
    /// Samples per pixel of the scene's targets (scene-stage effects draw onto them).
    pub samples: u32,
}

/// An effect's input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PostInput {
    /// The colour to read (HDR for Hdr effects and the converting one).
    pub color: Img,
    /// The scene's depth (sampling it makes the depth image readable, nothing else needed).
    pub depth: Img,
    /// Some: this effect is the last active one and must write here (the frame's output).
    pub target: Option<Img>,
}

/// A post effect. `add` declares passes in the graph and returns the image it wrote: `target`
/// when given, else a new image (`post_fx::intermediate`).
pub trait PostEffect: Any + Send {
    fn name(&self) -> &'static str;

    fn stage(&self) -> PostStage {
        PostStage::Hdr
    }

    /// Whether the effect runs this frame; false costs nothing.
    fn active(&self, _view: &ViewInfo) -> bool {
        true
    }

    fn add<'f>(
        &mut self,
        g: &mut FrameGraph<'f>,
        gpu: &mut GpuCache<'_, '_>,
        view: &ViewInfo,
        input: PostInput,
    ) -> Result<Img, GpuError>;
}

/// Where [`PostStack::insert`] puts an effect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Position {
    /// At the end of its stage's effects.
    End,
    Before(&'static str),
    After(&'static str),
}

/// Why an effect could not be placed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PostFxError {
    #[error("there is already a post effect named {0:?}")]
    Duplicate(&'static str),
    #[error("there is no post effect named {0:?} to insert next to")]
    NoAnchor(&'static str),
    #[error("{0:?} would put an HDR effect after an LDR one (HDR effects come first)")]
    WrongStage(&'static str),
}

/// The frame's post effects, in order.
pub struct PostStack {
    effects: Vec<Box<dyn PostEffect>>,
}

impl std::fmt::Debug for PostStack {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.names()).finish()
    }
}

impl PostStack {
    /// An empty stack (a frame then fails: nothing writes the output).
    pub fn empty() -> PostStack {
        PostStack {
            effects: Vec::new(),
        }
    }

    /// The engine's stack, in the design's order: fog (scene stage, from depth) → bloom (HDR) → final (exposure, grading and
    /// the tone curve through the LUT, sRGB) → FXAA (LDR); user HDR effects go before
    /// `final`, user LDR effects after. Each is inactive until `Renderer::set_post_fx` asks
    /// for it (the LUT when grading or a tone curve does).
    pub fn standard() -> PostStack {
        PostStack {
            effects: vec![
                Box::new(Fog::default()),
                Box::new(Bloom::default()),
                Box::new(FinalPass::default()),
                Box::new(Fxaa::default()),
            ],
        }
    }

    /// Hands `settings` to the engine's effects (fog, bloom, final, fxaa) that are in the stack.
    pub fn configure(&mut self, settings: &PostFxSettings, config: &crate::profile::PostConfig) {
        if let Some(f) = self.get_mut::<Fog>("fog") {
            f.settings = settings.fog;
        }
        if let Some(b) = self.get_mut::<Bloom>("bloom") {
            b.settings = settings.bloom;
            b.levels = config.bloom_levels;
            b.start = config.bloom_start;
        }
        if let Some(f) = self.get_mut::<FinalPass>("final") {
            f.grading = settings.grading;
            f.tone_mapping = settings.tone_mapping;
            f.lut_size = config.lut_size;
        }
        if let Some(f) = self.get_mut::<Fxaa>("fxaa") {
            f.quality = settings.fxaa;
        }
    }

    pub fn names(&self) -> Vec<&'static str> {
        self.effects.iter().map(|e| e.name()).collect()
    }

    /// Places `effect` (names are unique; HDR effects stay before LDR ones).
    pub fn insert(&mut self, at: Position, effect: Box<dyn PostEffect>) -> Result<(), PostFxError> {
        let name = effect.name();
        if self.effects.iter().any(|e| e.name() == name) {
            return Err(PostFxError::Duplicate(name));
        }
        let find = |anchor: &'static str| {
            self.effects
                .iter()
                .position(|e| e.name() == anchor)
                .ok_or(PostFxError::NoAnchor(anchor))
        };
        let index = match at {
            Position::Before(a) => find(a)?,
            Position::After(a) => find(a)? + 1,
            Position::End => self
                .effects
                .iter()
                .position(|e| e.stage() > effect.stage())
                .unwrap_or(self.effects.len()),
        };
        let stage = effect.stage();
        let before_ok = self.effects[..index].iter().all(|e| e.stage() <= stage);
        let after_ok = self.effects[index..].iter().all(|e| e.stage() >= stage);
        if !(before_ok && after_ok) {
            return Err(PostFxError::WrongStage(name));
        }
        self.effects.insert(index, effect);
        Ok(())
    }

    /// Removes the effect named `name`.
    pub fn remove(&mut self, name: &str) -> Option<Box<dyn PostEffect>> {
        let i = self.effects.iter().position(|e| e.name() == name)?;
        Some(self.effects.remove(i))
    }

    /// The effect named `name` as its own type (to change its settings between frames).
    pub fn get_mut<T: PostEffect>(&mut self, name: &str) -> Option<&mut T> {
        let e = self.effects.iter_mut().find(|e| e.name() == name)?;
        let any: &mut dyn Any = e.as_mut();
        any.downcast_mut::<T>()
    }

    /// Adds the active effects' passes: `hdr` in, `out` written by the last active effect.
    /// Returns the HDR image the converting (first LDR) effect reads: the scene after the
    /// HDR effects.
    pub(crate) fn plan<'f>(
        &mut self,
        g: &mut FrameGraph<'f>,
        gpu: &mut GpuCache<'_, '_>,
        view: &ViewInfo,
        hdr: Img,
        depth: Img,
        out: Img,
    ) -> Result<Img, GpuError> {
        let active: Vec<usize> = (0..self.effects.len())
            .filter(|&i| {
                self.effects[i].stage() != PostStage::Scene && self.effects[i].active(view)
            })
            .collect();
        let Some(&last) = active.last() else {
            return Err(GpuError::PostFx(
                "no active post effect writes the frame's output".into(),
            ));
        };
        if self.effects[last].stage() != PostStage::Ldr {
            return Err(GpuError::PostFx(format!(
                "the last active post effect {:?} is HDR: an LDR effect (final) must write the output",
                self.effects[last].name()
            )));
        }
        let mut color = hdr;
        let mut converted = None;
        for &i in &active {
            if converted.is_none() && self.effects[i].stage() == PostStage::Ldr {
                converted = Some(color);
            }
            let target = (i == last).then_some(out);
            let e = &mut self.effects[i];
            let wrote = e.add(
                g,
                gpu,
                view,
                PostInput {
                    color,
                    depth,
                    target,
                },
            )?;
            if target.is_some_and(|t| t != wrote) {
                return Err(GpuError::PostFx(format!(
                    "{:?} was the last effect but did not write the output",
                    e.name()
                )));
            }
            color = wrote;
        }
        Ok(converted.unwrap_or(hdr))
    }
}

impl PostStack {
    /// Adds the active scene-stage effects' passes onto `hdr` (the scene's colour, `depth`
    /// its depth, both of `view.samples` samples), between the sky and the transparent
    /// queue.
    pub(crate) fn plan_scene<'f>(
        &mut self,
        g: &mut FrameGraph<'f>,
        gpu: &mut GpuCache<'_, '_>,
        view: &ViewInfo,
        hdr: Img,
        depth: Img,
    ) -> Result<(), GpuError> {
        for e in &mut self.effects {
            if e.stage() != PostStage::Scene || !e.active(view) {
                continue;
            }
            let wrote = e.add(
                g,
                gpu,
                view,
                PostInput {
                    color: hdr,
                    depth,
                    target: Some(hdr),
                },
            )?;
            if wrote != hdr {
                return Err(GpuError::PostFx(format!(
                    "{:?} is a scene-stage effect but did not draw onto the scene",
                    e.name()
                )));
            }
        }
        Ok(())
    }

    /// Whether a scene-stage effect runs this frame.
    pub(crate) fn scene_stage_active(&self, view: &ViewInfo) -> bool {
        self.effects
            .iter()
            .any(|e| e.stage() == PostStage::Scene && e.active(view))
    }
}

/// How a full-screen pipeline draws (`GpuCache::fullscreen_pipeline_spec`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FullscreenSpec {
    pub format: vk::Format,
    /// Sampled inputs at bindings 0.. (a linear clamp sampler follows them).
    pub inputs: u32,
    pub push_bytes: u32,
    /// A uniform buffer at the binding after the sampler.
    pub uniform: bool,
    /// Blend over the target (straight alpha) instead of replacing it.
    pub blend: bool,
    /// Samples of the target (scene-stage effects with MSAA).
    pub samples: u32,
    /// The shader's variant.
    pub keywords: crate::material::Keywords,
}

/// The GPU objects an effect may ask for: full-screen pipelines (cached by shader, output
/// format, inputs and push-constant size) and the shader library.
pub struct GpuCache<'c, 'a> {
    pub(crate) t: &'c mut Tracker<'a>,
    pub(crate) shaders: &'c mut ShaderLibrary,
    pub(crate) pipelines: &'c mut HashMap<FullscreenKey, FullscreenPipeline>,
    pub(crate) persistent: &'c mut PersistentImages,
    pub(crate) buffers: &'c mut PostBuffers,
    /// The frame slot being recorded (which copy of a per-frame buffer is this frame's).
    pub(crate) slot: usize,
}

/// One effect's uniform buffer, a copy per frame in flight (host-visible, coherent), and the
/// frames since it was last asked for.
#[derive(Debug)]
pub(crate) struct PostBuffer {
    copies: Vec<(vk::Buffer, usize)>,
    bytes: u64,
    idle: usize,
}

/// The renderer's post-effect uniform buffers, by name: made on an effect's first request,
/// freed once no frame asked for them since every frame in flight finished (an effect that
/// does not need one — fog without volumes — costs nothing).
#[derive(Debug, Default)]
pub(crate) struct PostBuffers {
    buffers: HashMap<&'static str, PostBuffer>,
}

impl PostBuffers {
    /// After a frame: counts idle frames and frees buffers idle for `after` frames.
    pub(crate) fn end_frame(&mut self, t: &mut Tracker<'_>, after: usize) {
        expire(
            &mut self.buffers,
            t,
            after,
            |b| &mut b.idle,
            |t, b| {
                for (buffer, _) in b.copies {
                    t.release_buffer(buffer);
                }
            },
        );
    }

    pub(crate) fn bytes(&self) -> u64 {
        self.buffers
            .values()
            .map(|b| b.bytes * b.copies.len() as u64)
            .sum()
    }

    pub(crate) fn names(&self) -> Vec<&'static str> {
        sorted_names(&self.buffers)
    }
}

/// Counts a frame on each of `items` and frees (through `release`, the device idle) those idle
/// for more than `after` frames: every frame in flight that could use them has finished.
fn expire<T>(
    items: &mut HashMap<&'static str, T>,
    t: &mut Tracker<'_>,
    after: usize,
    idle: impl Fn(&mut T) -> &mut usize,
    release: impl Fn(&mut Tracker<'_>, T),
) {
    let mut free = Vec::new();
    for (name, item) in items.iter_mut() {
        let n = idle(item);
        *n += 1;
        if *n > after {
            free.push(*name);
        }
    }
    if free.is_empty() {
        return;
    }
    let _ = t.ctx.wait_idle();
    for name in free {
        if let Some(item) = items.remove(name) {
            release(t, item);
        }
    }
}

fn sorted_names<T>(items: &HashMap<&'static str, T>) -> Vec<&'static str> {
    let mut n: Vec<_> = items.keys().copied().collect();
    n.sort();
    n
}

/// An image an effect keeps across frames (a LUT, an exposure history), with the tag its
/// effect gave its contents (None: new, contents undefined).
#[derive(Debug)]
pub(crate) struct PersistentImage {
    image: vk::Image,
    view: vk::ImageView,
    format: vk::Format,
    extent: (u32, u32),
    tag: Option<u64>,
    /// Frames since an effect last asked for it.
    idle: usize,
}

/// The renderer's persistent post-effect images, by name; one no frame asked for since every
/// frame in flight finished is freed (an effect turned off costs nothing).
#[derive(Debug, Default)]
pub(crate) struct PersistentImages {
    images: HashMap<&'static str, PersistentImage>,
}

impl PersistentImages {
    /// After a frame: counts idle frames and frees images idle for `after` frames.
    pub(crate) fn end_frame(&mut self, t: &mut Tracker<'_>, after: usize) {
        expire(
            &mut self.images,
            t,
            after,
            |i| &mut i.idle,
            |t, i| t.release_image(i.image, i.view, false),
        );
    }

    pub(crate) fn bytes(&self) -> u64 {
        self.images
            .values()
            .map(|i| i.extent.0 as u64 * i.extent.1 as u64 * texel_bytes(i.format))
            .sum()
    }

    pub(crate) fn names(&self) -> Vec<&'static str> {
        sorted_names(&self.images)
    }
}

/// Bytes a texel of the formats post effects use.
fn texel_bytes(f: vk::Format) -> u64 {
    match f {
        vk::Format::R32G32B32A32_SFLOAT => 16,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        _ => 4,
    }
}

/// A persistent image as an effect sees it this frame.
#[derive(Debug, Clone)]
pub struct Persistent {
    pub image: GraphImage,
    /// What the effect said its contents are (None: new or remade, undefined).
    pub tag: Option<u64>,
}

pub(crate) type FullscreenKey = (&'static str, FullscreenSpec);

impl GpuCache<'_, '_> {
    /// A pipeline drawing `shader` (its `vs_main` should come from
    /// `#include "common/fullscreen.wgsl"`) into `format`, sampling `inputs` images (bindings
    /// 0.., then a linear clamp sampler) with `push_bytes` of fragment push constants. Made on
    /// first use.
    pub fn fullscreen_pipeline(
        &mut self,
        shader: &ShaderDesc,
        format: vk::Format,
        inputs: u32,
        push_bytes: u32,
    ) -> Result<FullscreenPipeline, GpuError> {
        self.fullscreen_pipeline_with(shader, format, inputs, push_bytes, false)
    }

    /// [`Self::fullscreen_pipeline`] with a uniform buffer when `uniform`.
    pub fn fullscreen_pipeline_with(
        &mut self,
        shader: &ShaderDesc,
        format: vk::Format,
        inputs: u32,
        push_bytes: u32,
        uniform: bool,
    ) -> Result<FullscreenPipeline, GpuError> {
        self.fullscreen_pipeline_spec(
            shader,
            FullscreenSpec {
                format,
                inputs,
                push_bytes,
                uniform,
                blend: false,
                samples: 1,
                keywords: crate::material::Keywords::NONE,
            },
        )
    }

    /// A full-screen pipeline as `spec` says: a uniform buffer at the binding after the
    /// sampler when `spec.uniform` ([`Self::uniform`], [`fullscreen_with`]), blending,
    /// samples, the shader's variant.
    pub fn fullscreen_pipeline_spec(
        &mut self,
        shader: &ShaderDesc,
        spec: FullscreenSpec,
    ) -> Result<FullscreenPipeline, GpuError> {
        let FullscreenSpec {
            format,
            inputs,
            push_bytes,
            uniform,
            ..
        } = spec;
        let key = (shader.file, spec);
        if let Some(p) = self.pipelines.get(&key) {
            return Ok(*p);
        }
        let compiled = self.shaders.get(shader, spec.keywords)?;
        let module = self.t.shader(&compiled.spirv)?;
        let mut bindings = sampled_bindings(inputs, true);
        if uniform {
            bindings.push(
                vk::DescriptorSetLayoutBinding::default()
                    .binding(inputs + 1)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT),
            );
        }
        let set_layout = self.t.set_layout(&bindings)?;
        let ranges = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::FRAGMENT,
            offset: 0,
            size: push_bytes,
        }];
        let set_layouts = [set_layout];
        let mut info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        if push_bytes > 0 {
            info = info.push_constant_ranges(&ranges);
        }
        let layout = self.t.layout(&info)?;
        let mut desc = PipelineDesc::new(module, layout, format, None);
        desc.samples = spec.samples.max(1);
        if spec.blend {
            desc.blend = crate::material::Blend::Alpha;
        }
        let pipeline = self.t.simple_pipeline(&desc)?;
        let p = FullscreenPipeline {
            pipeline,
            layout,
            set_layout,
            inputs,
            push_bytes,
            uniform,
        };
        self.pipelines.insert(key, p);
        Ok(p)
    }

    /// The image `name` kept across frames (made, or remade at another format or size, with
    /// undefined contents). Usable as a colour attachment and sampled.
    pub fn persistent_image(
        &mut self,
        name: &'static str,
        format: vk::Format,
        extent: (u32, u32),
    ) -> Result<Persistent, GpuError> {
        let stale = self
            .persistent
            .images
            .get(name)
            .is_some_and(|i| i.format != format || i.extent != extent);
        if stale {
            let _ = self.t.ctx.wait_idle();
            let old = self.persistent.images.remove(name).expect("checked");
            self.t.release_image(old.image, old.view, false);
        }
        if !self.persistent.images.contains_key(name) {
            let (image, view) = self.t.image(
                name,
                format,
                extent.0,
                extent.1,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
                vk::ImageAspectFlags::COLOR,
            )?;
            self.persistent.images.insert(
                name,
                PersistentImage {
                    image,
                    view,
                    format,
                    extent,
                    tag: None,
                    idle: 0,
                },
            );
        }
        let img = self.persistent.images.get_mut(name).expect("made above");
        img.idle = 0;
        Ok(Persistent {
            image: GraphImage::new(img.image, img.view, img.format, img.extent),
            tag: img.tag,
        })
    }

    /// This frame's copy of the uniform buffer `name`, holding `data` (made on first use, and
    /// remade larger when `data` outgrows it). For data beyond the 128 bytes of push constants
    /// (fog volumes); the pass reads it through [`fullscreen_with`].
    pub fn uniform(&mut self, name: &'static str, data: &[u8]) -> Result<UniformRange, GpuError> {
        let bytes = (data.len() as u64).max(16).next_multiple_of(16);
        let small = self
            .buffers
            .buffers
            .get(name)
            .is_some_and(|b| b.bytes < bytes);
        if small {
            let _ = self.t.ctx.wait_idle();
            let old = self.buffers.buffers.remove(name).expect("checked");
            for (buffer, _) in old.copies {
                self.t.release_buffer(buffer);
            }
        }
        if !self.buffers.buffers.contains_key(name) {
            let mut copies = Vec::new();
            for _ in 0..crate::frame::view::FRAMES_IN_FLIGHT {
                copies.push(self.t.buffer(
                    name,
                    bytes,
                    vk::BufferUsageFlags::UNIFORM_BUFFER,
                    gpu_allocator::MemoryLocation::CpuToGpu,
                )?);
            }
            self.buffers.buffers.insert(
                name,
                PostBuffer {
                    copies,
                    bytes,
                    idle: 0,
                },
            );
        }
        let b = self.buffers.buffers.get_mut(name).expect("made above");
        b.idle = 0;
        let (buffer, memory) = b.copies[self.slot % b.copies.len()];
        let size = b.bytes;
        self.t.mapped(memory)?[..data.len()].copy_from_slice(data);
        Ok(UniformRange {
            buffer,
            bytes: size,
        })
    }

    /// Records what the persistent image `name` holds once this frame's passes have run.
    pub fn set_tag(&mut self, name: &'static str, tag: u64) {
        if let Some(i) = self.persistent.images.get_mut(name) {
            i.tag = Some(tag);
        }
    }

    /// The shader library (to register includes an effect's shaders use).
    pub fn shaders(&mut self) -> &mut ShaderLibrary {
        self.shaders
    }
}

/// The image an effect writes when it is not last: `target` if given, else a new image like
/// `like` (same format and size).
pub fn intermediate(
    g: &mut FrameGraph<'_>,
    name: &'static str,
    like: Img,
    target: Option<Img>,
) -> Img {
    if let Some(t) = target {
        return t;
    }
    let desc = g
        .desc(like)
        .unwrap_or_else(|| ImageDesc::view(name, vk::Format::R16G16B16A16_SFLOAT));
    g.create(ImageDesc {
        name,
        size: crate::graph::Size::View,
        mips: 1,
        samples: 1,
        ..desc
    })
}

/// The image an LDR effect writes: `target` if it is the last effect, else a new image of
/// the output's format named `name`; with the format actually written.
pub fn ldr_target(
    g: &mut FrameGraph<'_>,
    name: &'static str,
    view: &ViewInfo,
    target: Option<Img>,
) -> (Img, vk::Format) {
    let dst = target.unwrap_or_else(|| g.create(ImageDesc::view(name, view.output_format)));
    let format = g.desc(dst).map_or(view.output_format, |d| d.format);
    (dst, format)
}

/// A single-triangle pass named `name`: samples `inputs`, writes every pixel of `dst`.
pub fn fullscreen(
    g: &mut FrameGraph<'_>,
    name: &'static str,
    pipeline: FullscreenPipeline,
    inputs: &[Img],
    dst: Img,
    push: Vec<u8>,
) {
    fullscreen_with(g, name, pipeline, inputs, dst, push, None)
}

/// [`fullscreen`] with a uniform buffer for a pipeline that reads one.
pub fn fullscreen_with(
    g: &mut FrameGraph<'_>,
    name: &'static str,
    pipeline: FullscreenPipeline,
    inputs: &[Img],
    dst: Img,
    push: Vec<u8>,
    uniform: Option<UniformRange>,
) {
    fullscreen_pass(
        g,
        name,
        pipeline,
        inputs,
        dst,
        Load::DontCare,
        push,
        uniform,
    )
}

/// A full-screen pass drawn onto `dst`'s contents (a blending pipeline: scene-stage effects).
pub fn fullscreen_onto(
    g: &mut FrameGraph<'_>,
    name: &'static str,
    pipeline: FullscreenPipeline,
    inputs: &[Img],
    dst: Img,
    push: Vec<u8>,
    uniform: Option<UniformRange>,
) {
    fullscreen_pass(g, name, pipeline, inputs, dst, Load::Keep, push, uniform)
}

#[allow(clippy::too_many_arguments)]
fn fullscreen_pass(
    g: &mut FrameGraph<'_>,
    name: &'static str,
    pipeline: FullscreenPipeline,
    inputs: &[Img],
    dst: Img,
    load: Load,
    push: Vec<u8>,
    uniform: Option<UniformRange>,
) {
    let mut b = g.pass(name);
    for i in inputs {
        b = b.uses(*i, Use::Sampled);
    }
    let inputs = inputs.to_vec();
    b.uses(dst, Use::Color(load)).record(move |rec, views| {
        let imgs = inputs
            .iter()
            .map(|i| views.image(*i))
            .collect::<Result<Vec<_>, _>>()?;
        rec.draw_fullscreen_with(&pipeline, &imgs, &push, uniform)
    });
}
