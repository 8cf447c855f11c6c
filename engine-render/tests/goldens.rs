//! Golden images of all sixteen Khronos sample models in test-assets (auto camera, default
//! light, 128x128 on lavapipe; animated, skinned and morphed models in their rest pose —
//! animation is not part of the renderer yet),
//! compared with NVIDIA FLIP. A failure writes `<name>-actual.png`, `-expected.png` and
//! `-difference.png` (FLIP's error map in magma) under `target/golden-failures/`.
//! `UPDATE_GOLDENS=1` rewrites the goldens; look at every image before committing one.

mod common;
use std::path::PathBuf;

use engine_render::camera::CameraSetup;
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer, RendererOptions};

const SIZE: u32 = 128;

/// (model, mean FLIP error allowed). Each threshold is half the smallest score of three
/// wrong pictures measured on that model (lighting dimmed 5%, base-colour textures dropped,
/// the image flipped upside down; `perturbations_exceed_each_threshold` checks all three on
/// every run, docs/testing.md has the table), so each of those fails; a correct render on
/// lavapipe scores 0.000, and the margin is for other drivers' rounding.
const MODELS: &[(&str, f32)] = &[
    ("Duck", 0.018),
    ("BoxTextured", 0.021),
    ("BoxVertexColors", 0.016),
    ("TextureCoordinateTest", 0.007),
    ("OrientationTest", 0.016),
    ("SimpleMeshes", 0.006),
    ("MultipleScenes", 0.014),
    ("Cameras", 0.012),
    ("Triangle", 0.007),
    ("TriangleWithoutIndices", 0.007),
    ("AnimatedTriangle", 0.007),
    ("BoxAnimated", 0.0055),
    ("RiggedSimple", 0.006),
    ("SimpleMorph", 0.006),
    ("SimpleSkin", 0.011),
    ("SimpleSparseAccessor", 0.007),
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn render(ctx: &GpuContext, model: &str) -> Vec<u8> {
    render_with(ctx, model, |_| {}, |_| {})
}

/// `model` rendered after `edit_asset` changed the file and `edit` the renderer (its light).
fn render_with(
    ctx: &GpuContext,
    model: &str,
    edit_asset: impl FnOnce(&mut engine_core::scene::SceneAsset),
    edit: impl FnOnce(&mut Renderer<'_>),
) -> Vec<u8> {
    let path = root().join(format!("../test-assets/gltf/{model}/{model}.gltf"));
    let mut asset = engine_core::gltf::load_file(&path).unwrap();
    edit_asset(&mut asset);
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
    edit(&mut r);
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

fn mean_flip(a: &[u8], b: &[u8]) -> f32 {
    common::mean_flip(a, b, SIZE)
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
    let failures_dir = root().join("../target/golden-failures");
    let mut failures = Vec::new();
    for (model, threshold) in MODELS {
        let actual = render(&ctx, model);
        let golden = root().join(format!("tests/goldens/{model}.png"));
        failures.extend(common::check_golden(
            model,
            &golden,
            &actual,
            *threshold,
            SIZE,
            &failures_dir,
        ));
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
    // The golden against itself flipped upside down must fail every threshold above (it
    // scores 0.169 for this model; the smallest flip score of any model is BoxAnimated's
    // 0.011, see perturbations_exceed_each_threshold).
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

/// The three wrong pictures of each model, scored against its correct render: each must
/// exceed the model's threshold (a test of the golden test). Textures are dropped only on the
/// models that have some.
#[test]
fn perturbations_exceed_each_threshold() {
    let ctx = GpuContext::new(&ContextOptions::default()).unwrap();
    let mut report = Vec::new();
    for (model, threshold) in MODELS {
        let base = render(&ctx, model);
        let dim = render_with(
            &ctx,
            model,
            |_| {},
            |r| {
                if let Some(s) = r.lighting.sun.as_mut() {
                    s.intensity *= 0.95;
                }
                for c in r.lighting.ambient.coefficients.iter_mut() {
                    *c *= 0.95;
                }
            },
        );
        let mut scores = vec![("dimmed 5%", mean_flip(&base, &dim))];
        let path = root().join(format!("../test-assets/gltf/{model}/{model}.gltf"));
        let textured = engine_core::gltf::load_file(&path)
            .unwrap()
            .materials
            .iter()
            .any(|m| m.base_texture.is_some());
        if textured {
            let bare = render_with(
                &ctx,
                model,
                |a| a.materials.iter_mut().for_each(|m| m.base_texture = None),
                |_| {},
            );
            scores.push(("no texture", mean_flip(&base, &bare)));
        }
        let img = image::RgbImage::from_raw(SIZE, SIZE, base.clone()).unwrap();
        let flipped = image::imageops::flip_vertical(&img);
        scores.push(("flipped", mean_flip(&base, flipped.as_raw())));
        for (what, score) in scores {
            if score <= *threshold {
                report.push(format!("{model} {what}: {score:.5} <= {threshold}"));
            }
        }
    }
    assert!(
        report.is_empty(),
        "wrong pictures that would pass: {report:#?}"
    );
}
