// What the two fog shaders share (post_fx/fog.wgsl without volumes, post_fx/fog_volumes.wgsl
// with them): the inputs, the push constants and the fog of a set of ray segments. The fog is
// drawn onto the scene's HDR target after the opaque queue and the sky, before the transparent
// queue, blended: the output is the fog's colour with the fog's share as alpha
// (engine-render/src/post_fx/fog.rs). With MULTISAMPLED (MSAA) it runs per sample and reads
// that sample's depth.
//
// Along the view ray p(t) = eye + dir t, 0 <= t <= d, the fog applies on a set of segments
// [a, b] (all of [0, d] without volumes). Over them:
//
//     distance fog  L = total length of the segments beyond `start`
//                   f_d = linear: saturate(L / (end - start)); exponential: 1 - exp(-density L);
//                         squared: 1 - exp(-(density L)^2)
//     height fog    optical depth = density_h * sum over segments of the integral of
//                   exp(-falloff (y(t) - base)) dt, in closed form per segment
//     kept = (1 - f_d) exp(-optical depth);  fog = min(1 - kept, max_opacity)
//     out = scene (1 - fog) + colour fog       (the blend: colour with alpha = fog)

#if MULTISAMPLED
@group(0) @binding(0) var depth_tex: texture_depth_multisampled_2d;
fn load_depth(px: vec2<i32>, sample: u32) -> f32 {
    return textureLoad(depth_tex, px, i32(sample));
}
#else
@group(0) @binding(0) var depth_tex: texture_depth_2d;
fn load_depth(px: vec2<i32>, sample: u32) -> f32 {
    return textureLoad(depth_tex, px, 0);
}
#endif

struct Fog {
    inv_view_proj: mat4x4<f32>,
    // xyz the camera; w 1: the sky is fogged
    camera: vec4<f32>,
    // rgb the colour; w the distance mode (0 none, 1 linear, 2 exponential, 3 squared)
    color: vec4<f32>,
    // start, end, density, max opacity
    distance: vec4<f32>,
    // height fog's base, falloff, density (0: none); the sky's distance
    height: vec4<f32>,
};

var<immediate> fog: Fog;

#include "common/fullscreen.wgsl"
#include "common/fog_math.wgsl"

// The view ray of pixel `p` (its sample `sample`): (unit direction, distance to what it
// shows), or a negative distance for a sky pixel left unfogged.
struct FogRay {
    dir: vec3<f32>,
    d: f32,
};

fn fog_ray(p: vec4<f32>, sample: u32) -> FogRay {
    let px = vec2<i32>(p.xy);
    let z = load_depth(px, sample);
    let size = vec2<f32>(textureDimensions(depth_tex));
    let ndc = p.xy / size * 2.0 - 1.0;
    let sky = z >= 1.0;
    let h = fog.inv_view_proj * vec4<f32>(ndc, min(z, 1.0), 1.0);
    let ray = h.xyz / h.w - fog.camera.xyz;
    var r: FogRay;
    r.dir = ray * inverseSqrt(max(dot(ray, ray), 1e-20));
    r.d = length(ray);
    if sky {
        r.d = select(-1.0, fog.height.w, fog.camera.w > 0.5);
    }
    return r;
}

// The length of [a, b] beyond the distance fog's start.
fn fog_length(a: f32, b: f32) -> f32 {
    return max(b - max(a, fog.distance.x), 0.0);
}

// The integral of the height fog's density profile (without its density) over [a, b] of the
// ray from the camera along `dir`.
fn fog_height(dir_y: f32, a: f32, b: f32) -> f32 {
    let y = fog.camera.y;
    return fog_height_integral(y + dir_y * a, y + dir_y * b, b - a, fog.height.x, fog.height.y);
}

// The fog's colour and share (alpha) for a fogged length `l` and a height integral `h`.
fn fog_of(l: f32, h: f32) -> vec4<f32> {
    let share = fog_share(l, h, u32(fog.color.w + 0.5), fog.distance, fog.height.z);
    return vec4<f32>(fog.color.rgb, share);
}
