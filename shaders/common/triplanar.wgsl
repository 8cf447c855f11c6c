// Triplanar projection (engine-render/src/material/triplanar.rs; included by common/forward.wgsl
// with TRIPLANAR). A point p of the projection space (world or object, times the kind's scale)
// with unit normal n is seen through three planar projections, each weighted by |n_axis|^k
// (k: the blend sharpness), the weights summing to one. Each projection shows the image the
// right way round from outside the face it covers, with v up (image coordinates (u, -v)):
//
//     along X:  u = -sign(n.x) z,  v = y      tangent (0, 0, -sign(n.x)), bitangent +Y
//     along Y:  u = x,  v = -sign(n.y) z      tangent +X, bitangent (0, 0, -sign(n.y))
//     along Z:  u = sign(n.z) x,  v = y       tangent (sign(n.z), 0, 0), bitangent +Y
//
// (tangent = dp/du, bitangent = dp/dv; with the face's normal each frame is right-handed, and a
// normal map's green points up the image, as glTF's tangent space says.) sign(0) counts as +1.

struct Triplanar {
    uv_x: vec2<f32>,
    uv_y: vec2<f32>,
    uv_z: vec2<f32>,
    weights: vec3<f32>,
    signs: vec3<f32>,
};

fn triplanar(p: vec3<f32>, normal: vec3<f32>, sharpness: f32) -> Triplanar {
    let n = normalize(normal);
    var t: Triplanar;
    t.signs = select(vec3<f32>(1.0), vec3<f32>(-1.0), n < vec3<f32>(0.0));
    // max(): pow(0, k) is undefined in WGSL; 1e-6^k is 0 in f32 for any k >= 7 and negligible
    // below.
    let w = pow(max(abs(n), vec3<f32>(1e-6)), vec3<f32>(sharpness));
    t.weights = w / (w.x + w.y + w.z);
    t.uv_x = vec2<f32>(-t.signs.x * p.z, -p.y);
    t.uv_y = vec2<f32>(p.x, t.signs.y * p.z);
    t.uv_z = vec2<f32>(t.signs.z * p.x, -p.y);
    return t;
}

fn safe_normalize(v: vec3<f32>) -> vec3<f32> {
    return v * inverseSqrt(max(dot(v, v), 1e-20));
}

// A texture through the three projections, blended.
fn tri_sample(tex: texture_2d<f32>, smp: sampler, t: Triplanar) -> vec4<f32> {
    return textureSample(tex, smp, t.uv_x) * t.weights.x
        + textureSample(tex, smp, t.uv_y) * t.weights.y
        + textureSample(tex, smp, t.uv_z) * t.weights.z;
}

// The world normal a normal map gives through the three projections: each projection's
// tangent frame (above) taken to world space by `axes` (the projection space's axes in world
// space), made orthonormal about the surface's normal n (Gram-Schmidt, so a curved or tilted
// surface keeps its own normal where the map is flat), the map's tangent-space normal (x, y
// scaled by `scale`) expressed in it, and the three blended by the weights (not normalised).
fn tri_normal(tex: texture_2d<f32>, smp: sampler, t: Triplanar, n: vec3<f32>, axes: mat3x3<f32>, scale: f32) -> vec3<f32> {
    let s = t.signs;
    let tangents = mat3x3<f32>(
        axes * vec3<f32>(0.0, 0.0, -s.x),
        axes * vec3<f32>(1.0, 0.0, 0.0),
        axes * vec3<f32>(s.z, 0.0, 0.0)
    );
    let bitangents = mat3x3<f32>(
        axes * vec3<f32>(0.0, 1.0, 0.0),
        axes * vec3<f32>(0.0, 0.0, -s.y),
        axes * vec3<f32>(0.0, 1.0, 0.0)
    );
    let samples = array<vec3<f32>, 3>(
        textureSample(tex, smp, t.uv_x).xyz,
        textureSample(tex, smp, t.uv_y).xyz,
        textureSample(tex, smp, t.uv_z).xyz
    );
    var out = vec3<f32>(0.0);
    for (var k = 0; k < 3; k++) {
        let tn = samples[k] * 2.0 - 1.0;
        // (A frame vector along n, where that projection's weight is ~0, becomes zero rather
        // than NaN: NaN x 0 would still be NaN.)
        let ta = safe_normalize(tangents[k] - n * dot(n, tangents[k]));
        let b0 = bitangents[k] - n * dot(n, bitangents[k]);
        let bi = safe_normalize(b0 - ta * dot(ta, b0));
        out += t.weights[k] * (ta * tn.x * scale + bi * tn.y * scale + n * tn.z);
    }
    return out;
}
