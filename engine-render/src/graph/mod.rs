//! The frame graph: a frame described as passes that declare how they use images, rebuilt every
//! frame, from which everything error-prone is derived — image usage flags, layouts,
//! `synchronization2` barriers, load/store ops, which passes run at all and which share one
//! `vkCmdBeginRendering`.
//!
//! This module is safe and makes no Vulkan calls: it uses `ash`'s enums and flags as plain data,
//! and its derivation ([`FrameGraph::compile`]) is unit-tested without a GPU. The Vulkan layer
//! turns a [`Compiled`] graph into commands (`vk::command::Recorder`), and the pool
//! ([`pool`]) keeps physical images across frames.
//!
//! Rules (docs/rendering.md, "Frame graph"):
//! - Passes run in the order they were added; the graph never reorders them.
//! - A pass is kept when it has effects outside the graph ([`PassBuilder::external`]) or writes
//!   something a kept pass or an [`FrameGraph::output`] reads; the others are dropped, and an
//!   image only dropped passes use is never allocated.
//! - A barrier is emitted when the layout changes or either side writes; reads after reads of
//!   the same layout share the earlier barrier (a reader in a stage the earlier barrier did
//!   not cover gets its own).
//! - Attachments are stored only when a later pass or an output reads them.
//! - Adjacent passes with the same attachments, loading them (`Load::Keep`), needing no barrier
//!   for their other uses, share one rendering instance (rasterisation order orders them).

mod execute;
pub mod pool;

pub(crate) use execute::{execute, resolve};

use std::collections::HashMap;

use ash::vk;

use crate::vk::{GraphImage, Recorder};

/// A virtual image of this frame's graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Img(pub(crate) u32);

/// What an attachment holds when a pass starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Load {
    /// Cleared to this colour.
    Clear([f32; 4]),
    /// Depth cleared to this value.
    ClearDepth(f32),
    /// The previous contents (a read of what earlier passes wrote).
    Keep,
    /// Anything: the pass overwrites every pixel it needs.
    DontCare,
}

/// How a pass uses an image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Use {
    /// Colour attachment.
    Color(Load),
    /// Depth attachment; `true` when the pass writes depth.
    Depth(Load, bool),
    /// Read in a fragment shader (depth images too: fog, soft particles).
    Sampled,
    /// Read in a compute shader (the luminance histogram).
    ComputeSampled,
    /// The resolve target of the pass's multisampled attachment of the same aspect (colour:
    /// the average of the samples; depth: sample 0), written when the rendering instance
    /// ends. A pass with a resolve starts an instance of its own.
    Resolve,
    /// Source of a copy.
    CopySrc,
    /// Presented to a window (outputs only).
    Present,
}

impl Use {
    fn load(self) -> Option<Load> {
        match self {
            Use::Color(l) | Use::Depth(l, _) => Some(l),
            _ => None,
        }
    }

    /// Whether the use reads the image's earlier contents.
    fn reads(self) -> bool {
        match self {
            Use::Color(l) | Use::Depth(l, _) => l == Load::Keep,
            Use::Sampled | Use::ComputeSampled | Use::CopySrc | Use::Present => true,
            Use::Resolve => false,
        }
    }

    /// Whether the use writes the image.
    fn writes(self) -> bool {
        matches!(self, Use::Color(_) | Use::Depth(_, true) | Use::Resolve)
    }

    fn is_attachment(self) -> bool {
        matches!(self, Use::Color(_) | Use::Depth(..) | Use::Resolve)
    }
}

/// Synchronisation scope and layout of one use (the Vulkan layer's table, `vk::conv::access`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Access {
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    pub layout: vk::ImageLayout,
}

/// The usage flag a use needs on its image (a depth image's resolve target: see
/// [`usage_of_image`]).
pub fn usage_of(u: Use) -> vk::ImageUsageFlags {
    match u {
        Use::Resolve => vk::ImageUsageFlags::COLOR_ATTACHMENT,
        Use::Color(_) => vk::ImageUsageFlags::COLOR_ATTACHMENT,
        Use::Depth(..) => vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
        Use::Sampled | Use::ComputeSampled => vk::ImageUsageFlags::SAMPLED,
        Use::CopySrc => vk::ImageUsageFlags::TRANSFER_SRC,
        Use::Present => vk::ImageUsageFlags::empty(),
    }
}

/// The usage flag a use needs on an image of `format`.
pub fn usage_of_image(u: Use, format: vk::Format) -> vk::ImageUsageFlags {
    match u {
        Use::Resolve if is_depth(format) => vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
        _ => usage_of(u),
    }
}

/// Stages, access and layout of a use of an image (`depth`: a depth format).
pub fn access_of(u: Use, depth: bool) -> Access {
    use vk::AccessFlags2 as A;
    use vk::ImageLayout as L;
    use vk::PipelineStageFlags2 as S;
    let tests = S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS;
    let (stage, access, layout) = match u {
        Use::Color(l) => (
            S::COLOR_ATTACHMENT_OUTPUT,
            if l == Load::Keep {
                A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE
            } else {
                A::COLOR_ATTACHMENT_WRITE
            },
            L::COLOR_ATTACHMENT_OPTIMAL,
        ),
        Use::Depth(_, write) => (
            tests,
            if write {
                A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE
            } else {
                A::DEPTH_STENCIL_ATTACHMENT_READ
            },
            L::DEPTH_ATTACHMENT_OPTIMAL,
        ),
        // SHADER_READ, not SHADER_SAMPLED_READ: layer 1.3.239 warns on the latter.
        Use::Sampled => (
            S::FRAGMENT_SHADER,
            A::SHADER_READ,
            if depth {
                L::DEPTH_READ_ONLY_OPTIMAL
            } else {
                L::SHADER_READ_ONLY_OPTIMAL
            },
        ),
        Use::ComputeSampled => (
            S::COMPUTE_SHADER,
            A::SHADER_READ,
            if depth {
                L::DEPTH_READ_ONLY_OPTIMAL
            } else {
                L::SHADER_READ_ONLY_OPTIMAL
            },
        ),
        // Resolves run at the end of the instance, in the colour-output stage for either
        // aspect (depth ones too).
        Use::Resolve => (
            S::COLOR_ATTACHMENT_OUTPUT,
            A::COLOR_ATTACHMENT_WRITE,
            if depth {
                L::DEPTH_ATTACHMENT_OPTIMAL
            } else {
                L::COLOR_ATTACHMENT_OPTIMAL
            },
        ),
        Use::CopySrc => (S::COPY, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL),
        Use::Present => (S::NONE, A::NONE, L::PRESENT_SRC_KHR),
    };
    Access {
        stage,
        access,
        layout,
    }
}

/// How large a transient image is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Size {
    Absolute(u32, u32),
    /// The view's size.
    View,
    /// The view's size divided by this (rounded up, at least 1).
    ViewDiv(u32),
}

impl Size {
    pub fn resolve(self, view: (u32, u32)) -> (u32, u32) {
        match self {
            Size::Absolute(w, h) => (w.max(1), h.max(1)),
            Size::View => (view.0.max(1), view.1.max(1)),
            Size::ViewDiv(d) => {
                let d = d.max(1);
                (view.0.div_ceil(d).max(1), view.1.div_ceil(d).max(1))
            }
        }
    }
}

/// Which line of the memory report an image counts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Category {
    RenderTargets,
    Textures,
}

/// A transient image: made by the pool (or reused from an earlier frame) when a kept pass uses
/// it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    pub name: &'static str,
    pub format: vk::Format,
    pub size: Size,
    pub mips: u32,
    pub category: Category,
    /// Samples per pixel (1, 2 or 4: MSAA targets).
    pub samples: u32,
}

impl ImageDesc {
    /// A single-level image of the view's size.
    pub fn view(name: &'static str, format: vk::Format) -> ImageDesc {
        ImageDesc {
            name,
            format,
            size: Size::View,
            mips: 1,
            category: Category::RenderTargets,
            samples: 1,
        }
    }

    pub fn samples(self, samples: u32) -> ImageDesc {
        ImageDesc {
            samples: samples.max(1),
            ..self
        }
    }

    pub fn size(self, size: Size) -> ImageDesc {
        ImageDesc { size, ..self }
    }

    pub fn mips(self, mips: u32) -> ImageDesc {
        ImageDesc {
            mips: mips.max(1),
            ..self
        }
    }

    pub fn category(self, category: Category) -> ImageDesc {
        ImageDesc { category, ..self }
    }
}

/// Whether `format` is a depth format (its views and layouts use the depth aspect).
pub fn is_depth(format: vk::Format) -> bool {
    matches!(
        format,
        vk::Format::D32_SFLOAT
            | vk::Format::D16_UNORM
            | vk::Format::D24_UNORM_S8_UINT
            | vk::Format::D32_SFLOAT_S8_UINT
            | vk::Format::X8_D24_UNORM_PACK32
    )
}

/// The state an imported image is in when the frame starts: the last access to it (earlier
/// frames, the swapchain's acquire) and whether its contents matter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Prior {
    pub access: Access,
    /// false: the frame may discard the contents (transition from UNDEFINED).
    pub keep: bool,
}

impl Prior {
    /// After `u` (e.g. last frame's copy), contents kept.
    pub fn after(u: Use, depth: bool) -> Prior {
        Prior {
            access: access_of(u, depth),
            keep: true,
        }
    }

    /// Nothing to keep, but earlier GPU work in `stage` must be done before the first write
    /// (a swapchain image: the acquire semaphore's stage).
    pub fn discard(stage: vk::PipelineStageFlags2) -> Prior {
        Prior {
            access: Access {
                stage,
                access: vk::AccessFlags2::NONE,
                layout: vk::ImageLayout::UNDEFINED,
            },
            keep: false,
        }
    }
}

/// Why a graph could not be compiled or a pass could not record.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraphError {
    #[error("pass {pass:?} uses image {image} which is not part of this frame's graph")]
    UnknownImage { pass: &'static str, image: u32 },
    #[error("pass {pass:?} uses mip {mip} of {image:?}, which has {mips}")]
    NoSuchMip {
        pass: &'static str,
        image: &'static str,
        mip: u32,
        mips: u32,
    },
    #[error("pass {pass:?} reads {image:?} (mip {mip}) before any pass wrote it")]
    ReadBeforeWrite {
        pass: &'static str,
        image: &'static str,
        mip: u32,
    },
    #[error("pass {pass:?} declares {image:?} twice")]
    DeclaredTwice {
        pass: &'static str,
        image: &'static str,
    },
    #[error("pass {pass:?} has attachments of different sizes")]
    MixedExtents { pass: &'static str },
    #[error("image {0} used as an output is not part of this frame's graph")]
    UnknownOutput(u32),
    #[error("pass {pass:?} touched {image:?}, which it did not declare")]
    Undeclared {
        pass: &'static str,
        image: &'static str,
    },
    #[error("the {0} use is for outputs only")]
    OutputOnly(&'static str),
}

/// What a pass's recording closure gets from the graph for the images it declared.
pub struct Views<'v> {
    pub(crate) pass: &'static str,
    pub(crate) declared: Vec<Img>,
    pub(crate) images: &'v [Option<GraphImage>],
    pub(crate) names: &'v [&'static str],
    pub(crate) extent: (u32, u32),
}

impl Views<'_> {
    /// The physical image behind `img`, which this pass must have declared.
    pub fn image(&self, img: Img) -> Result<&GraphImage, GraphError> {
        let name = self
            .names
            .get(img.0 as usize)
            .copied()
            .unwrap_or("(unknown)");
        if !self.declared.contains(&img) {
            return Err(GraphError::Undeclared {
                pass: self.pass,
                image: name,
            });
        }
        self.images
            .get(img.0 as usize)
            .and_then(|i| i.as_ref())
            .ok_or(GraphError::Undeclared {
                pass: self.pass,
                image: name,
            })
    }

    /// The pass's render area (its attachments' size; the view's for passes without).
    pub fn extent(&self) -> (u32, u32) {
        self.extent
    }
}

/// A pass's recording: runs at execute time with the frame's command recorder.
pub type RecordFn<'f> =
    Box<dyn FnOnce(&mut Recorder<'_>, &Views<'_>) -> Result<(), crate::vk::GpuError> + 'f>;

pub(crate) struct PassDecl<'f> {
    pub name: &'static str,
    pub uses: Vec<(Img, Option<u32>, Use)>,
    pub external: bool,
    pub record: Option<RecordFn<'f>>,
}

pub(crate) enum Origin {
    Transient(ImageDesc),
    Imported {
        image: GraphImage,
        prior: Prior,
        name: &'static str,
    },
}

/// One frame's passes and images, in the order they were added.
pub struct FrameGraph<'f> {
    pub(crate) view: (u32, u32),
    pub(crate) images: Vec<Origin>,
    pub(crate) passes: Vec<PassDecl<'f>>,
    pub(crate) outputs: Vec<(Img, Use)>,
}

/// Adds the uses of one pass; ends with [`PassBuilder::record`].
pub struct PassBuilder<'g, 'f> {
    graph: &'g mut FrameGraph<'f>,
    index: usize,
}

impl<'g, 'f> PassBuilder<'g, 'f> {
    /// Declares a use of every mip level of `img`.
    pub fn uses(self, img: Img, how: Use) -> Self {
        self.graph.passes[self.index].uses.push((img, None, how));
        self
    }

    /// Declares a use of one mip level of `img` (bloom chains, atlas tiles).
    pub fn uses_mip(self, img: Img, mip: u32, how: Use) -> Self {
        self.graph.passes[self.index]
            .uses
            .push((img, Some(mip), how));
        self
    }

    /// The pass has effects outside the graph (writes a buffer the CPU reads): always kept.
    pub fn external(self) -> Self {
        self.graph.passes[self.index].external = true;
        self
    }

    /// The commands of the pass, run at execute time (never if the pass is dropped).
    pub fn record(
        self,
        f: impl FnOnce(&mut Recorder<'_>, &Views<'_>) -> Result<(), crate::vk::GpuError> + 'f,
    ) {
        self.graph.passes[self.index].record = Some(Box::new(f));
    }
}

impl<'f> FrameGraph<'f> {
    /// An empty graph for a view of `width` × `height` pixels.
    pub fn new(view: (u32, u32)) -> FrameGraph<'f> {
        FrameGraph {
            view,
            images: Vec::new(),
            passes: Vec::new(),
            outputs: Vec::new(),
        }
    }

    /// The view size transient images are relative to.
    pub fn view(&self) -> (u32, u32) {
        self.view
    }

    /// A transient image (allocated only if a kept pass uses it).
    pub fn create(&mut self, desc: ImageDesc) -> Img {
        self.images.push(Origin::Transient(desc));
        Img(self.images.len() as u32 - 1)
    }

    /// A persistent image (swapchain image, offscreen output, atlases, LUTs) in state `prior`.
    pub fn import(&mut self, name: &'static str, image: GraphImage, prior: Prior) -> Img {
        self.images.push(Origin::Imported { image, prior, name });
        Img(self.images.len() as u32 - 1)
    }

    /// `img` leaves the graph in the state of `then` (Present, CopySrc for a readback, Sampled
    /// for a persistent LUT); the passes writing it are kept.
    pub fn output(&mut self, img: Img, then: Use) {
        self.outputs.push((img, then));
    }

    /// Adds a pass named `name` after every pass added so far.
    pub fn pass(&mut self, name: &'static str) -> PassBuilder<'_, 'f> {
        self.passes.push(PassDecl {
            name,
            uses: Vec::new(),
            external: false,
            record: None,
        });
        let index = self.passes.len() - 1;
        PassBuilder { graph: self, index }
    }

    /// The description of `img` (an imported image's actual format, size and mips).
    pub fn desc(&self, img: Img) -> Option<ImageDesc> {
        match self.images.get(img.0 as usize)? {
            Origin::Transient(d) => Some(*d),
            Origin::Imported { image, name, .. } => Some(ImageDesc {
                name,
                format: image.format,
                size: Size::Absolute(image.extent.0, image.extent.1),
                mips: image.mips,
                category: Category::RenderTargets,
                samples: 1,
            }),
        }
    }

    fn name_of(&self, img: Img) -> &'static str {
        self.desc(img).map_or("(unknown)", |d| d.name)
    }

    fn mips_of(&self, img: Img) -> u32 {
        self.desc(img).map_or(1, |d| d.mips)
    }

    fn extent_of(&self, img: Img, mip: u32) -> (u32, u32) {
        let (w, h) = self.desc(img).map_or((1, 1), |d| d.size.resolve(self.view));
        ((w >> mip).max(1), (h >> mip).max(1))
    }

    /// Derives everything the Vulkan layer needs (see the module documentation).
    pub fn compile(&self) -> Result<Compiled, GraphError> {
        compile(self)
    }
}

/// One attachment of a rendering instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attachment {
    pub image: Img,
    pub mip: u32,
    pub load: Load,
    /// Stored at the end of the rendering instance (a later pass or an output reads it).
    pub store: bool,
}

/// A `vkCmdBeginRendering`.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendering {
    pub color: Vec<Attachment>,
    pub depth: Option<Attachment>,
    pub extent: (u32, u32),
    /// Resolve targets of the first colour attachment and of the depth attachment.
    pub color_resolve: Option<Img>,
    pub depth_resolve: Option<Img>,
}

/// One image memory barrier (mips `base .. base + count`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Barrier {
    pub image: Img,
    pub base_mip: u32,
    pub mip_count: u32,
    pub src: Access,
    pub dst: Access,
}

/// A pass that survived culling, with what to do before it.
#[derive(Debug, Clone, PartialEq)]
pub struct CompiledPass {
    /// Its index among the passes added.
    pub index: usize,
    pub name: &'static str,
    pub barriers: Vec<Barrier>,
    /// Some: begins a rendering instance (ending the previous one). None with
    /// `continues_rendering`: draws into the previous pass's instance.
    pub rendering: Option<Rendering>,
    pub continues_rendering: bool,
}

/// A transient image the frame uses, with the usage its uses need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompiledImage {
    pub desc: ImageDesc,
    pub extent: (u32, u32),
    pub usage: vk::ImageUsageFlags,
}

/// The derivation of a graph.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Compiled {
    pub passes: Vec<CompiledPass>,
    /// Names of passes dropped because their results reach no output.
    pub culled: Vec<&'static str>,
    /// Per virtual image: Some for transients a kept pass uses (to allocate), None otherwise.
    pub transients: Vec<Option<CompiledImage>>,
    /// Barriers after the last pass: outputs into their final state.
    pub final_barriers: Vec<Barrier>,
}

impl Compiled {
    /// Every barrier, in order (before passes, then final).
    pub fn barriers(&self) -> impl Iterator<Item = &Barrier> {
        self.passes
            .iter()
            .flat_map(|p| &p.barriers)
            .chain(&self.final_barriers)
    }

    /// The kept passes' names in order.
    pub fn pass_names(&self) -> Vec<&'static str> {
        self.passes.iter().map(|p| p.name).collect()
    }
}

/// Per (image, mip): where the last write happened and which reads it was made visible to.
#[derive(Debug, Clone, Copy)]
struct State {
    layout: vk::ImageLayout,
    /// The last write (or layout transition) not yet followed by a write: its stage and access.
    write: Option<(vk::PipelineStageFlags2, vk::AccessFlags2)>,
    /// Reads since the last write (WAR: a later write waits for them).
    readers: vk::PipelineStageFlags2,
    /// Stages and accesses the last write was made visible to.
    visible: (vk::PipelineStageFlags2, vk::AccessFlags2),
    /// Written in this frame (or imported with contents).
    defined: bool,
}

fn compile(g: &FrameGraph<'_>) -> Result<Compiled, GraphError> {
    let n_images = g.images.len();
    // Validation of the declarations.
    for p in &g.passes {
        let mut seen: Vec<(Img, Option<u32>)> = Vec::new();
        let mut extent = None;
        for &(img, mip, u) in &p.uses {
            if img.0 as usize >= n_images {
                return Err(GraphError::UnknownImage {
                    pass: p.name,
                    image: img.0,
                });
            }
            if u == Use::Present {
                return Err(GraphError::OutputOnly("Present"));
            }
            let mips = g.mips_of(img);
            if let Some(m) = mip {
                if m >= mips {
                    return Err(GraphError::NoSuchMip {
                        pass: p.name,
                        image: g.name_of(img),
                        mip: m,
                        mips,
                    });
                }
            }
            let overlaps = seen
                .iter()
                .any(|(i, m)| *i == img && (m.is_none() || mip.is_none() || *m == mip));
            if overlaps {
                return Err(GraphError::DeclaredTwice {
                    pass: p.name,
                    image: g.name_of(img),
                });
            }
            seen.push((img, mip));
            if u.is_attachment() {
                let e = g.extent_of(img, mip.unwrap_or(0));
                if extent.is_some_and(|x| x != e) {
                    return Err(GraphError::MixedExtents { pass: p.name });
                }
                extent = Some(e);
            }
        }
    }
    for &(img, _) in &g.outputs {
        if img.0 as usize >= n_images {
            return Err(GraphError::UnknownOutput(img.0));
        }
    }
    let levels = |img: Img, mip: Option<u32>| -> std::ops::Range<u32> {
        match mip {
            Some(m) => m..m + 1,
            None => 0..g.mips_of(img),
        }
    };

    // Culling: walk backwards with the set of (image, mip) whose contents someone needs.
    let mut needed: HashMap<(Img, u32), bool> = HashMap::new();
    for &(img, _) in &g.outputs {
        for m in levels(img, None) {
            needed.insert((img, m), true);
        }
    }
    let mut alive = vec![false; g.passes.len()];
    for (pi, p) in g.passes.iter().enumerate().rev() {
        let writes_needed = p.uses.iter().any(|&(img, mip, u)| {
            u.writes() && levels(img, mip).any(|m| needed.get(&(img, m)).copied().unwrap_or(false))
        });
        if !(p.external || writes_needed) {
            continue;
        }
        alive[pi] = true;
        // Writes that do not read end the need for earlier contents; reads start one.
        for &(img, mip, u) in &p.uses {
            for m in levels(img, mip) {
                if u.reads() {
                    needed.insert((img, m), true);
                } else if u.writes() {
                    needed.insert((img, m), false);
                }
            }
        }
    }

    // Usage flags and the transients to allocate.
    let mut transients: Vec<Option<CompiledImage>> = vec![None; n_images];
    let mark = |img: Img, u: Use, transients: &mut Vec<Option<CompiledImage>>| {
        if let Origin::Transient(desc) = &g.images[img.0 as usize] {
            let slot = &mut transients[img.0 as usize];
            let c = slot.get_or_insert(CompiledImage {
                desc: *desc,
                extent: desc.size.resolve(g.view),
                usage: vk::ImageUsageFlags::empty(),
            });
            c.usage |= usage_of_image(u, desc.format);
        }
    };
    for (pi, p) in g.passes.iter().enumerate() {
        if alive[pi] {
            for &(img, _, u) in &p.uses {
                mark(img, u, &mut transients);
            }
        }
    }
    for &(img, u) in &g.outputs {
        mark(img, u, &mut transients);
    }

    // Forward walk: states, barriers, rendering instances.
    let mut states: HashMap<(Img, u32), State> = HashMap::new();
    let initial = |img: Img| -> State {
        match &g.images[img.0 as usize] {
            Origin::Transient(_) => State {
                layout: vk::ImageLayout::UNDEFINED,
                // The same physical image was used by earlier frames still on the queue:
                // order the first use after all of their work (an execution dependency).
                write: Some((
                    vk::PipelineStageFlags2::ALL_COMMANDS,
                    vk::AccessFlags2::NONE,
                )),
                readers: vk::PipelineStageFlags2::NONE,
                visible: (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE),
                defined: false,
            },
            Origin::Imported { prior, .. } => {
                // A prior write must be made visible; a prior read only waited for.
                let wrote = is_write(prior.access.access);
                State {
                    layout: if prior.keep {
                        prior.access.layout
                    } else {
                        vk::ImageLayout::UNDEFINED
                    },
                    write: wrote.then_some((prior.access.stage, prior.access.access)),
                    readers: if wrote {
                        vk::PipelineStageFlags2::NONE
                    } else {
                        prior.access.stage
                    },
                    visible: if wrote {
                        (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE)
                    } else {
                        (prior.access.stage, prior.access.access)
                    },
                    defined: prior.keep,
                }
            }
        }
    };
    let is_depth_img = |img: Img| g.desc(img).is_some_and(|d| is_depth(d.format));

    // Applies use `u` of (img, m) to its state; returns the barrier it needs (None: none, or
    // only an attachment hazard that `merged` excuses).
    let step = |st: &mut State, u: Use, depth: bool, merged: bool| -> Option<(Access, Access)> {
        let a = access_of(u, depth);
        let discard = !u.reads();
        let src_of = |st: &State| {
            let (ws, wa) = st
                .write
                .unwrap_or((vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE));
            (ws | st.readers, wa)
        };
        let out;
        if st.layout != a.layout {
            let (ss, sa) = src_of(st);
            // Contents the use does not read may be discarded (cheaper on tilers).
            let old = if discard {
                vk::ImageLayout::UNDEFINED
            } else {
                st.layout
            };
            out = Some((
                Access {
                    stage: ss,
                    access: sa,
                    layout: old,
                },
                a,
            ));
            st.layout = a.layout;
            st.write = Some((
                a.stage,
                if u.writes() {
                    a.access
                } else {
                    vk::AccessFlags2::NONE
                },
            ));
            st.readers = if u.writes() {
                vk::PipelineStageFlags2::NONE
            } else {
                a.stage
            };
            st.visible = (a.stage, a.access);
        } else if u.writes() {
            let hazard = st.write.is_some() || st.readers != vk::PipelineStageFlags2::NONE;
            out = if hazard && !(merged && u.is_attachment()) {
                let (ss, sa) = src_of(st);
                Some((
                    Access {
                        stage: ss,
                        access: sa,
                        layout: st.layout,
                    },
                    a,
                ))
            } else {
                None
            };
            st.write = Some((a.stage, a.access));
            st.readers = vk::PipelineStageFlags2::NONE;
            st.visible = (a.stage, a.access);
        } else {
            let covered = st.visible.0.contains(a.stage) && st.visible.1.contains(a.access);
            out = match st.write {
                Some((ws, wa)) if !(covered || merged && u.is_attachment()) => Some((
                    Access {
                        stage: ws,
                        access: wa,
                        layout: st.layout,
                    },
                    a,
                )),
                _ => None,
            };
            st.visible = (st.visible.0 | a.stage, st.visible.1 | a.access);
            st.readers |= a.stage;
        }
        if u.writes() {
            st.defined = true;
        }
        out
    };

    let mut passes: Vec<CompiledPass> = Vec::new();
    let mut culled = Vec::new();
    let mut last_attachments: Option<Vec<(Img, u32)>> = None;
    for (pi, p) in g.passes.iter().enumerate() {
        if !alive[pi] {
            culled.push(p.name);
            continue;
        }
        // Reads of contents nobody wrote are a bug in the pass list.
        for &(img, mip, u) in &p.uses {
            if u.reads() {
                for m in levels(img, mip) {
                    let st = states.entry((img, m)).or_insert_with(|| initial(img));
                    if !st.defined {
                        return Err(GraphError::ReadBeforeWrite {
                            pass: p.name,
                            image: g.name_of(img),
                            mip: m,
                        });
                    }
                }
            }
        }
        let attachments: Vec<(Img, u32)> = p
            .uses
            .iter()
            .filter(|(_, _, u)| u.is_attachment())
            .map(|&(img, mip, _)| (img, mip.unwrap_or(0)))
            .collect();
        // Can this pass draw into the previous pass's rendering instance?
        let mut merge = !attachments.is_empty()
            && last_attachments.as_ref() == Some(&attachments)
            && p.uses
                .iter()
                .filter(|(_, _, u)| u.is_attachment())
                .all(|(_, _, u)| u.load() == Some(Load::Keep));
        if merge {
            // Its other uses must not need a barrier (a barrier cannot go inside rendering).
            let mut trial = states.clone();
            for &(img, mip, u) in p.uses.iter().filter(|(_, _, u)| !u.is_attachment()) {
                for m in levels(img, mip) {
                    let st = trial.entry((img, m)).or_insert_with(|| initial(img));
                    if step(st, u, is_depth_img(img), true).is_some() {
                        merge = false;
                    }
                }
            }
        }
        let mut barriers: Vec<Barrier> = Vec::new();
        for &(img, mip, u) in &p.uses {
            for m in levels(img, mip) {
                let st = states.entry((img, m)).or_insert_with(|| initial(img));
                if let Some((src, dst)) = step(st, u, is_depth_img(img), merge) {
                    push_barrier(&mut barriers, img, m, src, dst);
                }
            }
        }
        let rendering = if attachments.is_empty() || merge {
            None
        } else {
            let mut color = Vec::new();
            let mut depth = None;
            let (mut color_resolve, mut depth_resolve) = (None, None);
            for &(img, mip, u) in &p.uses {
                if u == Use::Resolve {
                    if is_depth_img(img) {
                        depth_resolve = Some(img);
                    } else {
                        color_resolve = Some(img);
                    }
                    continue;
                }
                let Some(load) = u.load() else { continue };
                let a = Attachment {
                    image: img,
                    mip: mip.unwrap_or(0),
                    load,
                    store: false,
                };
                match u {
                    Use::Depth(..) => depth = Some(a),
                    _ => color.push(a),
                }
            }
            let first = attachments[0];
            Some(Rendering {
                color,
                depth,
                extent: g.extent_of(first.0, first.1),
                color_resolve,
                depth_resolve,
            })
        };
        last_attachments = if attachments.is_empty() {
            None
        } else {
            Some(attachments)
        };
        passes.push(CompiledPass {
            index: pi,
            name: p.name,
            barriers,
            rendering,
            continues_rendering: merge,
        });
    }
    // Store ops: an instance stores what a pass after its last member (or an output) reads.
    let mut k = 0;
    while k < passes.len() {
        let mut end = k + 1;
        while end < passes.len() && passes[end].continues_rendering {
            end += 1;
        }
        let last = passes[end - 1].index;
        if let Some(r) = passes[k].rendering.as_mut() {
            for a in r.color.iter_mut().chain(r.depth.iter_mut()) {
                a.store = needs_later(g, &alive, last, a.image, a.mip);
            }
        }
        k = end;
    }

    // Outputs into their final state.
    let mut final_barriers = Vec::new();
    for &(img, then) in &g.outputs {
        for m in levels(img, None) {
            let st = states.entry((img, m)).or_insert_with(|| initial(img));
            if !st.defined {
                return Err(GraphError::ReadBeforeWrite {
                    pass: "(output)",
                    image: g.name_of(img),
                    mip: m,
                });
            }
            if let Some((src, dst)) = step(st, then, is_depth_img(img), false) {
                push_barrier(&mut final_barriers, img, m, src, dst);
            }
        }
    }
    Ok(Compiled {
        passes,
        culled,
        transients,
        final_barriers,
    })
}

/// Whether `a` contains a write access.
fn is_write(a: vk::AccessFlags2) -> bool {
    a.intersects(
        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
            | vk::AccessFlags2::TRANSFER_WRITE
            | vk::AccessFlags2::SHADER_WRITE
            | vk::AccessFlags2::HOST_WRITE
            | vk::AccessFlags2::MEMORY_WRITE,
    )
}

/// Whether a kept pass after `after` (or an output) reads (img, mip) before it is overwritten.
fn needs_later(g: &FrameGraph<'_>, alive: &[bool], after: usize, img: Img, mip: u32) -> bool {
    for (pi, p) in g.passes.iter().enumerate().skip(after + 1) {
        if !alive[pi] {
            continue;
        }
        for &(i, m, u) in &p.uses {
            if i == img && m.is_none_or(|m| m == mip) {
                if u.reads() {
                    return true;
                }
                if u.writes() {
                    return false;
                }
            }
        }
    }
    g.outputs.iter().any(|(i, _)| *i == img)
}

/// Appends a barrier, extending the previous one when it is the next mip of the same change.
fn push_barrier(out: &mut Vec<Barrier>, image: Img, mip: u32, src: Access, dst: Access) {
    if let Some(b) = out.last_mut() {
        if b.image == image && b.base_mip + b.mip_count == mip && b.src == src && b.dst == dst {
            b.mip_count += 1;
            return;
        }
    }
    out.push(Barrier {
        image,
        base_mip: mip,
        mip_count: 1,
        src,
        dst,
    });
}

#[cfg(test)]
mod tests;
