//! # engine-render
//!
//! Owns: the forward render pipeline over raw Vulkan via `ash` (instance, device, memory,
//! uploads, descriptors, pipelines), render targets (headless images and `winit` swapchains),
//! the camera renderer and its passes, lighting and shadows, materials and shader variants
//! compiled from the WGSL sources in `shaders/` with `naga`, the post-FX stack and the
//! platform profiles (`pc`, `switch`) behind a `Profile` trait. It is the only crate allowed
//! to contain `unsafe`, and only inside its Vulkan layer.
//!
//! Must not depend on: engine-physics, engine-ik or the game.
//!
//! Nothing is built here yet: see the issue "Vulkan render foundation".
