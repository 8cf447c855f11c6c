//! The final pass as the stack's built-in converting effect: exposure, then — when the
//! grading is not the identity or a tone curve is chosen — the colour LUT (grading and tone
//! mapping, color_grading.rs), and the sRGB curve when the output format does not encode it
//! (a UNORM swapchain). Without a LUT it is exposure × clamp × encode, byte for byte the
//! pass it has always been (tested), and no LUT, bake pass or LUT pipeline exists.

use bytemuck::{Pod, Zeroable};

use super::settings::{GradingSettings, ToneMapping};
use super::{fullscreen, GpuCache, PostEffect, PostInput, PostStage, ViewInfo};
use crate::graph::{FrameGraph, Img};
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

/// `FinalLut` in shaders/post_fx/final_lut.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct FinalLutPush {
    pub exposure: f32,
    pub encode: f32,
    /// The LUT's size n (n³ entries).
    pub size: f32,
    pub pad: f32,
}

/// The effect named `final`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinalPass {
    pub grading: GradingSettings,
    pub tone_mapping: ToneMapping,
    /// The LUT's size (the profile's `PostConfig::lut_size`).
    pub lut_size: u32,
}

impl Default for FinalPass {
    fn default() -> Self {
        FinalPass {
            grading: GradingSettings::IDENTITY,
            tone_mapping: ToneMapping::None,
            lut_size: 32,
        }
    }
}

impl FinalPass {
    pub fn needs_lut(&self) -> bool {
        super::settings::uses_lut(&self.grading, self.tone_mapping)
    }
}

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
        let (dst, format) = super::ldr_target(g, "ldr", view, input.target);
        let encode = if crate::vk::conv::is_srgb(format) {
            0.0
        } else {
            1.0
        };
        if !self.needs_lut() {
            let pipeline = gpu.fullscreen_pipeline(&builtin::FINAL, format, 1, 8)?;
            let push = FinalPush {
                exposure: view.exposure,
                encode,
            };
            fullscreen(
                g,
                "final",
                pipeline,
                &[input.color],
                dst,
                bytemuck::bytes_of(&push).to_vec(),
            );
            return Ok(dst);
        }
        let n = self.lut_size.clamp(4, 64);
        let lut = super::color_grading::lut(g, gpu, &self.grading, self.tone_mapping, n)?;
        let pipeline = gpu.fullscreen_pipeline(&builtin::FINAL_LUT, format, 2, 16)?;
        let push = FinalLutPush {
            exposure: view.exposure,
            encode,
            size: n as f32,
            pad: 0.0,
        };
        fullscreen(
            g,
            "final",
            pipeline,
            &[input.color, lut],
            dst,
            bytemuck::bytes_of(&push).to_vec(),
        );
        Ok(dst)
    }
}
