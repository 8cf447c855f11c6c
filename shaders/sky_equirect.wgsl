// The equirectangular skybox: one full-screen triangle at the far plane (drawn after the
// opaque pass, where the depth buffer still holds the clear value) sampling a linear HDR
// panorama by view direction. Convention: u = 0.5 + atan2(x, -z) / 2pi (u = 0.5 straight
// ahead along -Z, increasing towards +X), v = acos(y) / pi (v = 0 at the zenith).

#include "common/sky.wgsl"

@group(0) @binding(0) var panorama: texture_2d<f32>;
@group(0) @binding(1) var panorama_smp: sampler;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> VsOut {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    let ndc = uv * 2.0 - 1.0;
    var out: VsOut;
    out.clip = vec4<f32>(ndc, 1.0, 1.0);
    out.ndc = ndc;
    return out;
}

const PI: f32 = 3.14159265358979;

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let near = sky.inv_view_proj * vec4<f32>(in.ndc, 0.0, 1.0);
    let far = sky.inv_view_proj * vec4<f32>(in.ndc, 1.0, 1.0);
    let dir = normalize(far.xyz / far.w - near.xyz / near.w);
    let u = 0.5 + atan2(dir.x, -dir.z) / (2.0 * PI);
    let v = acos(clamp(dir.y, -1.0, 1.0)) / PI;
    // Level 0 explicitly: the wrap at u = 0/1 would otherwise pick a tiny mip (a seam).
    let c = textureSampleLevel(panorama, panorama_smp, vec2<f32>(u, v), 0.0);
    // ground.w: the display-relative factor of auto exposure (1 otherwise).
    return vec4<f32>(c.rgb * sky.ground.w, 1.0);
}
