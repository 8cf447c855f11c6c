//! Punctual lights in the baker against formulas written out here (not the crate's): a point,
//! a spot and the sun over a black floor (no bounce, so the irradiance is the direct term
//! exactly), each shadowed by a board; the range fade and the cone; and one bounce off a grey
//! floor lit by the sun, against the analytic a × E.

use engine_bake::{BakeError, BakeScene, Light, Surface, TraceSettings};
use engine_core::math::Vec3;

fn floor(half: f32, albedo: f32) -> (Vec<[Vec3; 3]>, Vec<Surface>) {
    let (a, b, c, d) = (
        Vec3::new(-half, 0.0, -half),
        Vec3::new(half, 0.0, -half),
        Vec3::new(half, 0.0, half),
        Vec3::new(-half, 0.0, half),
    );
    let s = Surface {
        albedo: Vec3::splat(albedo),
        emission: Vec3::ZERO,
    };
    (vec![[a, c, b], [a, d, c]], vec![s; 2])
}

/// A 1 m square board at height `y` centred on (x, z), added to a scene's triangles.
fn board(t: &mut Vec<[Vec3; 3]>, s: &mut Vec<Surface>, x: f32, y: f32, z: f32) {
    let (a, b, c, d) = (
        Vec3::new(x - 0.5, y, z - 0.5),
        Vec3::new(x + 0.5, y, z - 0.5),
        Vec3::new(x + 0.5, y, z + 0.5),
        Vec3::new(x - 0.5, y, z + 0.5),
    );
    t.push([a, c, b]);
    t.push([a, d, c]);
    let black = Surface {
        albedo: Vec3::ZERO,
        emission: Vec3::ZERO,
    };
    s.extend([black, black]);
}

/// Irradiance at floor point `p` (normal +Y), 16 paths (a black floor and no sky: the paths
/// add nothing, the direct term is all).
fn at(scene: &BakeScene, p: Vec3) -> Vec3 {
    let e = scene.irradiance(p, Vec3::Y, 16, 1, 0, &TraceSettings::default());
    e.mean
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() <= 1e-4 * b.abs().max_element().max(1e-3)
}

#[test]
fn a_point_light_follows_the_inverse_square_the_cosine_and_the_range_fade() {
    let (mut t, mut s) = floor(20.0, 0.0);
    board(&mut t, &mut s, 1.5, 1.0, 0.0);
    let intensity = Vec3::new(100.0, 50.0, 25.0);
    let position = Vec3::new(0.0, 2.0, 0.0);
    let range = 8.0f32;
    let scene = BakeScene::new(t, s, Vec3::ZERO)
        .unwrap()
        .with_lights(vec![Light::Point {
            position,
            intensity,
            range: Some(range),
        }])
        .unwrap();
    for p in [
        Vec3::ZERO,
        Vec3::new(1.0, 0.0, 0.5),
        Vec3::new(-3.0, 0.0, 4.0),
    ] {
        let v = position - p;
        let d2 = v.length_squared();
        let cos = v.normalize().y;
        let fade = (1.0 - (d2 / (range * range)).powi(2)).max(0.0).powi(2);
        let want = intensity * cos / d2 * fade;
        let got = at(&scene, p);
        assert!(close(got, want), "{p}: {got} vs {want}");
        assert!(want.x > 0.0);
    }
    // Beyond the range: nothing. From (3, 0, 0) the segment to the light crosses height 1 at
    // (1.5, 1, 0), inside the board: shadowed. From (3, 0, 3) it crosses at (1.5, 1, 1.5),
    // beside the board: lit.
    assert_eq!(at(&scene, Vec3::new(0.0, 0.0, 9.0)), Vec3::ZERO);
    assert_eq!(at(&scene, Vec3::new(3.0, 0.0, 0.0)), Vec3::ZERO);
    assert!(at(&scene, Vec3::new(3.0, 0.0, 3.0)).x > 0.0);
}

#[test]
fn a_spot_light_is_full_inside_its_inner_cone_and_smooth_to_its_outer() {
    let (t, s) = floor(20.0, 0.0);
    let (inner, outer) = (0.3f32, 0.6f32);
    let position = Vec3::new(0.0, 3.0, 0.0);
    let intensity = Vec3::splat(200.0);
    let scene = BakeScene::new(t, s, Vec3::ZERO)
        .unwrap()
        .with_lights(vec![Light::Spot {
            position,
            direction: Vec3::NEG_Y,
            intensity,
            range: None,
            inner,
            outer,
        }])
        .unwrap();
    // Points at angles from the axis: inside the inner cone, between, outside.
    for angle in [0.0f32, 0.2, 0.4, 0.5, 0.59, 0.7] {
        let p = Vec3::new(3.0 * angle.tan(), 0.0, 0.0);
        let v = position - p;
        let d2 = v.length_squared();
        let cos_axis = angle.cos();
        let t = ((cos_axis - outer.cos()) / (inner.cos() - outer.cos())).clamp(0.0, 1.0);
        let want = intensity * (v.normalize().y / d2) * t * t;
        let got = at(&scene, p);
        assert!(close(got, want), "angle {angle}: {got} vs {want}");
        if angle < inner {
            assert!((t - 1.0).abs() < 1e-6);
        }
        if angle > outer {
            assert_eq!(got, Vec3::ZERO);
        }
    }
}

#[test]
fn the_sun_lights_by_the_cosine_and_a_board_shadows_it() {
    let (mut t, mut s) = floor(20.0, 0.0);
    board(&mut t, &mut s, 0.0, 2.0, 0.0);
    let direction = Vec3::new(1.0, -2.0, 0.0).normalize();
    let lux = Vec3::new(3.0, 2.0, 1.0);
    let scene = BakeScene::new(t, s, Vec3::ZERO)
        .unwrap()
        .with_lights(vec![Light::Directional {
            direction,
            illuminance: lux,
        }])
        .unwrap();
    let cos = -direction.y;
    assert!(close(at(&scene, Vec3::new(-5.0, 0.0, 3.0)), lux * cos));
    // The board at height 2 casts its shadow 1 m along +x (tan = 1/2): centred on (1, 0, 0).
    assert_eq!(at(&scene, Vec3::new(1.0, 0.0, 0.0)), Vec3::ZERO);
    assert!(close(at(&scene, Vec3::new(1.0, 0.0, 0.8)), lux * cos));
}

#[test]
fn one_bounce_off_a_sunlit_floor_gives_albedo_times_its_illuminance() {
    // A grey floor (a = 0.5) lit straight down by E: its radiance is a E / π everywhere, so a
    // point facing down just above it receives π × a E / π = a E (less the grazing
    // directions past the floor's edge: under 1 % at 0.2 m over a 40 m floor).
    let (t, s) = floor(20.0, 0.5);
    let lux = Vec3::splat(10.0);
    let scene = BakeScene::new(t, s, Vec3::ZERO)
        .unwrap()
        .with_lights(vec![Light::Directional {
            direction: Vec3::NEG_Y,
            illuminance: lux,
        }])
        .unwrap();
    let e = scene.irradiance(
        Vec3::new(0.0, 0.2, 0.0),
        Vec3::NEG_Y,
        4_000,
        5,
        0,
        &TraceSettings::default(),
    );
    let want = 0.5 * lux.x;
    assert!(
        e.mean.x <= want && e.mean.x > want * 0.99 - 4.0 * e.standard_error.x,
        "{} vs {want} (se {})",
        e.mean.x,
        e.standard_error.x
    );
}

#[test]
fn bad_lights_are_typed_errors() {
    let (t, s) = floor(1.0, 0.5);
    let scene = || BakeScene::new(t.clone(), s.clone(), Vec3::ZERO).unwrap();
    let refused = |l: Light| match scene().with_lights(vec![l]) {
        Err(BakeError::Light { index: 0, problem }) => problem,
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("accepted"),
    };
    assert!(refused(Light::Directional {
        direction: Vec3::ZERO,
        illuminance: Vec3::ONE
    })
    .contains("direction"));
    assert!(refused(Light::Point {
        position: Vec3::Y,
        intensity: Vec3::new(-1.0, 0.0, 0.0),
        range: None
    })
    .contains("intensity"));
    assert!(refused(Light::Point {
        position: Vec3::Y,
        intensity: Vec3::ONE,
        range: Some(0.0)
    })
    .contains("range"));
    assert!(refused(Light::Spot {
        position: Vec3::Y,
        direction: Vec3::NEG_Y,
        intensity: Vec3::ONE,
        range: None,
        inner: 0.5,
        outer: 0.3
    })
    .contains("cone"));
}
