// Fog from the depth texture with fog volumes (engine-render/src/post_fx/fog.rs; nodes'
// `extras.fog_volume`): the fog of common/fog_common.wgsl over the parts of the view ray that
// are outside every exclude volume and, when there are include volumes, inside one of them.
// Each volume (the box [-1, 1]^3 or the unit sphere in its node's space) cuts the ray at most
// twice; the cuts, sorted, split [0, d] into pieces each wholly inside or outside every volume,
// so testing a piece's midpoint decides it exactly, overlapping volumes included. The CPU
// reference (post_fx::reference::fog_share_along) marches the ray instead.

#include "post_fx/fog_common.wgsl"
#include "common/fog_pieces.wgsl"

@group(0) @binding(2) var<uniform> volumes: FogVolumes;

fn fog_volume_count() -> vec2<u32> {
    return volumes.count.xy;
}

fn fog_volume(k: u32) -> FogVolume {
    return volumes.list[k];
}


@fragment
#if MULTISAMPLED
fn fs_main(@builtin(position) p: vec4<f32>, @builtin(sample_index) sample: u32) -> @location(0) vec4<f32> {
#else
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let sample = 0u;
#endif
    let r = fog_ray(p, sample);
    if r.d < 0.0 {
        return vec4<f32>(0.0);
    }
    let lh = fog_pieces(fog.camera.xyz, r.dir, r.d, fog.distance.x, fog.height.x, fog.height.y);
    return fog_of(lh.x, lh.y);
}
