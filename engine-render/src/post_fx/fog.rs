//! Fog from the depth texture (shaders/post_fx/fog.wgsl) as the first HDR effect: each pixel's
//! world position rebuilt from depth, then distance fog (linear, exponential or exponential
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
use super::{fullscreen_with, intermediate, GpuCache, PostEffect, PostInput, ViewInfo};
use crate::graph::{FrameGraph, Img};
use crate::material::library::ShaderDesc;
use crate::vk::GpuError;

pub const SHADER: ShaderDesc = ShaderDesc::plain(
    "shaders/post_fx/fog.wgsl",
    include_str!("../../../shaders/post_fx/fog.wgsl"),
);

/// The fog with volumes.
pub const VOLUMES_SHADER: ShaderDesc = ShaderDesc::plain(
    "shaders/post_fx/fog_volumes.wgsl",
    include_str!("../../../shaders/post_fx/fog_volumes.wgsl"),
);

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
    pub fn new(s: &FogSettings, view: &ViewInfo) -> FogPush {
        let mode = match s.mode {
            None => 0.0,
            Some(FogMode::Linear) => 1.0,
            Some(FogMode::Exponential) => 2.0,
            Some(FogMode::ExponentialSquared) => 3.0,
        };
        let [r, g, b] = s.color;
        let [cx, cy, cz] = view.camera;
        let h = s.height;
        FogPush {
            inv_view_proj: view.inv_view_proj,
            camera: [cx, cy, cz, s.sky as u32 as f32],
            color: [r, g, b, mode],
            distance: [s.start, s.end.max(s.start + 1e-6), s.density, s.max_opacity],
            height: [
                h.map_or(0.0, |h| h.base),
                h.map_or(0.0, |h| h.falloff),
                h.map_or(0.0, |h| h.density),
                s.sky_distance,
            ],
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
        let dst = intermediate(g, "fog", input.color, input.target);
        let format = g.desc(dst).map_or(view.hdr_format, |d| d.format);
        let volumes = !self.settings.volumes.is_empty();
        let shader = if volumes { &VOLUMES_SHADER } else { &SHADER };
        let push_bytes = std::mem::size_of::<FogPush>() as u32;
        let pipeline = gpu.fullscreen_pipeline_with(shader, format, 2, push_bytes, volumes)?;
        let uniform = if volumes {
            let data = FogVolumesData::new(&self.settings);
            Some(gpu.uniform("fog volumes", bytemuck::bytes_of(&data))?)
        } else {
            None
        };
        let push = FogPush::new(&self.settings, view);
        fullscreen_with(
            g,
            "fog",
            pipeline,
            &[input.color, input.depth],
            dst,
            bytemuck::bytes_of(&push).to_vec(),
            uniform,
        );
        Ok(dst)
    }
}
