// Fog from the depth texture (engine-render/src/post_fx/fog.rs): the pixel's world position
// from depth and the inverse view-projection, then
//
//     distance fog  f_d = linear: saturate((d - start) / (end - start))
//                         exponential: 1 - exp(-density * max(d - start, 0))
//                         squared: 1 - exp(-(density * max(d - start, 0))^2)
//     height fog    optical depth = density_h * integral over the ray of exp(-falloff * (y - base))
//                                 = density_h * d * (exp(-falloff (y0 - base)) - exp(-falloff (y1 - base))) / (falloff (y1 - y0))
//     kept = (1 - f_d) * exp(-optical depth);  fog = min(1 - kept, max_opacity)
//     out = scene * (1 - fog) + colour * fog
//
// d the distance from the camera (y0) to the point (y1). Sky pixels (depth 1: nothing drawn)
// are left alone, or fogged as at `sky_distance` when asked. The CPU reference is
// post_fx::reference::fog_share.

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

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let px = vec2<i32>(p.xy);
    let scene = textureLoad(src, px, 0);
    let z = textureLoad(depth_tex, px, 0);
    let size = vec2<f32>(textureDimensions(src));
    let ndc = p.xy / size * 2.0 - 1.0;
    let sky = z >= 1.0;
    if sky && fog.camera.w < 0.5 {
        return scene;
    }
    let h = fog.inv_view_proj * vec4<f32>(ndc, min(z, 1.0), 1.0);
    let eye = fog.camera.xyz;
    let ray = h.xyz / h.w - eye;
    let dir = ray * inverseSqrt(max(dot(ray, ray), 1e-20));
    var d = length(ray);
    if sky {
        d = fog.height.w;
    }
    let end_y = eye.y + dir.y * d;

    let x = max(d - fog.distance.x, 0.0);
    var fd = 0.0;
    let mode = u32(fog.color.w + 0.5);
    if mode == 1u {
        fd = saturate(x / (fog.distance.y - fog.distance.x));
    } else if mode == 2u {
        fd = 1.0 - exp(-fog.distance.z * x);
    } else if mode == 3u {
        let t = fog.distance.z * x;
        fd = 1.0 - exp(-t * t);
    }

    let falloff = fog.height.y;
    let e0 = exp(clamp(-falloff * (eye.y - fog.height.x), -80.0, 80.0));
    let e1 = exp(clamp(-falloff * (end_y - fog.height.x), -80.0, 80.0));
    let k = falloff * (end_y - eye.y);
    // The mean density along the ray: (e0 - e1) / k, its limit e0 when the ray is level.
    var mean = e0;
    if abs(k) > 1e-4 {
        mean = (e0 - e1) / k;
    }
    let optical = fog.height.z * d * mean;
    let kept = (1.0 - fd) * exp(-optical);
    let amount = min(1.0 - kept, fog.distance.w);
    return vec4<f32>(mix(scene.rgb, fog.color.rgb, amount), scene.a);
}
