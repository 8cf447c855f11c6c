// Bloom's prefilter (post_fx/bloom.rs): each output pixel averages the start x start block of
// HDR pixels it covers, each thresholded with the soft knee, weighted by 1 / (1 + luminance)
// when firefly suppression is on (a lone very bright pixel cannot dominate its block).

@group(0) @binding(0) var src: texture_2d<f32>;

#include "common/fullscreen.wgsl"
#include "post_fx/color.wgsl"
#include "post_fx/bloom_common.wgsl"

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let k = i32(bloom.extra.x);
    let size = vec2<i32>(textureDimensions(src));
    let base = vec2<i32>(p.xy) * k;
    var sum = vec3<f32>(0.0);
    var weights = 0.0;
    for (var y = 0; y < k; y++) {
        for (var x = 0; x < k; x++) {
            let at = min(base + vec2<i32>(x, y), size - 1);
            let c = bloom_threshold(sane(textureLoad(src, at, 0).rgb));
            let w = select(1.0, 1.0 / (1.0 + luminance(c)), bloom.extra.y > 0.5);
            sum += c * w;
            weights += w;
        }
    }
    return vec4<f32>(sum / weights, 1.0);
}
