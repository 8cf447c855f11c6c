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
// The per-draw ring seen as vec4s: a probe-lit draw's probe block (frame/draw_list.rs
// `ProbeBlock::write`: pre-exposed on the CPU) starts where its record says.
@group(0) @binding(3) var<storage, read> ring_words: array<vec4<f32>>;
// The fragment's probe light, loaded before it shades: xyz the nine SH coefficients, w of the
// first four the mask channels' occlusion, of the fifth 1 + the slot of the grid's scene.
var<private> probe_sh: array<vec4<f32>, 9>;

// Loads the probe light of a fragment at `p` whose block starts at vec4 `at`: the block's
// blend, or (PROBE_VOLUME) the trilinear blend of the eight volume cells around `p`, clamped
// to the volume's box (lighting/probe_volume.rs `Volume::blend` is the same on the CPU).
fn load_probes(at: u32, p: vec3<f32>) {
#if PROBE_VOLUME
    let h0 = ring_words[at];
    let h1 = ring_words[at + 1u];
    let dims = vec3<u32>(u32(h0.w), u32(h1.w), u32(ring_words[at + 2u].w));
    let c = clamp(p * h0.xyz + h1.xyz, vec3<f32>(0.0), vec3<f32>(dims - 1u));
    let base = min(vec3<u32>(floor(c)), max(dims, vec3<u32>(2u)) - 2u);
    let f = c - vec3<f32>(base);
    for (var i = 0u; i < 9u; i++) {
        probe_sh[i] = vec4<f32>(0.0);
    }
    for (var corner = 0u; corner < 8u; corner++) {
        let o = vec3<u32>(corner & 1u, (corner >> 1u) & 1u, (corner >> 2u) & 1u);
        let cell = min(base + o, dims - 1u);
        let w3 = select(1.0 - f, f, o == vec3<u32>(1u));
        let w = w3.x * w3.y * w3.z;
        let first = at + 3u + 9u * (cell.x + dims.x * (cell.y + dims.y * cell.z));
        for (var i = 0u; i < 9u; i++) {
            probe_sh[i] += w * ring_words[first + i];
        }
    }
    // The owner is the same in every cell: undo the blend's rounding.
    probe_sh[4].w = round(probe_sh[4].w);
#else
    for (var i = 0u; i < 9u; i++) {
        probe_sh[i] = ring_words[at + i];
    }
#endif
}
#endif

// Ambient SH coefficient i (convolved, over pi): the draw's probe light with PROBES, else the
// frame's ambient.
fn sh_at(i: u32) -> vec3<f32> {
#if PROBES
    return probe_sh[i].xyz;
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
