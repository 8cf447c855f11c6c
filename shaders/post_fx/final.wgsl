// The final post effect (engine-render/src/post_fx/final_pass.rs): one full-screen triangle
// reading the HDR colour, applying exposure and clamping (tone mapping comes with the post-FX
// work); the sRGB output format encodes, or this shader does for a UNORM swapchain.

@group(0) @binding(0) var hdr: texture_2d<f32>;

struct Final {
    exposure: f32,
    // 1: encode sRGB here (a UNORM swapchain); 0: the output format encodes.
    encode: f32,
};

var<immediate> fin: Final;

#include "common/fullscreen.wgsl"

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let c = textureLoad(hdr, vec2<i32>(p.xy), 0);
    let v = clamp(c.rgb * fin.exposure, vec3<f32>(0.0), vec3<f32>(1.0));
    if fin.encode > 0.5 {
        let lo = v * 12.92;
        let hi = 1.055 * pow(v, vec3<f32>(1.0 / 2.4)) - 0.055;
        return vec4<f32>(select(hi, lo, v <= vec3<f32>(0.0031308)), 1.0);
    }
    return vec4<f32>(v, 1.0);
}
