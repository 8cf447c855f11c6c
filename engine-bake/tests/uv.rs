//! Generated lightmap UVs: no two charts overlap, every triangle's texels (with the one-texel
//! reach of bilinear filtering) stay inside its chart's padded rectangle, texels are square and
//! the requested size in the world, planar regions are one chart each, and bad input is a
//! typed error.

mod common;

use common::{cuboid, quad};
use engine_bake::uv::{generate, LightmapLayout, UvError};
use engine_core::math::{Vec2, Vec3};

/// A level-like soup: a floor split into a 4 x 4 grid of quads, 30 boxes of assorted sizes and a
/// faceted sphere (a chart per facet).
fn level() -> Vec<[Vec3; 3]> {
    let mut t = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            let c = Vec3::new(i as f32 * 2.0 - 3.0, 0.0, j as f32 * 2.0 - 3.0);
            quad(&mut t, c, Vec3::X, Vec3::Z);
        }
    }
    for k in 0..30 {
        let s = 0.2 + (k % 5) as f32 * 0.3;
        cuboid(
            &mut t,
            Vec3::new(k as f32 * 0.7 - 10.0, s, (k % 7) as f32),
            Vec3::new(s, s * 0.5 + 0.1, s * 1.5),
        );
    }
    let (rings, segs) = (6, 10);
    let p = |r: u32, s: u32| {
        let th = std::f32::consts::PI * r as f32 / rings as f32;
        let ph = std::f32::consts::TAU * s as f32 / segs as f32;
        Vec3::new(th.sin() * ph.cos(), th.cos() + 3.0, th.sin() * ph.sin())
    };
    for r in 0..rings {
        for s in 0..segs {
            let (a, b, c, d) = (p(r, s), p(r + 1, s), p(r + 1, s + 1), p(r, s + 1));
            if r > 0 {
                t.push([a, b, d]);
            }
            if r + 1 < rings {
                t.push([b, c, d]);
            }
        }
    }
    t
}

fn area2(a: Vec2, b: Vec2, c: Vec2) -> f32 {
    ((b - a).perp_dot(c - a)).abs()
}

fn check(layout: &LightmapLayout, tris: &[[Vec3; 3]]) {
    let size = layout.size;
    // Rectangles inside the atlas and disjoint (brute force over pairs).
    for (i, a) in layout.charts.iter().enumerate() {
        assert!(
            a.min.x + a.size.x <= size.x && a.min.y + a.size.y <= size.y,
            "chart {i}"
        );
        for b in &layout.charts[i + 1..] {
            let apart = a.min.x + a.size.x <= b.min.x
                || b.min.x + b.size.x <= a.min.x
                || a.min.y + a.size.y <= b.min.y
                || b.min.y + b.size.y <= a.min.y;
            assert!(apart, "{a:?} overlaps {b:?}");
        }
    }
    // Every texel a triangle touches, and the texel beyond it that bilinear filtering reads,
    // lies in its chart's rectangle; every triangle is in exactly one chart.
    let mut chart_of = vec![None; tris.len()];
    for (c, chart) in layout.charts.iter().enumerate() {
        for &t in &chart.triangles {
            assert!(
                chart_of[t as usize].replace(c).is_none(),
                "triangle {t} twice"
            );
        }
    }
    for (i, uv) in layout.uv.iter().enumerate() {
        let Some(uv) = uv else {
            assert!(chart_of[i].is_none());
            continue;
        };
        let chart = &layout.charts[chart_of[i].expect("in a chart")];
        let lo = uv.iter().fold(Vec2::splat(f32::MAX), |a, b| a.min(*b));
        let hi = uv.iter().fold(Vec2::splat(f32::MIN), |a, b| a.max(*b));
        let (rmin, rmax) = (chart.min.as_vec2(), (chart.min + chart.size).as_vec2());
        assert!(
            (lo - 1.0).cmpge(rmin).all() && (hi + 1.0).cmple(rmax).all(),
            "triangle {i}: {lo}..{hi} not within {rmin}..{rmax} less a texel"
        );
        // Square texels of the stated size: the triangle's texel area is its world area times
        // the density squared (planar charts keep lengths).
        let t = tris[i];
        let world = (t[1] - t[0]).cross(t[2] - t[0]).length();
        let texels = area2(uv[0], uv[1], uv[2]);
        let d2 = layout.texels_per_metre * layout.texels_per_metre;
        assert!(
            (texels - world * d2).abs() <= 1e-3 * world * d2 + 1e-3,
            "triangle {i}: {texels} texels² for {world} m²"
        );
    }
}

#[test]
fn a_level_packs_without_overlap_inside_padded_charts() {
    let tris = level();
    let layout = generate(&tris, 16.0, 2, 4096).unwrap();
    assert_eq!(layout.texels_per_metre, 16.0);
    check(&layout, &tris);
    // The floor is one chart, each box face one; the sphere's quads between two rings are
    // planar (a symmetric trapezoid), so one chart each (40), and its 20 pole triangles one
    // each.
    assert_eq!(layout.charts.len(), 1 + 30 * 6 + 40 + 20);
    // The atlas is mostly used: over 40 % of its texels are in some chart's rectangle.
    let used: u64 = layout
        .charts
        .iter()
        .map(|c| c.size.x as u64 * c.size.y as u64)
        .sum();
    let total = layout.size.x as u64 * layout.size.y as u64;
    assert!(used * 10 > total * 4, "{used} of {total}");
}

#[test]
fn an_atlas_too_small_lowers_the_density_until_it_fits() {
    let tris = level();
    let layout = generate(&tris, 64.0, 2, 256).unwrap();
    assert!(layout.texels_per_metre < 64.0);
    assert!(layout.size.max_element() <= 256);
    check(&layout, &tris);
}

#[test]
fn degenerate_and_bad_input() {
    let mut tris = Vec::new();
    quad(&mut tris, Vec3::ZERO, Vec3::X, Vec3::Y);
    // A triangle with no area: no UVs, no chart.
    tris.push([Vec3::ZERO, Vec3::X, Vec3::X * 2.0]);
    let layout = generate(&tris, 8.0, 1, 64).unwrap();
    assert!(layout.uv[2].is_none());
    assert_eq!(layout.charts.len(), 1);
    check(&layout, &tris);
    assert_eq!(
        generate(&[[Vec3::NAN, Vec3::X, Vec3::Y]], 8.0, 1, 64),
        Err(UvError::NonFinite(0))
    );
    assert_eq!(generate(&tris, 0.0, 1, 64), Err(UvError::Density(0.0)));
    assert_eq!(generate(&tris, 8.0, 1, 8), Err(UvError::MaxSize(8)));
    // Nothing at all: an empty layout.
    let empty = generate(&[], 8.0, 1, 64).unwrap();
    assert!(empty.charts.is_empty());
}
