//! Bloom (design §3), an HDR effect: a prefilter at the profile's start resolution
//! (threshold with a soft knee, firefly suppression by 1 / (1 + luminance) weights), a chain
//! of levels each half the last (downsample with a horizontal 9-tap Gaussian from the
//! trimmed Pascal row 12, then the vertical one), an upsample chain mixing each level with
//! the coarser result by `scatter` (bilinear or B-spline bicubic), and a combine at full
//! resolution: additive (`hdr + intensity × bloom`) or scattering (`hdr + intensity ×
//! (bloom − threshold(hdr))`, which moves light instead of adding it: energy is kept when
//! firefly suppression is off). Off (`mode: None`): no pass, no image, no pipeline.

use bytemuck::{Pod, Zeroable};

use super::settings::{BloomMode, BloomSettings};
use super::{fullscreen, intermediate, GpuCache, PostEffect, PostInput, PostStage, ViewInfo};
use crate::graph::{FrameGraph, ImageDesc, Img, Size};
use crate::material::library::builtin;
use crate::vk::GpuError;

/// `BloomParams` in shaders/post_fx/bloom_common.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct BloomPush {
    pub threshold: [f32; 4],
    pub mode: [f32; 4],
    pub extra: [f32; 4],
}

/// The most levels the chain has (the profile asks for fewer).
pub const MAX_LEVELS: u32 = 8;

const DOWN: [&str; MAX_LEVELS as usize] = [
    "bloom 0", "bloom 1", "bloom 2", "bloom 3", "bloom 4", "bloom 5", "bloom 6", "bloom 7",
];
const HORIZONTAL: [&str; MAX_LEVELS as usize] = [
    "bloom h0", "bloom h1", "bloom h2", "bloom h3", "bloom h4", "bloom h5", "bloom h6", "bloom h7",
];
const UP: [&str; MAX_LEVELS as usize] = [
    "bloom up 0",
    "bloom up 1",
    "bloom up 2",
    "bloom up 3",
    "bloom up 4",
    "bloom up 5",
    "bloom up 6",
    "bloom up 7",
];

/// The effect named `bloom`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bloom {
    pub settings: BloomSettings,
    /// Levels of the chain, the prefiltered one included (profile: `PostConfig::bloom_levels`).
    pub levels: u32,
    /// The prefilter's resolution divisor, 2 or 4 (profile: `PostConfig::bloom_start`).
    pub start: u32,
}

impl Default for Bloom {
    fn default() -> Self {
        Bloom {
            settings: BloomSettings::off(),
            levels: 6,
            start: 2,
        }
    }
}

impl Bloom {
    /// The push constants of a pass sampling an image of `size` texels.
    pub fn push(&self, size: (u32, u32)) -> BloomPush {
        let s = &self.settings;
        let t = s.threshold.max(0.0);
        let tk = t * s.knee.clamp(0.0, 1.0);
        BloomPush {
            threshold: [t, tk - t, 2.0 * tk, 1.0 / (4.0 * tk + 1e-4)],
            mode: [
                (s.mode == Some(BloomMode::Scattering)) as u32 as f32,
                s.intensity.max(0.0),
                s.scatter.clamp(0.0, 1.0),
                s.bicubic as u32 as f32,
            ],
            extra: [
                self.start.clamp(1, 4) as f32,
                s.fireflies as u32 as f32,
                size.0 as f32,
                size.1 as f32,
            ],
        }
    }

    /// The levels the chain has for a view: at most `levels`, while the coarsest keeps at
    /// least 2 texels along each axis; at least 2 (one blurred level).
    pub fn level_count(&self, view: (u32, u32)) -> u32 {
        let start = self.start.clamp(1, 4);
        let mut n = 1;
        while n < self.levels.min(MAX_LEVELS) {
            let d = start << n;
            if view.0.div_ceil(d) < 2 || view.1.div_ceil(d) < 2 {
                break;
            }
            n += 1;
        }
        n.max(2)
    }
}

impl PostEffect for Bloom {
    fn name(&self) -> &'static str {
        "bloom"
    }

    fn stage(&self) -> PostStage {
        PostStage::Hdr
    }

    fn active(&self, _view: &ViewInfo) -> bool {
        self.settings.mode.is_some() && self.settings.intensity > 0.0
    }

    fn add<'f>(
        &mut self,
        g: &mut FrameGraph<'f>,
        gpu: &mut GpuCache<'_, '_>,
        view: &ViewInfo,
        input: PostInput,
    ) -> Result<Img, GpuError> {
        let format = view.hdr_format;
        let start = self.start.clamp(1, 4);
        let levels = self.level_count((view.width, view.height));
        let bytes = std::mem::size_of::<BloomPush>() as u32;
        let pre = gpu.fullscreen_pipeline(&builtin::BLOOM_PREFILTER, format, 1, bytes)?;
        let down = gpu.fullscreen_pipeline(&builtin::BLOOM_DOWN, format, 1, bytes)?;
        let blur = gpu.fullscreen_pipeline(&builtin::BLOOM_BLUR, format, 1, bytes)?;
        let up = gpu.fullscreen_pipeline(&builtin::BLOOM_UP, format, 2, bytes)?;
        let combine = gpu.fullscreen_pipeline(&builtin::BLOOM_COMBINE, format, 2, bytes)?;
        let viewport = g.view();
        let size_of = |k: u32| Size::ViewDiv(start << k).resolve(viewport);
        let level = |g: &mut FrameGraph<'_>, names: &[&'static str], k: u32| {
            g.create(ImageDesc::view(names[k as usize], format).size(Size::ViewDiv(start << k)))
        };
        let push = |size: (u32, u32)| bytemuck::bytes_of(&self.push(size)).to_vec();
        let mut d = Vec::with_capacity(levels as usize);
        let d0 = level(g, &DOWN, 0);
        fullscreen(
            g,
            "bloom prefilter",
            pre,
            &[input.color],
            d0,
            push(size_of(0)),
        );
        d.push(d0);
        for k in 1..levels {
            let h = level(g, &HORIZONTAL, k);
            fullscreen(
                g,
                "bloom down",
                down,
                &[d[k as usize - 1]],
                h,
                push(size_of(k)),
            );
            let v = level(g, &DOWN, k);
            fullscreen(g, "bloom blur", blur, &[h], v, push(size_of(k)));
            d.push(v);
        }
        let mut low = d[levels as usize - 1];
        for k in (0..levels - 1).rev() {
            let u = level(g, &UP, k);
            fullscreen(
                g,
                "bloom up",
                up,
                &[d[k as usize], low],
                u,
                push(size_of(k + 1)),
            );
            low = u;
        }
        let out = intermediate(g, "bloom out", input.color, input.target);
        fullscreen(
            g,
            "bloom",
            combine,
            &[input.color, low],
            out,
            push(size_of(0)),
        );
        Ok(out)
    }
}
