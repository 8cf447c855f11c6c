//! Environment queries against brute force on random meshes and adversarial points, and
//! against independent f64 references (closest point: on its triangle, residual orthogonal to
//! the reported feature; ray: on the plane, inside the edges, nothing earlier; sweep: touching
//! at t, clear just before), pseudo-normals on a closed mesh, multi-scene load/unload, baking
//! from a glTF scene. The BVH uses the default (Slow) preset.
//!
//! Checked against planted bugs in `env/tri.rs` (each fails `soup_equals_brute_force`, which
//! the brute-force comparison alone would not catch since both sides call the same function):
//! edge 2 reported as edge 1; an edge point 0.1% off its projection; ray t scaled by 1.001;
//! the sweep's contact t scaled by 0.99.

use engine_core::math::{Quat, Vec3};
use engine_physics::env::{BuildPreset, EnvironmentQueries, Feature, SceneGeometry};
use proptest::prelude::*;

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-5 * a.abs().max(b.abs()).max(1e-3)
}

use engine_physics::env::shapes::cube;

fn world(tris: Vec<[Vec3; 3]>) -> EnvironmentQueries {
    let mut env = EnvironmentQueries::new();
    // The preset the engine uses by default.
    env.add(SceneGeometry::from_triangles(
        tris,
        vec![],
        BuildPreset::default(),
    ));
    env
}

fn check_point(env: &EnvironmentQueries, p: Vec3, max: f32) -> Result<(), TestCaseError> {
    let a = env.closest_point(p, max);
    let b = env.closest_point_brute(p, max);
    match (a, b) {
        (None, None) => {}
        (Some(a), Some(b)) => {
            prop_assert!(
                a.triangle == b.triangle || close(a.distance, b.distance),
                "at {p}: {a:?} vs {b:?}"
            );
            prop_assert!(
                close(a.distance, b.distance),
                "at {p}: {} vs {}",
                a.distance,
                b.distance
            );
        }
        (a, b) => prop_assert!(false, "at {p}: {a:?} vs {b:?}"),
    }
    Ok(())
}

// Independent references in f64, written from the geometry rather than from `tri.rs` (whose
// functions both the BVH queries and their brute-force twins call, so comparing the two tests
// only the pruning).

type D3 = [f64; 3];

fn d3(v: Vec3) -> D3 {
    [v.x as f64, v.y as f64, v.z as f64]
}
fn sub(a: D3, b: D3) -> D3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: D3, b: D3) -> D3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn mul(a: D3, k: f64) -> D3 {
    [a[0] * k, a[1] * k, a[2] * k]
}
fn dot(a: D3, b: D3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: D3, b: D3) -> D3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn len(a: D3) -> f64 {
    dot(a, a).sqrt()
}

/// Barycentric coordinates of `q` (assumed in the plane) in triangle `t`.
fn bary(q: D3, t: [D3; 3]) -> [f64; 3] {
    let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    let nn = dot(n, n);
    let w = |a: D3, b: D3| dot(cross(sub(b, a), sub(q, a)), n) / nn;
    [w(t[1], t[2]), w(t[2], t[0]), w(t[0], t[1])]
}

/// Distance from `p` to segment ab.
fn seg_dist(p: D3, a: D3, b: D3) -> f64 {
    let ab = sub(b, a);
    let k = (dot(sub(p, a), ab) / dot(ab, ab)).clamp(0.0, 1.0);
    len(sub(p, add(a, mul(ab, k))))
}

/// Distance from `p` to triangle `t`: the plane when the projection is inside, else the
/// nearest edge.
fn tri_dist(p: D3, t: [D3; 3]) -> f64 {
    let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    let n = mul(n, 1.0 / len(n));
    let h = dot(sub(p, t[0]), n);
    let q = sub(p, mul(n, h));
    if bary(q, t).iter().all(|w| *w >= 0.0) {
        return h.abs();
    }
    seg_dist(p, t[0], t[1])
        .min(seg_dist(p, t[1], t[2]))
        .min(seg_dist(p, t[2], t[0]))
}

fn tri_of(env: &EnvironmentQueries, id: engine_physics::env::TriangleId) -> [D3; 3] {
    let t = env.scene(id.scene).unwrap().triangle(id.triangle);
    [d3(t[0]), d3(t[1]), d3(t[2])]
}

fn all_tris(env: &EnvironmentQueries) -> Vec<[D3; 3]> {
    env.scenes()
        .flat_map(|(_, g)| (0..g.triangle_count() as u32).map(move |i| g.triangle(i)))
        .map(|t| [d3(t[0]), d3(t[1]), d3(t[2])])
        .collect()
}

/// The closest point lies on its triangle and its residual is orthogonal to the feature it
/// reports: parallel to the normal on the face, perpendicular to the edge on an edge, and in
/// the vertex's region (against both edges) at a vertex. Its distance is no more than the f64
/// distance to any triangle (up to rounding of the point's scale).
fn check_closest_independently(env: &EnvironmentQueries, p: Vec3) -> Result<(), TestCaseError> {
    let Some(h) = env.closest_point(p, f32::INFINITY) else {
        return Ok(());
    };
    let t = tri_of(env, h.triangle);
    let (pp, q) = (d3(p), d3(h.point));
    let r = sub(pp, q);
    // f32 positions: a few units in the last place of the largest coordinate involved.
    let scale = 1.0 + t.iter().chain([&pp]).map(|v| len(*v)).fold(0.0, f64::max);
    let tol = 1e-6 * scale;
    let off = tri_dist(q, t);
    prop_assert!(off <= tol, "{q:?} is {off} off its triangle");
    prop_assert!((len(r) - h.distance as f64).abs() <= tol);
    let edge = |k: usize| sub(t[(k + 1) % 3], t[k]);
    // f32 barycentrics lose accuracy in proportion to how thin the triangle is: the position
    // of the foot within the plane is good to `tol` times (longest edge)² / (2 · area).
    let longest = (0..3).map(|k| len(edge(k))).fold(0.0, f64::max);
    let twice_area = len(cross(edge(0), sub(t[2], t[0])));
    let thin = (longest * longest / twice_area.max(1e-30)).max(1.0);
    let tol = tol * thin;
    match h.feature {
        Feature::Face => {
            let n = cross(edge(0), sub(t[2], t[0]));
            let across = len(cross(r, n)) / len(n);
            prop_assert!(
                across <= tol,
                "face residual not along the normal: {across}"
            );
        }
        Feature::Edge(k) => {
            let e = edge(k as usize);
            let along = dot(r, e) / len(e);
            prop_assert!(along.abs() <= tol, "edge residual along the edge: {along}");
        }
        Feature::Vertex(k) => {
            let k = k as usize;
            prop_assert!(len(sub(q, t[k])) <= tol, "vertex point not the vertex");
            for o in [(k + 1) % 3, (k + 2) % 3] {
                let e = sub(t[o], t[k]);
                prop_assert!(dot(r, e) / len(e) <= tol, "residual into the triangle");
            }
        }
    }
    let best = all_tris(env)
        .into_iter()
        .map(|t| tri_dist(pp, t))
        .fold(f64::INFINITY, f64::min);
    prop_assert!(
        h.distance as f64 <= best + tol,
        "{} > f64 {best}",
        h.distance
    );
    Ok(())
}

/// A ray hit lies on its triangle's plane inside its edges, and no triangle is hit (by more
/// than rounding) before it, by an f64 plane intersection of every triangle.
fn check_ray_independently(
    env: &EnvironmentQueries,
    o: Vec3,
    d: Vec3,
) -> Result<(), TestCaseError> {
    let hit = env.ray_cast(o, d, 1e6);
    let (oo, dd) = (d3(o), d3(d));
    let scale = 1.0 + len(oo);
    let mut first = f64::INFINITY;
    for t in all_tris(env) {
        let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
        let den = dot(dd, n);
        if den.abs() < 1e-12 * len(n) {
            continue;
        }
        let s = dot(sub(t[0], oo), n) / den;
        // Only clear hits count here (inside by a margin), so rounding at edges is no miss.
        if s >= 0.0 && bary(add(oo, mul(dd, s)), t).iter().all(|w| *w >= 1e-4) {
            first = first.min(s);
        }
    }
    match hit {
        Some(h) => {
            let t = tri_of(env, h.triangle);
            let q = add(oo, mul(dd, h.t as f64));
            let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
            let off = dot(sub(q, t[0]), n) / len(n);
            // f32 t: the error grows as the ray grazes the plane (1 / |cos|) and as the
            // triangle thins ((longest edge)² / (2 · area)).
            let grazing = 1.0 / (dot(dd, n).abs() / len(n)).max(1e-3);
            let longest = (0..3)
                .map(|k| len(sub(t[(k + 1) % 3], t[k])))
                .fold(0.0, f64::max);
            let thin = (longest * longest / len(n).max(1e-30)).max(1.0);
            let scale = (scale + t.iter().map(|v| len(*v)).fold(0.0, f64::max)) * grazing * thin;
            prop_assert!(off.abs() <= 1e-6 * scale, "hit {off} off its plane");
            let outside = tri_dist(q, t);
            prop_assert!(
                outside <= 1e-6 * scale,
                "hit {outside} outside its triangle"
            );
            prop_assert!(
                h.t as f64 <= first + 1e-6 * scale,
                "an earlier hit at {first} than {}",
                h.t
            );
        }
        None => prop_assert!(first.is_infinite(), "missed a hit at {first}"),
    }
    Ok(())
}

/// At the returned t the sphere touches (its centre is `r` from the nearest triangle) and just
/// before it nothing is closer than `r`.
fn check_sweep_independently(
    env: &EnvironmentQueries,
    p: Vec3,
    d: Vec3,
    r: f32,
) -> Result<(), TestCaseError> {
    let Some(h) = env.sphere_sweep(p, r, d, 50.0) else {
        return Ok(());
    };
    let tris = all_tris(env);
    let dist_at = |t: f64| {
        let c = add(d3(p), mul(d3(d), t));
        tris.iter()
            .map(|tr| tri_dist(c, *tr))
            .fold(f64::INFINITY, f64::min)
    };
    let scale = 1.0 + len(d3(p));
    let at = dist_at(h.t as f64);
    if h.t > 0.0 {
        prop_assert!(
            (at - r as f64).abs() <= 1e-4 * scale,
            "at t {} the distance is {at}, not {r}",
            h.t
        );
        let before = dist_at((h.t as f64 - 1e-3).max(0.0));
        prop_assert!(
            before >= r as f64 - 1e-4 * scale,
            "already {before} < {r} just before t {}",
            h.t
        );
    } else {
        prop_assert!(
            at <= r as f64 + 1e-4 * scale,
            "t = 0 but not touching: {at}"
        );
    }
    Ok(())
}

fn check_all(env: &EnvironmentQueries, p: Vec3, d: Vec3) -> Result<(), TestCaseError> {
    check_closest_independently(env, p)?;
    check_ray_independently(env, p, d)?;
    for r in [0.05f32, 0.3] {
        check_sweep_independently(env, p, d, r)?;
    }
    check_point(env, p, f32::INFINITY)?;
    check_point(env, p, 0.5)?;
    let (a, b) = (env.ray_cast(p, d, 1e6), env.ray_cast_brute(p, d, 1e6));
    match (a, b) {
        (None, None) => {}
        (Some(a), Some(b)) => prop_assert!(
            a.triangle == b.triangle || close(a.t, b.t),
            "ray {p} {d}: {a:?} vs {b:?}"
        ),
        (a, b) => prop_assert!(false, "ray {p} {d}: {a:?} vs {b:?}"),
    }
    prop_assert_eq!(env.ray_any(p, d, 1e6), b.is_some());
    for r in [0.05f32, 0.3] {
        let (a, b) = (
            env.sphere_sweep(p, r, d, 50.0),
            env.sphere_sweep_brute(p, r, d, 50.0),
        );
        match (a, b) {
            (None, None) => {}
            (Some(a), Some(b)) => prop_assert!(
                a.triangle == b.triangle || close(a.t, b.t),
                "sweep {p} {d} r {r}: {a:?} vs {b:?}"
            ),
            (a, b) => prop_assert!(false, "sweep {p} {d} r {r}: {a:?} vs {b:?}"),
        }
        prop_assert_eq!(env.overlap(p, r), env.overlap_brute(p, r));
    }
    Ok(())
}

fn v3() -> impl Strategy<Value = Vec3> {
    (-5.0f32..5.0, -5.0f32..5.0, -5.0f32..5.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn dir() -> impl Strategy<Value = Vec3> {
    v3().prop_filter("a direction", |v| v.length() > 0.1)
        .prop_map(|v| v.normalize())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(200)))]

    /// Triangle soups: random points, and points exactly on vertices and edge midpoints.
    #[test]
    fn soup_equals_brute_force(
        tris in proptest::collection::vec((v3(), v3(), v3()), 1..200),
        p in v3(),
        d in dir(),
        pick in 0usize..1000,
        offset in prop_oneof![Just(Vec3::ZERO), Just(Vec3::splat(1e4)), Just(Vec3::new(-3e5, 2e5, 1e5))],
    ) {
        let tris: Vec<[Vec3; 3]> = tris.into_iter().map(|(a, b, c)| [a + offset, b + offset, c + offset]).collect();
        let env = world(tris.clone());
        check_all(&env, p + offset, d)?;
        let t = tris[pick % tris.len()];
        check_all(&env, t[pick % 3], d)?;
        check_all(&env, (t[0] + t[1]) * 0.5, d)?;
        // Far away.
        check_all(&env, p * 1000.0 + offset, d)?;
    }

    /// Closed meshes (boxes), points inside and outside, on faces, edges and corners.
    #[test]
    fn closed_meshes_equal_brute_force(
        boxes in proptest::collection::vec((v3(), (0.1f32..2.0, 0.1f32..2.0, 0.1f32..2.0)), 1..8),
        p in v3(),
        d in dir(),
    ) {
        let mut tris = Vec::new();
        for (c, (x, y, z)) in &boxes {
            tris.extend(cube(*c, Vec3::new(*x, *y, *z)));
        }
        let env = world(tris);
        check_all(&env, p, d)?;
        let (c, (x, y, z)) = boxes[0];
        for q in [c, c + Vec3::new(x, 0.0, 0.0), c + Vec3::new(x, y, 0.0), c + Vec3::new(x, y, z)] {
            check_all(&env, q, d)?;
        }
    }
}

#[test]
fn pseudo_normals_tell_inside_from_outside() {
    // Bærentzen & Aanæs: on a closed mesh, (p - closest) . pseudo-normal > 0 exactly when p is
    // outside, whichever feature the closest point is on.
    let env = world(cube(Vec3::ZERO, Vec3::new(1.0, 2.0, 0.5)));
    let mut seen = std::collections::HashSet::new();
    let mut k = 0u32;
    for x in -12..=12 {
        for y in -12..=12 {
            for z in -12..=12 {
                let p = Vec3::new(x as f32 * 0.13, y as f32 * 0.21, z as f32 * 0.07);
                let inside = p.x.abs() < 1.0 && p.y.abs() < 2.0 && p.z.abs() < 0.5;
                let h = env.closest_point(p, f32::INFINITY).unwrap();
                if h.distance < 1e-4 {
                    continue;
                }
                let side = (p - h.point).dot(h.normal);
                assert_eq!(side < 0.0, inside, "at {p}: {h:?}");
                seen.insert(std::mem::discriminant(&h.feature));
                k += 1;
            }
        }
    }
    assert!(k > 10_000);
    assert_eq!(seen.len(), 3, "faces, edges and corners were all exercised");
    // A corner's pseudo-normal of a cube is the diagonal.
    let h = env
        .closest_point(Vec3::new(3.0, 4.0, 2.5), f32::INFINITY)
        .unwrap();
    assert!(matches!(h.feature, Feature::Vertex(_)));
    assert!(
        (h.normal - Vec3::ONE.normalize()).length() < 1e-5,
        "{}",
        h.normal
    );
}

#[test]
fn empty_single_degenerate_and_bad_input() {
    let empty = EnvironmentQueries::new();
    assert!(empty.closest_point(Vec3::ZERO, f32::INFINITY).is_none());
    assert!(empty.ray_cast(Vec3::ZERO, Vec3::X, 10.0).is_none());
    assert!(empty.sphere_sweep(Vec3::ZERO, 1.0, Vec3::X, 10.0).is_none());
    assert!(empty.overlap(Vec3::ZERO, 10.0).is_empty());
    // Degenerate triangles are filtered at bake time, counted, never returned.
    let a = Vec3::ZERO;
    let g = SceneGeometry::from_triangles(
        vec![
            [a, Vec3::X, Vec3::Y],
            [a, a, Vec3::X],
            [a, Vec3::X, Vec3::X * 2.0],
            [a, Vec3::NAN, Vec3::Y],
            [a, Vec3::X * 1e-20, Vec3::Y * 1e-20],
        ],
        vec![],
        BuildPreset::Fast,
    );
    assert_eq!((g.triangle_count(), g.filtered), (1, 4));
    let mut env = EnvironmentQueries::new();
    env.add(g);
    let h = env
        .closest_point(Vec3::new(0.25, 0.25, 1.0), f32::INFINITY)
        .unwrap();
    assert_eq!(
        (h.point, h.distance, h.feature),
        (Vec3::new(0.25, 0.25, 0.0), 1.0, Feature::Face)
    );
    assert!(
        env.closest_point(Vec3::new(0.25, 0.25, 1.0), 0.5).is_none(),
        "beyond max distance"
    );
    // NaN or infinite input: no answer, no panic.
    assert!(env.closest_point(Vec3::NAN, 1.0).is_none());
    assert!(env.ray_cast(Vec3::ZERO, Vec3::ZERO, 1.0).is_none());
    assert!(env.ray_cast(Vec3::INFINITY, Vec3::X, 1.0).is_none());
    assert!(env
        .sphere_sweep(Vec3::ZERO, f32::NAN, Vec3::X, 1.0)
        .is_none());
    assert!(env.overlap(Vec3::ZERO, -1.0).is_empty());
}

#[test]
fn scenes_load_and_unload_without_touching_others() {
    let mut env = EnvironmentQueries::new();
    let a = env.add(SceneGeometry::from_triangles(
        cube(Vec3::ZERO, Vec3::ONE),
        vec![],
        BuildPreset::Fast,
    ));
    let b = env.add(SceneGeometry::from_triangles(
        cube(Vec3::new(10.0, 0.0, 0.0), Vec3::ONE),
        vec![],
        BuildPreset::Fast,
    ));
    let p = Vec3::new(7.0, 0.0, 0.0);
    assert_eq!(
        env.closest_point(p, f32::INFINITY).unwrap().triangle.scene,
        b
    );
    let before = env.scene(a).unwrap().triangle(0);
    assert!(env.remove(b).is_some());
    let h = env.closest_point(p, f32::INFINITY).unwrap();
    assert_eq!((h.triangle.scene, h.distance), (a, 6.0));
    assert_eq!(
        env.scene(a).unwrap().triangle(0),
        before,
        "scene a untouched"
    );
    assert!(env.remove(b).is_none());
    // A scene built on another thread.
    let handle = EnvironmentQueries::build_in_background(
        cube(Vec3::new(0.0, 0.0, 5.0), Vec3::ONE),
        vec![],
        BuildPreset::Fast,
    );
    let c = env.add(handle.join().unwrap());
    assert_eq!(c, b, "the freed slot is reused");
    assert_eq!(
        env.closest_point(Vec3::new(0.0, 0.0, 3.5), f32::INFINITY)
            .unwrap()
            .triangle
            .scene,
        c
    );
}

#[test]
fn baked_from_a_gltf_scene_with_sources() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../test-assets/gltf/BoxTextured/BoxTextured.gltf"
    );
    let asset = engine_core::gltf::load_file(path).unwrap();
    let scene = asset.main_scene().unwrap();
    let g = SceneGeometry::from_scene(&asset, scene, BuildPreset::Fast);
    assert_eq!(g.triangle_count(), 12);
    let mut env = EnvironmentQueries::new();
    env.add(g);
    // The box is a unit cube at the origin (its node transform applied).
    let h = env
        .closest_point(Vec3::new(0.0, 3.0, 0.0), f32::INFINITY)
        .unwrap();
    assert!((h.distance - 2.5).abs() < 1e-5, "{h:?}");
    let src = env
        .scene(h.triangle.scene)
        .unwrap()
        .source(h.triangle.triangle);
    let node = &scene.nodes[src.node];
    assert_eq!(node.mesh, Some(src.mesh));
    assert_eq!(
        src.material,
        asset.meshes[src.mesh].primitives[src.primitive].material
    );
    let _ = Quat::IDENTITY;
}

/// Cases a property test runs: `default`, or `PROPTEST_CASES` when set (for long runs by hand).
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The Slow preset pre-splits large triangles' boxes, so a triangle can sit in several BVH
/// leaves; every query must still report it once, under its input index.
#[test]
fn split_leaves_report_each_triangle_once_by_input_index() {
    // A few long diagonal slivers over many small triangles: the case pre-splitting is made
    // for (a diagonal's box is mostly empty, halving it halves the box area).
    let mut tris = Vec::new();
    for k in 0..4 {
        let z = 2.0 + k as f32;
        tris.push([
            Vec3::new(-100.0, -100.0, z),
            Vec3::new(100.0, 100.0, z),
            Vec3::new(99.0, 101.0, z),
        ]);
    }
    for i in 0..200 {
        let c = Vec3::new(
            (i % 20) as f32 * 5.0 - 50.0,
            (i / 20) as f32 * 5.0 - 25.0,
            1.0,
        );
        tris.push([c, c + Vec3::X * 0.3, c + Vec3::Y * 0.3]);
    }
    let g = SceneGeometry::from_triangles(tris.clone(), vec![], BuildPreset::Slow);
    assert!(
        g.leaf_entries() > g.triangle_count(),
        "this scene must exercise split leaves ({} entries, {} triangles)",
        g.leaf_entries(),
        g.triangle_count()
    );
    assert_eq!(g.triangle_count(), tris.len());
    // Ids are input indices: triangle(i) and source(i) are the i-th input.
    for (i, t) in tris.iter().enumerate() {
        assert_eq!(g.triangle(i as u32), *t);
        assert_eq!(g.source(i as u32).index, i as u32);
    }
    let mut env = EnvironmentQueries::new();
    env.add(g);
    // A sphere holding everything returns every id exactly once.
    let all = env.overlap(Vec3::ZERO, 1e4);
    let ids: Vec<u32> = all.iter().map(|t| t.triangle).collect();
    assert_eq!(ids, (0..tris.len() as u32).collect::<Vec<_>>());
    // A ray straight down onto the slivers' middle hits the top one (input index 3, z = 5).
    let hit = env
        .ray_cast(Vec3::new(-0.25, 0.25, 50.0), -Vec3::Z, 1e3)
        .unwrap();
    assert!((hit.point.z - 5.0).abs() < 1e-4, "{:?}", hit.point);
    assert_eq!(hit.triangle.triangle, 3);
    // A point beside a sliver's far end is closest to that sliver.
    let c = env
        .closest_point(Vec3::new(99.5, 100.5, 6.0), 10.0)
        .unwrap();
    assert_eq!(c.triangle.triangle, 3);
    assert!((c.distance - 1.0).abs() < 1e-4, "{}", c.distance);
}

/// Exactness at level scale, with the default (Slow) preset: a 10^4-triangle terrain with a
/// field of boxes standing on it (thin walls, many coincident edges and vertices), and a
/// 10^5-triangle terrain; points near the surface and far from it. Every query is checked
/// against brute force and against the independent f64 references.
#[test]
fn level_sized_meshes_equal_brute_force_and_the_f64_reference() {
    use engine_physics::env::shapes::terrain;
    let mut r = 0x9e37_79b9_7f4a_7c15u64;
    let mut f = move || {
        r = r
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((r >> 40) as f32) / (1u64 << 24) as f32
    };
    // 10^4: terrain 100 m square plus 40 boxes, some of them 2 cm thin walls, sharing edges.
    let tris = engine_physics::env::shapes::boxes_on_terrain(70);
    let n_small = tris.len();
    assert!(n_small > 10_000, "{n_small}");
    let env = world(tris);
    let mut checked = 0;
    for i in 0..60 {
        let near = i % 2 == 0;
        let p = Vec3::new(
            f() * 100.0,
            if near {
                f() * 3.0 - 1.0
            } else {
                20.0 + f() * 200.0
            },
            f() * 100.0,
        );
        let d = Vec3::new(f() - 0.5, f() - 0.5, f() - 0.5).normalize();
        check_all(&env, p, d).unwrap();
        checked += 1;
    }
    // 10^5: fewer points (each independent check is a pass over every triangle in f64).
    let big = terrain(224, 100.0);
    assert!(big.len() > 100_000);
    let env = world(big);
    for i in 0..6 {
        let p = Vec3::new(
            f() * 100.0,
            if i % 2 == 0 { 0.5 } else { 50.0 },
            f() * 100.0,
        );
        let d = Vec3::new(f() - 0.5, -0.5 - f(), f() - 0.5).normalize();
        check_all(&env, p, d).unwrap();
        checked += 1;
    }
    assert_eq!(checked, 66);
}
