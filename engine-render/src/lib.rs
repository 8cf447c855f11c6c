//! # engine-render
//!
//! Owns: the Vulkan layer (`vk`, the only code with `unsafe` in the workspace), the frame
//! graph (`graph`), the camera renderer and its passes (`frame`), lighting, material kinds and
//! their shaders (`material`), the post-effect stack (`post_fx`) and platform profiles
//! (`profile`).
//!
//! Must not depend on: engine-physics or engine-ik.
//!
//! ```no_run
//! use engine_render::{camera::CameraSetup, profile::Pc, vk, FrameSettings, Renderer};
//! let asset = engine_core::gltf::load_file("scene.gltf").expect("a scene file");
//! let scene = asset.main_scene().expect("a scene");
//! let ctx = vk::GpuContext::new(&vk::ContextOptions::default()).expect("a Vulkan device");
//! let mut r = Renderer::new(&ctx, &Pc, &asset, scene, Default::default()).expect("uploads");
//! let camera = CameraSetup::auto(&scene.world_aabb(&asset), 16.0 / 9.0);
//! let frame = r.render(&asset, scene, &camera, &FrameSettings::default()).expect("a frame");
//! println!("{} draws in {:?}", frame.stats.draws, frame.stats.passes);
//! ```
//!
//! docs/rendering.md describes the frame, the graph, the shaders and their variants, the Lit
//! BRDF, the profiles and the tests; docs/porting.md how to add a profile.

pub mod camera;
pub mod frame;
pub mod graph;
pub mod lighting;
pub mod material;
pub mod post_fx;
pub mod profile;
pub mod vk;

pub use frame::prepared::{prepare_scene, PreparedScene};
pub use frame::render_scene;
pub use frame::renderer::{Renderer, RendererOptions, SceneId, WorldScene};
pub use frame::view::{
    Frame, FrameSettings, FrameStats, GizmoLine, Gizmos, Sky, SkyGradient, DEFAULT_BACKGROUND,
    FRAMES_IN_FLIGHT,
};
pub use lighting::{brdf, Lighting, DEFAULT_AMBIENT};
pub use material::{MaterialEditError, MaterialKind, MaterialRegistry};
pub use post_fx::{PostEffect, PostStack};
pub use vk::MemoryReport;

/// docs/porting.md: its worked example is compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../../docs/porting.md")]
pub struct PortingDoc;
