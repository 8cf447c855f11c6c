//! The final pass as the stack's built-in converting effect: exposure, clamp to [0, 1], and
//! the sRGB curve when the output format does not encode it (a UNORM swapchain). Tone mapping
//! and grading come as effects before it with the post-FX work.

use bytemuck::{Pod, Zeroable};

use super::{fullscreen, GpuCache, PostEffect, PostInput, PostStage, ViewInfo};
use crate::graph::{FrameGraph, ImageDesc, Img};
use crate::material::library::builtin;
use crate::vk::GpuError;

/// `Final` in shaders/post_fx/final.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct FinalPush {
    pub exposure: f32,
    /// 1: encode sRGB in the shader (UNORM output); 0: the output format encodes.
    pub encode: f32,
}

/// The effect named `final`.
pub struct FinalPass;

impl PostEffect for FinalPass {
    fn name(&self) -> &'static str {
        "final"
    }

    fn stage(&self) -> PostStage {
        PostStage::Ldr
    }

    fn add<'f>(
        &mut self,
        g: &mut FrameGraph<'f>,
        gpu: &mut GpuCache<'_, '_>,
        view: &ViewInfo,
        input: PostInput,
    ) -> Result<Img, GpuError> {
        let dst = input
            .target
            .unwrap_or_else(|| g.create(ImageDesc::view("ldr", view.output_format)));
        let format = g.desc(dst).map_or(view.output_format, |d| d.format);
        let encode = !crate::vk::conv::is_srgb(format);
        let pipeline = gpu.fullscreen_pipeline(&builtin::FINAL, format, 1, 8)?;
        let push = FinalPush {
            exposure: view.exposure,
            encode: if encode { 1.0 } else { 0.0 },
        };
        fullscreen(
            g,
            "final",
            pipeline,
            &[input.color],
            dst,
            bytemuck::bytes_of(&push).to_vec(),
        );
        Ok(dst)
    }
}
