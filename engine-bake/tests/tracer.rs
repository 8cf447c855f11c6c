//! The path tracer against analytic answers: the white furnace (a closed box of albedo a that
//! emits E everywhere holds radiance E / (1 − a) in every direction), an open sky (irradiance
//! π S on any surface that sees only the sky), the error falling like 1/√samples, bit-exact
//! determinism, and bad input refused with typed errors.

mod common;

use common::furnace;
use engine_bake::{BakeError, BakeScene, Surface, TraceSettings};
use engine_core::math::Vec3;

const E: Vec3 = Vec3::new(1.0, 0.5, 0.25);

#[test]
fn the_white_furnace_holds_e_over_one_minus_albedo() {
    let settings = TraceSettings::default();
    // Albedo 0: every path ends at its first hit, so the estimate is E exactly.
    let black = furnace(0.0, E);
    let e = black.radiance(Vec3::new(0.2, -0.3, 0.1), Vec3::X, 64, 1, &settings);
    assert_eq!(e.mean, E);
    assert_eq!(e.standard_error, Vec3::ZERO);
    // Albedo 0.5 and 0.8, from points and directions across the box: within 4 standard errors
    // of E / (1 - a), and the standard error itself under 1 % of it at 20,000 samples.
    for a in [0.5f32, 0.8] {
        let scene = furnace(a, E);
        let exact = E / (1.0 - a);
        for (k, (o, d)) in [
            (Vec3::ZERO, Vec3::X),
            (Vec3::new(0.9, 0.9, -0.9), Vec3::new(-1.0, 0.2, 0.4)),
            (Vec3::new(-0.5, 0.1, 0.7), Vec3::NEG_Y),
        ]
        .into_iter()
        .enumerate()
        {
            let est = scene.radiance(o, d, 20_000, k as u64, &settings);
            for c in 0..3 {
                let (m, se, x) = (est.mean[c], est.standard_error[c], exact[c]);
                assert!(se / x < 0.01, "a {a}: standard error {se} of {x}");
                assert!(
                    (m - x).abs() < 4.0 * se,
                    "a {a} from {o}: {m} vs {x} (se {se})"
                );
            }
        }
    }
    // Albedo 1 (an infinite answer): Russian roulette still ends every path.
    let white = furnace(1.0, E);
    let est = white.radiance(Vec3::ZERO, Vec3::Y, 2_000, 3, &settings);
    assert!(
        est.mean.is_finite() && est.mean.x > 10.0 * E.x,
        "{:?}",
        est.mean
    );
}

#[test]
fn a_surface_under_an_open_sky_receives_pi_times_its_radiance() {
    // A floor facing up and the sky S: every ray from a point above it escapes.
    let floor = vec![
        [
            Vec3::new(-5.0, 0.0, -5.0),
            Vec3::new(5.0, 0.0, 5.0),
            Vec3::new(5.0, 0.0, -5.0),
        ],
        [
            Vec3::new(-5.0, 0.0, -5.0),
            Vec3::new(-5.0, 0.0, 5.0),
            Vec3::new(5.0, 0.0, 5.0),
        ],
    ];
    let sky = Vec3::new(0.2, 0.4, 0.9);
    let scene = BakeScene::new(
        floor,
        vec![
            Surface {
                albedo: Vec3::splat(0.5),
                emission: Vec3::ZERO,
            };
            2
        ],
        sky,
    )
    .unwrap();
    let e = scene.irradiance(Vec3::ZERO, Vec3::Y, 256, 1, 0, &TraceSettings::default());
    assert!(
        (e.mean - sky * std::f32::consts::PI).abs().max_element() < 1e-5,
        "{:?}",
        e.mean
    );
    // Facing down, the point sees only the floor (albedo 0.5) lit by the sky from above: the
    // floor's radiance is 0.5 × π S / π = S / 2, so the irradiance is π S / 2, within 4 se.
    let below = scene.irradiance(
        Vec3::Y * 0.5,
        Vec3::NEG_Y,
        20_000,
        2,
        0,
        &TraceSettings::default(),
    );
    for c in 0..3 {
        let x = sky[c] * std::f32::consts::PI * 0.5;
        let (m, se) = (below.mean[c], below.standard_error[c]);
        // The floor is 10 m wide, the point 0.5 m above: past the floor's edge (grazing
        // directions, under 1 % of the cosine-weighted ones) it sees the sky, S instead of
        // S / 2: at most 1 % more.
        assert!(
            m >= x - 4.0 * se && m <= x * 1.01 + 4.0 * se,
            "{m} vs {x} (se {se})"
        );
    }
    // An empty scene is all sky.
    let empty = BakeScene::new(Vec::new(), Vec::new(), sky).unwrap();
    let e = empty.radiance(Vec3::ZERO, Vec3::Z, 8, 1, &TraceSettings::default());
    assert_eq!(e.mean, sky);
}

#[test]
fn the_error_falls_like_one_over_root_samples() {
    // RMS error of the furnace estimate (a = 0.7) over 80 seeds at 16, 256 and 4096 samples:
    // the slope of log error against log samples is -1/2 within 0.1 (with 80 seeds each RMS
    // is known to about 8 %, so the fitted slope to about 0.02).
    let scene = furnace(0.7, E);
    let exact = E.x / 0.3;
    let counts = [16u32, 256, 4096];
    let mut points = Vec::new();
    for &n in &counts {
        let mut sq = 0.0f64;
        for seed in 0..80u64 {
            let m = scene
                .radiance(
                    Vec3::ZERO,
                    Vec3::Z,
                    n,
                    seed * 1000 + n as u64,
                    &TraceSettings::default(),
                )
                .mean
                .x;
            sq += ((m - exact) as f64).powi(2);
        }
        let rms = (sq / 80.0).sqrt();
        points.push(((n as f64).ln(), rms.ln()));
    }
    let k = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / k, sy / k);
    let slope = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / points.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    println!("slope {slope}: {points:?}");
    assert!((slope + 0.5).abs() < 0.1, "slope {slope}: {points:?}");
}

#[test]
fn the_same_seed_gives_the_same_bits_whatever_the_thread_count() {
    let scene = furnace(0.6, E);
    let points: Vec<(Vec3, Vec3)> = (0..9)
        .map(|k| {
            let t = k as f32 / 9.0;
            (Vec3::new(t - 0.5, 0.2, -0.3), Vec3::new(t, 1.0 - t, 0.3))
        })
        .collect();
    let s = TraceSettings::default();
    let one = scene.irradiance_many(&points, 300, 11, 1, &s);
    let three = scene.irradiance_many(&points, 300, 11, 3, &s);
    assert_eq!(one, three);
    let again = scene.irradiance_many(&points, 300, 11, 2, &s);
    assert_eq!(one, again);
    let other = scene.irradiance_many(&points, 300, 12, 2, &s);
    assert_ne!(one, other);
    assert!(one.iter().all(|e| e.rays >= 300));
}

#[test]
fn bad_input_is_a_typed_error() {
    let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let ok = Surface {
        albedo: Vec3::splat(0.5),
        emission: Vec3::ZERO,
    };
    let err = |t: Vec<[Vec3; 3]>, s: Vec<Surface>, sky: Vec3| {
        BakeScene::new(t, s, sky).err().expect("refused")
    };
    assert_eq!(
        err(vec![tri], vec![], Vec3::ZERO),
        BakeError::SurfaceCount {
            triangles: 1,
            surfaces: 0
        }
    );
    assert_eq!(
        err(
            vec![tri, [Vec3::NAN, Vec3::X, Vec3::Y]],
            vec![ok; 2],
            Vec3::ZERO
        ),
        BakeError::NonFiniteTriangle { index: 1 }
    );
    let bright = Surface {
        albedo: Vec3::new(0.5, 1.2, 0.5),
        ..ok
    };
    assert!(matches!(
        err(vec![tri], vec![bright], Vec3::ZERO),
        BakeError::Albedo { index: 0, .. }
    ));
    let dark = Surface {
        emission: Vec3::new(-1.0, 0.0, 0.0),
        ..ok
    };
    assert!(err(vec![tri], vec![dark], Vec3::ZERO)
        .to_string()
        .starts_with("triangle 0: emission"));
    assert!(matches!(
        err(vec![tri], vec![ok], Vec3::splat(f32::NAN)),
        BakeError::Sky(_)
    ));
    // A zero direction or normal: nothing traced, a zero estimate.
    let scene = furnace(0.5, E);
    let s = TraceSettings::default();
    assert_eq!(
        scene.radiance(Vec3::ZERO, Vec3::ZERO, 10, 1, &s).mean,
        Vec3::ZERO
    );
    assert_eq!(
        scene.irradiance(Vec3::ZERO, Vec3::ZERO, 10, 1, 0, &s).rays,
        0
    );
}
