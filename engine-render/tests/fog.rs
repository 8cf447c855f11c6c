//! Fog from the depth texture on lavapipe with validation: every pixel of a ground plane seen at
//! a grazing angle against the fog formula evaluated in f64 at the distance and heights the
//! pixel's ray gives (`post_fx::reference::fog_share`, whose height fog is integrated
//! numerically), for each distance mode, height fog, both, and a capped opacity; the sky left
//! alone unless asked; fog off costs nothing. Fog volumes (exclude, include, overlapping, box
//! and sphere, rotated) against a brute-force march of each pixel's ray
//! (`reference::fog_share_along`); what lies wholly in an exclude volume is exactly unfogged,
//! and without volumes neither their shader nor their buffer exists.

mod common;
use common::pixel_ray;
use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{ground, SceneBuilder};
use engine_core::scene::{Material, SceneAsset};
use engine_render::camera::CameraSetup;
use engine_render::post_fx::{
    reference::{fog_share, fog_share_along},
    FogMode, FogSettings, FogShape, FogVolume, FogVolumeMode, FogVolumes, HeightFog,
    PostFxSettings,
};
use engine_render::profile::Pc;
use engine_render::{FrameSettings, Renderer};

const W: u32 = 96;
const H: u32 = 64;
const EYE: Vec3 = Vec3::new(0.0, 1.5, 6.0);
const BACKGROUND: [f32; 3] = [0.1, 0.2, 0.6];

/// A 100 m Unlit ground (its HDR value is its colour everywhere).
fn plane() -> SceneAsset {
    let mut b = SceneBuilder::new("fog");
    let m = b.material(Material {
        base_color: Vec4::new(0.8, 0.5, 0.3, 1.0),
        unlit: true,
        ..Default::default()
    });
    let g = b.mesh(ground(100.0), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    b.build()
}

fn camera() -> CameraSetup {
    let at = Vec3::new(0.0, 0.0, -20.0);
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(EYE, at, Vec3::Y),
        proj: CameraSetup::vulkan_perspective(0.9, W as f32 / H as f32, 0.1, 200.0),
        position: EYE,
    }
}

fn frame(
    r: &mut Renderer<'_>,
    asset: &SceneAsset,
    fog: FogSettings,
) -> (Vec<[f32; 4]>, Vec<String>) {
    r.set_post_fx(&PostFxSettings {
        fog,
        ..PostFxSettings::none()
    });
    let settings = FrameSettings {
        width: W,
        height: H,
        background: BACKGROUND,
        read_hdr: true,
        ..Default::default()
    };
    let f = r
        .render(asset, asset.main_scene().unwrap(), &camera(), &settings)
        .unwrap();
    (
        f.hdr.pixels,
        f.stats.passes.iter().map(|p| p.to_string()).collect(),
    )
}

/// The ground's pixels: (index, distance from the eye) where the pixel's ray meets y = 0 within
/// the plane.
fn ground_pixels() -> Vec<(usize, f64)> {
    ground_points()
        .into_iter()
        .map(|(i, p)| (i, (p - EYE).length() as f64))
        .collect()
}

#[test]
fn fogged_pixels_follow_the_formula_for_every_mode_and_height_fog() {
    let asset = plane();
    let pixels = ground_pixels();
    assert!(pixels.len() > 2000, "{}", pixels.len());
    let far = pixels.iter().map(|p| p.1).fold(0.0, f64::max);
    assert!(far > 40.0, "the view reaches {far} m");
    let colour = [0.6f32, 0.65, 0.7];
    let base = FogSettings {
        color: colour,
        ..FogSettings::OFF
    };
    let cases = [
        (
            "linear",
            FogSettings {
                mode: Some(FogMode::Linear),
                start: 4.0,
                end: 30.0,
                ..base
            },
        ),
        (
            "exponential",
            FogSettings {
                mode: Some(FogMode::Exponential),
                start: 2.0,
                density: 0.06,
                ..base
            },
        ),
        (
            "exponential squared",
            FogSettings {
                mode: Some(FogMode::ExponentialSquared),
                density: 0.04,
                ..base
            },
        ),
        (
            "height",
            FogSettings {
                height: Some(HeightFog {
                    base: 0.0,
                    falloff: 0.8,
                    density: 0.15,
                }),
                ..base
            },
        ),
        (
            "height and exponential, capped",
            FogSettings {
                mode: Some(FogMode::Exponential),
                density: 0.03,
                height: Some(HeightFog {
                    base: -1.0,
                    falloff: 0.3,
                    density: 0.05,
                }),
                max_opacity: 0.7,
                ..base
            },
        ),
    ];
    common::validated(|ctx| {
        let mut r = common::renderer(ctx, &asset);
        let (clear, passes) = frame(&mut r, &asset, FogSettings::OFF);
        assert!(
            !passes.iter().any(|p| p == "fog"),
            "off: no fog pass ({passes:?})"
        );
        for (name, fog) in cases {
            let (px, passes) = frame(&mut r, &asset, fog);
            assert!(passes.iter().any(|p| p == "fog"), "{name}: {passes:?}");
            let (mut worst, mut most) = (0.0f64, 0.0f64);
            for &(i, d) in &pixels {
                let share = fog_share(&fog, d, EYE.y as f64, 0.0);
                most = most.max(share);
                for c in 0..3 {
                    let want = clear[i][c] as f64 * (1.0 - share) + colour[c] as f64 * share;
                    worst = worst.max((px[i][c] as f64 - want).abs() / want);
                }
            }
            println!("{name}: worst relative error {worst:.2e}, fog up to {most:.3}");
            // Half-float targets (2^-11 relative) and the shader's f32 closed form against the
            // f64 integral: measured under 1e-3. A wrong distance (view depth instead of the
            // ray's length), a mode's exponent or the height integral's sign is percents.
            assert!(worst < 2e-3, "{name}: worst relative error {worst}");
            assert!(most > 0.3, "{name}: the fog shows ({most})");
            // Sky pixels (nothing drawn) keep the background.
            assert_eq!(px[0], clear[0], "{name}: the sky is not fogged");
        }
        // Fog over opaque surfaces only: no draw needed the fogged (FOG) variant.
        assert!(
            !r.variants()
                .iter()
                .any(|(_, k)| k.has(engine_render::material::Keyword::Fog)),
            "{:?}",
            r.variants()
        );
        // Asked to, the sky is fogged as at its distance.
        let sky = FogSettings {
            mode: Some(FogMode::Exponential),
            density: 0.01,
            sky: true,
            sky_distance: 50.0,
            ..base
        };
        let (px, _) = frame(&mut r, &asset, sky);
        // Pixel 0 looks up: its height at 50 m does not matter without height fog.
        let share = fog_share(&sky, 50.0, 0.0, 0.0);
        for c in 0..3 {
            let want = BACKGROUND[c] as f64 * (1.0 - share) + colour[c] as f64 * share;
            assert!(
                (px[0][c] as f64 - want).abs() < 2e-3 * want,
                "sky {c}: {} vs {want}",
                px[0][c]
            );
        }
    });
}

#[test]
fn fog_settings_are_read_from_json_with_errors_naming_the_field() {
    let base = PostFxSettings::none();
    let s = PostFxSettings::from_json(
        &serde_json::json!({"fog": {"mode": "exponential_squared", "density": 0.2,
            "color": [0.5, 0.5, 0.6], "height": {"falloff": 1.5}, "sky": true}}),
        base,
        "test",
    )
    .unwrap();
    assert_eq!(s.fog.mode, Some(FogMode::ExponentialSquared));
    assert_eq!(s.fog.density, 0.2);
    assert_eq!(s.fog.color, [0.5, 0.5, 0.6]);
    assert!(s.fog.sky && s.fog.is_on());
    assert_eq!(s.fog.height.unwrap().falloff, 1.5);
    for (json, path) in [
        (
            serde_json::json!({"fog": {"mode": "thick"}}),
            "post_fx.fog.mode",
        ),
        (
            serde_json::json!({"fog": {"mode": "linear", "start": 10, "end": 5}}),
            "post_fx.fog.end",
        ),
        (
            serde_json::json!({"fog": {"density": -1}}),
            "post_fx.fog.density",
        ),
        (
            serde_json::json!({"fog": {"height": {"falloff": "fast"}}}),
            "post_fx.fog.height.falloff",
        ),
        (
            serde_json::json!({"fog": {"colour": [1, 1, 1]}}),
            "post_fx.fog.colour",
        ),
        (
            serde_json::json!({"fog": {"max_opacity": 2}}),
            "post_fx.fog.max_opacity",
        ),
    ] {
        let e = PostFxSettings::from_json(&json, base, "test").unwrap_err();
        assert_eq!(e.path, path, "{json}: {e}");
    }
}

/// The ground's pixels: (index, world point).
fn ground_points() -> Vec<(usize, Vec3)> {
    let mut out = Vec::new();
    for y in 0..H {
        for x in 0..W {
            let (o, d) = pixel_ray(&camera(), x, y, W, H);
            if d.y >= -1e-3 {
                continue;
            }
            let p = o + d * (-o.y / d.y);
            if p.x.abs() < 49.0 && p.z.abs() < 49.0 {
                out.push(((y * W + x) as usize, p));
            }
        }
    }
    out
}

fn volume(world: Mat4, shape: FogShape, mode: FogVolumeMode) -> FogVolume {
    FogVolume {
        world_to_local: world.inverse().to_cols_array(),
        shape,
        mode,
    }
}

#[test]
fn fog_volumes_keep_the_fog_out_or_in_along_each_ray() {
    use engine_core::math::Quat;
    let asset = plane();
    let points = ground_points();
    let colour = [0.6f32, 0.65, 0.7];
    let base = FogSettings {
        color: colour,
        mode: Some(FogMode::Exponential),
        start: 1.0,
        density: 0.08,
        height: Some(HeightFog {
            base: 0.0,
            falloff: 0.5,
            density: 0.05,
        }),
        ..FogSettings::OFF
    };
    let boxed = Mat4::from_scale_rotation_translation(
        Vec3::new(5.0, 2.0, 4.0),
        Quat::from_rotation_y(0.4),
        Vec3::new(2.0, 0.0, -12.0),
    );
    let around_eye = Mat4::from_scale_rotation_translation(Vec3::splat(8.0), Quat::IDENTITY, EYE);
    let far_sphere = Mat4::from_scale_rotation_translation(
        Vec3::splat(7.0),
        Quat::IDENTITY,
        Vec3::new(-4.0, 0.0, -25.0),
    );
    let big_box = Mat4::from_scale_rotation_translation(
        Vec3::new(10.0, 3.0, 10.0),
        Quat::IDENTITY,
        Vec3::new(0.0, 0.0, -20.0),
    );
    let hole = Mat4::from_scale_rotation_translation(
        Vec3::splat(5.0),
        Quat::IDENTITY,
        Vec3::new(0.0, 0.0, -20.0),
    );
    use FogShape::{Box, Sphere};
    use FogVolumeMode::{Exclude, Include};
    let cases = [
        ("an exclude box, rotated", vec![volume(boxed, Box, Exclude)]),
        (
            "an exclude sphere round the camera",
            vec![volume(around_eye, Sphere, Exclude)],
        ),
        (
            "an include sphere",
            vec![volume(far_sphere, Sphere, Include)],
        ),
        (
            "an include box with an exclude sphere inside, and the rotated box",
            vec![
                volume(big_box, Box, Include),
                volume(hole, Sphere, Exclude),
                volume(boxed, Box, Exclude),
            ],
        ),
    ];
    common::validated(|ctx| {
        let mut r = common::renderer(ctx, &asset);
        let settings = FrameSettings {
            width: W,
            height: H,
            background: BACKGROUND,
            read_hdr: true,
            ..Default::default()
        };
        let mut render = |fog: FogSettings| {
            r.set_post_fx(&PostFxSettings {
                fog,
                ..PostFxSettings::none()
            });
            r.render(&asset, asset.main_scene().unwrap(), &camera(), &settings)
                .unwrap()
        };
        let clear = render(FogSettings::OFF).hdr.pixels;
        let plain = render(base);
        assert!(
            !plain.stats.post_persistent.contains(&"fog volumes"),
            "no volumes, no buffer: {:?}",
            plain.stats.post_persistent
        );
        let eye = EYE.as_dvec3().to_array();
        for (name, list) in cases {
            let fog = FogSettings {
                volumes: FogVolumes::new(&list).unwrap(),
                ..base
            };
            let f = render(fog);
            assert!(f.stats.post_persistent.contains(&"fog volumes"));
            let (mut worst, mut unfogged, mut changed) = (0.0f64, 0, 0);
            // Every other pixel (the debug-built march is the test's cost).
            for &(i, p) in points.iter().step_by(2) {
                let share = fog_share_along(&fog, eye, p.as_dvec3().to_array(), 2048);
                let plain_share = fog_share(&base, (p - EYE).length() as f64, EYE.y as f64, 0.0);
                changed += ((share - plain_share).abs() > 0.02) as u32;
                if share == 0.0 {
                    // Wholly inside an exclude volume (or outside every include one): exactly
                    // the scene.
                    assert_eq!(f.hdr.pixels[i], clear[i], "{name}: pixel {i} is fogged");
                    unfogged += 1;
                }
                for c in 0..3 {
                    let want = clear[i][c] as f64 * (1.0 - share) + colour[c] as f64 * share;
                    worst = worst.max((f.hdr.pixels[i][c] as f64 - want).abs() / want);
                }
            }
            println!(
                "{name}: worst relative error {worst:.2e}, {changed} pixels differ from plain fog, {unfogged} unfogged"
            );
            // Measured up to 2.2e-3, most of it the march's own error (its steps are d / 2048;
            // 1.1e-3 at 4096 steps, 20 s slower). Ignoring the volumes would miss by more than
            // 0.02 of fog on the `changed` pixels (77 to 1,632 of them per case).
            assert!(worst < 3e-3, "{name}: worst relative error {worst}");
            assert!(changed > 50, "{name}: the volumes change {changed} pixels");
        }
    });
}

#[test]
fn fog_volumes_are_read_from_nodes_with_errors_naming_the_node() {
    use engine_core::math::Quat;
    let mut b = SceneBuilder::new("volumes");
    let room = b.node(
        None,
        Mat4::from_scale_rotation_translation(Vec3::new(2.0, 1.0, 3.0), Quat::IDENTITY, Vec3::X),
    );
    let pit = b.node(None, Mat4::from_translation(Vec3::new(0.0, -5.0, 0.0)));
    let mut asset = b.build();
    let scene = &mut asset.scenes[0];
    scene.nodes[room].name = Some("room".into());
    scene.nodes[room].extras = Some(serde_json::json!({"fog_volume": "exclude"}));
    scene.nodes[pit].extras =
        Some(serde_json::json!({"fog_volume": {"mode": "include", "shape": "sphere"}}));
    let v = engine_render::post_fx::fog_volumes(scene).unwrap();
    let list: Vec<_> = v.iter().collect();
    assert_eq!(list.len(), 2);
    assert_eq!(
        (list[0].shape, list[0].mode),
        (FogShape::Box, FogVolumeMode::Exclude)
    );
    assert_eq!(
        (list[1].shape, list[1].mode),
        (FogShape::Sphere, FogVolumeMode::Include)
    );
    // The room's box is [-1, 1]^3 through its node: x in 1 +- 2, y in +-1, z in +-3.
    assert!(list[0].contains([2.9, 0.9, -2.9]) && !list[0].contains([3.1, 0.0, 0.0]));
    assert!(list[1].contains([0.0, -4.1, 0.0]) && !list[1].contains([0.0, -3.9, 0.0]));
    // And they reach the frame's settings.
    assert_eq!(
        PostFxSettings::from_scene(scene, None)
            .unwrap()
            .fog
            .volumes
            .len(),
        2
    );
    for (extras, path, says) in [
        (
            serde_json::json!({"fog_volume": "out"}),
            "fog_volume",
            "must be",
        ),
        (
            serde_json::json!({"fog_volume": {"mode": "include", "shape": "cone"}}),
            "fog_volume.shape",
            "must be",
        ),
        (
            serde_json::json!({"fog_volume": {"mode": "exclude", "size": 2}}),
            "fog_volume.size",
            "unknown",
        ),
        (
            serde_json::json!({"fog_volume": 3}),
            "fog_volume",
            "must be",
        ),
    ] {
        scene.nodes[room].extras = Some(extras.clone());
        let e = engine_render::post_fx::fog_volumes(scene).unwrap_err();
        assert_eq!(e.path, path, "{extras}: {e}");
        assert!(
            e.problem.starts_with(says) && e.source_name.contains("room"),
            "{e}"
        );
    }
    // A flattened node has no inside.
    scene.nodes[room].extras = Some(serde_json::json!({"fog_volume": "exclude"}));
    scene.nodes[room].world = Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0));
    assert!(engine_render::post_fx::fog_volumes(scene).is_err());
    // Nine volumes are refused, not cut to eight.
    scene.nodes[room].world = Mat4::IDENTITY;
    for _ in 0..8 {
        let mut n = scene.nodes[room].clone();
        n.name = Some("more".into());
        scene.nodes.push(n);
    }
    let e = engine_render::post_fx::fog_volumes(scene).unwrap_err();
    assert!(e.problem.contains("at most 8"), "{e}");
}

/// Two half-transparent Unlit panes standing on the ground 8 m away, one with the default
/// (`fog` true), one with `extras.fog: false`: the fog pass fogs the ground and sky before the
/// transparent queue, and each pane blends over that — the first fogged at its own distance,
/// the second not at all. Every pane pixel against the blend of the references; the old order
/// (fog after the panes, from the ground's depth) is shown to miss by far more.
#[test]
fn transparent_materials_are_fogged_at_their_own_depth_or_not_at_all() {
    let mut b = SceneBuilder::new("panes in fog");
    let ground_m = b.material(Material {
        base_color: Vec4::new(0.8, 0.5, 0.3, 1.0),
        unlit: true,
        ..Default::default()
    });
    let g = b.mesh(ground(100.0), Some(ground_m));
    b.node(Some(g), Mat4::IDENTITY);
    let pane_colour = Vec4::new(0.2, 0.9, 0.3, 0.5);
    const PANE_Z: f32 = -8.0;
    let (fogged, clear) = (
        b.material(Material {
            base_color: pane_colour,
            unlit: true,
            alpha_mode: engine_core::scene::AlphaMode::Blend,
            ..Default::default()
        }),
        b.material(Material {
            base_color: pane_colour,
            unlit: true,
            alpha_mode: engine_core::scene::AlphaMode::Blend,
            extras: serde_json::json!({"fog": false})
                .as_object()
                .unwrap()
                .clone(),
            ..Default::default()
        }),
    );
    // Two 3 m square one-sided panes in the plane z = PANE_Z facing the camera (a ground
    // square turned up), left (fogged) and right (not).
    for (m, x) in [(fogged, -2.25f32), (clear, 2.25)] {
        let g = b.mesh(ground(3.0), Some(m));
        b.node(
            Some(g),
            Mat4::from_translation(Vec3::new(x, 1.5, PANE_Z))
                * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2),
        );
    }
    let asset = b.build();
    let colour = [0.6f32, 0.65, 0.7];
    let fog = FogSettings {
        color: colour,
        mode: Some(FogMode::Exponential),
        density: 0.08,
        height: Some(HeightFog {
            base: 0.0,
            falloff: 0.4,
            density: 0.05,
        }),
        ..FogSettings::OFF
    };
    common::validated(|ctx| {
        let mut r = common::renderer(ctx, &asset);
        let (px, passes) = frame(&mut r, &asset, fog);
        let fog_at = passes.iter().position(|p| p == "fog").unwrap();
        let transparent_at = passes.iter().position(|p| p == "transparent").unwrap();
        assert!(fog_at < transparent_at, "{passes:?}");
        let share = |p: Vec3| fog_share(&fog, (p - EYE).length() as f64, EYE.y as f64, p.y as f64);
        let (mut worst, mut old_worst, mut n) = (0.0f64, 0.0f64, [0, 0]);
        for y in 0..H {
            for x in 0..W {
                let (o, d) = pixel_ray(&camera(), x, y, W, H);
                let t = (PANE_Z - o.z) / d.z;
                let p = o + d * t;
                let side = if p.x < -0.8 && p.x > -3.7 {
                    0
                } else if p.x > 0.8 && p.x < 3.7 {
                    1
                } else {
                    continue;
                };
                if p.y < 0.05 || p.y > 2.95 {
                    continue;
                }
                // Behind the pane: the ground (fogged at its distance) or, above the horizon and
                // beyond the 100 m ground, the sky (not fogged).
                let q = o + d * (-o.y / d.y);
                let (behind, f_behind) = if d.y < -1e-3 && q.x.abs() < 50.0 && q.z.abs() < 50.0 {
                    ([0.8, 0.5, 0.3], share(q))
                } else {
                    (BACKGROUND, 0.0)
                };
                let f_pane = if side == 0 { share(p) } else { 0.0 };
                let a = pane_colour.w as f64;
                for c in 0..3 {
                    let bg = behind[c] as f64 * (1.0 - f_behind) + colour[c] as f64 * f_behind;
                    let pane = pane_colour[c] as f64 * (1.0 - f_pane) + colour[c] as f64 * f_pane;
                    let want = pane * a + bg * (1.0 - a);
                    worst = worst.max((px[(y * W + x) as usize][c] as f64 - want).abs() / want);
                    // Fog after the panes, from the ground's depth.
                    let mixed = pane_colour[c] as f64 * a + behind[c] as f64 * (1.0 - a);
                    let old = mixed * (1.0 - f_behind) + colour[c] as f64 * f_behind;
                    old_worst = old_worst.max((old - want).abs() / want);
                }
                n[side] += 1;
            }
        }
        println!(
            "panes: {n:?} pixels, worst relative error {worst:.2e}; fogging after the panes would be off by {old_worst:.2}"
        );
        assert!(n[0] > 150 && n[1] > 150, "{n:?}");
        assert!(worst < 3e-3, "worst relative error {worst}");
        assert!(old_worst > 0.05, "{old_worst}");
        // With an exclude box round the fogged pane (the last 1.5 m of ray before it and the
        // ground just behind it are fog-free), the pane's own fog follows the volumes too:
        // every left-pane pixel against the ray-marched references.
        let room = Mat4::from_scale_rotation_translation(
            Vec3::new(2.0, 2.0, 1.5),
            engine_core::math::Quat::IDENTITY,
            Vec3::new(-2.25, 1.5, PANE_Z),
        );
        let with_room = FogSettings {
            volumes: FogVolumes::new(&[volume(room, FogShape::Box, FogVolumeMode::Exclude)])
                .unwrap(),
            ..fog
        };
        let (px, _) = frame(&mut r, &asset, with_room);
        let eye = EYE.as_dvec3().to_array();
        let along = |p: Vec3| fog_share_along(&with_room, eye, p.as_dvec3().to_array(), 2048);
        let (mut worst_room, mut lighter) = (0.0f64, 0);
        for y in 0..H {
            for x in 0..W {
                let (o, d) = pixel_ray(&camera(), x, y, W, H);
                let p = o + d * ((PANE_Z - o.z) / d.z);
                if !(p.x < -0.8 && p.x > -3.7 && p.y > 0.05 && p.y < 2.95) {
                    continue;
                }
                let q = o + d * (-o.y / d.y);
                let (behind, f_behind) = if d.y < -1e-3 && q.x.abs() < 50.0 && q.z.abs() < 50.0 {
                    ([0.8, 0.5, 0.3], along(q))
                } else {
                    (BACKGROUND, 0.0)
                };
                let (f_pane, a) = (along(p), pane_colour.w as f64);
                lighter += (f_pane < share(p) - 0.02) as u32;
                for c in 0..3 {
                    let bg = behind[c] as f64 * (1.0 - f_behind) + colour[c] as f64 * f_behind;
                    let pane = pane_colour[c] as f64 * (1.0 - f_pane) + colour[c] as f64 * f_pane;
                    let want = pane * a + bg * (1.0 - a);
                    worst_room =
                        worst_room.max((px[(y * W + x) as usize][c] as f64 - want).abs() / want);
                }
            }
        }
        println!("pane in an exclude box: worst relative error {worst_room:.2e}, {lighter} pixels less fogged than without it");
        assert!(worst_room < 3e-3, "worst relative error {worst_room}");
        assert!(lighter > 100, "{lighter}");
        // The fogged pane drew with Unlit's FOG variant; the clear one without.
        let unlit_fog: Vec<_> = r
            .variants()
            .into_iter()
            .filter(|(f, k)| f.contains("unlit") && k.has(engine_render::material::Keyword::Fog))
            .collect();
        assert_eq!(unlit_fog.len(), 1, "{:?}", r.variants());
        // `fog` must be a boolean, and `false` only on a transparent material.
        for (extras, alpha, says) in [
            (
                serde_json::json!({"fog": "no"}),
                engine_core::scene::AlphaMode::Blend,
                "`fog` must be true or false",
            ),
            (
                serde_json::json!({"fog": false}),
                engine_core::scene::AlphaMode::Opaque,
                "`fog: false` is for transparent materials",
            ),
        ] {
            let mut bad = asset.clone();
            bad.materials[fogged].extras = extras.as_object().unwrap().clone();
            bad.materials[fogged].alpha_mode = alpha;
            bad.materials[fogged].name = Some("pane".into());
            let e = common::refused(ctx, &bad);
            common::assert_material_error(&e, "pane", "Unlit", says);
        }
        // A transparent kind that cannot fog itself is refused with the fog on, not drawn
        // unfogged; with `fog: false` it is accepted.
        let mut bad = asset.clone();
        bad.materials[fogged].shader = Some("EmissionGradient".into());
        bad.materials[fogged].unlit = false;
        bad.materials[fogged].name = Some("pane".into());
        let e = common::refused(ctx, &bad);
        common::assert_material_error(&e, "pane", "EmissionGradient", "this kind does not fog");
        bad.materials[fogged]
            .extras
            .insert("fog".into(), serde_json::json!(false));
        drop(common::renderer(ctx, &bad));
    });
}

/// With 4× MSAA the fog runs per sample over the multisampled scene: the resolved ground
/// pixels follow the same reference.
#[test]
fn fog_over_an_msaa_scene_follows_the_formula() {
    let asset = plane();
    let pixels = ground_pixels();
    let fog = FogSettings {
        color: [0.6, 0.65, 0.7],
        mode: Some(FogMode::Exponential),
        start: 2.0,
        density: 0.06,
        ..FogSettings::OFF
    };
    common::validated(|ctx| {
        let mut r = Renderer::new(
            ctx,
            &Pc,
            &asset,
            asset.main_scene().unwrap(),
            engine_render::RendererOptions {
                msaa: 4,
                ..Default::default()
            },
        )
        .unwrap();
        let (clear, _) = frame(&mut r, &asset, FogSettings::OFF);
        let (px, passes) = frame(&mut r, &asset, fog);
        assert!(passes.iter().any(|p| p == "fog"), "{passes:?}");
        let mut worst = 0.0f64;
        for &(i, d) in &pixels {
            let share = fog_share(&fog, d, EYE.y as f64, 0.0);
            for c in 0..3 {
                let want = clear[i][c] as f64 * (1.0 - share) + fog.color[c] as f64 * share;
                worst = worst.max((px[i][c] as f64 - want).abs() / want);
            }
        }
        println!("msaa 4: worst relative error {worst:.2e}");
        // The four samples of a pixel lie at slightly different distances; their mean fog
        // differs from the centre's by less than the half-float step here.
        assert!(worst < 3e-3, "worst relative error {worst}");
    });
}

/// The golden of a foggy yard (tests/goldens/fog.png, FLIP; `UPDATE_GOLDENS=1` rewrites it),
/// also the docs' picture (`ALONE_FOG_PICTURE=docs/images/fog.png`): rows of Lit posts going
/// back into a bank of fog held by an include volume (a box 1 m high from 8 m away on: the
/// fog is only inside it), and two half-transparent panes in it (the left fogged at its own
/// depth, the right `fog: false`), through the level defaults' other post effects.
#[test]
fn golden_of_a_foggy_yard() {
    use engine_core::math::Quat;
    let mut b = SceneBuilder::new("foggy yard");
    let floor = b.material(Material {
        base_color: Vec4::new(0.45, 0.42, 0.38, 1.0),
        metallic: 0.0,
        roughness: 0.9,
        ..Default::default()
    });
    let g = b.mesh(ground(80.0), Some(floor));
    b.node(Some(g), Mat4::IDENTITY);
    let post = b.material(Material {
        base_color: Vec4::new(0.7, 0.3, 0.2, 1.0),
        metallic: 0.0,
        roughness: 0.6,
        ..Default::default()
    });
    let g = b.mesh(
        engine_core::procedural::cuboid(Vec3::new(0.25, 1.0, 0.25)),
        Some(post),
    );
    for row in 0..8 {
        for x in [-3.0f32, 3.0] {
            b.node(
                Some(g),
                Mat4::from_translation(Vec3::new(x, 1.0, -3.0 - row as f32 * 5.0)),
            );
        }
    }
    for (k, fogged) in [true, false].into_iter().enumerate() {
        let mut m = Material {
            base_color: Vec4::new(0.2, 0.6, 1.0, 0.4),
            unlit: true,
            alpha_mode: engine_core::scene::AlphaMode::Blend,
            ..Default::default()
        };
        if !fogged {
            m.extras.insert("fog".into(), serde_json::json!(false));
        }
        let id = b.material(m);
        let g = b.mesh(ground(2.4), Some(id));
        b.node(
            Some(g),
            Mat4::from_translation(Vec3::new(k as f32 * 2.8 - 1.4, 1.3, -10.0))
                * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2),
        );
    }
    let asset = b.build();
    let fog = FogSettings {
        color: [0.62, 0.66, 0.74],
        mode: Some(FogMode::Exponential),
        start: 1.0,
        density: 0.25,
        height: Some(HeightFog {
            base: 0.0,
            falloff: 1.5,
            density: 0.1,
        }),
        sky: true,
        sky_distance: 200.0,
        volumes: FogVolumes::new(&[volume(
            Mat4::from_scale_rotation_translation(
                Vec3::new(20.0, 1.0, 14.0),
                Quat::IDENTITY,
                Vec3::new(0.0, 0.0, -22.0),
            ),
            FogShape::Box,
            FogVolumeMode::Include,
        )])
        .unwrap(),
        ..FogSettings::OFF
    };
    let size = 160;
    common::validated(|ctx| {
        let mut r = common::renderer(ctx, &asset);
        r.set_post_fx(&PostFxSettings {
            fog,
            ..PostFxSettings::level_default(false)
        });
        let camera = common::look_at(Vec3::new(0.5, 3.0, 4.0), Vec3::new(0.0, 0.5, -12.0), 0.9);
        let f = r
            .render(
                &asset,
                asset.main_scene().unwrap(),
                &camera,
                &FrameSettings {
                    width: size,
                    height: size,
                    background: [0.2, 0.25, 0.35],
                    read_hdr: false,
                    ..Default::default()
                },
            )
            .unwrap();
        common::assert_picture("fog", "ALONE_FOG_PICTURE", &f.ldr.rgb(), size);
    });
}
