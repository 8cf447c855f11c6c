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

