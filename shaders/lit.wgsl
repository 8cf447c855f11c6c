// Lit: the source's Surface / BRDF / GI decomposition with URP's minimal BRDF, up to four
// directional lights, point and spot lights (ADDITIONAL_LIGHTS) and ambient L2 spherical
// harmonics. The CPU reference is engine-render/src/lighting/brdf.rs; keep the two identical.
// Its inputs, vertex stage and surface are common/forward.wgsl (shared with Ice); keywords
// and sets are listed there (Lit does not react to THICKNESS_MAP).

#include "common/forward.wgsl"

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return lit_fragment(in, front);
}
