// Fog from the depth texture (engine-render/src/post_fx/fog.rs), without fog volumes: the fog
// of common/fog_common.wgsl over the whole view ray, from the camera to the point the pixel
// shows (rebuilt from depth and the inverse view-projection). Sky pixels (depth 1: nothing
// drawn) are left alone, or fogged as at `sky_distance` when asked. The CPU reference is
// post_fx::reference::fog_share.

#include "post_fx/fog_common.wgsl"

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
    return fog_of(fog_length(0.0, r.d), fog_height(r.dir.y, 0.0, r.d));
}
