//! Lightmap UVs for meshes that have no TEXCOORD_1: planar charts packed into one atlas.
//!
//! Charts: triangles that share an edge and lie in one plane (normals within 1°, each vertex
//! within 1 mm of the chart's plane) are flood-filled into a chart and projected onto that
//! plane, which keeps lengths: a chart's texels are square in the world at the scene's texel
//! density. A factory level is mostly walls, floors and boxes, so its charts are large; a
//! curved surface falls apart into one chart per triangle (correct, but with seams and wasted
//! padding — an unwrapper that cuts curved surfaces into few charts, as xatlas does, would do
//! better, and is not built).
//!
//! Groups: with [`generate_grouped`], charts never cross from one group (one primitive of one
//! node) to another, so each drawn primitive's UVs come from its own charts; a group whose
//! triangles all carry authored lightmap UVs (glTF TEXCOORD_1) is one chart laid out as
//! authored, scaled to the density by its world area over its UV area, and placed in the atlas
//! by an affine map (`Chart::uv1_transform`) that the renderer applies to TEXCOORD_1 — the
//! author's charts must not overlap in UV space (nothing checks that).
//!
//! Packing: each chart's rectangle grows by `padding` texels on every side (bilinear filtering
//! reads one texel beyond a triangle; dilation fills the padding), and the rectangles are
//! shelf-packed tallest first into an atlas whose width is the power of two that makes it
//! roughly square. An atlas that would exceed `max_size` on a side is retried at 0.8× the
//! density until it fits (the density used is returned).

use std::collections::HashMap;

use engine_core::math::{UVec2, Vec2, Vec3, Vec4};

/// A chart: its triangles and its rectangle in the atlas (texels, padding included).
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    pub triangles: Vec<u32>,
    pub min: UVec2,
    pub size: UVec2,
    /// The group its triangles belong to.
    pub group: u32,
    /// For a chart laid out from authored TEXCOORD_1: `(scale.x, scale.y, offset.x,
    /// offset.y)` taking TEXCOORD_1 to the atlas (0..1 over the atlas).
    pub uv1_transform: Option<Vec4>,
}

/// An atlas layout.
#[derive(Debug, Clone, PartialEq)]
pub struct LightmapLayout {
    /// The atlas in texels.
    pub size: UVec2,
    /// Per triangle, its corners in texels (None for a triangle with no area).
    pub uv: Vec<Option<[Vec2; 3]>>,
    pub charts: Vec<Chart>,
    /// Texels per metre used (the requested density or less, when the atlas had to shrink).
    pub texels_per_metre: f32,
    pub padding: u32,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UvError {
    #[error("triangle {0}: a corner is not finite")]
    NonFinite(usize),
    #[error("texel density {0} (texels per metre: finite and above 0)")]
    Density(f32),
    #[error("atlas size limit {0} (at least 16 texels)")]
    MaxSize(u32),
    #[error("the charts do not fit a {max}² atlas even at {density} texels per metre")]
    DoesNotFit { max: u32, density: f32 },
    #[error("{triangles} triangles but {groups} group ids and {authored} authored UV entries")]
    Mismatch {
        triangles: usize,
        groups: usize,
        authored: usize,
    },
}

/// A chart in its plane: each triangle's corners in metres (the minimum corner at 0), the
/// chart's extent, and for an authored chart the UV minimum and the metres per UV unit.
type Planar = (Vec<(u32, [Vec2; 3])>, Vec2, Option<(Vec2, f32)>);

const NORMAL_COS: f32 = 0.999_847_7; // cos 1°
const PLANE_TOLERANCE: f32 = 1e-3;

/// Lays out lightmap UVs for world-space `triangles` at `texels_per_metre`, with `padding`
/// texels round every chart, in an atlas of at most `max_size` texels a side.
pub fn generate(
    triangles: &[[Vec3; 3]],
    texels_per_metre: f32,
    padding: u32,
    max_size: u32,
) -> Result<LightmapLayout, UvError> {
    let groups = vec![0; triangles.len()];
    let authored = vec![None; triangles.len()];
    generate_grouped(
        triangles,
        &groups,
        &authored,
        texels_per_metre,
        padding,
        max_size,
    )
}

/// [`generate`] with each triangle's group (charts stay within a group) and its authored
/// lightmap UVs (used for a group when all its triangles with area have finite ones spanning
/// some area).
pub fn generate_grouped(
    triangles: &[[Vec3; 3]],
    groups: &[u32],
    authored: &[Option<[Vec2; 3]>],
    texels_per_metre: f32,
    padding: u32,
    max_size: u32,
) -> Result<LightmapLayout, UvError> {
    if groups.len() != triangles.len() || authored.len() != triangles.len() {
        return Err(UvError::Mismatch {
            triangles: triangles.len(),
            groups: groups.len(),
            authored: authored.len(),
        });
    }
    if !texels_per_metre.is_finite() || texels_per_metre <= 0.0 {
        return Err(UvError::Density(texels_per_metre));
    }
    if max_size < 16 {
        return Err(UvError::MaxSize(max_size));
    }
    for (i, t) in triangles.iter().enumerate() {
        if !t.iter().all(|c| c.is_finite()) {
            return Err(UvError::NonFinite(i));
        }
    }
    let (authored_charts, rest) = authored_groups(triangles, groups, authored);
    let mut planar: Vec<Planar> = authored_charts
        .iter()
        .map(|c| project_authored(triangles, authored, c))
        .collect();
    let charts = charts(triangles, groups, &rest);
    planar.extend(charts.iter().map(|c| project(triangles, c)));
    let chart_groups: Vec<u32> = planar
        .iter()
        .map(|(t, _, _)| groups[t[0].0 as usize])
        .collect();
    let mut density = texels_per_metre;
    for _ in 0..64 {
        if let Some(layout) = pack(
            triangles.len(),
            &planar,
            &chart_groups,
            density,
            padding,
            max_size,
        ) {
            return Ok(layout);
        }
        density *= 0.8;
    }
    Err(UvError::DoesNotFit {
        max: max_size,
        density,
    })
}

fn world_normal(t: &[Vec3; 3]) -> Option<Vec3> {
    (t[1] - t[0]).cross(t[2] - t[0]).try_normalize()
}

/// The groups laid out from authored UVs (each one chart: its triangles with area), and which
/// triangles are left for the planar charts.
fn authored_groups(
    triangles: &[[Vec3; 3]],
    groups: &[u32],
    authored: &[Option<[Vec2; 3]>],
) -> (Vec<Vec<u32>>, Vec<bool>) {
    // Per group: its triangles with area, and whether all of those have usable UVs.
    let mut by_group: std::collections::BTreeMap<u32, (Vec<u32>, bool, f64)> = Default::default();
    for (i, t) in triangles.iter().enumerate() {
        if world_normal(t).is_none() {
            continue;
        }
        let e = by_group.entry(groups[i]).or_insert((Vec::new(), true, 0.0));
        e.0.push(i as u32);
        match authored[i] {
            Some(uv) if uv.iter().all(|c| c.is_finite()) => {
                e.2 += ((uv[1] - uv[0]).perp_dot(uv[2] - uv[0]) * 0.5).abs() as f64;
            }
            _ => e.1 = false,
        }
    }
    let mut rest = vec![true; triangles.len()];
    let mut out = Vec::new();
    for (_, (tris, usable, uv_area)) in by_group {
        if usable && uv_area > 1e-12 {
            for &t in &tris {
                rest[t as usize] = false;
            }
            out.push(tris);
        }
    }
    (out, rest)
}

/// An authored group as a chart: its UVs scaled to metres (world area over UV area, square
/// root), the minimum at 0.
fn project_authored(
    triangles: &[[Vec3; 3]],
    authored: &[Option<[Vec2; 3]>],
    chart: &[u32],
) -> Planar {
    let (mut world, mut uv_area) = (0.0f64, 0.0f64);
    let (mut lo, mut hi) = (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN));
    for &i in chart {
        let t = triangles[i as usize];
        world += ((t[1] - t[0]).cross(t[2] - t[0]).length() * 0.5) as f64;
        let uv = authored[i as usize].unwrap_or_default();
        uv_area += ((uv[1] - uv[0]).perp_dot(uv[2] - uv[0]) * 0.5).abs() as f64;
        for c in uv {
            lo = lo.min(c);
            hi = hi.max(c);
        }
    }
    let metres = (world / uv_area).sqrt() as f32;
    let pts = chart
        .iter()
        .map(|&i| {
            let uv = authored[i as usize].unwrap_or_default();
            (i, uv.map(|c| (c - lo) * metres))
        })
        .collect();
    (pts, (hi - lo) * metres, Some((lo, metres)))
}

/// Flood-fills coplanar, edge-connected triangles of one group into charts (only those `rest`
/// keeps; triangles with no area are in none).
fn charts(triangles: &[[Vec3; 3]], groups: &[u32], rest: &[bool]) -> Vec<Vec<u32>> {
    let normals: Vec<Option<Vec3>> = triangles
        .iter()
        .zip(rest)
        .map(|(t, &r)| world_normal(t).filter(|_| r))
        .collect();
    // Edges by their group and quantised end points (0.1 mm), either direction.
    let key = |p: Vec3| (p * 1e4).round().as_ivec3().to_array();
    type Edge = (u32, [i32; 3], [i32; 3]);
    let mut edges: HashMap<Edge, Vec<u32>> = HashMap::new();
    let edge = |t: usize, k: usize| -> Edge {
        let (a, b) = (key(triangles[t][k]), key(triangles[t][(k + 1) % 3]));
        if a <= b {
            (groups[t], a, b)
        } else {
            (groups[t], b, a)
        }
    };
    for (i, n) in normals.iter().enumerate() {
        if n.is_none() {
            continue;
        }
        for k in 0..3 {
            edges.entry(edge(i, k)).or_default().push(i as u32);
        }
    }
    let mut chart_of = vec![u32::MAX; triangles.len()];
    let mut out: Vec<Vec<u32>> = Vec::new();
    for seed in 0..triangles.len() {
        let Some(n) = normals[seed] else { continue };
        if chart_of[seed] != u32::MAX {
            continue;
        }
        let id = out.len() as u32;
        let origin = triangles[seed][0];
        let mut members = vec![seed as u32];
        chart_of[seed] = id;
        let mut stack = vec![seed];
        while let Some(t) = stack.pop() {
            for k in 0..3 {
                for &o in edges.get(&edge(t, k)).into_iter().flatten() {
                    let o = o as usize;
                    if chart_of[o] != u32::MAX {
                        continue;
                    }
                    let Some(m) = normals[o] else { continue };
                    let on_plane = triangles[o]
                        .iter()
                        .all(|c| (c - origin).dot(n).abs() <= PLANE_TOLERANCE);
                    if m.dot(n) >= NORMAL_COS && on_plane {
                        chart_of[o] = id;
                        members.push(o as u32);
                        stack.push(o);
                    }
                }
            }
        }
        out.push(members);
    }
    out
}

/// A chart's triangles in its plane (metres, the minimum corner at 0) and its extent.
fn project(triangles: &[[Vec3; 3]], chart: &[u32]) -> Planar {
    let t0 = triangles[chart[0] as usize];
    let n = (t0[1] - t0[0]).cross(t0[2] - t0[0]).normalize();
    // The first edge as u: boxes and walls come out axis-aligned, their rectangles tight.
    let u = (t0[1] - t0[0]).normalize();
    let v = n.cross(u);
    let mut pts: Vec<(u32, [Vec2; 3])> = chart
        .iter()
        .map(|&i| {
            let t = triangles[i as usize];
            (
                i,
                t.map(|p| Vec2::new((p - t0[0]).dot(u), (p - t0[0]).dot(v))),
            )
        })
        .collect();
    let lo = pts
        .iter()
        .flat_map(|(_, c)| c.iter())
        .fold(Vec2::splat(f32::MAX), |a, b| a.min(*b));
    let hi = pts
        .iter()
        .flat_map(|(_, c)| c.iter())
        .fold(Vec2::splat(f32::MIN), |a, b| a.max(*b));
    for (_, c) in &mut pts {
        for p in c.iter_mut() {
            *p -= lo;
        }
    }
    (pts, hi - lo, None)
}

/// Shelf-packs the charts at `density`; None if the atlas would exceed `max_size`.
fn pack(
    count: usize,
    planar: &[Planar],
    groups: &[u32],
    density: f32,
    padding: u32,
    max_size: u32,
) -> Option<LightmapLayout> {
    // Each chart's rectangle: its extent in texels (at least one), plus padding both sides.
    let sizes: Vec<UVec2> = planar
        .iter()
        .map(|(_, e, _)| {
            let t = (*e * density).ceil().max(Vec2::ONE).as_uvec2();
            t + UVec2::splat(2 * padding)
        })
        .collect();
    if sizes.iter().any(|s| s.max_element() > max_size) {
        return None;
    }
    let area: u64 = sizes.iter().map(|s| s.x as u64 * s.y as u64).sum();
    let widest = sizes.iter().map(|s| s.x).max().unwrap_or(1);
    let width = ((area as f64 * 1.1).sqrt().ceil() as u32)
        .max(widest)
        .max(16)
        .next_power_of_two();
    if width > max_size {
        return None;
    }
    let mut order: Vec<usize> = (0..sizes.len()).collect();
    order.sort_by_key(|&i| (std::cmp::Reverse(sizes[i].y), i));
    let mut mins = vec![UVec2::ZERO; sizes.len()];
    let (mut x, mut y, mut shelf) = (0u32, 0u32, 0u32);
    for &i in &order {
        let s = sizes[i];
        if x + s.x > width {
            x = 0;
            y += shelf;
            shelf = 0;
        }
        mins[i] = UVec2::new(x, y);
        x += s.x;
        shelf = shelf.max(s.y);
    }
    let height = (y + shelf).max(1).next_multiple_of(4);
    if height > max_size {
        return None;
    }
    let mut uv = vec![None; count];
    let mut charts = Vec::with_capacity(planar.len());
    let atlas = Vec2::new(width as f32, height as f32);
    for (c, (tris, _, from_uv)) in planar.iter().enumerate() {
        let offset = (mins[c] + UVec2::splat(padding)).as_vec2();
        for (i, corners) in tris {
            uv[*i as usize] = Some(corners.map(|p| offset + p * density));
        }
        // texel = offset + (uv1 − lo) × metres × density, over the atlas size.
        let uv1_transform = from_uv.map(|(lo, metres)| {
            let k = metres * density;
            let scale = Vec2::splat(k) / atlas;
            let shift = (offset - lo * k) / atlas;
            Vec4::new(scale.x, scale.y, shift.x, shift.y)
        });
        charts.push(Chart {
            triangles: tris.iter().map(|(i, _)| *i).collect(),
            min: mins[c],
            size: sizes[c],
            group: groups[c],
            uv1_transform,
        });
    }
    Some(LightmapLayout {
        size: UVec2::new(width, height),
        uv,
        charts,
        texels_per_metre: density,
        padding,
    })
}
