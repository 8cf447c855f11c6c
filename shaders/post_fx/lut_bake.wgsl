// The grading LUT, second half (post_fx/color_grading.rs): from lut_bake_linear.wgsl's stage,
// the channel mixer, shadows / midtones / highlights, hue shift, saturation and the tone
// curve; the result is display-linear in [0, 1].

@group(0) @binding(0) var stage: texture_2d<f32>;

struct Bake {
    // Rows of the channel mixer.
    mix0: vec4<f32>,
    mix1: vec4<f32>,
    mix2: vec4<f32>,
    // rgb: tints; w: shadows start, shadows end, highlights start.
    shadows: vec4<f32>,
    midtones: vec4<f32>,
    highlights: vec4<f32>,
    // x: highlights end; y: hue shift in turns; z: 1 + saturation / 100; w: tone curve code.
    misc: vec4<f32>,
};

var<immediate> bake: Bake;

#include "common/fullscreen.wgsl"
#include "post_fx/color.wgsl"

fn rgb_to_hsv(c: vec3<f32>) -> vec3<f32> {
    let mx = max(c.r, max(c.g, c.b));
    let mn = min(c.r, min(c.g, c.b));
    let d = mx - mn;
    var h = 0.0;
    if d > 0.0 {
        if mx == c.r {
            h = (c.g - c.b) / d;
            h = h - 6.0 * floor(h / 6.0);
        } else if mx == c.g {
            h = (c.b - c.r) / d + 2.0;
        } else {
            h = (c.r - c.g) / d + 4.0;
        }
    }
    let s = select(0.0, d / mx, mx > 0.0);
    return vec3<f32>(h / 6.0, s, mx);
}

fn hsv_to_rgb(hsv: vec3<f32>) -> vec3<f32> {
    // The hexcone in closed form: each channel a clamped triangle wave of the hue.
    let k = vec3<f32>(5.0, 3.0, 1.0);
    let h6 = fract(hsv.x) * 6.0;
    let t = (k + h6) % vec3<f32>(6.0);
    let w = clamp(min(t, 4.0 - t), vec3<f32>(0.0), vec3<f32>(1.0));
    return hsv.z - hsv.z * hsv.y * w;
}

fn tonemap(c: vec3<f32>, code: u32) -> vec3<f32> {
    switch code {
        case 1u: {
            return c / (1.0 + c);
        }
        case 2u: {
            // Unity's Neutral: Hable's curve, white 5.3.
            let a = 0.2; let b = 0.29; let cc = 0.24; let d = 0.272; let e = 0.02; let f = 0.3;
            let w = 5.3;
            let white = 1.0 / ((w * (a * w + cc * b) + d * e) / (w * (a * w + b) + d * f) - e / f);
            let x = c * white;
            return ((x * (a * x + cc * b) + d * e) / (x * (a * x + b) + d * f) - e / f) * white;
        }
        case 3u: {
            // Stephen Hill's ACES fit (rows written as WGSL columns, transposed).
            let input = transpose(mat3x3<f32>(
                0.59719, 0.35458, 0.04823,
                0.07600, 0.90834, 0.01566,
                0.02840, 0.13383, 0.83777));
            let output = transpose(mat3x3<f32>(
                1.60475, -0.53108, -0.07367,
                -0.10208, 1.10813, -0.00605,
                -0.00327, -0.07276, 1.07602));
            let v = input * c;
            let fit = (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081);
            return output * fit;
        }
        case 4u: {
            // AgX (Sobotka), Wrensch's polynomial fit of the default look.
            let inset = mat3x3<f32>(
                0.842479062253094, 0.0423282422610123, 0.0423756549057051,
                0.0784335999999992, 0.878468636469772, 0.0784336,
                0.0792237451477643, 0.0791661274605434, 0.879142973793104);
            let outset = mat3x3<f32>(
                1.19687900512017, -0.0528968517574562, -0.0529716355144438,
                -0.0980208811401368, 1.15190312990417, -0.0980434501171241,
                -0.0990297440797205, -0.0989611768448433, 1.15107367264116);
            let lo = -12.47393;
            let hi = 4.026069;
            var v = inset * c;
            v = (clamp(log2(max(v, vec3<f32>(1e-10))), vec3<f32>(lo), vec3<f32>(hi)) - lo) / (hi - lo);
            let v2 = v * v;
            let v4 = v2 * v2;
            v = 15.5 * v4 * v2 - 40.14 * v4 * v + 31.96 * v4 - 6.868 * v2 * v + 0.4298 * v2 + 0.1191 * v - 0.00232;
            return pow(max(outset * v, vec3<f32>(0.0)), vec3<f32>(2.2));
        }
        case 5u: {
            // Khronos PBR Neutral.
            let start = 0.8 - 0.04;
            let x = min(c.r, min(c.g, c.b));
            let offset = select(0.04, x - 6.25 * x * x, x < 0.08);
            var v = c - offset;
            let peak = max(v.r, max(v.g, v.b));
            if peak < start {
                return v;
            }
            let d = 1.0 - start;
            let new_peak = 1.0 - d * d / (peak + d - start);
            v = v * (new_peak / peak);
            let g = 1.0 - 1.0 / (0.15 * (peak - new_peak) + 1.0);
            return mix(v, vec3<f32>(new_peak), g);
        }
        default: {
            return c;
        }
    }
}

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    var c = textureLoad(stage, vec2<i32>(p.xy), 0).rgb;
    c = max(vec3<f32>(dot(bake.mix0.xyz, c), dot(bake.mix1.xyz, c), dot(bake.mix2.xyz, c)), vec3<f32>(0.0));
    let l = luminance(c);
    let ws = 1.0 - smoothstep(bake.shadows.w, bake.midtones.w, l);
    let wh = smoothstep(bake.highlights.w, bake.misc.x, l);
    let wm = 1.0 - ws - wh;
    c = c * (bake.shadows.rgb * ws + bake.midtones.rgb * wm + bake.highlights.rgb * wh);
    var hsv = rgb_to_hsv(c);
    hsv.x = fract(hsv.x + bake.misc.y + 1.0);
    c = hsv_to_rgb(hsv);
    let ls = luminance(c);
    c = max(ls + (c - ls) * bake.misc.z, vec3<f32>(0.0));
    c = tonemap(c, u32(bake.misc.w));
    return vec4<f32>(clamp(c, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0);
}
