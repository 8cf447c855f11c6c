// Triplanar and TriplanarNormal: Lit with every map (base, MOES mask, and for TriplanarNormal
// the normal map) projected along the three axes of world or object space instead of read
// through UVs (common/triplanar.wgsl), for surfaces that have no good UVs: walls, rock, the
// factory's concrete. Vertex colours tint as in Lit. The parameters (blend sharpness, scale,
// space) are engine-render/src/material/triplanar.rs; the CPU reference is
// engine-render/tests/triplanar.rs.

#include "common/forward.wgsl"

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return lit_fragment(in, front);
}
