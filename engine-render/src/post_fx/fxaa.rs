//! FXAA (shaders/post_fx/fxaa.wgsl) as an LDR effect after the final pass: quality presets
//! Low / Medium / High walk 4 / 8 / 12 steps along an edge. Off (`quality: None`): no pass,
//! no image, no pipeline, and the final pass writes the output directly.

use bytemuck::{Pod, Zeroable};

use super::settings::FxaaQuality;
use super::{fullscreen, GpuCache, PostEffect, PostInput, PostStage, ViewInfo};
use crate::graph::{FrameGraph, Img};
use crate::material::library::builtin;
use crate::vk::GpuError;

/// `Fxaa` in shaders/post_fx/fxaa.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct FxaaPush {
    pub inv_size: [f32; 2],
    pub steps: f32,
    pub linear: f32,
}

/// The effect named `fxaa`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Fxaa {
    pub quality: Option<FxaaQuality>,
}

impl PostEffect for Fxaa {
    fn name(&self) -> &'static str {
        "fxaa"
    }

    fn stage(&self) -> PostStage {
        PostStage::Ldr
    }

    fn active(&self, _view: &ViewInfo) -> bool {
        self.quality.is_some()
    }

    fn add<'f>(
        &mut self,
        g: &mut FrameGraph<'f>,
        gpu: &mut GpuCache<'_, '_>,
        view: &ViewInfo,
        input: PostInput,
    ) -> Result<Img, GpuError> {
        let steps = self.quality.unwrap_or(FxaaQuality::Medium).steps();
        let (dst, format) = super::ldr_target(g, "fxaa out", view, input.target);
        let src_format = g.desc(input.color).map_or(format, |d| d.format);
        let pipeline = gpu.fullscreen_pipeline(
            &builtin::FXAA,
            format,
            1,
            std::mem::size_of::<FxaaPush>() as u32,
        )?;
        let push = FxaaPush {
            inv_size: [
                1.0 / view.width.max(1) as f32,
                1.0 / view.height.max(1) as f32,
            ],
            steps: steps as f32,
            linear: crate::vk::conv::is_srgb(src_format) as u32 as f32,
        };
        fullscreen(
            g,
            "fxaa",
            pipeline,
            &[input.color],
            dst,
            bytemuck::bytes_of(&push).to_vec(),
        );
        Ok(dst)
    }
}
