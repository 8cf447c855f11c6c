// The gradient skybox: one full-screen triangle at the far plane, drawn after the opaque pass
// where the depth buffer still holds the clear value. The view direction of each pixel comes
// from the inverse view-projection; colours blend ground -> horizon -> zenith with the
// direction's elevation (linear in sin(elevation) on each side of the horizon).

#include "common/sky.wgsl"

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> VsOut {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    let ndc = uv * 2.0 - 1.0;
    var out: VsOut;
    // z = 1: the far plane (depth test LESS_OR_EQUAL against the cleared 1.0).
    out.clip = vec4<f32>(ndc, 1.0, 1.0);
    out.ndc = ndc;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let near = sky.inv_view_proj * vec4<f32>(in.ndc, 0.0, 1.0);
    let far = sky.inv_view_proj * vec4<f32>(in.ndc, 1.0, 1.0);
    let dir = normalize(far.xyz / far.w - near.xyz / near.w);
    let e = dir.y;
    var c = mix(sky.horizon.rgb, sky.zenith.rgb, clamp(e, 0.0, 1.0));
    if e < 0.0 {
        c = mix(sky.horizon.rgb, sky.ground.rgb, clamp(-e, 0.0, 1.0));
    }
    // ground.w: the display-relative factor of auto exposure (1 otherwise).
    return vec4<f32>(c * sky.ground.w, 1.0);
}
