// Ice: Lit plus light transmitted through the object after Barre-Brisebois & Bouchard (GDC
// 2011, "Approximating Translucency for a Fast, Cheap and Convincing Subsurface Scattering
// Look"), for the sun, the other directional lights and every point and spot light. Per light
// of direction l (towards it) and radiance E at the surface:
//
//     h = l + n * distortion
//     transmitted = tint * exp(-sigma * d) * E * shadow(q) * (pow(saturate(dot(v, -h)), power) * scale + ambient)
//
// n the shading normal, v towards the viewer, d the object's thickness in world units (the
// material's thickness in mesh units, times its thickness map's G channel, through the world
// matrix along the normal), sigma the Beer-Lambert absorption of KHR_materials_volume
// (-ln(attenuationColor) / attenuationDistance). The light enters at q = p - n_geometric * d, the
// point straight through the object: its shadow there is what carries through (a caster
// between the light and the ice darkens the transmitted light; the ice's own far side does
// not, the way the source reused the far side's lighting). The parameters are
// engine-render/src/material/ice.rs (`extra` rows); the CPU reference is
// engine-render/tests/ice.rs.

#include "common/forward.wgsl"

// The transmitted light of one light (direction `l`, radiance `e` with its shadow at the entry
// point already applied).
fn transmitted(m: MaterialData, s: Surface, l: vec3<f32>, e: vec3<f32>, absorbed: vec3<f32>) -> vec3<f32> {
    let h = l + s.normal * m.extra[0].w;
    let through = pow(saturate(dot(s.view, -h)), m.extra[1].x) * m.extra[1].y + m.extra[1].z;
    return m.extra[0].xyz * absorbed * e * through;
}

#if ADDITIONAL_LIGHTS
// What point or spot light `index` adds to the ice at `in` (entering at `q`): reflected and
// transmitted, each past its shadow units' when `units` (a constant at each call). Lights
// behind the surface count too (they are the ones shining through); beyond the range nothing
// of the light is read.
fn ice_light(m: MaterialData, s: Surface, b: Brdf, in: VsOut, q: vec3<f32>, absorbed: vec3<f32>, index: u32, units: bool) -> vec3<f32> {
    let position = lights[index].position;
    let to = position.xyz - in.world_pos;
    if dot(to, to) * position.w >= 1.0 {
        return vec3<f32>(0.0);
    }
    let lk = to * inverseSqrt(max(dot(to, to), 1e-12));
    let nl = dot(s.normal, lk);
    let li = lights[index];
    let radiance = li.color.rgb * light_attenuation(li, to);
    var front_lit = radiance;
    var through = radiance;
#if UNIT_SHADOWS
    if units && li.spot.y > 0.0 {
        let hard = (u32(li.color.w) & 1u) != 0u;
        let first = u32(li.spot.y) - 1u;
        let count = u32(li.spot.z);
        if nl > 0.0 {
            front_lit *= 1.0 - li.spot.w * (1.0 - unit_shadow(first, count, hard, position.xyz, in.world_pos));
        }
        through *= 1.0 - li.spot.w * (1.0 - unit_shadow(first, count, hard, position.xyz, q));
    }
#endif
    var colour = transmitted(m, s, lk, through, absorbed);
    if nl > 0.0 {
        colour += (b.specular * specular_strength(s, b, lk) + b.diffuse) * nl * front_lit;
    }
    return colour;
}
#endif

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let f = forward_surface(in, front);
    let m = materials[in.material];
    let s = f.surface;
    let b = get_brdf(s);

    // The thickness in world units and where the light enters.
    var thickness = m.extra[1].w;
#if THICKNESS_MAP
    thickness *= textureSample(thickness_tex, thickness_smp, in.uv_thickness).g;
#endif
    let d = thickness / max(length(in.normal), 1e-12);
    var ng = normalize(in.normal);
    if !front {
        ng = -ng;
    }
    let q = in.world_pos - ng * d;
    let absorbed = exp(-m.extra[2].xyz * d);

    var colour = indirect(s, b) + f.emission;
    // Every directional light, the sun first, in one loop (forward.wgsl `directional_count`).
    for (var k = 0u; k < directional_count(); k++) {
        let sun = directional_light(k);
        var incoming = saturate(dot(s.normal, sun.to_light)) * sun.radiance;
        var through = sun.radiance;
#if SHADOWS
        if dot(incoming, incoming) > 0.0 {
            incoming *= sun_shadow(k, in.world_pos, in.clip.xy, 1.0);
        }
        through *= sun_shadow(k, q, in.clip.xy, 1.0);
#endif
        colour += (b.specular * specular_strength(s, b, sun.to_light) + b.diffuse) * incoming;
        colour += transmitted(m, s, sun.to_light, through, absorbed);
    }
#if ADDITIONAL_LIGHTS
    let cluster = light_cluster(in.clip.xy, in.world_pos);
    var k = 0u;
#if UNIT_SHADOWS
    // The lights holding shadow units first, looked up; then the others (forward.wgsl
    // `lit_lights` says why two loops).
    for (; k < cluster.z; k++) {
        colour += ice_light(m, s, b, in, q, absorbed, cluster_light(cluster.x, k), true);
    }
#endif
    for (; k < cluster.y; k++) {
        colour += ice_light(m, s, b, in, q, absorbed, cluster_light(cluster.x, k), false);
    }
#endif
    return vec4<f32>(forward_fog(colour, in.world_pos), s.alpha);
}
