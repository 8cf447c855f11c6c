// Unlit: base colour factor x base map x vertex colour, alpha clip; no lighting (glTF
// KHR_materials_unlit, the source's Unlit shader). Same bindings as Lit.
//
// Keywords: BASE_MAP ALPHA_CLIP VERTEX_COLOR UV1.

#include "common/scene.wgsl"

#if BASE_MAP
@group(1) @binding(0) var base_tex: texture_2d<f32>;
@group(1) @binding(1) var base_smp: sampler;
#endif

struct VsIn {
    @builtin(instance_index) instance: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
#if BASE_MAP
    @location(2) uv0: vec2<f32>,
#endif
#if UV1
    @location(3) uv1: vec2<f32>,
#endif
#if VERTEX_COLOR
    @location(5) color: vec4<f32>,
#endif
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(2) @interpolate(flat) material: u32,
#if FOG
    // The world position, for the fog at the surface's own depth (`forward_fog`).
    @location(0) world: vec3<f32>,
#endif
    // Each map's final UV (set chosen, KHR_texture_transform applied) computed per vertex:
    // lavapipe 22.3 returns zeros for storage-buffer loads in helper invocations, so UVs
    // derived from material data in the fragment shader break the derivatives at triangle
    // edges (wrong mip levels). xy base, zw normal; uv_mask.xy mask.
    @location(3) uv: vec4<f32>,
    @location(6) uv_mask: vec2<f32>,
#if VERTEX_COLOR
    @location(5) color: vec4<f32>,
#endif
#if LOD_FADE
    @location(15) @interpolate(flat) lod_fade: f32,
#endif
};

@vertex
fn vs_main(v: VsIn) -> VsOut {
    let d = draws[v.instance];
    var out: VsOut;
    let world = d.world * vec4<f32>(v.position, 1.0);
    out.clip = frame.view_proj * world;
#if FOG
    out.world = world.xyz;
#endif
    out.material = d.material.x;
#if LOD_FADE
    out.lod_fade = bitcast<f32>(d.material.y);
#endif
    var uvs = vec4<f32>(0.0);
#if BASE_MAP|NORMAL_MAP|MASK_MAP
    uvs = vec4<f32>(v.uv0, v.uv0);
#endif
#if UV1
    uvs = vec4<f32>(uvs.xy, v.uv1);
#endif
    let m = materials[d.material.x];
    out.uv = vec4<f32>(
        map_uv(uvs, m.sets.x, m.uv_base0, m.uv_base1),
        map_uv(uvs, m.sets.y, m.uv_normal0, m.uv_normal1)
    );
    out.uv_mask = map_uv(uvs, m.sets.z, m.uv_mask0, m.uv_mask1);
#if VERTEX_COLOR
    out.color = v.color;
#endif
    return out;
}


@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
#if LOD_FADE
    lod_fade_clip(in.clip, in.lod_fade);
#endif
    let m = materials[in.material];
    var base = m.base_color;
#if BASE_MAP
    base *= textureSample(base_tex, base_smp, in.uv.xy);
#endif
#if VERTEX_COLOR
    base *= in.color;
#endif
#if ALPHA_CLIP
    if base.a < m.params.w {
        discard;
    }
#endif
    var colour = base.rgb * frame.exposure.x;
#if FOG
    colour = forward_fog(colour, in.world);
#endif
    return vec4<f32>(colour, base.a);
}
