// Bloom's downsample with the horizontal blur (post_fx/bloom.rs): the output is half the
// source; each of the 9 taps, one output texel apart, is a bilinear sample at a source texel
// corner (a 2 x 2 box), weighted by the trimmed Pascal row.

@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var smp: sampler;

#include "common/fullscreen.wgsl"
#include "post_fx/bloom_common.wgsl"

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let out_size = bloom.extra.zw;
    // Taps are clamped to the output's texel centres, as the vertical pass clamps its
    // texels: both directions treat the border alike.
    var c = textureSampleLevel(src, smp, p.xy / out_size, 0.0).rgb * GAUSS[0];
    for (var i = 1; i < 5; i++) {
        let lo = vec2<f32>(max(p.x - f32(i), 0.5), p.y) / out_size;
        let hi = vec2<f32>(min(p.x + f32(i), out_size.x - 0.5), p.y) / out_size;
        c += (textureSampleLevel(src, smp, lo, 0.0).rgb + textureSampleLevel(src, smp, hi, 0.0).rgb) * GAUSS[i];
    }
    return vec4<f32>(c, 1.0);
}
