//! LOD selection and dithered cross-fades, per view and frame.
//!
//! Each group's coverage (engine-core's `lod`: the bounding sphere's screen height over the
//! viewport's, `r / (d tan(fov_y / 2))`) times the group's bias times the profile's
//! (`RenderConfig::lod_bias`) selects a level. When the selection changes on screen, the old
//! and new levels both draw for the group's `fade_seconds` of `FrameSettings::time`, with
//! complementary screen-space dither: pixel `p` shows the more detailed of the two where
//! `d(p) < v`, the other where `d(p) > v`, with `d` an 8x8 Bayer threshold (`(k + 0.5) / 64`)
//! and `v` the detailed level's visibility quantised to 1/64 — so no pixel of the pair's
//! common footprint is drawn twice or left out, and since each level's visibility is
//! continuous in time a fade that turns back mid-way does not pop either. Only the draws of a
//! fading group take the `LOD_FADE` variant (its discard costs early depth tests); levels not
//! selected are not evaluated at all (no culling test, no light count, no draw, no caster).
//! A group off screen switches at once (nobody sees it), and a fade runs to its end before
//! the next one starts (unless it turns back).

use engine_core::lod::LodGroup;
use engine_core::math::Vec3;
use engine_core::scene::Scene;

use crate::camera::{CameraSetup, Frustum};

/// Steps a cross-fade's visibility is quantised to (the Bayer matrix's 8 x 8 thresholds).
pub const FADE_STEPS: f32 = 64.0;

/// What one node draws this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NodeLod {
    /// As without LOD.
    Draw,
    /// Its level is not selected: not drawn, not cast.
    Hidden,
    /// Mid cross-fade: the signed visibility the shader's dither reads (`DrawData.material.y`).
    /// Positive: shown where `d(p) < v`; negative: where `1 - d(p) < -v`.
    Fade(f32),
}

/// A group's state between frames.
#[derive(Debug, Clone, Copy, PartialEq)]
struct GroupState {
    /// The level drawn (the group's level count: none).
    shown: u8,
    /// A cross-fade in progress: the level it goes to and when it began.
    fade: Option<(u8, f32)>,
}

/// The LOD state of one scene across frames (the renderer keeps one per scene slot).
#[derive(Debug, Clone, Default)]
pub struct LodStates {
    groups: Vec<GroupState>,
}

/// The screen-relative height of a sphere (centre, radius) seen by `camera`: its projected
/// diameter over the viewport's height, `r / (d tan(fov_y / 2))` in perspective (`d` the
/// distance from the eye; infinite with the eye inside) and `r / half height` in an
/// orthographic view. Zero for a sphere that is not finite.
pub fn screen_coverage(camera: &CameraSetup, center: Vec3, radius: f32) -> f32 {
    if !center.is_finite() || !radius.is_finite() || radius <= 0.0 {
        return 0.0;
    }
    // 1 / tan(fov_y / 2), or 1 / half height for an orthographic projection.
    let sy = camera.proj.y_axis.y.abs();
    if camera.proj.z_axis.w != 0.0 {
        let d = (center - camera.position).length();
        if d <= radius {
            return f32::INFINITY;
        }
        radius * sy / d
    } else {
        radius * sy
    }
}

/// The dither threshold of pixel (x, y) in (0, 1): the 8 x 8 Bayer matrix's rank, plus a half,
/// over 64. Mirrors `lod_dither` in shaders/common/scene.wgsl.
pub fn dither(x: u32, y: u32) -> f32 {
    let (a, b) = ((x ^ y) & 7, y & 7);
    let mut rank = 0;
    for i in 0..3 {
        rank |= ((a >> i) & 1) << (2 * (2 - i) + 1);
        rank |= ((b >> i) & 1) << (2 * (2 - i));
    }
    (rank as f32 + 0.5) / FADE_STEPS
}

/// Whether a draw with `NodeLod::Fade(v)` covers pixel (x, y) (the shader's test).
pub fn covers(v: f32, x: u32, y: u32) -> bool {
    let d = dither(x, y);
    let mine = if v > 0.0 { d } else { 1.0 - d };
    mine < v.abs()
}

impl LodStates {
    /// Selects every group's level for this frame and advances its cross-fade; what each node
    /// of `scene` draws (empty when the scene has no groups: every node draws).
    pub fn update(
        &mut self,
        scene: &Scene,
        camera: &CameraSetup,
        profile_bias: f32,
        time: f32,
    ) -> Vec<NodeLod> {
        let groups = &scene.lod_groups;
        if groups.is_empty() {
            self.groups.clear();
            return Vec::new();
        }
        let frustum = Frustum::from_clip(camera.proj * camera.view);
        let fresh = self.groups.len() != groups.len();
        if fresh {
            self.groups.clear();
        }
        let mut levels: Vec<[Option<NodeLod>; 2]> = Vec::with_capacity(groups.len());
        for (gi, g) in groups.iter().enumerate() {
            let (center, radius) = g.world_sphere(scene);
            let coverage = screen_coverage(camera, center, radius) * g.bias * profile_bias;
            let target = g.select(coverage) as u8;
            let visible = frustum.intersects_box(center - Vec3::splat(radius), center + radius);
            if fresh {
                self.groups.push(GroupState {
                    shown: target,
                    fade: None,
                });
            }
            let st = &mut self.groups[gi];
            step(st, target, visible, g.fade_seconds, time);
            levels.push(visibility(st, g, time));
        }
        let mut out = vec![NodeLod::Draw; scene.nodes.len()];
        for (i, of) in engine_core::lod::membership(scene, groups)
            .into_iter()
            .enumerate()
        {
            let Some((g, k)) = of else { continue };
            let st = self.groups[g as usize];
            out[i] = match st.fade {
                None if st.shown == k => NodeLod::Draw,
                None => NodeLod::Hidden,
                Some((to, _)) => {
                    let [lo, hi] = levels[g as usize];
                    let (a, b) = (st.shown.min(to), st.shown.max(to));
                    if k == a {
                        lo.unwrap_or(NodeLod::Hidden)
                    } else if k == b {
                        hi.unwrap_or(NodeLod::Hidden)
                    } else {
                        NodeLod::Hidden
                    }
                }
            };
        }
        out
    }
}

/// Advances one group's state to `time` with the level `target` selected.
fn step(st: &mut GroupState, target: u8, visible: bool, seconds: f32, time: f32) {
    if let Some((to, start)) = st.fade {
        let f = if seconds > 0.0 {
            (time - start) / seconds
        } else {
            1.0
        };
        // Done, the clock went back, or off screen: the new level stands.
        if !(0.0..1.0).contains(&f) || !visible || !time.is_finite() {
            st.shown = to;
            st.fade = None;
        } else if target == st.shown {
            // Turning back: the same visibilities, from the other side.
            let back = st.shown;
            st.shown = to;
            st.fade = Some((back, time - (1.0 - f) * seconds));
        }
    }
    if st.fade.is_none() && target != st.shown {
        if visible && seconds > 0.0 && time.is_finite() {
            st.fade = Some((target, time));
        } else {
            st.shown = target;
        }
    }
}

/// The draws of the two levels of a fading group (more detailed first): None for a level
/// not drawn (wholly faded, or the "culled" level past the last).
fn visibility(st: &GroupState, g: &LodGroup, time: f32) -> [Option<NodeLod>; 2] {
    let Some((to, start)) = st.fade else {
        return [None, None];
    };
    let f = ((time - start) / g.fade_seconds).clamp(0.0, 1.0);
    let q = (f * FADE_STEPS).round() / FADE_STEPS;
    // The more detailed level's visibility.
    let v_lo = if to < st.shown { q } else { 1.0 - q };
    let draw = |v: f32, sign: f32| {
        if v <= 0.0 {
            None
        } else if v >= 1.0 {
            Some(NodeLod::Draw)
        } else {
            Some(NodeLod::Fade(sign * v))
        }
    };
    [draw(v_lo, 1.0), draw(1.0 - v_lo, -1.0)]
}

/// How a node drawn as `l` draws with a shader that has the `LOD_FADE` variant (`dithers`)
/// or not: None not at all, else the fade its record carries (`DrawData.material.y`; 0: a
/// plain draw). A kind without the variant draws the level that holds the larger share of
/// the fade (the more detailed one at a half), so a pair still covers each pixel once — it
/// switches half-way instead of fading.
pub(crate) fn draw_of(l: NodeLod, dithers: bool) -> Option<f32> {
    match l {
        NodeLod::Draw => Some(0.0),
        NodeLod::Hidden => None,
        NodeLod::Fade(v) if dithers => Some(v),
        NodeLod::Fade(v) => (!(-0.5..0.5).contains(&v)).then_some(0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine_core::math::Mat4;
    use engine_core::procedural::{cuboid, SceneBuilder};

    fn at(z: f32) -> Mat4 {
        Mat4::from_translation(Vec3::new(0.0, 0.0, z))
    }

    fn camera(fov_y: f32) -> CameraSetup {
        CameraSetup {
            view: Mat4::IDENTITY,
            proj: CameraSetup::vulkan_perspective(fov_y, 1.0, 0.1, 1000.0),
            position: Vec3::ZERO,
        }
    }

    /// A group of two boxes (levels 0 and 1) at distance `z` in front of the camera.
    fn scene(z: f32, coverage: [f32; 2], fade: f32) -> engine_core::SceneAsset {
        let mut b = SceneBuilder::new("lod");
        let m = b.mesh(cuboid(Vec3::ONE), None);
        let n0 = b.node(Some(m), at(-z));
        let n1 = b.node(Some(m), at(-z));
        b.lod_group(&[(n0, coverage[0]), (n1, coverage[1])], 1.0, fade)
            .unwrap();
        b.build()
    }

    #[test]
    fn coverage_is_the_spheres_projected_height_over_the_screen() {
        // Independent: project the sphere's silhouette through the matrix and measure its
        // height in NDC (the exact height is 2 tan(asin(r / d)) / (2 tan(fov / 2)), which the
        // small-angle form r / (d tan(fov / 2)) approaches as r / d shrinks).
        let fov = 60f32.to_radians();
        let cam = camera(fov);
        for (d, r) in [(10.0f32, 1.0f32), (50.0, 0.5), (3.0, 1.0)] {
            let centre = Vec3::new(0.0, 0.0, -d);
            // The silhouette's top: the tangent ray at asin(r / d) from the axis.
            let top = Vec3::new(0.0, d * (r / d).asin().tan(), -d);
            let clip = cam.proj * top.extend(1.0);
            let exact = (clip.y / clip.w).abs();
            let c = screen_coverage(&cam, centre, r);
            // c / exact = sqrt(1 - (r/d)^2) exactly (tan(asin x) = x / sqrt(1 - x^2)).
            let ratio = (1.0 - (r / d).powi(2)).sqrt();
            assert!(
                (c / exact - ratio).abs() < 1e-5,
                "d {d} r {r}: {c} vs {exact}"
            );
            // The small-angle form is within 0.51 % of the silhouette for r / d <= 0.1.
            if r / d <= 0.1 {
                assert!((c - exact).abs() / exact < 5.1e-3);
            }
        }
        // Inside the sphere: infinite; not finite: zero; orthographic: r / half height.
        assert_eq!(screen_coverage(&cam, Vec3::ZERO, 1.0), f32::INFINITY);
        assert_eq!(screen_coverage(&cam, Vec3::NAN, 1.0), 0.0);
        assert_eq!(screen_coverage(&cam, Vec3::ZERO, f32::NAN), 0.0);
        let ortho = CameraSetup {
            proj: engine_core::math::camera::rh::proj::vulkan::orthographic(
                -4.0, 4.0, -4.0, 4.0, 0.1, 100.0,
            ),
            ..cam
        };
        let c = screen_coverage(&ortho, Vec3::new(0.0, 0.0, -50.0), 1.0);
        assert!((c - 0.25).abs() < 1e-6, "{c}");
    }

    #[test]
    fn the_bayer_thresholds_are_a_permutation_and_pairs_cover_each_pixel_once() {
        let mut seen = [false; 64];
        for y in 0..8 {
            for x in 0..8 {
                let k = (dither(x, y) * 64.0 - 0.5).round() as usize;
                assert!(!seen[k], "rank {k} twice");
                seen[k] = true;
                // Tiles repeat every 8 pixels.
                assert_eq!(dither(x, y), dither(x + 8, y + 16));
            }
        }
        // Complementary visibilities: exactly one of the pair per pixel, and the detailed
        // level's share is its visibility, exactly, over an 8 x 8 tile.
        for m in 0..=64 {
            let v = m as f32 / 64.0;
            let mut lo = 0;
            for y in 0..8 {
                for x in 0..8 {
                    let a = v >= 1.0 || (v > 0.0 && covers(v, x, y));
                    let b = v <= 0.0 || (v < 1.0 && covers(-(1.0 - v), x, y));
                    assert!(a != b, "v {v} at ({x}, {y}): {a} {b}");
                    lo += a as u32;
                }
            }
            assert_eq!(lo, m);
        }
    }

    #[test]
    fn a_fade_runs_its_time_turns_back_without_a_jump_and_ends_on_the_new_level() {
        // Camera at 0, fov 90 (tan = 1); boxes of half diagonal sqrt(3) at distance z.
        let cam = camera(90f32.to_radians());
        let r = 3f32.sqrt();
        // Thresholds: level 0 down to 0.2, level 1 down to 0.05; at z = 5 coverage r/5 = 0.35.
        let near = scene(5.0, [0.2, 0.05], 0.5);
        let mut s = LodStates::default();
        let nodes = |st: &mut LodStates, a: &engine_core::SceneAsset, t: f32| {
            st.update(&a.scenes[0], &cam, 1.0, t)
        };
        assert_eq!(nodes(&mut s, &near, 0.0), [NodeLod::Draw, NodeLod::Hidden]);
        // Moved to z = 20 (coverage 0.087): level 1 selected, a fade starts.
        let far = scene(20.0, [0.2, 0.05], 0.5);
        assert!(r / 20.0 < 0.2 && r / 20.0 > 0.05);
        assert_eq!(nodes(&mut s, &far, 1.0), [NodeLod::Draw, NodeLod::Hidden]);
        // A quarter through: level 0 visible 3/4 (pattern d), level 1 1/4 (pattern 1 - d).
        assert_eq!(
            nodes(&mut s, &far, 1.125),
            [NodeLod::Fade(0.75), NodeLod::Fade(-0.25)]
        );
        // Back near at 1.25 (half-way): the fade turns back with the same visibilities.
        assert_eq!(
            nodes(&mut s, &near, 1.25),
            [NodeLod::Fade(0.5), NodeLod::Fade(-0.5)]
        );
        assert_eq!(
            nodes(&mut s, &near, 1.375),
            [NodeLod::Fade(0.75), NodeLod::Fade(-0.25)]
        );
        // Ends on level 0 after the remaining quarter (0.125 s): no pop, plain draws.
        assert_eq!(nodes(&mut s, &near, 1.5), [NodeLod::Draw, NodeLod::Hidden]);
        assert_eq!(nodes(&mut s, &near, 9.0), [NodeLod::Draw, NodeLod::Hidden]);
        // Far again, then past the fade: level 1 alone.
        nodes(&mut s, &far, 10.0);
        assert_eq!(nodes(&mut s, &far, 10.6), [NodeLod::Hidden, NodeLod::Draw]);
        // Past the last threshold (z = 100: 0.017 < 0.05): fades out to nothing.
        let gone = scene(100.0, [0.2, 0.05], 0.5);
        nodes(&mut s, &gone, 11.0);
        assert_eq!(
            nodes(&mut s, &gone, 11.25),
            [NodeLod::Hidden, NodeLod::Fade(0.5)]
        );
        assert_eq!(
            nodes(&mut s, &gone, 11.5),
            [NodeLod::Hidden, NodeLod::Hidden]
        );
        // The profile's bias: 0.5 halves the coverage, so at z = 5 (0.35 -> 0.17) level 1.
        let mut s = LodStates::default();
        assert_eq!(
            s.update(&near.scenes[0], &cam, 0.5, 0.0),
            [NodeLod::Hidden, NodeLod::Draw]
        );
        // A clock that goes back ends the fade on the new level.
        let mut s = LodStates::default();
        nodes(&mut s, &near, 5.0);
        nodes(&mut s, &far, 5.0);
        assert_eq!(nodes(&mut s, &far, 4.0), [NodeLod::Hidden, NodeLod::Draw]);
        // No fade time: at once.
        let (n0, f0) = (scene(5.0, [0.2, 0.05], 0.0), scene(20.0, [0.2, 0.05], 0.0));
        let mut s = LodStates::default();
        nodes(&mut s, &n0, 0.0);
        assert_eq!(nodes(&mut s, &f0, 0.0), [NodeLod::Hidden, NodeLod::Draw]);
    }

    #[test]
    fn hard_cases_select_a_defined_level() {
        let cam = camera(90f32.to_radians());
        let state = |asset: &engine_core::SceneAsset, time: f32| {
            LodStates::default().update(&asset.scenes[0], &cam, 1.0, time)
        };
        // A NaN in the anchor's transform: the sphere is not finite, its coverage 0, so the
        // group is culled (below its last threshold, 0.05), not drawn at random.
        let mut nan = scene(5.0, [0.2, 0.05], 0.5);
        nan.scenes[0].lod_groups[0].anchor = Some(0);
        nan.scenes[0].nodes[0].world.w_axis.x = f32::NAN;
        assert_eq!(state(&nan, 0.0), [NodeLod::Hidden, NodeLod::Hidden]);
        // Very far (1e30 m): culled; with a last threshold of 0, its coarsest level.
        assert_eq!(
            state(&scene(1e30, [0.2, 0.05], 0.5), 0.0),
            [NodeLod::Hidden, NodeLod::Hidden]
        );
        assert_eq!(
            state(&scene(1e30, [0.2, 0.0], 0.5), 0.0),
            [NodeLod::Hidden, NodeLod::Draw]
        );
        // The eye inside the sphere: the most detailed level.
        assert_eq!(
            state(&scene(0.5, [0.2, 0.05], 0.5), 0.0),
            [NodeLod::Draw, NodeLod::Hidden]
        );
        // A non-finite clock: no fade starts, the new level stands at once.
        let mut s = LodStates::default();
        let (near, far) = (scene(5.0, [0.2, 0.05], 0.5), scene(20.0, [0.2, 0.05], 0.5));
        s.update(&near.scenes[0], &cam, 1.0, 0.0);
        assert_eq!(
            s.update(&far.scenes[0], &cam, 1.0, f32::NAN),
            [NodeLod::Hidden, NodeLod::Draw]
        );
        // A scene without groups: nothing to say (every node draws).
        let mut b = SceneBuilder::new("plain");
        let m = b.mesh(cuboid(Vec3::ONE), None);
        b.node(Some(m), at(-5.0));
        assert!(state(&b.build(), 0.0).is_empty());
    }

    #[test]
    fn a_group_off_screen_switches_at_once() {
        let cam = camera(90f32.to_radians());
        let behind = |z: f32| {
            let mut b = SceneBuilder::new("lod");
            let m = b.mesh(cuboid(Vec3::ONE), None);
            let n0 = b.node(Some(m), at(z));
            let n1 = b.node(Some(m), at(z));
            b.lod_group(&[(n0, 0.2), (n1, 0.05)], 1.0, 0.5).unwrap();
            b.build()
        };
        let mut s = LodStates::default();
        s.update(&behind(5.0).scenes[0], &cam, 1.0, 0.0);
        assert_eq!(
            s.update(&behind(20.0).scenes[0], &cam, 1.0, 0.1),
            [NodeLod::Hidden, NodeLod::Draw]
        );
    }
}
