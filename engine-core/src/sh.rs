//! Real spherical harmonics of band ≤ 2 (nine coefficients), the one basis the renderer's
//! ambient light and the baker's light probes share, so baked coefficients mean the same to
//! both. Order (l, m) = (0,0), (1,−1), (1,0), (1,1), (2,−2), (2,−1), (2,0), (2,1), (2,2), with
//! (1,−1) along y, (1,0) along z and (1,1) along x.

use crate::math::Vec3;

/// The real SH basis of band ≤ 2 at unit `n`.
pub fn sh_basis(n: Vec3) -> [f32; 9] {
    let (x, y, z) = (n.x, n.y, n.z);
    [
        0.282_094_8,
        0.488_602_5 * y,
        0.488_602_5 * z,
        0.488_602_5 * x,
        1.092_548_4 * x * y,
        1.092_548_4 * y * z,
        0.315_391_57 * (3.0 * z * z - 1.0),
        1.092_548_4 * x * z,
        0.546_274_2 * (x * x - y * y),
    ]
}

/// The clamped cosine's convolution factors Â_l divided by π, per band (Ramamoorthi & Hanrahan
/// 2001): radiance coefficients times these give irradiance / π.
pub const BAND_FACTOR: [f32; 3] = [1.0, 2.0 / 3.0, 0.25];

/// The band of coefficient `i` (0 for 0, 1 for 1–3, 2 for 4–8).
pub const fn band(i: usize) -> usize {
    match i {
        0 => 0,
        1..=3 => 1,
        _ => 2,
    }
}

/// Radiance coefficients convolved with the clamped cosine and divided by π: evaluated at a
/// normal they give irradiance / π (the renderer's `AmbientSh` convention).
pub fn irradiance_over_pi(radiance: &[Vec3; 9]) -> [Vec3; 9] {
    std::array::from_fn(|i| radiance[i] * BAND_FACTOR[band(i)])
}

/// `Σ c_i Y_i(n)`.
pub fn eval(coefficients: &[Vec3; 9], n: Vec3) -> Vec3 {
    coefficients
        .iter()
        .zip(sh_basis(n))
        .fold(Vec3::ZERO, |s, (c, y)| s + *c * y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A midpoint quadrature of the sphere: (direction, solid angle) on an n × 2n grid in
    /// (θ, φ).
    fn quadrature(n: usize) -> Vec<(Vec3, f64)> {
        let mut out = Vec::with_capacity(2 * n * n);
        let (dt, dp) = (
            std::f64::consts::PI / n as f64,
            std::f64::consts::PI / n as f64,
        );
        for i in 0..n {
            let t = (i as f64 + 0.5) * dt;
            for j in 0..2 * n {
                let p = (j as f64 + 0.5) * dp;
                let d = Vec3::new(
                    (t.sin() * p.cos()) as f32,
                    (t.sin() * p.sin()) as f32,
                    t.cos() as f32,
                );
                out.push((d, t.sin() * dt * dp));
            }
        }
        out
    }

    fn project(f: impl Fn(Vec3) -> f64) -> [f64; 9] {
        let mut c = [0.0; 9];
        for (d, w) in quadrature(400) {
            let v = f(d);
            for (ci, y) in c.iter_mut().zip(sh_basis(d)) {
                *ci += v * y as f64 * w;
            }
        }
        c
    }

    #[test]
    fn known_functions_project_to_their_analytic_coefficients() {
        let pi = std::f64::consts::PI;
        // A constant 1: only (0,0), 2 sqrt(pi).
        let c = project(|_| 1.0);
        assert!((c[0] - 2.0 * pi.sqrt()).abs() < 1e-4, "{c:?}");
        assert!(c[1..].iter().all(|x| x.abs() < 1e-4), "{c:?}");
        // The clamped cosine about +z (Ramamoorthi & Hanrahan): sqrt(pi)/2, sqrt(pi/3) on
        // (1,0), sqrt(5 pi)/8 on (2,0), the rest 0.
        let c = project(|d| d.z.max(0.0) as f64);
        let want = [
            pi.sqrt() / 2.0,
            0.0,
            (pi / 3.0).sqrt(),
            0.0,
            0.0,
            0.0,
            (5.0 * pi).sqrt() / 8.0,
            0.0,
            0.0,
        ];
        for (i, (g, w)) in c.iter().zip(want).enumerate() {
            assert!((g - w).abs() < 1e-4, "coefficient {i}: {g} vs {w}");
        }
        // Convolved and divided by pi, a constant radiance 1 is irradiance / pi = 1 everywhere.
        let ones = [Vec3::ONE * (2.0 * pi.sqrt()) as f32]
            .into_iter()
            .chain([Vec3::ZERO; 8])
            .collect::<Vec<_>>();
        let e = irradiance_over_pi(&ones.try_into().unwrap());
        for (d, _) in quadrature(8) {
            assert!((eval(&e, d) - Vec3::ONE).abs().max_element() < 1e-5);
        }
    }
}
