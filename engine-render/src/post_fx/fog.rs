//! Fog from the depth texture (shaders/post_fx/fog.wgsl), a scene-stage effect: drawn onto the
//! scene's HDR target after the opaque queue and the sky, before the transparent queue,
//! blended (its output is the fog's colour with its share as alpha; per sample over an MSAA
//! scene), so that transparent materials fog themselves at their own depth afterwards
//! (`forward_fog` in shaders/common/scene.wgsl, unless their `extras.fog` is false). Each
//! pixel's world position is rebuilt from depth, then distance fog (linear, exponential or exponential
//! squared from `start`) and height fog (a density falling off exponentially with height,
//! integrated exactly along the view ray), the scene kept by the product of the two
//! transmittances, the rest the fog's colour. Drawn once for the frame, not per material; off
//! (`FogSettings::is_on` false): no pass, no pipeline. With fog volumes (nodes'
//! `extras.fog_volume`) the fog covers only the parts of each view ray outside exclude volumes
//! and inside include ones (shaders/post_fx/fog_volumes.wgsl, its volumes in a small per-frame
//! uniform buffer); without, that shader and buffer do not exist. The CPU references are
//! `post_fx::reference::fog_share` and `fog_share_along`.

use bytemuck::{Pod, Zeroable};

use super::settings::{FogMode, FogSettings, FogShape, FogVolumeMode, MAX_FOG_VOLUMES};
use super::{
    fullscreen_onto, FullscreenSpec, GpuCache, PostEffect, PostInput, PostStage, ViewInfo,
};
use crate::graph::{FrameGraph, Img};
use crate::material::library::{keywords, ShaderDesc};
use crate::material::{Keyword, Keywords};
use crate::vk::GpuError;

/// The fog without volumes (MULTISAMPLED: over an MSAA scene, per sample).
pub const SHADER: ShaderDesc = ShaderDesc {
    file: "shaders/post_fx/fog.wgsl",
    source: include_str!("../../../shaders/post_fx/fog.wgsl"),
    keywords: keywords(&[Keyword::Multisampled]),
    axes: &[],
    always: Keywords::NONE,
    requires: &[],
};

/// The fog with volumes.
pub const VOLUMES_SHADER: ShaderDesc = ShaderDesc {
    file: "shaders/post_fx/fog_volumes.wgsl",
    source: include_str!("../../../shaders/post_fx/fog_volumes.wgsl"),
    keywords: keywords(&[Keyword::Multisampled]),
    axes: &[],
    always: Keywords::NONE,
    requires: &[],
};

/// `FogVolume` in shaders/post_fx/fog_volumes.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct FogVolumeData {
    /// World to the shape's space, the rows of a 3×4 affine map.
    pub rows: [[f32; 4]; 3],
    /// x 0 box, 1 sphere; y 0 exclude, 1 include.
    pub kind: [f32; 4],
}

/// `FogVolumes` in shaders/post_fx/fog_volumes.wgsl (a uniform block).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct FogVolumesData {
    /// x the count, y how many include.
    pub count: [u32; 4],
    pub list: [FogVolumeData; MAX_FOG_VOLUMES],
}

impl FogVolumesData {
    pub fn new(s: &FogSettings) -> FogVolumesData {
        let mut d = FogVolumesData::zeroed();
        for (o, v) in d.list.iter_mut().zip(s.volumes.iter()) {
            let m = v.world_to_local;
            // Column-major to rows.
            o.rows = [0, 1, 2].map(|r| [m[r], m[4 + r], m[8 + r], m[12 + r]]);
            o.kind = [
                (v.shape == FogShape::Sphere) as u32 as f32,
                (v.mode == FogVolumeMode::Include) as u32 as f32,
                0.0,
                0.0,
            ];
            d.count[0] += 1;
            d.count[1] += (v.mode == FogVolumeMode::Include) as u32;
        }
        d
    }
}

/// `Fog` in shaders/post_fx/fog.wgsl (128 bytes: the push-constant size every device has).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct FogPush {
    /// Clip to world.
    pub inv_view_proj: [f32; 16],
    /// xyz the camera, w 1 when the sky is fogged.
    pub camera: [f32; 4],
    /// rgb the colour, w the distance mode (0 none, 1 linear, 2 exponential, 3 squared).
    pub color: [f32; 4],
    /// start, end, density, max opacity.
    pub distance: [f32; 4],
    /// base, falloff, density (0: no height fog), the sky's distance.
    pub height: [f32; 4],
}

impl FogPush {
    /// The settings' rows: colour and mode (0 none, 1 linear, 2 exponential, 3 squared);
    /// start, end, density, max opacity; height fog's base, falloff, density, and the sky's
    /// distance. Also the frame constants' fog (transparent materials fog themselves).
    pub fn rows(s: &FogSettings) -> [[f32; 4]; 3] {
        let mode = match s.mode {
            None => 0.0,
            Some(FogMode::Linear) => 1.0,
            Some(FogMode::Exponential) => 2.0,
            Some(FogMode::ExponentialSquared) => 3.0,
        };
        let [r, g, b] = s.color;
        let h = s.height;
        [
            [r, g, b, mode],
            [s.start, s.end.max(s.start + 1e-6), s.density, s.max_opacity],
            [
                h.map_or(0.0, |h| h.base),
                h.map_or(0.0, |h| h.falloff),
                h.map_or(0.0, |h| h.density),
                s.sky_distance,
            ],
        ]
    }

    pub fn new(s: &FogSettings, view: &ViewInfo) -> FogPush {
        let [color, distance, height] = FogPush::rows(s);
        let [cx, cy, cz] = view.camera;
        FogPush {
            inv_view_proj: view.inv_view_proj,
            camera: [cx, cy, cz, s.sky as u32 as f32],
            color,
            distance,
            height,
        }
    }
}

/// The effect named `fog`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fog {
    pub settings: FogSettings,
}

impl Default for Fog {
    fn default() -> Self {
        Fog {
            settings: FogSettings::OFF,
        }
    }
}

impl PostEffect for Fog {
    fn name(&self) -> &'static str {
        "fog"
    }

    /// Drawn onto the scene before the transparent queue (transparent materials fog
    /// themselves at their own depth, or not: `extras.fog`).
    fn stage(&self) -> PostStage {
        PostStage::Scene
    }

    fn active(&self, _view: &ViewInfo) -> bool {
        self.settings.is_on()
    }

    fn add<'f>(
        &mut self,
        g: &mut FrameGraph<'f>,
        gpu: &mut GpuCache<'_, '_>,
        view: &ViewInfo,
        input: PostInput,
    ) -> Result<Img, GpuError> {
        let dst = input.target.unwrap_or(input.color);
        let format = g.desc(dst).map_or(view.hdr_format, |d| d.format);
        let volumes = !self.settings.volumes.is_empty();
        let shader = if volumes { &VOLUMES_SHADER } else { &SHADER };
        let samples = view.samples.max(1);
        if samples > 1 && !gpu.t.ctx.sample_rate_shading {
            return Err(GpuError::Unsupported(
                "fog over an MSAA scene needs the device's sampleRateShading (it reads each sample's depth); use MSAA 1 or no fog".into(),
            ));
        }
        let pipeline = gpu.fullscreen_pipeline_spec(
            shader,
            FullscreenSpec {
                format,
                inputs: 1,
                push_bytes: std::mem::size_of::<FogPush>() as u32,
                uniform: volumes,
                blend: true,
                samples,
                keywords: Keywords::NONE.set(Keyword::Multisampled, samples > 1),
            },
        )?;
        let uniform = if volumes {
            let data = FogVolumesData::new(&self.settings);
            Some(gpu.uniform("fog volumes", bytemuck::bytes_of(&data))?)
        } else {
            None
        };
        let push = FogPush::new(&self.settings, view);
        fullscreen_onto(
            g,
            "fog",
            pipeline,
            &[input.depth],
            dst,
            bytemuck::bytes_of(&push).to_vec(),
            uniform,
        );
        Ok(dst)
    }
}
