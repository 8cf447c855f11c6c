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
use engine_render::Renderer;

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
    // −Z of this node points along (−1, −1, 0) / √2.
    let sun = Mat4::from_quat(engine_core::math::Quat::from_rotation_arc(
        Vec3::NEG_Z,
        Vec3::new(-1.0, -1.0, 0.0).normalize(),
    ));
    b.node(None, sun);
    let mut asset = b.build();
    asset.lights.push(Light {
        name: None,
        kind: LightKind::Directional,
        color: [1.0; 3],
        intensity: 3.0,
        range: None,
    });
    asset.scenes[0].nodes[2].light = Some(0);
    asset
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
    let direction = scene.nodes[2].world.transform_vector3(Vec3::NEG_Z);
    let shadow_mask = engine_bake::lightmap::bake_shadow_mask(
        &built.scene,
        &built.triangles,
        &layout,
        &[direction],
    );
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

/// Pixels on the floor with x in [lo, hi] and depth along the view in [near, far].
fn frame(ctx: &GpuContext, asset: &SceneAsset) -> (Vec<[f32; 4]>, CameraSetup) {
    let mut r = Renderer::new(ctx, &Pc, asset, &asset.scenes[0], Default::default()).unwrap();
    r.shadow_cascades.distance = DISTANCE;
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
    (f.hdr.pixels, camera)
}

fn mean_where(
    px: &[[f32; 4]],
    camera: &CameraSetup,
    x: (f32, f32),
    depth: (f32, f32),
) -> (f32, usize) {
    let inv = (camera.proj * camera.view).inverse();
    let forward = (Vec3::new(-1.0, 0.0, 0.0) - camera.position).normalize();
    let (mut sum, mut n) = (0.0, 0);
    for i in 0..SIZE * SIZE {
        let (u, v) = (i % SIZE, i / SIZE);
        let nx = (u as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0;
        let ny = (v as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0;
        let a = inv * Vec4::new(nx, ny, 0.0, 1.0);
        let b = inv * Vec4::new(nx, ny, 1.0, 1.0);
        let (o, e) = (a.truncate() / a.w, b.truncate() / b.w);
        let d = (e - o).normalize();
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
