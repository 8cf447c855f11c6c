// The backdrop sky: the image given to Renderer::set_sky_texture drawn in screen space, one
// texel per pixel when its size is the view's (else scaled to the view, nearest texel), at
// the far plane behind everything. Composited HDR plates, menu backgrounds, and the exact
// HDR input the post-effect tests feed the stack.

#include "common/sky.wgsl"

@group(0) @binding(0) var panorama: texture_2d<f32>;
@group(0) @binding(1) var panorama_smp: sampler;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 1.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<f32>(textureDimensions(panorama));
    let texel = min(vec2<i32>(floor(p.xy * size / max(sky.zenith.xy, vec2<f32>(1.0)))), vec2<i32>(size) - 1);
    // ground.w: the display-relative factor of auto exposure (1 otherwise).
    return vec4<f32>(textureLoad(panorama, texel, 0).rgb * sky.ground.w, 1.0);
}
