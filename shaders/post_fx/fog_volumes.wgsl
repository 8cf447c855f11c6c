// Fog from the depth texture with fog volumes (engine-render/src/post_fx/fog.rs; nodes'
// `extras.fog_volume`): the fog of common/fog_common.wgsl over the parts of the view ray that
// are outside every exclude volume and, when there are include volumes, inside one of them.
// Each volume (the box [-1, 1]^3 or the unit sphere in its node's space) cuts the ray at most
// twice; the cuts, sorted, split [0, d] into pieces each wholly inside or outside every volume,
// so testing a piece's midpoint decides it exactly, overlapping volumes included. The CPU
// reference (post_fx::reference::fog_share_along) marches the ray instead.

#include "post_fx/fog_common.wgsl"

struct FogVolume {
    // World to the shape's space: the rows of a 3x4 affine map.
    rows: array<vec4<f32>, 3>,
    // x 0 box, 1 sphere; y 0 exclude, 1 include
    kind: vec4<f32>,
};

struct FogVolumes {
    // x the volume count, y how many include
    count: vec4<u32>,
    list: array<FogVolume, 8>,
};

@group(0) @binding(2) var<uniform> volumes: FogVolumes;

fn to_local(v: FogVolume, p: vec4<f32>) -> vec3<f32> {
    return vec3<f32>(dot(v.rows[0], p), dot(v.rows[1], p), dot(v.rows[2], p));
}

fn inside(v: FogVolume, p: vec3<f32>) -> bool {
    let q = to_local(v, vec4<f32>(p, 1.0));
    if v.kind.x > 0.5 {
        return dot(q, q) <= 1.0;
    }
    return all(abs(q) <= vec3<f32>(1.0));
}

fn fogged(p: vec3<f32>) -> bool {
    var any_include = false;
    for (var k = 0u; k < volumes.count.x; k++) {
        let v = volumes.list[k];
        if inside(v, p) {
            if v.kind.y < 0.5 {
                return false;
            }
            any_include = true;
        }
    }
    return any_include || volumes.count.y == 0u;
}

// Where the ray eye + dir t enters and leaves volume v (t0 > t1: it misses).
fn cuts(v: FogVolume, eye: vec3<f32>, dir: vec3<f32>) -> vec2<f32> {
    let o = to_local(v, vec4<f32>(eye, 1.0));
    let d = to_local(v, vec4<f32>(dir, 0.0));
    if v.kind.x > 0.5 {
        let a = dot(d, d);
        let b = dot(o, d);
        let c = dot(o, o) - 1.0;
        let disc = b * b - a * c;
        if disc < 0.0 || a <= 0.0 {
            return vec2<f32>(1.0, -1.0);
        }
        let s = sqrt(disc);
        return vec2<f32>((-b - s) / a, (-b + s) / a);
    }
    // Slabs; a direction parallel to a slab gives +-inf, which min / max handle.
    let inv = 1.0 / d;
    let lo = (vec3<f32>(-1.0) - o) * inv;
    let hi = (vec3<f32>(1.0) - o) * inv;
    let near = min(lo, hi);
    let far = max(lo, hi);
    return vec2<f32>(max(max(near.x, near.y), near.z), min(min(far.x, far.y), far.z));
}

@fragment
#if MULTISAMPLED
fn fs_main(@builtin(position) p: vec4<f32>, @builtin(sample_index) sample: u32) -> @location(0) vec4<f32> {
#else
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let sample = 0u;
#endif
    let r = fog_ray(p, sample);
    if r.d < 0.0 {
        return vec4<f32>(0.0);
    }
    let eye = fog.camera.xyz;
    var t: array<f32, 18>;
    t[0] = 0.0;
    t[1] = r.d;
    var n = 2u;
    for (var k = 0u; k < volumes.count.x; k++) {
        let c = cuts(volumes.list[k], eye, r.dir);
        if c.x < c.y {
            t[n] = clamp(c.x, 0.0, r.d);
            t[n + 1u] = clamp(c.y, 0.0, r.d);
            n += 2u;
        }
    }
    // Insertion sort of the (at most 18) cuts.
    for (var i = 1u; i < n; i++) {
        let x = t[i];
        var j = i;
        while j > 0u && t[j - 1u] > x {
            t[j] = t[j - 1u];
            j -= 1u;
        }
        t[j] = x;
    }
    var l = 0.0;
    var h = 0.0;
    for (var i = 0u; i + 1u < n; i++) {
        let a = t[i];
        let b = t[i + 1u];
        if b - a > 1e-6 && fogged(eye + r.dir * (0.5 * (a + b))) {
            l += fog_length(a, b);
            h += fog_height(r.dir.y, a, b);
        }
    }
    return fog_of(l, h);
}
