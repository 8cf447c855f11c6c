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
//! Packing: each chart's rectangle grows by `padding` texels on every side (bilinear filtering
//! reads one texel beyond a triangle; dilation fills the padding), and the rectangles are
//! shelf-packed tallest first into an atlas whose width is the power of two that makes it
//! roughly square. An atlas that would exceed `max_size` on a side is retried at 0.8× the
//! density until it fits (the density used is returned).

use std::collections::HashMap;

use engine_core::math::{UVec2, Vec2, Vec3};

/// A chart: its triangles and its rectangle in the atlas (texels, padding included).
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    pub triangles: Vec<u32>,
    pub min: UVec2,
    pub size: UVec2,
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
}

/// A chart in its plane: each triangle's corners in metres (the minimum corner at 0), and the
/// chart's extent.
type Planar = (Vec<(u32, [Vec2; 3])>, Vec2);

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
    let charts = charts(triangles);
    let mut density = texels_per_metre;
    let planar: Vec<Planar> = charts.iter().map(|c| project(triangles, c)).collect();
    for _ in 0..64 {
        if let Some(layout) = pack(triangles.len(), &planar, density, padding, max_size) {
            return Ok(layout);
        }
        density *= 0.8;
    }
    Err(UvError::DoesNotFit {
        max: max_size,
        density,
    })
}

/// Flood-fills coplanar, edge-connected triangles into charts (triangles with no area are in
/// none).
fn charts(triangles: &[[Vec3; 3]]) -> Vec<Vec<u32>> {
    let normal = |t: &[Vec3; 3]| (t[1] - t[0]).cross(t[2] - t[0]).try_normalize();
    let normals: Vec<Option<Vec3>> = triangles.iter().map(normal).collect();
    // Edges by their quantised end points (0.1 mm), either direction.
    let key = |p: Vec3| (p * 1e4).round().as_ivec3().to_array();
    let mut edges: HashMap<([i32; 3], [i32; 3]), Vec<u32>> = HashMap::new();
    for (i, t) in triangles.iter().enumerate() {
        if normals[i].is_none() {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
            let e = if a <= b { (a, b) } else { (b, a) };
            edges.entry(e).or_default().push(i as u32);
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
                let (a, b) = (key(triangles[t][k]), key(triangles[t][(k + 1) % 3]));
                let e = if a <= b { (a, b) } else { (b, a) };
                for &o in edges.get(&e).into_iter().flatten() {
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
    (pts, hi - lo)
}

/// Shelf-packs the charts at `density`; None if the atlas would exceed `max_size`.
fn pack(
    count: usize,
    planar: &[Planar],
    density: f32,
    padding: u32,
    max_size: u32,
) -> Option<LightmapLayout> {
    // Each chart's rectangle: its extent in texels (at least one), plus padding both sides.
    let sizes: Vec<UVec2> = planar
        .iter()
        .map(|(_, e)| {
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
    for (c, (tris, _)) in planar.iter().enumerate() {
        let offset = (mins[c] + UVec2::splat(padding)).as_vec2();
        for (i, corners) in tris {
            uv[*i as usize] = Some(corners.map(|p| offset + p * density));
        }
        charts.push(Chart {
            triangles: tris.iter().map(|(i, _)| *i).collect(),
            min: mins[c],
            size: sizes[c],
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
