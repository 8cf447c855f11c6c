//! Material kinds against Lit on the same mesh: `cargo bench -p engine-render --bench
//! materials`. A sphere filling most of a 640×360 frame (48 × 24 segments), drawn with each
//! kind in a renderer of its own under the default sun; GPU ms of the scene passes
//! (timestamps) as the median [min–max] of 15 frames after 3 warm-up frames, three
//! invocations alternating the kinds. Validation off; the device the loader picks (lavapipe
//! in CI). The error side is the kinds' tests against their CPU references:
//! tests/generator.rs (worst relative error under 2e-3), tests/emission_gradient.rs (under
//! 5e-3 of the band's peak) and tests/ice.rs (under 1e-2; Ice here
//! with the default parameters and a thickness of 0.1, its lights all in front: the
//! transmission is evaluated, whatever it adds), tests/triplanar.rs (under 2e-2 relative, measured
//! 6e-3). The textured rows (a 64×64 map: "+ base", "+ normal") compare the triplanar kinds
//! with Lit reading the same maps through UVs; the layered kinds have three or one 64×64
//! layers and (TriplanarEnvironment) vertex colours.

use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{uv_sphere, SceneBuilder};
use engine_core::scene::{Image, Material, SceneAsset, TextureUse};
use engine_render::camera::CameraSetup;
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer};

#[path = "common/mod.rs"]
mod common;
use common::spread;

/// What a row's material has: a base map, a normal map, extra layers.
#[derive(Clone, Copy)]
struct Maps {
    base: bool,
    normal: bool,
    layers: usize,
}

const PLAIN: Maps = Maps {
    base: false,
    normal: false,
    layers: 0,
};

fn checker(seed: u32) -> Image {
    let mut pixels = Vec::with_capacity(64 * 64 * 4);
    for y in 0..64u32 {
        for x in 0..64u32 {
            let on = ((x / 8 + y / 8 + seed) % 2) as u8;
            pixels.extend_from_slice(&[90 + 100 * on, 120 + (seed * 40) as u8, 170 - 60 * on, 255]);
        }
    }
    Image {
        source: "checker".into(),
        width: 64,
        height: 64,
        pixels,
    }
}

fn sphere(shader: Option<&str>, maps: Maps) -> SceneAsset {
    let mut b = SceneBuilder::new("kind bench");
    let mut m = Material {
        base_color: Vec4::new(0.7, 0.7, 0.7, 1.0),
        roughness: 0.5,
        shader: shader.map(str::to_string),
        thickness: 0.1,
        ..Default::default()
    };
    if maps.base {
        m.base_texture = Some(b.texture(checker(0), TextureUse::BaseColor));
    }
    if maps.normal {
        let bumps = Image {
            source: "bumps".into(),
            width: 64,
            height: 64,
            pixels: (0..64 * 64)
                .flat_map(|i| [128 + (i % 7) as u8 * 10, 128 + (i % 5) as u8 * 10, 230, 255])
                .collect(),
        };
        m.normal_texture = Some(b.texture(bumps, TextureUse::Normal));
    }
    for k in 0..maps.layers {
        m.layers[k] = Some(b.texture(checker(k as u32 + 1), TextureUse::BaseColor));
    }
    let id = b.material(m);
    // (uv_sphere has UVs and tangents; the triplanar kinds' vertex layout leaves them out.)
    let mut p = uv_sphere(1.0, 48, 24);
    if maps.layers == 3 {
        p.colors = Some(
            p.positions
                .iter()
                .map(|v| Vec4::new(v.x.max(0.0), v.y.max(0.0), v.z.max(0.0), 1.0))
                .collect(),
        );
    }
    let g = b.mesh(p, Some(id));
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
    let base = Maps {
        base: true,
        ..PLAIN
    };
    let normal = Maps {
        normal: true,
        ..base
    };
    let kinds = [
        ("Lit", None, PLAIN),
        ("Unlit", Some("Unlit"), PLAIN),
        ("GeneratorEnergy", Some("GeneratorEnergy"), PLAIN),
        ("Ice", Some("Ice"), PLAIN),
        ("EmissionGradient", Some("EmissionGradient"), PLAIN),
        ("Lit + base", None, base),
        ("Triplanar + base", Some("Triplanar"), base),
        ("Lit + base + normal", None, normal),
        (
            "TriplanarNormal + base + normal",
            Some("TriplanarNormal"),
            normal,
        ),
        (
            "TriplanarVegetation + base + 1 layer",
            Some("TriplanarVegetation"),
            Maps { layers: 1, ..base },
        ),
        (
            "TriplanarEnvironment + base + 3 layers",
            Some("TriplanarEnvironment"),
            Maps { layers: 3, ..base },
        ),
    ];
    println!("| kind | invocation | scene passes, GPU ms | × Lit |");
    println!("|---|---:|---:|---:|");
    for inv in 1..=3 {
        let mut lit = f64::NAN;
        for (name, shader, maps) in kinds {
            let asset = sphere(shader, maps);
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
