// What the bloom passes share (post_fx/bloom.rs): the push constants and the prefilter's
// threshold with a soft knee.

struct BloomParams {
    // The threshold t with knee k, precomputed: (t, t k - t, 2 t k, 1 / (4 t k + 1e-4)).
    threshold: vec4<f32>,
    // x: mode (0 additive, 1 scattering); y: intensity; z: scatter; w: 1 bicubic upsampling.
    mode: vec4<f32>,
    // x: start factor (source pixels per prefilter pixel along an axis); y: 1 firefly
    // suppression; zw: the size of the image sampled with the sampler (texels).
    extra: vec4<f32>,
};

var<immediate> bloom: BloomParams;

// NaN as black, negatives as 0, +inf as the largest half: what bloom reads of the HDR image.
fn sane(c: vec3<f32>) -> vec3<f32> {
    return clamp(select(vec3<f32>(0.0), c, c == c), vec3<f32>(0.0), vec3<f32>(65504.0));
}

// The share of c above the threshold: max(soft, b - t) / b with b the brightest channel and
// soft = min(max(0, b - t + t k), 2 t k)^2 / (4 t k + 1e-4).
fn bloom_threshold(c: vec3<f32>) -> vec3<f32> {
    let b = max(c.r, max(c.g, c.b));
    var soft = clamp(b + bloom.threshold.y, 0.0, bloom.threshold.z);
    soft = soft * soft * bloom.threshold.w;
    let w = max(soft, b - bloom.threshold.x) / max(b, 1e-5);
    return c * max(w, 0.0);
}

// A B-spline bicubic sample from four bilinear taps (Sigg & Hadwiger's construction).
fn sample_bicubic(t: texture_2d<f32>, s: sampler, uv: vec2<f32>, size: vec2<f32>) -> vec3<f32> {
    let p = uv * size - 0.5;
    let i = floor(p);
    let f = p - i;
    let f2 = f * f;
    let f3 = f2 * f;
    let w0 = (1.0 - 3.0 * f + 3.0 * f2 - f3) / 6.0;
    let w1 = (4.0 - 6.0 * f2 + 3.0 * f3) / 6.0;
    let w2 = (1.0 + 3.0 * f + 3.0 * f2 - 3.0 * f3) / 6.0;
    let w3 = f3 / 6.0;
    let g0 = w0 + w1;
    let g1 = w2 + w3;
    let h0 = (i - 0.5 + w1 / g0) / size;
    let h1 = (i + 1.5 + w3 / g1) / size;
    let a = textureSampleLevel(t, s, vec2<f32>(h0.x, h0.y), 0.0).rgb;
    let b = textureSampleLevel(t, s, vec2<f32>(h1.x, h0.y), 0.0).rgb;
    let c = textureSampleLevel(t, s, vec2<f32>(h0.x, h1.y), 0.0).rgb;
    let d = textureSampleLevel(t, s, vec2<f32>(h1.x, h1.y), 0.0).rgb;
    return g0.y * (g0.x * a + g1.x * b) + g1.y * (g0.x * c + g1.x * d);
}

fn sample_up(t: texture_2d<f32>, s: sampler, uv: vec2<f32>) -> vec3<f32> {
    if bloom.mode.w > 0.5 {
        return sample_bicubic(t, s, uv, bloom.extra.zw);
    }
    return textureSampleLevel(t, s, uv, 0.0).rgb;
}

// The 9 weights of row 12 of Pascal's triangle with two entries cut from each end
// (66 220 495 792 924 792 495 220 66) / 4070.
const GAUSS: array<f32, 5> = array<f32, 5>(0.22702703, 0.19459459, 0.12162162, 0.05405405, 0.01621622);
