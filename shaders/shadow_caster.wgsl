// The shadow caster: depth only, into one tile of a shadow atlas. Biases as Unity's URP
// applies them, in world units the renderer scales per tile (texel size x the light's
// settings): the vertex moves away from the light by the depth bias and into the surface
// along its normal by the normal bias x (1 - N.L). Casters between the light and the tile's
// near plane are flattened onto it (pancaking): by the device's depth clamp, or here where
// the device has none.
//
// Keywords: ALPHA_CLIP (with BASE_MAP, UV1, VERTEX_COLOR as the material has them): the
// material's alpha test, as Lit and Unlit apply it (base colour x map x vertex colour against
// the cutoff), so alpha-tested materials cast the shadow of what they draw. Set 1 is then the
// material's textures. LOD_FADE: a draw mid LOD cross-fade keeps its share of the dither
// (`lod_fade_clip`), as the camera's draws do. Without either there is no fragment stage.

#include "common/scene.wgsl"

#if ALPHA_CLIP
#if BASE_MAP
@group(1) @binding(0) var base_tex: texture_2d<f32>;
@group(1) @binding(1) var base_smp: sampler;
#endif
#endif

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
#if ALPHA_CLIP
#if BASE_MAP
    @location(2) uv0: vec2<f32>,
#endif
#if UV1
    @location(3) uv1: vec2<f32>,
#endif
#if VERTEX_COLOR
    @location(5) color: vec4<f32>,
#endif
#endif
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
#if ALPHA_CLIP
    @location(0) @interpolate(flat) material: u32,
    @location(1) uv: vec2<f32>,
    @location(2) color: vec4<f32>,
#endif
#if LOD_FADE
    // The draw's share of a LOD cross-fade, dithered over the tile's texels.
    @location(3) @interpolate(flat) lod_fade: f32,
#endif
};

@vertex
fn vs_main(v: VsIn) -> VsOut {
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
        let dist = sqrt(dot(to, to));
        l = to / max(dist, 1e-6);
        if caster.bias.w > 0.5 {
            scale = dist;
        }
    }
    let inv_ndl = 1.0 - clamp(dot(l, n), 0.0, 1.0);
    world = world - l * (caster.bias.x * scale) - n * (caster.bias.y * scale * inv_ndl);
    var out: VsOut;
    out.clip = caster.view_proj * vec4<f32>(world, 1.0);
    if caster.bias.z > 0.5 {
        out.clip.z = max(out.clip.z, 0.0);
    }
#if LOD_FADE
    out.lod_fade = bitcast<f32>(d.material.y);
#endif
#if ALPHA_CLIP
    out.material = d.material.x;
    var uvs = vec4<f32>(0.0);
#if BASE_MAP
    uvs = vec4<f32>(v.uv0, v.uv0);
#endif
#if UV1
    uvs = vec4<f32>(uvs.xy, v.uv1);
#endif
    let m = materials[d.material.x];
    out.uv = map_uv(uvs, m.sets.x, m.uv_base0, m.uv_base1);
    out.color = vec4<f32>(1.0);
#if VERTEX_COLOR
    out.color = v.color;
#endif
#endif
    return out;
}

#if ALPHA_CLIP|LOD_FADE
@fragment
fn fs_main(in: VsOut) {
#if LOD_FADE
    lod_fade_clip(in.clip, in.lod_fade);
#endif
#if ALPHA_CLIP
    let m = materials[in.material];
    var alpha = m.base_color.a * in.color.a;
#if BASE_MAP
    alpha *= textureSample(base_tex, base_smp, in.uv).a;
#endif
    if alpha < m.params.w {
        discard;
    }
#endif
}
#else
@fragment
fn fs_main() {
}
#endif
