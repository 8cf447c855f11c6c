//! The colour operations of the grading LUT and the tone curves, on the CPU in f64, one
//! function each, written from their published formulas (not from the shader): tests and the
//! LUT benchmark grade the same HDR input directly with these and compare with what the GPU's
//! LUT produced. Also the colour science the comparisons need: sRGB, CIE Lab (D65) and
//! CIEDE2000.

use super::settings::{GradingSettings, ToneMapping};

pub type Rgb = [f64; 3];

fn map(c: Rgb, f: impl Fn(f64) -> f64) -> Rgb {
    [f(c[0]), f(c[1]), f(c[2])]
}

fn mul(c: Rgb, k: Rgb) -> Rgb {
    [c[0] * k[0], c[1] * k[1], c[2] * k[2]]
}

fn mat(m: &[[f64; 3]; 3], c: Rgb) -> Rgb {
    [
        m[0][0] * c[0] + m[0][1] * c[1] + m[0][2] * c[2],
        m[1][0] * c[0] + m[1][1] * c[1] + m[1][2] * c[2],
        m[2][0] * c[0] + m[2][1] * c[1] + m[2][2] * c[2],
    ]
}

fn f3(c: [f32; 3]) -> Rgb {
    [c[0] as f64, c[1] as f64, c[2] as f64]
}

/// Rec. 709 / sRGB luminance.
pub fn luminance(c: Rgb) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// ACEScc (S-2014-003) of a linear value.
pub fn acescc(x: f64) -> f64 {
    if x <= 0.0 {
        (-16f64 + 9.72) / 17.52
    } else if x < 2f64.powi(-15) {
        ((2f64.powi(-16) + x * 0.5).log2() + 9.72) / 17.52
    } else {
        (x.log2() + 9.72) / 17.52
    }
}

/// The inverse of [`acescc`].
pub fn acescc_to_linear(t: f64) -> f64 {
    if t < (9.72 - 15.0) / 17.52 {
        (2f64.powf(t * 17.52 - 9.72) - 2f64.powi(-16)) * 2.0
    } else if t < (65504f64.log2() + 9.72) / 17.52 {
        2f64.powf(t * 17.52 - 9.72)
    } else {
        65504.0
    }
}

/// ACEScc of 0.18 (mid grey).
pub const ACESCC_MID_GREY: f64 = 0.4135884;

pub fn post_exposure(c: Rgb, stops: f64) -> Rgb {
    map(c, |v| v * 2f64.powf(stops))
}

/// sRGB primaries to CIE XYZ (D65).
const SRGB_TO_XYZ: [[f64; 3]; 3] = [
    [0.4124564, 0.3575761, 0.1804375],
    [0.2126729, 0.7151522, 0.0721750],
    [0.0193339, 0.1191920, 0.9503041],
];

/// CIECAM02's CAT02 cone response.
const XYZ_TO_LMS: [[f64; 3]; 3] = [
    [0.7328, 0.4296, -0.1624],
    [-0.7036, 1.6975, 0.0061],
    [0.0030, 0.0136, 0.9834],
];

fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut o = [[0.0; 3]; 3];
    for (i, row) in o.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    o
}

fn mat_inverse(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let c = |a: usize, b: usize, c: usize, d: usize| m[a][b] * m[c][d] - m[a][d] * m[c][b];
    [
        [
            c(1, 1, 2, 2) / det,
            -c(0, 1, 2, 2) / det,
            c(0, 1, 1, 2) / det,
        ],
        [
            -c(1, 0, 2, 2) / det,
            c(0, 0, 2, 2) / det,
            -c(0, 0, 1, 2) / det,
        ],
        [
            c(1, 0, 2, 1) / det,
            -c(0, 0, 2, 1) / det,
            c(0, 0, 1, 1) / det,
        ],
    ]
}

fn xy_to_lms(x: f64, y: f64) -> Rgb {
    let xyz = [x / y, 1.0, (1.0 - x - y) / y];
    mat(&XYZ_TO_LMS, xyz)
}

/// The white balance as one linear-RGB matrix: to LMS, scale each cone by the D65 white over
/// the white of the illuminant that `temperature` and `tint` (-100..100) pick on the
/// daylight locus (x shifted from D65's 0.31271, y from the locus' fit, moved by the tint),
/// back to RGB.
pub fn white_balance_matrix(temperature: f64, tint: f64) -> [[f64; 3]; 3] {
    let t1 = temperature / 65.0;
    let t2 = tint / 65.0;
    let x = 0.31271 - t1 * if t1 < 0.0 { 0.1 } else { 0.05 };
    let locus_y = 2.87 * x - 3.0 * x * x - 0.27509507;
    let y = locus_y + t2 * 0.05;
    let d65 = xy_to_lms(0.31271, 0.32902);
    let w = xy_to_lms(x, y);
    let to_lms = mat_mul(&XYZ_TO_LMS, &SRGB_TO_XYZ);
    let scale = [
        [d65[0] / w[0], 0.0, 0.0],
        [0.0, d65[1] / w[1], 0.0],
        [0.0, 0.0, d65[2] / w[2]],
    ];
    mat_mul(&mat_inverse(&to_lms), &mat_mul(&scale, &to_lms))
}

pub fn white_balance(c: Rgb, temperature: f64, tint: f64) -> Rgb {
    mat(&white_balance_matrix(temperature, tint), c)
}

/// `(ACEScc(c) − mid grey) × (1 + k/100) + mid grey`, back to linear.
pub fn contrast(c: Rgb, k: f64) -> Rgb {
    map(c, |v| {
        acescc_to_linear((acescc(v) - ACESCC_MID_GREY) * (1.0 + k * 0.01) + ACESCC_MID_GREY)
    })
}

pub fn color_filter(c: Rgb, filter: Rgb) -> Rgb {
    mul(c, filter)
}

/// The soft-light blend (Pegtop's / Photoshop's piecewise form).
fn soft_light(base: f64, blend: f64) -> f64 {
    if blend < 0.5 {
        2.0 * base * blend + base * base * (1.0 - 2.0 * blend)
    } else {
        base.sqrt() * (2.0 * blend - 1.0) + 2.0 * base * (1.0 - blend)
    }
}

/// Split toning in gamma 2.2: shadows tinted by soft light with a weight falling with
/// luminance, highlights with one rising; `balance` (-100..100) shifts the split.
pub fn split_toning(c: Rgb, shadows: Rgb, highlights: Rgb, balance: f64) -> Rgb {
    let g = map(c, |v| v.max(0.0).powf(1.0 / 2.2));
    let t = (luminance(map(g, |v| v.clamp(0.0, 1.0))) + balance * 0.01).clamp(0.0, 1.0);
    let mut o = [0.0; 3];
    for i in 0..3 {
        let s = 0.5 + (shadows[i] - 0.5) * (1.0 - t);
        let h = 0.5 + (highlights[i] - 0.5) * t;
        o[i] = soft_light(soft_light(g[i], s), h).max(0.0).powf(2.2);
    }
    o
}

pub fn channel_mixer(c: Rgb, rows: &[[f64; 3]; 3]) -> Rgb {
    mat(rows, c)
}

fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Tints weighted by luminance: shadows `1 − smoothstep(s0, s1, l)`, highlights
/// `smoothstep(h0, h1, l)`, midtones the rest.
pub fn shadows_midtones_highlights(c: Rgb, tints: [Rgb; 3], ranges: [f64; 4]) -> Rgb {
    let l = luminance(c);
    let ws = 1.0 - smoothstep(ranges[0], ranges[1], l);
    let wh = smoothstep(ranges[2], ranges[3], l);
    let wm = 1.0 - ws - wh;
    let mut o = [0.0; 3];
    for i in 0..3 {
        o[i] = c[i] * (tints[0][i] * ws + tints[1][i] * wm + tints[2][i] * wh);
    }
    o
}

/// RGB to HSV (hue in [0, 1)), the hexcone model.
pub fn rgb_to_hsv(c: Rgb) -> Rgb {
    let max = c[0].max(c[1]).max(c[2]);
    let min = c[0].min(c[1]).min(c[2]);
    let d = max - min;
    let h = if d <= 0.0 {
        0.0
    } else if max == c[0] {
        ((c[1] - c[2]) / d).rem_euclid(6.0) / 6.0
    } else if max == c[1] {
        ((c[2] - c[0]) / d + 2.0) / 6.0
    } else {
        ((c[0] - c[1]) / d + 4.0) / 6.0
    };
    let s = if max > 0.0 { d / max } else { 0.0 };
    [h, s, max]
}

pub fn hsv_to_rgb(hsv: Rgb) -> Rgb {
    let [h, s, v] = hsv;
    let h6 = h.rem_euclid(1.0) * 6.0;
    let c = v * s;
    let x = c * (1.0 - (h6.rem_euclid(2.0) - 1.0).abs());
    let m = v - c;
    let (r, g, b) = match h6 as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    [r + m, g + m, b + m]
}

/// Rotates the HSV hue by `degrees`.
pub fn hue_shift(c: Rgb, degrees: f64) -> Rgb {
    let mut hsv = rgb_to_hsv(c);
    hsv[0] = (hsv[0] + degrees / 360.0).rem_euclid(1.0);
    hsv_to_rgb(hsv)
}

/// `l + (c − l) × (1 + k/100)`.
pub fn saturation(c: Rgb, k: f64) -> Rgb {
    let l = luminance(c);
    map(c, |v| l + (v - l) * (1.0 + k * 0.01))
}

fn positive(c: Rgb) -> Rgb {
    map(c, |v| v.max(0.0))
}

/// Every grading operation in the LUT's order.
pub fn grade(c: Rgb, g: &GradingSettings) -> Rgb {
    let mut c = post_exposure(c, g.post_exposure as f64);
    c = white_balance(c, g.temperature as f64, g.tint as f64);
    c = contrast(c, g.contrast as f64);
    c = positive(color_filter(c, f3(g.color_filter)));
    let st = &g.split_toning;
    c = split_toning(c, f3(st.shadows), f3(st.highlights), st.balance as f64);
    let m = g.channel_mixer.map(f3);
    c = positive(channel_mixer(c, &m));
    let s = &g.smh;
    c = shadows_midtones_highlights(
        c,
        [f3(s.shadows), f3(s.midtones), f3(s.highlights)],
        [
            s.shadows_start as f64,
            s.shadows_end as f64,
            s.highlights_start as f64,
            s.highlights_end as f64,
        ],
    );
    c = hue_shift(c, g.hue_shift as f64);
    positive(saturation(c, g.saturation as f64))
}

pub fn reinhard(c: Rgb) -> Rgb {
    map(c, |v| v / (1.0 + v))
}

/// Unity's "Neutral": John Hable's filmic curve with Unity's constants, white 5.3.
pub fn neutral(c: Rgb) -> Rgb {
    let (a, b, cc, d, e, f) = (0.2, 0.29, 0.24, 0.272, 0.02, 0.3);
    let curve = |x: f64| (x * (a * x + cc * b) + d * e) / (x * (a * x + b) + d * f) - e / f;
    let white = 1.0 / curve(5.3);
    map(c, |v| curve(v * white) * white)
}

/// Stephen Hill's ACES fit (BakingLab): sRGB to the RRT's AP1-ish space, the rational fit of
/// RRT + ODT, back to sRGB.
pub fn aces(c: Rgb) -> Rgb {
    const INPUT: [[f64; 3]; 3] = [
        [0.59719, 0.35458, 0.04823],
        [0.07600, 0.90834, 0.01566],
        [0.02840, 0.13383, 0.83777],
    ];
    const OUTPUT: [[f64; 3]; 3] = [
        [1.60475, -0.53108, -0.07367],
        [-0.10208, 1.10813, -0.00605],
        [-0.00327, -0.07276, 1.07602],
    ];
    let v = mat(&INPUT, c);
    let fit = map(v, |x| {
        (x * (x + 0.0245786) - 0.000090537) / (x * (0.983729 * x + 0.4329510) + 0.238081)
    });
    map(mat(&OUTPUT, fit), |x| x.clamp(0.0, 1.0))
}

/// AgX: the inset matrix, log2 encoding over [-12.47393, 4.026069] EV, Wrensch's
/// sixth-order fit of the default contrast curve, the outset matrix, the 2.2 display EOTF.
pub fn agx(c: Rgb) -> Rgb {
    const INSET: [[f64; 3]; 3] = [
        [0.842479062253094, 0.0784335999999992, 0.0792237451477643],
        [0.0423282422610123, 0.878468636469772, 0.0791661274605434],
        [0.0423756549057051, 0.0784336, 0.879142973793104],
    ];
    const OUTSET: [[f64; 3]; 3] = [
        [1.19687900512017, -0.0980208811401368, -0.0990297440797205],
        [-0.0528968517574562, 1.15190312990417, -0.0989611768448433],
        [-0.0529716355144438, -0.0980434501171241, 1.15107367264116],
    ];
    let (lo, hi) = (-12.47393, 4.026069);
    let v = mat(&INSET, c);
    let v = map(v, |x| (x.max(1e-10).log2().clamp(lo, hi) - lo) / (hi - lo));
    let v = map(v, |x| {
        let x2 = x * x;
        let x4 = x2 * x2;
        15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x
            - 0.00232
    });
    map(mat(&OUTSET, v), |x| x.max(0.0).powf(2.2))
}

/// Khronos PBR Neutral (the reference implementation's constants).
pub fn khronos_neutral(c: Rgb) -> Rgb {
    let start = 0.8 - 0.04;
    let desaturation = 0.15;
    let x = c[0].min(c[1]).min(c[2]);
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let c = map(c, |v| v - offset);
    let peak = c[0].max(c[1]).max(c[2]);
    if peak < start {
        return c;
    }
    let d = 1.0 - start;
    let new_peak = 1.0 - d * d / (peak + d - start);
    let c = map(c, |v| v * new_peak / peak);
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    map(c, |v| v * (1.0 - g) + new_peak * g)
}

/// The tone curve `t`, then clamped to [0, 1] (display-linear).
pub fn tonemap(c: Rgb, t: ToneMapping) -> Rgb {
    let c = positive(c);
    let o = match t {
        ToneMapping::None => c,
        ToneMapping::Reinhard => reinhard(c),
        ToneMapping::Neutral => neutral(c),
        ToneMapping::Aces => aces(c),
        ToneMapping::Agx => agx(c),
        ToneMapping::KhronosNeutral => khronos_neutral(c),
    };
    map(o, |v| v.clamp(0.0, 1.0))
}

/// The sRGB transfer function (display-linear [0, 1] to encoded [0, 1]): engine-core's, in
/// f32 (ample for 8-bit comparisons).
pub fn srgb_encode(v: f64) -> f64 {
    engine_core::image::linear_to_srgb(v as f32) as f64
}

pub fn srgb_decode(v: f64) -> f64 {
    engine_core::image::srgb_to_linear(v as f32) as f64
}

/// CIE L*a*b* (D65 white) of a display-linear sRGB colour.
pub fn lab(c: Rgb) -> Rgb {
    let xyz = mat(&SRGB_TO_XYZ, c);
    let white = [0.95047, 1.0, 1.08883];
    let f = |t: f64| {
        let e = 216.0 / 24389.0;
        if t > e {
            t.cbrt()
        } else {
            (24389.0 / 27.0 * t + 16.0) / 116.0
        }
    };
    let (fx, fy, fz) = (
        f(xyz[0] / white[0]),
        f(xyz[1] / white[1]),
        f(xyz[2] / white[2]),
    );
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// CIEDE2000 colour difference of two Lab colours (Sharma, Wu & Dalal 2005).
pub fn delta_e2000(a: Rgb, b: Rgb) -> f64 {
    use std::f64::consts::PI;
    let (l1, a1, b1) = (a[0], a[1], a[2]);
    let (l2, a2, b2) = (b[0], b[1], b[2]);
    let c1 = (a1 * a1 + b1 * b1).sqrt();
    let c2 = (a2 * a2 + b2 * b2).sqrt();
    let cm = (c1 + c2) / 2.0;
    let g = 0.5 * (1.0 - (cm.powi(7) / (cm.powi(7) + 25f64.powi(7))).sqrt());
    let (a1p, a2p) = ((1.0 + g) * a1, (1.0 + g) * a2);
    let (c1p, c2p) = ((a1p * a1p + b1 * b1).sqrt(), (a2p * a2p + b2 * b2).sqrt());
    let hue = |b: f64, a: f64| {
        if a == 0.0 && b == 0.0 {
            0.0
        } else {
            b.atan2(a).rem_euclid(2.0 * PI)
        }
    };
    let (h1p, h2p) = (hue(b1, a1p), hue(b2, a2p));
    let dl = l2 - l1;
    let dc = c2p - c1p;
    let dh = if c1p * c2p == 0.0 {
        0.0
    } else {
        let d = h2p - h1p;
        if d.abs() <= PI {
            d
        } else if d > PI {
            d - 2.0 * PI
        } else {
            d + 2.0 * PI
        }
    };
    let dhh = 2.0 * (c1p * c2p).sqrt() * (dh / 2.0).sin();
    let lm = (l1 + l2) / 2.0;
    let cmp = (c1p + c2p) / 2.0;
    let hm = if c1p * c2p == 0.0 {
        h1p + h2p
    } else if (h1p - h2p).abs() <= PI {
        (h1p + h2p) / 2.0
    } else if h1p + h2p < 2.0 * PI {
        (h1p + h2p + 2.0 * PI) / 2.0
    } else {
        (h1p + h2p - 2.0 * PI) / 2.0
    };
    let t = 1.0 - 0.17 * (hm - PI / 6.0).cos()
        + 0.24 * (2.0 * hm).cos()
        + 0.32 * (3.0 * hm + PI / 30.0).cos()
        - 0.20 * (4.0 * hm - 63.0 * PI / 180.0).cos();
    let d_theta = 30.0 * PI / 180.0 * (-((hm * 180.0 / PI - 275.0) / 25.0).powi(2)).exp();
    let rc = 2.0 * (cmp.powi(7) / (cmp.powi(7) + 25f64.powi(7))).sqrt();
    let sl = 1.0 + 0.015 * (lm - 50.0).powi(2) / (20.0 + (lm - 50.0).powi(2)).sqrt();
    let sc = 1.0 + 0.045 * cmp;
    let sh = 1.0 + 0.015 * cmp * t;
    let rt = -(2.0 * d_theta).sin() * rc;
    ((dl / sl).powi(2) + (dc / sc).powi(2) + (dhh / sh).powi(2) + rt * (dc / sc) * (dhh / sh))
        .sqrt()
}

/// ΔE2000 between two 8-bit sRGB colours.
pub fn delta_e_srgb8(a: [u8; 3], b: [u8; 3]) -> f64 {
    let lin = |c: [u8; 3]| c.map(|v| srgb_decode(v as f64 / 255.0));
    delta_e2000(lab(lin(a)), lab(lin(b)))
}

/// The fog's share at a point `distance` metres from a camera at height `eye_y`, the point at
/// height `point_y` (post_fx/fog.rs's formula, in f64 from its definition: the height fog's
/// optical depth integrated numerically here, not from the closed form the shader uses). The
/// pixel is `scene · (1 − share) + colour · share`.
pub fn fog_share(s: &super::settings::FogSettings, distance: f64, eye_y: f64, point_y: f64) -> f64 {
    use super::settings::FogMode;
    let x = (distance - s.start as f64).max(0.0);
    let fd = match s.mode {
        None => 0.0,
        Some(FogMode::Linear) => (x / (s.end as f64 - s.start as f64)).clamp(0.0, 1.0),
        Some(FogMode::Exponential) => 1.0 - (-(s.density as f64) * x).exp(),
        Some(FogMode::ExponentialSquared) => 1.0 - (-((s.density as f64) * x).powi(2)).exp(),
    };
    let optical = s.height.map_or(0.0, |h| {
        // Midpoint rule over 4096 steps along the ray.
        let n = 4096;
        let dt = distance / n as f64;
        (0..n)
            .map(|i| {
                let y = eye_y + (point_y - eye_y) * (i as f64 + 0.5) / n as f64;
                h.density as f64 * (-(h.falloff as f64) * (y - h.base as f64)).exp() * dt
            })
            .sum::<f64>()
    });
    let kept = (1.0 - fd) * (-optical).exp();
    (1.0 - kept).min(s.max_opacity as f64)
}

/// The fog's share at a point seen from `eye` with the settings' fog volumes, by brute force:
/// the ray marched in `steps` midpoint steps, each step fogged when its midpoint is outside
/// every exclude volume and (with include volumes) inside one, the distance fog's length and
/// the height fog's density summed over fogged steps (independent of the shader's exact
/// segment intersection).
pub fn fog_share_along(
    s: &super::settings::FogSettings,
    eye: [f64; 3],
    point: [f64; 3],
    steps: usize,
) -> f64 {
    use super::settings::{FogMode, FogVolumeMode};
    let d = (0..3)
        .map(|k| (point[k] - eye[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    let includes = s.volumes.iter().any(|v| v.mode == FogVolumeMode::Include);
    let dt = d / steps as f64;
    let (mut l, mut optical) = (0.0, 0.0);
    for i in 0..steps {
        let t = (i as f64 + 0.5) * dt;
        let p = [0, 1, 2].map(|k| eye[k] + (point[k] - eye[k]) * t / d.max(1e-300));
        let mut inside_include = false;
        let mut excluded = false;
        for v in s.volumes.iter() {
            if v.contains(p) {
                match v.mode {
                    FogVolumeMode::Exclude => excluded = true,
                    FogVolumeMode::Include => inside_include = true,
                }
            }
        }
        if excluded || (includes && !inside_include) {
            continue;
        }
        if t >= s.start as f64 {
            l += dt;
        }
        if let Some(h) = s.height {
            optical += h.density as f64 * (-(h.falloff as f64) * (p[1] - h.base as f64)).exp() * dt;
        }
    }
    let fd = match s.mode {
        None => 0.0,
        Some(FogMode::Linear) => (l / (s.end as f64 - s.start as f64)).clamp(0.0, 1.0),
        Some(FogMode::Exponential) => 1.0 - (-(s.density as f64) * l).exp(),
        Some(FogMode::ExponentialSquared) => 1.0 - (-((s.density as f64) * l).powi(2)).exp(),
    };
    let kept = (1.0 - fd) * (-optical).exp();
    (1.0 - kept).min(s.max_opacity as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ciede2000_matches_sharmas_published_pairs() {
        // Sharma, Wu & Dalal (2005), table 1: pairs 1, 7, 13, 17, 25.
        let pairs = [
            ([50.0, 2.6772, -79.7751], [50.0, 0.0, -82.7485], 2.0425),
            ([50.0, 0.0, 0.0], [50.0, -1.0, 2.0], 2.3669),
            ([50.0, 2.4900, -0.0010], [50.0, -2.4900, 0.0011], 7.2195),
            ([50.0, 2.5, 0.0], [73.0, 25.0, -18.0], 27.1492),
            (
                [60.2574, -34.0099, 36.2677],
                [60.4626, -34.1751, 39.4387],
                1.2644,
            ),
        ];
        for (a, b, want) in pairs {
            let d = delta_e2000(a, b);
            assert!((d - want).abs() < 1e-4, "{a:?} {b:?}: {d} vs {want}");
        }
    }

    #[test]
    fn neutral_settings_are_identities_and_known_points_hold() {
        let wb = white_balance_matrix(0.0, 0.0);
        for (i, row) in wb.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 2e-4, "{i},{j}: {v}");
            }
        }
        assert!((acescc(0.18) - ACESCC_MID_GREY).abs() < 1e-6);
        for x in [1e-6, 0.001, 0.18, 1.0, 40.0, 1000.0] {
            assert!((acescc_to_linear(acescc(x)) / x - 1.0).abs() < 1e-9, "{x}");
            // Contrast keeps mid grey.
            // (the constant is ACEScc(0.18) to 7 digits).
            assert!((contrast([0.18; 3], 60.0)[0] - 0.18).abs() < 1e-5);
        }
        let c = [0.3, 0.6, 0.9];
        let back = hue_shift(hue_shift(c, 90.0), -90.0);
        assert!(back.iter().zip(c).all(|(a, b)| (a - b).abs() < 1e-12));
        // +120° takes red to green.
        let g = hue_shift([1.0, 0.0, 0.0], 120.0);
        assert!((g[0]).abs() < 1e-12 && (g[1] - 1.0).abs() < 1e-12);
        assert_eq!(saturation(c, -100.0), [luminance(c); 3]);
        let id = grade(c, &GradingSettings::IDENTITY);
        assert!(
            id.iter().zip(c).all(|(a, b)| (a - b).abs() < 1e-3),
            "{id:?}"
        );
        // Soft light with grey 0.5 is the identity.
        assert!((soft_light(0.37, 0.5) - 0.37).abs() < 1e-12);
        // Warmer: red up, blue down.
        let warm = white_balance([0.5; 3], 50.0, 0.0);
        assert!(warm[0] > 0.5 && warm[2] < 0.5, "{warm:?}");
    }

    #[test]
    fn tone_curves_keep_order_and_reach_their_whites() {
        for t in ToneMapping::ALL {
            let mut last = -1.0;
            for i in 0..200 {
                let x = 1e-3 * 1.07f64.powi(i);
                let y = tonemap([x; 3], t)[1];
                assert!(y >= last - 1e-9, "{t:?} not monotonic at {x}");
                assert!((0.0..=1.0).contains(&y));
                last = y;
            }
        }
        assert!((reinhard([1.0; 3])[0] - 0.5).abs() < 1e-12);
        // Unity's Neutral reaches 1 at 5.3 × curve(5.3) = 5.3 × 0.76139 (worked by hand).
        assert!((neutral([4.03537; 3])[0] - 1.0).abs() < 1e-4);
        // Khronos PBR Neutral leaves low values nearly as they are (offset only).
        assert!((khronos_neutral([0.5, 0.3, 0.2])[0] - 0.46).abs() < 1e-9);
        // ACES's RRT + ODT puts scene 18 % grey near 10 % of display white.
        let g = aces([0.18; 3])[0];
        assert!((0.09..0.12).contains(&g), "{g}");
        // AgX maps mid grey to about 0.5 encoded, so ~0.22 display-linear.
        let a = agx([0.18; 3])[0];
        assert!((0.15..0.3).contains(&a), "{a}");
    }
}
