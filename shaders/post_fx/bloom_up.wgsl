// Bloom's upsample (post_fx/bloom.rs): this level's blur mixed with the coarser level's
// result, lerp(high, up(low), scatter).

@group(0) @binding(0) var high: texture_2d<f32>;
@group(0) @binding(1) var low: texture_2d<f32>;
@group(0) @binding(2) var smp: sampler;

#include "common/fullscreen.wgsl"
#include "post_fx/bloom_common.wgsl"

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let h = textureLoad(high, vec2<i32>(p.xy), 0).rgb;
    let uv = p.xy / vec2<f32>(textureDimensions(high));
    let l = sample_up(low, smp, uv);
    return vec4<f32>(mix(h, l, bloom.mode.z), 1.0);
}
