// Bloom's vertical blur at one level (post_fx/bloom.rs): 9 texels, the trimmed Pascal row,
// edges clamped.

@group(0) @binding(0) var src: texture_2d<f32>;

#include "common/fullscreen.wgsl"
#include "post_fx/bloom_common.wgsl"

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(src));
    let at = vec2<i32>(p.xy);
    var c = textureLoad(src, at, 0).rgb * GAUSS[0];
    for (var i = 1; i < 5; i++) {
        let up = vec2<i32>(at.x, max(at.y - i, 0));
        let down = vec2<i32>(at.x, min(at.y + i, size.y - 1));
        c += (textureLoad(src, up, 0).rgb + textureLoad(src, down, 0).rgb) * GAUSS[i];
    }
    return vec4<f32>(c, 1.0);
}
