// Colour helpers of the post effects: the LUT's input encoding (ARRI LogC EI 800, as Unity's
// HDR grading LUT, shifted so that 0 is a node: [0, 1] covers linear 0 to ~59), luminance,
// and the 2D-strip LUT lookup.

const LOGC_CUT: f32 = 0.011361;
const LOGC_A: f32 = 5.555556;
const LOGC_B: f32 = 0.047996;
const LOGC_C: f32 = 0.244161;
const LOGC_D: f32 = 0.386036;
const LOGC_E: f32 = 5.301883;
const LOGC_F: f32 = 0.092819;
// 1 / log2(10): log10(x) = log2(x) / log2(10).
const INV_LOG2_10: f32 = 0.30103;

fn linear_to_logc(x: vec3<f32>) -> vec3<f32> {
    let lo = LOGC_E * x + LOGC_F;
    let hi = LOGC_C * log2(max(LOGC_A * x + LOGC_B, vec3<f32>(1e-10))) * INV_LOG2_10 + LOGC_D;
    return select(lo, hi, x > vec3<f32>(LOGC_CUT));
}

fn logc_to_linear(t: vec3<f32>) -> vec3<f32> {
    let lo = (t - LOGC_F) / LOGC_E;
    let hi = (exp2((t - LOGC_D) / LOGC_C / INV_LOG2_10) - LOGC_B) / LOGC_A;
    return select(lo, hi, t > vec3<f32>(LOGC_E * LOGC_CUT + LOGC_F));
}

// The LUT's coordinate: LogC shifted so that linear 0 is exactly the first node (LogC(0) is
// 0.0928, between nodes, which lifted black by ~2/255 through the interpolation).
fn lut_encode(x: vec3<f32>) -> vec3<f32> {
    return (linear_to_logc(x) - LOGC_F) / (1.0 - LOGC_F);
}

fn lut_decode(t: vec3<f32>) -> vec3<f32> {
    return logc_to_linear(t * (1.0 - LOGC_F) + LOGC_F);
}

fn luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

// The LUT is n slices of n x n side by side (width n * n, height n): red along x within a
// slice, green along y, blue picks the slice. Two bilinear taps, blended along blue.
fn sample_lut(lut: texture_2d<f32>, smp: sampler, c: vec3<f32>, n: f32) -> vec3<f32> {
    let uvw = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0)) * (n - 1.0);
    let slice = min(floor(uvw.b), n - 2.0);
    let f = uvw.b - slice;
    let u = (uvw.r + 0.5 + slice * n) / (n * n);
    let v = (uvw.g + 0.5) / n;
    let a = textureSampleLevel(lut, smp, vec2<f32>(u, v), 0.0).rgb;
    let b = textureSampleLevel(lut, smp, vec2<f32>(u + 1.0 / n, v), 0.0).rgb;
    return mix(a, b, f);
}
