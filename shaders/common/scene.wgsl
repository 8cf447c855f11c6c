// Shared by the scene shaders (Lit, Unlit, error): set 0 — frame constants, the per-draw ring
// (indexed by instance_index) and the materials — and the per-map UV function. The Rust side
// of each struct is one #[repr(C)] type (FrameData: frame/view.rs, DrawData:
// frame/draw_list.rs, MaterialData: material/gpu.rs); tests/gpu_layouts.rs checks sizes and
// offsets against naga's reflection of these structs.

struct FrameData {
    view_proj: mat4x4<f32>,
    camera_pos: vec4<f32>,
    // xyz: unit vector towards the light.
    to_light: vec4<f32>,
    // rgb: colour x intensity / pi.
    light: vec4<f32>,
    // Ambient SH, already convolved and divided by pi (brdf.rs AmbientSh).
    sh: array<vec4<f32>, 9>,
    // The second to fourth directional lights: (towards it, colour x lux / pi) pairs.
    more_suns: array<vec4<f32>, 6>,
    // x: how many.
    more_sun_count: vec4<u32>,
    // x: the factor of display-relative sources (emission, Unlit colours; the ambient SH and
    // skies have it applied on the CPU): auto exposure's current exposure over the level's
    // reference one, 1 with a fixed exposure. y: the frame's time in seconds
    // (FrameSettings::time). z: what lightmap texels are multiplied by (the lights' exposure
    // over the atlas's storage scale, common/forward.wgsl `lightmap_irradiance`).
    exposure: vec4<f32>,
    // The frame's fog for transparent materials that fog themselves (common/fog_math.wgsl):
    // rgb colour, w the distance mode; start, end, density, max opacity (0: no fog); the
    // height fog's base, falloff, density.
    fog_color: vec4<f32>,
    fog_distance: vec4<f32>,
    fog_height: vec4<f32>,
    // The fog volumes (common/fog_math.wgsl; count 0 without).
    fog_volumes: FogVolumes,
};

struct DrawData {
    world: mat4x4<f32>,
    // The normal matrix's columns; in w, a LIGHTMAP draw's TEXCOORD_1 -> atlas scale x, y and
    // offset x.
    n0: vec4<f32>,
    n1: vec4<f32>,
    n2: vec4<f32>,
    // x the material's index, y the LOD fade (f32 bits), z the lightmap offset y (f32 bits)
    material: vec4<u32>,
};

struct MaterialData {
    base_color: vec4<f32>,
    // rgb emission, w normal scale
    emission: vec4<f32>,
    // metallic, smoothness, occlusion strength, alpha cutoff
    params: vec4<f32>,
    // UV transforms (two rows of a 2x3 affine map each) of the base, normal and mask maps
    uv_base0: vec4<f32>,
    uv_base1: vec4<f32>,
    uv_normal0: vec4<f32>,
    uv_normal1: vec4<f32>,
    uv_mask0: vec4<f32>,
    uv_mask1: vec4<f32>,
    // the thickness map's (KHR_materials_volume; kinds that transmit light read it)
    uv_thickness0: vec4<f32>,
    uv_thickness1: vec4<f32>,
    // texture coordinate set (0 or 1) of the base, normal, mask and thickness maps
    sets: vec4<u32>,
    // Parameters of kinds other than Lit and Unlit (each kind says what they mean).
    extra: array<vec4<f32>, 8>,
};

@group(0) @binding(0) var<uniform> frame: FrameData;
@group(0) @binding(1) var<storage, read> draws: array<DrawData>;
@group(0) @binding(2) var<storage, read> materials: array<MaterialData>;

// The UV of one map: its texture coordinate set, then its KHR_texture_transform.
fn map_uv(uv: vec4<f32>, uv_set: u32, r0: vec4<f32>, r1: vec4<f32>) -> vec2<f32> {
    var t = uv.xy;
    if uv_set == 1u {
        t = uv.zw;
    }
    let h = vec3<f32>(t, 1.0);
    return vec2<f32>(dot(r0.xyz, h), dot(r1.xyz, h));
}

// The level of an on/off switch at frame time t, from a row [on, transition, switched_at, _]
// (material/params.rs `Switch`): 0 at the switch, 1 after `transition` seconds, going from the
// old state's level (1 - on) to the new one's (on).
fn switch_level(s: vec4<f32>, t: f32) -> f32 {
    let k = saturate((t - s.z) / max(s.y, 1e-4));
    return mix(1.0 - k, k, s.x);
}

#include "common/fog_math.wgsl"
#include "common/fog_pieces.wgsl"

fn fog_volume_count() -> vec2<u32> {
    return frame.fog_volumes.count.xy;
}

fn fog_volume(k: u32) -> FogVolume {
    return frame.fog_volumes.list[k];
}

// A transparent surface's colour at world point p fogged at its own distance, as the fog pass
// fogs what is behind it (the frame's fog and fog volumes), in FOG variants (a transparent
// draw the frame's fog applies to: its material's `extras.fog` is not false). The fog pass ran
// before the transparent queue, so the surface blends over an already fogged scene. Without
// FOG it is the colour itself: other draws carry none of this code.
fn forward_fog(c: vec3<f32>, p: vec3<f32>) -> vec3<f32> {
#if FOG
    let eye = frame.camera_pos.xyz;
    let ray = p - eye;
    let d = length(ray);
    let start = frame.fog_distance.x;
    var lh = vec2<f32>(max(d - start, 0.0), 0.0);
    if frame.fog_volumes.count.x == 0u {
        lh.y = fog_height_integral(eye.y, p.y, d, frame.fog_height.x, frame.fog_height.y);
    } else {
        lh = fog_pieces(eye, ray / max(d, 1e-20), d, start, frame.fog_height.x, frame.fog_height.y);
    }
    let share = fog_share(lh.x, lh.y, u32(frame.fog_color.w + 0.5), frame.fog_distance, frame.fog_height.z);
    return mix(c, frame.fog_color.rgb, share);
#else
    return c;
#endif
}

#if LOD_FADE
// LOD cross-fade (engine-render/src/frame/lod.rs, which mirrors this): the 8x8 Bayer rank of
// pixel p plus a half, over 64 (interleaved bits of x ^ y and y, most significant first).
fn lod_dither(p: vec2<u32>) -> f32 {
    let a = (p.x ^ p.y) & 7u;
    let b = p.y & 7u;
    let rank = ((a & 1u) << 5u) | ((b & 1u) << 4u) | ((a & 2u) << 2u) | ((b & 2u) << 1u)
        | ((a & 4u) >> 1u) | ((b & 4u) >> 2u);
    return (f32(rank) + 0.5) / 64.0;
}

// Discards the fragment at `frag` (its @builtin(position)) outside its draw's share of a
// cross-fade: `fade` > 0 keeps the pixels whose threshold is below it, `fade` < 0 those whose
// 1 - threshold is below -fade; the two levels of a fade get v and -(1 - v), so each pixel
// shows exactly one.
fn lod_fade_clip(frag: vec4<f32>, fade: f32) {
    let d = lod_dither(vec2<u32>(frag.xy));
    let mine = select(1.0 - d, d, fade > 0.0);
    if mine >= abs(fade) {
        discard;
    }
}
#endif
