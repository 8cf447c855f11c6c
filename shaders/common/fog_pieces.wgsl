// Fog volumes along a view ray (engine-render/src/post_fx/fog.rs `FogVolumesData`), for the
// fog pass with volumes (post_fx/fog_volumes.wgsl) and transparent surfaces' own fog
// (common/scene.wgsl `forward_fog`). The including file says where the volumes are by
// defining `fn fog_volume_count() -> vec2<u32>` (count, how many include) and
// `fn fog_volume(k: u32) -> FogVolume` (no struct is copied by value), and includes
// common/fog_math.wgsl too.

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

fn fog_applies(p: vec3<f32>) -> bool {
    let count = fog_volume_count();
    var any_include = false;
    for (var k = 0u; k < count.x; k++) {
        let v = fog_volume(k);
        if fog_inside(v, p) {
            if v.kind.y < 0.5 {
                return false;
            }
            any_include = true;
        }
    }
    return any_include || count.y == 0u;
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
// the ray eye + dir t, 0 <= t <= d, outside every exclude volume and, when there are include
// volumes, inside one: each volume cuts the ray at most twice; the cuts, sorted, split
// [0, d] into pieces each wholly inside or outside every volume, so a piece's midpoint decides
// it exactly, overlaps included.
fn fog_pieces(eye: vec3<f32>, dir: vec3<f32>, d: f32, start: f32, base: f32, falloff: f32) -> vec2<f32> {
    var t: array<f32, 18>;
    t[0] = 0.0;
    t[1] = d;
    var n = 2u;
    for (var k = 0u; k < fog_volume_count().x; k++) {
        let c = fog_cuts(fog_volume(k), eye, dir);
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
        if b - a > 1e-6 && fog_applies(eye + dir * (0.5 * (a + b))) {
            l += max(b - max(a, start), 0.0);
            h += fog_height_integral(eye.y + dir.y * a, eye.y + dir.y * b, b - a, base, falloff);
        }
    }
    return vec2<f32>(l, h);
}
