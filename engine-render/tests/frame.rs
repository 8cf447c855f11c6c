//! A scene frame on lavapipe with validation: the BoxTextured sample under the default light,
//! its front face's colour against the CPU value of the same Lambert + ambient model.

use engine_render::camera::CameraSetup;
use engine_render::profile::{Pc, Switch};
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{render_scene, FrameSettings};

fn box_textured() -> engine_core::scene::SceneAsset {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../test-assets/gltf/BoxTextured/BoxTextured.gltf"
    );
    engine_core::gltf::load_file(path).unwrap()
}

fn context() -> GpuContext {
    GpuContext::new(&ContextOptions {
        validation: true,
        device_name: None,
        ..Default::default()
    })
    .unwrap()
}

fn settings(width: u32, height: u32, background: [f32; 3]) -> FrameSettings {
    FrameSettings {
        width,
        height,
        background,
        exposure: 1.0,
        ..Default::default()
    }
}

#[test]
fn box_front_face_matches_the_cpu_brdf_value() {
    let mut asset = box_textured();
    // The texture made uniform sRGB (255, 128, 64): whatever the filtering and mip level, the
    // sampled base colour is its linear value.
    for px in asset.images[0].pixels.chunks_exact_mut(4) {
        px.copy_from_slice(&[255, 128, 64, 255]);
    }
    let asset = asset;
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    let camera = CameraSetup::auto(&scene.world_aabb(&asset), 1.0);
    let bg = [0.05, 0.1, 0.2];
    let frame = render_scene(&ctx, &Pc, &asset, scene, &camera, &settings(64, 64, bg)).unwrap();
    let (img, stats) = (&frame.hdr, frame.stats);
    // One scene pipeline (Lit with a base map) and the final pass.
    assert_eq!(
        (stats.draws, stats.culled, stats.triangles, stats.pipelines),
        (1, 0, 12, 2)
    );
    // Background at the corners.
    let c = img.texel(0, 0);
    assert!(
        (c[0] - 0.05).abs() < 1e-3 && (c[1] - 0.1).abs() < 1e-3 && (c[2] - 0.2).abs() < 1e-3,
        "{c:?}"
    );
    // The front face (normal +Z, facing the camera, which is on the +Z axis) at the centre:
    // the CPU BRDF with the material's factors (metallic 0, roughness 1) and the texture's
    // linear colour, under the default sun and ambient 0.1.
    use engine_core::math::Vec3;
    use engine_render::brdf::{shade, AmbientSh, DirectionalLight, Surface};
    let lin = |v: f32| engine_core::image::srgb_to_linear(v / 255.0);
    let surface = Surface {
        normal: Vec3::Z,
        view: Vec3::Z,
        color: Vec3::new(lin(255.0), lin(128.0), lin(64.0)),
        metallic: 0.0,
        smoothness: 0.0,
        occlusion: 1.0,
        fresnel_strength: 1.0,
    };
    let want = shade(
        &surface,
        &DirectionalLight::default_sun(),
        &AmbientSh::constant(Vec3::splat(0.1)),
        Vec3::ZERO,
    );
    // Independently: a rough dielectric is Lambert x 0.96 (1 - the 4% reflectivity) plus a
    // grey specular (the same in every channel) that is small.
    let l = Vec3::new(0.3, 1.0, 0.5).normalize();
    let lambert = surface.color * (3.0 * l.z / std::f32::consts::PI + 0.1);
    let spec = want - lambert * 0.96;
    assert!(spec.x > 0.0 && spec.x < 0.02, "{spec}");
    assert!(
        (spec.x - spec.y).abs() < 1e-6 && (spec.x - spec.z).abs() < 1e-6,
        "{spec}"
    );
    let p = img.texel(32, 32);
    for c in 0..3 {
        assert!(
            (p[c] - want[c]).abs() < 2e-3 + want[c] * 4e-3,
            "centre {p:?} channel {c} vs {want}"
        );
    }
    assert_eq!(stats.textures, 1);
    // lavapipe has timestamps (period 1 ns): the scene passes took some positive time (how
    // long is the benchmark's business, not a test's).
    let gpu = stats.gpu_ms.expect("timestamps on lavapipe");
    assert!(gpu > 0.0, "{gpu} ms");
    // One GPU time per kept pass of the frame graph, in order; the scene passes end before
    // the frame does.
    let timed: Vec<_> = stats.pass_gpu_ms.iter().map(|p| p.0).collect();
    assert_eq!(timed, stats.passes);
    assert!(stats.pass_gpu_ms.iter().all(|p| p.1 >= 0.0));
    assert!(stats.gpu_frame_ms.unwrap() >= gpu);
    assert!(stats.graph_ms >= 0.0 && stats.graph_ms <= stats.cpu_ms);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn a_box_behind_the_camera_is_culled_not_drawn() {
    let asset = box_textured();
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    // At z = 5 looking toward +Z: the box at the origin is behind.
    let eye = engine_core::math::Vec3::new(0.0, 0.0, 5.0);
    let camera = CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(
            eye,
            eye + engine_core::math::Vec3::Z,
            engine_core::math::Vec3::Y,
        ),
        proj: CameraSetup::vulkan_perspective(0.8, 1.0, 0.1, 100.0),
        position: eye,
    };
    let frame = render_scene(
        &ctx,
        &Pc,
        &asset,
        scene,
        &camera,
        &settings(32, 32, [0.5, 0.5, 0.5]),
    )
    .unwrap();
    let (img, stats) = (&frame.hdr, frame.stats);
    assert_eq!((stats.draws, stats.culled, stats.triangles), (0, 1, 0));
    // Nothing drawn: no scene shader compiled and no scene pipeline created (only the final
    // pass's).
    assert_eq!((stats.pipelines, stats.variants), (1, 1));
    assert_eq!(stats.passes, vec!["opaque", "final"]);
    assert!(
        img.pixels.iter().all(|p| (p[0] - 0.5).abs() < 1e-3),
        "only background"
    );
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn the_switch_profile_allocates_less_for_the_same_frame() {
    let asset = box_textured();
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    let camera = CameraSetup::auto(&scene.world_aabb(&asset), 1.0);
    let bg = [0.05, 0.1, 0.2];
    let f1 = render_scene(&ctx, &Pc, &asset, scene, &camera, &settings(64, 64, bg)).unwrap();
    let (pc, pc_stats) = (&f1.hdr, f1.stats);
    let f2 = render_scene(&ctx, &Switch, &asset, scene, &camera, &settings(64, 64, bg)).unwrap();
    let (sw, sw_stats) = (&f2.hdr, f2.stats);
    // Colour target 8 vs 4 bytes a pixel (depth the same): at least 16 KiB less here.
    assert!(
        sw_stats.memory.render_targets + 64 * 64 * 4 <= pc_stats.memory.render_targets,
        "{:?} vs {:?}",
        sw_stats.memory,
        pc_stats.memory
    );
    // Buffers: the same geometry; the readback is half the size too.
    assert_eq!(
        pc_stats.memory.buffers - sw_stats.memory.buffers,
        64 * 64 * 4
    );
    // The same picture within the packed format's precision (6 bits of mantissa: 1/64).
    let (a, b) = (pc.texel(32, 32), sw.texel(32, 32));
    for c in 0..3 {
        assert!((a[c] - b[c]).abs() <= a[c] / 32.0 + 1e-3, "{a:?} vs {b:?}");
    }
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn the_final_pass_applies_exposure_and_encodes_srgb() {
    let asset = box_textured();
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    let camera = CameraSetup::auto(&scene.world_aabb(&asset), 1.0);
    for exposure in [1.0f32, 0.5, 3.0] {
        let s = FrameSettings {
            exposure,
            ..settings(48, 48, [0.05, 0.1, 0.2])
        };
        let f = render_scene(&ctx, &Pc, &asset, scene, &camera, &s).unwrap();
        // Every pixel: sRGB(clamp(linear x exposure)), within one step of 8 bits.
        for y in 0..48 {
            for x in 0..48 {
                let h = f.hdr.texel(x, y);
                let o = f.ldr.pixel(x, y);
                for c in 0..3 {
                    let want = engine_core::image::linear_to_srgb(h[c] * exposure) * 255.0;
                    assert!(
                        (o[c] as f32 - want).abs() <= 1.0,
                        "exposure {exposure} at {x},{y}: {} vs {want}",
                        o[c]
                    );
                }
                assert_eq!(o[3], 255);
            }
        }
    }
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn switch_downsizes_textures_to_1024() {
    let mut asset = box_textured();
    // A 2048² texture: pc keeps it, switch halves it once.
    let img = &mut asset.images[0];
    img.width = 2048;
    img.height = 2048;
    img.pixels = vec![200; 2048 * 2048 * 4];
    let asset = asset;
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    let camera = CameraSetup::auto(&scene.world_aabb(&asset), 1.0);
    let pc = render_scene(
        &ctx,
        &Pc,
        &asset,
        scene,
        &camera,
        &settings(32, 32, [0.0; 3]),
    )
    .unwrap();
    let sw = render_scene(
        &ctx,
        &Switch,
        &asset,
        scene,
        &camera,
        &settings(32, 32, [0.0; 3]),
    )
    .unwrap();
    // With a full mip chain: 4/3 of 2048² x 4 bytes against 4/3 of 1024² x 4.
    let full = |side: u64| side * side * 4;
    assert!(
        pc.stats.memory.textures >= full(2048),
        "{:?}",
        pc.stats.memory
    );
    assert!(
        sw.stats.memory.textures < full(1024) * 3 / 2,
        "{:?}",
        sw.stats.memory
    );
    assert!(sw.stats.memory.textures * 3 < pc.stats.memory.textures);
    // Same colour either way.
    let (a, b) = (pc.hdr.texel(16, 16), sw.hdr.texel(16, 16));
    assert!((a[0] - b[0]).abs() < 0.02, "{a:?} vs {b:?}");
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}
