//! Fog from the depth texture, speed against error: `cargo bench -p engine-render --bench
//! fog`. The design's §9 reference scene (54k triangles, ~450 objects) under the default sun
//! at 640×360 and 1280×720, pc and switch, with exponential fog plus height fog: GPU ms of the
//! `fog` pass (timestamps), median [min–max] of 15 frames after 3 warm-up frames, and the whole
//! frame with and without fog; three invocations. Validation off; the device the loader picks
//! (lavapipe here). The error side is tests/fog.rs (every ground pixel against the formula in
//! f64: worst relative error under 2e-3, measured 9.7e-4; with volumes, against a ray march:
//! under 3e-3, measured 2.2e-3). One row adds 8 exclude volumes (boxes and spheres): the cost of
//! the per-ray cuts and sort.

use engine_core::math::{Mat4, Quat, Vec3};
use engine_render::camera::CameraSetup;
use engine_render::post_fx::{
    FogMode, FogSettings, FogShape, FogVolume, FogVolumeMode, FogVolumes, HeightFog, PostFxSettings,
};
use engine_render::profile::{Pc, Profile, Switch};
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer};

#[path = "common/mod.rs"]
mod common;
use common::{reference_camera, reference_scene, spread};

fn main() {
    let ctx = GpuContext::new(&ContextOptions::default()).expect("a Vulkan device");
    println!("Device: {}\n", ctx.device_name);
    let asset = reference_scene();
    let scene = asset.main_scene().expect("a scene");
    let fog = FogSettings {
        color: [0.55, 0.6, 0.7],
        mode: Some(FogMode::Exponential),
        density: 0.03,
        height: Some(HeightFog {
            base: 0.0,
            falloff: 0.4,
            density: 0.05,
        }),
        ..FogSettings::OFF
    };
    println!("| profile, size | invocation | fog pass, GPU ms | frame with fog | frame without |");
    println!("|---|---:|---:|---:|---:|");
    for inv in 1..=3 {
        for (name, profile, size, volumes) in [
            ("pc 640x360", &Pc as &dyn Profile, (640u32, 360u32), 0),
            ("pc 640x360, 8 fog volumes", &Pc, (640, 360), 8),
            ("pc 1280x720", &Pc, (1280, 720), 0),
            ("switch 640x360", &Switch, (640, 360), 0),
            ("switch 1280x720", &Switch, (1280, 720), 0),
        ] {
            // Exclude boxes and spheres spread over the view (every ray meets several).
            let list: Vec<FogVolume> = (0..volumes)
                .map(|k| {
                    let at = Vec3::new(k as f32 * 3.0 - 10.0, 0.5, -(k as f32) * 2.0 - 2.0);
                    FogVolume {
                        world_to_local: Mat4::from_scale_rotation_translation(
                            Vec3::new(1.5, 1.0, 2.0),
                            Quat::from_rotation_y(k as f32 * 0.3),
                            at,
                        )
                        .inverse()
                        .to_cols_array(),
                        shape: if k % 2 == 0 {
                            FogShape::Box
                        } else {
                            FogShape::Sphere
                        },
                        mode: FogVolumeMode::Exclude,
                    }
                })
                .collect();
            let fog = FogSettings {
                volumes: FogVolumes::new(&list).expect("at most 8"),
                ..fog
            };
            let mut camera = reference_camera();
            camera.proj =
                CameraSetup::vulkan_perspective(0.8, size.0 as f32 / size.1 as f32, 0.1, 200.0);
            let settings = FrameSettings {
                width: size.0,
                height: size.1,
                read_hdr: false,
                ..Default::default()
            };
            let mut r =
                Renderer::new(&ctx, profile, &asset, scene, Default::default()).expect("renderer");
            let run = |r: &mut Renderer<'_>, on: bool| {
                r.set_post_fx(&PostFxSettings {
                    fog: if on { fog } else { FogSettings::OFF },
                    ..PostFxSettings::none()
                });
                let (mut pass, mut frame) = (Vec::new(), Vec::new());
                for k in 0..18 {
                    let f = r.render(&asset, scene, &camera, &settings).expect("frame");
                    if k >= 3 {
                        pass.push(
                            f.stats
                                .pass_gpu_ms
                                .iter()
                                .filter(|(p, _)| *p == "fog")
                                .map(|(_, ms)| ms)
                                .sum::<f64>(),
                        );
                        frame.push(f.stats.gpu_frame_ms.unwrap_or(f64::NAN));
                    }
                }
                (pass, frame)
            };
            let (pass, with) = run(&mut r, true);
            let (_, without) = run(&mut r, false);
            println!(
                "| {name} | {inv} | {} | {} | {} |",
                spread(&pass, 2),
                spread(&with, 1),
                spread(&without, 1)
            );
        }
    }
}
