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

fn sh_eval(n: vec3<f32>) -> vec3<f32> {
    let x = n.x;
    let y = n.y;
    let z = n.z;
    var c = frame.sh[0].xyz * 0.2820948;
    c += frame.sh[1].xyz * (0.4886025 * y);
    c += frame.sh[2].xyz * (0.4886025 * z);
    c += frame.sh[3].xyz * (0.4886025 * x);
    c += frame.sh[4].xyz * (1.0925484 * x * y);
    c += frame.sh[5].xyz * (1.0925484 * y * z);
    c += frame.sh[6].xyz * (0.31539157 * (3.0 * z * z - 1.0));
    c += frame.sh[7].xyz * (1.0925484 * x * z);
    c += frame.sh[8].xyz * (0.5462742 * (x * x - y * y));
    return max(c, vec3<f32>(0.0));
}

fn indirect(s: Surface, b: Brdf) -> vec3<f32> {
    let gi_diffuse = sh_eval(s.normal);
    let r = reflect(-s.view, s.normal);
    let gi_specular = sh_eval(r);
    let f = 1.0 - saturate(dot(s.normal, s.view));
    let fresnel = s.fresnel_strength * f * f * f * f;
    let reflection = gi_specular * mix(b.specular, vec3<f32>(b.fresnel), fresnel)
        / (b.roughness * b.roughness + 1.0);
    return (gi_diffuse * b.diffuse + reflection) * s.occlusion;
}
