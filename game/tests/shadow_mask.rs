//! The shadow mask against the real-time shadow at the shadow distance (docs/baking.md,
//! "Shadow mask"): a 2 m wall along a 40 m floor casts a 2 m stripe of shadow under a mixed
//! sun; the mask is baked by engine-bake from the same geometry, the frame drawn by
//! engine-render on lavapipe with validation. Along the stripe, looking down its length, the
//! shadow just inside the shadow distance (real time) and just beyond it (the mask) differ by
//! under 6 % of the lit-to-shadow contrast — no seam — while without the mask the stripe
//! ends at the distance (the seam the mask exists to remove).

use engine_bake::uv::generate_grouped;
use engine_core::image::HdrImage;
use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, SceneBuilder};
use engine_core::scene::{Light, LightKind, Material, SceneAsset, SceneLightmap};
use engine_render::brdf::AmbientSh;
use engine_render::camera::CameraSetup;
use engine_render::post_fx::PostFxSettings;
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{Renderer, SceneId};

const SIZE: u32 = 96;
const DISTANCE: f32 = 8.0;

/// The floor, the wall at x = 0 (0.2 m thick, 2 m tall, 30 m long) and a sun shining down
/// at 45° towards −x: the wall's shadow covers x in [−2, 0].
fn yard() -> SceneAsset {
    let mut b = SceneBuilder::new("wall");
    let m = b.material(Material {
        base_color: Vec4::new(0.5, 0.5, 0.5, 1.0),
        metallic: 0.0,
        roughness: 1.0,
        ..Default::default()
    });
    let f = b.mesh(ground(40.0), Some(m));
    b.node(Some(f), Mat4::IDENTITY);
    let w = b.mesh(cuboid(Vec3::new(0.1, 1.0, 15.0)), Some(m));
    b.node(Some(w), Mat4::from_translation(Vec3::new(0.1, 1.0, 0.0)));
    b.sun(Vec3::new(-1.0, -1.0, 0.0), 3.0, None);
    b.build()
}

/// Bakes the mask (the real one, from the geometry) with a constant 0.2-lux lightmap and
/// attaches both; without `mask`, the lightmap alone.
fn baked(mask: bool) -> SceneAsset {
    let mut asset = yard();
    let scene = &asset.scenes[0];
    let built = engine_bake::scene::from_scene(&asset, scene, Vec3::ZERO).unwrap();
    let g = engine_bake::scene::static_geometry(&asset, scene);
    let layout = generate_grouped(&g.triangles, &g.group_of, &g.authored, 4.0, 2, 1024).unwrap();
    let channels = engine_core::light::mask_channels(&asset, scene);
    assert_eq!(channels, vec![(2, 0)], "the mixed sun has channel 0");
    let lights = engine_bake::scene::mask_lights(&asset, scene);
    let shadow_mask =
        engine_bake::lightmap::bake_shadow_mask(&built.scene, &built.triangles, &layout, &lights);
    let n = (layout.size.x * layout.size.y) as usize;
    let image = HdrImage {
        width: layout.size.x,
        height: layout.size.y,
        pixels: vec![[0.2, 0.2, 0.2, 1.0]; n],
    };
    engine_bake::baked::attach(&mut asset, 0, &g, &layout, image).unwrap();
    if mask {
        asset.scenes[0].lightmap.as_mut().unwrap().shadow_mask = Some(shadow_mask);
    } else {
        let lm: &mut SceneLightmap = asset.scenes[0].lightmap.as_mut().unwrap();
        lm.shadow_mask = None;
    }
    asset
}

/// The yard's frame (the sun's mask in Distance mode).
fn frame(ctx: &GpuContext, asset: &SceneAsset) -> (Vec<[f32; 4]>, CameraSetup) {
    let (px, camera, _) = frame_with(ctx, asset, engine_core::light::MaskMode::Distance, DISTANCE);
    (px, camera)
}

/// The yard's frame with the sun's mask (if it has one) in `mode` and the shadow distance
/// `distance`, and its stats.
fn frame_with(
    ctx: &GpuContext,
    asset: &SceneAsset,
    mode: engine_core::light::MaskMode,
    distance: f32,
) -> (Vec<[f32; 4]>, CameraSetup, engine_render::FrameStats) {
    let mut r = Renderer::new(ctx, &Pc, asset, &asset.scenes[0], Default::default()).unwrap();
    if let Some(m) = r.lighting.masks[0].as_mut() {
        m.mode = mode;
    }
    r.shadow_cascades.distance = distance;
    r.shadow_cascades.distance_fade = 0.1;
    r.set_post_fx(&PostFxSettings::none());
    r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
    let eye = Vec3::new(-1.0, 1.2, 16.0);
    let camera = CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(
            eye,
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::Y,
        ),
        proj: CameraSetup::vulkan_perspective(1.0, 1.0, 0.1, 100.0),
        position: eye,
    };
    let f = r
        .render(
            asset,
            &asset.scenes[0],
            &camera,
            &engine_render::FrameSettings {
                width: SIZE,
                height: SIZE,
                background: [0.0; 3],
                read_hdr: true,
                ..Default::default()
            },
        )
        .unwrap();
    (f.hdr.pixels, camera, f.stats)
}

fn mean_where(
    px: &[[f32; 4]],
    camera: &CameraSetup,
    x: (f32, f32),
    depth: (f32, f32),
) -> (f32, usize) {
    let forward = (Vec3::new(-1.0, 0.0, 0.0) - camera.position).normalize();
    let (mut sum, mut n) = (0.0, 0);
    for i in 0..SIZE * SIZE {
        let (o, d) = camera.pixel_ray(i % SIZE, i / SIZE, SIZE, SIZE);
        if d.y >= -1e-4 {
            continue;
        }
        let hit = o + d * (-o.y / d.y);
        let z = (hit - camera.position).dot(forward);
        if hit.x >= x.0 && hit.x <= x.1 && z >= depth.0 && z <= depth.1 && hit.z.abs() < 14.0 {
            sum += px[i as usize][1];
            n += 1;
        }
    }
    (sum / n.max(1) as f32, n)
}

#[test]
fn the_mask_continues_the_real_time_shadow_past_the_shadow_distance() {
    let ctx = GpuContext::new(&ContextOptions {
        validation: true,
        ..Default::default()
    })
    .unwrap();
    let messages = ctx.validation_messages();
    let stripe = (-1.6, -0.4);
    let lit_side = (-6.0, -3.0);
    // Just inside the distance (before its fade, which starts at 7.2 m) and just beyond.
    let (inside, beyond) = ((5.5, 7.0), (8.3, 10.0));
    let (with, cam) = frame(&ctx, &baked(true));
    let (shadow_in, n1) = mean_where(&with, &cam, stripe, inside);
    let (shadow_out, n2) = mean_where(&with, &cam, stripe, beyond);
    let (lit, n3) = mean_where(&with, &cam, lit_side, inside);
    assert!(n1 > 20 && n2 > 20 && n3 > 20, "{n1} {n2} {n3} pixels");
    let contrast = lit - shadow_in;
    assert!(contrast > 0.1, "lit {lit}, shadow {shadow_in}");
    let seam = (shadow_out - shadow_in).abs() / contrast;
    eprintln!("shadow {shadow_in} inside, {shadow_out} beyond, lit {lit}: seam {seam}");
    assert!(
        seam < 0.06,
        "seam {seam}: {shadow_in} inside, {shadow_out} beyond, lit {lit}"
    );
    // Always mode: the cascades draw no static caster (the floor and wall are baked), the
    // stripe comes from the mask on both sides of the distance, the same as in Distance mode.
    let (always, cam, always_stats) = frame_with(
        &ctx,
        &baked(true),
        engine_core::light::MaskMode::Always,
        DISTANCE,
    );
    let (_, _, distance_stats) = frame_with(
        &ctx,
        &baked(true),
        engine_core::light::MaskMode::Distance,
        DISTANCE,
    );
    assert_eq!(
        always_stats.shadow_draws, 0,
        "Always mode drew static casters"
    );
    assert!(distance_stats.shadow_draws > 0);
    for band in [inside, beyond] {
        let (a, _) = mean_where(&always, &cam, stripe, band);
        assert!(
            (a - shadow_in).abs() < 0.06 * contrast,
            "Always mode's stripe {a} at {band:?}, Distance mode's {shadow_in}"
        );
    }
    // A shadow distance of 0.3 m, nothing drawn within it: the frame still binds the shadow
    // data the mask is read through, and the stripe beyond is the mask's.
    let (short, cam, _) = frame_with(
        &ctx,
        &baked(true),
        engine_core::light::MaskMode::Distance,
        0.3,
    );
    let (far, _) = mean_where(&short, &cam, stripe, beyond);
    assert!(
        (far - shadow_in).abs() < 0.06 * contrast,
        "with nothing within the distance the stripe is {far}, not {shadow_in}"
    );
    // Without the mask the shadow stops at the distance: beyond it, the stripe is lit.
    let (without, cam) = frame(&ctx, &baked(false));
    let (bare_out, _) = mean_where(&without, &cam, stripe, beyond);
    let (bare_in, _) = mean_where(&without, &cam, stripe, inside);
    assert!(
        (bare_in - shadow_in).abs() < 0.02 * contrast,
        "{bare_in} {shadow_in}"
    );
    assert!(
        (bare_out - shadow_in) / contrast > 0.8,
        "{bare_out}: the unmasked stripe should be lit beyond the distance"
    );
    drop(ctx);
    let said = messages.take();
    assert!(said.is_empty(), "validation messages: {said:#?}");
}

// Point and spot lights in the mask, and Always mode: two pillars on a floor, a point light
// beside one and a spot light above the other (ranges 4.5 m, 10 m apart: they share channel
// 0), a crate (dynamic: not baked) by the point light. Each render's shadow is compared pixel
// by pixel with the truth — an exact ray from the floor point to the light against the
// boxes, written here — as the ratio to the same frame with the light unshadowed.

const PILLAR: Vec3 = Vec3::new(0.3, 1.0, 0.3);
const PILLARS: [Vec3; 2] = [Vec3::new(-4.0, 1.0, -6.0), Vec3::new(4.0, 1.0, -6.0)];
const CRATE: Vec3 = Vec3::new(0.25, 0.25, 0.25);
const CRATE_AT: Vec3 = Vec3::new(-5.6, 0.25, -6.2);
const POINT_AT: Vec3 = Vec3::new(-4.8, 1.2, -7.4);
const SPOT_AT: Vec3 = Vec3::new(5.2, 1.5, -7.4);
const SPOT_AIM: Vec3 = Vec3::new(3.0, 0.0, -4.6);
/// This scene's frames, square.
const PX: u32 = 128;
const RANGE: f32 = 4.5;
/// The mask's texels per metre.
const DENSITY: f32 = 8.0;

fn pillars() -> SceneAsset {
    let mut b = SceneBuilder::new("pillars");
    let m = b.material(Material {
        base_color: Vec4::new(0.5, 0.5, 0.5, 1.0),
        metallic: 0.0,
        roughness: 1.0,
        ..Default::default()
    });
    let f = b.mesh(ground(30.0), Some(m));
    b.node(Some(f), Mat4::IDENTITY);
    let p = b.mesh(cuboid(PILLAR), Some(m));
    for at in PILLARS {
        b.node(Some(p), Mat4::from_translation(at));
    }
    let c = b.mesh(cuboid(CRATE), Some(m));
    let crate_node = b.node(Some(c), Mat4::from_translation(CRATE_AT));
    let light = |kind, intensity| Light {
        name: None,
        kind,
        color: [1.0; 3],
        intensity,
        range: Some(RANGE),
    };
    b.light(
        light(LightKind::Point, 40.0),
        Mat4::from_translation(POINT_AT),
        None,
    );
    let aim =
        engine_core::math::Quat::from_rotation_arc(Vec3::NEG_Z, (SPOT_AIM - SPOT_AT).normalize());
    let cone = LightKind::Spot {
        inner_cone_angle: 0.5,
        outer_cone_angle: 0.8,
    };
    b.light(
        light(cone, 80.0),
        Mat4::from_rotation_translation(aim, SPOT_AT),
        None,
    );
    let mut asset = b.build();
    asset.scenes[0].nodes[crate_node].extras = Some(serde_json::json!({"crate": {}}));
    asset
}

/// The scene with its mask baked from its static geometry (the crate is not in it) and a
/// lightmap of zeros (only the direct light shows).
fn pillars_baked() -> SceneAsset {
    let mut asset = pillars();
    let scene = &asset.scenes[0];
    assert_eq!(
        engine_core::light::mask_channels(&asset, scene),
        vec![(4, 0), (5, 0)],
        "lights 10 m apart with 4.5 m ranges share channel 0"
    );
    let built = engine_bake::scene::from_scene(&asset, scene, Vec3::ZERO).unwrap();
    let g = engine_bake::scene::static_geometry(&asset, scene);
    let layout =
        generate_grouped(&g.triangles, &g.group_of, &g.authored, DENSITY, 2, 2048).unwrap();
    let lights = engine_bake::scene::mask_lights(&asset, scene);
    let mask =
        engine_bake::lightmap::bake_shadow_mask(&built.scene, &built.triangles, &layout, &lights);
    let n = (layout.size.x * layout.size.y) as usize;
    let image = HdrImage {
        width: layout.size.x,
        height: layout.size.y,
        pixels: vec![[0.0, 0.0, 0.0, 1.0]; n],
    };
    engine_bake::baked::attach(&mut asset, 0, &g, &layout, image).unwrap();
    asset.scenes[0].lightmap.as_mut().unwrap().shadow_mask = Some(mask);
    asset
}

fn pillars_camera() -> CameraSetup {
    let eye = Vec3::new(0.0, 9.0, -1.0);
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(
            eye,
            Vec3::new(0.0, 0.0, -6.5),
            Vec3::Y,
        ),
        proj: CameraSetup::vulkan_perspective(1.3, 1.0, 0.1, 100.0),
        position: eye,
    }
}

/// The slab test: where along `o + t d` (t in (0, t_max)) the ray enters the box.
fn ray_box(o: Vec3, d: Vec3, centre: Vec3, half: Vec3, t_max: f32) -> Option<f32> {
    let (mut lo, mut hi) = (1e-4f32, t_max);
    for a in 0..3 {
        let (oa, da) = (o[a] - centre[a], d[a]);
        if da.abs() < 1e-12 {
            if oa.abs() > half[a] {
                return None;
            }
            continue;
        }
        let (t0, t1) = ((-half[a] - oa) / da, (half[a] - oa) / da);
        lo = lo.max(t0.min(t1));
        hi = hi.min(t0.max(t1));
    }
    (lo < hi).then_some(lo)
}

/// The boxes a shadow ray meets: the pillars, and the crate with `with_crate`.
fn boxes(with_crate: bool) -> Vec<(Vec3, Vec3)> {
    let mut b: Vec<(Vec3, Vec3)> = PILLARS.iter().map(|&c| (c, PILLAR)).collect();
    if with_crate {
        b.push((CRATE_AT, CRATE));
    }
    b
}

/// Whether floor point `q` sees `light` past `boxes`.
fn sees(q: Vec3, light: Vec3, boxes: &[(Vec3, Vec3)]) -> bool {
    let to = light - q;
    let d = to.length();
    boxes
        .iter()
        .all(|(c, h)| ray_box(q, to / d, *c, *h, d).is_none())
}

/// Per pixel showing the floor: the floor point (None where a box is in front or the sky).
fn floor_points(camera: &CameraSetup) -> Vec<Option<Vec3>> {
    (0..PX * PX)
        .map(|i| {
            let (o, d) = camera.pixel_ray(i % PX, i / PX, PX, PX);
            if d.y >= -1e-4 {
                return None;
            }
            let t = -o.y / d.y;
            let blocked = boxes(true)
                .iter()
                .any(|(c, h)| ray_box(o, d, *c, *h, t).is_some_and(|s| s < t - 1e-3));
            (!blocked).then_some(o + d * t)
        })
        .collect()
}

/// Of the floor pixels `light` lights noticeably in `bare` (its unshadowed frame: 2 % of its
/// brightest): how many
/// disagree with the truth (the ratio `shadowed / bare` on the wrong side of 1/2), leaving
/// out those within 1.5 mask texels of a true shadow edge; and how many were lit, shadowed.
fn mismatches(
    shadowed: &[[f32; 4]],
    bare: &[[f32; 4]],
    points: &[Option<Vec3>],
    light: Vec3,
    boxes: &[(Vec3, Vec3)],
) -> (usize, usize, usize) {
    let peak = bare
        .iter()
        .zip(points)
        .filter(|(_, p)| p.is_some_and(|p| p.distance(light) < RANGE))
        .map(|(b, _)| b[1])
        .fold(0.0f32, f32::max);
    let band = 1.5 / DENSITY;
    let (mut wrong, mut lit, mut dark) = (0, 0, 0);
    for ((s, b), p) in shadowed.iter().zip(bare).zip(points) {
        let Some(q) = *p else { continue };
        if q.distance(light) >= RANGE || b[1] < 0.02 * peak {
            continue;
        }
        let truth = sees(q, light, boxes);
        let near_edge = [Vec3::X, Vec3::NEG_X, Vec3::Z, Vec3::NEG_Z]
            .iter()
            .any(|o| sees(q + *o * band, light, boxes) != truth);
        if near_edge {
            continue;
        }
        if truth {
            lit += 1;
        } else {
            dark += 1;
        }
        if (s[1] / b[1] > 0.5) != truth {
            wrong += 1;
        }
    }
    (wrong, lit, dark)
}

#[test]
fn point_and_spot_lights_take_their_static_shadows_from_the_mask() {
    use engine_core::light::MaskMode;
    use engine_render::lighting::punctual::ShadowMode;
    let ctx = GpuContext::new(&ContextOptions {
        validation: true,
        ..Default::default()
    })
    .unwrap();
    let messages = ctx.validation_messages();
    let asset = pillars_baked();
    let camera = pillars_camera();
    let points = floor_points(&camera);
    // One render: `distance` the shadow distance, `edit` what the test changes of the lights
    // (given the scene's slot and another scene's: a yard in the renderer, not drawn).
    let yard = yard();
    type Lights = Vec<engine_render::lighting::punctual::PunctualLight>;
    let render = |distance: f32, edit: &dyn Fn(&mut Lights, SceneId, SceneId)| {
        let mut r = Renderer::empty(&ctx, &Pc, Default::default()).unwrap();
        let id = r.add_scene(&asset, &asset.scenes[0]).unwrap();
        let other = r.add_scene(&yard, &yard.scenes[0]).unwrap();
        r.lights = engine_render::lighting::punctual::lights_of(&asset, &asset.scenes[0]).unwrap();
        r.shadow_cascades.distance = distance;
        r.shadow_cascades.distance_fade = 0.1;
        r.set_post_fx(&PostFxSettings::none());
        r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
        r.lighting.sun = None;
        assert!(r
            .lights
            .iter()
            .all(|l| l.mask.is_some_and(|m| m.channel == 0)));
        edit(&mut r.lights, id, other);
        let settings = engine_render::FrameSettings {
            width: PX,
            height: PX,
            background: [0.0; 3],
            read_hdr: true,
            ..Default::default()
        };
        let f = r
            .render(&asset, &asset.scenes[0], &camera, &settings)
            .unwrap();
        (f.hdr.pixels, f.stats)
    };
    let (bare, _) = render(100.0, &|l, _, _| {
        for l in l.iter_mut() {
            l.shadows.mode = ShadowMode::None;
            l.mask = None;
        }
    });
    let lights = [POINT_AT, SPOT_AT];
    let check = |what: &str, px: &[[f32; 4]], with_crate: bool| {
        for (k, at) in lights.iter().enumerate() {
            let (wrong, lit, dark) = mismatches(px, &bare, &points, *at, &boxes(with_crate));
            eprintln!("{what}, light {k}: {wrong} wrong of {lit} lit + {dark} shadowed pixels");
            assert!(
                lit > 150 && dark > 20,
                "{what}, light {k}: {lit} lit, {dark} shadowed"
            );
            assert!(
                wrong * 100 <= lit + dark,
                "{what}, light {k}: {wrong} of {} pixels disagree with the ray cast",
                lit + dark
            );
        }
    };
    // Lights that hold no shadow unit: the mask alone shadows them.
    let no_units = |l: &mut Lights| {
        for l in l.iter_mut() {
            l.shadows.mode = ShadowMode::None;
        }
    };
    let (masked, stats) = render(100.0, &|l, _, _| no_units(l));
    assert_eq!(stats.shadow_units_used, 0);
    check("mask only", &masked, false);
    // Planted: the same lights without their mask are unshadowed: far from the truth.
    let (unmasked, _) = render(100.0, &|l, _, _| {
        no_units(l);
        for l in l.iter_mut() {
            l.mask = None;
        }
    });
    let (wrong, lit, dark) = mismatches(&unmasked, &bare, &points, POINT_AT, &boxes(false));
    assert!(
        wrong * 2 > dark && lit + dark > 0,
        "{wrong} of {dark} shadowed pixels lit"
    );
    // The masks marked as this scene's are read; marked as the other scene's they are not
    // (another scene's mask channels are its own lights').
    let (own, _) = render(100.0, &|l, id, _| {
        no_units(l);
        engine_render::lighting::punctual::set_mask_scene(l, id);
    });
    check("mask marked as the scene's", &own, false);
    let (foreign, _) = render(100.0, &|l, _, other| {
        no_units(l);
        engine_render::lighting::punctual::set_mask_scene(l, other);
    });
    assert_eq!(foreign, unmasked, "another scene's mask was read");
    // Distance mode beyond the shadow distance (2 m: everything here lies beyond): the mask;
    // the lights' ranges lie wholly beyond it, so they ask for no shadow unit at all.
    let (beyond, stats) = render(2.0, &|_, _, _| {});
    assert_eq!(stats.shadow_units_used, 0, "units no pixel reads");
    check("Distance mode beyond the distance", &beyond, false);
    // Distance mode within it: the units, every caster (the crate's shadow too).
    let (within, distance_stats) = render(100.0, &|_, _, _| {});
    assert_eq!(
        distance_stats.shadow_units_used, 7,
        "a point light's 6 units and a spot's 1"
    );
    check("Distance mode within the distance", &within, true);
    // Always mode: the units draw only the crate (the static casters come from the mask);
    // the frame keeps every shadow, the crate's included.
    let (always, always_stats) = render(100.0, &|l, _, _| {
        for l in l.iter_mut() {
            l.mask.as_mut().unwrap().mode = MaskMode::Always;
        }
    });
    check("Always mode", &always, true);
    assert!(
        always_stats.shadow_draws < distance_stats.shadow_draws,
        "Always mode draws {} caster batches, Distance {}",
        always_stats.shadow_draws,
        distance_stats.shadow_draws
    );
    drop(ctx);
    let said = messages.take();
    assert!(said.is_empty(), "validation messages: {said:#?}");
}
