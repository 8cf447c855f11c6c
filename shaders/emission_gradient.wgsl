// EmissionGradient: Lit plus energy moving along the mesh (the source's cables feeding a
// generator): bands of HDR emission along a coordinate c — an object-space axis, or
// TEXCOORD_0's u or v — scrolling at `speed`, one every `spacing`, each `width` wide, over a
// floor glow, switched on and off like a generator. No branches:
//
//     x = c - speed * t
//     k = x - spacing * floor(x / spacing + 0.5)        (distance to the nearest band centre)
//     b = saturate(1 - |k| / (width / 2));  band = b * b * (3 - 2 * b)
//     emission = color * intensity * (floor + (1 - floor) * band) * level
//
// with level going from the old state's (0 or 1) to the new one's over `transition` seconds
// since `switched_at`. Time is the frame's (`frame.exposure.y`). The parameters are
// engine-render/src/material/emission_gradient.rs (`extra` rows); the CPU reference is
// engine-render/tests/emission_gradient.rs.

#include "common/forward.wgsl"

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let f = forward_surface(in, front);
    let m = materials[in.material];
    let s = f.surface;
    let b = get_brdf(s);

    // The coordinate: dot of (object position, u, v) with the chosen selector (an axis and
    // two UV weights; the kind sets exactly one of them).
    let c = dot(in.object, m.extra[1].xyz) + dot(in.uv0, m.extra[2].xy);
    let speed = m.extra[0].w;
    let spacing = m.extra[1].w;
    let width = m.extra[2].z;
    let base = m.extra[2].w;
    let t = frame.exposure.y;
    let x = c - speed * t;
    let k = x - spacing * floor(x / spacing + 0.5);
    let bb = saturate(1.0 - abs(k) / (0.5 * width));
    let band = bb * bb * (3.0 - 2.0 * bb);
    let level = switch_level(m.extra[3], t);
    let energy = m.extra[0].xyz * m.extra[3].w * (base + (1.0 - base) * band) * level;

    let colour = indirect(s, b) + f.emission + lit_lights(in, s, b) + energy * frame.exposure.x;
    return vec4<f32>(forward_fog(colour, in.world_pos), s.alpha);
}
