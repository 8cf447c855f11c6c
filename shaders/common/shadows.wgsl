// Shadows of the directional lights (cascades in one atlas) and of point and spot lights (16
// shadow units in a second atlas), read by lit shaders with SHADOWS (set 3). The Rust side
// is engine-render/src/frame/shadows_gpu.rs (`ShadowData`; tests/gpu_layouts.rs checks it
// against naga's reflection); the cascades are engine-render/src/lighting/cascades.rs.
//
// Filtering: the global axis SHADOW_PCF (the profile's) picks a tent filter N texels wide
// over the depth comparisons of the atlas texels it touches, each texel weighted by the
// exact integral of the tent over it; the comparisons come four at a time from
// textureGatherCompare (no linear filtering of depth formats needed: lavapipe has none), so
// N x N costs ((N + 1) / 2)^2 gathers. SHADOW_PCF_2 is one gather weighted bilinearly (what a
// hardware 2x2 PCF tap returns).

struct ShadowData {
    // World -> shadow clip space of each cascade of each shadowed directional light.
    cascade_view_proj: array<mat4x4<f32>, 16>,
    // xyz the cascade sphere's centre, w its radius squared.
    cascade_sphere: array<vec4<f32>, 16>,
    // xy the tile's first texel in the atlas, z its size in texels.
    cascade_tile: array<vec4<f32>, 16>,
    // Per directional light (frame order: the sun, then the others): x first cascade,
    // y cascade count (0: no shadow), z 1 for hard shadows (one bilinear gather).
    suns: array<vec4<u32>, 4>,
    // Per directional light: its shadow strength.
    strength: vec4<f32>,
    // x 1 / atlas width, y 1 / atlas height, z 1 / shadow distance, w 1 / distance fade.
    atlas: vec4<f32>,
    // xyz the forward direction of the camera the cascades were fitted to, w the cascade
    // fade (fraction of a radius).
    view: vec4<f32>,
    // xyz that camera's position.
    origin: vec4<f32>,
    // x cascade blend (0 hard, 1 soft, 2 dither).
    mode: vec4<u32>,
    // Per shadow unit of the point and spot lights: world -> clip (perspective).
    unit_view_proj: array<mat4x4<f32>, 16>,
    // x 1 / the unit atlas's size (texels; 4 x 4 units), y a unit's size in texels.
    units: vec4<f32>,
};

@group(3) @binding(0) var<uniform> shadow: ShadowData;
@group(3) @binding(1) var sun_atlas: texture_depth_2d;
@group(3) @binding(2) var shadow_smp: sampler_comparison;
@group(3) @binding(3) var unit_atlas: texture_depth_2d;

#if SHADOW_PCF_3
const PCF_N: i32 = 3;
#endif
#if SHADOW_PCF_5
const PCF_N: i32 = 5;
#endif
#if SHADOW_PCF_7
const PCF_N: i32 = 7;
#endif

// The integral of a unit-area tent of half-width r from -infinity to x (without a branch:
// 1/2 +- (1/2 - (r - |x|)^2 / 2r^2)).
fn tent_cdf(x: f32, r: f32) -> f32 {
    let t = clamp(x, -r, r);
    let b = r - abs(t);
    return 0.5 + sign(t) * (0.5 - b * b / (2.0 * r * r));
}

// One gather at atlas position `px` (texels; texel k covers [k, k + 1)) weighted bilinearly:
// what a hardware 2x2 PCF tap returns. Kept inside the tile `tile`.
fn filter_bilinear(
    atlas: texture_depth_2d,
    inv_size: vec2<f32>,
    px: vec2<f32>,
    depth: f32,
    tile: vec4<f32>,
) -> f32 {
    let c = clamp(px - 0.5, tile.xy, tile.xy + tile.z - 2.0);
    let base = floor(c);
    let f = c - base;
    let g = textureGatherCompare(atlas, shadow_smp, (base + 1.0) * inv_size, depth);
    // x (0, 1), y (1, 1), z (1, 0), w (0, 0).
    return mix(mix(g.w, g.z, f.x), mix(g.x, g.y, f.x), f.y);
}

// The lit fraction at atlas position `px` for a receiver at shadow depth `depth`: the
// profile's tent filter (or one bilinear gather for a light with hard shadows), never reading
// outside the tile `tile`. Both are the same loop of gathers, each weighted per texel (one
// gather for a hard light): lavapipe runs both sides of a branch for every pixel it shades
// together, so a branch to a separate bilinear lookup would cost every soft pixel a gather.
fn filter_shadow(
    atlas: texture_depth_2d,
    inv_size: vec2<f32>,
    px: vec2<f32>,
    depth: f32,
    tile: vec4<f32>,
    hard: bool,
) -> f32 {
#if SHADOW_PCF_2
    return filter_bilinear(atlas, inv_size, px, depth, tile);
#else
    var wx: array<f32, 8>;
    var wy: array<f32, 8>;
    var k0: vec2<f32>;
    var gathers = (PCF_N + 1) / 2;
    if hard {
        // Texel-centre coordinates, kept inside the tile; the four texels' bilinear weights.
        let c = clamp(px - 0.5, tile.xy, tile.xy + tile.z - 2.0);
        k0 = floor(c);
        let f = c - k0;
        wx[0] = 1.0 - f.x;
        wx[1] = f.x;
        wy[0] = 1.0 - f.y;
        wy[1] = f.y;
        gathers = 1;
    } else {
        let r = f32(PCF_N) * 0.5;
        // Texel-centre coordinates (texel k's centre at k), kept r + 1 texels inside the tile.
        let c = clamp(px - 0.5, tile.xy + r + 1.0, tile.xy + tile.z - r - 2.0);
        k0 = floor(c) - f32((PCF_N - 1) / 2);
        for (var k = 0; k <= PCF_N; k++) {
            let t = k0 + f32(k);
            wx[k] = tent_cdf(t.x + 0.5 - c.x, r) - tent_cdf(t.x - 0.5 - c.x, r);
            wy[k] = tent_cdf(t.y + 0.5 - c.y, r) - tent_cdf(t.y - 0.5 - c.y, r);
        }
    }
    var lit = 0.0;
    for (var m = 0; m < gathers; m++) {
        for (var l = 0; l < gathers; l++) {
            let at = k0 + vec2<f32>(f32(2 * m + 1), f32(2 * l + 1));
            let g = textureGatherCompare(atlas, shadow_smp, at * inv_size, depth);
            let x0 = wx[2 * m];
            let x1 = wx[2 * m + 1];
            let y0 = wy[2 * l];
            let y1 = wy[2 * l + 1];
            lit += x0 * y1 * g.x + x1 * y1 * g.y + x1 * y0 * g.z + x0 * y0 * g.w;
        }
    }
    return lit;
#endif
}

// The lit fraction of cascade `ci` at `p`.
fn cascade_shadow(ci: u32, p: vec3<f32>, hard: bool) -> f32 {
    let q = shadow.cascade_view_proj[ci] * vec4<f32>(p, 1.0);
    let tile = shadow.cascade_tile[ci];
    let px = tile.xy + (q.xy * 0.5 + 0.5) * tile.z;
    return filter_shadow(sun_atlas, shadow.atlas.xy, px, q.z, tile, hard);
}

// How much of a point or spot light at `light` reaches `p` through its shadow units `first`
// (one for a spot light; six cube faces, +x -x +y -y +z -z, for a point light): 1 all of it.
fn unit_shadow(first: u32, count: u32, hard: bool, light: vec3<f32>, p: vec3<f32>) -> f32 {
    var face = 0u;
    if count == 6u {
        let d = p - light;
        let a = abs(d);
        if a.x >= a.y && a.x >= a.z {
            face = select(1u, 0u, d.x > 0.0);
        } else if a.y >= a.z {
            face = select(3u, 2u, d.y > 0.0);
        } else {
            face = select(5u, 4u, d.z > 0.0);
        }
    }
    let u = first + face;
    let q = shadow.unit_view_proj[u] * vec4<f32>(p, 1.0);
    if q.w <= 0.0 {
        return 1.0;
    }
    let ndc = q.xyz / q.w;
    let size = shadow.units.y;
    let tile = vec4<f32>(f32(u % 4u) * size, f32(u / 4u) * size, size, 0.0);
    let px = tile.xy + (ndc.xy * 0.5 + 0.5) * size;
    return filter_shadow(unit_atlas, shadow.units.xx, px, ndc.z, tile, hard);
}

// A fixed per-pixel threshold in [0, 1) (interleaved gradient noise of the pixel position).
fn dither_threshold(frag: vec2<f32>) -> f32 {
    return fract(52.9829189 * fract(dot(floor(frag), vec2<f32>(0.06711056, 0.00583715))));
}

// 1 within the shadow distance, falling to 0 over its last part (depth along the view
// direction of the camera the shadows were planned for).
fn shadow_fade(p: vec3<f32>) -> f32 {
    let depth = dot(p - shadow.origin.xyz, shadow.view.xyz);
    return saturate((1.0 - depth * shadow.atlas.z) * shadow.atlas.w);
}

// How much of directional light k reaches p (1: all of it), at pixel `frag`: its cascades'
// shadow within the shadow distance, fading over the last part of it to `baked` (the shadow
// mask's occlusion of a lightmapped static surface, the occlusion probes' of a probe-lit one;
// 1 for everything else: no shadow beyond the distance). In the mask's Always mode (bit 3 of
// its mask code, `suns[k].w`) the cascades draw only what moves and the result is the darker
// of them and `baked` at every distance.
fn sun_shadow(k: u32, p: vec3<f32>, frag: vec2<f32>, baked: f32) -> f32 {
    let info = shadow.suns[k];
    let s = shadow.strength[k];
    if info.y == 0u {
        return 1.0 - s * (1.0 - baked);
    }
    let fade = shadow_fade(p);
    if fade <= 0.0 {
        return 1.0 - s * (1.0 - baked);
    }
    // The first cascade whose sphere holds p.
    var i = info.y;
    var d2 = 0.0;
    for (var c = 0u; c < info.y; c++) {
        let s = shadow.cascade_sphere[info.x + c];
        let to = p - s.xyz;
        let dd = dot(to, to);
        if dd < s.w {
            i = c;
            d2 = dd / s.w;
            break;
        }
    }
    if i == info.y {
        if (info.w & 8u) != 0u {
            return 1.0 - s * (1.0 - baked);
        }
        return 1.0 - s * (1.0 - mix(baked, 1.0, fade));
    }
    // The band at the sphere's edge where it meets the next cascade.
    let f = shadow.view.w;
    let inner = (1.0 - f) * (1.0 - f);
    var w = 0.0;
    if i + 1u < info.y && shadow.mode.x != 0u {
        w = saturate((d2 - inner) / max(1.0 - inner, 1e-6));
    }
    let hard = info.z != 0u;
    // Dither reads the next cascade where the band's weight passes the pixel's threshold;
    // Soft reads both in the band, mixed by the weight. The reads are a loop, not branches:
    // lavapipe runs both sides of a branch for all the pixels it shades together, and stops a
    // loop once none of them has an iteration left, so a second lookup costs only where some
    // pixel blends.
    var first = info.x + i;
    if shadow.mode.x == 2u && w > dither_threshold(frag) {
        first += 1u;
    }
    let both = shadow.mode.x == 1u && w > 0.0;
    var lit = 0.0;
    for (var n = 0u; n < select(1u, 2u, both); n++) {
        var weight = 1.0;
        if both {
            weight = select(1.0 - w, w, n == 1u);
        }
        lit += weight * cascade_shadow(first + n, p, hard);
    }
    if (info.w & 8u) != 0u {
        return 1.0 - s * (1.0 - min(baked, mix(1.0, lit, fade)));
    }
    return 1.0 - s * (1.0 - mix(baked, lit, fade));
}
