// What the two fog shaders share (post_fx/fog.wgsl without volumes, post_fx/fog_volumes.wgsl
// with them): the inputs, the push constants and the fog of a set of ray segments.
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
//     out = scene (1 - fog) + colour fog

@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var depth_tex: texture_depth_2d;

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

// The view ray of pixel `p`: (unit direction, distance to what it shows), or a negative
// distance for a sky pixel left unfogged.
struct FogRay {
    dir: vec3<f32>,
    d: f32,
};

fn fog_ray(p: vec4<f32>) -> FogRay {
    let px = vec2<i32>(p.xy);
    let z = textureLoad(depth_tex, px, 0);
    let size = vec2<f32>(textureDimensions(src));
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

// The integral of the height fog's density profile (without density_h) over [a, b] of the ray
// from the camera along `dir`: (b - a) times the mean of exp(-falloff (y - base)), whose limit
// on a level ray is the value at either end.
fn fog_height(dir_y: f32, a: f32, b: f32) -> f32 {
    let falloff = fog.height.y;
    let ya = fog.camera.y + dir_y * a;
    let yb = fog.camera.y + dir_y * b;
    let e0 = exp(clamp(-falloff * (ya - fog.height.x), -80.0, 80.0));
    let e1 = exp(clamp(-falloff * (yb - fog.height.x), -80.0, 80.0));
    let k = falloff * (yb - ya);
    var mean = e0;
    if abs(k) > 1e-4 {
        mean = (e0 - e1) / k;
    }
    return (b - a) * mean;
}

// The scene colour fogged by a fogged length `l` and a height integral `h`.
fn fog_apply(scene: vec4<f32>, l: f32, h: f32) -> vec4<f32> {
    var fd = 0.0;
    let mode = u32(fog.color.w + 0.5);
    if mode == 1u {
        fd = saturate(l / (fog.distance.y - fog.distance.x));
    } else if mode == 2u {
        fd = 1.0 - exp(-fog.distance.z * l);
    } else if mode == 3u {
        let t = fog.distance.z * l;
        fd = 1.0 - exp(-t * t);
    }
    let kept = (1.0 - fd) * exp(-fog.height.z * h);
    let amount = min(1.0 - kept, fog.distance.w);
    return vec4<f32>(mix(scene.rgb, fog.color.rgb, amount), scene.a);
}
