//! Light probes against analytic coefficients (the white furnace's constant radiance, an open
//! sky's upper hemisphere), and the probe grid's trilinear lookup: weights that sum to one,
//! linear fields reproduced exactly, continuity along a path, and the same bake on any number
//! of threads.

mod common;

use common::{furnace, quad};
use engine_bake::{BakeScene, GridSpec, Pcg32, Probe, ProbeGrid, Surface, TraceSettings};
use engine_core::math::{UVec3, Vec3};

#[test]
fn a_constant_environment_projects_to_the_first_coefficient_only() {
    // The furnace: radiance E / (1 - a) from every direction, so c0 = 2 sqrt(pi) L and the
    // rest 0, each within 4 standard errors.
    let e = Vec3::new(1.0, 0.5, 0.25);
    let scene = furnace(0.5, e);
    let l = e / 0.5;
    let p = scene.probe(
        Vec3::new(0.1, -0.2, 0.3),
        8_000,
        1,
        0,
        &TraceSettings::default(),
    );
    let want: [Vec3; 9] = std::array::from_fn(|i| {
        if i == 0 {
            l * 2.0 * std::f32::consts::PI.sqrt()
        } else {
            Vec3::ZERO
        }
    });
    check(&p, &want, 0.0);
}

#[test]
fn an_open_sky_over_a_black_floor_projects_to_the_upper_hemisphere() {
    // Radiance S for y > 0, 0 below (a black floor 1 cm under the probe, 200 m wide): c0 =
    // sqrt(pi) S, c(1,-1) (the y one) = 0.4886 pi S, every other coefficient 0 (each integrates
    // an odd function, or x^2 - y^2 and 3 z^2 - 1, to 0 over the hemisphere).
    let mut t = Vec::new();
    quad(&mut t, Vec3::ZERO, Vec3::X * 100.0, Vec3::Z * 100.0);
    let sky = Vec3::new(0.2, 0.4, 0.8);
    let scene = BakeScene::new(
        t,
        vec![
            Surface {
                albedo: Vec3::ZERO,
                emission: Vec3::ZERO
            };
            2
        ],
        sky,
    )
    .unwrap();
    let p = scene.probe(
        Vec3::new(0.0, 0.01, 0.0),
        8_000,
        2,
        0,
        &TraceSettings::default(),
    );
    let pi = std::f32::consts::PI;
    let mut want = [Vec3::ZERO; 9];
    want[0] = sky * pi.sqrt();
    want[1] = sky * 0.488_602_5 * pi;
    // The floor's edge: from 1 cm above a 100 m half-width floor, the sky shows below the
    // horizon only within 1e-4 rad of it (negligible against the noise).
    check(&p, &want, 0.0);
}

/// Every coefficient and channel within 4 standard errors (+ `slack`) of `want`.
fn check(p: &Probe, want: &[Vec3; 9], slack: f32) {
    for (i, (w3, (g3, se3))) in want
        .iter()
        .zip(p.radiance.iter().zip(&p.standard_error))
        .enumerate()
    {
        for c in 0..3 {
            let (g, w, se) = (g3[c], w3[c], se3[c]);
            assert!(
                (g - w).abs() <= 4.0 * se + slack + 1e-6,
                "coefficient {i} channel {c}: {g} vs {w} (se {se})"
            );
        }
    }
}

/// A grid whose probes hold, in every coefficient, an affine function of their position.
fn linear_grid() -> (ProbeGrid, impl Fn(Vec3) -> Vec3) {
    let f = |p: Vec3| {
        Vec3::new(
            1.0 + 2.0 * p.x - p.y + 0.5 * p.z,
            3.0 - p.z,
            0.25 * p.x + p.y,
        )
    };
    let (origin, spacing, counts) = (
        Vec3::new(-1.0, 0.0, 2.0),
        Vec3::new(0.5, 1.0, 2.0),
        UVec3::new(4, 3, 2),
    );
    let mut probes = Vec::new();
    for z in 0..counts.z {
        for y in 0..counts.y {
            for x in 0..counts.x {
                let at = origin + spacing * Vec3::new(x as f32, y as f32, z as f32);
                probes.push(Probe {
                    back_faces: 0.0,
                    radiance: [f(at); 9],
                    standard_error: [Vec3::ZERO; 9],
                });
            }
        }
    }
    (
        ProbeGrid {
            origin,
            spacing,
            counts,
            probes,
        },
        f,
    )
}

#[test]
fn trilinear_weights_sum_to_one_and_reproduce_linear_fields() {
    let (grid, f) = linear_grid();
    let mut rng = Pcg32::new(5, 5);
    let hi = grid.origin + grid.spacing * (grid.counts - UVec3::ONE).as_vec3();
    for _ in 0..2_000 {
        // Points inside the grid and up to 1 m outside it.
        let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
        let p = grid.origin - Vec3::ONE + (hi - grid.origin + 2.0 * Vec3::ONE) * u;
        let w = grid.weights(p);
        let sum: f32 = w.iter().map(|x| x.1).sum();
        assert!(
            (sum - 1.0).abs() < 1e-5 && w.iter().all(|x| x.1 >= 0.0),
            "{p}: {w:?}"
        );
        // Inside, the affine field exactly; outside, the field at the clamped point.
        let clamped = p.clamp(grid.origin, hi);
        let got = grid.sample(p);
        for c in got {
            assert!(
                (c - f(clamped)).abs().max_element() < 1e-4,
                "{p}: {c} vs {}",
                f(clamped)
            );
        }
    }
    // At a probe, that probe alone.
    let w = grid.weights(grid.origin + grid.spacing * Vec3::new(2.0, 1.0, 1.0));
    let top = w
        .iter()
        .copied()
        .fold((0, 0.0f32), |a, b| if b.1 > a.1 { b } else { a });
    assert_eq!(top, (2 + 4 * (1 + 3), 1.0));
    // NaN: a defined answer (the first probe), not a panic.
    assert_eq!(grid.weights(Vec3::NAN)[0], (0, 1.0));
}

#[test]
fn the_blend_is_continuous_along_a_path() {
    // A grid of unrelated values (a random field): moving 1 mm changes the blend by at most
    // the largest difference between neighbours times 1 mm / spacing (no jump at cell faces).
    let (mut grid, _) = linear_grid();
    let mut rng = Pcg32::new(9, 1);
    for p in &mut grid.probes {
        p.radiance = [Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 10.0; 9];
    }
    let step = 0.001f32;
    let lipschitz = 10.0 * 3.0 / grid.spacing.min_element();
    let (a, b) = (Vec3::new(-1.2, -0.3, 1.7), Vec3::new(1.3, 2.4, 4.4));
    let n = ((b - a).length() / step) as usize;
    let mut last = grid.sample(a)[0];
    let mut worst = 0.0f32;
    for k in 1..=n {
        let p = a + (b - a) * (k as f32 / n as f32);
        let v = grid.sample(p)[0];
        worst = worst.max((v - last).abs().max_element());
        last = v;
    }
    assert!(worst <= lipschitz * step * 1.5, "a jump of {worst}");
}

#[test]
fn a_grid_bakes_the_same_on_any_number_of_threads() {
    let scene = furnace(0.6, Vec3::ONE);
    let s = TraceSettings::default();
    let bake = |threads| {
        let spec = GridSpec {
            origin: Vec3::splat(-0.5),
            spacing: Vec3::splat(0.5),
            counts: UVec3::new(3, 2, 2),
        };
        ProbeGrid::bake(&scene, spec, 64, 7, threads, &s).unwrap()
    };
    let one = bake(1);
    assert_eq!(one.probes.len(), 12);
    assert_eq!(one, bake(3));
    // Bad grids are refused.
    for (origin, spacing, counts) in [
        (Vec3::ZERO, Vec3::ZERO, UVec3::ONE),
        (Vec3::ZERO, Vec3::ONE, UVec3::new(0, 1, 1)),
        (Vec3::NAN, Vec3::ONE, UVec3::ONE),
    ] {
        let spec = GridSpec {
            origin,
            spacing,
            counts,
        };
        assert!(ProbeGrid::bake(&scene, spec, 8, 1, 1, &s).is_none());
    }
}
