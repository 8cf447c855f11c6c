//! Light probes on lavapipe with validation: a moving object in a scene with a probe grid is
//! shaded by the trilinear blend of the probes at its centre — pixel for pixel the frame that
//! the same blend gives as the scene's ambient SH (the independent path: the frame constants),
//! pre-exposed like a light; beside a lightmapped floor the floor takes LIGHTMAP and the object
//! PROBES; without probes nothing of them exists.

mod common;
use engine_core::image::HdrImage;
use engine_core::math::{Mat4, UVec3, Vec3, Vec4};
use engine_core::procedural::{ground, uv_sphere, SceneBuilder};
use engine_core::scene::{Material, SceneAsset, SceneLightmap, SceneProbes};
use engine_render::brdf::AmbientSh;
use engine_render::material::variant::Keyword;
use engine_render::post_fx::PostFxSettings;
use engine_render::profile::Pc;
use engine_render::Renderer;

const SIZE: u32 = 48;

/// Two probes 2 m apart along x, each with its own directional SH (distinct per channel).
fn grid() -> SceneProbes {
    let a = [
        Vec3::new(1.0, 0.8, 0.6),
        Vec3::new(0.1, 0.0, 0.2),
        Vec3::new(0.3, 0.2, 0.1),
        Vec3::new(-0.2, 0.1, 0.0),
        Vec3::new(0.05, 0.0, 0.0),
        Vec3::ZERO,
        Vec3::new(0.0, 0.05, 0.0),
        Vec3::ZERO,
        Vec3::new(0.0, 0.0, 0.05),
    ];
    let b = a.map(|c| Vec3::new(c.z, c.x, c.y) * 2.0);
    SceneProbes {
        origin: Vec3::new(0.0, 0.0, 0.0),
        spacing: Vec3::splat(2.0),
        counts: UVec3::new(2, 1, 1),
        coefficients: vec![a, b],
        valid: vec![true, true],
        occlusion: Vec::new(),
    }
}

/// A rough grey sphere at `at` (radius 0.5), lit by nothing but the ambient (the scene has no
/// lights: the default sun is turned off by the test), with `probes`.
fn sphere_scene(at: Vec3, probes: Option<SceneProbes>, floor: bool) -> SceneAsset {
    let mut b = SceneBuilder::new("probed");
    let m = b.material(Material {
        base_color: Vec4::new(0.6, 0.6, 0.6, 1.0),
        roughness: 0.7,
        ..Default::default()
    });
    if floor {
        let mut p = ground(4.0);
        p.uv1 = p.uv0.clone();
        let g = b.mesh(p, Some(m));
        b.node(Some(g), Mat4::from_translation(Vec3::new(0.0, -0.5, 0.0)));
    }
    let s = b.mesh(uv_sphere(0.5, 24, 12), Some(m));
    b.node(Some(s), Mat4::from_translation(at));
    let mut asset = b.build();
    asset.scenes[0].probes = probes;
    if floor {
        asset.scenes[0].lightmap = Some(SceneLightmap {
            image: HdrImage {
                width: 4,
                height: 4,
                pixels: vec![[2.0, 2.0, 2.0, 1.0]; 16],
            },
            transforms: [((0, 0), Vec4::new(1.0, 1.0, 0.0, 0.0))]
                .into_iter()
                .collect(),
            shadow_mask: None,
        });
    }
    asset
}

fn frame(
    r: &mut Renderer<'_>,
    asset: &SceneAsset,
    at: Vec3,
    ev100: Option<f32>,
    ambient: [Vec3; 9],
) -> (Vec<[f32; 4]>, engine_render::FrameStats) {
    let mut post = PostFxSettings::none();
    post.exposure.ev100 = ev100;
    r.set_post_fx(&post);
    r.lighting.sun = None;
    r.lighting.ambient = AmbientSh {
        coefficients: ambient,
    };
    let camera = common::look_at(at + Vec3::new(0.3, 0.4, 2.0), at, 0.7);
    common::hdr_frame(r, asset, &camera, SIZE, 0.0)
}

fn max_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs() / q[c].abs().max(0.05)))
        .fold(0.0, f32::max)
}

#[test]
fn a_moving_object_is_shaded_by_the_probe_blend_at_its_centre() {
    common::validated(|ctx| {
        // A quarter of the way from the first probe to the second: 3/4 A + 1/4 B.
        let at = Vec3::new(0.5, 0.0, 0.0);
        let g = grid();
        let blend: [Vec3; 9] =
            std::array::from_fn(|i| g.coefficients[0][i] * 0.75 + g.coefficients[1][i] * 0.25);
        for (ev, k) in [(None, 1.0), (Some(9.15f32), 1.0 / (1.2 * 2f32.powf(9.15)))] {
            let probed = sphere_scene(at, Some(grid()), false);
            let mut r =
                Renderer::new(ctx, &Pc, &probed, &probed.scenes[0], Default::default()).unwrap();
            // The frame's own ambient is something else entirely: the probes must replace it.
            let (with_probes, stats) = frame(&mut r, &probed, at, ev, [Vec3::splat(5.0); 9]);
            assert_eq!(stats.probe_draws, 1);
            assert!(r
                .variants()
                .iter()
                .any(|(f, kw)| f.ends_with("lit.wgsl") && kw.has(Keyword::Probes)));
            // The reference: no probes, the blend (pre-exposed by k here) as the ambient SH.
            let plain = sphere_scene(at, None, false);
            let mut r =
                Renderer::new(ctx, &Pc, &plain, &plain.scenes[0], Default::default()).unwrap();
            let (reference, stats) = frame(&mut r, &plain, at, ev, blend.map(|c| c * k));
            assert_eq!(stats.probe_draws, 0);
            let lit = reference.iter().filter(|p| p[0] > 1e-4).count();
            assert!(lit > 300, "the sphere covers {lit} pixels");
            let d = max_difference(&with_probes, &reference);
            assert!(d < 4e-3, "largest relative difference {d} at EV100 {ev:?}");
        }
    });
}

#[test]
fn without_probes_nothing_of_them_exists_and_lightmapped_draws_take_none() {
    common::validated(|ctx| {
        let at = Vec3::new(0.5, 0.0, 0.0);
        // No probes: no PROBES variant, no probe SH block.
        let plain = sphere_scene(at, None, false);
        let mut r = Renderer::new(ctx, &Pc, &plain, &plain.scenes[0], Default::default()).unwrap();
        let (_, stats) = frame(&mut r, &plain, at, None, [Vec3::ZERO; 9]);
        assert_eq!(stats.probe_draws, 0);
        assert!(r.variants().iter().all(|(_, k)| !k.has(Keyword::Probes)));
        // A lightmapped floor under the probed sphere: the floor LIGHTMAP, the sphere PROBES,
        // no variant with both.
        let both = sphere_scene(at, Some(grid()), true);
        let mut r = Renderer::new(ctx, &Pc, &both, &both.scenes[0], Default::default()).unwrap();
        let (_, stats) = frame(&mut r, &both, at, None, [Vec3::ZERO; 9]);
        assert_eq!(stats.probe_draws, 1);
        let v = r.variants();
        assert!(v.iter().any(|(_, k)| k.has(Keyword::Lightmap)), "{v:?}");
        assert!(v.iter().any(|(_, k)| k.has(Keyword::Probes)), "{v:?}");
        assert!(v
            .iter()
            .all(|(_, k)| !(k.has(Keyword::Lightmap) && k.has(Keyword::Probes))));
        // Outside every grid's box (one spacing beyond its probes): the ambient, no block.
        let far = Vec3::new(9.0, 0.0, 0.0);
        let away = sphere_scene(far, Some(grid()), false);
        let mut r = Renderer::new(ctx, &Pc, &away, &away.scenes[0], Default::default()).unwrap();
        let (_, stats) = frame(&mut r, &away, far, None, [Vec3::ZERO; 9]);
        assert_eq!(stats.probe_draws, 0);
    });
}

/// A sphere lit by a mixed, shadowed sun and by probes whose occlusion for the sun's mask
/// channel is `occluded` (None: no occlusion probes), at `depth` metres in front of the
/// camera, over a floor reaching the camera (so that the frame has real-time shadows to
/// plan); shadow distance 5 m. The sun's `mode` as given. Returns the HDR pixels whose eye
/// ray passes through the sphere's inner 90 %.
fn occluded_sphere(
    ctx: &engine_render::vk::GpuContext,
    depth: f32,
    occluded: Option<f32>,
    mode: &str,
) -> Vec<[f32; 4]> {
    let at = Vec3::new(0.0, 0.0, -depth);
    let mut probes = grid();
    probes.origin = at - Vec3::new(1.0, 0.0, 0.0);
    probes.coefficients = vec![[Vec3::ZERO; 9]; 2];
    probes.occlusion = occluded.map_or(Vec::new(), |o| vec![[o, 1.0, 1.0, 1.0]; 2]);
    let mut b = SceneBuilder::new("occluded");
    let m = b.material(Material {
        base_color: Vec4::new(0.6, 0.6, 0.6, 1.0),
        metallic: 0.0,
        roughness: 0.7,
        ..Default::default()
    });
    let s = b.mesh(uv_sphere(0.5, 24, 12), Some(m));
    b.node(Some(s), Mat4::from_translation(at));
    let f = b.mesh(ground(40.0), Some(m));
    b.node(Some(f), Mat4::from_translation(Vec3::new(0.0, -0.5, -10.0)));
    let sun = b.node(None, Mat4::from_rotation_x(-0.8));
    let mut asset = b.build();
    asset.scenes[0].probes = Some(probes);
    asset.lights.push(engine_core::scene::Light {
        name: None,
        kind: engine_core::scene::LightKind::Directional,
        color: [1.0; 3],
        intensity: 2.0,
        range: None,
    });
    let node = &mut asset.scenes[0].nodes[sun];
    node.light = Some(0);
    node.extras = Some(serde_json::json!({ "mode": mode }));
    let mut r = Renderer::new(ctx, &Pc, &asset, &asset.scenes[0], Default::default()).unwrap();
    r.shadow_cascades.distance = 5.0;
    r.shadow_cascades.distance_fade = 0.1;
    r.set_post_fx(&PostFxSettings::none());
    r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
    let camera = common::look_at(Vec3::new(0.0, 0.3, 0.0), at, 0.5);
    let hdr = common::hdr_frame(&mut r, &asset, &camera, SIZE, 0.0).0;
    (0..SIZE * SIZE)
        .filter(|&i| {
            let (o, d) = common::pixel_ray(&camera, i % SIZE, i / SIZE, SIZE, SIZE);
            let t = (at - o).dot(d);
            (o + d * t - at).length() < 0.45
        })
        .map(|i| hdr[i as usize])
        .collect()
}

#[test]
fn occlusion_probes_shadow_what_moves_beyond_the_shadow_distance() {
    common::validated(|ctx| {
        // 12 m away, beyond the 5 m shadow distance: the probes' occlusion 0 takes the sun
        // away (as if it were not drawn: the baked sun), none leaves it lit.
        let occluded = occluded_sphere(ctx, 12.0, Some(0.0), "mixed");
        let bare = occluded_sphere(ctx, 12.0, None, "mixed");
        let sunless = occluded_sphere(ctx, 12.0, Some(0.0), "baked");
        assert!(occluded.len() > 30, "{} sphere pixels", occluded.len());
        let lit = bare.iter().filter(|p| p[1] > 1e-3).count();
        assert!(lit > 10, "{lit} sunlit pixels");
        let d = max_difference(&occluded, &sunless);
        assert!(d < 1e-3, "occluded against sunless: {d}");
        assert!(max_difference(&bare, &sunless) > 0.5);
        // 3 m away, inside the distance: real-time shadows, the probes' occlusion unread.
        let near = occluded_sphere(ctx, 3.0, Some(0.0), "mixed");
        let near_bare = occluded_sphere(ctx, 3.0, None, "mixed");
        let d = max_difference(&near, &near_bare);
        assert!(d < 1e-3, "inside the distance: {d}");
        assert!(near_bare.iter().filter(|p| p[1] > 1e-3).count() > 10);
    });
}

/// Four probes 2 m apart along x (x = 0 to 6) whose SH is affine in x: `A + x / 6 × B`.
fn line_grid(a: [Vec3; 9], b: [Vec3; 9]) -> SceneProbes {
    SceneProbes {
        origin: Vec3::ZERO,
        spacing: Vec3::splat(2.0),
        counts: UVec3::new(4, 1, 1),
        coefficients: (0..4)
            .map(|k| std::array::from_fn(|i| a[i] + b[i] * (2.0 * k as f32 / 6.0)))
            .collect(),
        valid: vec![true; 4],
        occlusion: Vec::new(),
    }
}

/// A 6 m bar along x (x in [0, 6], 0.4 m tall and 2 m deep) with `probes`, its node's
/// `extras` as given.
fn bar_scene(probes: Option<SceneProbes>, extras: Option<serde_json::Value>) -> SceneAsset {
    let mut b = SceneBuilder::new("bar");
    let m = b.material(Material {
        base_color: Vec4::new(0.6, 0.6, 0.6, 1.0),
        roughness: 0.7,
        ..Default::default()
    });
    let bar = b.mesh(
        engine_core::procedural::cuboid(Vec3::new(3.0, 0.2, 1.0)),
        Some(m),
    );
    let n = b.node(Some(bar), Mat4::from_translation(Vec3::new(3.0, 0.0, 0.0)));
    let mut asset = b.build();
    asset.scenes[0].nodes[n].extras = extras;
    asset.scenes[0].probes = probes;
    asset
}

/// A probe volume over a long moving bar: every pixel of its top face shows the probes'
/// light where the pixel is — the affine field's value at the fragment's x, which a volume's
/// cells and their trilinear blend reproduce exactly. The reference is independent of the
/// probe path: by linearity, `P(A) + x / 6 × (P(A + B) − P(A))` with P the frame whose
/// ambient SH (the frame constants) is the argument. Without a volume the bar shows its
/// centre's blend everywhere (planted: far off at its ends); only the node that asks pays.
#[test]
fn a_probe_volume_lights_a_long_object_where_each_fragment_is() {
    common::validated(|ctx| {
        let g = grid();
        let (a, b) = (g.coefficients[0], g.coefficients[1].map(|c| c * 2.0));
        let camera = common::look_at(Vec3::new(3.0, 6.0, 1.5), Vec3::new(3.0, 0.0, 0.0), 1.05);
        let size = 64;
        let shoot = |asset: &SceneAsset, ambient: [Vec3; 9]| {
            let mut r =
                Renderer::new(ctx, &Pc, asset, &asset.scenes[0], Default::default()).unwrap();
            r.set_post_fx(&PostFxSettings::none());
            r.lighting.sun = None;
            r.lighting.ambient = AmbientSh {
                coefficients: ambient,
            };
            let (px, stats) = common::hdr_frame(&mut r, asset, &camera, size, 0.0);
            let volume_variant = r
                .variants()
                .iter()
                .any(|(_, k)| k.has(Keyword::ProbeVolume));
            (px, stats, volume_variant)
        };
        let resolution = serde_json::json!({"probe_volume": {"resolution": [4, 2, 2]}});
        let (volume, stats, made) = shoot(
            &bar_scene(Some(line_grid(a, b)), Some(resolution)),
            [Vec3::splat(5.0); 9],
        );
        assert_eq!((stats.probe_draws, stats.probe_volume_cells), (1, 16));
        assert!(made);
        let (single, stats, made) = shoot(
            &bar_scene(Some(line_grid(a, b)), None),
            [Vec3::splat(5.0); 9],
        );
        assert_eq!((stats.probe_draws, stats.probe_volume_cells), (1, 0));
        assert!(!made, "a PROBE_VOLUME variant without a volume");
        let (p_a, ..) = shoot(&bar_scene(None, None), a);
        let ab: [Vec3; 9] = std::array::from_fn(|i| a[i] + b[i]);
        let (p_ab, ..) = shoot(&bar_scene(None, None), ab);
        // The top face's pixels (y = 0.2), 0.2 m clear of its edges.
        let (mut worst, mut worst_single, mut n) = (0.0f32, 0.0f32, 0);
        for i in 0..(size * size) as usize {
            let (o, d) = common::pixel_ray(&camera, i as u32 % size, i as u32 / size, size, size);
            if d.y >= 0.0 {
                continue;
            }
            let hit = o + d * ((0.2 - o.y) / d.y);
            if !(0.2..5.8).contains(&hit.x) || hit.z.abs() > 0.8 {
                continue;
            }
            n += 1;
            let t = hit.x / 6.0;
            for c in 0..3 {
                let want = p_a[i][c] + t * (p_ab[i][c] - p_a[i][c]);
                let rel = |got: f32| (got - want).abs() / want.abs().max(1e-3);
                worst = worst.max(rel(volume[i][c]));
                worst_single = worst_single.max(rel(single[i][c]));
            }
        }
        assert!(n > 400, "{n} pixels of the top face");
        eprintln!("volume: largest relative error {worst}; one blend: {worst_single}");
        assert!(worst < 5e-3, "largest relative error {worst}");
        assert!(
            worst_single > 0.2,
            "one blend at the centre is {worst_single} off"
        );
    });
}
