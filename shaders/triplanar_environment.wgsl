// TriplanarEnvironment: triplanar Lit (shaders/triplanar.wgsl) with up to four layers painted
// through the vertex colours, the way the source's artists painted meshes with Polybrush: the
// base map is the unpainted layer, and the material's `extras.layers` 1-3 are painted over it
// by the vertex colour's red, green and blue channels in that order,
//
//     c = mix(mix(mix(base, layer1, r), layer2, g), layer3, b)
//
// (a layer the material does not name shows the base). Without vertex colours the base shows.

#include "common/forward.wgsl"

#if LAYERS
fn paint_layers(base: vec4<f32>, in: VsOut, t: Triplanar) -> vec4<f32> {
    var c = base;
#if VERTEX_COLOR
    c = mix(c, tri_sample(layer1_tex, layer1_smp, t), in.color.r);
    c = mix(c, tri_sample(layer2_tex, layer2_smp, t), in.color.g);
    c = mix(c, tri_sample(layer3_tex, layer3_smp, t), in.color.b);
#endif
    return c;
}
#endif

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return lit_fragment(in, front);
}
