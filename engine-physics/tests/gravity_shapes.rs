//! Gravity shapes against hand-computed values, and continuity where the design is continuous.

use std::f32::consts::{FRAC_PI_2, PI};

use engine_core::math::{Vec2, Vec3};
use engine_physics::gravity::{Faces, LSide, Shape};

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

#[test]
fn plane_full_below_linear_above_none_past_range() {
    let s = Shape::Plane { range: 4.0 };
    assert_eq!(s.eval(Vec3::new(3.0, -10.0, 7.0)), Some(-Vec3::Y));
    assert_eq!(s.eval(Vec3::new(0.0, 0.0, 0.0)), Some(-Vec3::Y));
    // 1 m above a 4 m range: 1 - 1/4 = 0.75.
    assert!(close(
        s.eval(Vec3::new(0.0, 1.0, 0.0)).unwrap(),
        Vec3::new(0.0, -0.75, 0.0)
    ));
    // At the range the region still applies with zero magnitude; past it, not at all.
    assert_eq!(
        s.eval(Vec3::new(0.0, 4.0, 0.0)),
        Some(Vec3::new(0.0, -0.0, 0.0))
    );
    assert_eq!(s.eval(Vec3::new(0.0, 4.001, 0.0)), None);
}

#[test]
fn sphere_bands() {
    let s = Shape::Sphere {
        inner_falloff: 1.0,
        inner: 2.0,
        outer: 10.0,
        outer_falloff: 15.0,
    };
    // Full strength between inner and outer, toward the centre.
    assert!(close(
        s.eval(Vec3::new(5.0, 0.0, 0.0)).unwrap(),
        Vec3::new(-1.0, 0.0, 0.0)
    ));
    // Outer band: r = 12 -> 1 - 2/5 = 0.6.
    assert!(close(
        s.eval(Vec3::new(0.0, 12.0, 0.0)).unwrap(),
        Vec3::new(0.0, -0.6, 0.0)
    ));
    // Inner band: r = 1.5 -> halfway from 1 to 2 -> 0.5.
    assert!(close(
        s.eval(Vec3::new(0.0, 0.0, 1.5)).unwrap(),
        Vec3::new(0.0, 0.0, -0.5)
    ));
    assert_eq!(s.eval(Vec3::new(0.5, 0.0, 0.0)), None);
    assert_eq!(s.eval(Vec3::new(16.0, 0.0, 0.0)), None);
    // The centre of a solid sphere: applies, zero, finite.
    let solid = Shape::Sphere {
        inner_falloff: 0.0,
        inner: 0.0,
        outer: 1.0,
        outer_falloff: 2.0,
    };
    assert_eq!(solid.eval(Vec3::ZERO), Some(Vec3::ZERO));
}

#[test]
fn box_outside_faces_edges_corners_and_inside() {
    let s = Shape::Box {
        half: Vec3::splat(1.0),
        inner: 0.5,
        inner_falloff: 1.0,
        outer: 1.0,
        outer_falloff: 3.0,
        faces: Faces::ALL,
    };
    // Above the top face, within `outer`: straight down at full strength.
    assert!(close(s.eval(Vec3::new(0.2, 1.5, -0.3)).unwrap(), -Vec3::Y));
    // Off an edge: toward the edge, direction (-1, -1, 0)/sqrt2, distance sqrt(2)*1 ->
    // falloff 1 - (1.414 - 1)/2.
    let d = 2f32.sqrt();
    let k = 1.0 - (d - 1.0) / 2.0;
    assert!(close(
        s.eval(Vec3::new(2.0, 2.0, 0.0)).unwrap(),
        Vec3::new(-1.0, -1.0, 0.0) / d * k
    ));
    // Past a corner beyond the falloff: none.
    assert_eq!(s.eval(Vec3::splat(3.0)), None);
    // Inside near the +X face (distance 0.2 < inner): pulled toward +X at full strength.
    assert!(close(s.eval(Vec3::new(0.8, 0.1, 0.0)).unwrap(), Vec3::X));
    // Inside, 0.75 from the nearest face: falloff 1 - (0.75-0.5)/0.5 = 0.5.
    assert!(close(
        s.eval(Vec3::new(0.0, -0.25, 0.0)).unwrap(),
        Vec3::new(0.0, -0.5, 0.0)
    ));
    // The exact centre is 1 from every face: the inner falloff boundary, zero, applies.
    assert_eq!(s.eval(Vec3::ZERO), Some(Vec3::ZERO));
}

#[test]
fn finite_plane_footprint() {
    let s = Shape::FinitePlane {
        half: Vec2::new(2.0, 1.0),
        range: 2.0,
    };
    assert!(close(
        s.eval(Vec3::new(1.9, 1.0, -0.9)).unwrap(),
        Vec3::new(0.0, -0.5, 0.0)
    ));
    assert_eq!(s.eval(Vec3::new(2.1, 1.0, 0.0)), None);
    assert_eq!(s.eval(Vec3::new(0.0, -0.1, 0.0)), None);
    assert_eq!(s.eval(Vec3::new(0.0, 2.5, 0.0)), None);
}

#[test]
fn zero_width_bands_are_steps_not_nan() {
    let s = Shape::Sphere {
        inner_falloff: 1.0,
        inner: 1.0,
        outer: 1.0,
        outer_falloff: 1.0,
    };
    // A shell of zero thickness: full strength toward the centre exactly on it (a step, as
    // docs/gravity.md says of zero-width bands), nothing just off it.
    assert_eq!(
        s.eval(Vec3::new(1.0, 0.0, 0.0)),
        Some(Vec3::new(-1.0, 0.0, 0.0))
    );
    assert_eq!(
        s.eval(Vec3::new(0.0, 0.0, -1.0)),
        Some(Vec3::new(0.0, 0.0, 1.0))
    );
    assert_eq!(s.eval(Vec3::new(1.001, 0.0, 0.0)), None);
    assert_eq!(s.eval(Vec3::new(0.999, 0.0, 0.0)), None);
    // A plane of zero range: full strength on the surface and below it, nothing above.
    let p = Shape::Plane { range: 0.0 };
    assert_eq!(
        p.eval(Vec3::new(0.0, 0.0, 0.0)),
        Some(Vec3::new(0.0, -1.0, 0.0))
    );
    assert_eq!(
        p.eval(Vec3::new(3.0, -2.0, 1.0)),
        Some(Vec3::new(0.0, -1.0, 0.0))
    );
    assert_eq!(p.eval(Vec3::new(0.0, 1e-4, 0.0)), None);
}

#[test]
fn box_with_faces_off() {
    let with_faces = |faces| Shape::Box {
        half: Vec3::new(2.0, 1.0, 1.0),
        inner: 0.25,
        inner_falloff: 0.5,
        outer: 1.0,
        outer_falloff: 2.0,
        faces,
    };
    let only_top = with_faces(Faces::POS_Y);
    // Over the top: down. Beside the +X face (disabled): nothing.
    assert!(close(
        only_top.eval(Vec3::new(0.0, 1.5, 0.0)).unwrap(),
        -Vec3::Y
    ));
    assert_eq!(only_top.eval(Vec3::new(2.5, 0.0, 0.0)), None);
    // Past the top-front edge: the +Z face is off, so the pull is straight down, with the
    // falloff of the full distance to the box: d = sqrt(0.5^2 + 1.5^2) = 1.581 -> 1 - 0.581.
    let d = (0.25f32 + 2.25).sqrt();
    assert!(close(
        only_top.eval(Vec3::new(0.0, 1.5, 2.5)).unwrap(),
        Vec3::new(0.0, -(1.0 - (d - 1.0)), 0.0)
    ));
    // Inside: the only enabled face is +Y. 0.2 below the top (< inner): full; 0.3 below it:
    // 1 - (0.3 - 0.25) / 0.25 = 0.8.
    assert!(close(
        only_top.eval(Vec3::new(0.0, 0.8, 0.0)).unwrap(),
        Vec3::Y
    ));
    assert!(close(
        only_top.eval(Vec3::new(0.0, 0.7, 0.0)).unwrap(),
        Vec3::Y * 0.8
    ));
    // 0.9 below the top (0.1 above the bottom): outside the inner falloff of the top.
    assert_eq!(only_top.eval(Vec3::new(0.0, -0.9, 0.0)), None);
    // Inside, 0.375 from +Y: 1 - (0.375 - 0.25)/0.25 = 0.5.
    assert!(close(
        only_top.eval(Vec3::new(1.9, 0.625, 0.0)).unwrap(),
        Vec3::new(0.0, 0.5, 0.0)
    ));
    // No face enabled: applies nowhere.
    let none = with_faces(Faces::NONE);
    for p in [Vec3::ZERO, Vec3::new(0.0, 1.5, 0.0), Vec3::splat(2.1)] {
        assert_eq!(none.eval(p), None);
    }
    // -X and +Z: the nearest enabled face inside, the enabled components outside.
    let two = with_faces(Faces::NEG_X.union(Faces::POS_Z));
    assert!(close(
        two.eval(Vec3::new(-1.8, 0.0, 0.0)).unwrap(),
        -Vec3::X
    ));
    assert!(close(two.eval(Vec3::new(1.8, 0.0, 0.9)).unwrap(), Vec3::Z));
    // Outside past the (-X, +Z) edge: both components, toward the edge.
    let v = two.eval(Vec3::new(-2.5, 0.0, 1.5)).unwrap();
    assert!(close(v, Vec3::new(1.0, 0.0, -1.0) / 2f32.sqrt()), "{v}");
}

#[test]
fn cylinder_side_caps_and_rims() {
    let cyl = |radius, caps| Shape::Cylinder {
        radius,
        half_height: 2.0,
        outer: 1.0,
        outer_falloff: 3.0,
        caps,
    };
    let c = cyl(1.0, true);
    // Beside the side, 0.5 out: radially inward, full.
    let v = c.eval(Vec3::new(1.5 * 0.6, 0.3, 1.5 * 0.8)).unwrap();
    assert!(close(v, Vec3::new(-0.6, 0.0, -0.8)), "{v}");
    // 2 out from the side: falloff 1 - (2 - 1)/2 = 0.5.
    assert!(close(
        c.eval(Vec3::new(0.0, -1.0, 3.0)).unwrap(),
        Vec3::new(0.0, 0.0, -0.5)
    ));
    // Above the top cap, over the disc: straight down.
    assert!(close(c.eval(Vec3::new(0.5, 2.5, 0.0)).unwrap(), -Vec3::Y));
    // Past the rim: toward the rim circle at (1, 2, 0); d = sqrt(2) -> 1 - (sqrt2 - 1)/2.
    let d = 2f32.sqrt();
    assert!(close(
        c.eval(Vec3::new(2.0, 3.0, 0.0)).unwrap(),
        Vec3::new(-1.0, -1.0, 0.0) / d * (1.0 - (d - 1.0) / 2.0)
    ));
    // Inside the solid and beyond the falloff: does not apply.
    assert_eq!(c.eval(Vec3::new(0.2, 0.0, 0.0)), None);
    assert_eq!(c.eval(Vec3::new(0.0, 0.0, 4.1)), None);
    // Without caps the region ends at the end planes.
    let open = cyl(1.0, false);
    assert_eq!(open.eval(Vec3::new(0.5, 2.5, 0.0)), None);
    assert!(close(
        open.eval(Vec3::new(1.5, 1.9, 0.0)).unwrap(),
        -Vec3::X
    ));
    // A zero-radius cylinder is a line source; on the line itself: inside, nothing; next to it:
    // toward it.
    let line = cyl(0.0, true);
    assert_eq!(line.eval(Vec3::new(0.0, 1.0, 0.0)), None);
    assert!(close(
        line.eval(Vec3::new(0.0, 1.0, 0.5)).unwrap(),
        -Vec3::Z
    ));
}

fn l_shape(side: LSide) -> Shape {
    Shape::LShape {
        radius: 1.0,
        floor: 4.0,
        wall: 3.0,
        half_depth: 2.0,
        range: 0.8,
        side,
    }
}

#[test]
fn l_shape_inside() {
    let l = l_shape(LSide::Inside);
    // On the floor (y = -1), 0.4 above it: down, 1 - 0.4/0.8 = 0.5.
    assert!(close(
        l.eval(Vec3::new(2.0, -0.6, 1.0)).unwrap(),
        Vec3::new(0.0, -0.5, 0.0)
    ));
    // On the wall (x = -1), 0.2 from it: toward -X, 0.75.
    assert!(close(
        l.eval(Vec3::new(-0.8, 2.0, 0.0)).unwrap(),
        Vec3::new(-0.75, 0.0, 0.0)
    ));
    // In the corner at 45 degrees, 0.6 from the axis = 0.4 from the arc: outward, 0.5.
    let dir = Vec3::new(-1.0, -1.0, 0.0).normalize();
    assert!(close(l.eval(dir * 0.6).unwrap(), dir * 0.5));
    // Past the floor's end, past the depth, beyond the range, and in the solid: nothing.
    for p in [
        Vec3::new(4.1, -0.9, 0.0),
        Vec3::new(2.0, -0.9, 2.1),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(2.0, -1.1, 0.0),
        dir * 1.01,
    ] {
        assert_eq!(l.eval(p), None, "at {p}");
    }
    // With range > radius the floor and wall bands overlap: the nearer wins, ties to the floor.
    let deep = Shape::LShape {
        radius: 1.0,
        floor: 4.0,
        wall: 3.0,
        half_depth: 2.0,
        range: 3.0,
        side: LSide::Inside,
    };
    assert!(close(
        deep.eval(Vec3::new(0.5, 0.2, 0.0)).unwrap().normalize(),
        -Vec3::Y
    ));
    assert!(close(
        deep.eval(Vec3::new(0.2, 0.5, 0.0)).unwrap().normalize(),
        -Vec3::X
    ));
    assert!(close(
        deep.eval(Vec3::new(0.4, 0.4, 0.0)).unwrap().normalize(),
        -Vec3::Y
    ));
    // The arc's axis (only in the region when range >= radius): zero, finite.
    assert_eq!(deep.eval(Vec3::ZERO), Some(Vec3::ZERO));
}

#[test]
fn l_shape_outside() {
    let l = l_shape(LSide::Outside);
    // On top (y = 1), 0.4 above: down, 0.5.
    assert!(close(
        l.eval(Vec3::new(-2.0, 1.4, 0.0)).unwrap(),
        Vec3::new(0.0, -0.5, 0.0)
    ));
    // Beside the wall (x = 1), 0.2 out: toward -X, 0.75.
    assert!(close(
        l.eval(Vec3::new(1.2, -2.0, 0.0)).unwrap(),
        Vec3::new(-0.75, 0.0, 0.0)
    ));
    // Over the rounded edge at 45 degrees, 1.4 from the axis = 0.4 out: toward the axis, 0.5.
    let dir = Vec3::new(1.0, 1.0, 0.0).normalize();
    assert!(close(l.eval(dir * 1.4).unwrap(), -dir * 0.5));
    for p in [
        Vec3::new(-2.0, 0.5, 0.0),  // in the solid
        Vec3::new(-4.1, 1.2, 0.0),  // past the top's end
        Vec3::new(1.2, -3.1, 0.0),  // past the wall's end
        Vec3::new(-2.0, 1.9, 0.0),  // beyond the range
        Vec3::new(-0.5, -0.5, 0.0), // inside the corner of the solid
    ] {
        assert_eq!(l.eval(p), None, "at {p}");
    }
}

/// Largest change of `shape`'s field between consecutive points of `path`; every point of the
/// path must be in the shape's region (so a path that misses it cannot pass vacuously).
fn max_jump(shape: &Shape, path: &[Vec3]) -> f32 {
    let values: Vec<Vec3> = path
        .iter()
        .map(|p| {
            shape
                .eval(*p)
                .unwrap_or_else(|| panic!("{p} is outside the region of {shape:?}"))
        })
        .collect();
    values
        .windows(2)
        .map(|w| (w[0] - w[1]).length())
        .fold(0.0, f32::max)
}

/// Points 1e-4 apart on the segment a..b.
fn segment(a: Vec3, b: Vec3) -> Vec<Vec3> {
    let n = ((b - a).length() / 1e-4).ceil() as usize;
    (0..=n)
        .map(|i| a + (b - a) * (i as f32 / n as f32))
        .collect()
}

/// Points 1e-4 apart on an arc of radius r around `c` in the plane of unit vectors u, v.
fn arc(c: Vec3, u: Vec3, v: Vec3, r: f32, from: f32, to: f32) -> Vec<Vec3> {
    let n = ((to - from).abs() * r / 1e-4).ceil() as usize;
    (0..=n)
        .map(|i| {
            let t = from + (to - from) * (i as f32 / n as f32);
            c + (u * t.cos() + v * t.sin()) * r
        })
        .collect()
}

/// A field with Lipschitz constant L changes by at most L * 1e-4 between points 1e-4 apart; a
/// discontinuity changes it by the full step (order 1). Each path below has L <= 1 / (the
/// smallest of: falloff widths, distance to an edge or axis), so 3e-3 per step separates a
/// continuous field from a jump with a wide margin.
const JUMP: f32 = 3e-3;

#[test]
fn sphere_is_continuous_across_its_shells() {
    let s = Shape::Sphere {
        inner_falloff: 1.0,
        inner: 2.0,
        outer: 4.0,
        outer_falloff: 6.0,
    };
    // Radially through every band (skip the inner_falloff and outer_falloff region edges).
    let dir = Vec3::new(0.3, -0.5, 0.8).normalize();
    let path = segment(dir * 1.001, dir * 5.999);
    let j = max_jump(&s, &path);
    assert!(j < JUMP, "jump {j}");
    // Around a shell.
    let j = max_jump(&s, &arc(Vec3::ZERO, Vec3::X, Vec3::Y, 4.0, 0.0, 6.3));
    assert!(j < JUMP, "jump {j}");
}

#[test]
fn box_outside_is_continuous_across_faces_edges_and_corners() {
    let b = Shape::Box {
        half: Vec3::new(2.0, 1.0, 1.5),
        inner: 0.5,
        inner_falloff: 1.0,
        outer: 0.5,
        outer_falloff: 3.0,
        faces: Faces::ALL,
    };
    // Around the box at distance 1 from it in the XY plane (face, edge, face, ...).
    let mut path = Vec::new();
    path.extend(segment(Vec3::new(-2.0, 2.0, 0.0), Vec3::new(2.0, 2.0, 0.0)));
    path.extend(arc(
        Vec3::new(2.0, 1.0, 0.0),
        Vec3::X,
        Vec3::Y,
        1.0,
        FRAC_PI_2,
        0.0,
    ));
    path.extend(segment(Vec3::new(3.0, 1.0, 0.0), Vec3::new(3.0, -1.0, 0.0)));
    let j = max_jump(&b, &path);
    assert!(j < JUMP, "jump {j}");
    // Straight lines at 1.2 from the box passing the edge and corner regions (the magnitude
    // varies there too, across the outer falloff band).
    for (a, z) in [
        (Vec3::new(-3.5, 2.2, 0.0), Vec3::new(3.5, 2.2, 0.0)),
        (Vec3::new(-3.5, 2.2, 2.7), Vec3::new(3.5, 2.2, 2.7)),
        (Vec3::new(3.2, 2.2, -3.0), Vec3::new(3.2, 2.2, 3.0)),
        (Vec3::new(3.2, -3.0, 2.7), Vec3::new(3.2, 3.0, 2.7)),
    ] {
        let j = max_jump(&b, &segment(a, z));
        assert!(j < JUMP, "jump {j} on {a}..{z}");
    }
    // The interior diagonal is discontinuous by design: crossing it flips the face.
    let inside = segment(Vec3::new(1.2, 0.5, 0.0), Vec3::new(1.6, 0.3, 0.0));
    assert!(max_jump(&b, &inside) > 0.5);
}

#[test]
fn box_with_a_face_off_is_continuous_where_it_applies() {
    // Only the top: walking off its edge the pull stays downward and fades with distance.
    let b = Shape::Box {
        half: Vec3::new(2.0, 1.0, 1.5),
        inner: 0.5,
        inner_falloff: 1.0,
        outer: 0.5,
        outer_falloff: 3.0,
        faces: Faces::POS_Y,
    };
    let path = segment(Vec3::new(0.0, 1.8, 0.0), Vec3::new(4.0, 1.8, 0.0));
    let j = max_jump(&b, &path);
    assert!(j < JUMP, "jump {j}");
}

#[test]
fn cylinder_is_continuous_around_its_rims() {
    let c = Shape::Cylinder {
        radius: 1.0,
        half_height: 2.0,
        outer: 0.5,
        outer_falloff: 2.0,
        caps: true,
    };
    let mut path = segment(Vec3::new(0.0, 3.0, 0.0), Vec3::new(1.0, 3.0, 0.0));
    path.extend(arc(
        Vec3::new(1.0, 2.0, 0.0),
        Vec3::X,
        Vec3::Y,
        1.0,
        FRAC_PI_2,
        0.0,
    ));
    path.extend(segment(Vec3::new(2.0, 2.0, 0.0), Vec3::new(2.0, -2.0, 0.0)));
    let j = max_jump(&c, &path);
    assert!(j < JUMP, "jump {j}");
    // Around the side.
    let j = max_jump(&c, &arc(Vec3::ZERO, Vec3::X, Vec3::Z, 1.7, 0.0, 6.3));
    assert!(j < JUMP, "jump {j}");
}

#[test]
fn l_shapes_are_continuous_across_both_joints() {
    for side in [LSide::Inside, LSide::Outside] {
        let l = l_shape(side);
        // Parallel to the surface at 0.3 from it, from the floor, over the arc, along the wall;
        // and a second pass crossing the falloff band diagonally.
        let (floor_y, wall_x, sign) = match side {
            LSide::Inside => (-0.7, -0.7, 1.0),
            LSide::Outside => (1.3, 1.3, -1.0),
        };
        let r = 1.0 - 0.3 * sign;
        let mut path = match side {
            LSide::Inside => segment(Vec3::new(3.5, floor_y, 0.5), Vec3::new(0.0, floor_y, 0.5)),
            LSide::Outside => segment(Vec3::new(-3.5, floor_y, 0.5), Vec3::new(0.0, floor_y, 0.5)),
        };
        let (from, to) = match side {
            LSide::Inside => (-FRAC_PI_2, -PI),
            LSide::Outside => (FRAC_PI_2, 0.0),
        };
        path.extend(arc(Vec3::new(0.0, 0.0, 0.5), Vec3::X, Vec3::Y, r, from, to));
        path.extend(match side {
            LSide::Inside => segment(Vec3::new(wall_x, 0.0, 0.5), Vec3::new(wall_x, 2.5, 0.5)),
            LSide::Outside => segment(Vec3::new(wall_x, 0.0, 0.5), Vec3::new(wall_x, -2.5, 0.5)),
        });
        assert!(
            path.iter().all(|p| l.eval(*p).is_some()),
            "{side:?}: path leaves the region"
        );
        let j = max_jump(&l, &path);
        assert!(j < JUMP, "{side:?}: jump {j}");
        // Across the joint lines (x = 0 and y = 0) at several heights in the band, reaching
        // into the arc's quadrant as far as the band allows.
        for h in [0.05f32, 0.4, 0.75] {
            let (a, b, c, d) = match side {
                LSide::Inside => {
                    let e = 0.9 * (1.0 - (1.0 - h) * (1.0 - h)).sqrt();
                    (
                        Vec3::new(-e, -1.0 + h, 0.0),
                        Vec3::new(0.5, -1.0 + h, 0.0),
                        Vec3::new(-1.0 + h, -e, 0.0),
                        Vec3::new(-1.0 + h, 0.5, 0.0),
                    )
                }
                LSide::Outside => {
                    let e = (0.9 * (1.8f32 * 1.8 - (1.0 + h) * (1.0 + h)).sqrt()).min(0.5);
                    (
                        Vec3::new(-0.5, 1.0 + h, 0.0),
                        Vec3::new(e, 1.0 + h, 0.0),
                        Vec3::new(1.0 + h, e, 0.0),
                        Vec3::new(1.0 + h, -0.5, 0.0),
                    )
                }
            };
            for (p, q) in [(a, b), (c, d)] {
                let j = max_jump(&l, &segment(p, q));
                assert!(j < JUMP, "{side:?} h {h}: jump {j}");
            }
        }
    }
}

#[test]
fn finite_plane_is_continuous_inside_and_stops_at_its_edges() {
    let f = Shape::FinitePlane {
        half: Vec2::new(2.0, 1.0),
        range: 2.0,
    };
    let j = max_jump(
        &f,
        &segment(Vec3::new(-1.9, 0.01, 0.0), Vec3::new(1.9, 1.99, 0.9)),
    );
    assert!(j < JUMP, "jump {j}");
    assert_eq!(f.eval(Vec3::new(2.0001, 0.5, 0.0)), None);
}

/// The boundary decisions docs/gravity.md states ("Boundaries"), each at the exact boundary
/// and just past it, against hand-computed values.
#[test]
fn boundaries_behave_as_documented() {
    // A point exactly on a cylinder's side is inside the solid: the source does not apply;
    // 1 mm out it pulls at full strength toward the axis.
    let cyl = |radius: f32| Shape::Cylinder {
        radius,
        half_height: 2.0,
        outer: 1.0,
        outer_falloff: 3.0,
        caps: false,
    };
    assert_eq!(cyl(1.0).eval(Vec3::new(1.0, 0.0, 0.0)), None);
    assert!(close(
        cyl(1.0).eval(Vec3::new(1.001, 0.0, 0.0)).unwrap(),
        -Vec3::X
    ));
    // A zero-radius cylinder is a line: the line is its (inside) surface, so the source does
    // not apply on it; beside it, it pulls toward it.
    assert_eq!(cyl(0.0).eval(Vec3::new(0.0, 1.5, 0.0)), None);
    assert!(close(
        cyl(0.0).eval(Vec3::new(0.0, 1.5, 0.5)).unwrap(),
        -Vec3::Z
    ));
    // Without caps, the end planes belong to the region; past them it does not apply.
    assert!(close(
        cyl(1.0).eval(Vec3::new(1.5, 2.0, 0.0)).unwrap(),
        -Vec3::X
    ));
    assert_eq!(cyl(1.0).eval(Vec3::new(1.5, 2.001, 0.0)), None);

    // A point exactly on a box's face is inside: the nearest face at distance 0, full inner
    // strength toward it.
    let b = |faces: Faces| Shape::Box {
        half: Vec3::ONE,
        inner: 0.5,
        inner_falloff: 1.0,
        outer: 1.0,
        outer_falloff: 3.0,
        faces,
    };
    assert!(close(
        b(Faces::ALL).eval(Vec3::new(1.0, 0.2, 0.0)).unwrap(),
        Vec3::X
    ));
    // Past only disabled faces: the box does not apply, even within the outer band.
    let top = Faces::face(1, true);
    assert_eq!(b(top).eval(Vec3::new(1.5, 0.5, 0.0)), None);
    // Past a disabled (+X) and an enabled (+Y) face: only the enabled face's component, at
    // the strength of the full distance d to the box. At (1.5, 1.5) d = 0.71 < outer: full;
    // at (2.5, 2.5) d = 1.5·√2 = 2.12, strength 1 - (d - 1) / 2 = 0.439 (the y offset alone,
    // 1.5, would give 0.75: the test tells the two apart).
    let got = b(top).eval(Vec3::new(1.5, 1.5, 0.0)).unwrap();
    assert!(close(got, Vec3::new(0.0, -1.0, 0.0)), "{got}");
    let far = b(top).eval(Vec3::new(2.5, 2.5, 0.0)).unwrap();
    let d_far = 1.5f32 * 2f32.sqrt();
    assert!(
        close(far, Vec3::new(0.0, -(1.0 - (d_far - 1.0) / 2.0), 0.0)),
        "{far}"
    );

    // A finite plane's footprint edges and its range belong to it.
    let fp = Shape::FinitePlane {
        half: Vec2::new(1.0, 1.0),
        range: 2.0,
    };
    assert!(close(
        fp.eval(Vec3::new(1.0, 0.5, -1.0)).unwrap(),
        Vec3::new(0.0, -0.75, 0.0)
    ));
    assert_eq!(fp.eval(Vec3::new(1.0001, 0.5, 0.0)), None);
    assert_eq!(fp.eval(Vec3::new(0.0, 2.0, 0.0)), Some(Vec3::ZERO)); // applies, zero pull
    assert_eq!(fp.eval(Vec3::new(0.0, 2.001, 0.0)), None);

    // l_inside on its axis: 'radius' from the surface. Within the band (range > radius) the
    // source applies with zero pull (no direction there); beyond it, it does not apply.
    let l = |radius: f32, range: f32| Shape::LShape {
        radius,
        floor: 2.0,
        wall: 2.0,
        half_depth: 1.0,
        range,
        side: LSide::Inside,
    };
    assert_eq!(l(1.0, 2.0).eval(Vec3::ZERO), Some(Vec3::ZERO));
    assert_eq!(l(2.0, 1.0).eval(Vec3::ZERO), None);
    // Just off the axis in the corner quadrant it pulls outward, toward the arc:
    // strength 1 - (radius - r) / range.
    let p = Vec3::new(-0.3, -0.4, 0.0); // r = 0.5
    let got = l(1.0, 2.0).eval(p).unwrap();
    assert!(close(got, Vec3::new(-0.6, -0.8, 0.0) * 0.75), "{got}");

    // The 1e-6 cut-offs: closer than 1e-6 m to a centre there is no direction (zero pull,
    // the region still applies); a band narrower than 1e-6 m is a step at its start.
    let sphere = Shape::Sphere {
        inner_falloff: 0.0,
        inner: 0.0,
        outer: 2.0,
        outer_falloff: 2.0,
    };
    assert_eq!(sphere.eval(Vec3::new(5e-7, 0.0, 0.0)), Some(Vec3::ZERO));
    assert!(close(
        sphere.eval(Vec3::new(2e-6, 0.0, 0.0)).unwrap(),
        -Vec3::X
    ));
    assert!(close(
        sphere.eval(Vec3::new(2.0, 0.0, 0.0)).unwrap(),
        -Vec3::X
    )); // step: full
    assert_eq!(sphere.eval(Vec3::new(2.001, 0.0, 0.0)), None);
}
