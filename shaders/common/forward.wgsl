// The forward surface shared by Lit and the kinds built on it (Ice): the material's texture
// bindings (set 1), the frame's point and spot lights and their screen clusters (set 2, with
// ADDITIONAL_LIGHTS), the vertex stage, and the surface a fragment sees (textures, normal map,
// MOES mask, alpha test). Each kind's file includes this and writes its own fs_main.
//
// Keywords (engine-render/src/material/variant.rs): BASE_MAP NORMAL_MAP MASK_MAP EMISSION
// ALPHA_CLIP VERTEX_COLOR UV1 ADDITIONAL_LIGHTS SHADOWS UNIT_SHADOWS THICKNESS_MAP, and
// LIGHTMAP (a static object with baked light: the scene's atlas at set 1 bindings 14-15, read
// through TEXCOORD_1 mapped by the draw's record), PROBES (an object lit by the scene's light
// probes: its own ambient SH, common/lighting.wgsl `sh_at`), SURFACE_COORDS (a kind's own: the
// object-space position and TEXCOORD_0 per fragment),
// TRIPLANAR (the triplanar kinds' own: every map projected along three axes, common/
// triplanar.wgsl; no UVs or tangents in the vertex layout) and LAYERS (the extra colour layers
// of TriplanarVegetation and TriplanarEnvironment, bindings 8-13, mixed in by the kind's
// `paint_layers`); global axis SHADOW_PCF. Set 0 is per frame (frame constants, per-draw ring, materials); set 1 the
// material's textures (only the bindings its variant reads exist in the set); set 2, with
// ADDITIONAL_LIGHTS only (objects some point or spot light reaches), the frame's point and
// spot lights and the screen tiles listing which can reach each tile's pixels; set 3, with
// SHADOWS (a shadowed directional light this frame) or UNIT_SHADOWS (point or spot lights
// reaching the object hold shadow units), the shadow atlases and their data
// (common/shadows.wgsl).

#include "common/scene.wgsl"
#include "common/lighting.wgsl"
#if SHADOWS|UNIT_SHADOWS
#include "common/shadows.wgsl"
#endif

#if BASE_MAP
@group(1) @binding(0) var base_tex: texture_2d<f32>;
@group(1) @binding(1) var base_smp: sampler;
#endif
#if NORMAL_MAP
@group(1) @binding(2) var normal_tex: texture_2d<f32>;
@group(1) @binding(3) var normal_smp: sampler;
#endif
#if MASK_MAP
@group(1) @binding(4) var mask_tex: texture_2d<f32>;
@group(1) @binding(5) var mask_smp: sampler;
#endif
#if THICKNESS_MAP
@group(1) @binding(6) var thickness_tex: texture_2d<f32>;
@group(1) @binding(7) var thickness_smp: sampler;
#endif
#if LAYERS
@group(1) @binding(8) var layer1_tex: texture_2d<f32>;
@group(1) @binding(9) var layer1_smp: sampler;
@group(1) @binding(10) var layer2_tex: texture_2d<f32>;
@group(1) @binding(11) var layer2_smp: sampler;
@group(1) @binding(12) var layer3_tex: texture_2d<f32>;
@group(1) @binding(13) var layer3_smp: sampler;
#endif
#if LIGHTMAP
@group(1) @binding(14) var lightmap_tex: texture_2d<f32>;
@group(1) @binding(15) var lightmap_smp: sampler;
// The shadow mask (the atlas itself when the bake has none: `has_mask` is then 0).
@group(1) @binding(16) var shadowmask_tex: texture_2d<f32>;
@group(1) @binding(17) var shadowmask_smp: sampler;
#endif
#if TRIPLANAR
#include "common/triplanar.wgsl"
#endif

#if ADDITIONAL_LIGHTS
// One point or spot light (engine-render/src/lighting/punctual.rs, `LightData`).
struct LightData {
    // xyz position, w 1 / range^2 (0: infinite range)
    position: vec4<f32>,
    // rgb colour x candela / pi, w 1 for hard shadows
    color: vec4<f32>,
    // xyz where a spot shines, w the falloff's scale (0 for a point light)
    direction: vec4<f32>,
    // x the falloff's offset (1 for a point light: full strength everywhere); y 1 + its first
    // shadow unit (0: unshadowed this frame), z its unit count, w its shadow strength
    spot: vec4<f32>,
};
@group(2) @binding(0) var<storage, read> lights: array<LightData>;
// The screen in tiles, each cut into depth slices, each cluster listing the lights that can
// reach it (engine-render/src/lighting/tiles.rs): tiles across, tile edge in pixels, words per
// cluster, slices, the slicing (slice = ln(depth) x scale + bias), the camera's forward, then
// per cluster the count and the 8-bit indices four to a word.
struct LightTiles {
    tiles_x: u32,
    tile_pixels: u32,
    words: u32,
    slices: u32,
    slice_scale: f32,
    slice_bias: f32,
    pad0: u32,
    pad1: u32,
    forward: vec4<f32>,
    data: array<u32>,
};
@group(2) @binding(1) var<storage, read> tiles: LightTiles;

// Design section 3: inverse square (distances below 1 cm count as 1 cm) x range fade x spot
// falloff.
fn light_attenuation(li: LightData, to_light: vec3<f32>) -> f32 {
    let d2 = dot(to_light, to_light);
    let x = d2 * li.position.w;
    let fade = max(1.0 - x * x, 0.0);
    var a = fade * fade / max(d2, 0.0001);
    let l = to_light * inverseSqrt(max(d2, 1e-12));
    let t = saturate(dot(-l, li.direction.xyz) * li.direction.w + li.spot.x);
    return a * t * t;
}

// The cluster of the pixel at `frag` showing `world`: (index of its first word, light count,
// how many of its first lights hold shadow units).
fn light_cluster(frag: vec2<f32>, world: vec3<f32>) -> vec3<u32> {
    let tile = vec2<u32>(frag) / tiles.tile_pixels;
    let depth = max(dot(world - frame.camera_pos.xyz, tiles.forward.xyz), 1e-4);
    let slice = u32(clamp(floor(log(depth) * tiles.slice_scale + tiles.slice_bias), 0.0, f32(tiles.slices - 1u)));
    let at = ((tile.y * tiles.tiles_x + tile.x) * tiles.slices + slice) * tiles.words;
    let counts = tiles.data[at];
    return vec3<u32>(at, counts & 0xffffu, counts >> 16u);
}

// The k-th light of the cluster whose first word is `at`.
fn cluster_light(at: u32, k: u32) -> u32 {
    let word = tiles.data[at + 1u + k / 4u];
    return (word >> ((k % 4u) * 8u)) & 0xffu;
}
#endif

struct VsIn {
    @builtin(instance_index) instance: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
#ifnot TRIPLANAR
#if BASE_MAP|NORMAL_MAP|MASK_MAP|THICKNESS_MAP|SURFACE_COORDS
    @location(2) uv0: vec2<f32>,
#endif
#ifnot LIGHTMAP
#if UV1
    @location(3) uv1: vec2<f32>,
#endif
#endif
#if NORMAL_MAP
    @location(4) tangent: vec4<f32>,
#endif
#endif
#if LIGHTMAP
    // TEXCOORD_1 (also the maps' second set when they read it), projected or not.
    @location(3) uv1: vec2<f32>,
#endif
#if VERTEX_COLOR
    @location(5) color: vec4<f32>,
#endif
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_pos: vec3<f32>,
    // The world normal before normalisation: the normal matrix (the world matrix's inverse
    // transpose) times the mesh's unit normal, so its length is 1 / (the world length of a mesh
    // unit along the normal) — how kinds convert mesh-space thickness to world space.
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material: u32,
    // Each map's final UV (set chosen, KHR_texture_transform applied) computed per vertex:
    // lavapipe 22.3 returns zeros for storage-buffer loads in helper invocations, so UVs
    // derived from material data in the fragment shader break the derivatives at triangle
    // edges (wrong mip levels). xy base, zw normal; uv_mask.xy mask.
    @location(3) uv: vec4<f32>,
    @location(6) uv_mask: vec2<f32>,
#if NORMAL_MAP
#ifnot TRIPLANAR
    @location(4) tangent: vec4<f32>,
#endif
#endif
#if VERTEX_COLOR
    @location(5) color: vec4<f32>,
#endif
#if THICKNESS_MAP
    @location(7) uv_thickness: vec2<f32>,
#endif
#if SURFACE_COORDS
    @location(8) object: vec3<f32>,
    @location(9) uv0: vec2<f32>,
#endif
#if TRIPLANAR
    // The projected position (world or object space, times the kind's scale) and the normal
    // in the same space; with NORMAL_MAP the projection space's axes in world space (the
    // tangent frames are built from them; constant per draw).
    @location(10) tri_pos: vec3<f32>,
    @location(11) tri_normal: vec3<f32>,
#if NORMAL_MAP
    @location(12) @interpolate(flat) tri_x: vec3<f32>,
    @location(13) @interpolate(flat) tri_y: vec3<f32>,
    @location(14) @interpolate(flat) tri_z: vec3<f32>,
#endif
#endif
#if LOD_FADE
    // The draw's share of a LOD cross-fade (`lod_fade_clip`).
    @location(15) @interpolate(flat) lod_fade: f32,
#endif
#if LIGHTMAP
    // Where the fragment lies in the scene's lightmap atlas, and whether the scene has a
    // shadow mask.
    @location(16) lightmap_uv: vec2<f32>,
    @location(18) @interpolate(flat) has_mask: u32,
#endif
#if PROBES
    // Where the draw's probe SH block starts in the ring (`sh_at`).
    @location(17) @interpolate(flat) probe: u32,
#endif
};

@vertex
fn vs_main(v: VsIn) -> VsOut {
    let d = draws[v.instance];
    var out: VsOut;
    let world = d.world * vec4<f32>(v.position, 1.0);
    out.clip = frame.view_proj * world;
    out.world_pos = world.xyz;
    let nm = mat3x3<f32>(d.n0.xyz, d.n1.xyz, d.n2.xyz);
    out.normal = nm * v.normal;
    out.material = d.material.x;
#if LOD_FADE
    out.lod_fade = bitcast<f32>(d.material.y);
#endif
#if PROBES
    out.probe = d.material.w;
#endif
    var uvs = vec4<f32>(0.0);
#ifnot TRIPLANAR
#if BASE_MAP|NORMAL_MAP|MASK_MAP|THICKNESS_MAP|SURFACE_COORDS
    uvs = vec4<f32>(v.uv0, v.uv0);
#endif
#if UV1
    uvs = vec4<f32>(uvs.xy, v.uv1);
#endif
#endif
#if LIGHTMAP
    // The draw's map into the atlas: scale in n0.w, n1.w, offset in n2.w and material.z.
    out.lightmap_uv = v.uv1 * vec2<f32>(d.n0.w, d.n1.w) + vec2<f32>(d.n2.w, bitcast<f32>(d.material.z));
    out.has_mask = d.material.w;
#endif
    let m = materials[d.material.x];
#if TRIPLANAR
    // extra[0]: sharpness, scale (projections per unit), 1 for object space. The scale is
    // applied here, not per fragment (lavapipe: storage loads in helper invocations).
    let object_space = m.extra[0].z;
    out.tri_pos = mix(world.xyz, v.position, object_space) * m.extra[0].y;
    out.tri_normal = mix(out.normal, v.normal, object_space);
#if NORMAL_MAP
    let to_world = mat3x3<f32>(d.world[0].xyz, d.world[1].xyz, d.world[2].xyz);
    let axes = mat3x3<f32>(
        mix(vec3<f32>(1.0, 0.0, 0.0), to_world[0], object_space),
        mix(vec3<f32>(0.0, 1.0, 0.0), to_world[1], object_space),
        mix(vec3<f32>(0.0, 0.0, 1.0), to_world[2], object_space)
    );
    out.tri_x = axes[0];
    out.tri_y = axes[1];
    out.tri_z = axes[2];
#endif
#endif
    out.uv = vec4<f32>(
        map_uv(uvs, m.sets.x, m.uv_base0, m.uv_base1),
        map_uv(uvs, m.sets.y, m.uv_normal0, m.uv_normal1)
    );
    out.uv_mask = map_uv(uvs, m.sets.z, m.uv_mask0, m.uv_mask1);
#if THICKNESS_MAP
    out.uv_thickness = map_uv(uvs, m.sets.w, m.uv_thickness0, m.uv_thickness1);
#endif
#if SURFACE_COORDS
    out.object = v.position;
    out.uv0 = uvs.xy;
#endif
#if NORMAL_MAP
#ifnot TRIPLANAR
    // Tangents transform with the world matrix (they lie in the surface).
    out.tangent = vec4<f32>((d.world * vec4<f32>(v.tangent.xyz, 0.0)).xyz, v.tangent.w);
#endif
#endif
#if VERTEX_COLOR
    out.color = v.color;
#endif
    return out;
}

// What a fragment of a forward material sees: the surface (its shading normal facing the
// viewer's side) and the emission (display-relative: times the exposure ratio). A fragment the
// alpha test (ALPHA_CLIP) refuses is discarded here.
struct ForwardSurface {
    surface: Surface,
    emission: vec3<f32>,
};

fn forward_surface(in: VsOut, front: bool) -> ForwardSurface {
#if LOD_FADE
    lod_fade_clip(in.clip, in.lod_fade);
#endif
#if PROBES
    load_probes(in.probe, in.world_pos);
#endif
    let m = materials[in.material];
    var base = m.base_color;
#if TRIPLANAR
    let tri = triplanar(in.tri_pos, in.tri_normal, m.extra[0].x);
#endif
#if BASE_MAP
#if TRIPLANAR
    var texel = tri_sample(base_tex, base_smp, tri);
#if LAYERS
    // The kind's own (TriplanarVegetation, TriplanarEnvironment): its layers over the base.
    texel = paint_layers(texel, in, tri);
#endif
#else
    let texel = textureSample(base_tex, base_smp, in.uv.xy);
#endif
    base *= texel;
#endif
#if VERTEX_COLOR
#ifnot LAYERS
    base *= in.color;
#endif
#endif
#if ALPHA_CLIP
    if base.a < m.params.w {
        discard;
    }
#endif
    var out: ForwardSurface;
    var n = normalize(in.normal);
#if NORMAL_MAP
#if TRIPLANAR
    let mapped = tri_normal(normal_tex, normal_smp, tri, n, mat3x3<f32>(in.tri_x, in.tri_y, in.tri_z), m.emission.w);
#else
    let tn = textureSample(normal_tex, normal_smp, in.uv.zw).xyz * 2.0 - 1.0;
    let scaled = vec3<f32>(tn.xy * m.emission.w, tn.z);
    let t = normalize(in.tangent.xyz - n * dot(n, in.tangent.xyz));
    let bt = cross(n, t) * in.tangent.w;
    let mapped = t * scaled.x + bt * scaled.y + n * scaled.z;
#endif
    if dot(mapped, mapped) > 0.0 {
        n = normalize(mapped);
    }
#endif
    if !front {
        n = -n;
    }
    var s: Surface;
    s.normal = n;
    s.view = normalize(frame.camera_pos.xyz - in.world_pos);
    s.color = base.rgb;
    s.alpha = base.a;
    s.metallic = m.params.x;
    s.smoothness = m.params.y;
    s.occlusion = 1.0;
    s.fresnel_strength = 1.0;
    var emission = vec3<f32>(0.0);
#if EMISSION
    emission = m.emission.rgb;
#endif
#if MASK_MAP
#if TRIPLANAR
    let mask = tri_sample(mask_tex, mask_smp, tri);
#else
    let mask = textureSample(mask_tex, mask_smp, in.uv_mask);
#endif
    s.metallic *= mask.r;
    s.occlusion = 1.0 + m.params.z * (mask.g - 1.0);
    emission *= mask.b;
    s.smoothness = 1.0 - (1.0 - m.params.y) * (1.0 - mask.a);
#endif
    out.surface = s;
    out.emission = emission * frame.exposure.x;
    return out;
}

// What the fragment has baked for the lights' static shadows, read once per fragment: the
// shadow mask's four channels at a lightmapped fragment, the occlusion probes' blend (the
// w components of its probe light) at a probe-lit one; `owner` 1 + the slot of the scene
// baked with it, 0 where the fragment has nothing baked.
struct BakedShadows {
    channels: vec4<f32>,
    owner: u32,
};

fn baked_shadows(in: VsOut) -> BakedShadows {
#if LIGHTMAP
    if in.has_mask != 0u {
        let m = textureSampleLevel(shadowmask_tex, shadowmask_smp, in.lightmap_uv, 0.0);
        return BakedShadows(m, in.has_mask);
    }
#endif
#if PROBES
    let o = vec4<f32>(probe_sh[0].w, probe_sh[1].w, probe_sh[2].w, probe_sh[3].w);
    return BakedShadows(o, u32(probe_sh[4].w));
#else
    return BakedShadows(vec4<f32>(1.0), 0u);
#endif
}

// The static shadow of the light whose shadow-mask code is `code` (frame/renderer.rs
// `LightMask::code`: bits 0-2 1 + its channel, bit 3 Always mode, bits 4.. 1 + the slot of
// the scene baked with it, 0 any) in `b`: x how much of it the static geometry lets through,
// y 1 where the fragment has that, 0 where it has nothing baked for the light (x is then 1).
fn mask_occlusion(b: BakedShadows, code: u32) -> vec2<f32> {
    let channel = code & 7u;
    let owner = code >> 4u;
    if channel == 0u || b.owner == 0u || (owner != 0u && owner != b.owner) {
        return vec2<f32>(1.0, 0.0);
    }
    return vec2<f32>(b.channels[min(channel - 1u, 3u)], 1.0);
}

#if SHADOWS
// The baked occlusion of directional light k (its mask code is `shadow.suns[k].w`); 1 where
// there is none.
fn baked_occlusion(b: BakedShadows, k: u32) -> f32 {
    return mask_occlusion(b, shadow.suns[k].w).x;
}
#endif

#if ADDITIONAL_LIGHTS
// How much of point or spot light `li`, which holds no shadow unit, reaches the fragment past
// its shadow mask (1 without one).
fn masked_shadow(b: BakedShadows, li: LightData) -> f32 {
    return 1.0 - li.spot.w * (1.0 - mask_occlusion(b, u32(li.color.w) >> 1u).x);
}

// What point or spot light `index` adds to the fragment with its shadow: the mask's
// (`masked_shadow`), or with `units` true its units' too (`unit_lit_shadow`); `units` is a
// constant at each call, so the compiler (which inlines every call) keeps one side. The cluster's
// list is conservative (a light's box): beyond the range (or behind the surface) nothing
// more of the light is read and the BRDF is not evaluated.
fn punctual_light(in: VsOut, s: Surface, b: Brdf, baked: BakedShadows, index: u32, units: bool) -> vec3<f32> {
    let position = lights[index].position;
    let to = position.xyz - in.world_pos;
    let lk = to * inverseSqrt(max(dot(to, to), 1e-12));
    let nl = dot(s.normal, lk);
    if dot(to, to) * position.w >= 1.0 || nl <= 0.0 {
        return vec3<f32>(0.0);
    }
    let li = lights[index];
    var shadow: f32;
#if UNIT_SHADOWS
    if units {
        shadow = unit_lit_shadow(in, baked, li);
    } else {
        shadow = masked_shadow(baked, li);
    }
#else
    shadow = masked_shadow(baked, li);
#endif
    let radiance = li.color.rgb * light_attenuation(li, to) * shadow;
    return (b.specular * specular_strength(s, b, lk) + b.diffuse) * nl * radiance;
}

#if UNIT_SHADOWS
// How much of point or spot light `li` reaches the fragment past shadows: its shadow units'
// (when it holds units this frame) and its shadow mask's. With both: Distance mode, the
// units within the shadow distance fading to the mask beyond; Always mode, the units (which
// draw only what moves) within the distance and the mask everywhere, the darker of the two.
// A light with a mask and no units: the mask; with neither: 1.
fn unit_lit_shadow(in: VsOut, b: BakedShadows, li: LightData) -> f32 {
    let flags = u32(li.color.w);
    let code = flags >> 1u;
    let baked = mask_occlusion(b, code);
    var lit = baked.x;
    if li.spot.y > 0.0 {
        let rt = unit_shadow(u32(li.spot.y) - 1u, u32(li.spot.z), (flags & 1u) != 0u, li.position.xyz, in.world_pos);
        if baked.y == 0.0 {
            lit = rt;
        } else if (code & 8u) != 0u {
            lit = min(baked.x, mix(1.0, rt, shadow_fade(in.world_pos)));
        } else {
            lit = mix(baked.x, rt, shadow_fade(in.world_pos));
        }
    }
    return 1.0 - li.spot.w * (1.0 - lit);
}
#endif
#endif

// Directional light k of the frame: the sun (0: `frame.to_light`, `frame.light`; black when
// the frame has none), then the others (`frame.more_suns`, two words each).
struct DirectionalLight {
    to_light: vec3<f32>,
    radiance: vec3<f32>,
};

fn directional_light(k: u32) -> DirectionalLight {
    var d = DirectionalLight(frame.to_light.xyz, frame.light.rgb);
    if k > 0u {
        let at = 2u * max(k, 1u) - 2u;
        d = DirectionalLight(frame.more_suns[at].xyz, frame.more_suns[at + 1u].rgb);
    }
    return d;
}

// How many directional lights a fragment loops over: the sun's slot and the others. One loop
// for all of them, not the sun and then a loop over the others: lavapipe runs a loop's body at
// least once for all the pixels it shades together, even when none of them has an iteration
// to run, so a loop over the other suns (none in most scenes) cost every pixel a second sun,
// its shadow lookup included (docs/benchmarks.md, "Shadows").
fn directional_count() -> u32 {
    return 1u + frame.more_sun_count.x;
}

// The direct light of every light on a Lit surface: the sun (shadowed with SHADOWS), the other
// directional lights, and with ADDITIONAL_LIGHTS the point and spot lights of the pixel's
// cluster (shadowed with UNIT_SHADOWS).
fn lit_lights(in: VsOut, s: Surface, b: Brdf) -> vec3<f32> {
    // The static shadows baked for this fragment, read once for all its lights.
    let baked = baked_shadows(in);
    var colour = vec3<f32>(0.0);
    // Every directional light, the sun first, in one loop (see `directional_count`).
    for (var k = 0u; k < directional_count(); k++) {
        let d = directional_light(k);
        var incoming = saturate(dot(s.normal, d.to_light)) * d.radiance;
#if SHADOWS
        // (Surfaces facing away get no direct light: their shadow is not needed.)
        if dot(incoming, incoming) > 0.0 {
            incoming *= sun_shadow(k, in.world_pos, in.clip.xy, baked_occlusion(baked, k));
        }
#endif
        colour += (b.specular * specular_strength(s, b, d.to_light) + b.diffuse) * incoming;
    }
#if ADDITIONAL_LIGHTS
    let cluster = light_cluster(in.clip.xy, in.world_pos);
    var k = 0u;
#if UNIT_SHADOWS
    // The lights holding shadow units come first in the list (tiles.rs): only their loop
    // looks units up. Two loops, not one with a branch: lavapipe runs all of a loop body's
    // code on every iteration for all the pixels it shades together (both sides of a branch),
    // so a lookup in the loop over every light would cost each light's iteration.
    for (; k < cluster.z; k++) {
        colour += punctual_light(in, s, b, baked, cluster_light(cluster.x, k), true);
    }
#endif
    for (; k < cluster.y; k++) {
        colour += punctual_light(in, s, b, baked, cluster_light(cluster.x, k), false);
    }
#endif
    return colour;
}

#if LIGHTMAP
// The baked irradiance at the fragment, pre-exposed: the atlas holds photometric irradiance
// times frame/prepared.rs `LIGHTMAP_STORAGE_SCALE` (f16's range), `frame.exposure.z` undoes
// that and applies the lights' exposure. One level, bilinear (the charts are padded).
fn lightmap_irradiance(in: VsOut) -> vec3<f32> {
    return textureSampleLevel(lightmap_tex, lightmap_smp, in.lightmap_uv, 0.0).rgb * frame.exposure.z;
}
#endif

// The fragment of a Lit surface: ambient, emission and every light (Lit's whole fs_main, and
// the triplanar kinds').
fn lit_fragment(in: VsOut, front: bool) -> vec4<f32> {
    let f = forward_surface(in, front);
    let s = f.surface;
    let b = get_brdf(s);
#if LIGHTMAP
    let colour = indirect_with(s, b, lightmap_irradiance(in) * 0.31830988) + f.emission + lit_lights(in, s, b);
#else
    let colour = indirect(s, b) + f.emission + lit_lights(in, s, b);
#endif
    return vec4<f32>(forward_fog(colour, in.world_pos), s.alpha);
}
