//! Baking a lightmap: the irradiance at every texel a triangle covers, then dilation into the
//! charts' padding.
//!
//! A texel is baked when its centre lies inside one of its chart's triangles (in texel space);
//! its world point and normal come from that triangle (barycentric position, face normal from
//! the winding: glTF's counter-clockwise front). A triangle too small to cover any texel
//! centre has the texel under its centroid baked from its centroid. The
//! texels a triangle's edge only touches — which bilinear filtering still reads — are then
//! filled by dilation: each pass gives every unbaked texel of a chart's rectangle the mean of
//! its baked 8-neighbours, `padding` passes, never across a chart's rectangle (rectangles do not
//! overlap, so light does not bleed between charts). Each texel traces on its own stream, so
//! the bytes do not depend on the thread count. The stored value is irradiance (lux); a
//! surface's outgoing radiance is albedo / π × it, which is the renderer's business.

use engine_core::image::HdrImage;
use engine_core::math::{UVec2, Vec2, Vec3, Vec4};

use crate::uv::LightmapLayout;
use crate::{BakeScene, MaskLight, TraceSettings};

/// A baked atlas: irradiance per texel (RGB), and which texels were baked (not dilated).
#[derive(Debug, Clone, PartialEq)]
pub struct Lightmap {
    pub size: UVec2,
    pub texels: Vec<Vec3>,
    /// 2: baked from a triangle, 1: filled by dilation, 0: empty.
    pub state: Vec<u8>,
}

impl Lightmap {
    pub fn texel(&self, x: u32, y: u32) -> Vec3 {
        self.texels[(y * self.size.x + x) as usize]
    }

    /// As an HDR image (alpha 1 where baked or filled, 0 where empty), for `save_exr`.
    pub fn to_image(&self) -> HdrImage {
        HdrImage {
            width: self.size.x,
            height: self.size.y,
            pixels: self
                .texels
                .iter()
                .zip(&self.state)
                .map(|(t, &s)| [t.x, t.y, t.z, if s > 0 { 1.0 } else { 0.0 }])
                .collect(),
        }
    }
}

/// The texels whose centres `tri` (texel-space corners) covers, with their barycentric
/// coordinates.
fn covered(uv: [Vec2; 3], size: UVec2) -> Vec<(UVec2, Vec3)> {
    let lo = uv[0].min(uv[1]).min(uv[2]).floor().max(Vec2::ZERO);
    let hi = uv[0].max(uv[1]).max(uv[2]).ceil().min(size.as_vec2());
    let area = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
    if area.abs() <= f32::EPSILON {
        return Vec::new();
    }
    let mut out = Vec::new();
    for y in lo.y as u32..hi.y as u32 {
        for x in lo.x as u32..hi.x as u32 {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let w0 = (uv[1] - p).perp_dot(uv[2] - p) / area;
            let w1 = (uv[2] - p).perp_dot(uv[0] - p) / area;
            let w2 = 1.0 - w0 - w1;
            if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                out.push((UVec2::new(x, y), Vec3::new(w0, w1, w2)));
            }
        }
    }
    out
}

/// Bakes `layout`'s atlas for `triangles` (the same list the layout and the scene were made
/// from) with `samples` paths a texel, over `threads` threads (0: all cores).
pub fn bake(
    scene: &BakeScene,
    triangles: &[[Vec3; 3]],
    layout: &LightmapLayout,
    samples: u32,
    seed: u64,
    threads: usize,
    settings: &TraceSettings,
) -> Lightmap {
    let quality = Quality {
        samples,
        seed,
        threads,
        denoise: false,
    };
    bake_with(scene, triangles, layout, quality, settings, &|_, _| {})
}

/// How a bake samples: paths per texel, the seed, threads (0: all cores), and whether the
/// baked texels are denoised before dilation ([`denoise`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quality {
    pub samples: u32,
    pub seed: u64,
    pub threads: usize,
    pub denoise: bool,
}

/// The texels baked from a triangle: (texel index, world point, face normal) — the first
/// triangle covering the texel's centre, or for a triangle too small to cover any centre the
/// texel under its centroid.
pub fn texel_points(triangles: &[[Vec3; 3]], layout: &LightmapLayout) -> Vec<(usize, Vec3, Vec3)> {
    let size = layout.size;
    let n = size.x as usize * size.y as usize;
    let mut source: Vec<Option<(usize, Vec3)>> = vec![None; n];
    for (t, uv) in layout.uv.iter().enumerate() {
        let Some(uv) = uv else { continue };
        if t >= triangles.len() {
            break;
        }
        let cover = covered(*uv, size);
        if cover.is_empty() {
            // Smaller than a texel's centre: the texel under its centroid stands for it.
            let c = ((uv[0] + uv[1] + uv[2]) / 3.0)
                .floor()
                .clamp(Vec2::ZERO, (size - UVec2::ONE).as_vec2())
                .as_uvec2();
            let i = (c.y * size.x + c.x) as usize;
            source[i].get_or_insert((t, Vec3::splat(1.0 / 3.0)));
        }
        for (c, w) in cover {
            let i = (c.y * size.x + c.x) as usize;
            source[i].get_or_insert((t, w));
        }
    }
    source
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let (t, w) = (*s)?;
            let c = triangles[t];
            let p = c[0] * w.x + c[1] * w.y + c[2] * w.z;
            let normal = (c[1] - c[0]).cross(c[2] - c[0]).try_normalize()?;
            Some((i, p, normal))
        })
        .collect()
}

/// Dilation, chart by chart, `padding` passes (at least one): every empty texel of a chart's
/// rectangle takes the mean of its baked or filled 8-neighbours inside the rectangle.
pub fn dilate<T>(layout: &LightmapLayout, texels: &mut [T], state: &mut [u8])
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f32, Output = T> + Default,
{
    let size = layout.size;
    for chart in &layout.charts {
        for _ in 0..layout.padding.max(1) {
            let mut fills = Vec::new();
            for y in chart.min.y..chart.min.y + chart.size.y {
                for x in chart.min.x..chart.min.x + chart.size.x {
                    let i = (y * size.x + x) as usize;
                    if state[i] != 0 {
                        continue;
                    }
                    let (mut sum, mut count) = (T::default(), 0);
                    for dy in -1i32..=1 {
                        for dx in -1i32..=1 {
                            let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                            let inside = nx >= chart.min.x as i32
                                && ny >= chart.min.y as i32
                                && nx < (chart.min.x + chart.size.x) as i32
                                && ny < (chart.min.y + chart.size.y) as i32;
                            if !inside || (dx == 0 && dy == 0) {
                                continue;
                            }
                            let j = (ny as u32 * size.x + nx as u32) as usize;
                            if state[j] != 0 {
                                sum = sum + texels[j];
                                count += 1;
                            }
                        }
                    }
                    if count > 0 {
                        fills.push((i, sum * (1.0 / count as f32)));
                    }
                }
            }
            for (i, v) in fills {
                texels[i] = v;
                state[i] = 1;
            }
        }
    }
}

/// Texels apart (at most) a denoised texel averages over, each way.
pub const DENOISE_RADIUS: i32 = 3;

/// A joint bilateral filter over the baked texels of each chart, guided by what the bake
/// knows of every texel: each becomes the weighted mean of the baked texels of its own chart
/// within [`DENOISE_RADIUS`], the weight a spatial Gaussian (σ = 1.5 texels) × 0 unless the
/// two face alike (normals within 25°) × a range term exp(−|Δ|² / (2 · 2² · (σ_i² + σ_j²)))
/// per channel, σ the texels' standard errors: two texels whose values differ by more than
/// their noise explains (a shadow's edge — the direct light is exact, so an edge has no
/// noise to hide in) barely mix, two within it average. Fireflies — a texel far above its
/// neighbours with a large standard error of its own — are pulled towards them: the range
/// term compares with both errors. Unbiased where the irradiance is locally constant; a
/// gentle blur of gradients elsewhere (within 3 texels).
pub fn denoise(
    layout: &LightmapLayout,
    texels: &[Vec3],
    state: &[u8],
    error: &[Vec3],
    normals: &[Vec3],
) -> Vec<Vec3> {
    let size = layout.size;
    let mut out = texels.to_vec();
    let r = DENOISE_RADIUS;
    for chart in &layout.charts {
        let (x0, y0) = (chart.min.x as i32, chart.min.y as i32);
        let (x1, y1) = (x0 + chart.size.x as i32, y0 + chart.size.y as i32);
        for y in y0..y1 {
            for x in x0..x1 {
                let i = (y as u32 * size.x + x as u32) as usize;
                if state[i] != 2 {
                    continue;
                }
                let (vi, si, ni) = (texels[i], error[i], normals[i]);
                let (mut sum, mut weight) = (Vec3::ZERO, Vec3::ZERO);
                for ny in (y - r).max(y0)..(y + r + 1).min(y1) {
                    for nx in (x - r).max(x0)..(x + r + 1).min(x1) {
                        let j = (ny as u32 * size.x + nx as u32) as usize;
                        if state[j] != 2 || normals[j].dot(ni) < 0.906 {
                            continue;
                        }
                        let d2 = ((nx - x).pow(2) + (ny - y).pow(2)) as f32;
                        let spatial = (-d2 / (2.0 * 1.5 * 1.5)).exp();
                        let vj = texels[j];
                        let sj = error[j];
                        let w = Vec3::from_array(std::array::from_fn(|c| {
                            let var = si[c] * si[c] + sj[c] * sj[c];
                            let diff = vi[c] - vj[c];
                            if var <= 0.0 {
                                // Exact texels (no noise): only equal values mix.
                                if diff.abs() <= 1e-6 * vi[c].abs().max(1e-6) {
                                    spatial
                                } else {
                                    0.0
                                }
                            } else {
                                spatial * (-(diff * diff) / (2.0 * 4.0 * var)).exp()
                            }
                        }));
                        sum += vj * w;
                        weight += w;
                    }
                }
                out[i] = Vec3::from_array(std::array::from_fn(|c| {
                    if weight[c] > 0.0 {
                        sum[c] / weight[c]
                    } else {
                        vi[c]
                    }
                }));
            }
        }
    }
    out
}

/// A shadow mask: per texel, for each light of `lights` that reaches the texel's point, 1 in
/// the light's channel where the point sees the light past the static geometry and 0 where
/// the geometry occludes it — one shadow ray from the texel's point lifted off its face
/// (`BakeScene::mask_visibility`); 1 where no light of a channel reaches. Texels outside
/// every chart are dilated from their neighbours as the lightmap's are (no alpha coverage:
/// all four channels are lights'; the coverage is the atlas's alpha). The renderer reads it
/// for the lights' static shadows (docs/baking.md, "Shadow mask").
pub fn bake_shadow_mask(
    scene: &BakeScene,
    triangles: &[[Vec3; 3]],
    layout: &LightmapLayout,
    lights: &[MaskLight],
) -> HdrImage {
    let size = layout.size;
    let n = size.x as usize * size.y as usize;
    let mut texels = vec![Vec4::ONE; n];
    let mut state = vec![0u8; n];
    for (i, p, normal) in texel_points(triangles, layout) {
        let mut v = Vec4::ONE;
        for light in lights {
            let c = (light.channel as usize).min(3);
            if let Some(seen) = scene.mask_visibility(p, normal, light) {
                v[c] = v[c].min(seen as u32 as f32);
            }
        }
        texels[i] = v;
        state[i] = 2;
    }
    dilate(layout, &mut texels, &mut state);
    HdrImage {
        width: size.x,
        height: size.y,
        pixels: texels.iter().map(|t| t.to_array()).collect(),
    }
}

/// [`bake`], calling `progress(texels done, texels to bake)` as texels finish.
pub fn bake_with(
    scene: &BakeScene,
    triangles: &[[Vec3; 3]],
    layout: &LightmapLayout,
    quality: Quality,
    settings: &TraceSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Lightmap {
    let Quality {
        samples,
        seed,
        threads,
        denoise: filter,
    } = quality;
    let size = layout.size;
    let n = size.x as usize * size.y as usize;
    let points = texel_points(triangles, layout);
    let queries: Vec<(Vec3, Vec3)> = points.iter().map(|&(_, p, n)| (p, n)).collect();
    // Texel i traces on stream i (irradiance_many uses the point's index: map through it).
    let estimates =
        scene.irradiance_many_with(&queries, samples, seed, threads, settings, progress);
    let mut texels = vec![Vec3::ZERO; n];
    let mut state = vec![0u8; n];
    let mut error = vec![Vec3::ZERO; n];
    let mut normals = vec![Vec3::ZERO; n];
    for ((i, _, normal), e) in points.iter().zip(estimates) {
        texels[*i] = e.mean;
        error[*i] = e.standard_error;
        normals[*i] = *normal;
        state[*i] = 2;
    }
    if filter {
        texels = denoise(layout, &texels, &state, &error, &normals);
    }
    dilate(layout, &mut texels, &mut state);
    Lightmap {
        size,
        texels,
        state,
    }
}
