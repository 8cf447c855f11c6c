//! The camera renderer on lavapipe with validation, on scenes built in code so that every
//! expected value is known independently: BRDF pixels against the CPU reference, blending
//! order, magenta for unsupported materials, instancing, culling faces, the sky, material
//! writes and determinism.

use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, uv_sphere, SceneBuilder};
use engine_core::scene::{AlphaMode, Material, SceneAsset};
use engine_render::brdf::{shade, AmbientSh, DirectionalLight, Surface};
use engine_render::camera::CameraSetup;
use engine_render::material::library::builtin::{FINAL, LIT, UNLIT};
use engine_render::material::variant::{Keyword, Keywords};
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{
    FrameSettings, MaterialEditError, Renderer, RendererOptions, Sky, SkyGradient,
};

fn context() -> GpuContext {
    GpuContext::new(&ContextOptions {
        validation: true,
        device_name: None,
        ..Default::default()
    })
    .unwrap()
}

fn look(eye: Vec3, target: Vec3, up: Vec3, fov: f32, aspect: f32) -> CameraSetup {
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, target, up),
        proj: CameraSetup::vulkan_perspective(fov, aspect, 0.1, 100.0),
        position: eye,
    }
}

fn settings(w: u32, h: u32) -> FrameSettings {
    FrameSettings {
        width: w,
        height: h,
        background: [0.0, 0.0, 0.0],
        ..Default::default()
    }
}

fn unlit(colour: Vec4) -> Material {
    Material {
        base_color: colour,
        unlit: true,
        alpha_mode: if colour.w < 1.0 {
            AlphaMode::Blend
        } else {
            AlphaMode::Opaque
        },
        ..Default::default()
    }
}

fn dev() -> RendererOptions {
    RendererOptions {
        development: true,
        ..Default::default()
    }
}

/// The world point at normalised device coordinates (x, y, z) through `inv`, the inverse
/// view-projection.
fn unproject(inv: Mat4, x: f32, y: f32, z: f32) -> Vec3 {
    let p = inv * Vec4::new(x, y, z, 1.0);
    p.truncate() / p.w
}

/// The eye ray through the centre of pixel (x, y) of a `w` × `h` image: a point on the near
/// plane and the unit direction.
fn pixel_ray(inv: Mat4, x: u32, y: u32, w: u32, h: u32) -> (Vec3, Vec3) {
    let nx = (x as f32 + 0.5) / w as f32 * 2.0 - 1.0;
    let ny = (y as f32 + 0.5) / h as f32 * 2.0 - 1.0;
    let near = unproject(inv, nx, ny, 0.0);
    (near, (unproject(inv, nx, ny, 1.0) - near).normalize())
}

fn close(a: [f32; 4], b: [f32; 3], tol: f32) -> bool {
    (0..3).all(|c| (a[c] - b[c]).abs() <= tol)
}

#[test]
fn sphere_pixels_match_the_cpu_brdf() {
    let mut b = SceneBuilder::new("sphere");
    let mat = Material {
        base_color: Vec4::new(0.8, 0.3, 0.2, 1.0),
        metallic: 0.3,
        roughness: 0.4,
        ..Default::default()
    };
    let m = b.material(mat.clone());
    let mesh = b.mesh(uv_sphere(1.0, 192, 96), Some(m));
    b.node(Some(mesh), Mat4::IDENTITY);
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    let (w, h) = (96, 96);
    let camera = look(Vec3::new(0.0, 0.0, 3.5), Vec3::ZERO, Vec3::Y, 0.8, 1.0);
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
    let frame = r.render(&asset, scene, &camera, &settings(w, h)).unwrap();
    let inv = (camera.proj * camera.view).inverse();
    let sun = DirectionalLight::default_sun();
    let ambient = AmbientSh::constant(Vec3::splat(0.1));
    let (mut max_err, mut compared) = (0.0f32, 0);
    for y in 0..h {
        for x in 0..w {
            let (o, d) = pixel_ray(inv, x, y, w, h);
            // Ray against the unit sphere.
            let bq = o.dot(d);
            let disc = bq * bq - (o.length_squared() - 1.0);
            let px = frame.hdr.texel(x, y);
            if disc <= 0.0 {
                continue;
            }
            let hit = o + d * (-bq - disc.sqrt());
            let n = hit.normalize();
            // Away from the silhouette, where the tessellated sphere and the exact one agree.
            if n.dot(-d) < 0.3 {
                continue;
            }
            let s = Surface {
                normal: n,
                view: -d,
                color: mat.base_color.truncate(),
                metallic: mat.metallic,
                smoothness: 1.0 - mat.roughness,
                occlusion: 1.0,
                fresnel_strength: 1.0,
            };
            let want = shade(&s, &sun, &ambient, Vec3::ZERO);
            for c in 0..3 {
                // Relative to the value, plus RGBA16F's half-precision step.
                let err = (px[c] - want[c]).abs() / want[c].max(0.05);
                max_err = max_err.max(err);
            }
            compared += 1;
        }
    }
    assert!(compared > 3000, "{compared} pixels compared");
    // Measured: 0.6% (tessellation of 192x96 and half floats); a wrong term (no specular, no
    // 1/pi, wrong roughness mapping) is tens of percent.
    assert!(max_err < 0.02, "max relative error {max_err}");
    println!("BRDF sphere: {compared} pixels, max relative error {max_err:.4}");
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

/// A red opaque wall at z=0, a 50% green pane at z=0.5 and a 50% blue pane at z=1.
fn panes(reverse_list: bool) -> SceneAsset {
    let mut b = SceneBuilder::new("panes");
    let red = b.material(unlit(Vec4::new(1.0, 0.0, 0.0, 1.0)));
    let green = b.material(unlit(Vec4::new(0.0, 1.0, 0.0, 0.5)));
    let blue = b.material(unlit(Vec4::new(0.0, 0.0, 1.0, 0.5)));
    let slab = |b: &mut SceneBuilder, m| b.mesh(cuboid(Vec3::new(1.0, 1.0, 0.01)), Some(m));
    let (r, g, bl) = (slab(&mut b, red), slab(&mut b, green), slab(&mut b, blue));
    let mut nodes = vec![(r, 0.0), (g, 0.5), (bl, 1.0)];
    if reverse_list {
        nodes.reverse();
    }
    for (mesh, z) in nodes {
        b.node(Some(mesh), Mat4::from_translation(Vec3::new(0.0, 0.0, z)));
    }
    b.build()
}

#[test]
fn transparent_draws_blend_back_to_front_whatever_the_scene_order() {
    let ctx = context();
    let messages = ctx.validation_messages();
    let camera = look(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y, 0.8, 1.0);
    for reverse in [false, true] {
        let asset = panes(reverse);
        let scene = asset.main_scene().unwrap();
        let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
        let f = r.render(&asset, scene, &camera, &settings(32, 32)).unwrap();
        // red, then green over it (0.5, 0.5, 0), then blue over that (0.25, 0.25, 0.5).
        // The wrong order (blue first) would give (0.25, 0.5, 0.25).
        let c = f.hdr.texel(16, 16);
        assert!(
            close(c, [0.25, 0.25, 0.5], 2e-3),
            "reverse={reverse}: {c:?}"
        );
        assert_eq!(f.stats.passes, vec!["opaque", "transparent", "final"]);
        assert_eq!((f.stats.draws, f.stats.instances), (3, 3));
    }
    // A scene without transparency records no transparent pass and creates no blending
    // pipeline.
    let mut b = SceneBuilder::new("opaque");
    let red = b.material(unlit(Vec4::new(1.0, 0.0, 0.0, 1.0)));
    let mesh = b.mesh(cuboid(Vec3::ONE), Some(red));
    b.node(Some(mesh), Mat4::IDENTITY);
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
    let f = r.render(&asset, scene, &camera, &settings(32, 32)).unwrap();
    assert_eq!(f.stats.passes, vec!["opaque", "final"]);
    assert_eq!(f.stats.pipelines, 2, "unlit opaque + final");
    assert_eq!(
        r.variants(),
        vec![(FINAL.file, Keywords::NONE), (UNLIT.file, Keywords::NONE)]
    );
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

/// A cube whose material asks for a shader no kind has.
fn unknown_kind_scene() -> SceneAsset {
    let mut b = SceneBuilder::new("unknown");
    let ice = b.material(Material {
        shader: Some("NoSuchShader".into()),
        ..Default::default()
    });
    let mesh = b.mesh(cuboid(Vec3::ONE), Some(ice));
    b.node(Some(mesh), Mat4::IDENTITY);
    b.build()
}

#[test]
fn unsupported_materials_are_magenta_in_development_and_skipped_in_release() {
    let ctx = context();
    let messages = ctx.validation_messages();
    let asset = unknown_kind_scene();
    let scene = asset.main_scene().unwrap();
    let camera = look(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 0.8, 1.0);
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
    let f = r.render(&asset, scene, &camera, &settings(32, 32)).unwrap();
    assert!(close(f.hdr.texel(16, 16), [1.0, 0.0, 1.0], 1e-3));
    assert_eq!(f.ldr.pixel(16, 16), [255, 0, 255, 255]);
    assert_eq!(f.stats.unsupported, 1);
    assert_eq!(f.stats.passes, vec!["opaque", "unsupported", "final"]);
    drop(r);
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, RendererOptions::default()).unwrap();
    let f = r.render(&asset, scene, &camera, &settings(32, 32)).unwrap();
    assert!(close(f.hdr.texel(16, 16), [0.0, 0.0, 0.0], 1e-6));
    assert_eq!((f.stats.unsupported, f.stats.draws), (1, 0));
    assert_eq!(f.stats.passes, vec!["opaque", "final"]);
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn identical_mesh_and_material_draws_are_instanced() {
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut b = SceneBuilder::new("grid");
    let grey = b.material(Material {
        metallic: 0.0,
        ..Default::default()
    });
    let red = b.material(Material {
        base_color: Vec4::new(1.0, 0.0, 0.0, 1.0),
        metallic: 0.0,
        ..Default::default()
    });
    let cube = b.mesh(cuboid(Vec3::splat(0.3)), Some(grey));
    let red_cube = b.mesh(cuboid(Vec3::splat(0.3)), Some(red));
    for i in 0..10 {
        for j in 0..10 {
            let mesh = if i == 0 && j < 5 { red_cube } else { cube };
            let p = Vec3::new(i as f32 - 4.5, j as f32 - 4.5, 0.0);
            b.node(Some(mesh), Mat4::from_translation(p));
        }
    }
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    let camera = look(Vec3::new(0.0, 0.0, 14.0), Vec3::ZERO, Vec3::Y, 0.8, 1.0);
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
    let f = r.render(&asset, scene, &camera, &settings(64, 64)).unwrap();
    // 95 grey cubes in one instanced draw, 5 red ones in another.
    assert_eq!((f.stats.draws, f.stats.instances), (2, 100));
    assert_eq!(f.stats.triangles, 1200);
    // Every cube is where its node says: the pixel at each projected centre is lit (not
    // background), red for the red ones.
    let vp = camera.proj * camera.view;
    for node in &scene.nodes {
        let c = vp * node.world.w_axis;
        let (x, y) = (
            ((c.x / c.w + 1.0) * 32.0) as u32,
            ((c.y / c.w + 1.0) * 32.0) as u32,
        );
        let px = f.hdr.texel(x, y);
        let is_red = node.mesh == Some(red_cube);
        assert!(px[0] > 0.05, "cube at {:?}: {px:?}", node.world.w_axis);
        if is_red {
            assert!(px[1] < 0.02 && px[2] < 0.02, "{px:?}");
        } else {
            assert!((px[0] - px[1]).abs() < 1e-3, "{px:?}");
        }
    }
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn back_faces_are_culled_unless_double_sided_and_mirrors_keep_their_fronts() {
    let ctx = context();
    let messages = ctx.validation_messages();
    let white = |double_sided| Material {
        base_color: Vec4::ONE,
        unlit: true,
        double_sided,
        ..Default::default()
    };
    let above = look(Vec3::new(0.0, 3.0, 0.01), Vec3::ZERO, Vec3::Y, 0.8, 1.0);
    let below = look(Vec3::new(0.0, -3.0, 0.01), Vec3::ZERO, Vec3::Y, 0.8, 1.0);
    for (double_sided, mirrored) in [(false, false), (true, false), (false, true)] {
        let mut b = SceneBuilder::new("ground");
        let m = b.material(white(double_sided));
        let mesh = b.mesh(ground(2.0), Some(m));
        let world = if mirrored {
            Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0))
        } else {
            Mat4::IDENTITY
        };
        b.node(Some(mesh), world);
        let asset = b.build();
        let scene = asset.main_scene().unwrap();
        let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
        let top = r.render(&asset, scene, &above, &settings(16, 16)).unwrap();
        let bottom = r.render(&asset, scene, &below, &settings(16, 16)).unwrap();
        let case = format!("double_sided={double_sided} mirrored={mirrored}");
        assert!(close(top.hdr.texel(8, 8), [1.0; 3], 1e-3), "{case}: front");
        let back = bottom.hdr.texel(8, 8);
        if double_sided {
            assert!(close(back, [1.0; 3], 1e-3), "{case}: back {back:?}");
        } else {
            assert!(close(back, [0.0; 3], 1e-6), "{case}: back {back:?}");
        }
    }
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn the_sky_fills_only_what_the_opaque_pass_left() {
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut b = SceneBuilder::new("sky");
    let m = b.material(unlit(Vec4::new(1.0, 0.0, 0.0, 1.0)));
    let mesh = b.mesh(cuboid(Vec3::splat(0.2)), Some(m));
    b.node(Some(mesh), Mat4::IDENTITY);
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    let camera = look(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, Vec3::Y, 1.2, 1.0);
    let sky = SkyGradient {
        zenith: [0.0, 0.0, 1.0],
        horizon: [1.0, 1.0, 1.0],
        ground: [0.0, 1.0, 0.0],
    };
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
    let plain = r.render(&asset, scene, &camera, &settings(33, 33)).unwrap();
    assert_eq!(plain.stats.pipelines, 2, "no sky pipeline without a sky");
    let f = r
        .render(
            &asset,
            scene,
            &camera,
            &FrameSettings {
                sky: Some(Sky::Gradient(sky)),
                ..settings(33, 33)
            },
        )
        .unwrap();
    assert_eq!(f.stats.passes, vec!["opaque", "sky", "final"]);
    assert_eq!(f.stats.pipelines, 3);
    // The cube stays red; the sky behind is white at the horizon (the centre row, looking
    // along -Z) and mixes towards blue above and green below by sin(elevation).
    assert!(close(f.hdr.texel(16, 16), [1.0, 0.0, 0.0], 1e-3));
    assert!(close(f.hdr.texel(0, 16), [1.0, 1.0, 1.0], 0.05));
    let inv = (camera.proj * camera.view).inverse();
    for (x, y) in [(16u32, 0u32), (16, 32), (3, 5)] {
        let (_, d) = pixel_ray(inv, x, y, 33, 33);
        let e = d.y;
        let want = if e >= 0.0 {
            Vec3::ONE.lerp(Vec3::Z, e)
        } else {
            Vec3::ONE.lerp(Vec3::Y, -e)
        };
        let got = f.hdr.texel(x, y);
        assert!(
            close(got, want.to_array(), 4e-3),
            "({x},{y}): {got:?} vs {want}"
        );
    }
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn frames_repeat_exactly_and_materials_are_written_only_when_they_change() {
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut b = SceneBuilder::new("edit");
    let mat = Material {
        base_color: Vec4::new(0.2, 0.6, 0.9, 1.0),
        metallic: 0.0,
        roughness: 0.5,
        ..Default::default()
    };
    let m = b.material(mat.clone());
    let mesh = b.mesh(uv_sphere(1.0, 32, 16), Some(m));
    b.node(Some(mesh), Mat4::IDENTITY);
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    let camera = look(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y, 0.8, 1.0);
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
    let s = settings(48, 48);
    let f1 = r.render(&asset, scene, &camera, &s).unwrap();
    let f2 = r.render(&asset, scene, &camera, &s).unwrap();
    let f3 = r.render(&asset, scene, &camera, &s).unwrap();
    assert_eq!(f1.ldr.pixels, f2.ldr.pixels);
    assert_eq!(
        f1.ldr.pixels, f3.ldr.pixels,
        "both frame slots give the same bytes"
    );
    assert_eq!(f1.hdr.pixels, f2.hdr.pixels);
    // The one material the scene draws written at creation, nothing after.
    assert_eq!(
        f1.stats.material_bytes_written,
        std::mem::size_of::<engine_render::material::MaterialData>() as u64
    );
    assert_eq!(f2.stats.material_bytes_written, 0);
    assert_eq!(
        f2.stats.variants, f1.stats.variants,
        "nothing compiled again"
    );
    // An edit writes that material once; the picture follows it.
    let edited = Material {
        base_color: Vec4::new(0.9, 0.1, 0.1, 1.0),
        ..mat.clone()
    };
    r.update_material(0, &edited).unwrap();
    let f4 = r.render(&asset, scene, &camera, &s).unwrap();
    assert_eq!(
        f4.stats.material_bytes_written,
        std::mem::size_of::<engine_render::material::MaterialData>() as u64
    );
    let (before, after) = (f1.hdr.texel(24, 24), f4.hdr.texel(24, 24));
    assert!(
        after[0] > before[0] * 2.0 && after[2] < before[2] * 0.5,
        "{before:?} {after:?}"
    );
    // Edits that would need another variant are refused, and nothing is written.
    let unlit = Material {
        unlit: true,
        ..mat.clone()
    };
    assert_eq!(
        r.update_material(0, &unlit),
        Err(MaterialEditError::ChangesVariant(0))
    );
    assert_eq!(
        r.update_material(9, &mat),
        Err(MaterialEditError::NoSuchMaterial(9))
    );
    assert_eq!(
        MaterialEditError::NoSuchMaterial(9).to_string(),
        "there is no material 9"
    );
    assert_eq!(
        MaterialEditError::ChangesVariant(0).to_string(),
        "material 0: textures, alpha mode, shader, unlit and emission on/off choose the shader variant and vertex layout; change them by rebuilding the renderer"
    );
    let f5 = r.render(&asset, scene, &camera, &s).unwrap();
    assert_eq!(f5.stats.material_bytes_written, 0);
    assert_eq!(f5.ldr.pixels, f4.ldr.pixels);
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn only_the_variants_a_scene_draws_are_compiled() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../test-assets/gltf/BoxTextured/BoxTextured.gltf"
    );
    let asset = engine_core::gltf::load_file(path).unwrap();
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    let camera = CameraSetup::auto(&scene.world_aabb(&asset), 1.0);
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
    assert!(r.variants().is_empty(), "nothing compiled before a frame");
    r.render(&asset, scene, &camera, &settings(16, 16)).unwrap();
    assert_eq!(
        r.variants(),
        vec![
            (LIT.file, Keywords::NONE.with(Keyword::BaseMap)),
            (FINAL.file, Keywords::NONE)
        ]
    );
    // The pipeline cache has data to save for the next run, and a renderer seeded with it
    // (or with garbage) draws the same pixels as the clean one.
    let data = r.pipeline_cache_data().unwrap();
    assert!(!data.is_empty());
    let clean = r.render(&asset, scene, &camera, &settings(16, 16)).unwrap();
    assert!(
        clean
            .ldr
            .pixels
            .chunks_exact(4)
            .any(|p| p[..3] != [0, 0, 0]),
        "the box is drawn"
    );
    drop(r);
    for seed in [data, vec![7u8; 100]] {
        let mut r = Renderer::new(
            &ctx,
            &Pc,
            &asset,
            scene,
            RendererOptions {
                development: true,
                pipeline_cache: seed,
                ..Default::default()
            },
        )
        .unwrap();
        let f = r.render(&asset, scene, &camera, &settings(16, 16)).unwrap();
        assert_eq!(f.ldr.pixels, clean.ldr.pixels);
    }
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn gizmo_hooks_draw_before_fx_depth_tested_and_after_fx_on_top() {
    use engine_render::GizmoLine;
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut b = SceneBuilder::new("gizmos");
    let red = b.material(unlit(Vec4::new(1.0, 0.0, 0.0, 1.0)));
    let mesh = b.mesh(cuboid(Vec3::splat(0.5)), Some(red));
    b.node(Some(mesh), Mat4::IDENTITY);
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    let camera = look(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y, 0.8, 1.0);
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
    let s = FrameSettings {
        exposure: 0.5,
        ..settings(33, 33)
    };
    let plain = r.render(&asset, scene, &camera, &s).unwrap();
    assert_eq!(
        plain.stats.passes,
        vec!["opaque", "final"],
        "no gizmos, no passes"
    );
    // A white line through the cube's centre (hidden by its front face) before FX, a green
    // one across the view after FX.
    r.gizmos.before_fx.push(GizmoLine {
        a: Vec3::new(-3.0, 0.0, 0.0),
        b: Vec3::new(3.0, 0.0, 0.0),
        color: [1.0, 1.0, 1.0, 1.0],
    });
    let y = 0.25f32;
    r.gizmos.after_fx.push(GizmoLine {
        a: Vec3::new(-3.0, y, 0.5),
        b: Vec3::new(3.0, y, 0.5),
        color: [0.0, 1.0, 0.0, 1.0],
    });
    let f = r.render(&asset, scene, &camera, &s).unwrap();
    assert_eq!(
        f.stats.passes,
        vec!["opaque", "gizmos before fx", "final", "gizmos after fx"]
    );
    let ldr = |x: u32, y: u32| f.ldr.pixel(x, y);
    // Within one 8-bit step (sRGB(0.5) = 187.5).
    let near = |p: [u8; 4], want: [u8; 3]| (0..3).all(|c| p[c].abs_diff(want[c]) <= 1);
    let rows = |x: u32, y0: u32| (y0.saturating_sub(1)..=y0 + 1).map(move |y| (x, y));
    let vp = camera.proj * camera.view;
    let row_of = |p: Vec3| {
        let c = vp * p.extend(1.0);
        ((c.y / c.w + 1.0) * 0.5 * 33.0) as u32
    };
    let centre_row = row_of(Vec3::ZERO);
    // Left of the cube: the before-FX line, white x exposure 0.5 -> sRGB 188.
    assert!(
        rows(3, centre_row).any(|(x, y)| near(ldr(x, y), [188, 188, 188])),
        "{:?}",
        rows(3, centre_row)
            .map(|(x, y)| ldr(x, y))
            .collect::<Vec<_>>()
    );
    // At the centre the cube's front face hides it: red x 0.5.
    assert!(rows(16, centre_row).all(|(x, y)| near(ldr(x, y), [188, 0, 0])));
    // The after-FX line is on top of the cube and unaffected by the exposure.
    let green_row = row_of(Vec3::new(0.0, y, 0.5));
    assert!(rows(16, green_row).any(|(x, y)| ldr(x, y)[..3] == [0, 255, 0]));
    assert!(rows(2, green_row).any(|(x, y)| ldr(x, y)[..3] == [0, 255, 0]));
    r.gizmos = Default::default();
    let again = r.render(&asset, scene, &camera, &s).unwrap();
    assert_eq!(
        again.ldr.pixels, plain.ldr.pixels,
        "cleared gizmos leave nothing"
    );
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn the_equirectangular_sky_samples_the_panorama_by_view_direction() {
    use engine_core::image::HdrImage;
    let ctx = context();
    let messages = ctx.validation_messages();
    let asset = SceneBuilder::new("empty").build();
    let scene = asset.main_scene().unwrap();
    // A panorama whose texel centres hold (u, v, 2): bilinear filtering of a linear ramp is
    // exact away from the u = 0/1 seam, so every pixel's colour is its direction's (u, v).
    let (pw, ph) = (256u32, 128u32);
    let panorama = HdrImage {
        width: pw,
        height: ph,
        pixels: (0..ph)
            .flat_map(|y| {
                (0..pw).map(move |x| {
                    [
                        (x as f32 + 0.5) / pw as f32,
                        (y as f32 + 0.5) / ph as f32,
                        2.0,
                        1.0,
                    ]
                })
            })
            .collect(),
    };
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
    let s = FrameSettings {
        sky: Some(Sky::Equirect),
        ..settings(32, 32)
    };
    // Without a panorama: a typed error, not a crash.
    let ahead = look(Vec3::ZERO, -Vec3::Z, Vec3::Y, 1.0, 1.0);
    assert!(matches!(
        r.render(&asset, scene, &ahead, &s),
        Err(engine_render::vk::GpuError::Unsupported(_))
    ));
    r.set_sky_texture(&panorama).unwrap();
    for (yaw, pitch) in [(0.3f32, 0.2f32), (-1.2, -0.4), (2.0, 0.9)] {
        let dir = Vec3::new(
            yaw.sin() * pitch.cos(),
            pitch.sin(),
            -yaw.cos() * pitch.cos(),
        );
        let camera = look(Vec3::ZERO, dir, Vec3::Y, 1.0, 1.0);
        let f = r.render(&asset, scene, &camera, &s).unwrap();
        assert_eq!(f.stats.passes, vec!["opaque", "sky", "final"]);
        let inv = (camera.proj * camera.view).inverse();
        let mut worst = 0.0f32;
        for y in (0..32).step_by(3) {
            for x in (0..32).step_by(3) {
                let (_, d) = pixel_ray(inv, x, y, 32, 32);
                let u = 0.5 + d.x.atan2(-d.z) / std::f32::consts::TAU;
                let v = d.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
                if !(0.01..0.99).contains(&u) || !(0.01..0.99).contains(&v) {
                    continue;
                }
                let px = f.hdr.texel(x, y);
                worst = worst.max((px[0] - u).abs()).max((px[1] - v).abs());
                assert!((px[2] - 2.0).abs() < 2e-3, "{px:?}");
            }
        }
        // Half floats (1/2048 at 1) plus per-pixel direction interpolation.
        assert!(worst < 4e-3, "yaw {yaw} pitch {pitch}: worst {worst}");
    }
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

/// A ground quad under a camera looking straight down, with the material `m` built by `f`.
fn ground_scene(f: impl FnOnce(&mut SceneBuilder) -> Material) -> SceneAsset {
    let mut b = SceneBuilder::new("maps");
    let m = f(&mut b);
    let m = b.material(m);
    let mesh = b.mesh(ground(4.0), Some(m));
    b.node(Some(mesh), Mat4::IDENTITY);
    b.build()
}

fn overhead() -> CameraSetup {
    // Up vector -Z so that the image's up is the ground's -Z.
    look(Vec3::new(0.0, 3.0, 0.0), Vec3::ZERO, -Vec3::Z, 0.6, 1.0)
}

fn test_lighting() -> engine_render::Lighting {
    engine_render::Lighting {
        sun: Some(DirectionalLight {
            direction: Vec3::new(-0.4, -1.0, -0.2).normalize(),
            color: Vec3::new(1.0, 0.95, 0.9),
            intensity: 2.5,
        }),
        more_suns: [None; engine_render::lighting::MAX_DIRECTIONAL - 1],
        shadows: [engine_render::lighting::punctual::ShadowSettings::none();
            engine_render::lighting::MAX_DIRECTIONAL],
        ambient: AmbientSh::constant(Vec3::new(0.2, 0.25, 0.3)),
        masks: [None; engine_render::lighting::MAX_DIRECTIONAL],
    }
}

/// Renders the ground and compares the 3x3 centre pixels with the CPU shading of `surface`
/// (its `view` replaced per pixel) plus `emission`.
fn assert_ground_matches(asset: &SceneAsset, surface: Surface, emission: Vec3, what: &str) {
    let ctx = context();
    let messages = ctx.validation_messages();
    let scene = asset.main_scene().unwrap();
    let camera = overhead();
    let mut r = Renderer::new(&ctx, &Pc, asset, scene, dev()).unwrap();
    r.lighting = test_lighting();
    let f = r.render(asset, scene, &camera, &settings(33, 33)).unwrap();
    let inv = (camera.proj * camera.view).inverse();
    for y in 15..18u32 {
        for x in 15..18u32 {
            let (o, d) = pixel_ray(inv, x, y, 33, 33);
            let hit = o + d * (-o.y / d.y);
            let s = Surface {
                view: (camera.position - hit).normalize(),
                ..surface
            };
            let l = test_lighting();
            let want = shade(&s, &l.sun.unwrap(), &l.ambient, emission);
            let got = f.hdr.texel(x, y);
            for c in 0..3 {
                assert!(
                    (got[c] - want[c]).abs() <= 3e-3 + want[c] * 6e-3,
                    "{what}: pixel ({x},{y}) {got:?} vs {want}"
                );
            }
        }
    }
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn the_moes_mask_and_emission_drive_the_brdf_like_the_cpu_reference() {
    use engine_core::procedural::uniform_image;
    use engine_core::scene::TextureUse;
    let mask = [128u8, 102, 255, 191];
    let asset = ground_scene(|b| {
        let base = b.texture(
            uniform_image("base", 8, [200, 120, 60, 255]),
            TextureUse::BaseColor,
        );
        let m = b.texture(uniform_image("moes", 8, mask), TextureUse::Mask);
        Material {
            base_color: Vec4::new(0.9, 1.0, 0.8, 1.0),
            base_texture: Some(base),
            metallic: 0.8,
            roughness: 0.6,
            occlusion_strength: 0.7,
            emissive: Vec3::new(0.2, 0.1, 0.05),
            mask_texture: Some(m),
            ..Default::default()
        }
    });
    let lin = |v: u8| engine_core::image::srgb_to_linear(v as f32 / 255.0);
    let unorm = |v: u8| v as f32 / 255.0;
    let surface = Surface {
        normal: Vec3::Y,
        view: Vec3::Y,
        color: Vec3::new(0.9 * lin(200), lin(120), 0.8 * lin(60)),
        // The MOES combination of docs/scene-model.md.
        metallic: 0.8 * unorm(mask[0]),
        smoothness: 1.0 - 0.6 * (1.0 - unorm(mask[3])),
        occlusion: 1.0 + 0.7 * (unorm(mask[1]) - 1.0),
        fresnel_strength: 1.0,
    };
    let emission = Vec3::new(0.2, 0.1, 0.05) * unorm(mask[2]);
    assert_ground_matches(&asset, surface, emission, "MOES");
}

#[test]
fn a_normal_map_tilts_the_shading_normal_like_the_cpu_reference() {
    use engine_core::procedural::uniform_image;
    use engine_core::scene::TextureUse;
    // A tangent-space normal leaning towards +tangent and +bitangent.
    let enc = |v: f32| ((v * 0.5 + 0.5) * 255.0).round() as u8;
    let n = Vec3::new(-0.6, 0.4, 0.7).normalize();
    let texel = [enc(n.x), enc(n.y), enc(n.z), 255];
    let scale = 0.8;
    let asset = ground_scene(|b| {
        let nt = b.texture(uniform_image("normal", 8, texel), TextureUse::Normal);
        Material {
            base_color: Vec4::new(0.7, 0.7, 0.7, 1.0),
            metallic: 0.0,
            roughness: 0.5,
            normal_texture: Some(nt),
            normal_scale: scale,
            ..Default::default()
        }
    });
    // Decode as the shader does: 8-bit -> [-1, 1], xy scaled, then into the ground's frame:
    // tangent +X, bitangent = cross(normal, tangent) * w = cross(+Y, +X) = -Z, normal +Y.
    let dec = |v: u8| v as f32 / 255.0 * 2.0 - 1.0;
    let t = Vec3::new(dec(texel[0]) * scale, dec(texel[1]) * scale, dec(texel[2]));
    let world = (Vec3::X * t.x + -Vec3::Z * t.y + Vec3::Y * t.z).normalize();
    let surface = Surface {
        normal: world,
        view: Vec3::Y,
        color: Vec3::splat(0.7),
        metallic: 0.0,
        smoothness: 0.5,
        occlusion: 1.0,
        fresnel_strength: 1.0,
    };
    assert_ground_matches(&asset, surface, Vec3::ZERO, "normal map");
    // And the tilt matters: the flat normal's shading differs by more than the tolerance.
    let l = test_lighting();
    let flat = shade(
        &Surface {
            normal: Vec3::Y,
            ..surface
        },
        &l.sun.unwrap(),
        &l.ambient,
        Vec3::ZERO,
    );
    let tilted = shade(&surface, &l.sun.unwrap(), &l.ambient, Vec3::ZERO);
    assert!(
        (flat - tilted).abs().max_element() > 0.05,
        "{flat} vs {tilted}"
    );
}

#[test]
fn alpha_clip_discards_below_the_cutoff_only() {
    let ctx = context();
    let messages = ctx.validation_messages();
    for (alpha, drawn) in [(0.3f32, false), (0.7, true)] {
        let asset = ground_scene(|_| Material {
            base_color: Vec4::new(1.0, 1.0, 1.0, alpha),
            unlit: true,
            alpha_mode: AlphaMode::Mask,
            alpha_cutoff: 0.5,
            ..Default::default()
        });
        let scene = asset.main_scene().unwrap();
        let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
        let f = r
            .render(&asset, scene, &overhead(), &settings(16, 16))
            .unwrap();
        let want = if drawn { [1.0; 3] } else { [0.0; 3] };
        assert!(close(f.hdr.texel(8, 8), want, 1e-3), "alpha {alpha}");
        assert!(r
            .variants()
            .contains(&(UNLIT.file, Keywords::NONE.with(Keyword::AlphaClip))));
    }
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn switch_halves_a_large_panorama_and_a_replaced_one_is_freed() {
    use engine_core::image::HdrImage;
    use engine_render::profile::Switch;
    let ctx = context();
    let messages = ctx.validation_messages();
    let asset = SceneBuilder::new("empty").build();
    let scene = asset.main_scene().unwrap();
    let panorama = HdrImage {
        width: 2048,
        height: 1024,
        pixels: vec![[0.5, 0.25, 1.0, 1.0]; 2048 * 1024],
    };
    let mut texture_bytes = Vec::new();
    for profile in [&Pc as &dyn engine_render::profile::Profile, &Switch] {
        let mut r = Renderer::new(&ctx, profile, &asset, scene, dev()).unwrap();
        let before = r.memory().textures;
        r.set_sky_texture(&panorama).unwrap();
        let once = r.memory().textures - before;
        r.set_sky_texture(&panorama).unwrap();
        assert_eq!(
            r.memory().textures - before,
            once,
            "the first panorama was freed"
        );
        let s = FrameSettings {
            sky: Some(Sky::Equirect),
            ..settings(16, 16)
        };
        let f = r
            .render(
                &asset,
                scene,
                &look(Vec3::ZERO, -Vec3::Z, Vec3::Y, 1.0, 1.0),
                &s,
            )
            .unwrap();
        // A uniform panorama stays uniform whatever its size.
        assert!(close(f.hdr.texel(8, 8), [0.5, 0.25, 1.0], 2e-3));
        texture_bytes.push(once);
    }
    // RGBA16F: 2048x1024x8 = 16 MiB on pc; at most 1024x512x8 = 4 MiB on switch.
    assert!(texture_bytes[0] >= 2048 * 1024 * 8, "{texture_bytes:?}");
    assert!(
        texture_bytes[1] <= 1024 * 512 * 8 + 65536,
        "{texture_bytes:?}"
    );
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn what_a_scene_does_not_draw_or_ask_for_costs_nothing() {
    let ctx = context();
    let messages = ctx.validation_messages();
    // Two materials in the file, one drawn.
    let mut b = SceneBuilder::new("unused");
    let drawn = b.material(unlit(Vec4::ONE));
    let unused = b.material(unlit(Vec4::new(1.0, 0.0, 0.0, 1.0)));
    let mesh = b.mesh(cuboid(Vec3::ONE), Some(drawn));
    let _other = b.mesh(cuboid(Vec3::ONE), Some(unused));
    b.node(Some(mesh), Mat4::IDENTITY);
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    let camera = look(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 0.8, 1.0);
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
    let ldr_only = FrameSettings {
        read_hdr: false,
        ..settings(64, 64)
    };
    let f = r.render(&asset, scene, &camera, &ldr_only).unwrap();
    assert_eq!(
        f.stats.material_bytes_written,
        std::mem::size_of::<engine_render::material::MaterialData>() as u64,
        "only the drawn material"
    );
    assert!(f.hdr.pixels.is_empty());
    let without_hdr = f.stats.memory.buffers;
    // Asking for the HDR pixels allocates their readback then (64x64 RGBA16F).
    let f = r.render(&asset, scene, &camera, &settings(64, 64)).unwrap();
    assert_eq!(f.hdr.pixels.len(), 64 * 64);
    assert!(
        f.stats.memory.buffers >= without_hdr + 64 * 64 * 8,
        "{} vs {without_hdr}",
        f.stats.memory.buffers
    );
    // Editing a material the scene does not draw writes nothing.
    r.update_material(unused, &unlit(Vec4::new(0.0, 1.0, 0.0, 1.0)))
        .unwrap();
    let f = r.render(&asset, scene, &camera, &settings(64, 64)).unwrap();
    assert_eq!(f.stats.material_bytes_written, 0);
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn bad_input_is_skipped_or_falls_back_without_panicking() {
    use engine_core::scene::TextureRef;
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut b = SceneBuilder::new("bad");
    // A material pointing at a texture that does not exist: drawn with its factors only.
    let m = b.material(Material {
        base_color: Vec4::new(0.0, 1.0, 0.0, 1.0),
        unlit: true,
        base_texture: Some(TextureRef {
            texture: 99,
            tex_coord: 0,
            transform: Default::default(),
        }),
        ..Default::default()
    });
    let mesh = b.mesh(cuboid(Vec3::splat(0.5)), Some(m));
    b.node(Some(mesh), Mat4::IDENTITY);
    // A node whose transform is NaN: skipped. One with a zero scale: drawn as nothing.
    b.node(Some(mesh), Mat4::from_translation(Vec3::splat(f32::NAN)));
    b.node(Some(mesh), Mat4::from_scale(Vec3::ZERO));
    // A node pointing at a mesh that does not exist.
    b.node(Some(42), Mat4::IDENTITY);
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    let camera = look(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y, 0.8, 1.0);
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, dev()).unwrap();
    let f = r.render(&asset, scene, &camera, &settings(32, 32)).unwrap();
    assert!(close(f.hdr.texel(16, 16), [0.0, 1.0, 0.0], 1e-3));
    assert_eq!(
        f.stats.textures, 0,
        "nothing uploaded for the missing texture"
    );
    assert!(r.variants().contains(&(UNLIT.file, Keywords::NONE)));
    assert!(f.hdr.pixels.iter().all(|p| p.iter().all(|c| c.is_finite())));
    // A camera with NaN in it draws the background, not garbage or a crash.
    let broken = CameraSetup {
        view: Mat4::from_translation(Vec3::splat(f32::NAN)),
        ..camera
    };
    let with_sky = FrameSettings {
        sky: Some(Sky::Gradient(SkyGradient {
            zenith: [0.0, 0.0, 1.0],
            horizon: [1.0; 3],
            ground: [0.0, 1.0, 0.0],
        })),
        ..settings(32, 32)
    };
    let f = r.render(&asset, scene, &broken, &with_sky).unwrap();
    assert_eq!(f.stats.instances, 0, "{:?}", f.stats);
    assert_eq!(f.stats.passes, vec!["opaque", "final"]);
    assert!(f.hdr.pixels.iter().all(|p| close(*p, [0.0; 3], 1e-6)));
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}
