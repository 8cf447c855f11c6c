// Bloom's combine at full resolution (post_fx/bloom.rs). Additive: hdr + intensity x bloom.
// Scattering: hdr + intensity x (bloom - threshold(hdr)): the fraction `intensity` of the
// light above the threshold is moved into its blur, so the total is kept.

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var blur: texture_2d<f32>;
@group(0) @binding(2) var smp: sampler;

#include "common/fullscreen.wgsl"
#include "post_fx/bloom_common.wgsl"

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let c = sane(textureLoad(hdr, vec2<i32>(p.xy), 0).rgb);
    let uv = p.xy / vec2<f32>(textureDimensions(hdr));
    let b = sample_up(blur, smp, uv);
    if bloom.mode.x > 0.5 {
        return vec4<f32>(c + bloom.mode.y * (b - bloom_threshold(c)), 1.0);
    }
    return vec4<f32>(c + bloom.mode.y * b, 1.0);
}
