//! The light baker's core: a CPU path tracer over a level's triangles.
//!
//! Owns: Monte Carlo estimates of radiance and irradiance in a static scene of Lambertian
//! triangles (albedo, emission) under a constant sky, seeded and deterministic, over all cores.
//! Ray queries are engine-physics's (one obvhs BVH, exact triangle tests), so the renderer
//! stays free of ray tracing and physics. Must not depend on engine-render (the baker writes
//! data the renderer reads, never the other way).
//!
//! Estimator: paths from the query point, cosine-weighted bounce directions (for a Lambertian
//! surface the throughput then multiplies by the albedo exactly), emissive triangles sampled
//! at every diffuse vertex and collected at every hit, the two weighted by multiple importance
//! sampling (power heuristic), the sky where a ray escapes, Russian roulette after `rr_after` bounces with the survival
//! probability the throughput's largest channel capped at 0.95 (unbiased; it also ends paths in
//! a closed box of albedo 1), and a hard limit of `max_bounces` as a guard (its bias is below
//! 0.95^(max_bounces − rr_after)). Punctual lights (sun, point, spot: delta lights no ray can
//! hit) are added by next-event estimation at every hit and at the query point, with a shadow
//! ray and the renderer's attenuation (`engine_core::light`). Light probes (`probes`): L2 SH
//! of the radiance at a point, in a regular grid with trilinear lookup. Lightmaps
//! (`lightmap`, `uv`), the shadow mask, and the bake files beside a level (`baked`); the scene
//! from glTF (`scene`, with textured albedo read at each hit), a variance-guided denoiser
//! (`lightmap::denoise`).

pub mod baked;
pub mod lightmap;
pub mod probes;
mod rng;
pub mod scene;
pub mod uv;

use engine_core::math::Vec3;
use engine_physics::env::{BuildPreset, EnvironmentQueries, SceneGeometry, SceneSlot};

pub use probes::{GridSpec, Probe, ProbeGrid};
pub use rng::Pcg32;

/// The most cut-out surfaces one ray passes through (a stack of grates); past them it stops.
pub const MAX_CUTOUT_LAYERS: usize = 64;

/// A light of the shadow mask (`engine_core::light::mask_channels`): the channel it owns and
/// where its light comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaskLight {
    /// 0 red, 1 green, 2 blue, 3 alpha.
    pub channel: u8,
    pub source: MaskSource,
}

/// Where a mask light's light comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MaskSource {
    /// A directional light travelling along `direction`.
    Directional { direction: Vec3 },
    /// A point or spot light at `position` reaching `range` metres (None: everywhere). A
    /// spot light's cone is not looked at: outside it the light is 0 whatever the mask says.
    Local { position: Vec3, range: Option<f32> },
}

/// A punctual light, in the renderer's units and conventions (glTF's `KHR_lights_punctual`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    /// Illuminance `illuminance` (lux per channel) on a surface facing it, travelling along
    /// `direction`.
    Directional { direction: Vec3, illuminance: Vec3 },
    /// Intensity (candela per channel) at `position`; `range` None for the inverse square
    /// alone.
    Point {
        position: Vec3,
        intensity: Vec3,
        range: Option<f32>,
    },
    /// A point light restricted to a cone about `direction` (half angles in radians).
    Spot {
        position: Vec3,
        direction: Vec3,
        intensity: Vec3,
        range: Option<f32>,
        inner: f32,
        outer: f32,
    },
}

impl Light {
    fn check(&self, index: usize) -> Result<(), BakeError> {
        let bad = |what: &str| {
            Err(BakeError::Light {
                index,
                problem: what.to_string(),
            })
        };
        let colour_ok = |v: Vec3| v.is_finite() && v.min_element() >= 0.0;
        let range_ok = |r: Option<f32>| r.is_none_or(|r| r.is_finite() && r > 0.0);
        match *self {
            Light::Directional {
                direction,
                illuminance,
            } => {
                if direction.try_normalize().is_none() {
                    return bad("direction is zero or not finite");
                }
                if !colour_ok(illuminance) {
                    return bad("illuminance must be finite and at least 0");
                }
            }
            Light::Point {
                position,
                intensity,
                range,
            } => {
                if !position.is_finite() {
                    return bad("position is not finite");
                }
                if !colour_ok(intensity) {
                    return bad("intensity must be finite and at least 0");
                }
                if !range_ok(range) {
                    return bad("range must be finite and above 0");
                }
            }
            Light::Spot {
                position,
                direction,
                intensity,
                range,
                inner,
                outer,
            } => {
                if !position.is_finite() || direction.try_normalize().is_none() {
                    return bad("position or direction is not finite (or the direction is zero)");
                }
                if !colour_ok(intensity) {
                    return bad("intensity must be finite and at least 0");
                }
                if !range_ok(range) {
                    return bad("range must be finite and above 0");
                }
                if !(0.0..=std::f32::consts::FRAC_PI_2).contains(&outer)
                    || !(0.0..=outer).contains(&inner)
                {
                    return bad("cone angles must satisfy 0 <= inner <= outer <= pi/2");
                }
            }
        }
        Ok(())
    }
}

/// A texture's linear colours, rows top to bottom, sampled bilinearly and repeating: what a
/// textured surface's albedo reads.
#[derive(Debug, Clone, PartialEq)]
pub struct AlbedoMap {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Vec3>,
    /// The texture's alpha, one per texel (empty: opaque), read by cut-out triangles.
    pub alpha: Vec<f32>,
}

/// The bilinear sample of a `w` × `h` image at `uv` (glTF's convention: (0, 0) the top-left
/// corner), wrapping; `none` where the image is not that size or `uv` not finite.
fn bilinear<T>(texels: &[T], w: u32, h: u32, uv: engine_core::math::Vec2, none: T) -> T
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    let (w, h) = (w.max(1) as i64, h.max(1) as i64);
    if texels.len() as i64 != w * h || !uv.is_finite() {
        return none;
    }
    let x = uv.x as f64 * w as f64 - 0.5;
    let y = uv.y as f64 * h as f64 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
    let at = |i: i64, j: i64| texels[(j.rem_euclid(h) * w + i.rem_euclid(w)) as usize];
    let (i, j) = (x0 as i64, y0 as i64);
    let top = at(i, j) * (1.0 - fx) + at(i + 1, j) * fx;
    let bottom = at(i, j + 1) * (1.0 - fx) + at(i + 1, j + 1) * fx;
    top * (1.0 - fy) + bottom * fy
}

impl AlbedoMap {
    /// The bilinear colour at `uv` (glTF's convention: (0, 0) the top-left corner), wrapping.
    pub fn sample(&self, uv: engine_core::math::Vec2) -> Vec3 {
        bilinear(&self.texels, self.width, self.height, uv, Vec3::ONE)
    }

    /// The bilinear alpha at `uv` (1 for an opaque map).
    pub fn sample_alpha(&self, uv: engine_core::math::Vec2) -> f32 {
        if self.alpha.is_empty() {
            return 1.0;
        }
        bilinear(&self.alpha, self.width, self.height, uv, 1.0)
    }
}

/// A triangle whose albedo is a texture's: `factor` × the map at the hit's UV (its corners'
/// `uv`, interpolated by the hit's barycentric coordinates in `corners`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TexturedAlbedo {
    pub map: u32,
    pub factor: Vec3,
    pub corners: [Vec3; 3],
    pub uv: [engine_core::math::Vec2; 3],
    /// A cut-out (glTF alpha mode MASK): the alpha cutoff and the base colour factor's alpha;
    /// where `alpha factor × the map's alpha` is below the cutoff the surface is not there
    /// (rays pass, as the renderer discards the fragment). None: opaque.
    pub cutout: Option<(f32, f32)>,
}

/// A triangle's surface: diffuse reflectance and emitted radiance (linear RGB).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Each channel in [0, 1].
    pub albedo: Vec3,
    /// Radiance leaving the surface (W·sr⁻¹·m⁻² per channel), each channel finite and ≥ 0.
    pub emission: Vec3,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BakeError {
    #[error("{triangles} triangles but {surfaces} surfaces (one per triangle)")]
    SurfaceCount { triangles: usize, surfaces: usize },
    #[error("triangle {index}: a corner is not finite")]
    NonFiniteTriangle { index: usize },
    #[error("triangle {index}: albedo {albedo:?} (each channel in [0, 1])")]
    Albedo { index: usize, albedo: [f32; 3] },
    #[error("triangle {index}: emission {emission:?} (each channel finite and at least 0)")]
    Emission { index: usize, emission: [f32; 3] },
    #[error("sky radiance {0:?} (each channel finite and at least 0)")]
    Sky([f32; 3]),
    #[error("light {index}: {problem}")]
    Light { index: usize, problem: String },
    #[error("display-to-physical factor {0} (finite and above 0)")]
    Scale(f32),
}

/// How paths are traced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceSettings {
    /// Bounces before Russian roulette may end a path.
    pub rr_after: u32,
    /// A guard: no path goes further.
    pub max_bounces: u32,
    /// Next-event estimation of emissive triangles: at every diffuse vertex one emitter point
    /// is sampled (by power) and its light added behind a shadow ray, and a bounce that then
    /// hits an emitter does not add its emission again. Off: emitters are found only by
    /// hitting them (unbiased too, far noisier for small bright ones).
    pub emitter_sampling: bool,
}

impl Default for TraceSettings {
    fn default() -> Self {
        TraceSettings {
            rr_after: 3,
            max_bounces: 1024,
            emitter_sampling: true,
        }
    }
}

/// An emissive triangle, for next-event estimation.
#[derive(Debug, Clone, Copy)]
struct Emitter {
    corners: [Vec3; 3],
    /// Unit normal by winding (emission leaves both faces, as a hit counts it).
    normal: Vec3,
    area: f32,
    emission: Vec3,
}

/// A static scene ready to trace.
pub struct BakeScene {
    queries: EnvironmentQueries,
    slot: SceneSlot,
    surfaces: Vec<Surface>,
    sky: Vec3,
    lights: Vec<Light>,
    /// Per light: its direct light is drawn in real time (a mixed light), so a texel's
    /// irradiance leaves it out; its bounced light stays.
    indirect_only: Vec<bool>,
    /// Per triangle: its face normal by winding (zero for no area): which side a ray hit.
    face_normals: Vec<Vec3>,
    /// The emissive triangles and the running sum of their power (area × mean emission),
    /// for choosing one in proportion to it.
    emitters: Vec<Emitter>,
    emitter_cdf: Vec<f32>,
    /// Per triangle: its index in `emitters` (u32::MAX: it does not emit).
    emitter_of: Vec<u32>,
    /// Albedo textures, and per triangle (empty: none) its textured albedo.
    albedo_maps: Vec<AlbedoMap>,
    textured: Vec<Option<TexturedAlbedo>>,
    /// Whether a triangle is a cut-out (rays then test the alpha at each hit).
    cutouts: bool,
    /// Self-intersection offset along the normal, scaled to the scene's size.
    epsilon: f32,
    /// Far enough to leave the scene.
    far: f32,
}

/// Rays a call traced (primary and bounce rays).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RayCount(pub u64);

impl BakeScene {
    /// World-space triangles with one surface each, under a constant `sky` radiance. Degenerate
    /// triangles are kept out of the BVH (they have no area to hit).
    pub fn new(
        triangles: Vec<[Vec3; 3]>,
        surfaces: Vec<Surface>,
        sky: Vec3,
    ) -> Result<BakeScene, BakeError> {
        if triangles.len() != surfaces.len() {
            return Err(BakeError::SurfaceCount {
                triangles: triangles.len(),
                surfaces: surfaces.len(),
            });
        }
        let channel_ok =
            |v: Vec3, hi: f32| v.is_finite() && v.min_element() >= 0.0 && v.max_element() <= hi;
        for (index, (t, s)) in triangles.iter().zip(&surfaces).enumerate() {
            if !t.iter().all(|c| c.is_finite()) {
                return Err(BakeError::NonFiniteTriangle { index });
            }
            if !channel_ok(s.albedo, 1.0) {
                return Err(BakeError::Albedo {
                    index,
                    albedo: s.albedo.to_array(),
                });
            }
            if !channel_ok(s.emission, f32::MAX) {
                return Err(BakeError::Emission {
                    index,
                    emission: s.emission.to_array(),
                });
            }
        }
        if !channel_ok(sky, f32::MAX) {
            return Err(BakeError::Sky(sky.to_array()));
        }
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for c in triangles.iter().flatten() {
            lo = lo.min(*c);
            hi = hi.max(*c);
        }
        let size = if triangles.is_empty() {
            1.0
        } else {
            (hi - lo).max_element().max(1e-3)
        };
        let face_normals = triangles
            .iter()
            .map(|t| (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero())
            .collect();
        let mut emitters = Vec::new();
        let mut emitter_cdf = Vec::new();
        let mut emitter_of = vec![u32::MAX; triangles.len()];
        let mut total = 0.0f32;
        for (i, (t, s)) in triangles.iter().zip(&surfaces).enumerate() {
            let cross = (t[1] - t[0]).cross(t[2] - t[0]);
            let area = cross.length() * 0.5;
            let power = area * s.emission.element_sum() / 3.0;
            if power > 0.0 && power.is_finite() {
                emitter_of[i] = emitters.len() as u32;
                total += power;
                emitters.push(Emitter {
                    corners: *t,
                    normal: cross / (2.0 * area),
                    area,
                    emission: s.emission,
                });
                emitter_cdf.push(total);
            }
        }
        let mut queries = EnvironmentQueries::new();
        let slot = queries.add(SceneGeometry::from_triangles(
            triangles,
            Vec::new(),
            BuildPreset::Slow,
        ));
        Ok(BakeScene {
            queries,
            slot,
            surfaces,
            sky,
            lights: Vec::new(),
            indirect_only: Vec::new(),
            face_normals,
            emitters,
            emitter_cdf,
            emitter_of,
            albedo_maps: Vec::new(),
            textured: Vec::new(),
            cutouts: false,
            epsilon: size * 1e-5,
            far: size * 4.0 + lo.abs().max(hi.abs()).max_element() * 4.0,
        })
    }

    /// The scene lit by `lights` too (each checked: a typed error names the first bad one).
    pub fn with_lights(mut self, lights: Vec<Light>) -> Result<BakeScene, BakeError> {
        for (i, l) in lights.iter().enumerate() {
            l.check(i)?;
        }
        self.indirect_only = vec![false; lights.len()];
        self.lights = lights;
        Ok(self)
    }

    /// The scene with textured albedo: `maps` and, per triangle, its [`TexturedAlbedo`] or
    /// None (its surface's albedo then stands). A hit on a textured triangle reflects
    /// `factor × map(uv)` (clamped to [0, 1]) instead of the surface's albedo.
    pub fn with_albedo_maps(
        mut self,
        maps: Vec<AlbedoMap>,
        textured: Vec<Option<TexturedAlbedo>>,
    ) -> Result<BakeScene, BakeError> {
        if textured.len() != self.surfaces.len() {
            return Err(BakeError::SurfaceCount {
                triangles: self.surfaces.len(),
                surfaces: textured.len(),
            });
        }
        for (index, t) in textured.iter().enumerate() {
            let Some(t) = t else { continue };
            let bad = t.map as usize >= maps.len()
                || !t.factor.is_finite()
                || t.factor.min_element() < 0.0
                || !t.uv.iter().all(|c| c.is_finite())
                || t.cutout
                    .is_some_and(|(c, a)| !c.is_finite() || !a.is_finite());
            if bad {
                return Err(BakeError::Albedo {
                    index,
                    albedo: t.factor.to_array(),
                });
            }
        }
        self.cutouts = textured.iter().flatten().any(|t| t.cutout.is_some());
        self.albedo_maps = maps;
        self.textured = textured;
        Ok(self)
    }

    /// The first surface a ray from `origin` along unit `dir` meets within `far`: cut-out
    /// texels it crosses are not there (at most `MAX_CUTOUT_LAYERS` of them; beyond, the ray
    /// counts as blocked by the last).
    fn cast(&self, origin: Vec3, dir: Vec3, far: f32) -> Option<engine_physics::env::RayHit> {
        let hit = self.queries.ray_cast(origin, dir, far)?;
        if !self.cutouts {
            return Some(hit);
        }
        let mut hit = hit;
        let mut travelled = 0.0;
        for _ in 0..MAX_CUTOUT_LAYERS {
            if !self.cut_out_at(self.triangle_of(&hit), hit.point) {
                return Some(hit);
            }
            travelled += hit.t + self.epsilon;
            let from = hit.point + dir * self.epsilon;
            hit = self.queries.ray_cast(from, dir, far - travelled)?;
        }
        Some(hit)
    }

    /// Whether a ray from `origin` along unit `dir` meets a surface within `far`.
    fn blocked(&self, origin: Vec3, dir: Vec3, far: f32) -> bool {
        if self.cutouts {
            self.cast(origin, dir, far).is_some()
        } else {
            self.queries.ray_any(origin, dir, far)
        }
    }

    /// The source triangle a hit is on.
    fn triangle_of(&self, hit: &engine_physics::env::RayHit) -> usize {
        self.queries
            .scene(self.slot)
            .map(|g| g.source(hit.triangle.triangle).index as usize)
            .unwrap_or(0)
    }

    /// The texture coordinates at `p` on textured triangle `t` (None: degenerate).
    fn uv_at(t: &TexturedAlbedo, p: Vec3) -> Option<engine_core::math::Vec2> {
        let [a, b, c] = t.corners;
        let (v0, v1, v2) = (b - a, c - a, p - a);
        let (d00, d01, d11) = (v0.dot(v0), v0.dot(v1), v1.dot(v1));
        let (d20, d21) = (v2.dot(v0), v2.dot(v1));
        let den = d00 * d11 - d01 * d01;
        if den.abs() <= f32::EPSILON * d00.max(d11).max(1e-30) {
            return None;
        }
        let w1 = (d11 * d20 - d01 * d21) / den;
        let w2 = (d00 * d21 - d01 * d20) / den;
        Some(t.uv[0] * (1.0 - w1 - w2) + t.uv[1] * w1 + t.uv[2] * w2)
    }

    /// Whether triangle `index` is cut out at `p` (its alpha below its cutoff there).
    fn cut_out_at(&self, index: usize, p: Vec3) -> bool {
        let Some(Some(t)) = self.textured.get(index) else {
            return false;
        };
        let Some((cutoff, factor)) = t.cutout else {
            return false;
        };
        let alpha =
            Self::uv_at(t, p).map_or(1.0, |uv| self.albedo_maps[t.map as usize].sample_alpha(uv));
        factor * alpha < cutoff
    }

    /// The albedo at a hit on triangle `index` at `p`.
    fn albedo_at(&self, index: usize, p: Vec3) -> Vec3 {
        let Some(Some(t)) = self.textured.get(index) else {
            return self.surfaces[index].albedo;
        };
        let Some(uv) = Self::uv_at(t, p) else {
            return self.surfaces[index].albedo;
        };
        (t.factor * self.albedo_maps[t.map as usize].sample(uv)).clamp(Vec3::ZERO, Vec3::ONE)
    }

    /// Feeds everything that decides a bake's result but the geometry's layout into `h`: each
    /// triangle's surface, the sky, the lights (every field, exactly) and their modes.
    pub fn fingerprint(&self, h: &mut baked::Fnv) {
        for s in &self.surfaces {
            for v in [s.albedo, s.emission] {
                v.to_array().iter().for_each(|&x| h.f32(x));
            }
        }
        self.sky.to_array().iter().for_each(|&x| h.f32(x));
        // Debug prints each f32 so that it reads back to the same bits.
        h.bytes(format!("{:?}{:?}", self.lights, self.indirect_only).as_bytes());
        for m in &self.albedo_maps {
            h.u64(((m.width as u64) << 32) | m.height as u64);
            m.texels
                .iter()
                .for_each(|t| t.to_array().iter().for_each(|&x| h.f32(x)));
            h.u64(m.alpha.len() as u64);
            m.alpha.iter().for_each(|&x| h.f32(x));
        }
        h.bytes(format!("{:?}", self.textured).as_bytes());
    }

    /// Marks the lights whose direct light the renderer draws in real time (mixed lights):
    /// [`BakeScene::irradiance`] then gives their bounced light only. One flag per light.
    pub fn with_indirect_only(mut self, flags: Vec<bool>) -> Result<BakeScene, BakeError> {
        if flags.len() != self.lights.len() {
            return Err(BakeError::Light {
                index: flags.len().min(self.lights.len()),
                problem: format!(
                    "{} indirect-only flags for {} lights",
                    flags.len(),
                    self.lights.len()
                ),
            });
        }
        self.indirect_only = flags;
        Ok(self)
    }

    /// The irradiance the punctual lights put on a surface at `p` with unit normal `n`
    /// (shadow rays included): illuminance × cos for the sun; intensity × cos × the renderer's
    /// distance attenuation (and spot falloff) for point and spot lights. Exact: no sampling.
    pub fn direct(&self, p: Vec3, n: Vec3) -> Vec3 {
        self.direct_of(p, n, false)
    }

    /// [`BakeScene::direct`] of every light, or (`baked_only`) of those not drawn in real time.
    fn direct_of(&self, p: Vec3, n: Vec3, baked_only: bool) -> Vec3 {
        let origin = p + n * self.epsilon;
        let mut e = Vec3::ZERO;
        for (l, &skip) in self.lights.iter().zip(&self.indirect_only) {
            if baked_only && skip {
                continue;
            }
            match *l {
                Light::Directional {
                    direction,
                    illuminance,
                } => {
                    let wi = -direction.normalize();
                    let cos = n.dot(wi);
                    if cos > 0.0 && !self.blocked(origin, wi, self.far) {
                        e += illuminance * cos;
                    }
                }
                Light::Point {
                    position,
                    intensity,
                    range,
                } => e += self.punctual(p, origin, n, position, intensity, range, None),
                Light::Spot {
                    position,
                    direction,
                    intensity,
                    range,
                    inner,
                    outer,
                } => {
                    let cone = (direction.normalize(), inner, outer);
                    e += self.punctual(p, origin, n, position, intensity, range, Some(cone));
                }
            }
        }
        e
    }

    /// Whether a surface point `p` with unit normal `n` sees the open sky along `dir` (the
    /// shadow ray leaves from `p` lifted off its face, as the direct light's do).
    pub fn sees_along(&self, p: Vec3, n: Vec3, dir: Vec3) -> bool {
        let Some(dir) = dir.try_normalize() else {
            return false;
        };
        !self.blocked(p + n * self.epsilon, dir, self.far)
    }

    /// Whether a surface point `p` with unit normal `n` sees the point `target` (the shadow ray
    /// leaves from `p` lifted off its face and stops just short of `target`, as a point
    /// light's does).
    pub fn sees_point(&self, p: Vec3, n: Vec3, target: Vec3) -> bool {
        let origin = p + n * self.epsilon;
        let to = target - origin;
        let d = to.length();
        if !d.is_finite() {
            return false;
        }
        if d <= self.epsilon {
            return true;
        }
        !self.blocked(origin, to / d, d - self.epsilon)
    }

    /// Whether `light` reaches a surface point `p` (unit normal `n`) past the geometry: None
    /// where the light does not reach at all (beyond its range), else whether its shadow ray
    /// gets through — a shadow-mask texel's or an occlusion probe's value.
    pub fn mask_visibility(&self, p: Vec3, n: Vec3, light: &MaskLight) -> Option<bool> {
        match light.source {
            MaskSource::Directional { direction } => Some(self.sees_along(p, n, -direction)),
            MaskSource::Local { position, range } => {
                let d = p.distance(position);
                if range.is_some_and(|r| d.is_nan() || d >= r) {
                    return None;
                }
                Some(self.sees_point(p, n, position))
            }
        }
    }

    /// Whether a ray from `origin` along `dir` first meets a triangle's back (its winding's
    /// normal facing along the ray); false when it escapes.
    pub fn hits_back_face(&self, origin: Vec3, dir: Vec3) -> bool {
        let Some(hit) = self.cast(origin, dir, self.far) else {
            return false;
        };
        self.face_normals
            .get(self.triangle_of(&hit))
            .is_some_and(|n| n.dot(dir) > 0.0)
    }

    /// The light arriving at `p` straight from each light whose direct light is baked (not
    /// the mixed ones): (unit direction towards the light, irradiance on a surface facing it),
    /// shadow rays included — what a probe adds as a delta lobe.
    pub fn incident_baked(&self, p: Vec3) -> Vec<(Vec3, Vec3)> {
        let mut out = Vec::new();
        for (l, &mixed) in self.lights.iter().zip(&self.indirect_only) {
            if mixed {
                continue;
            }
            let (wi, e) = match *l {
                Light::Directional {
                    direction,
                    illuminance,
                } => {
                    let wi = -direction.normalize();
                    if self.blocked(p, wi, self.far) {
                        continue;
                    }
                    (wi, illuminance)
                }
                Light::Point {
                    position,
                    intensity,
                    range,
                } => {
                    // Facing the light: cos = 1.
                    let wi = (position - p).normalize_or_zero();
                    (
                        wi,
                        self.punctual(p, p, wi, position, intensity, range, None),
                    )
                }
                Light::Spot {
                    position,
                    direction,
                    intensity,
                    range,
                    inner,
                    outer,
                } => {
                    let wi = (position - p).normalize_or_zero();
                    let cone = Some((direction.normalize(), inner, outer));
                    (
                        wi,
                        self.punctual(p, p, wi, position, intensity, range, cone),
                    )
                }
            };
            if e.max_element() > 0.0 && wi != Vec3::ZERO {
                out.push((wi, e));
            }
        }
        out
    }

    /// A point or spot light's irradiance at `p` (the shadow ray leaves from `origin`, `p`
    /// lifted off its surface).
    #[allow(clippy::too_many_arguments)]
    fn punctual(
        &self,
        p: Vec3,
        origin: Vec3,
        n: Vec3,
        position: Vec3,
        intensity: Vec3,
        range: Option<f32>,
        cone: Option<(Vec3, f32, f32)>,
    ) -> Vec3 {
        let to = position - p;
        let d2 = to.length_squared();
        let Some(wi) = to.try_normalize() else {
            return Vec3::ZERO;
        };
        let cos = n.dot(wi);
        if cos <= 0.0 {
            return Vec3::ZERO;
        }
        let inv_r2 = range.map_or(0.0, |r| 1.0 / (r * r));
        let mut a = engine_core::light::distance_attenuation(d2, inv_r2);
        if let Some((axis, inner, outer)) = cone {
            let (scale, offset) = engine_core::light::cone_scale_offset(inner, outer);
            a *= engine_core::light::spot_falloff((-wi).dot(axis), scale, offset);
        }
        if a <= 0.0 {
            return Vec3::ZERO;
        }
        let to_light = position - origin;
        let d = to_light.length();
        if self.blocked(origin, to_light / d, d - self.epsilon) {
            return Vec3::ZERO;
        }
        intensity * cos * a
    }

    /// One sample of the irradiance the emissive triangles put on a surface at `p` with unit
    /// normal `n` (next-event estimation): an emitter chosen in proportion to its power, a
    /// uniform point on it, its radiance × cos at both ends / d² over the pdf, behind a shadow
    /// ray, weighted by the power heuristic against the cosine-sampled bounce that could have
    /// found the same point (multiple importance sampling: the bounce adds the other share
    /// when it hits an emitter, so nothing is counted twice, and neither a distant small
    /// emitter nor a near large one makes fireflies). Zero without emitters.
    pub fn emitter_sample(&self, p: Vec3, n: Vec3, rng: &mut Pcg32) -> Vec3 {
        let Some(&total) = self.emitter_cdf.last() else {
            return Vec3::ZERO;
        };
        let u = rng.next_f32() * total;
        let k = self
            .emitter_cdf
            .partition_point(|&c| c <= u)
            .min(self.emitters.len() - 1);
        let e = &self.emitters[k];
        // A uniform point on the triangle (the square-root warp).
        let (r1, r2) = (rng.next_f32().sqrt(), rng.next_f32());
        let y =
            e.corners[0] * (1.0 - r1) + e.corners[1] * (r1 * (1.0 - r2)) + e.corners[2] * (r1 * r2);
        let to = y - p;
        let d2 = to.length_squared();
        if d2 <= 1e-12 {
            return Vec3::ZERO;
        }
        let d = d2.sqrt();
        let wi = to / d;
        let cos_x = n.dot(wi);
        let cos_y = e.normal.dot(wi).abs();
        if cos_x <= 0.0 || cos_y <= 1e-6 {
            return Vec3::ZERO;
        }
        let origin = p + n * self.epsilon;
        // Stop short of the emitter itself (its own triangle would count as a blocker).
        let reach = (y - origin).length() * (1.0 - 1e-4) - self.epsilon;
        if reach > 0.0
            && self
                .queries
                .ray_any(origin, (y - origin).normalize(), reach)
        {
            return Vec3::ZERO;
        }
        // Both strategies' densities in solid angle at wi.
        let light = self.emitter_pdf(k, d2, cos_y);
        let bounce = cos_x * std::f32::consts::FRAC_1_PI;
        let w = light * light / (light * light + bounce * bounce);
        // E-estimate: L cos_x / pdf (pdf = light), times the MIS weight.
        e.emission * (w * cos_x / light)
    }

    /// Emitter `k`'s emitter-sampling density in solid angle for a point `d2` away seen at
    /// `cos_y` on the emitter: the chance of choosing it × d² / (its area × cos_y).
    fn emitter_pdf(&self, k: usize, d2: f32, cos_y: f32) -> f32 {
        let total = self.emitter_cdf.last().copied().unwrap_or(1.0);
        let chosen =
            (self.emitter_cdf[k] - if k > 0 { self.emitter_cdf[k - 1] } else { 0.0 }) / total;
        chosen * d2 / (self.emitters[k].area * cos_y.max(1e-6))
    }

    /// One path's radiance arriving at `origin` from direction `-dir` (what a camera at
    /// `origin` looking along `dir` sees), and the rays it took.
    pub fn trace(
        &self,
        origin: Vec3,
        dir: Vec3,
        rng: &mut Pcg32,
        settings: &TraceSettings,
    ) -> (Vec3, u32) {
        self.trace_from(origin, dir, rng, settings, None)
    }

    /// [`BakeScene::trace`]; `sampled_at`: the normal of the surface at `origin` when the
    /// caller sampled the emitters there and `dir` was cosine-distributed about it (the first
    /// hit's emission then takes the bounce's MIS share; None: all of it, as a camera sees).
    fn trace_from(
        &self,
        origin: Vec3,
        dir: Vec3,
        rng: &mut Pcg32,
        settings: &TraceSettings,
        sampled_at: Option<Vec3>,
    ) -> (Vec3, u32) {
        let nee = settings.emitter_sampling && !self.emitters.is_empty();
        let Some(mut dir) = dir.try_normalize() else {
            return (Vec3::ZERO, 0);
        };
        let mut origin = origin;
        let mut throughput = Vec3::ONE;
        let mut radiance = Vec3::ZERO;
        let mut rays = 0;
        // The normal the current ray was cosine-sampled about, where emitters were sampled.
        let mut from = if nee { sampled_at } else { None };
        for bounce in 0..=settings.max_bounces {
            rays += 1;
            let Some(hit) = self.cast(origin, dir, self.far) else {
                radiance += throughput * self.sky;
                break;
            };
            let index = self.triangle_of(&hit);
            let mut s = self.surfaces[index];
            if !self.textured.is_empty() {
                s.albedo = self.albedo_at(index, hit.point);
            }
            if s.emission.max_element() > 0.0 {
                // The bounce's MIS share where the vertex before sampled the emitters too.
                let w = match (from, self.emitter_of.get(index).copied()) {
                    (Some(n), Some(k)) if k != u32::MAX => {
                        let bounce_pdf = n.dot(dir).max(0.0) * std::f32::consts::FRAC_1_PI;
                        let d2 = (hit.point - origin).length_squared();
                        let cos_y = self.emitters[k as usize].normal.dot(dir).abs();
                        let light = self.emitter_pdf(k as usize, d2, cos_y);
                        bounce_pdf * bounce_pdf / (bounce_pdf * bounce_pdf + light * light)
                    }
                    _ => 1.0,
                };
                radiance += throughput * s.emission * w;
            }
            // The punctual lights' and (sampled) emitters' reflected light (Lambertian:
            // albedo / π × irradiance).
            if s.albedo.max_element() > 0.0 {
                let mut e = Vec3::ZERO;
                if !self.lights.is_empty() {
                    e += self.direct(hit.point, hit.normal);
                }
                if nee {
                    e += self.emitter_sample(hit.point, hit.normal, rng);
                }
                radiance += throughput * s.albedo * std::f32::consts::FRAC_1_PI * e;
            }
            throughput *= s.albedo;
            if bounce >= settings.rr_after {
                let survive = throughput.max_element().min(0.95);
                if survive <= 0.0 || rng.next_f32() >= survive {
                    break;
                }
                throughput /= survive;
            } else if throughput.max_element() <= 0.0 {
                break;
            }
            // The hit's normal faces where the ray came from: bounce into that side.
            dir = cosine_sample(hit.normal, rng);
            origin = hit.point + hit.normal * self.epsilon;
            from = nee.then_some(hit.normal);
        }
        (radiance, rays)
    }

    /// The mean radiance of `samples` paths from `origin` along `dir` (seed and stream fix the
    /// numbers), with the sample standard error of that mean, per channel.
    pub fn radiance(
        &self,
        origin: Vec3,
        dir: Vec3,
        samples: u32,
        seed: u64,
        settings: &TraceSettings,
    ) -> Estimate {
        let mut rng = Pcg32::new(seed, 0);
        let mut acc = Accumulator::default();
        for _ in 0..samples {
            let (l, rays) = self.trace(origin, dir, &mut rng, settings);
            acc.add(l, rays);
        }
        acc.estimate()
    }

    /// The irradiance on a surface at `p` with unit normal `n`: the punctual lights' direct
    /// share ([`BakeScene::direct`], exact; without the lights marked
    /// [`BakeScene::with_indirect_only`]) plus `π ×` the mean radiance of `samples` paths
    /// leaving along cosine-distributed directions about `n` (their pdf is cos θ / π, so the
    /// estimator of ∫ L cos θ dω is π L), with one emitter sample per path at `p` (MIS with
    /// the paths' first hits, [`BakeScene::emitter_sample`]).
    pub fn irradiance(
        &self,
        p: Vec3,
        n: Vec3,
        samples: u32,
        seed: u64,
        stream: u64,
        settings: &TraceSettings,
    ) -> Estimate {
        let Some(n) = n.try_normalize() else {
            return Estimate::default();
        };
        let mut rng = Pcg32::new(seed, stream);
        let mut acc = Accumulator::default();
        let origin = p + n * self.epsilon;
        for _ in 0..samples {
            let d = cosine_sample(n, &mut rng);
            // With emitter sampling, the emitters' direct light is one emitter sample here plus
            // the path's first hit, each with its MIS share.
            let nee = settings.emitter_sampling && !self.emitters.is_empty();
            let (l, rays) = self.trace_from(origin, d, &mut rng, settings, nee.then_some(n));
            let mut v = l * std::f32::consts::PI;
            if nee {
                v += self.emitter_sample(p, n, &mut rng);
            }
            acc.add(v, rays);
        }
        // The punctual lights' direct share is exact (no variance): added to the mean (but
        // not that of lights the renderer draws in real time).
        let mut e = acc.estimate();
        e.mean += self.direct_of(p, n, true);
        e
    }

    /// [`BakeScene::irradiance`] at many points, split over `threads` threads (0: all cores).
    /// Point `k` uses stream `k` of `seed`, so the result does not depend on the thread count.
    pub fn irradiance_many(
        &self,
        points: &[(Vec3, Vec3)],
        samples: u32,
        seed: u64,
        threads: usize,
        settings: &TraceSettings,
    ) -> Vec<Estimate> {
        self.irradiance_many_with(points, samples, seed, threads, settings, &|_, _| {})
    }

    /// [`BakeScene::irradiance_many`], calling `progress(done, total)` after each point (from
    /// the tracing threads: the callback decides how often to show it).
    pub fn irradiance_many_with(
        &self,
        points: &[(Vec3, Vec3)],
        samples: u32,
        seed: u64,
        threads: usize,
        settings: &TraceSettings,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Vec<Estimate> {
        let counter = std::sync::atomic::AtomicUsize::new(0);
        let done = &counter;
        let total = points.len();
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        let chunk = points.len().div_ceil(threads.max(1)).max(1);
        std::thread::scope(|scope| {
            let handles: Vec<_> = points
                .chunks(chunk)
                .enumerate()
                .map(|(c, part)| {
                    scope.spawn(move || {
                        part.iter()
                            .enumerate()
                            .map(|(i, &(p, n))| {
                                let k = (c * chunk + i) as u64;
                                let e = self.irradiance(p, n, samples, seed, k, settings);
                                let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                                progress(d + 1, total);
                                e
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().expect("a tracing thread panicked"))
                .collect()
        })
    }
}

/// A Monte Carlo mean with its standard error.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Estimate {
    pub mean: Vec3,
    /// The sample standard deviation over √samples, per channel.
    pub standard_error: Vec3,
    pub rays: u64,
}

#[derive(Default)]
struct Accumulator {
    n: u64,
    sum: [f64; 3],
    sum_sq: [f64; 3],
    rays: u64,
}

impl Accumulator {
    fn add(&mut self, v: Vec3, rays: u32) {
        self.n += 1;
        self.rays += rays as u64;
        for (k, x) in v.to_array().into_iter().enumerate() {
            self.sum[k] += x as f64;
            self.sum_sq[k] += x as f64 * x as f64;
        }
    }

    fn estimate(&self) -> Estimate {
        if self.n == 0 {
            return Estimate::default();
        }
        let n = self.n as f64;
        let mean = self.sum.map(|s| s / n);
        let se = std::array::from_fn::<f64, 3, _>(|k| {
            let var = if self.n > 1 {
                ((self.sum_sq[k] - n * mean[k] * mean[k]) / (n - 1.0)).max(0.0)
            } else {
                0.0
            };
            (var / n).sqrt()
        });
        Estimate {
            mean: Vec3::new(mean[0] as f32, mean[1] as f32, mean[2] as f32),
            standard_error: Vec3::new(se[0] as f32, se[1] as f32, se[2] as f32),
            rays: self.rays,
        }
    }
}

/// A direction about unit `n` with density cos θ / π (Malley's method: a uniform point on the
/// unit disc lifted to the hemisphere).
pub fn cosine_sample(n: Vec3, rng: &mut Pcg32) -> Vec3 {
    let (u1, u2) = (rng.next_f32(), rng.next_f32());
    let r = u1.sqrt();
    let phi = std::f32::consts::TAU * u2;
    let (x, y) = (r * phi.cos(), r * phi.sin());
    let z = (1.0 - u1).max(0.0).sqrt();
    let (t, b) = n.any_orthonormal_pair();
    (t * x + b * y + n * z).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_samples_have_the_cosine_moments() {
        // E[cos θ] = 2/3 and E[cos² θ] = 1/2 under the density cos θ / π.
        let n = Vec3::new(0.3, -0.5, 0.8).normalize();
        let mut rng = Pcg32::new(3, 9);
        let count = 200_000;
        let (mut m1, mut m2) = (0.0f64, 0.0f64);
        for _ in 0..count {
            let d = cosine_sample(n, &mut rng);
            assert!((d.length() - 1.0).abs() < 1e-5);
            let c = d.dot(n) as f64;
            assert!(c >= -1e-6, "{c}");
            m1 += c;
            m2 += c * c;
        }
        let (m1, m2) = (m1 / count as f64, m2 / count as f64);
        assert!((m1 - 2.0 / 3.0).abs() < 3e-3, "{m1}");
        assert!((m2 - 0.5).abs() < 3e-3, "{m2}");
    }
}
