//! The CPU reference of the Lit shader's lighting (`shaders/lit.wgsl`): the source's Surface /
//! BRDF / GI decomposition with URP's minimal BRDF. The shader and this file are written to
//! the same formulas, line for line; `tests/brdf.rs` renders a sphere and compares its pixels
//! with [`shade`].
//!
//! Units: a directional light's intensity is glTF illuminance (lux); the BRDF below is Unity's
//! "π × BRDF" form (a white Lambert surface returns 1), so the direct term is divided by π.
//! Ambient light is given as radiance (a constant colour, or L2 spherical harmonics of the
//! environment's radiance); the diffuse GI is the cosine-convolved irradiance divided by π.

use engine_core::math::Vec3;

/// URP's minimum reflectivity of dielectrics.
pub const MIN_REFLECTIVITY: f32 = 0.04;

/// What the material and the geometry say about one shaded point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Unit world normal.
    pub normal: Vec3,
    /// Unit direction from the point to the eye.
    pub view: Vec3,
    /// Linear base colour.
    pub color: Vec3,
    pub metallic: f32,
    pub smoothness: f32,
    pub occlusion: f32,
    /// 0..1 strength of the Fresnel rim of the indirect specular (1 for glTF materials).
    pub fresnel_strength: f32,
}

/// The BRDF's parameters derived from the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Brdf {
    pub diffuse: Vec3,
    pub specular: Vec3,
    /// Perceptual roughness squared.
    pub roughness: f32,
    pub perceptual_roughness: f32,
    /// Grazing-angle specular colour of the indirect term.
    pub fresnel: f32,
}

fn saturate(x: f32) -> f32 {
    x.clamp(0.0, 1.0)
}

impl Brdf {
    pub fn new(s: &Surface) -> Brdf {
        let one_minus_reflectivity = (1.0 - MIN_REFLECTIVITY) * (1.0 - s.metallic);
        let perceptual_roughness = 1.0 - s.smoothness;
        Brdf {
            diffuse: s.color * one_minus_reflectivity,
            specular: Vec3::splat(MIN_REFLECTIVITY).lerp(s.color, s.metallic),
            roughness: (perceptual_roughness * perceptual_roughness).max(0.0078125),
            perceptual_roughness,
            fresnel: saturate(s.smoothness + 1.0 - one_minus_reflectivity),
        }
    }
}

/// URP's `DirectBRDFSpecular` (a minimalist CookTorrance, "π × D·V·F" with F folded into the
/// specular colour) for unit `light` pointing from the surface towards the light.
pub fn specular_strength(s: &Surface, b: &Brdf, light: Vec3) -> f32 {
    let h = (light + s.view).normalize_or_zero();
    let nh = saturate(s.normal.dot(h));
    let lh = saturate(light.dot(h));
    let r2 = b.roughness * b.roughness;
    let d = nh * nh * (r2 - 1.0) + 1.00001;
    r2 / (d * d * (lh * lh).max(0.1) * (b.roughness * 4.0 + 2.0))
}

/// The direct BRDF (π × BRDF) for one light direction.
pub fn direct_brdf(s: &Surface, b: &Brdf, light: Vec3) -> Vec3 {
    b.specular * specular_strength(s, b, light) + b.diffuse
}

/// Ambient light: L2 spherical harmonics of the environment's radiance, stored already
/// convolved with the clamped cosine and divided by π, so that [`Self::eval`] is the diffuse GI
/// of a white Lambert surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmbientSh {
    /// RGB coefficients in the order (l,m) = (0,0), (1,-1), (1,0), (1,1), (2,-2), (2,-1),
    /// (2,0), (2,1), (2,2), each multiplied by Â_l / π.
    pub coefficients: [Vec3; 9],
}

// The basis is engine-core's, shared with the light baker's probes.
pub use engine_core::sh::sh_basis;

use engine_core::sh::BAND_FACTOR;

impl AmbientSh {
    /// A constant ambient radiance.
    pub fn constant(c: Vec3) -> AmbientSh {
        let mut coefficients = [Vec3::ZERO; 9];
        // Projection of a constant: c × 4π × Y00; times Â0/π = 1.
        coefficients[0] = c * (4.0 * std::f32::consts::PI * 0.282_094_8);
        AmbientSh { coefficients }
    }

    /// Projects a radiance function given as `samples` (unit direction, radiance) that cover
    /// the sphere uniformly (each sample stands for 4π / n steradians).
    pub fn project(samples: &[(Vec3, Vec3)]) -> AmbientSh {
        let mut coefficients = [Vec3::ZERO; 9];
        if samples.is_empty() {
            return AmbientSh { coefficients };
        }
        let w = 4.0 * std::f32::consts::PI / samples.len() as f32;
        for (dir, radiance) in samples {
            for (i, y) in sh_basis(dir.normalize_or_zero()).iter().enumerate() {
                coefficients[i] += *radiance * (*y * w);
            }
        }
        for (i, c) in coefficients.iter_mut().enumerate() {
            let band = match i {
                0 => 0,
                1..=3 => 1,
                _ => 2,
            };
            *c *= BAND_FACTOR[band];
        }
        AmbientSh { coefficients }
    }

    /// Irradiance / π at unit normal `n` (never negative).
    pub fn eval(&self, n: Vec3) -> Vec3 {
        let basis = sh_basis(n);
        let mut sum = Vec3::ZERO;
        for (c, y) in self.coefficients.iter().zip(basis) {
            sum += *c * y;
        }
        sum.max(Vec3::ZERO)
    }
}

/// One directional light: `direction` is where its light travels (glTF's -Z of the node),
/// `color` linear RGB, `intensity` in lux.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectionalLight {
    pub direction: Vec3,
    pub color: Vec3,
    pub intensity: f32,
}

impl DirectionalLight {
    /// The default light of a scene without lights (issue "Vulkan render foundation").
    pub fn default_sun() -> DirectionalLight {
        DirectionalLight {
            direction: Vec3::new(-0.3, -1.0, -0.5).normalize(),
            color: Vec3::ONE,
            intensity: 3.0,
        }
    }

    /// The unit vector towards the light (zero for a degenerate direction: no direct light).
    pub fn to_light(&self) -> Vec3 {
        -self.direction.normalize_or_zero()
    }

    /// Colour × intensity / π: what the shader multiplies the π × BRDF by.
    pub fn radiance_scale(&self) -> Vec3 {
        let i = if self.intensity.is_finite() {
            self.intensity.max(0.0)
        } else {
            0.0
        };
        self.color.max(Vec3::ZERO) * (i / std::f32::consts::PI)
    }
}

/// The indirect (GI) term: diffuse from the ambient SH at the normal, specular from the
/// ambient SH in the reflected direction (no reflection probes yet), URP's Fresnel and
/// roughness attenuation, times occlusion.
pub fn indirect(s: &Surface, b: &Brdf, ambient: &AmbientSh) -> Vec3 {
    let gi_diffuse = ambient.eval(s.normal);
    let reflect = (-s.view) - 2.0 * (-s.view).dot(s.normal) * s.normal;
    let gi_specular = ambient.eval(reflect);
    let f = 1.0 - saturate(s.normal.dot(s.view));
    let fresnel = s.fresnel_strength * f * f * f * f;
    let reflection = gi_specular * b.specular.lerp(Vec3::splat(b.fresnel), fresnel)
        / (b.roughness * b.roughness + 1.0);
    (gi_diffuse * b.diffuse + reflection) * s.occlusion
}

/// The Lit shader's colour for `s` under `light` and `ambient`, plus `emission`.
pub fn shade(s: &Surface, light: &DirectionalLight, ambient: &AmbientSh, emission: Vec3) -> Vec3 {
    let b = Brdf::new(s);
    let l = light.to_light();
    let incoming = saturate(s.normal.dot(l)) * light.radiance_scale();
    indirect(s, &b, ambient) + direct_brdf(s, &b, l) * incoming + emission
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    fn surface(color: Vec3, metallic: f32, smoothness: f32) -> Surface {
        Surface {
            normal: Vec3::Z,
            view: Vec3::Z,
            color,
            metallic,
            smoothness,
            occlusion: 1.0,
            fresnel_strength: 1.0,
        }
    }

    /// Uniform directions on the sphere (Fibonacci lattice).
    fn sphere(n: usize) -> Vec<Vec3> {
        let golden = PI * (3.0 - 5f32.sqrt());
        (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
                let r = (1.0 - z * z).sqrt();
                let a = golden * i as f32;
                Vec3::new(r * a.cos(), r * a.sin(), z)
            })
            .collect()
    }

    #[test]
    fn rough_dielectric_is_lambert_times_one_minus_reflectivity() {
        // Perceptual roughness 1: the specular lobe is flat; at normal incidence with the
        // light along the normal nh = lh = 1, d = r2 + 1e-5, strength = 1/((1+1e-5)² · 6).
        let s = surface(Vec3::new(0.8, 0.4, 0.2), 0.0, 0.0);
        let b = Brdf::new(&s);
        assert!((b.diffuse - s.color * 0.96).length() < 1e-6);
        let strength = specular_strength(&s, &b, Vec3::Z);
        assert!((strength - 1.0 / 6.0).abs() < 1e-4, "{strength}");
        let light = DirectionalLight {
            direction: -Vec3::Z,
            color: Vec3::ONE,
            intensity: PI,
        };
        let c = shade(&s, &light, &AmbientSh::constant(Vec3::ZERO), Vec3::ZERO);
        let want = s.color * 0.96 + Vec3::splat(0.04 / 6.0);
        assert!((c - want).length() < 1e-4, "{c} vs {want}");
    }

    #[test]
    fn metals_have_no_diffuse_and_tinted_specular() {
        let s = surface(Vec3::new(1.0, 0.5, 0.25), 1.0, 0.5);
        let b = Brdf::new(&s);
        assert_eq!(b.diffuse, Vec3::ZERO);
        assert!((b.roughness - 0.25).abs() < 1e-7);
        assert_eq!(b.fresnel, 1.0);
        assert!((b.specular - s.color).abs().max_element() < 1e-6);
    }

    #[test]
    fn smooth_surfaces_peak_at_the_mirror_direction() {
        let s = surface(Vec3::ONE, 0.0, 0.9);
        let b = Brdf::new(&s);
        let peak = specular_strength(&s, &b, Vec3::Z);
        let off = specular_strength(&s, &b, Vec3::new(0.3, 0.0, 1.0).normalize());
        // Analytic peak: r2 / ((r2 - 1 + 1.00001)² · 1 · (4r + 2)), r = 0.01.
        let r = 0.01f32;
        let want = r * r / ((r * r + 1e-5).powi(2) * (4.0 * r + 2.0));
        assert!((peak - want).abs() / want < 1e-3, "{peak} vs {want}");
        assert!(off < peak * 1e-3, "{off} vs {peak}");
    }

    #[test]
    fn constant_ambient_sh_is_the_constant() {
        let sh = AmbientSh::constant(Vec3::new(0.1, 0.2, 0.3));
        for n in sphere(50) {
            assert!((sh.eval(n) - Vec3::new(0.1, 0.2, 0.3)).length() < 1e-6);
        }
    }

    #[test]
    fn sh_irradiance_matches_brute_force_for_a_linear_sky() {
        // Radiance 1 + 0.5 z is band-limited to l <= 1, so L2 SH is exact: irradiance/π at n
        // is 1 + 0.5 · (2/3) · n.z. Compare projection + eval against that and against a
        // brute-force cosine integral.
        let dirs = sphere(20_000);
        let samples: Vec<_> = dirs
            .iter()
            .map(|d| (*d, Vec3::splat(1.0 + 0.5 * d.z)))
            .collect();
        let sh = AmbientSh::project(&samples);
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(1.0, 2.0, 3.0).normalize(),
        ] {
            let analytic = 1.0 + 0.5 * (2.0 / 3.0) * n.z;
            let brute: f32 = samples
                .iter()
                .map(|(d, l)| l.x * n.dot(*d).max(0.0))
                .sum::<f32>()
                * (4.0 * PI / samples.len() as f32)
                / PI;
            let got = sh.eval(n).x;
            assert!((got - analytic).abs() < 2e-3, "{n}: {got} vs {analytic}");
            assert!((brute - analytic).abs() < 2e-3, "{n}: brute {brute}");
        }
    }

    #[test]
    fn degenerate_inputs_stay_finite() {
        let mut s = surface(Vec3::ONE, 0.0, 1.0);
        // Light exactly opposite the view: h is zero.
        s.view = -Vec3::Z;
        let b = Brdf::new(&s);
        assert!(specular_strength(&s, &b, Vec3::Z).is_finite());
        let light = DirectionalLight {
            direction: Vec3::ZERO,
            color: Vec3::ONE,
            intensity: f32::NAN,
        };
        assert_eq!(light.radiance_scale(), Vec3::ZERO);
        let c = shade(&s, &light, &AmbientSh::constant(Vec3::ONE), Vec3::ZERO);
        assert!(c.is_finite(), "{c}");
    }
}
