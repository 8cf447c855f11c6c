//! The Vulkan layer: the only module of the workspace with `unsafe`, split by Vulkan concept.
//! Each block says why it is sound; every object created here is destroyed exactly once, in
//! reverse order, by its owner's `Drop` (the validation layer checks this at shutdown in the
//! tests).
//!
//! - `device` — entry, instance, validation messenger, physical device choice, queue,
//!   allocator, command pool ([`GpuContext`]).
//! - `tracker` — ownership: every object a piece of work creates, destroyed once.
//! - `memory` — buffers, mappings, the memory report; `image` — images, views, the frame
//!   graph's physical images, texture uploads; `descriptor` — layouts, pools, writes;
//!   `pipeline` — modules, layouts, the pipeline cache, one fixed-function builder;
//!   `command` — submissions and the safe [`Recorder`] passes record into.
//! - `background` — the context's pipeline-compile thread and each renderer's queue to it.
//! - `conv` — every engine-enum → Vulkan mapping as tables (HDR formats, load/store ops).
//! - `readback` — the offscreen output and its decoding; `swapchain` — [`WindowTarget`];
//!   `offscreen` — the test triangle; `compute` — compute pipelines and the histogram
//!   dispatch.

pub(crate) mod background;
pub(crate) mod command;
pub(crate) mod compute;
pub(crate) mod conv;
pub(crate) mod descriptor;
mod device;
pub(crate) mod image;
pub(crate) mod memory;
mod offscreen;
pub(crate) mod pipeline;
pub(crate) mod readback;
pub(crate) mod swapchain;
mod tracker;
pub(crate) mod upload;

pub use command::{FullscreenPipeline, Recorder, UniformRange};
pub use compute::ComputePipeline;
pub use conv::decode_b10g11r11;
pub use device::{ContextOptions, GpuContext, GpuError, ValidationMessages};
pub use image::GraphImage;
pub use memory::MemoryReport;
pub use offscreen::{render_test_triangle, RgbaImage};
pub use swapchain::{choose_format, swapchain_extent, WindowTarget};
pub(crate) use tracker::Tracker;
