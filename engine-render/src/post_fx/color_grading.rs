//! The colour-grading LUT: every grading operation and the tone curve baked into a 3D LUT
//! (stored as n slices of n × n side by side, indexed by the LogC of the exposed colour, so
//! it covers HDR up to ~59), kept across frames and re-baked only when its settings change:
//! a frame whose settings did not change records no bake pass. The final pass looks it up
//! (final_pass.rs). Two bake passes, because the settings do not fit one push-constant block:
//! the linear-space operations into an RGBA32F stage, then the rest and the tone curve.

use std::hash::{Hash, Hasher};

use ash::vk;
use bytemuck::{Pod, Zeroable};

use super::reference::white_balance_matrix;
use super::settings::{GradingSettings, ToneMapping};
use super::{fullscreen, GpuCache};
use crate::graph::{Access, FrameGraph, ImageDesc, Img, Prior, Size};
use crate::material::library::builtin;
use crate::vk::GpuError;

/// `BakeLinear` in shaders/post_fx/lut_bake_linear.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct BakeLinearPush {
    pub wb: [[f32; 4]; 3],
    pub filter_contrast: [f32; 4],
    pub split_shadows: [f32; 4],
    pub split_highlights: [f32; 4],
}

/// `Bake` in shaders/post_fx/lut_bake.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct BakePush {
    pub mix: [[f32; 4]; 3],
    pub shadows: [f32; 4],
    pub midtones: [f32; 4],
    pub highlights: [f32; 4],
    pub misc: [f32; 4],
}

/// The two bake passes' push constants for `g`, tone curve `t` and a LUT of `n`³.
pub fn lut_bake_pushes(g: &GradingSettings, t: ToneMapping, n: u32) -> (BakeLinearPush, BakePush) {
    let wb = white_balance_matrix(g.temperature as f64, g.tint as f64);
    let exposure = 2f64.powf(g.post_exposure as f64);
    let row = |r: [f64; 3]| {
        [
            (r[0] * exposure) as f32,
            (r[1] * exposure) as f32,
            (r[2] * exposure) as f32,
            0.0,
        ]
    };
    let st = &g.split_toning;
    let c4 = |c: [f32; 3], w: f32| [c[0], c[1], c[2], w];
    let linear = BakeLinearPush {
        wb: [row(wb[0]), row(wb[1]), row(wb[2])],
        filter_contrast: c4(g.color_filter, 1.0 + g.contrast * 0.01),
        split_shadows: c4(st.shadows, st.balance * 0.01),
        split_highlights: c4(st.highlights, n as f32),
    };
    let s = &g.smh;
    let rest = BakePush {
        mix: g.channel_mixer.map(|r| c4(r, 0.0)),
        shadows: c4(s.shadows, s.shadows_start),
        midtones: c4(s.midtones, s.shadows_end),
        highlights: c4(s.highlights, s.highlights_start),
        misc: [
            s.highlights_end,
            g.hue_shift / 360.0,
            1.0 + g.saturation * 0.01,
            t.code() as f32,
        ],
    };
    (linear, rest)
}

/// The tag of a LUT's contents: everything the bake reads.
fn tag(linear: &BakeLinearPush, rest: &BakePush) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    bytemuck::bytes_of(linear).hash(&mut h);
    bytemuck::bytes_of(rest).hash(&mut h);
    h.finish()
}

pub(crate) const LUT_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
const STAGE_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// Imports the LUT of these settings into `g`, adding the bake passes when its contents are
/// not these settings' (first use, a change, a new size). Returns the LUT image.
pub(crate) fn lut<'f>(
    g: &mut FrameGraph<'f>,
    gpu: &mut GpuCache<'_, '_>,
    grading: &GradingSettings,
    tone: ToneMapping,
    n: u32,
) -> Result<Img, GpuError> {
    let n = n.clamp(4, 64);
    let (linear, rest) = lut_bake_pushes(grading, tone, n);
    let want = tag(&linear, &rest);
    let extent = (n * n, n);
    let p = gpu.persistent_image("colour grading lut", LUT_FORMAT, extent)?;
    if p.tag == Some(want) {
        return Ok(g.import(
            "colour grading lut",
            p.image,
            Prior::after(crate::graph::Use::Sampled, false),
        ));
    }
    let linear_pipe = gpu.fullscreen_pipeline(
        &builtin::LUT_BAKE_LINEAR,
        STAGE_FORMAT,
        0,
        std::mem::size_of::<BakeLinearPush>() as u32,
    )?;
    let rest_pipe = gpu.fullscreen_pipeline(
        &builtin::LUT_BAKE,
        LUT_FORMAT,
        1,
        std::mem::size_of::<BakePush>() as u32,
    )?;
    // Whatever it held is discarded; the last frame's final pass may still be reading it.
    let prior = Prior {
        access: Access {
            stage: vk::PipelineStageFlags2::FRAGMENT_SHADER,
            access: vk::AccessFlags2::NONE,
            layout: vk::ImageLayout::UNDEFINED,
        },
        keep: false,
    };
    let lut = g.import("colour grading lut", p.image, prior);
    let stage = g.create(
        ImageDesc::view("lut bake stage", STAGE_FORMAT).size(Size::Absolute(extent.0, extent.1)),
    );
    fullscreen(
        g,
        "lut bake (linear)",
        linear_pipe,
        &[],
        stage,
        bytemuck::bytes_of(&linear).to_vec(),
    );
    fullscreen(
        g,
        "lut bake",
        rest_pipe,
        &[stage],
        lut,
        bytemuck::bytes_of(&rest).to_vec(),
    );
    gpu.set_tag("colour grading lut", want);
    Ok(lut)
}
