// TriplanarVegetation: triplanar Lit (shaders/triplanar.wgsl) with a top layer — moss, dust,
// growth — laid over the base where the surface faces `up`: its weight is
// smoothstep(cover - softness, cover + softness, dot(n, up)) of the geometric world normal,
// times the vertex colour's red channel when the mesh has colours (painted: 0 keeps the base).
// The top layer is the material's first `extras.layers` texture, projected like the base. No
// wind: the factory's growth is on walls and floors indoors (material/triplanar.rs says why).

#include "common/forward.wgsl"

#if LAYERS
fn paint_layers(base: vec4<f32>, in: VsOut, t: Triplanar) -> vec4<f32> {
    let m = materials[in.material];
    let up = m.extra[1].xyz;
    let cover = m.extra[1].w;
    let softness = max(m.extra[2].x, 1e-4);
    var w = smoothstep(cover - softness, cover + softness, dot(normalize(in.normal), up));
#if VERTEX_COLOR
    w *= in.color.r;
#endif
    let top = tri_sample(layer1_tex, layer1_smp, t);
    return mix(base, top, w);
}
#endif

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return lit_fragment(in, front);
}
