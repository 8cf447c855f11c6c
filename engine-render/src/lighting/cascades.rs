//! Cascaded shadow maps of a directional light (pure CPU: no Vulkan here).
//!
//! The view range up to the shadow distance is cut into up to four slices at the settings'
//! split ratios. Each slice is covered by the smallest sphere around it — a sphere, not a
//! box, because its radius depends only on the projection and the slice, never on where the
//! camera looks, so a turning camera keeps the same texel size. Each sphere is seen by an
//! orthographic projection along the light, `2r` wide, whose centre is snapped to whole
//! shadow-map texels in a light space whose rotation depends only on the light's direction:
//! the map then moves over the world in whole texels and a static scene's shadows do not
//! shimmer while the camera moves or turns (**stable cascades**; `stable: false` turns the
//! snapping off, for the test that shows the difference).
//!
//! The projection's depth range spans the sphere only; casters between the light and the
//! sphere are flattened onto its near plane (**pancaking**: depth clamp, or a clamp in the
//! caster's vertex shader where the device has none), so they still cast. Receivers pick
//! the first sphere that contains them (the shader does the same with the same numbers).

use engine_core::math::{Mat4, Vec3, Vec4};

use engine_core::math::camera::rh::view::look_at_mat4 as look_at;

/// How neighbouring cascades meet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CascadeBlend {
    /// The nearer cascade ends abruptly.
    Hard,
    /// In the last `cascade_fade` of a cascade's radius its shadow is mixed with the next's.
    Soft,
    /// In that band a per-pixel threshold (a fixed pattern of screen position) picks one of
    /// the two: no second lookup, deterministic for a given frame.
    Dither,
}

impl CascadeBlend {
    /// Its code in the shader's shadow data.
    pub fn code(self) -> u32 {
        match self {
            CascadeBlend::Hard => 0,
            CascadeBlend::Soft => 1,
            CascadeBlend::Dither => 2,
        }
    }
}

/// How a directional light's cascades are laid out (the profile gives the count; the rest
/// has engine defaults a game may change per frame through `Renderer::shadows`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CascadeSettings {
    /// 1..=4.
    pub count: u32,
    /// Where cascade `i` ends, as a fraction of the shadow distance (the last ends at 1).
    pub splits: [f32; 3],
    /// Shadows end this far from the camera (metres, along the view direction).
    pub distance: f32,
    /// The last fraction of `distance` over which shadows fade out.
    pub distance_fade: f32,
    /// The last fraction of each cascade's radius in which it blends into the next.
    pub cascade_fade: f32,
    pub blend: CascadeBlend,
    /// Snap each cascade to whole texels (on unless a test shows why).
    pub stable: bool,
}

impl Default for CascadeSettings {
    /// Four cascades over 50 m at Unity's default split ratios, soft blend over a tenth of
    /// each cascade, fading out over the last tenth of the distance.
    fn default() -> Self {
        CascadeSettings {
            count: 4,
            splits: [0.067, 0.2, 0.467],
            distance: 50.0,
            distance_fade: 0.1,
            cascade_fade: 0.1,
            blend: CascadeBlend::Soft,
            stable: true,
        }
    }
}

/// One cascade of a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cascade {
    /// World → shadow clip space (x, y in [-1, 1] over the tile, depth 0 at the near plane).
    pub view_proj: Mat4,
    /// The sphere it covers (world space).
    pub center: Vec3,
    pub radius: f32,
    /// World size of one shadow-map texel (`2 radius / tile`).
    pub texel: f32,
    /// Where its view-range slice starts and ends (metres along the view direction).
    pub slice: (f32, f32),
    /// Metres from its near plane to its far plane (depth 0 to 1).
    pub depth_range: f32,
}

/// The rotation from world to the light's space: looking along the light (−Z towards where
/// it shines) with an up vector that depends only on the direction. `to_light` must be unit.
pub fn light_rotation(to_light: Vec3) -> Mat4 {
    let forward = -to_light;
    let up = if forward.y.abs() > 0.99 {
        Vec3::X
    } else {
        Vec3::Y
    };
    look_at(Vec3::ZERO, forward, up)
}

/// The smallest sphere holding the view-space slice between the distances `d0 < d1` of the
/// projection `proj` (any projection: the slice's 8 corners are unprojected). Returns the
/// view-space centre and the radius.
pub fn slice_sphere(proj: Mat4, d0: f32, d1: f32) -> Option<(Vec3, f32)> {
    let inv = proj.inverse();
    let ndc_z = |d: f32| {
        let c = proj * Vec4::new(0.0, 0.0, -d, 1.0);
        c.z / c.w
    };
    let rect = |d: f32| -> Option<[Vec3; 4]> {
        let z = ndc_z(d);
        let mut out = [Vec3::ZERO; 4];
        for (i, (x, y)) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)]
            .into_iter()
            .enumerate()
        {
            let p = inv * Vec4::new(x, y, z, 1.0);
            if !p.is_finite() || p.w.abs() < 1e-20 {
                return None;
            }
            out[i] = p.truncate() / p.w;
        }
        Some(out)
    };
    let (near, far) = (rect(d0)?, rect(d1)?);
    let nc = (near[0] + near[3]) * 0.5;
    let fc = (far[0] + far[3]) * 0.5;
    let a2 = near
        .iter()
        .map(|p| p.distance_squared(nc))
        .fold(0.0, f32::max);
    let b2 = far
        .iter()
        .map(|p| p.distance_squared(fc))
        .fold(0.0, f32::max);
    // The centre on the axis from the near rectangle's centre to the far one's, where the two
    // rectangles' corners are equally far (clamped to the segment).
    let axis = fc - nc;
    let len = axis.length();
    if len.is_nan() || len <= 0.0 || !len.is_finite() {
        return None;
    }
    let t = ((len * len + b2 - a2) / (2.0 * len * len)).clamp(0.0, 1.0);
    let c = nc + axis * t;
    let r2 = near
        .iter()
        .chain(far.iter())
        .map(|p| p.distance_squared(c))
        .fold(0.0, f32::max);
    let r = r2.sqrt();
    (r.is_finite() && r > 0.0 && c.is_finite()).then_some((c, r))
}

/// Where cascade `i` of `count` starts and ends (metres along the view direction).
pub fn slice_of(s: &CascadeSettings, near: f32, i: u32) -> (f32, f32) {
    let count = s.count.clamp(1, 4);
    let at = |k: u32| -> f32 {
        if k == 0 {
            near
        } else if k >= count {
            s.distance
        } else {
            (s.splits[k as usize - 1] * s.distance).max(near)
        }
    };
    (at(i), at(i + 1))
}

/// The camera's near distance from its projection (the view distance whose NDC depth is 0).
pub fn near_of(proj: Mat4) -> Option<f32> {
    let inv = proj.inverse();
    let p = inv * Vec4::new(0.0, 0.0, 0.0, 1.0);
    let d = -(p.z / p.w);
    (d.is_finite() && d > 0.0).then_some(d)
}

/// The cascades of one directional light for a camera (`view`, `proj`), each rendered into a
/// `tile` × `tile` region; `pull_back` moves the near plane towards the light beyond the
/// sphere (the light's `near_plane` setting). Empty when the camera or light is degenerate.
pub fn cascades(
    view: Mat4,
    proj: Mat4,
    to_light: Vec3,
    s: &CascadeSettings,
    tile: u32,
    pull_back: f32,
) -> Vec<Cascade> {
    let to_light = to_light.normalize_or_zero();
    let inv_view = view.inverse();
    if to_light == Vec3::ZERO || !inv_view.is_finite() || tile == 0 {
        return Vec::new();
    }
    let Some(near) = near_of(proj) else {
        return Vec::new();
    };
    if s.distance.is_nan() || s.distance <= near || !s.distance.is_finite() {
        return Vec::new();
    }
    let rot = light_rotation(to_light);
    let pull = if pull_back.is_finite() {
        pull_back.max(0.0)
    } else {
        0.0
    };
    let mut out = Vec::new();
    for i in 0..s.count.clamp(1, 4) {
        let (d0, d1) = slice_of(s, near, i);
        if d1.is_nan() || d1 <= d0 {
            continue;
        }
        let Some((c_view, radius)) = slice_sphere(proj, d0, d1) else {
            return Vec::new();
        };
        let center = inv_view.transform_point3(c_view);
        out.push(over_sphere(
            center,
            radius,
            &rot,
            tile,
            pull,
            s.stable,
            (d0, d1),
        ));
    }
    out
}

/// The cascade that covers the world sphere (`center`, `radius`) seen along the light whose
/// light-space rotation is `rot` (`light_rotation`), in a `tile`-texel tile: an orthographic
/// projection `2 radius` wide, its near plane `pull` beyond the sphere towards the light,
/// its centre snapped to whole texels when `stable`. `slice` is recorded as given.
pub fn over_sphere(
    center: Vec3,
    radius: f32,
    rot: &Mat4,
    tile: u32,
    pull: f32,
    stable: bool,
    slice: (f32, f32),
) -> Cascade {
    let texel = 2.0 * radius / tile.max(1) as f32;
    let mut c = rot.transform_point3(center);
    if stable {
        c = (c / texel).round() * texel;
    }
    let zn = c.z + radius + pull;
    let zf = c.z - radius;
    // x: (p − c) / r; y: (c − p) / r (Vulkan's y points down, as the cameras'
    // projections flip it: triangles keep their winding, so back faces are culled as in
    // the camera's view); depth: (zn − z) / (zn − zf).
    let depth = 1.0 / (zn - zf);
    let proj = Mat4::from_cols(
        Vec4::new(1.0 / radius, 0.0, 0.0, 0.0),
        Vec4::new(0.0, -1.0 / radius, 0.0, 0.0),
        Vec4::new(0.0, 0.0, -depth, 0.0),
        Vec4::new(-c.x / radius, c.y / radius, zn * depth, 1.0),
    );
    Cascade {
        view_proj: proj * *rot,
        center: rot.inverse().transform_point3(c),
        radius,
        texel,
        slice,
        depth_range: zn - zf,
    }
}

/// What a directional light's shadow fit is given each frame.
#[derive(Debug, Clone, Copy)]
pub struct FitInput<'a> {
    /// The camera the shadows are fitted to.
    pub view: Mat4,
    pub proj: Mat4,
    /// Unit vector towards the light.
    pub to_light: Vec3,
    pub settings: &'a CascadeSettings,
    /// Texels on a side of one tile (the profile's `directional_tile`).
    pub tile: u32,
    /// The light's `near_plane` setting: how far beyond a cascade's sphere casters still
    /// render towards the light (everything nearer is pancaked onto the near plane anyway).
    pub pull_back: f32,
    /// A sphere (world) holding every shadow caster of the frame, None when there are none.
    pub casters: Option<(Vec3, f32)>,
}

/// Where a directional light's shadow tiles go: the subsystem a profile replaces
/// (`Profile::shadow_fit`). It returns up to four cascades, nearest first; receivers take the
/// first whose sphere holds them (the lit shader tests the same spheres), so the spheres must
/// cover what should be shadowed. Each cascade's `view_proj` maps its sphere's square across
/// the light to the tile and its depth range to 0..1 (`over_sphere` builds one). The renderer
/// drops a cascade with a non-finite projection or a radius that is not positive (that part
/// of the view is then unshadowed) and any beyond the fourth, and reuses a tile while its
/// projection and casters are unchanged (a fit that does not move keeps its tiles).
pub trait ShadowFit: Send + Sync {
    fn name(&self) -> &'static str;
    fn fit(&self, input: &FitInput<'_>) -> Vec<Cascade>;
}

/// The engine's fit: stable cascades over the view's slices (`cascades`), on every profile
/// unless it says otherwise.
pub struct ViewCascades;

impl ShadowFit for ViewCascades {
    fn name(&self) -> &'static str {
        "view cascades"
    }
    fn fit(&self, i: &FitInput<'_>) -> Vec<Cascade> {
        cascades(i.view, i.proj, i.to_light, i.settings, i.tile, i.pull_back)
    }
}

/// One tile over every caster of the frame, whatever the camera does: for small levels on
/// weak devices. It moves only when the casters' sphere changes (a crate falling), so a static
/// level's shadow is drawn once and then reused however the camera moves or turns; its texel
/// is the casters' diameter over the tile, so it suits levels a few tiles' worth of texels
/// across. The shadow distance and its fade still apply; the cascade count is ignored.
pub struct WholeScene;

impl ShadowFit for WholeScene {
    fn name(&self) -> &'static str {
        "whole scene"
    }
    fn fit(&self, i: &FitInput<'_>) -> Vec<Cascade> {
        let Some((center, radius)) = i.casters else {
            return Vec::new();
        };
        let to_light = i.to_light.normalize_or_zero();
        if to_light == Vec3::ZERO || !center.is_finite() || !(radius > 0.0 && radius.is_finite()) {
            return Vec::new();
        }
        let rot = light_rotation(to_light);
        let near = near_of(i.proj).unwrap_or(0.0);
        vec![over_sphere(
            center,
            radius,
            &rot,
            i.tile,
            i.pull_back.max(0.0),
            i.settings.stable,
            (near, i.settings.distance),
        )]
    }
}

/// A sphere holding every sphere of `spheres` (centre at the middle of their bounding box,
/// radius to the farthest surface): None for none, or when none is finite.
pub fn enclosing_sphere(spheres: impl Iterator<Item = (Vec3, f32)>) -> Option<(Vec3, f32)> {
    let list: Vec<(Vec3, f32)> = spheres
        .filter(|(c, r)| c.is_finite() && r.is_finite() && *r >= 0.0)
        .collect();
    let (lo, hi) = list.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), (c, r)| (lo.min(*c - *r), hi.max(*c + *r)),
    );
    if list.is_empty() {
        return None;
    }
    let center = (lo + hi) * 0.5;
    let radius = list
        .iter()
        .map(|(c, r)| c.distance(center) + r)
        .fold(0.0, f32::max);
    Some((center, radius.max(1e-3)))
}

/// Whether a caster bounded by the sphere (`center`, `radius`) can shadow something inside
/// cascade `c`: it overlaps the cascade's square across the light and is not wholly beyond
/// its far side (everything nearer the light counts: it is pancaked).
pub fn casts_into(c: &Cascade, center: Vec3, radius: f32) -> bool {
    let p = c.view_proj * center.extend(1.0);
    // One NDC unit across the light is `radius` metres; depth 0..1 is `depth_range` metres.
    let rx = radius / c.radius;
    p.x.abs() <= 1.0 + rx && p.y.abs() <= 1.0 + rx && p.z <= 1.0 + radius / c.depth_range
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::CameraSetup;

    fn proj() -> Mat4 {
        CameraSetup::vulkan_perspective(60f32.to_radians(), 16.0 / 9.0, 0.1, 200.0)
    }

    /// The 8 corners of the view-space slice, computed independently from the FOV.
    fn corners(d0: f32, d1: f32) -> Vec<Vec3> {
        let ty = 30f32.to_radians().tan();
        let tx = ty * 16.0 / 9.0;
        let mut v = Vec::new();
        for d in [d0, d1] {
            for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
                v.push(Vec3::new(sx * tx * d, sy * ty * d, -d));
            }
        }
        v
    }

    #[test]
    fn an_enclosing_sphere_holds_every_sphere_and_skips_what_is_not_finite() {
        let mut seed = 7u32;
        let mut rnd = || {
            seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        for _ in 0..200 {
            let n = 1 + (rnd() * 8.0) as usize;
            let list: Vec<(Vec3, f32)> = (0..n)
                .map(|_| {
                    let c = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 40.0;
                    (c, rnd() * 5.0)
                })
                .collect();
            let (c, r) = enclosing_sphere(list.iter().copied()).unwrap();
            for (p, q) in &list {
                // Every point of every sphere: its centre plus its radius in any direction.
                assert!(
                    p.distance(c) + q <= r * (1.0 + 1e-5),
                    "{p} {q} outside {c} {r}"
                );
            }
            // And no bigger than the farthest sphere surface from its centre needs.
            let need = list
                .iter()
                .map(|(p, q)| p.distance(c) + q)
                .fold(0.0, f32::max);
            assert!(r <= need.max(1e-3) * (1.0 + 1e-5));
        }
        assert_eq!(enclosing_sphere(std::iter::empty()), None);
        assert_eq!(
            enclosing_sphere([(Vec3::NAN, 1.0), (Vec3::ZERO, f32::INFINITY)].into_iter()),
            None
        );
        let one = enclosing_sphere([(Vec3::NAN, 1.0), (Vec3::X, 2.0)].into_iter());
        assert_eq!(one, Some((Vec3::X, 2.0)));
    }

    #[test]
    fn a_whole_scene_fit_covers_its_casters_whatever_the_camera_does() {
        let to_light = Vec3::new(-0.6, 1.0, -0.25).normalize();
        let settings = CascadeSettings::default();
        let (center, radius) = (Vec3::new(3.0, 1.0, -2.0), 12.0);
        let casters = Some((center, radius));
        let fit_from = |eye: Vec3, at: Vec3| {
            WholeScene.fit(&FitInput {
                view: look_at(eye, at, Vec3::Y),
                proj: proj(),
                to_light,
                settings: &settings,
                tile: 1024,
                pull_back: 0.1,
                casters,
            })
        };
        let a = fit_from(Vec3::new(0.0, 2.0, 8.0), Vec3::ZERO);
        let b = fit_from(Vec3::new(-20.0, 9.0, 3.0), Vec3::new(5.0, 0.0, -7.0));
        assert_eq!(a, b, "the camera does not move it");
        assert_eq!(a.len(), 1);
        let c = a[0];
        assert!((c.texel - 24.0 / 1024.0).abs() < 1e-7);
        // The casters' sphere (computed here from its centre and radius, not through the
        // cascade) lands inside the tile and the depth range: its extreme points across the
        // light within one snapped texel of the tile's edge, and towards and away from it.
        let u = to_light.any_orthonormal_vector();
        let v = to_light.cross(u);
        for d in [u, -u, v, -v, to_light, -to_light] {
            let q = c.view_proj * (center + d * radius).extend(1.0);
            let slack = 1.0 + 2.0 * c.texel / radius;
            assert!(q.x.abs() <= slack && q.y.abs() <= slack, "{d}: {q}");
            assert!((-1e-4..=1.0 + 1e-4).contains(&q.z), "{d}: depth {}", q.z);
        }
        // No casters, or a light with no direction: no tile.
        let none = WholeScene.fit(&FitInput {
            view: Mat4::IDENTITY,
            proj: proj(),
            to_light,
            settings: &settings,
            tile: 1024,
            pull_back: 0.0,
            casters: None,
        });
        assert!(none.is_empty());
        let dark = WholeScene.fit(&FitInput {
            view: Mat4::IDENTITY,
            proj: proj(),
            to_light: Vec3::ZERO,
            settings: &settings,
            tile: 1024,
            pull_back: 0.0,
            casters,
        });
        assert!(dark.is_empty());
        // The engine's fit is `cascades` itself.
        let input = FitInput {
            view: look_at(Vec3::new(0.0, 2.0, 8.0), Vec3::ZERO, Vec3::Y),
            proj: proj(),
            to_light,
            settings: &settings,
            tile: 512,
            pull_back: 0.1,
            casters,
        };
        assert_eq!(
            ViewCascades.fit(&input),
            cascades(input.view, input.proj, to_light, &settings, 512, 0.1)
        );
    }

    #[test]
    fn slice_spheres_hold_their_slice_and_are_no_bigger_than_needed() {
        for (d0, d1) in [
            (0.1, 3.35),
            (3.35, 10.0),
            (10.0, 23.35),
            (23.35, 50.0),
            (0.1, 50.0),
        ] {
            let (c, r) = slice_sphere(proj(), d0, d1).unwrap();
            let pts = corners(d0, d1);
            let far = pts.iter().map(|p| p.distance(c)).fold(0.0, f32::max);
            assert!(far <= r * (1.0 + 1e-5), "{d0}..{d1}: corner at {far} > {r}");
            // The sphere through the farthest corner: a brute-force search along the axis
            // finds no smaller one that holds every corner.
            let best = (0..=20000)
                .map(|i| {
                    let z = -(d0 + (d1 - d0) * i as f32 / 20000.0);
                    let cc = Vec3::new(0.0, 0.0, z);
                    pts.iter().map(|p| p.distance(cc)).fold(0.0, f32::max)
                })
                .fold(f32::INFINITY, f32::min);
            assert!(
                r <= best * (1.0 + 1e-4),
                "{d0}..{d1}: {r} vs brute force {best}"
            );
            assert!(c.x.abs() < 1e-4 && c.y.abs() < 1e-4);
        }
    }

    #[test]
    fn the_radius_does_not_depend_on_where_the_camera_looks() {
        let s = CascadeSettings::default();
        let to_light = Vec3::new(0.3, 1.0, 0.2).normalize();
        let a = cascades(
            look_at(Vec3::new(1.0, 2.0, 3.0), Vec3::ZERO, Vec3::Y),
            proj(),
            to_light,
            &s,
            1024,
            0.0,
        );
        let b = cascades(
            look_at(
                Vec3::new(-7.0, 4.0, 0.5),
                Vec3::new(3.0, -1.0, 9.0),
                Vec3::Y,
            ),
            proj(),
            to_light,
            &s,
            1024,
            0.0,
        );
        assert_eq!(a.len(), 4);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.radius, y.radius);
            assert_eq!(x.texel, y.texel);
        }
        // Nested and increasing.
        for w in a.windows(2) {
            assert!(w[1].radius > w[0].radius);
            assert_eq!(w[0].slice.1, w[1].slice.0);
        }
        assert_eq!(a[3].slice.1, 50.0);
    }

    #[test]
    fn stable_cascades_move_in_whole_texels_and_unstable_ones_do_not() {
        let to_light = Vec3::new(0.3, 1.0, 0.2).normalize();
        let rot = light_rotation(to_light);
        for stable in [true, false] {
            let s = CascadeSettings {
                stable,
                ..Default::default()
            };
            let mut all_whole = true;
            for k in 0..50 {
                let eye = Vec3::new(0.013 * k as f32, 1.5, 0.007 * k as f32);
                let v = look_at(eye, eye + Vec3::new(0.2, -0.3, -1.0), Vec3::Y);
                for c in cascades(v, proj(), to_light, &s, 1024, 0.0) {
                    // The world origin lands on the texel grid's corners: a whole number of
                    // texels from the tile's edge.
                    let o = c.view_proj * Vec4::new(0.0, 0.0, 0.0, 1.0);
                    let u = (o.x * 0.5 + 0.5) * 1024.0;
                    let off = (u - u.round()).abs();
                    all_whole &= off < 2e-3;
                    // The sphere's centre projects to the tile's centre, and, snapped, lies a
                    // whole number of texels from the light-space origin.
                    let m = c.view_proj * c.center.extend(1.0);
                    assert!(m.x.abs() < 1e-3 && m.y.abs() < 1e-3, "{m}");
                    let lc = rot.transform_point3(c.center) / c.texel;
                    let whole =
                        (lc.x - lc.x.round()).abs() < 1e-2 && (lc.y - lc.y.round()).abs() < 1e-2;
                    all_whole &= whole;
                }
            }
            assert_eq!(all_whole, stable, "stable {stable}");
        }
    }

    #[test]
    fn every_receiver_in_a_sphere_projects_inside_its_tile_and_depth_range() {
        let to_light = Vec3::new(-0.4, 0.8, 0.45).normalize();
        let v = look_at(Vec3::new(2.0, 3.0, 4.0), Vec3::ZERO, Vec3::Y);
        let cs = cascades(v, proj(), to_light, &CascadeSettings::default(), 512, 0.5);
        for c in &cs {
            for i in 0..2000 {
                // Points on and in the sphere.
                let f = i as f32;
                let dir = Vec3::new((f * 0.7).sin(), (f * 1.3).cos(), (f * 0.37).sin()).normalize();
                let p = c.center + dir * c.radius * ((i % 7) as f32 / 6.0);
                let q = c.view_proj * p.extend(1.0);
                assert!(q.x.abs() <= 1.0 + 1e-4 && q.y.abs() <= 1.0 + 1e-4, "{q}");
                assert!(q.z >= 0.0 && q.z <= 1.0 + 1e-5, "{q}");
            }
            // A caster 100 m up towards the light still counts (pancaked) and lands below 0.
            let up = c.center + to_light * 100.0;
            assert!(casts_into(c, up, 0.5));
            assert!((c.view_proj * up.extend(1.0)).z < 0.0);
            // One wholly beyond the far side, or off to the side, does not.
            assert!(!casts_into(c, c.center - to_light * (c.radius + 2.0), 1.0));
            let side = light_rotation(to_light)
                .inverse()
                .transform_vector3(Vec3::X);
            assert!(!casts_into(c, c.center + side * (c.radius + 2.0), 1.0));
            assert!(casts_into(c, c.center + side * (c.radius + 0.5), 1.0));
        }
    }

    #[test]
    fn degenerate_inputs_give_no_cascades_instead_of_nan() {
        let v = look_at(Vec3::new(0.0, 1.0, 5.0), Vec3::ZERO, Vec3::Y);
        let s = CascadeSettings::default();
        assert!(cascades(v, proj(), Vec3::ZERO, &s, 1024, 0.0).is_empty());
        assert!(cascades(v, proj(), Vec3::NAN, &s, 1024, 0.0).is_empty());
        assert!(cascades(Mat4::NAN, proj(), Vec3::Y, &s, 1024, 0.0).is_empty());
        assert!(cascades(v, Mat4::ZERO, Vec3::Y, &s, 1024, 0.0).is_empty());
        assert!(cascades(v, proj(), Vec3::Y, &s, 0, 0.0).is_empty());
        let short = CascadeSettings {
            distance: 0.05,
            ..s
        };
        assert!(cascades(v, proj(), Vec3::Y, &short, 1024, 0.0).is_empty());
        // Straight down (the up vector switches) and a NaN pull-back are fine.
        let down = cascades(v, proj(), Vec3::Y, &s, 1024, f32::NAN);
        assert_eq!(down.len(), 4);
        assert!(down.iter().all(|c| c.view_proj.is_finite()));
        // More than four cascades asked: four.
        let many = CascadeSettings { count: 9, ..s };
        assert_eq!(cascades(v, proj(), Vec3::Y, &many, 1024, 0.0).len(), 4);
    }
}
