//! LOD groups on lavapipe with validation: the level switches at the distance the coverage
//! definition gives (computed here from the field of view, not from the projection matrix the
//! renderer reads), in both profiles; mid cross-fade each pixel of the levels' common
//! footprint shows exactly one of them, in the share the fade has reached (exactly, per 8 × 8
//! tile), a fade that turns back continues from where it was, and after the fade the frame is
//! the frame of the new level alone (no pop); shadows are cast by the level the view draws;
//! a level not selected costs nothing (no triangles, no draw) and no `LOD_FADE` variant is
//! compiled while nothing fades.

mod common;
use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, SceneBuilder};
use engine_core::scene::{Material, SceneAsset};
use engine_render::camera::CameraSetup;
use engine_render::lighting::punctual::{ShadowMode, ShadowSettings};
use engine_render::material::variant::Keyword;
use engine_render::post_fx::PostFxSettings;
use engine_render::profile::{Pc, Profile, Switch};
use engine_render::Renderer;

const SIZE: u32 = 64;
const FOV: f32 = 0.8;
/// The panels' half extents: 2 m × 2 m, 2 cm thick, facing +Z.
const HALF: Vec3 = Vec3::new(1.0, 1.0, 0.01);
const RED: Vec4 = Vec4::new(1.0, 0.0, 0.0, 1.0);
const GREEN: Vec4 = Vec4::new(0.0, 1.0, 0.0, 1.0);

fn unlit(b: &mut SceneBuilder, name: &str, color: Vec4) -> usize {
    b.material(Material {
        name: Some(name.into()),
        base_color: color,
        unlit: true,
        ..Default::default()
    })
}

/// Two identical panels at the origin, red (level 0) and green (level 1), in a group with
/// thresholds `coverage` and fade `fade` s; with `only`, just the panels it lists (no group).
fn panels(coverage: [f32; 2], fade: f32, only: Option<&[usize]>) -> SceneAsset {
    let mut b = SceneBuilder::new("lod");
    let colors = [("red", RED), ("green", GREEN)];
    let mut nodes = Vec::new();
    for (k, (name, color)) in colors.into_iter().enumerate() {
        if only.is_some_and(|o| !o.contains(&k)) {
            continue;
        }
        let m = unlit(&mut b, name, color);
        let g = b.mesh(cuboid(HALF), Some(m));
        nodes.push(b.node(Some(g), Mat4::IDENTITY));
    }
    if only.is_none() {
        b.lod_group(
            &[(nodes[0], coverage[0]), (nodes[1], coverage[1])],
            1.0,
            fade,
        )
        .unwrap();
    }
    b.build()
}

/// The group's bounding sphere radius: the panels' box's half diagonal.
fn radius() -> f32 {
    HALF.length()
}

/// The distance from the sphere's centre at which its coverage (its projected diameter over
/// the viewport height) is `c`: r / (d tan(fov / 2)) = c.
fn distance_for(c: f32) -> f32 {
    radius() / (c * (FOV * 0.5).tan())
}

/// On the +Z axis at distance `d` from the origin, looking at it.
fn camera(d: f32) -> CameraSetup {
    let eye = Vec3::new(0.0, 0.0, d);
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::Y),
        proj: CameraSetup::vulkan_perspective(FOV, 1.0, 0.1, 200.0),
        position: eye,
    }
}

fn new_renderer<'a>(
    ctx: &'a engine_render::vk::GpuContext,
    profile: &'a dyn Profile,
    asset: &SceneAsset,
) -> Renderer<'a> {
    let mut r = Renderer::new(
        ctx,
        profile,
        asset,
        asset.main_scene().unwrap(),
        Default::default(),
    )
    .unwrap();
    r.set_post_fx(&PostFxSettings::none());
    r
}

/// The linear HDR frame at `time` and its statistics.
fn frame(
    r: &mut Renderer<'_>,
    asset: &SceneAsset,
    camera: &CameraSetup,
    time: f32,
) -> (Vec<[f32; 4]>, engine_render::FrameStats) {
    common::hdr_frame(r, asset, camera, SIZE, time)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Seen {
    Background,
    Red,
    Green,
    /// Anything else (a blend, a partly covered edge pixel).
    Other,
}

fn seen(p: [f32; 4]) -> Seen {
    let near = |a: f32, b: f32| (a - b).abs() < 1e-3;
    match (p[0], p[1], p[2]) {
        (r, g, b) if near(r, 0.0) && near(g, 0.0) && near(b, 0.0) => Seen::Background,
        (r, g, b) if near(r, 1.0) && near(g, 0.0) && near(b, 0.0) => Seen::Red,
        (r, g, b) if near(r, 0.0) && near(g, 1.0) && near(b, 0.0) => Seen::Green,
        _ => Seen::Other,
    }
}

/// The panel's projected footprint, from geometry: pixels whose centre's eye ray hits the
/// front face (z = HALF.z) at least 1.5 pixels inside its edges (clear of MSAA edge blends).
fn footprint(camera: &CameraSetup) -> Vec<bool> {
    let d = camera.position.z - HALF.z;
    let pixel = 2.0 * d * (FOV * 0.5).tan() / SIZE as f32;
    (0..SIZE * SIZE)
        .map(|i| {
            let (o, dir) = common::pixel_ray(camera, i % SIZE, i / SIZE, SIZE, SIZE);
            let t = (HALF.z - o.z) / dir.z;
            let p = o + dir * t;
            p.x.abs() < HALF.x - 1.5 * pixel && p.y.abs() < HALF.y - 1.5 * pixel
        })
        .collect()
}

/// The 8 × 8 tiles (aligned to the frame, where the dither pattern repeats) wholly inside
/// `inside`: for each, its red pixel count.
fn tile_reds(pixels: &[[f32; 4]], inside: &[bool]) -> Vec<u32> {
    let mut out = Vec::new();
    for ty in 0..SIZE / 8 {
        for tx in 0..SIZE / 8 {
            let idx: Vec<usize> = (0..64)
                .map(|k| ((ty * 8 + k / 8) * SIZE + tx * 8 + k % 8) as usize)
                .collect();
            if idx.iter().all(|&i| inside[i]) {
                out.push(
                    idx.iter()
                        .filter(|&&i| seen(pixels[i]) == Seen::Red)
                        .count() as u32,
                );
            }
        }
    }
    out
}

fn lod_fade_variants(r: &Renderer<'_>) -> Vec<(&'static str, u32)> {
    r.variants()
        .into_iter()
        .filter(|(_, k)| k.has(Keyword::LodFade))
        .map(|(f, k)| (f, k.0))
        .collect()
}

#[test]
fn the_level_switches_at_the_coverage_threshold_in_both_profiles() {
    // Level 0 down to coverage 0.8, level 1 down to 0.4, nothing below; no fade.
    let asset = panels([0.8, 0.4], 0.0, None);
    common::validated(|ctx| {
        for (profile, name) in [(&Pc as &dyn Profile, "pc"), (&Switch, "switch")] {
            let bias = profile.config().lod_bias;
            let mut r = new_renderer(ctx, profile, &asset);
            // Biased coverage c · bias reaches the threshold t at distance_for(t / bias).
            let cases = [
                (distance_for(0.8 / bias) * 0.99, Seen::Red),
                (distance_for(0.8 / bias) * 1.01, Seen::Green),
                (distance_for(0.4 / bias) * 0.99, Seen::Green),
                (distance_for(0.4 / bias) * 1.01, Seen::Background),
                // And back: a switch without a fade is immediate both ways.
                (distance_for(0.8 / bias) * 0.99, Seen::Red),
            ];
            for (i, (d, want)) in cases.into_iter().enumerate() {
                let cam = camera(d);
                let (px, stats) = frame(&mut r, &asset, &cam, i as f32);
                // The centre pixel, well inside the panel's footprint.
                let c = px[(SIZE / 2 * SIZE + SIZE / 2) as usize];
                assert_eq!(seen(c), want, "{name}: distance {d:.3} m: {c:?}");
                // Only the selected level is drawn: one panel's 12 triangles, or none.
                let (draws, triangles) = if want == Seen::Background {
                    (0, 0)
                } else {
                    (1, 12)
                };
                assert_eq!(
                    (stats.draws, stats.triangles),
                    (draws, triangles),
                    "{name}: distance {d:.3} m"
                );
                if want != Seen::Background {
                    let inside = footprint(&cam);
                    assert!(inside.iter().any(|&b| b));
                    for (i, p) in px.iter().enumerate() {
                        if inside[i] {
                            assert_eq!(seen(*p), want, "{name}: pixel {i}");
                        }
                    }
                }
            }
            // Nothing faded: no LOD_FADE variant was compiled.
            assert_eq!(lod_fade_variants(&r), vec![], "{name}");
        }
        // The switch profile's bias halves the switching distances (its lower detail).
        assert!(Switch.config().lod_bias < Pc.config().lod_bias);
    });
}

#[test]
fn a_cross_fade_covers_each_pixel_once_in_the_share_reached_and_ends_without_a_pop() {
    // Level 0 down to coverage 1.0, then level 1; a one-second fade.
    let asset = panels([1.0, 0.0], 1.0, None);
    let near = camera(distance_for(1.0) * 0.9);
    let far = camera(distance_for(1.0) * 1.1);
    let inside = footprint(&far);
    let tiles = tile_reds(&vec![[0.0; 4]; (SIZE * SIZE) as usize], &inside).len();
    assert!(tiles >= 4, "{tiles} whole tiles inside the footprint");
    common::validated(|ctx| {
        let mut r = new_renderer(ctx, &Pc, &asset);
        // Red, steady.
        let (px, _) = frame(&mut r, &asset, &near, 0.0);
        assert_eq!(seen(px[(SIZE / 2 * SIZE + SIZE / 2) as usize]), Seen::Red);
        assert_eq!(lod_fade_variants(&r), vec![]);
        // The camera backs off at t = 10: the fade to green starts (red wholly, still).
        let (px, stats) = frame(&mut r, &asset, &far, 10.0);
        assert_eq!(stats.triangles, 12, "at its start only the old level draws");
        assert!(inside
            .iter()
            .zip(&px)
            .all(|(&i, p)| !i || seen(*p) == Seen::Red));
        // A quarter and a half of the way: each footprint pixel red or green, never both,
        // never neither, never a blend; exactly the share of red in every 8 x 8 tile.
        let check = |px: &[[f32; 4]], red: u32, when: &str| {
            for (i, p) in px.iter().enumerate() {
                if inside[i] {
                    let s = seen(*p);
                    assert!(
                        s == Seen::Red || s == Seen::Green,
                        "{when}: pixel {i}: {p:?}"
                    );
                }
            }
            let reds = tile_reds(px, &inside);
            assert!(
                reds.iter().all(|&n| n == red),
                "{when}: {reds:?}, want {red}"
            );
        };
        let (px, stats) = frame(&mut r, &asset, &far, 10.25);
        assert_eq!((stats.draws, stats.triangles), (2, 24), "both levels draw");
        check(&px, 48, "a quarter of the way");
        let (px, _) = frame(&mut r, &asset, &far, 10.5);
        check(&px, 32, "half way");
        // The fade used the LOD_FADE variant of Unlit (and nothing else needed one).
        let faded = lod_fade_variants(&r);
        assert!(
            !faded.is_empty() && faded.iter().all(|(f, _)| f.ends_with("/unlit.wgsl")),
            "{faded:?}"
        );
        // The camera comes back half way: the fade turns around from where it was (still
        // half), then red grows again.
        let (px, _) = frame(&mut r, &asset, &near, 10.5);
        check(&px, 32, "turned back");
        let (px, _) = frame(&mut r, &asset, &near, 10.75);
        check(&px, 48, "back three quarters");
        // Back at red wholly; then away again, to the end of a new fade.
        let (px, stats) = frame(&mut r, &asset, &near, 11.5);
        assert_eq!(stats.triangles, 12);
        check(&px, 64, "back");
        frame(&mut r, &asset, &far, 20.0);
        let (last, _) = frame(&mut r, &asset, &far, 20.0 + 63.0 / 64.0);
        check(&last, 1, "the fade's last step");
        let (end, stats) = frame(&mut r, &asset, &far, 21.5);
        assert_eq!(
            stats.triangles, 12,
            "after the fade only the new level draws"
        );
        // The end is the frame of the green panel alone, and the fade's last step differs
        // from it in one pixel of 64.
        let only = panels([0.0; 2], 0.0, Some(&[1]));
        let mut alone = new_renderer(ctx, &Pc, &only);
        let (reference, _) = frame(&mut alone, &only, &far, 21.5);
        let differ = |a: &[[f32; 4]], b: &[[f32; 4]]| {
            a.iter()
                .zip(b)
                .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| (x - y).abs() > 1e-4))
                .count()
        };
        assert_eq!(differ(&end, &reference), 0, "the fade's end pops");
        // One pixel per 8 x 8 tile changed: at least one in each whole tile inside, at most
        // one in each tile the panel touches.
        let touched = (0..(SIZE / 8) * (SIZE / 8))
            .filter(|t| {
                (0..64).any(|k| {
                    let (x, y) = ((t % (SIZE / 8)) * 8 + k % 8, (t / (SIZE / 8)) * 8 + k / 8);
                    seen(end[(y * SIZE + x) as usize]) != Seen::Background
                })
            })
            .count();
        let step = differ(&last, &end);
        assert!(
            step >= tiles && step <= touched,
            "the last step changed {step} pixels ({tiles} whole tiles inside, {touched} touched)"
        );
    });
}

#[test]
fn shadows_are_cast_by_the_level_the_view_draws() {
    // On a lit ground, level 0 a 2 m column and level 1 a 0.6 m block at its foot; from the
    // camera below, level 1 is selected (its coverage, about 0.38, is under 0.5).
    let build = |mode: u8| {
        let mut b = SceneBuilder::new("lod-shadows");
        let grey = b.material(Material {
            base_color: Vec4::new(0.7, 0.7, 0.7, 1.0),
            ..Default::default()
        });
        let g = b.mesh(ground(20.0), Some(grey));
        b.node(Some(g), Mat4::IDENTITY);
        let tall = b.mesh(cuboid(Vec3::new(0.3, 1.0, 0.3)), Some(grey));
        let short = b.mesh(cuboid(Vec3::splat(0.3)), Some(grey));
        let mut levels = Vec::new();
        // mode 0: the group; 1: the short block alone; 2: both, no group.
        if mode != 1 {
            levels.push(b.node(Some(tall), Mat4::from_translation(Vec3::Y)));
        }
        levels.push(b.node(Some(short), Mat4::from_translation(Vec3::Y * 0.3)));
        if mode == 0 {
            b.lod_group(&[(levels[0], 0.5), (levels[1], 0.0)], 1.0, 0.5)
                .unwrap();
        }
        b.build()
    };
    let eye = Vec3::new(4.0, 3.0, 5.0);
    let cam = CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(
            eye,
            Vec3::new(0.0, 0.5, 0.0),
            Vec3::Y,
        ),
        proj: CameraSetup::vulkan_perspective(FOV, 1.0, 0.1, 50.0),
        position: eye,
    };
    // The group's sphere: the union box x, z in ±0.3, y in 0..2.
    let r = Vec3::new(0.3, 1.0, 0.3).length();
    let coverage = r / ((eye - Vec3::Y).length() * (FOV * 0.5).tan());
    assert!(coverage < 0.5 && coverage > 0.3, "{coverage}");
    common::validated(|ctx| {
        let shot = |asset: &SceneAsset| {
            let mut r = new_renderer(ctx, &Pc, asset);
            r.lighting.sun = Some(engine_render::brdf::DirectionalLight {
                direction: Vec3::new(-0.8, -1.0, -0.3).normalize(),
                color: Vec3::ONE,
                intensity: 3.0,
            });
            r.lighting.shadows[0] = ShadowSettings {
                mode: ShadowMode::Soft,
                ..Default::default()
            };
            let (px, stats) = frame(&mut r, asset, &cam, 1.0);
            assert_eq!(stats.shadowed_lights, 1);
            (px, stats)
        };
        let (grouped, gs) = shot(&build(0));
        let (alone, als) = shot(&build(1));
        let (both, _) = shot(&build(2));
        let differ = |a: &[[f32; 4]], b: &[[f32; 4]], by: f32| {
            a.iter()
                .zip(b)
                .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| (x - y).abs() > by))
                .count()
        };
        // The column and its shadow make a difference the test can see...
        assert!(differ(&both, &alone, 0.05) > 50);
        // ...and the grouped scene shows neither: it is the short block's frame.
        assert_eq!(differ(&grouped, &alone, 1e-4), 0);
        assert_eq!(gs.shadow_casters, als.shadow_casters);
        assert_eq!(gs.triangles, als.triangles);
    });
}
