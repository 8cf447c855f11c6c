// The final post effect with grading (engine-render/src/post_fx/final_pass.rs): exposure,
// then the colour LUT (grading + tone curve, baked by lut_bake*.wgsl) looked up by the LogC
// of the colour, then the sRGB encode where the output format does not do it.

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var lut: texture_2d<f32>;
@group(0) @binding(2) var smp: sampler;

struct FinalLut {
    exposure: f32,
    // 1: encode sRGB here (a UNORM swapchain); 0: the output format encodes.
    encode: f32,
    // The LUT's size n.
    size: f32,
    pad: f32,
};

var<immediate> fin: FinalLut;

#include "common/fullscreen.wgsl"
#include "post_fx/color.wgsl"

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let raw = textureLoad(hdr, vec2<i32>(p.xy), 0).rgb * fin.exposure;
    // NaN reads as black, +inf as the largest half (the LUT clamps to its range anyway).
    let c = clamp(select(vec3<f32>(0.0), raw, raw == raw), vec3<f32>(0.0), vec3<f32>(65504.0));
    let v = sample_lut(lut, smp, lut_encode(c), fin.size);
    if fin.encode > 0.5 {
        let lo = v * 12.92;
        let hi = 1.055 * pow(v, vec3<f32>(1.0 / 2.4)) - 0.055;
        return vec4<f32>(select(hi, lo, v <= vec3<f32>(0.0031308)), 1.0);
    }
    return vec4<f32>(v, 1.0);
}
