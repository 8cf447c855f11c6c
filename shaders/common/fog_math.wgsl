// The fog's formulas (engine-render/src/post_fx/fog.rs), shared by the fog pass
// (post_fx/fog_common.wgsl, opaque surfaces and the sky from the depth texture) and the
// transparent materials that fog themselves at their own depth (common/scene.wgsl
// `forward_fog`). Pure functions of the settings:
//
//     distance fog  f_d = linear: saturate(L / (end - start)); exponential: 1 - exp(-density L);
//                         squared: 1 - exp(-(density L)^2), L the fogged length beyond `start`
//     height fog    optical depth = density_h * integral of exp(-falloff (y - base)) dt
//     kept = (1 - f_d) exp(-optical depth);  share = min(1 - kept, max_opacity)

// The integral of exp(-falloff (y - base)) over a straight piece of ray of length `len` from
// height ya to yb: len times the profile's mean, whose limit on a level piece is its value.
fn fog_height_integral(ya: f32, yb: f32, len: f32, base: f32, falloff: f32) -> f32 {
    let e0 = exp(clamp(-falloff * (ya - base), -80.0, 80.0));
    let e1 = exp(clamp(-falloff * (yb - base), -80.0, 80.0));
    let k = falloff * (yb - ya);
    var mean = e0;
    if abs(k) > 1e-4 {
        mean = (e0 - e1) / k;
    }
    return len * mean;
}

// The fog's share for a fogged length `l` beyond the start and a height integral `h`: `mode`
// 0 none, 1 linear, 2 exponential, 3 squared; `distance` (start, end, density, max opacity);
// `height_density` the height fog's density (0: none).
fn fog_share(l: f32, h: f32, mode: u32, distance: vec4<f32>, height_density: f32) -> f32 {
    var fd = 0.0;
    if mode == 1u {
        fd = saturate(l / (distance.y - distance.x));
    } else if mode == 2u {
        fd = 1.0 - exp(-distance.z * l);
    } else if mode == 3u {
        let t = distance.z * l;
        fd = 1.0 - exp(-t * t);
    }
    let kept = (1.0 - fd) * exp(-height_density * h);
    return min(1.0 - kept, distance.w);
}

// Fog volumes (post_fx/fog.rs `FogVolumesData`): boxes [-1, 1]^3 or unit spheres in their
// node's space, keeping the fog out (exclude) or holding the only fog (include).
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

fn fog_to_local(v: FogVolume, p: vec4<f32>) -> vec3<f32> {
    return vec3<f32>(dot(v.rows[0], p), dot(v.rows[1], p), dot(v.rows[2], p));
}

fn fog_inside(v: FogVolume, p: vec3<f32>) -> bool {
    let q = fog_to_local(v, vec4<f32>(p, 1.0));
    if v.kind.x > 0.5 {
        return dot(q, q) <= 1.0;
    }
    return all(abs(q) <= vec3<f32>(1.0));
}

fn fog_applies(vols: FogVolumes, p: vec3<f32>) -> bool {
    var any_include = false;
    for (var k = 0u; k < vols.count.x; k++) {
        let v = vols.list[k];
        if fog_inside(v, p) {
            if v.kind.y < 0.5 {
                return false;
            }
            any_include = true;
        }
    }
    return any_include || vols.count.y == 0u;
}

// Where the ray eye + dir t enters and leaves volume v (t0 > t1: it misses).
fn fog_cuts(v: FogVolume, eye: vec3<f32>, dir: vec3<f32>) -> vec2<f32> {
    let o = fog_to_local(v, vec4<f32>(eye, 1.0));
    let d = fog_to_local(v, vec4<f32>(dir, 0.0));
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

// The fogged length beyond `start` and the height integral (base, falloff) over the parts of
// the ray eye + dir t, 0 <= t <= d, outside every exclude volume of `vols` and, when it has
// include volumes, inside one: each volume cuts the ray at most twice; the cuts, sorted, split
// [0, d] into pieces each wholly inside or outside every volume, so a piece's midpoint decides
// it exactly, overlaps included.
fn fog_pieces(vols: FogVolumes, eye: vec3<f32>, dir: vec3<f32>, d: f32, start: f32, base: f32, falloff: f32) -> vec2<f32> {
    var t: array<f32, 18>;
    t[0] = 0.0;
    t[1] = d;
    var n = 2u;
    for (var k = 0u; k < vols.count.x; k++) {
        let c = fog_cuts(vols.list[k], eye, dir);
        if c.x < c.y {
            t[n] = clamp(c.x, 0.0, d);
            t[n + 1u] = clamp(c.y, 0.0, d);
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
        if b - a > 1e-6 && fog_applies(vols, eye + dir * (0.5 * (a + b))) {
            l += max(b - max(a, start), 0.0);
            h += fog_height_integral(eye.y + dir.y * a, eye.y + dir.y * b, b - a, base, falloff);
        }
    }
    return vec2<f32>(l, h);
}
