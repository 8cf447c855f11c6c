// The source's Surface / BRDF / GI decomposition with URP's minimal BRDF and ambient L2
// spherical harmonics, shared by every lit shader (needs common/scene.wgsl first: `frame.sh`).
// The CPU reference is engine-render/src/lighting/brdf.rs; keep the two identical.

fn saturate(x: f32) -> f32 {
    return clamp(x, 0.0, 1.0);
}


struct Surface {
    normal: vec3<f32>,
    view: vec3<f32>,
    color: vec3<f32>,
    alpha: f32,
    metallic: f32,
    smoothness: f32,
    occlusion: f32,
    fresnel_strength: f32,
};

struct Brdf {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
    roughness: f32,
    perceptual_roughness: f32,
    fresnel: f32,
};

const MIN_REFLECTIVITY: f32 = 0.04;

fn get_brdf(s: Surface) -> Brdf {
    let one_minus_reflectivity = (1.0 - MIN_REFLECTIVITY) * (1.0 - s.metallic);
    var b: Brdf;
    b.perceptual_roughness = 1.0 - s.smoothness;
    b.diffuse = s.color * one_minus_reflectivity;
    b.specular = mix(vec3<f32>(MIN_REFLECTIVITY), s.color, s.metallic);
    b.roughness = max(b.perceptual_roughness * b.perceptual_roughness, 0.0078125);
    b.fresnel = saturate(s.smoothness + 1.0 - one_minus_reflectivity);
    return b;
}

fn specular_strength(s: Surface, b: Brdf, l: vec3<f32>) -> f32 {
    let hv = l + s.view;
    let len = length(hv);
    var h = vec3<f32>(0.0);
    if len > 0.0 {
        h = hv / len;
    }
    let nh = saturate(dot(s.normal, h));
    let lh = saturate(dot(l, h));
    let r2 = b.roughness * b.roughness;
    let d = nh * nh * (r2 - 1.0) + 1.00001;
    return r2 / (d * d * max(lh * lh, 0.1) * (b.roughness * 4.0 + 2.0));
}

#if PROBES
// The per-draw ring seen as vec4s: a probe-lit draw's SH block (nine coefficients, already
// blended and pre-exposed on the CPU: frame/renderer.rs) starts at `probe_at`, which the
// fragment sets from its draw's record before it shades.
@group(0) @binding(3) var<storage, read> ring_words: array<vec4<f32>>;
var<private> probe_at: u32;
#endif

// Ambient SH coefficient i (convolved, over pi): the draw's probe blend with PROBES, else the
// frame's ambient.
fn sh_at(i: u32) -> vec3<f32> {
#if PROBES
    return ring_words[probe_at + i].xyz;
#else
    return frame.sh[i].xyz;
#endif
}

fn sh_eval(n: vec3<f32>) -> vec3<f32> {
    let x = n.x;
    let y = n.y;
    let z = n.z;
    var c = sh_at(0u) * 0.2820948;
    c += sh_at(1u) * (0.4886025 * y);
    c += sh_at(2u) * (0.4886025 * z);
    c += sh_at(3u) * (0.4886025 * x);
    c += sh_at(4u) * (1.0925484 * x * y);
    c += sh_at(5u) * (1.0925484 * y * z);
    c += sh_at(6u) * (0.31539157 * (3.0 * z * z - 1.0));
    c += sh_at(7u) * (1.0925484 * x * z);
    c += sh_at(8u) * (0.5462742 * (x * x - y * y));
    return max(c, vec3<f32>(0.0));
}

fn indirect(s: Surface, b: Brdf) -> vec3<f32> {
    return indirect_with(s, b, sh_eval(s.normal));
}

// The ambient light of a surface whose diffuse ambient (irradiance over pi) is `gi_diffuse`
// (a lightmap's texel, or the ambient SH); the reflection still reads the SH.
fn indirect_with(s: Surface, b: Brdf, gi_diffuse: vec3<f32>) -> vec3<f32> {
    let r = reflect(-s.view, s.normal);
    let gi_specular = sh_eval(r);
    let f = 1.0 - saturate(dot(s.normal, s.view));
    let fresnel = s.fresnel_strength * f * f * f * f;
    let reflection = gi_specular * mix(b.specular, vec3<f32>(b.fresnel), fresnel)
        / (b.roughness * b.roughness + 1.0);
    return (gi_diffuse * b.diffuse + reflection) * s.occlusion;
}
