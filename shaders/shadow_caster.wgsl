// The shadow caster: depth only, into one tile of a shadow atlas. Biases as Unity's URP
// applies them, in world units the renderer scales per cascade (texel size x the light's
// settings): the vertex moves away from the light by the depth bias and into the surface
// along its normal by the normal bias x (1 - N.L). Casters between the light and the tile's
// near plane are flattened onto it (pancaking): by the device's depth clamp, or here where
// the device has none.

#include "common/scene.wgsl"

struct Caster {
    view_proj: mat4x4<f32>,
    // xyz: unit vector towards the light (directional) or the light's position (w = 1).
    light: vec4<f32>,
    // x depth bias (m), y normal bias (m), z 1: clamp depth at 0 here, w 1: both biases are
    // per metre of distance from the light (a perspective shadow's texels grow with it).
    bias: vec4<f32>,
};
var<immediate> caster: Caster;

struct VsIn {
    @builtin(instance_index) instance: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

@vertex
fn vs_main(v: VsIn) -> @builtin(position) vec4<f32> {
    let d = draws[v.instance];
    var world = (d.world * vec4<f32>(v.position, 1.0)).xyz;
    let nm = mat3x3<f32>(d.n0.xyz, d.n1.xyz, d.n2.xyz);
    let nw = nm * v.normal;
    var n = vec3<f32>(0.0);
    if dot(nw, nw) > 0.0 {
        n = normalize(nw);
    }
    var l = caster.light.xyz;
    var scale = 1.0;
    if caster.light.w > 0.5 {
        let to = caster.light.xyz - world;
        let d = sqrt(dot(to, to));
        l = to / max(d, 1e-6);
        if caster.bias.w > 0.5 {
            scale = d;
        }
    }
    let inv_ndl = 1.0 - clamp(dot(l, n), 0.0, 1.0);
    world = world - l * (caster.bias.x * scale) - n * (caster.bias.y * scale * inv_ndl);
    var clip = caster.view_proj * vec4<f32>(world, 1.0);
    if caster.bias.z > 0.5 {
        clip.z = max(clip.z, 0.0);
    }
    return clip;
}

@fragment
fn fs_main() {
}
