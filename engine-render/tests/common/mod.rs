//! What the GPU tests share: a validating context and the eye ray through a pixel.

#![allow(dead_code)]

use engine_core::math::Vec3;
use engine_render::camera::CameraSetup;
use engine_render::vk::{ContextOptions, GpuContext};

/// A context on the loader's device with the validation layer on.
pub fn context() -> GpuContext {
    GpuContext::new(&ContextOptions {
        validation: true,
        ..Default::default()
    })
    .unwrap()
}

/// Runs `f` on a validating context and asserts, once the context is gone (its objects
/// destroyed), that the validation layer said nothing.
pub fn validated(f: impl FnOnce(&GpuContext)) {
    let ctx = context();
    let messages = ctx.validation_messages();
    f(&ctx);
    drop(ctx);
    let said = messages.take();
    assert!(said.is_empty(), "validation messages: {said:#?}");
}

/// The eye ray through the centre of pixel (x, y) of a `w` × `h` frame: its origin on the
/// near plane and its unit direction.
pub fn pixel_ray(camera: &CameraSetup, x: u32, y: u32, w: u32, h: u32) -> (Vec3, Vec3) {
    camera.pixel_ray(x, y, w, h)
}

/// The mean NVIDIA FLIP error between two `size` × `size` RGB8 images.
pub fn mean_flip(a: &[u8], b: &[u8], size: u32) -> f32 {
    let error = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(size, size, a),
        nv_flip::FlipImageRgb8::with_data(size, size, b),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    nv_flip::FlipPool::from_image(&error).mean()
}

/// Writes a `size` × `size` RGB8 image as PNG.
pub fn save_png(path: &std::path::Path, rgb: &[u8], size: u32) {
    image::save_buffer_with_format(
        path,
        rgb,
        size,
        size,
        image::ColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .unwrap();
}

/// Compares `actual` with the golden PNG at `golden` (rewriting it instead when
/// `UPDATE_GOLDENS` is set): None when within `threshold` mean FLIP, else the failure's
/// message, with `<name>-actual.png`, `-expected.png` and `-difference.png` (FLIP's error map)
/// written under `failures`.
pub fn check_golden(
    name: &str,
    golden: &std::path::Path,
    actual: &[u8],
    threshold: f32,
    size: u32,
    failures: &std::path::Path,
) -> Option<String> {
    if std::env::var_os("UPDATE_GOLDENS").is_some() {
        save_png(golden, actual, size);
        return None;
    }
    let expected = image::open(golden)
        .unwrap_or_else(|e| panic!("{}: {e} (run with UPDATE_GOLDENS=1)", golden.display()))
        .to_rgb8();
    assert_eq!(expected.dimensions(), (size, size), "{name}");
    let error = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(size, size, expected.as_raw()),
        nv_flip::FlipImageRgb8::with_data(size, size, actual),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let mean = nv_flip::FlipPool::from_image(&error).mean();
    println!("{name}: mean FLIP {mean:.5} (allowed {threshold})");
    if mean <= threshold {
        return None;
    }
    std::fs::create_dir_all(failures).unwrap();
    save_png(&failures.join(format!("{name}-actual.png")), actual, size);
    save_png(
        &failures.join(format!("{name}-expected.png")),
        expected.as_raw(),
        size,
    );
    let diff = error.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    save_png(
        &failures.join(format!("{name}-difference.png")),
        &diff,
        size,
    );
    Some(format!("{name}: mean FLIP {mean} > {threshold}"))
}

/// Asserts that `e` is the typed error of a material kind refusing a parameter: material
/// `material`, kind `kind`, a message starting with `says`, all three in its text.
pub fn assert_material_error(
    e: &engine_render::vk::GpuError,
    material: &str,
    kind: &str,
    says: &str,
) {
    match e {
        engine_render::vk::GpuError::Material {
            material: m,
            kind: k,
            message,
        } => {
            assert_eq!((m.as_str(), *k), (material, kind), "{e}");
            assert!(message.starts_with(says), "{message}");
        }
        other => panic!("not a material error: {other}"),
    }
    assert!(
        e.to_string()
            .contains(&format!("material {material} ({kind})")),
        "{e}"
    );
}

/// [`check_golden`] against `tests/goldens/<name>.png` (failures written under the temporary
/// folder's `alone-golden-<name>`), asserted.
pub fn assert_golden(name: &str, rgb: &[u8], threshold: f32, size: u32) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let failure = check_golden(
        name,
        &root.join(format!("tests/goldens/{name}.png")),
        rgb,
        threshold,
        size,
        &std::env::temp_dir().join(format!("alone-golden-{name}")),
    );
    assert!(failure.is_none(), "{failure:?}");
}

/// A square-frame perspective camera at `eye` looking at `target` (vertical field of view
/// `fov` radians, near 0.1, far 20).
pub fn look_at(eye: Vec3, target: Vec3, fov: f32) -> CameraSetup {
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, target, Vec3::Y),
        proj: CameraSetup::vulkan_perspective(fov, 1.0, 0.1, 20.0),
        position: eye,
    }
}

/// The kinds' golden pictures: `asset`'s main scene in a `size`² frame at shader time `time`,
/// through the level defaults' post effects (AgX, bloom), as RGB8.
pub fn picture(
    r: &mut engine_render::Renderer<'_>,
    asset: &engine_core::scene::SceneAsset,
    camera: &CameraSetup,
    size: u32,
    background: [f32; 3],
    time: f32,
) -> Vec<u8> {
    r.set_post_fx(&engine_render::post_fx::PostFxSettings::level_default(
        false,
    ));
    let f = r
        .render(
            asset,
            asset.main_scene().unwrap(),
            camera,
            &engine_render::FrameSettings {
                width: size,
                height: size,
                background,
                read_hdr: false,
                time,
                ..Default::default()
            },
        )
        .unwrap();
    f.ldr.rgb()
}

/// [`assert_golden`] of a kind's picture, which is also the docs' picture: written to the
/// path in the environment variable `picture_var` when it is set.
pub fn assert_picture(name: &str, picture_var: &str, rgb: &[u8], size: u32) {
    if let Some(path) = std::env::var_os(picture_var) {
        save_png(std::path::Path::new(&path), rgb, size);
    }
    assert_golden(name, rgb, 0.01, size);
}

/// A pc-profile renderer of `asset`'s main scene with the default options.
pub fn renderer<'a>(
    ctx: &'a GpuContext,
    asset: &engine_core::scene::SceneAsset,
) -> engine_render::Renderer<'a> {
    engine_render::Renderer::new(
        ctx,
        &engine_render::profile::Pc,
        asset,
        asset.main_scene().unwrap(),
        Default::default(),
    )
    .unwrap()
}

/// The error a pc-profile renderer of `asset` is refused with (a panic if it is accepted).
pub fn refused(
    ctx: &GpuContext,
    asset: &engine_core::scene::SceneAsset,
) -> engine_render::vk::GpuError {
    match engine_render::Renderer::new(
        ctx,
        &engine_render::profile::Pc,
        asset,
        asset.main_scene().unwrap(),
        Default::default(),
    ) {
        Ok(_) => panic!("{} was accepted", asset.source),
        Err(e) => e,
    }
}

/// A `size`² frame of `asset`'s main scene at shader time `time` on a black background: its
/// linear HDR pixels and its statistics.
pub fn hdr_frame(
    r: &mut engine_render::Renderer<'_>,
    asset: &engine_core::scene::SceneAsset,
    camera: &CameraSetup,
    size: u32,
    time: f32,
) -> (Vec<[f32; 4]>, engine_render::FrameStats) {
    let settings = engine_render::FrameSettings {
        width: size,
        height: size,
        background: [0.0; 3],
        read_hdr: true,
        time,
        ..Default::default()
    };
    let f = r
        .render(asset, asset.main_scene().unwrap(), camera, &settings)
        .unwrap();
    (f.hdr.pixels, f.stats)
}
