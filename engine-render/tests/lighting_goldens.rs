//! Golden images of the lighting scenes (built here in code, 128×128 on lavapipe, pc
//! profile), compared with NVIDIA FLIP like `goldens.rs`: a sun with four cascades over a
//! field of boxes; a spot and a point light with shadows; nine shadowed point lights over the
//! grid (more units asked than the 16 there are). A failure writes `<name>-actual.png`,
//! `-expected.png` and `-difference.png` under `target/golden-failures/`; `UPDATE_GOLDENS=1`
//! rewrites the goldens (look at every image before committing one).
//!
//! Each threshold is half the score of the same scene drawn without its shadows (measured
//! 0.0595, 0.0641, 0.0132), so a frame that lost them (or drew them elsewhere) fails;
//! `losing_the_shadows_exceeds_each_threshold` checks that on every run. A correct render on
//! lavapipe scores 0.000.

mod common;
use std::path::PathBuf;

use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, uv_sphere, SceneBuilder};
use engine_core::scene::{Material, SceneAsset};
use engine_render::brdf::{AmbientSh, DirectionalLight};
use engine_render::camera::CameraSetup;
use engine_render::lighting::punctual::{Cone, PunctualLight, ShadowSettings};
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer};

const SIZE: u32 = 128;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn material(r: f32, g: f32, b: f32, roughness: f32) -> Material {
    Material {
        base_color: Vec4::new(r, g, b, 1.0),
        metallic: 0.0,
        roughness,
        ..Default::default()
    }
}

/// A 60 m ground with rows of boxes and a few spheres running away from the camera.
fn field() -> SceneAsset {
    let mut b = SceneBuilder::new("field");
    let g = b.material(material(0.6, 0.6, 0.6, 0.9));
    let red = b.material(material(0.8, 0.3, 0.2, 0.6));
    let blue = b.material(material(0.2, 0.4, 0.8, 0.4));
    let ground_mesh = b.mesh(ground(60.0), Some(g));
    b.node(Some(ground_mesh), Mat4::IDENTITY);
    let cube = b.mesh(cuboid(Vec3::new(0.4, 0.8, 0.4)), Some(red));
    let ball = b.mesh(uv_sphere(0.5, 24, 12), Some(blue));
    for k in 0..12 {
        let z = 2.0 - k as f32 * 3.5;
        for x in [-2.5f32, 2.5] {
            b.node(Some(cube), Mat4::from_translation(Vec3::new(x, 0.8, z)));
        }
        b.node(
            Some(ball),
            Mat4::from_translation(Vec3::new(0.0, 0.5, z - 1.7)),
        );
    }
    b.build()
}

fn look(eye: Vec3, at: Vec3) -> CameraSetup {
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, at, Vec3::Y),
        proj: CameraSetup::vulkan_perspective(0.9, 1.0, 0.1, 120.0),
        position: eye,
    }
}

fn point(position: Vec3, intensity: f32, range: f32) -> PunctualLight {
    PunctualLight {
        node: 0,
        position,
        direction: Vec3::ZERO,
        color: Vec3::new(1.0, 0.85, 0.7),
        intensity,
        range: Some(range),
        cone: None,
        shadows: ShadowSettings::default(),
        mask: None,
    }
}

/// The scenes: (name, threshold, scene, camera, lights set-up).
type Setup = fn(&mut Renderer<'_>);

fn scenes() -> Vec<(&'static str, f32, CameraSetup, Setup)> {
    vec![
        (
            "SunCascades",
            0.029,
            look(Vec3::new(1.0, 3.0, 6.0), Vec3::new(0.0, 0.0, -12.0)),
            |r| {
                r.lighting.sun = Some(DirectionalLight {
                    direction: Vec3::new(0.8, -0.55, 0.35).normalize(),
                    color: Vec3::new(1.0, 0.95, 0.9),
                    intensity: 2.5,
                });
                r.lighting.shadows[0] = ShadowSettings::default();
                r.lighting.ambient = AmbientSh::constant(Vec3::new(0.08, 0.09, 0.11));
            },
        ),
        (
            "SpotAndPoint",
            0.032,
            look(Vec3::new(0.0, 4.0, 6.0), Vec3::new(0.0, 0.0, -1.5)),
            |r| {
                r.lighting.sun = None;
                r.lighting.ambient = AmbientSh::constant(Vec3::splat(0.03));
                let spot_at = Vec3::new(-3.0, 3.0, 1.0);
                r.lights = vec![
                    PunctualLight {
                        direction: (Vec3::new(-1.5, 0.0, -2.0) - spot_at).normalize(),
                        cone: Some(Cone {
                            inner: 0.35,
                            outer: 0.6,
                        }),
                        ..point(spot_at, 40.0, 15.0)
                    },
                    point(Vec3::new(1.2, 1.8, -1.0), 12.0, 8.0),
                ];
            },
        ),
        (
            "NinePoints",
            0.0066,
            look(Vec3::new(0.0, 6.0, 6.0), Vec3::new(0.0, 0.0, -6.0)),
            |r| {
                r.lighting.sun = None;
                r.lighting.ambient = AmbientSh::constant(Vec3::splat(0.02));
                r.lights = (0..9)
                    .map(|k| {
                        let (x, z) = ((k % 3) as f32 * 4.0 - 4.0, (k / 3) as f32 * -5.0 + 1.0);
                        point(Vec3::new(x, 1.8, z), 6.0 + k as f32, 6.0)
                    })
                    .collect();
            },
        ),
    ]
}

fn render(ctx: &GpuContext, camera: &CameraSetup, setup: Setup, shadows: bool) -> Vec<u8> {
    let asset = field();
    let scene = asset.main_scene().unwrap();
    let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
    setup(&mut r);
    if !shadows {
        r.lighting.shadows = [ShadowSettings::none(); 4];
        for l in &mut r.lights {
            l.shadows = ShadowSettings::none();
        }
    }
    let settings = FrameSettings {
        width: SIZE,
        height: SIZE,
        read_hdr: false,
        ..Default::default()
    };
    let frame = r.render(&asset, scene, camera, &settings).unwrap();
    if shadows {
        assert!(
            frame.stats.shadowed_lights > 0,
            "the scene must cast shadows"
        );
    }
    frame.ldr.rgb()
}

fn mean_flip(a: &[u8], b: &[u8]) -> f32 {
    common::mean_flip(a, b, SIZE)
}

#[test]
fn lighting_scenes_match_their_goldens() {
    let ctx = GpuContext::new(&ContextOptions {
        validation: true,
        ..Default::default()
    })
    .unwrap();
    let messages = ctx.validation_messages();
    let failures_dir = root().join("../target/golden-failures");
    let mut failures = Vec::new();
    for (name, threshold, camera, setup) in scenes() {
        let actual = render(&ctx, &camera, setup, true);
        let golden = root().join(format!("tests/goldens/{name}.png"));
        failures.extend(common::check_golden(
            name,
            &golden,
            &actual,
            threshold,
            SIZE,
            &failures_dir,
        ));
    }
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn losing_the_shadows_exceeds_each_threshold() {
    let ctx = GpuContext::new(&ContextOptions::default()).unwrap();
    for (name, threshold, camera, setup) in scenes() {
        let with = render(&ctx, &camera, setup, true);
        let without = render(&ctx, &camera, setup, false);
        let score = mean_flip(&with, &without);
        println!("{name}: without shadows {score:.5} (threshold {threshold})");
        assert!(
            score >= 2.0 * threshold,
            "{name}: a frame without shadows scores {score}, the threshold {threshold} is not half of it"
        );
    }
}
