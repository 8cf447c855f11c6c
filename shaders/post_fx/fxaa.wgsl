// FXAA (post_fx/fxaa.rs), after Timothy Lottes' FXAA 3.11 "quality" algorithm, written here
// from its description: local contrast decides whether a pixel is on an edge (flat regions
// are returned as loaded); the edge's orientation from second differences; a walk along the
// edge in both directions (the preset's step count) finds its ends; the pixel is resampled
// across the edge by its distance to the nearer end, or by the sub-pixel term where that is
// larger. Luma is computed on display-encoded values.

@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var smp: sampler;

struct Fxaa {
    // 1 / the image size.
    inv_size: vec2<f32>,
    // Steps of the edge walk (each way).
    steps: f32,
    // 1: sampled values are linear (an sRGB image): luma takes their square root.
    linear: f32,
};

var<immediate> fxaa: Fxaa;

#include "common/fullscreen.wgsl"

fn luma(c: vec3<f32>) -> f32 {
    let l = dot(c, vec3<f32>(0.299, 0.587, 0.114));
    return select(l, sqrt(max(l, 0.0)), fxaa.linear > 0.5);
}

fn luma_at(uv: vec2<f32>) -> f32 {
    return luma(textureSampleLevel(src, smp, uv, 0.0).rgb);
}

fn luma_px(p: vec2<i32>, size: vec2<i32>) -> f32 {
    return luma(textureLoad(src, clamp(p, vec2<i32>(0), size - 1), 0).rgb);
}

fn step_size(i: i32) -> f32 {
    if i < 5 {
        return 1.0;
    }
    if i == 5 {
        return 1.5;
    }
    if i < 10 {
        return 2.0;
    }
    if i == 10 {
        return 4.0;
    }
    return 8.0;
}

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(src));
    let at = vec2<i32>(p.xy);
    let centre = textureLoad(src, at, 0);
    let m = luma(centre.rgb);
    let n = luma_px(at + vec2<i32>(0, -1), size);
    let s = luma_px(at + vec2<i32>(0, 1), size);
    let e = luma_px(at + vec2<i32>(1, 0), size);
    let w = luma_px(at + vec2<i32>(-1, 0), size);
    let hi = max(m, max(max(n, s), max(e, w)));
    let lo = min(m, min(min(n, s), min(e, w)));
    let range = hi - lo;
    if range < max(0.0312, hi * 0.125) {
        return centre;
    }
    let nw = luma_px(at + vec2<i32>(-1, -1), size);
    let ne = luma_px(at + vec2<i32>(1, -1), size);
    let sw = luma_px(at + vec2<i32>(-1, 1), size);
    let se = luma_px(at + vec2<i32>(1, 1), size);
    let edge_h = abs(n + s - 2.0 * m) * 2.0 + abs(ne + se - 2.0 * e) + abs(nw + sw - 2.0 * w);
    let edge_v = abs(e + w - 2.0 * m) * 2.0 + abs(ne + nw - 2.0 * n) + abs(se + sw - 2.0 * s);
    let horizontal = edge_h >= edge_v;
    let l1 = select(w, n, horizontal);
    let l2 = select(e, s, horizontal);
    let g1 = l1 - m;
    let g2 = l2 - m;
    let steeper = abs(g1) >= abs(g2);
    let gradient = 0.25 * max(abs(g1), abs(g2));
    var across = select(fxaa.inv_size.x, fxaa.inv_size.y, horizontal);
    var avg = 0.5 * (l2 + m);
    if steeper {
        across = -across;
        avg = 0.5 * (l1 + m);
    }
    let uv = p.xy * fxaa.inv_size;
    var edge_uv = uv;
    if horizontal {
        edge_uv.y += across * 0.5;
    } else {
        edge_uv.x += across * 0.5;
    }
    let along = select(vec2<f32>(0.0, fxaa.inv_size.y), vec2<f32>(fxaa.inv_size.x, 0.0), horizontal);
    var pn = edge_uv - along;
    var pp = edge_uv + along;
    var end_n = luma_at(pn) - avg;
    var end_p = luma_at(pp) - avg;
    var done_n = abs(end_n) >= gradient;
    var done_p = abs(end_p) >= gradient;
    let steps = i32(fxaa.steps);
    for (var i = 0; i < steps; i++) {
        if done_n && done_p {
            break;
        }
        let k = step_size(i);
        if !done_n {
            pn -= along * k;
            end_n = luma_at(pn) - avg;
            done_n = abs(end_n) >= gradient;
        }
        if !done_p {
            pp += along * k;
            end_p = luma_at(pp) - avg;
            done_p = abs(end_p) >= gradient;
        }
    }
    let dn = select(uv.y - pn.y, uv.x - pn.x, horizontal);
    let dp = select(pp.y - uv.y, pp.x - uv.x, horizontal);
    let nearer_n = dn < dp;
    let dist = min(dn, dp);
    let end = select(end_p, end_n, nearer_n);
    var offset = 0.0;
    if (m - avg < 0.0) != (end < 0.0) {
        offset = 0.5 - dist / (dn + dp);
    }
    let local = (2.0 * (n + s + e + w) + nw + ne + sw + se) / 12.0;
    let a = clamp(abs(local - m) / range, 0.0, 1.0);
    let b = (-2.0 * a + 3.0) * a * a;
    let sub = b * b * 0.75;
    offset = max(offset, sub);
    var final_uv = uv;
    if horizontal {
        final_uv.y += offset * across;
    } else {
        final_uv.x += offset * across;
    }
    return vec4<f32>(textureSampleLevel(src, smp, final_uv, 0.0).rgb, centre.a);
}
