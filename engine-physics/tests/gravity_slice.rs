//! The slice picture: geometry of the mapping, colours, outlines, arrows.

use engine_core::math::{Quat, Vec2, Vec3};
use engine_physics::gravity::slice::{self, hsv, Axis, Slice};
use engine_physics::gravity::{GravityField, GravitySource, Shape};

#[test]
fn hsv_primaries() {
    assert_eq!(hsv(0.0, 1.0, 1.0), [255, 0, 0]);
    assert_eq!(hsv(120.0, 1.0, 1.0), [0, 255, 0]);
    assert_eq!(hsv(240.0, 1.0, 1.0), [0, 0, 255]);
    assert_eq!(hsv(-180.0, 1.0, 1.0), [0, 255, 255]);
    assert_eq!(hsv(77.0, 0.0, 0.5), [128, 128, 128]);
}

#[test]
fn plane_axes_are_right_handed_views() {
    // Looking down from +Y: +X right, -Z up.
    assert_eq!(
        Axis::Y.point(2.0, Vec2::new(1.0, 3.0)),
        Vec3::new(1.0, 2.0, -3.0)
    );
    assert_eq!(
        Axis::Z.point(2.0, Vec2::new(1.0, 3.0)),
        Vec3::new(1.0, 3.0, 2.0)
    );
    assert_eq!(
        Axis::X.point(2.0, Vec2::new(1.0, 3.0)),
        Vec3::new(2.0, 3.0, -1.0)
    );
}

#[test]
fn a_sphere_slice_shows_the_pull_toward_its_centre() {
    let mut field = GravityField::new();
    field.add(
        GravitySource::new(Shape::solid_sphere(2.0, 4.0), 9.81)
            .at(Vec3::new(0.0, 0.0, 0.0), Quat::IDENTITY),
    );
    let spec = Slice {
        axis: Axis::Z,
        offset: 0.0,
        min: Vec2::splat(-5.0),
        max: Vec2::splat(5.0),
        size: 100,
    };
    assert_eq!(spec.dimensions(), (100, 100));
    let pic = slice::render(&field, &spec).unwrap();
    assert_eq!((pic.canvas.width, pic.canvas.height), (100, 100));
    assert!((pic.max_magnitude - 9.81).abs() < 1e-4);
    // Pixel centres: i -> u = -5 + (i + 0.5) / 10.
    let at = |u: f32, v: f32| {
        let i = ((u + 5.0) * 10.0 - 0.5).round() as u32;
        let j = ((5.0 - v) * 10.0 - 0.5).round() as u32;
        pic.canvas.pixel(i, j)
    };
    // Right of the centre, 1.05 out: pulled toward -u (hue 180, cyan), full brightness.
    assert_eq!(
        at(1.05, 0.05),
        hsv(180.0 + (0.05f32).atan2(1.05).to_degrees(), 1.0, 1.0)
    );
    // Above the centre: pulled toward -v (hue 270).
    let c = at(0.05, 1.55);
    let want = hsv(270.0 - (0.05f32).atan2(1.55).to_degrees(), 1.0, 1.0);
    assert!(
        c.iter().zip(want).all(|(a, b)| a.abs_diff(b) <= 1),
        "{c:?} vs {want:?}"
    );
    // Outside the region: black.
    assert_eq!(at(4.55, 4.55), [0, 0, 0]);
    // The region outline: a white ring near r = 4 and only there.
    let mut ring = 0;
    for j in 0..100 {
        for i in 0..100 {
            if pic.canvas.pixel(i, j) == [255, 255, 255] {
                let uv = spec.pixel_uv(i, j);
                assert!(
                    (uv.length() - 4.0).abs() < 0.2,
                    "outline pixel at r = {}",
                    uv.length()
                );
                ring += 1;
            }
        }
    }
    // A ring of radius 4 m at 10 px/m is about 2 pi 40 = 251 pixels long.
    assert!((200..400).contains(&ring), "{ring} outline pixels");
    // Arrows are drawn (black pixels inside the region).
    let black_inside = (0..100)
        .flat_map(|j| (0..100).map(move |i| (i, j)))
        .filter(|&(i, j)| spec.pixel_uv(i, j).length() < 3.5 && pic.canvas.pixel(i, j) == [0, 0, 0])
        .count();
    assert!(black_inside > 20, "{black_inside} arrow pixels");
}

#[test]
fn framing_covers_the_sources_crossing_the_plane() {
    let mut field = GravityField::new();
    field.add(
        GravitySource::new(Shape::solid_sphere(1.0, 2.0), 1.0)
            .at(Vec3::new(10.0, 0.0, 0.0), Quat::IDENTITY),
    );
    // Does not cross z = 0.
    field.add(
        GravitySource::new(Shape::solid_sphere(1.0, 2.0), 1.0)
            .at(Vec3::new(-50.0, 0.0, 30.0), Quat::IDENTITY),
    );
    let s = Slice::framing(&field, Axis::Z, 0.0, 256);
    assert!(s.min.x <= 8.0 && s.max.x >= 12.0 && s.min.y <= -2.0 && s.max.y >= 2.0);
    assert!(s.min.x > -10.0, "the far sphere is not framed: {s:?}");
    // Nothing crosses: a default 20 m square (plus margin).
    let empty = Slice::framing(&GravityField::new(), Axis::Y, 0.0, 64);
    assert!(empty.min.x < -10.0 && empty.max.x > 10.0);
}

/// A slice that cannot be drawn is an error before any sample: non-finite corners, a span
/// that overflows although both corners are finite, inverted or empty ranges, sizes out of
/// 1..=8192.
#[test]
fn invalid_slices_are_errors() {
    let field = GravityField::new();
    let good = Slice {
        axis: Axis::Y,
        offset: 0.0,
        min: Vec2::new(-1.0, -1.0),
        max: Vec2::new(1.0, 1.0),
        size: 8,
    };
    assert!(slice::render(&field, &good).is_ok());
    let with = |f: &dyn Fn(&mut Slice)| {
        let mut s = good;
        f(&mut s);
        slice::render(&field, &s).err().unwrap_or_default()
    };
    assert!(with(&|s| s.min.x = -3e38).is_empty()); // span 3e38 + 1: finite
    assert!(with(&|s| {
        s.min.x = -3e38;
        s.max.x = 3e38
    })
    .contains("overflows"));
    assert!(with(&|s| s.max.y = f32::NAN).contains("finite"));
    assert!(with(&|s| s.offset = f32::INFINITY).contains("finite"));
    assert!(with(&|s| s.max.x = -1.0).contains("u0 < u1"));
    assert!(with(&|s| s.size = 0).contains("1..=8192"));
    assert!(with(&|s| s.size = 8193).contains("1..=8192"));
}
