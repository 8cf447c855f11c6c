//! The CPU BRDF (`lighting/brdf.rs`) is a line-for-line twin of `shaders/lit.wgsl`, and the
//! GPU tests compare the two: an error they share would pass them all. Here the direct
//! specular and the ambient specular are rebuilt from their published definitions, in f64,
//! independently of both:
//!
//! - the GGX normal distribution of Walter et al. (2007), `D(h) = α² / (π ((n·h)²(α² − 1) + 1)²)`,
//!   whose normalisation `∫ D(h) (n·h) dω_h = 1` is checked by numerical integration first;
//! - URP's "minimalist CookTorrance" visibility-Fresnel term `1 / (4 max(0.1, (l·h)²) (α + ½))`
//!   (Unity's BRDF.hlsl), so that the specular strength is `π · D · V·F`;
//! - URP's environment specular: `lerp(F0, grazing, (1 − n·v)⁴) / (α² + 1)` with
//!   `grazing = saturate(smoothness + reflectivity)`.
//!
//! Checked against planted bugs in brdf.rs: the perceptual roughness used where the roughness
//! belongs, `d` not squared, and the Fresnel power 5 instead of 4 each fail here.

use std::f64::consts::PI;

use engine_core::math::Vec3;
use engine_render::brdf::{indirect, specular_strength, AmbientSh, Brdf, Surface};

fn ggx(alpha: f64, nh: f64) -> f64 {
    let a2 = alpha * alpha;
    let d = nh * nh * (a2 - 1.0) + 1.0;
    a2 / (PI * d * d)
}

#[test]
fn the_reference_ggx_distribution_is_normalised() {
    for alpha in [0.1, 0.3, 0.6, 1.0] {
        // ∫ D(θ) cos θ sin θ dθ dφ over the hemisphere, midpoint rule in θ.
        let n = 200_000;
        let mut sum = 0.0;
        for i in 0..n {
            let t = (i as f64 + 0.5) / n as f64 * PI / 2.0;
            sum += ggx(alpha, t.cos()) * t.cos() * t.sin();
        }
        let integral = sum * (PI / 2.0 / n as f64) * 2.0 * PI;
        assert!((integral - 1.0).abs() < 1e-3, "α {alpha}: {integral}");
    }
}

fn surface(normal: Vec3, view: Vec3, smoothness: f32, metallic: f32) -> Surface {
    Surface {
        normal,
        view,
        color: Vec3::new(0.9, 0.6, 0.3),
        metallic,
        smoothness,
        occlusion: 1.0,
        fresnel_strength: 1.0,
    }
}

/// Directions spread over the upper hemisphere around +Z.
fn hemisphere(n: usize) -> Vec<Vec3> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..n)
        .map(|i| {
            let z = 0.05 + 0.95 * (i as f32 + 0.5) / n as f32;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f32;
            Vec3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

#[test]
fn direct_specular_equals_pi_d_times_urp_visibility() {
    let dirs = hemisphere(400);
    let mut worst = 0.0f64;
    for smoothness in [0.1f32, 0.4, 0.7, 0.9] {
        for (k, view) in dirs.iter().step_by(7).enumerate() {
            let s = surface(Vec3::Z, *view, smoothness, 0.0);
            let b = Brdf::new(&s);
            // The roughness URP uses: α = (1 − smoothness)², at least 2⁻⁷.
            let alpha = ((1.0 - smoothness as f64).powi(2)).max(0.0078125);
            for light in dirs.iter().skip(k % 5).step_by(11) {
                let h = (*light + *view).normalize();
                let (nh, lh) = (h.z as f64, light.dot(h) as f64);
                let want = PI * ggx(alpha, nh) / (4.0 * (lh * lh).max(0.1) * (alpha + 0.5));
                let got = specular_strength(&s, &b, *light) as f64;
                // URP adds 1e-5 to d: relative 2·1e-5/d, at most ~2e-5/α² where d ≈ α².
                let tol = 1e-4 + 2.5e-5 / (alpha * alpha);
                let err = (got - want).abs() / want;
                worst = worst.max(err);
                assert!(
                    err < tol,
                    "smoothness {smoothness} view {view} light {light}: {got} vs {want}"
                );
            }
        }
    }
    println!("worst relative error of the direct specular: {worst:.2e}");
}

#[test]
fn ambient_specular_matches_urp_environment_brdf() {
    // A constant environment of radiance c: the SH evaluates to c in every direction, so the
    // indirect term is (c·diffuse + c·specular_env)·occlusion.
    let c = 0.7f64;
    let ambient = AmbientSh::constant(Vec3::splat(c as f32));
    for smoothness in [0.0f32, 0.3, 0.8, 1.0] {
        for metallic in [0.0f32, 0.5, 1.0] {
            for view in hemisphere(50) {
                let mut s = surface(Vec3::Z, view, smoothness, metallic);
                s.occlusion = 0.8;
                let b = Brdf::new(&s);
                let got = indirect(&s, &b, &ambient);
                let one_minus_reflectivity = 0.96 * (1.0 - metallic as f64);
                let grazing = (smoothness as f64 + 1.0 - one_minus_reflectivity).clamp(0.0, 1.0);
                let alpha = ((1.0 - smoothness as f64).powi(2)).max(0.0078125);
                let fresnel = (1.0 - view.z as f64).powi(4);
                for ch in 0..3 {
                    let albedo = s.color[ch] as f64;
                    let f0 = 0.04 + (albedo - 0.04) * metallic as f64;
                    let spec = (f0 + (grazing - f0) * fresnel) / (alpha * alpha + 1.0);
                    let diffuse = albedo * one_minus_reflectivity;
                    let want = (c * diffuse + c * spec) * 0.8;
                    assert!(
                        (got[ch] as f64 - want).abs() < 2e-5,
                        "smoothness {smoothness} metallic {metallic} view {view}: {} vs {want}",
                        got[ch]
                    );
                }
            }
        }
    }
}
