//! Player controller and camera rig scenarios.

use std::f32::consts::PI;

use engine_core::math::{Quat, Vec3};
use engine_physics::env::shapes::{cube, quad, sphere};
use engine_physics::env::{BuildPreset, EnvironmentQueries, SceneGeometry};
use engine_physics::gravity::{Faces, GravityField, GravitySource, Shape};
use engine_physics::player::{CameraRig, Player, PlayerConfig, PlayerInput};

const DT: f32 = 1.0 / 60.0;

fn env(tris: Vec<[Vec3; 3]>) -> EnvironmentQueries {
    let mut e = EnvironmentQueries::new();
    e.add(SceneGeometry::from_triangles(
        tris,
        vec![],
        BuildPreset::Fast,
    ));
    e
}

fn box_planet() -> (EnvironmentQueries, GravityField) {
    let mut field = GravityField::new();
    field.add(GravitySource::new(
        Shape::Box {
            half: Vec3::splat(2.0),
            inner: 0.0,
            inner_falloff: 0.0,
            outer: 1.0,
            outer_falloff: 6.0,
            faces: Faces::ALL,
        },
        9.81,
    ));
    (env(cube(Vec3::ZERO, Vec3::splat(2.0))), field)
}

/// Distance from the sphere's centre to the geometry, minus its radius (>= -skin when not
/// penetrating).
fn clearance(e: &EnvironmentQueries, p: &Player) -> f32 {
    e.closest_point(p.position, f32::INFINITY)
        .map_or(f32::INFINITY, |h| h.distance - p.config.radius)
}

#[test]
fn walks_over_a_box_planet_edge_onto_the_next_face() {
    let (e, field) = box_planet();
    let mut p = Player::new(PlayerConfig::default(), Vec3::new(0.0, 2.4, 0.0));
    // Settle on top.
    for _ in 0..60 {
        p.step(DT, PlayerInput::default(), &field, &e);
    }
    assert!(p.grounded && (p.up - Vec3::Y).length() < 1e-4, "{p:?}");
    let mut min_clear = f32::INFINITY;
    // Walk "forward" = up x Z: +X on the top face, -Y on the +X face; 110 steps at 3 m/s is
    // 5.5 m: 2 m to the edge, 0.4 m round it, 3 m down the side.
    for _ in 0..110 {
        let input = PlayerInput {
            move_dir: p.up.cross(Vec3::Z),
            jump: false,
        };
        p.step(DT, input, &field, &e);
        min_clear = min_clear.min(clearance(&e, &p));
    }
    assert!(min_clear > -1e-3, "penetrated by {min_clear}");
    assert!(p.grounded, "{p:?}");
    assert!(
        p.up.angle_between(Vec3::X) < 2f32.to_radians(),
        "up {}",
        p.up
    );
    assert!(
        (p.position.x - 2.25).abs() < 0.02,
        "on the +X face: {}",
        p.position
    );
    assert!(p.position.y < 0.5, "walked down the side: {}", p.position);
}

#[test]
fn falls_onto_a_sphere_planet_and_comes_to_rest() {
    let mut field = GravityField::new();
    field.add(GravitySource::new(Shape::solid_sphere(10.0, 20.0), 9.81));
    let e = env(sphere(Vec3::ZERO, 3.0, 4));
    let mut p = Player::new(PlayerConfig::default(), Vec3::new(1.0, 6.0, 0.5));
    for _ in 0..300 {
        p.step(DT, PlayerInput::default(), &field, &e);
    }
    let h = e.closest_point(p.position, f32::INFINITY).unwrap();
    assert!(p.grounded, "{p:?}");
    assert!(
        (h.distance - 0.25).abs() < 0.01,
        "resting on the surface: {}",
        h.distance
    );
    assert!(p.velocity.length() < 1e-3, "at rest: {}", p.velocity);
    // Up points away from the planet's centre.
    assert!(p.up.angle_between(p.position.normalize()) < 1e-3);
}

#[test]
fn a_source_toggled_in_mid_air_sends_the_player_to_the_ceiling() {
    let mut field = GravityField::new();
    let floor = field.add(GravitySource::new(Shape::Plane { range: 100.0 }, 9.81));
    let ceiling = field.add(
        GravitySource::new(Shape::Plane { range: 100.0 }, 9.81)
            .at(Vec3::new(0.0, 5.0, 0.0), Quat::from_rotation_x(PI)),
    );
    field.set_enabled(ceiling, false);
    let mut tris = quad(Vec3::ZERO, Vec3::Y, 20.0);
    tris.extend(quad(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 20.0));
    let e = env(tris);
    let mut p = Player::new(PlayerConfig::default(), Vec3::new(0.0, 2.5, 0.0));
    let mut lowest = f32::INFINITY;
    for k in 0..240 {
        if k == 20 {
            field.set_enabled(floor, false);
            field.set_enabled(ceiling, true);
        }
        p.step(DT, PlayerInput::default(), &field, &e);
        lowest = lowest.min(p.position.y);
    }
    assert!(
        lowest > 0.25 && lowest < 2.5,
        "fell, then turned: lowest {lowest}"
    );
    assert!(p.grounded && (p.position.y - 4.75).abs() < 0.01, "{p:?}");
    assert!((p.up - Vec3::NEG_Y).length() < 1e-4);
}

#[test]
fn no_tunnelling_through_a_thin_wall_at_50_m_per_s() {
    let field = GravityField::new(); // no gravity
    let e = env(cube(
        Vec3::new(5.005, 0.0, 0.0),
        Vec3::new(0.005, 10.0, 10.0),
    ));
    let mut p = Player::new(PlayerConfig::default(), Vec3::ZERO);
    p.velocity = Vec3::new(50.0, 0.0, 0.0);
    for _ in 0..60 {
        p.step(DT, PlayerInput::default(), &field, &e);
        assert!(
            p.position.x <= 5.0 - 0.25 + 1e-4,
            "through the wall: {}",
            p.position
        );
    }
    assert!(
        (p.position.x - (5.0 - 0.25 - 1e-3)).abs() < 1e-3,
        "stopped at the wall: {}",
        p.position
    );
    assert!(p.velocity.x.abs() < 1e-3, "{}", p.velocity);
}

#[test]
fn rests_without_jitter_and_holds_walkable_slopes() {
    // The limit is 50° (PlayerConfig::default): just under it holds, just over it slides.
    for (slope_deg, holds) in [
        (0.0f32, true),
        (30.0, true),
        (48.0, true),
        (52.0, false),
        (65.0, false),
    ] {
        let a = slope_deg.to_radians();
        let n = Vec3::new(-a.sin(), a.cos(), 0.0);
        let mut field = GravityField::new();
        field.global = Some(Vec3::new(0.0, -9.81, 0.0));
        let e = env(quad(Vec3::ZERO, n, 30.0));
        let mut p = Player::new(PlayerConfig::default(), n * 0.3);
        for _ in 0..60 {
            p.step(DT, PlayerInput::default(), &field, &e);
        }
        let start = p.position;
        for _ in 0..600 {
            p.step(DT, PlayerInput::default(), &field, &e);
        }
        let drift = p.position.distance(start) / 10.0;
        if holds {
            assert!(drift < 1e-6, "{slope_deg}°: drift {drift} m/s");
            assert!(p.grounded);
        } else {
            assert!(
                drift > 1.0,
                "{slope_deg}°: too steep, it must slide ({drift} m/s)"
            );
        }
    }
}

#[test]
fn jumps_along_up_and_lands() {
    let (e, field) = box_planet();
    let mut p = Player::new(PlayerConfig::default(), Vec3::new(0.0, 2.3, 0.0));
    for _ in 0..30 {
        p.step(DT, PlayerInput::default(), &field, &e);
    }
    let y0 = p.position.y;
    p.step(
        DT,
        PlayerInput {
            move_dir: Vec3::ZERO,
            jump: true,
        },
        &field,
        &e,
    );
    assert!(!p.grounded && p.velocity.y > 4.0);
    let mut top = y0;
    for _ in 0..180 {
        p.step(DT, PlayerInput::default(), &field, &e);
        top = top.max(p.position.y);
    }
    // v² / 2g with g = 9.81 (full strength within 1 m of the box): ~1.27 m.
    assert!(
        (top - y0 - 25.0 / (2.0 * 9.81)).abs() < 0.1,
        "apex {}",
        top - y0
    );
    assert!(p.grounded && (p.position.y - y0).abs() < 1e-3);
}

#[test]
fn the_same_inputs_give_a_bit_identical_trajectory() {
    let run = || {
        let (e, field) = box_planet();
        let mut p = Player::new(PlayerConfig::default(), Vec3::new(0.3, 3.0, -0.2));
        let mut trace = Vec::new();
        for k in 0..300 {
            let input = PlayerInput {
                move_dir: p.up.cross(Vec3::new(0.3, 0.0, 1.0)),
                jump: k % 97 == 0,
            };
            p.step(DT, input, &field, &e);
            trace.push(p.position.to_array().map(f32::to_bits));
        }
        trace
    };
    assert_eq!(run(), run());
}

#[test]
fn camera_flips_180_degrees_at_the_bounded_rate() {
    let rate = PI / 2.0;
    let mut cam = CameraRig::new(Vec3::Y, Vec3::Z, rate);
    let mut prev = cam.up;
    let mut steps = 0;
    while cam.up.angle_between(Vec3::NEG_Y) > 1e-4 && steps < 1000 {
        cam.update(Vec3::NEG_Y, DT);
        assert!(cam.up.is_finite() && cam.forward.is_finite());
        assert!(
            cam.up.angle_between(prev) <= rate * DT + 1e-5,
            "turned too fast"
        );
        assert!(cam.forward.dot(cam.up).abs() < 1e-4);
        prev = cam.up;
        steps += 1;
    }
    // pi at pi/2 per second: 2 s = 120 frames.
    assert!((120..=122).contains(&steps), "{steps} frames");
    // The flip rolled over the camera's forward: up reversed, forward kept, right reversed.
    assert!((cam.up - Vec3::NEG_Y).length() < 1e-3);
    assert!((cam.forward - Vec3::Z).length() < 1e-3, "{}", cam.forward);
    assert!((cam.right() - Vec3::X).length() < 1e-3, "{}", cam.right());
    // Small changes go straight there; a zero or NaN target changes nothing.
    cam.update(Vec3::new(0.01, -1.0, 0.0), DT);
    assert!(cam.up.angle_between(Vec3::new(0.01, -1.0, 0.0)) < 1e-4);
    let before = cam;
    cam.update(Vec3::ZERO, DT);
    cam.update(Vec3::NAN, DT);
    assert_eq!(cam, before);
}

#[test]
fn pressing_into_a_wall_keeps_the_player_on_the_floor() {
    // A floor (top y = 0) and a wall at x = 1 (its face towards -X): walking +X into it for
    // two seconds. The ground probe must not take the wall it rests against for the floor's
    // absence (the bug was one ungrounded step at contact).
    // The wall leans back 1° (too steep to walk): sliding along it lifts a player that is
    // not held on the floor.
    let mut tris = cube(Vec3::new(0.0, -0.5, 0.0), Vec3::new(5.0, 0.5, 5.0));
    let lean = Quat::from_rotation_z(1f32.to_radians());
    tris.extend(
        cube(Vec3::ZERO, Vec3::new(0.5, 1.5, 5.0))
            .into_iter()
            .map(|t| t.map(|p| lean * p + Vec3::new(1.5, 0.5, 0.0))),
    );
    let e = env(tris);
    let field = GravityField::from_sources(vec![], Some(Vec3::new(0.0, -9.81, 0.0)));
    let mut p = Player::new(PlayerConfig::default(), Vec3::new(0.0, 0.26, 0.0));
    for _ in 0..30 {
        p.step(DT, PlayerInput::default(), &field, &e);
    }
    assert!(p.grounded);
    let mut touched = 0;
    for k in 0..120 {
        p.step(
            DT,
            PlayerInput {
                move_dir: Vec3::X,
                jump: false,
            },
            &field,
            &e,
        );
        assert!(p.grounded, "step {k}: lifted off at {}", p.position);
        assert!(
            p.position.y < 0.25 + 2e-3,
            "step {k}: climbing: {}",
            p.position
        );
        // Against the wall, not in it: its clearance from the geometry is its radius.
        let c = clearance(&e, &p);
        assert!(c > -1e-3, "{c}");
        if p.position.x > 1.0 - 0.25 - 0.01 {
            touched += 1;
        }
    }
    assert!(touched > 60, "it reached the wall and stayed: {touched}");
}
