//! The gravity field: the spatial index against a linear scan, cost model, tiers and toggles
//! with every shape kind.

use engine_core::math::{Quat, Vec2, Vec3};
use engine_physics::gravity::{
    Applied, Faces, GravityField, GravitySource, LSide, Shape, SourceId, Tier,
};

/// A small deterministic generator (tests must not depend on a seed drawn at run time).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.next()
    }
}

fn random_shape(r: &mut Lcg) -> Shape {
    match (r.next() * 5.0) as u32 {
        0 => Shape::Sphere {
            inner_falloff: 0.0,
            inner: 0.5,
            outer: r.range(1.0, 3.0),
            outer_falloff: r.range(3.0, 6.0),
        },
        1 => Shape::Box {
            half: Vec3::new(r.range(0.5, 3.0), r.range(0.5, 3.0), r.range(0.5, 3.0)),
            inner: 0.2,
            inner_falloff: 0.5,
            outer: r.range(0.0, 1.0),
            outer_falloff: r.range(1.0, 3.0),
            faces: Faces((r.next() * 64.0) as u8),
        },
        2 => Shape::FinitePlane {
            half: Vec2::new(r.range(1.0, 4.0), r.range(1.0, 4.0)),
            range: r.range(1.0, 3.0),
        },
        3 => Shape::Cylinder {
            radius: r.range(0.5, 2.0),
            half_height: r.range(1.0, 4.0),
            outer: r.range(0.0, 1.0),
            outer_falloff: r.range(1.0, 3.0),
            caps: r.next() < 0.5,
        },
        4 => Shape::LShape {
            radius: r.range(0.5, 2.0),
            floor: r.range(1.0, 4.0),
            wall: r.range(1.0, 4.0),
            half_depth: r.range(1.0, 3.0),
            range: r.range(0.5, 3.0),
            side: if r.next() < 0.5 {
                LSide::Inside
            } else {
                LSide::Outside
            },
        },
        _ => unreachable!("five kinds"),
    }
}

fn random_field(n: usize, seed: u64) -> GravityField {
    let mut r = Lcg(seed);
    let mut sources: Vec<GravitySource> = (0..n)
        .map(|_| {
            let mut s = GravitySource::new(random_shape(&mut r), r.range(-12.0, 12.0)).at(
                Vec3::new(
                    r.range(-40.0, 40.0),
                    r.range(-40.0, 40.0),
                    r.range(-40.0, 40.0),
                ),
                Quat::from_euler(
                    engine_core::math::EulerRot::XYZ,
                    r.range(-3.0, 3.0),
                    r.range(-3.0, 3.0),
                    r.range(-3.0, 3.0),
                ),
            );
            if r.next() < 0.2 {
                s.tier = Tier::LastResort;
            }
            s.enabled = r.next() < 0.9;
            s
        })
        .collect();
    // Two infinite last-resort planes covering x < -30 and z < -30 (rotated so +Y maps to
    // +X and +Z), leaving the rest of space to the bounded sources and the global gravity.
    for rot in [
        Quat::from_rotation_z(-std::f32::consts::FRAC_PI_2),
        Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
    ] {
        let up = rot * Vec3::Y;
        sources.push(
            GravitySource::new(Shape::Plane { range: 10.0 }, 3.0)
                .at(-up * 40.0, rot)
                .last_resort(),
        );
    }
    GravityField::from_sources(sources, Some(Vec3::new(0.0, -1.0, 0.0)))
}

#[test]
fn index_equals_linear_scan_on_a_thousand_mixed_sources() {
    let field = random_field(1000, 7);
    let mut r = Lcg(99);
    let mut seen = [0usize; 4];
    for _ in 0..5_000 {
        let p = Vec3::new(
            r.range(-50.0, 50.0),
            r.range(-50.0, 50.0),
            r.range(-50.0, 50.0),
        );
        let a = field.sample(p, Vec3::Z);
        let b = field.sample_linear(p, Vec3::Z);
        assert_eq!((a.tier, a.applying), (b.tier, b.applying), "at {p}");
        // Same terms summed in another order: equal to rounding.
        assert!(
            (a.acceleration - b.acceleration).length() <= 1e-4 * (1.0 + b.acceleration.length()),
            "at {p}: {} vs {}",
            a.acceleration,
            b.acceleration
        );
        seen[a.tier as usize] += 1;
    }
    // The points exercised every tier that this field can produce.
    assert!(seen[Applied::Normal as usize] > 100, "{seen:?}");
    assert!(seen[Applied::LastResort as usize] > 100, "{seen:?}");
    assert!(seen[Applied::Global as usize] > 0, "{seen:?}");
}

#[test]
fn a_point_inside_two_of_a_thousand_sources_evaluates_about_two() {
    // A 10 x 10 x 10 lattice of spheres 10 m apart with a 6 m region: a point between two
    // neighbours is inside exactly those two.
    let mut sources = Vec::new();
    for i in 0..1000 {
        let c = Vec3::new((i % 10) as f32, ((i / 10) % 10) as f32, (i / 100) as f32) * 10.0;
        sources.push(GravitySource::new(Shape::solid_sphere(2.0, 6.0), 9.81).at(c, Quat::IDENTITY));
    }
    let field = GravityField::from_sources(sources, None);
    let p = Vec3::new(45.0, 40.0, 40.0);
    let s = field.sample(p, Vec3::Y);
    assert_eq!(s.applying, 2);
    assert!(
        s.acceleration.length() < 1e-4,
        "equal and opposite: {}",
        s.acceleration
    );
    // Candidates are those whose bounding cube contains the point: the two, nothing else.
    assert_eq!(field.candidates(p), 2);
    // A point in the gap between lattice rows touches no bounds at all.
    assert_eq!(field.candidates(Vec3::new(-7.0, -7.0, -7.0)), 0);
}

#[test]
fn toggles_hand_regions_between_tiers_without_a_rebuild() {
    let mut f = GravityField::new();
    let cube = f.add(GravitySource::new(
        Shape::Box {
            half: Vec3::splat(2.0),
            inner: 0.5,
            inner_falloff: 1.0,
            outer: 1.0,
            outer_falloff: 3.0,
            faces: Faces::ALL,
        },
        9.81,
    ));
    let ledge = f.add(
        GravitySource::new(
            Shape::LShape {
                radius: 1.0,
                floor: 5.0,
                wall: 5.0,
                half_depth: 5.0,
                range: 2.0,
                side: LSide::Outside,
            },
            5.0,
        )
        .at(Vec3::new(0.0, 1.0, 0.0), Quat::IDENTITY)
        .last_resort(),
    );
    f.global = Some(Vec3::new(0.0, -2.0, 0.0));
    let p = Vec3::new(-1.0, 3.5, 0.0); // 1.5 above the cube; 1.5 above the ledge's top
    assert_eq!(f.sample_with_sources(p, Vec3::Y).1, vec![cube]);
    assert!(f.set_enabled(cube, false));
    let (s, ids) = f.sample_with_sources(p, Vec3::Y);
    assert_eq!((s.tier, ids), (Applied::LastResort, vec![ledge]));
    // The ledge's top at y = 2 in world; 1.5 above it with range 2: 5 * (1 - 1.5/2) = 1.25.
    assert!((s.acceleration - Vec3::new(0.0, -1.25, 0.0)).length() < 1e-5);
    assert!(f.set_enabled(ledge, false));
    let s = f.sample(p, Vec3::Y);
    assert_eq!(
        (s.tier, s.acceleration),
        (Applied::Global, Vec3::new(0.0, -2.0, 0.0))
    );
    assert!(f.set_enabled(cube, true));
    assert_eq!(f.sample(p, Vec3::Y).tier, Applied::Normal);
    // Moving a source rebuilds the index: the cube now lives elsewhere.
    assert!(f.set_transform(cube, Vec3::new(100.0, 0.0, 0.0), Quat::IDENTITY));
    assert_eq!(f.sample(p, Vec3::Y).tier, Applied::Global);
    assert_eq!(
        f.sample_with_sources(Vec3::new(100.0, 3.5, 0.0), Vec3::Y).1,
        vec![cube]
    );
    assert!(!f.set_transform(SourceId(7), Vec3::ZERO, Quat::IDENTITY));
}

#[test]
fn degenerate_points_are_finite_and_keep_up() {
    // Points where directions are undefined: sphere centre, box centre (all faces tie),
    // a cylinder's axis with radius 0, an L's axis, and two cancelling sources.
    let mut f = GravityField::new();
    f.add(GravitySource::new(Shape::solid_sphere(1.0, 2.0), 9.81));
    let s = f.sample(Vec3::ZERO, Vec3::X);
    assert_eq!((s.acceleration, s.up), (Vec3::ZERO, Vec3::X));

    let mut f = GravityField::new();
    f.add(GravitySource::new(
        Shape::Box {
            half: Vec3::ONE,
            inner: 0.0,
            inner_falloff: 1.0,
            outer: 0.0,
            outer_falloff: 0.0,
            faces: Faces::ALL,
        },
        9.81,
    ));
    // The centre is 1 from every face: at the inner falloff edge, zero magnitude, applies.
    let s = f.sample(Vec3::ZERO, Vec3::Z);
    assert_eq!(
        (s.tier, s.acceleration, s.up),
        (Applied::Normal, Vec3::ZERO, Vec3::Z)
    );
    // Just off the centre on the +X/+Y diagonal: tie broken toward +X, deterministic.
    let s = f.sample(Vec3::new(0.5, 0.5, 0.0), Vec3::Z);
    assert!(
        s.acceleration.x > 0.0 && s.acceleration.y == 0.0,
        "{}",
        s.acceleration
    );

    let mut f = GravityField::new();
    f.add(GravitySource::new(
        Shape::LShape {
            radius: 1.0,
            floor: 1.0,
            wall: 1.0,
            half_depth: 1.0,
            range: 1.0,
            side: LSide::Inside,
        },
        9.81,
    ));
    let s = f.sample(Vec3::ZERO, Vec3::NEG_Y);
    assert_eq!((s.acceleration, s.up), (Vec3::ZERO, Vec3::NEG_Y));

    let mut f = GravityField::new();
    for strength in [9.81, -9.81] {
        f.add(GravitySource::new(Shape::Plane { range: 10.0 }, strength));
    }
    let s = f.sample(Vec3::new(0.0, 3.0, 0.0), Vec3::new(0.0, 0.0, -3.0));
    assert_eq!(s.applying, 2);
    assert_eq!((s.acceleration, s.up), (Vec3::ZERO, Vec3::NEG_Z));
}

#[test]
fn rotation_is_honoured_by_a_box() {
    // A box rotated 45 degrees about Y: a point along the box's own +X axis, 1.5 past the
    // face, is pulled back along that axis.
    let rot = Quat::from_rotation_y(std::f32::consts::FRAC_PI_4);
    let mut f = GravityField::new();
    f.add(
        GravitySource::new(
            Shape::Box {
                half: Vec3::new(2.0, 1.0, 1.0),
                inner: 0.0,
                inner_falloff: 0.0,
                outer: 2.0,
                outer_falloff: 4.0,
                faces: Faces::ALL,
            },
            9.81,
        )
        .at(Vec3::new(5.0, 0.0, 0.0), rot),
    );
    let axis = rot * Vec3::X;
    let s = f.sample(Vec3::new(5.0, 0.0, 0.0) + axis * 3.5, Vec3::Y);
    assert!(
        (s.acceleration + axis * 9.81).length() < 1e-4,
        "{}",
        s.acceleration
    );
    // In world X, the same distance from the centre is past a rotated corner region, not
    // straight along -X.
    let s = f.sample(Vec3::new(8.5, 0.0, 0.0), Vec3::Y);
    assert!(s.acceleration.z.abs() > 0.1, "{}", s.acceleration);
}

/// `up` is a unit vector whatever the magnitudes: a sum whose components are finite but whose
/// length overflows f32 (it gave up = 0), and a huge previous up (it was replaced by +Y).
#[test]
fn up_is_a_unit_vector_even_where_lengths_overflow() {
    let mut f = GravityField::new();
    // Two planes pulling along -X and -Y with 3e38 m/s² each: |sum| = 4.2e38 > f32::MAX.
    f.add(GravitySource::new(Shape::Plane { range: 10.0 }, 3e38).at(
        Vec3::ZERO,
        Quat::from_rotation_z(-std::f32::consts::FRAC_PI_2),
    ));
    f.add(GravitySource::new(Shape::Plane { range: 10.0 }, 3e38));
    let s = f.sample(Vec3::new(-1.0, -1.0, 0.0), Vec3::Z);
    assert_eq!(s.applying, 2);
    assert!(s.acceleration.is_finite(), "{}", s.acceleration);
    let expected = Vec3::new(1.0, 1.0, 0.0).normalize();
    assert!((s.up - expected).length() < 1e-6, "{}", s.up);
    assert!((s.up.length() - 1.0).abs() < 1e-6);
    // Same through the linear reference.
    let l = f.sample_linear(Vec3::new(-1.0, -1.0, 0.0), Vec3::Z);
    assert!((l.up - expected).length() < 1e-6, "{}", l.up);
    // No source: the previous up, normalised even when its length overflows.
    let empty = GravityField::new();
    let s = empty.sample(Vec3::ZERO, Vec3::new(1e30, 0.0, 1e30));
    assert!(
        (s.up - Vec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-6,
        "{}",
        s.up
    );
    let s = empty.sample(Vec3::ZERO, Vec3::new(1e-40, 0.0, 0.0));
    assert_eq!(s.up, Vec3::X);
    for bad in [Vec3::ZERO, Vec3::NAN, Vec3::new(f32::INFINITY, 0.0, 0.0)] {
        assert_eq!(empty.sample(Vec3::ZERO, bad).up, Vec3::Y, "{bad}");
    }
}
