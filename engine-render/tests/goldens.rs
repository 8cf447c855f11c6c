//! Golden images of all sixteen Khronos sample models in test-assets (auto camera, default
//! light, 128x128 on lavapipe; animated, skinned and morphed models in their rest pose —
//! animation is not part of the renderer yet),
//! compared with NVIDIA FLIP. A failure writes `<name>-actual.png`, `-expected.png` and
//! `-difference.png` (FLIP's error map in magma) under `target/golden-failures/`.
//! `UPDATE_GOLDENS=1` rewrites the goldens; look at every image before committing one.

use std::path::PathBuf;

use engine_render::camera::CameraSetup;
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer, RendererOptions};

const SIZE: u32 = 128;

/// (model, mean FLIP error allowed). Thresholds leave room for driver rounding, not for a
/// wrong picture: a missing texture, a wrong light or an upside-down image scores > 0.1.
const MODELS: &[(&str, f32)] = &[
    ("Duck", 0.01),
    ("BoxTextured", 0.01),
    ("BoxVertexColors", 0.01),
    ("TextureCoordinateTest", 0.01),
    ("OrientationTest", 0.01),
    ("SimpleMeshes", 0.01),
    ("MultipleScenes", 0.01),
    ("Cameras", 0.01),
    ("Triangle", 0.01),
    ("TriangleWithoutIndices", 0.01),
    ("AnimatedTriangle", 0.01),
    ("BoxAnimated", 0.01),
    ("RiggedSimple", 0.01),
    ("SimpleMorph", 0.01),
    ("SimpleSkin", 0.01),
    ("SimpleSparseAccessor", 0.01),
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn render(ctx: &GpuContext, model: &str) -> Vec<u8> {
    let path = root().join(format!("../test-assets/gltf/{model}/{model}.gltf"));
    let asset = engine_core::gltf::load_file(&path).unwrap();
    let scene = asset.main_scene().unwrap();
    let camera = CameraSetup::auto(&scene.world_aabb(&asset), 1.0);
    let mut r = Renderer::new(
        ctx,
        &Pc,
        &asset,
        scene,
        RendererOptions {
            development: true,
            ..Default::default()
        },
    )
    .unwrap();
    let settings = FrameSettings {
        width: SIZE,
        height: SIZE,
        read_hdr: false,
        ..Default::default()
    };
    let frame = r.render(&asset, scene, &camera, &settings).unwrap();
    // RGB8 (alpha dropped).
    frame
        .ldr
        .pixels
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect()
}

fn save(path: &std::path::Path, rgb: &[u8]) {
    image::save_buffer_with_format(
        path,
        rgb,
        SIZE,
        SIZE,
        image::ColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .unwrap();
}

#[test]
fn sample_models_match_their_goldens() {
    let ctx = GpuContext::new(&ContextOptions {
        validation: true,
        device_name: None,
        ..Default::default()
    })
    .unwrap();
    let messages = ctx.validation_messages();
    let update = std::env::var_os("UPDATE_GOLDENS").is_some();
    let failures_dir = root().join("../target/golden-failures");
    let mut failures = Vec::new();
    for (model, threshold) in MODELS {
        let actual = render(&ctx, model);
        let golden = root().join(format!("tests/goldens/{model}.png"));
        if update {
            save(&golden, &actual);
            continue;
        }
        let expected = image::open(&golden)
            .unwrap_or_else(|e| panic!("{}: {e} (run with UPDATE_GOLDENS=1)", golden.display()))
            .to_rgb8();
        assert_eq!(expected.dimensions(), (SIZE, SIZE), "{model}");
        let error = nv_flip::flip(
            nv_flip::FlipImageRgb8::with_data(SIZE, SIZE, expected.as_raw()),
            nv_flip::FlipImageRgb8::with_data(SIZE, SIZE, &actual),
            nv_flip::DEFAULT_PIXELS_PER_DEGREE,
        );
        let mean = nv_flip::FlipPool::from_image(&error).mean();
        println!("{model}: mean FLIP {mean:.5} (allowed {threshold})");
        if mean > *threshold {
            std::fs::create_dir_all(&failures_dir).unwrap();
            save(&failures_dir.join(format!("{model}-actual.png")), &actual);
            save(
                &failures_dir.join(format!("{model}-expected.png")),
                expected.as_raw(),
            );
            let diff = error.apply_color_lut(&nv_flip::magma_lut()).to_vec();
            save(&failures_dir.join(format!("{model}-difference.png")), &diff);
            failures.push(format!("{model}: mean FLIP {mean} > {threshold}"));
        }
    }
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
    assert!(
        failures.is_empty(),
        "{failures:#?}\n(images in {})",
        failures_dir.display()
    );
}

#[test]
fn the_comparison_catches_a_wrong_picture() {
    // The golden against itself flipped upside down must fail every threshold above.
    let golden = root().join("tests/goldens/OrientationTest.png");
    let img = image::open(&golden).unwrap().to_rgb8();
    let flipped = image::imageops::flip_vertical(&img);
    let error = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(SIZE, SIZE, img.as_raw()),
        nv_flip::FlipImageRgb8::with_data(SIZE, SIZE, flipped.as_raw()),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let mean = nv_flip::FlipPool::from_image(&error).mean();
    assert!(mean > 0.05, "{mean}");
}
