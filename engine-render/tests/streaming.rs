//! Several scenes in one renderer, streamed in under a per-frame upload budget and unloaded:
//! the work of every frame stays within the budget (counted in bytes, not timed), the picture
//! once everything has arrived is byte-identical to the same scenes added at once, and removing
//! a scene returns the memory report to where it was and takes the scene out of the picture.
//! A streamed scene's pipelines are made by the background compiler: no frame of the render
//! thread creates one while scenes stream in, a shader that fails keeps only its scene out of
//! the picture, and a renderer dropped mid-compile leaves nothing behind.

use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, uv_sphere, SceneBuilder};
use engine_core::scene::{Image, Material, SceneAsset, TextureUse};
use engine_render::camera::CameraSetup;
use engine_render::profile::{Profile, RenderConfig};
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{prepare_scene, FrameSettings, Renderer, SceneId, WorldScene};

/// The pc configuration with a small upload budget, so that scenes take several frames.
struct Trickle;

const BUDGET: u64 = 64 * 1024;

impl Profile for Trickle {
    fn name(&self) -> &'static str {
        "trickle"
    }
    fn config(&self) -> RenderConfig {
        RenderConfig {
            upload_budget: BUDGET,
            ..RenderConfig::default()
        }
    }
}

fn context() -> GpuContext {
    GpuContext::new(&ContextOptions {
        validation: true,
        ..Default::default()
    })
    .unwrap()
}

/// Three scenes side by side: a textured ground, a grid of boxes, spheres.
fn scenes() -> Vec<SceneAsset> {
    let mut out = Vec::new();
    let mut b = SceneBuilder::new("ground");
    // Not uniform: a row copied to the wrong place shows (stripes by row and column).
    let (w, h) = (300u32, 200u32);
    let pixels = (0..h)
        .flat_map(|y| {
            (0..w).flat_map(move |x| {
                [
                    (x % 256) as u8,
                    (y * 5 % 256) as u8,
                    ((x + y) % 7 * 30) as u8,
                    255,
                ]
            })
        })
        .collect();
    let tex = b.texture(
        Image {
            source: "stripes".into(),
            width: w,
            height: h,
            pixels,
        },
        TextureUse::BaseColor,
    );
    let m = b.material(Material {
        base_color: Vec4::ONE,
        base_texture: Some(tex),
        ..Default::default()
    });
    let g = b.mesh(ground(12.0), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    out.push(b.build());
    let mut b = SceneBuilder::new("boxes");
    let m = b.material(Material {
        base_color: Vec4::new(0.2, 0.5, 0.9, 1.0),
        ..Default::default()
    });
    let c = b.mesh(cuboid(Vec3::splat(0.3)), Some(m));
    for i in 0..5 {
        for j in 0..5 {
            let p = Vec3::new(i as f32 - 2.0, 0.3, j as f32 - 2.0);
            b.node(Some(c), Mat4::from_translation(p));
        }
    }
    out.push(b.build());
    let mut b = SceneBuilder::new("spheres");
    let m = b.material(Material {
        base_color: Vec4::new(0.9, 0.8, 0.3, 1.0),
        metallic: 1.0,
        roughness: 0.3,
        ..Default::default()
    });
    let s = b.mesh(uv_sphere(0.5, 64, 32), Some(m));
    for k in 0..3 {
        let p = Vec3::new(k as f32 * 1.5 - 1.5, 1.5, -1.0);
        b.node(Some(s), Mat4::from_translation(p));
    }
    out.push(b.build());
    out
}

fn camera() -> CameraSetup {
    let eye = Vec3::new(0.0, 6.0, 8.0);
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::Y),
        proj: CameraSetup::vulkan_perspective(0.8, 1.5, 0.1, 100.0),
        position: eye,
    }
}

fn settings() -> FrameSettings {
    FrameSettings {
        width: 96,
        height: 64,
        ..Default::default()
    }
}

fn world_of<'a>(assets: &'a [SceneAsset], ids: &[SceneId]) -> Vec<WorldScene<'a>> {
    assets
        .iter()
        .zip(ids)
        .map(|(a, id)| WorldScene {
            id: *id,
            asset: a,
            scene: a.main_scene().unwrap(),
        })
        .collect()
}

#[test]
fn streamed_scenes_stay_in_budget_and_end_identical_to_synchronous_ones() {
    let assets = scenes();
    let ctx = context();
    let messages = ctx.validation_messages();

    // All three at once.
    let mut sync = Renderer::empty(&ctx, &Trickle, Default::default()).unwrap();
    let ids: Vec<SceneId> = assets
        .iter()
        .map(|a| sync.add_scene(a, a.main_scene().unwrap()).unwrap())
        .collect();
    let want = sync
        .render_world(&world_of(&assets, &ids), &camera(), &settings())
        .unwrap();
    assert_eq!(want.stats.scenes_drawn, 3);
    assert_eq!(want.stats.uploaded_bytes, 0, "nothing streamed");

    // Streamed: prepared without the GPU (as a worker thread would), then added.
    let mut streamed = Renderer::empty(&ctx, &Trickle, Default::default()).unwrap();
    let empty = streamed
        .render_world(&[], &camera(), &settings())
        .unwrap()
        .stats
        .memory;
    let mut total = 0;
    let ids: Vec<SceneId> = assets
        .iter()
        .map(|a| {
            let p = prepare_scene(
                a,
                a.main_scene().unwrap(),
                streamed.config(),
                streamed.kinds(),
            )
            .unwrap();
            total += p.upload_bytes();
            streamed.add_prepared(p, true).unwrap()
        })
        .collect();
    assert!(
        total > 4 * BUDGET,
        "the scenes need several frames: {total} bytes"
    );
    let mut frames = 0;
    let mut uploaded = 0;
    let mut drawn_before_all = false;
    loop {
        let f = streamed
            .render_world(&world_of(&assets, &ids), &camera(), &settings())
            .unwrap();
        frames += 1;
        // Activation compiles nothing on this thread: the scenes' pipelines come from the
        // background compiler (the old code made them here in the first frame drawing them).
        assert_eq!(f.stats.pipelines_created, 0, "frame {frames}");
        // The budget, plus at most one texture row (300 px) when a row does not fit.
        assert!(
            f.stats.uploaded_bytes <= BUDGET + 300 * 4,
            "frame {frames}: {} bytes",
            f.stats.uploaded_bytes
        );
        uploaded += f.stats.uploaded_bytes;
        if f.stats.scenes_drawn > 0 && f.stats.scenes_drawn < 3 {
            drawn_before_all = true;
        }
        if ids.iter().all(|id| streamed.is_ready(*id)) {
            assert_eq!(f.stats.scenes_drawn, 3);
            assert_eq!(f.stats.pipelines_compiling, 0);
            assert_eq!(
                f.stats.pipelines, want.stats.pipelines,
                "the same pipelines"
            );
            assert_eq!(
                f.ldr.pixels, want.ldr.pixels,
                "same bytes as the synchronous frame"
            );
            break;
        }
        assert!(frames < 1000, "streaming never finished");
    }
    assert_eq!(uploaded, total, "every byte once");
    assert!(frames as u64 >= total / (BUDGET + 1200));
    assert!(drawn_before_all, "scenes appear as they arrive");
    assert_eq!(streamed.pending_upload_bytes(), 0);

    // Unload the boxes: the picture is the other two scenes' (drawn by a renderer that never
    // had the boxes), and the memory returns once the last scene goes.
    assert!(streamed.remove_scene(ids[1]));
    assert!(!streamed.remove_scene(ids[1]), "removed once");
    let two = streamed
        .render_world(
            &[world_of(&assets, &ids)[0], world_of(&assets, &ids)[2]],
            &camera(),
            &settings(),
        )
        .unwrap();
    let mut other = Renderer::empty(&ctx, &Trickle, Default::default()).unwrap();
    let a = other
        .add_scene(&assets[0], assets[0].main_scene().unwrap())
        .unwrap();
    let c = other
        .add_scene(&assets[2], assets[2].main_scene().unwrap())
        .unwrap();
    let reference = other
        .render_world(
            &[
                WorldScene {
                    id: a,
                    asset: &assets[0],
                    scene: assets[0].main_scene().unwrap(),
                },
                WorldScene {
                    id: c,
                    asset: &assets[2],
                    scene: assets[2].main_scene().unwrap(),
                },
            ],
            &camera(),
            &settings(),
        )
        .unwrap();
    assert_eq!(two.ldr.pixels, reference.ldr.pixels);
    assert!(streamed.remove_scene(ids[0]));
    assert!(streamed.remove_scene(ids[2]));
    // A few frames for the staging ring to be freed once no frame in flight uses it.
    let mut last = None;
    for _ in 0..4 {
        last = Some(streamed.render_world(&[], &camera(), &settings()).unwrap());
    }
    assert_eq!(
        last.unwrap().stats.memory,
        empty,
        "back to the empty renderer's memory"
    );
    drop((sync, streamed, other));
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

/// Two scene files that both have the same mesh with the same material (as two exports of one
/// prop would): their objects are one instanced draw, and the picture equals the one scene
/// holding all of them. Removing the scene that owns the shared data leaves the other drawing
/// from its own.
#[test]
fn equal_objects_of_different_scenes_are_instanced_together() {
    let crates = |name: &str, xs: &[f32]| {
        let mut b = SceneBuilder::new(name);
        let m = b.material(Material {
            base_color: Vec4::new(0.7, 0.5, 0.3, 1.0),
            ..Default::default()
        });
        let c = b.mesh(cuboid(Vec3::splat(0.4)), Some(m));
        for x in xs {
            b.node(Some(c), Mat4::from_translation(Vec3::new(*x, 0.4, 0.0)));
        }
        b.build()
    };
    let (west, east) = (crates("west", &[-3.0, -1.5]), crates("east", &[1.5, 3.0]));
    let both = crates("both", &[-3.0, -1.5, 1.5, 3.0]);
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut r = Renderer::empty(&ctx, &Trickle, Default::default()).unwrap();
    let w = r.add_scene(&west, west.main_scene().unwrap()).unwrap();
    let e = r.add_scene(&east, east.main_scene().unwrap()).unwrap();
    fn world<'a>(ids: &[(SceneId, &'a SceneAsset)]) -> Vec<WorldScene<'a>> {
        ids.iter()
            .map(|(id, a)| WorldScene {
                id: *id,
                asset: a,
                scene: a.main_scene().unwrap(),
            })
            .collect()
    }
    let f = r
        .render_world(&world(&[(w, &west), (e, &east)]), &camera(), &settings())
        .unwrap();
    assert_eq!(
        (f.stats.draws, f.stats.instances),
        (1, 4),
        "one instanced draw"
    );
    let mut one = Renderer::empty(&ctx, &Trickle, Default::default()).unwrap();
    let b = one.add_scene(&both, both.main_scene().unwrap()).unwrap();
    let want = one
        .render_world(&world(&[(b, &both)]), &camera(), &settings())
        .unwrap();
    assert_eq!(f.ldr.pixels, want.ldr.pixels);
    // The west scene owns the shared data; without it the east crates draw from their own.
    r.remove_scene(w);
    let f = r
        .render_world(&world(&[(e, &east)]), &camera(), &settings())
        .unwrap();
    assert_eq!((f.stats.draws, f.stats.instances), (1, 2));
    let mut alone = Renderer::empty(&ctx, &Trickle, Default::default()).unwrap();
    let e2 = alone.add_scene(&east, east.main_scene().unwrap()).unwrap();
    let want = alone
        .render_world(&world(&[(e2, &east)]), &camera(), &settings())
        .unwrap();
    assert_eq!(f.ldr.pixels, want.ldr.pixels);
    // A different material is not merged.
    let mut red = crates("red", &[0.0]);
    red.materials[0].base_color = Vec4::new(1.0, 0.0, 0.0, 1.0);
    let rd = r.add_scene(&red, red.main_scene().unwrap()).unwrap();
    let f = r
        .render_world(&world(&[(e, &east), (rd, &red)]), &camera(), &settings())
        .unwrap();
    assert_eq!(f.stats.draws, 2);
    drop((r, one, alone));
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

/// A material kind whose shader does not compile (an f32 returned as a vec4).
struct Broken;

const BROKEN: engine_render::material::library::ShaderDesc =
    engine_render::material::library::ShaderDesc::plain(
        "tests/broken.wgsl",
        "@vertex fn vs_main() -> @builtin(position) vec4<f32> { return 1.0; }\n\
         @fragment fn fs_main() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }",
    );

impl engine_render::material::MaterialKind for Broken {
    fn name(&self) -> &'static str {
        "Broken"
    }
    fn shader(&self) -> engine_render::material::library::ShaderDesc {
        BROKEN
    }
}

fn broken_scene() -> SceneAsset {
    let mut b = SceneBuilder::new("broken");
    let m = b.material(Material {
        shader: Some("Broken".into()),
        ..Default::default()
    });
    let c = b.mesh(cuboid(Vec3::splat(0.5)), Some(m));
    b.node(Some(c), Mat4::from_translation(Vec3::new(0.0, 0.5, 2.0)));
    b.build()
}

fn broken_options() -> engine_render::RendererOptions {
    let mut materials = engine_render::MaterialRegistry::default();
    materials.register(std::sync::Arc::new(Broken));
    engine_render::RendererOptions {
        materials,
        ..Default::default()
    }
}

/// A streamed scene whose shader fails to compile is kept out of the picture with the
/// compiler's error (file and line), while the scene streamed beside it is drawn exactly as it
/// would be alone; the same scene added synchronously fails its first frame with that error.
#[test]
fn a_scene_whose_shader_fails_is_not_drawn_and_the_others_are() {
    let good = scenes().swap_remove(1);
    let bad = broken_scene();
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut r = Renderer::empty(&ctx, &Trickle, broken_options()).unwrap();
    let add = |r: &mut Renderer, a: &SceneAsset| {
        let p = prepare_scene(a, a.main_scene().unwrap(), r.config(), r.kinds()).unwrap();
        r.add_prepared(p, true).unwrap()
    };
    let (g, b) = (add(&mut r, &good), add(&mut r, &bad));
    let both = [
        WorldScene {
            id: g,
            asset: &good,
            scene: good.main_scene().unwrap(),
        },
        WorldScene {
            id: b,
            asset: &bad,
            scene: bad.main_scene().unwrap(),
        },
    ];
    let mut last = None;
    for _ in 0..1000 {
        let f = r.render_world(&both, &camera(), &settings()).unwrap();
        if r.is_ready(g) && f.stats.pipelines_compiling == 0 {
            last = Some(f);
            break;
        }
    }
    let f = last.expect("the good scene arrives");
    assert!(!r.is_ready(b));
    let err = r
        .scene_error(b)
        .expect("the broken scene says why")
        .to_string();
    assert!(err.starts_with("tests/broken.wgsl:1:"), "{err}");
    assert_eq!(r.scene_error(g), None);
    assert_eq!(f.stats.scenes_drawn, 1);
    let mut alone = Renderer::empty(&ctx, &Trickle, broken_options()).unwrap();
    let a = alone.add_scene(&good, good.main_scene().unwrap()).unwrap();
    let want = alone
        .render_world(&[WorldScene { id: a, ..both[0] }], &camera(), &settings())
        .unwrap();
    assert_eq!(f.ldr.pixels, want.ldr.pixels);
    // Synchronously the same scene fails its first frame, with the same error.
    let mut sync = Renderer::empty(&ctx, &Trickle, broken_options()).unwrap();
    let s = sync.add_scene(&bad, bad.main_scene().unwrap()).unwrap();
    let Err(e) = sync.render_world(&[WorldScene { id: s, ..both[1] }], &camera(), &settings())
    else {
        panic!("the synchronous path reports it");
    };
    assert_eq!(e.to_string(), err);
    drop((r, alone, sync));
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

/// A renderer dropped while the background compiler still works on its pipelines waits for
/// them and destroys them: the validation layer (which reports objects left alive when the
/// device goes) stays silent, and a renderer made afterwards on the same context works.
#[test]
fn a_renderer_dropped_mid_compile_leaves_nothing_alive() {
    let assets = scenes();
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut r = Renderer::empty(&ctx, &Trickle, Default::default()).unwrap();
    for a in &assets {
        let p = prepare_scene(a, a.main_scene().unwrap(), r.config(), r.kinds()).unwrap();
        r.add_prepared(p, true).unwrap();
    }
    assert!(r.pipelines_compiling() > 0);
    drop(r);
    let mut again = Renderer::empty(&ctx, &Trickle, Default::default()).unwrap();
    let id = again
        .add_scene(&assets[1], assets[1].main_scene().unwrap())
        .unwrap();
    let f = again
        .render_world(&world_of(&assets[1..2], &[id]), &camera(), &settings())
        .unwrap();
    assert_eq!(f.stats.scenes_drawn, 1);
    drop(again);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}
