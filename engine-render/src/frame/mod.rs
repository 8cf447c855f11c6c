//! The camera renderer: what runs each frame, in the design's order. `renderer` owns the
//! subsystems and plans the frame graph; `draw_list` culls, sorts and batches; `slots` holds
//! the per-frame-in-flight resources; `passes/` has one file per pass; `view` the settings,
//! output and statistics types.

pub(crate) mod draw_list;
pub(crate) mod lights_gpu;
pub mod lod;
pub(crate) mod passes;
pub mod prepared;
pub mod renderer;
pub(crate) mod scene_gpu;
pub(crate) mod shadow_plan;
pub mod shadows_gpu;
pub(crate) mod slots;
pub mod view;

use crate::camera::CameraSetup;
use crate::profile::Profile;
use crate::vk::{GpuContext, GpuError};
use engine_core::scene::{Scene, SceneAsset};
use renderer::{Renderer, RendererOptions};
use view::{Frame, FrameSettings};

/// Renders `scene` seen by `camera` once (a development build: unsupported materials in
/// magenta).
pub fn render_scene(
    ctx: &GpuContext,
    profile: &dyn Profile,
    asset: &SceneAsset,
    scene: &Scene,
    camera: &CameraSetup,
    settings: &FrameSettings,
) -> Result<Frame, GpuError> {
    let mut r = Renderer::new(
        ctx,
        profile,
        asset,
        scene,
        RendererOptions {
            development: true,
            ..Default::default()
        },
    )?;
    r.render(asset, scene, camera, settings)
}
