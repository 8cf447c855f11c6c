//! Next-event estimation of emissive triangles: a 1 m square emitter of radiance L 1 m above
//! a point gives the irradiance π L F of the parallel-square view factor (written here from
//! the closed form), with and without emitter sampling (both unbiased), and emitter sampling
//! cuts the standard error several times at the same paths; an occluded emitter gives nothing;
//! the white furnace (every triangle an emitter) still holds E / (1 − a).

#[path = "common/mod.rs"]
mod common;

use common::{cuboid, quad};
use engine_bake::{BakeScene, Surface, TraceSettings};
use engine_core::math::Vec3;

const L: f32 = 10.0;

/// A black 20 m floor, the emitter (1 m square, facing down, 1 m up) and optionally a black
/// board between them at 0.5 m.
fn scene(board: bool) -> BakeScene {
    let mut t = Vec::new();
    quad(&mut t, Vec3::ZERO, Vec3::X * 10.0, Vec3::NEG_Z * 10.0);
    let floor = t.len();
    quad(&mut t, Vec3::Y, Vec3::Z * 0.5, Vec3::X * 0.5);
    let emitter = t.len();
    if board {
        quad(&mut t, Vec3::Y * 0.5, Vec3::X, Vec3::NEG_Z);
    }
    let black = Surface {
        albedo: Vec3::ZERO,
        emission: Vec3::ZERO,
    };
    let glow = Surface {
        albedo: Vec3::ZERO,
        emission: Vec3::splat(L),
    };
    let surfaces = (0..t.len())
        .map(|i| {
            if i >= floor && i < emitter {
                glow
            } else {
                black
            }
        })
        .collect();
    BakeScene::new(t, surfaces, Vec3::ZERO).unwrap()
}

/// π L × the view factor from a point to a parallel a × b rectangle with a corner above it
/// at height h, summed over the four quarters of the centred square (closed form, e.g.
/// Howell's catalogue, configuration B-3).
fn exact() -> f64 {
    let quarter = |a: f64, b: f64, h: f64| {
        let (x, y) = (a / h, b / h);
        let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
        (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * std::f64::consts::PI)
    };
    std::f64::consts::PI * L as f64 * 4.0 * quarter(0.5, 0.5, 1.0)
}

#[test]
fn a_square_emitter_gives_the_view_factor_irradiance_and_sampling_it_cuts_the_noise() {
    let s = scene(false);
    let on = TraceSettings::default();
    let off = TraceSettings {
        emitter_sampling: false,
        ..Default::default()
    };
    let want = exact();
    let (a, b) = (
        s.irradiance(Vec3::ZERO, Vec3::Y, 4096, 3, 0, &on),
        s.irradiance(Vec3::ZERO, Vec3::Y, 4096, 3, 0, &off),
    );
    for (name, e) in [("sampled", a), ("hit only", b)] {
        let got = e.mean.x as f64;
        let se = e.standard_error.x as f64;
        assert!(
            (got - want).abs() < 4.0 * se + 1e-4,
            "{name}: {got} against {want} (se {se})"
        );
    }
    eprintln!("exact {want}: sampled {:?}, hit only {:?}", a, b);
    // The emitter covers a small solid angle: hitting it is rare, sampling it is not.
    assert!(
        a.standard_error.x * 5.0 < b.standard_error.x,
        "{} against {}",
        a.standard_error.x,
        b.standard_error.x
    );
    // An occluder between: nothing reaches the point either way.
    let blocked = scene(true);
    for settings in [on, off] {
        let e = blocked.irradiance(Vec3::ZERO, Vec3::Y, 512, 3, 0, &settings);
        assert_eq!(e.mean, Vec3::ZERO, "{settings:?}");
    }
}

#[test]
fn the_furnace_holds_with_every_triangle_an_emitter() {
    // A closed 2 m box of albedo a emitting E: irradiance π E / (1 − a) at any inner point.
    let (a, e) = (0.6f32, 1.0f32);
    let mut t = Vec::new();
    cuboid(&mut t, Vec3::ZERO, Vec3::ONE);
    let surfaces = vec![
        Surface {
            albedo: Vec3::splat(a),
            emission: Vec3::splat(e),
        };
        t.len()
    ];
    let s = BakeScene::new(t, surfaces, Vec3::ZERO).unwrap();
    let want = std::f32::consts::PI * e / (1.0 - a);
    for (p, n) in [
        (Vec3::new(0.0, -1.0, 0.0), Vec3::Y),
        (Vec3::new(0.3, 0.2, -1.0), Vec3::Z),
    ] {
        let got = s.irradiance(p, n, 4000, 9, 1, &TraceSettings::default());
        assert!(
            (got.mean.x - want).abs() < 4.0 * got.standard_error.x,
            "{} against {want} (se {})",
            got.mean.x,
            got.standard_error.x
        );
    }
}
