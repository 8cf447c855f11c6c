// The magenta of materials that ask for a shader the engine does not have (development builds
// only; release builds skip those draws). Positions only.

#include "common/scene.wgsl"

@vertex
fn vs_main(@builtin(instance_index) instance: u32, @location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return frame.view_proj * (draws[instance].world * vec4<f32>(position, 1.0));
}

@fragment
fn fs_main() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0, 0.0, 1.0, 1.0);
}
