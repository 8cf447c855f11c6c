//! Material kinds against Lit on the same mesh: `cargo bench -p engine-render --bench
//! materials`. A sphere filling most of a 640×360 frame (48 × 24 segments), drawn with each
//! kind in a renderer of its own under the default sun; GPU ms of the scene passes
//! (timestamps) as the median [min–max] of 15 frames after 3 warm-up frames, three
//! invocations alternating the kinds. Validation off; the device the loader picks (lavapipe
//! in CI). The error side is the kinds' tests against their CPU references:
//! tests/generator.rs (worst relative error under 2e-3), tests/emission_gradient.rs (under
//! 5e-3 of the band's peak) and tests/ice.rs (under 1e-2; Ice here
//! with the default parameters and a thickness of 0.1, its lights all in front: the
//! transmission is evaluated, whatever it adds).

use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{uv_sphere, SceneBuilder};
use engine_core::scene::{Material, SceneAsset};
use engine_render::camera::CameraSetup;
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer};

#[path = "common/mod.rs"]
mod common;
use common::spread;

fn sphere(shader: Option<&str>) -> SceneAsset {
    let mut b = SceneBuilder::new("kind bench");
    let m = b.material(Material {
        base_color: Vec4::new(0.7, 0.7, 0.7, 1.0),
        roughness: 0.5,
        shader: shader.map(str::to_string),
        thickness: 0.1,
        ..Default::default()
    });
    let g = b.mesh(uv_sphere(1.0, 48, 24), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    b.build()
}

fn main() {
    let ctx = GpuContext::new(&ContextOptions::default()).expect("a Vulkan device");
    println!("Device: {}\n", ctx.device_name);
    let eye = Vec3::new(0.0, 0.4, 2.4);
    let camera = CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::Y),
        proj: CameraSetup::vulkan_perspective(0.9, 640.0 / 360.0, 0.1, 20.0),
        position: eye,
    };
    let settings = FrameSettings {
        width: 640,
        height: 360,
        background: [0.0; 3],
        read_hdr: false,
        time: 1.0,
        ..Default::default()
    };
    let kinds = [
        ("Lit", None),
        ("Unlit", Some("Unlit")),
        ("GeneratorEnergy", Some("GeneratorEnergy")),
        ("Ice", Some("Ice")),
        ("EmissionGradient", Some("EmissionGradient")),
    ];
    println!("| kind | invocation | scene passes, GPU ms | × Lit |");
    println!("|---|---:|---:|---:|");
    for inv in 1..=3 {
        let mut lit = f64::NAN;
        for (name, shader) in kinds {
            let asset = sphere(shader);
            let scene = asset.main_scene().unwrap();
            let mut r = Renderer::new(&ctx, &Pc, &asset, scene, Default::default()).unwrap();
            let mut ms = Vec::new();
            for k in 0..18 {
                let f = r.render(&asset, scene, &camera, &settings).unwrap();
                if k >= 3 {
                    ms.push(f.stats.gpu_ms.unwrap_or(f64::NAN));
                }
            }
            let m = common::median(ms.clone());
            if name == "Lit" {
                lit = m;
            }
            println!("| {name} | {inv} | {} | {:.2} |", spread(&ms, 2), m / lit);
        }
    }
}
