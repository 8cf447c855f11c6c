// The grading LUT, first half (post_fx/color_grading.rs): for each texel, the linear colour
// its LogC coordinate stands for, through post exposure x white balance (one matrix made on
// the CPU), contrast in ACEScc, the colour filter and split toning. Written to an RGBA32F
// stage that lut_bake.wgsl finishes (the settings do not fit one push-constant block).

struct BakeLinear {
    // Rows of 2^post_exposure x the white-balance matrix.
    wb0: vec4<f32>,
    wb1: vec4<f32>,
    wb2: vec4<f32>,
    // rgb: colour filter; w: 1 + contrast / 100.
    filter_contrast: vec4<f32>,
    // rgb: split-toning shadows tint; w: balance / 100.
    split_shadows: vec4<f32>,
    // rgb: split-toning highlights tint; w: the LUT's size n.
    split_highlights: vec4<f32>,
};

var<immediate> bake: BakeLinear;

#include "common/fullscreen.wgsl"
#include "post_fx/color.wgsl"

const ACESCC_MID_GREY: f32 = 0.4135884;

fn acescc(x: f32) -> f32 {
    if x <= 0.0 {
        return (-16.0 + 9.72) / 17.52;
    }
    if x < 3.0517578e-5 {
        return (log2(1.5258789e-5 + x * 0.5) + 9.72) / 17.52;
    }
    return (log2(x) + 9.72) / 17.52;
}

fn acescc_to_linear(t: f32) -> f32 {
    if t < (9.72 - 15.0) / 17.52 {
        return (exp2(t * 17.52 - 9.72) - 1.5258789e-5) * 2.0;
    }
    if t < (15.99978 + 9.72) / 17.52 {
        return exp2(t * 17.52 - 9.72);
    }
    return 65504.0;
}

fn soft_light(base: vec3<f32>, blend: vec3<f32>) -> vec3<f32> {
    let lo = 2.0 * base * blend + base * base * (1.0 - 2.0 * blend);
    let hi = sqrt(base) * (2.0 * blend - 1.0) + 2.0 * base * (1.0 - blend);
    return select(lo, hi, blend >= vec3<f32>(0.5));
}

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let n = bake.split_highlights.w;
    let x = floor(p.x);
    let y = floor(p.y);
    let coord = vec3<f32>(x % n, y, floor(x / n)) / (n - 1.0);
    var c = max(lut_decode(coord), vec3<f32>(0.0));
    c = vec3<f32>(dot(bake.wb0.xyz, c), dot(bake.wb1.xyz, c), dot(bake.wb2.xyz, c));
    let k = bake.filter_contrast.w;
    c = vec3<f32>(
        acescc_to_linear((acescc(c.r) - ACESCC_MID_GREY) * k + ACESCC_MID_GREY),
        acescc_to_linear((acescc(c.g) - ACESCC_MID_GREY) * k + ACESCC_MID_GREY),
        acescc_to_linear((acescc(c.b) - ACESCC_MID_GREY) * k + ACESCC_MID_GREY),
    );
    c = max(c * bake.filter_contrast.rgb, vec3<f32>(0.0));
    var g = pow(c, vec3<f32>(1.0 / 2.2));
    let t = clamp(luminance(clamp(g, vec3<f32>(0.0), vec3<f32>(1.0))) + bake.split_shadows.w, 0.0, 1.0);
    let shadows = 0.5 + (bake.split_shadows.rgb - 0.5) * (1.0 - t);
    let highlights = 0.5 + (bake.split_highlights.rgb - 0.5) * t;
    g = soft_light(soft_light(g, shadows), highlights);
    c = pow(max(g, vec3<f32>(0.0)), vec3<f32>(2.2));
    return vec4<f32>(c, 1.0);
}
