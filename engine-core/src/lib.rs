//! # engine-core
//!
//! Owns: math (a re-export of `glam` plus [`Transform`] and [`Aabb`]), the scene model
//! ([`scene`]: nodes, meshes, materials, textures, lights, cameras, extras), import of glTF 2.0
//! files ([`gltf`]: `.gltf` and `.glb`, with `KHR_lights_punctual`,
//! `KHR_materials_emissive_strength`, `KHR_texture_transform` and `KHR_materials_unlit`),
//! images ([`image`]: PNG and JPEG through the `image` crate, HDR OpenEXR through `exr`),
//! stable [`Guid`]s and the typed import errors ([`error`]).
//!
//! Must not depend on: Vulkan or any renderer, physics, IK, or the game. Every other crate of
//! the engine reads scenes through this one.
//!
//! ```no_run
//! let asset = engine_core::gltf::load_file("level.gltf").expect("a readable level");
//! for scene in &asset.scenes {
//!     let summary = engine_core::summary::SceneSummary::of(&asset, scene);
//!     println!("{}: {} triangles", scene.name.as_deref().unwrap_or("?"), summary.triangles);
//! }
//! ```

pub mod canvas;
pub mod error;
pub mod gltf;
pub mod guid;
pub mod image;
pub mod level;
pub mod light;
pub mod lod;
pub mod math;
pub mod procedural;
pub mod scene;
pub mod sh;
pub mod streaming;
pub mod summary;

pub use error::{ImportError, ImportWarning};
pub use guid::Guid;
pub use math::{Aabb, Transform};
pub use scene::{Scene, SceneAsset};
