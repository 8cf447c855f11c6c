//! What a frame is asked for and what it reports: settings, skies, gizmo lines, the frame's
//! output and statistics, and the `#[repr(C)]` per-frame GPU structs.

use bytemuck::{Pod, Zeroable};
use engine_core::image::HdrImage;
use engine_core::math::Vec3;

use crate::vk::{MemoryReport, RgbaImage};

/// Frames the CPU may record ahead of the GPU: per-frame constants and the per-draw ring have
/// this many regions.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// What one frame did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameStats {
    /// Draw calls recorded (an instanced draw counts once).
    pub draws: u32,
    /// Objects drawn (the instances of all draws).
    pub instances: u32,
    /// Primitives outside the view frustum, not drawn.
    pub culled: u32,
    /// Primitives with a material whose kind the renderer does not have (drawn magenta in
    /// development builds, skipped in release).
    pub unsupported: u32,
    pub triangles: u64,
    /// Pipelines this renderer has so far.
    pub pipelines: u32,
    /// Pipelines this frame created on the render thread (first use of a shader variant or
    /// state; a streamed scene's pipelines come from the background compiler instead).
    pub pipelines_created: u32,
    /// Pipelines the background compiler is still making for streamed scenes.
    pub pipelines_compiling: u32,
    /// Shader variants compiled so far.
    pub variants: u32,
    /// Textures uploaded so far.
    pub textures: u32,
    /// The passes this frame recorded, in order (the frame graph's kept passes).
    pub passes: Vec<&'static str>,
    /// Passes the graph dropped because nothing they wrote reached an output.
    pub culled_passes: Vec<&'static str>,
    /// GPU time of each kept pass (timestamps; empty without them).
    pub pass_gpu_ms: Vec<(&'static str, f64)>,
    /// Material bytes written to the GPU during this frame (0 unless a material changed).
    pub material_bytes_written: u64,
    /// GPU time of the scene passes (everything before the post effects) and of the whole
    /// frame (timestamps; None without them).
    pub gpu_ms: Option<f64>,
    pub gpu_frame_ms: Option<f64>,
    /// CPU time to build the draw list and the graph, record and submit.
    pub cpu_ms: f64,
    /// CPU time of the frame graph's compilation (derivation of barriers, store ops, culling).
    pub graph_ms: f64,
    /// Bytes of streamed uploads this frame recorded (at most the profile's budget, plus one
    /// texture row).
    pub uploaded_bytes: u64,
    /// Scenes drawn (those of the frame's world whose uploads are done).
    pub scenes_drawn: u32,
    /// Point and spot lights the frame was given (`Renderer::lights`).
    pub lights: u32,
    /// Light-object pairs drawn: the sum over drawn objects of the lights whose range reaches
    /// their box.
    pub light_refs: u32,
    /// Draws lit by light probes (PROBES variants: each with its own blended SH).
    pub probe_draws: u32,
    /// SH cells of the probe volumes among them (PROBE_VOLUME variants), blended on the CPU
    /// this frame.
    pub probe_volume_cells: u32,
    /// Directional lights drawn, point and spot lights given (of `lights`), and those of the
    /// latter whose range reaches no part of the view (culled: no pixel pays for them).
    pub directional_lights: u32,
    pub point_lights: u32,
    pub spot_lights: u32,
    pub lights_culled: u32,
    /// Lights casting shadows this frame (directional lights with cascades, point and spot
    /// lights with units).
    pub shadowed_lights: u32,
    /// Their cascades (tiles of the directional atlas).
    pub cascades: u32,
    /// Directional atlas tiles drawn this frame, and kept from earlier frames because their
    /// projection and casters did not change.
    pub shadow_tiles_rendered: u32,
    pub shadow_tiles_reused: u32,
    /// Shadow units of point and spot lights in use, and asked for (more than 16 asked: the
    /// least important lights are drawn unshadowed).
    pub shadow_units_used: u32,
    pub shadow_units_asked: u32,
    /// Unit tiles drawn this frame, and kept from earlier frames.
    pub unit_tiles_rendered: u32,
    pub unit_tiles_reused: u32,
    /// Shadow casters this frame (each once, however many tiles draw it) and the
    /// instanced caster draws over the tiles drawn.
    pub shadow_casters: u32,
    pub shadow_draws: u32,
    /// Device bytes of the shadow atlases.
    pub shadow_atlas_bytes: u64,
    /// The EV100 this frame was exposed at (None without a physical exposure); with auto
    /// exposure, where the adaptation stood.
    pub exposure_ev100: Option<f32>,
    /// Bytes of the images post effects keep across frames (the colour LUT).
    pub post_persistent_bytes: u64,
    /// Their names (empty when no effect keeps one).
    pub post_persistent: Vec<&'static str>,
    pub memory: MemoryReport,
}

/// A line segment drawn by the gizmo hooks (world space, straight-alpha RGBA colour).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GizmoLine {
    pub a: Vec3,
    pub b: Vec3,
    pub color: [f32; 4],
}

/// The gizmo hooks of a frame: lines drawn before FX (into the HDR target, depth-tested, so
/// exposure and later post effects apply) and after FX (over the final output, undepth-tested,
/// unaffected by exposure). The caller fills them; they are drawn every frame until cleared.
/// Nothing is allocated or recorded while both are empty.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Gizmos {
    pub before_fx: Vec<GizmoLine>,
    pub after_fx: Vec<GizmoLine>,
}

/// A sky drawn behind everything: a vertical gradient in linear RGB.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkyGradient {
    pub zenith: [f32; 3],
    pub horizon: [f32; 3],
    pub ground: [f32; 3],
}

/// The skybox of a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sky {
    Gradient(SkyGradient),
    /// The equirectangular HDR panorama given to `Renderer::set_sky_texture`.
    Equirect,
    /// The image given to `Renderer::set_sky_texture` in screen space (one texel per pixel
    /// at its own size): an HDR plate behind the scene, or an exact input for post effects.
    Backdrop,
}

/// Size, background and exposure of a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameSettings {
    pub width: u32,
    pub height: u32,
    /// Linear RGB behind everything when there is no sky.
    pub background: [f32; 3],
    pub sky: Option<Sky>,
    /// Multiplies the linear frame before the output encode.
    pub exposure: f32,
    /// Also read the linear HDR target back (for EXR and tests).
    pub read_hdr: bool,
    /// Seconds on the caller's clock, for shaders that animate (`frame.exposure.y` in WGSL):
    /// a headless frame is the same image for the same time.
    pub time: f32,
}

impl Default for FrameSettings {
    fn default() -> Self {
        FrameSettings {
            width: 256,
            height: 256,
            background: DEFAULT_BACKGROUND,
            sky: None,
            exposure: 1.0,
            read_hdr: true,
            time: 0.0,
        }
    }
}

/// The documented background of `game render` without a skybox (linear RGB).
pub const DEFAULT_BACKGROUND: [f32; 3] = [0.02, 0.025, 0.035];

/// The output of a frame.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The linear HDR image the final pass converted (empty unless `read_hdr`): the scene
    /// after the HDR post effects (bloom, a user's HDR effects), before exposure, grading
    /// and tone mapping.
    pub hdr: HdrImage,
    /// The post stack's output: exposure applied, clamped, sRGB-encoded RGBA8.
    pub ldr: RgbaImage,
    pub stats: FrameStats,
}

/// Per-frame constants (`FrameData` in shaders/common/scene.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct FrameData {
    pub view_proj: [f32; 16],
    pub camera_pos: [f32; 4],
    /// xyz: unit vector towards the light.
    pub to_light: [f32; 4],
    /// rgb: colour × intensity / π.
    pub light: [f32; 4],
    /// Ambient L2 SH, convolved and divided by π.
    pub sh: [[f32; 4]; 9],
    /// The second to fourth directional lights: (unit vector towards it, colour × lux / π)
    /// pairs, `more_sun_count.x` of them.
    pub more_suns: [[f32; 4]; 6],
    pub more_sun_count: [u32; 4],
    /// x: the factor of display-relative sources (auto exposure's exposure over the
    /// reference one; 1 with a fixed exposure).
    pub exposure: [f32; 4],
    /// The frame's fog for transparent materials that fog themselves: rgb colour, w the
    /// distance mode (0 none, 1 linear, 2 exponential, 3 squared); start, end, density, max
    /// opacity (0 when the frame has no fog); height fog's base, falloff, density.
    pub fog_color: [f32; 4],
    pub fog_distance: [f32; 4],
    pub fog_height: [f32; 4],
    /// The fog volumes (count 0 without, or without fog).
    pub fog_volumes: crate::post_fx::fog::FogVolumesData,
}

/// One record of the per-draw ring (`DrawData` in shaders/common/scene.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct DrawData {
    pub world: [f32; 16],
    /// Columns of the normal matrix (xyz); in w, a LIGHTMAP draw's TEXCOORD_1 → atlas map:
    /// scale x, scale y, offset x.
    pub n0: [f32; 4],
    pub n1: [f32; 4],
    pub n2: [f32; 4],
    /// x: the material's index in the material buffer; y: the LOD fade (f32 bits); z: the
    /// lightmap map's offset y (f32 bits); w: where a PROBES draw's SH block starts in the
    /// ring, counted in vec4s, or for a LIGHTMAP draw 1 when its scene has a shadow mask.
    pub material: [u32; 4],
}

/// The skies' push constants (`Sky` in shaders/sky.wgsl and sky_equirect.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct SkyPush {
    pub inv_view_proj: [f32; 16],
    pub zenith: [f32; 4],
    pub horizon: [f32; 4],
    pub ground: [f32; 4],
}
