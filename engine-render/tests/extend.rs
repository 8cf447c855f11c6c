//! The renderer extended from outside the crate, through its public API only: a material kind
//! with its own WGSL, kinds with additive and premultiplied blending, a post effect that
//! samples depth (which makes the depth image readable, with no other change), an inactive
//! effect that costs nothing, and the stack's ordering rules. Expected values are written from
//! the formulas (blend equations, the projection), not read back from the renderer.

use std::sync::Arc;

use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, SceneBuilder};
use engine_core::scene::{AlphaMode, Material, SceneAsset};
use engine_render::camera::CameraSetup;
use engine_render::graph::{FrameGraph, Img};
use engine_render::material::library::{builtin, ShaderDesc};
use engine_render::material::{
    Blend, Cull, Keywords, MaterialKind, MaterialRegistry, PassTag, PipelineState, Queue,
};
use engine_render::post_fx::{
    fullscreen, intermediate, GpuCache, Position, PostEffect, PostFxError, PostInput, PostStage,
    ViewInfo,
};
use engine_render::profile::Pc;
use engine_render::vk::{ContextOptions, GpuContext, GpuError};
use engine_render::{FrameSettings, Renderer, RendererOptions};

fn context() -> GpuContext {
    GpuContext::new(&ContextOptions {
        validation: true,
        ..Default::default()
    })
    .unwrap()
}

fn overhead() -> CameraSetup {
    let eye = Vec3::new(0.0, 3.0, 0.0);
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, -Vec3::Z),
        proj: CameraSetup::vulkan_perspective(0.6, 1.0, 0.1, 100.0),
        position: eye,
    }
}

fn settings(bg: [f32; 3]) -> FrameSettings {
    FrameSettings {
        width: 32,
        height: 32,
        background: bg,
        ..Default::default()
    }
}

/// A kind with its own shader: the world normal as a colour.
struct NormalColor;

const NORMAL_COLOR: ShaderDesc = ShaderDesc::plain(
    "tests/normal_color.wgsl",
    r#"#include "common/scene.wgsl"
struct VsIn {
    @builtin(instance_index) instance: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};
struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
};
@vertex
fn vs_main(v: VsIn) -> VsOut {
    let d = draws[v.instance];
    var o: VsOut;
    o.clip = frame.view_proj * d.world * vec4<f32>(v.position, 1.0);
    o.normal = mat3x3<f32>(d.n0.xyz, d.n1.xyz, d.n2.xyz) * v.normal;
    return o;
}
@fragment
fn fs_main(i: VsOut) -> @location(0) vec4<f32> {
    return vec4<f32>(normalize(i.normal) * 0.5 + 0.5, 1.0);
}
"#,
);

impl MaterialKind for NormalColor {
    fn name(&self) -> &'static str {
        "NormalColor"
    }
    fn shader(&self) -> ShaderDesc {
        NORMAL_COLOR
    }
}

/// The Unlit shader drawn with another blend mode, after the opaque pass.
struct Blended(&'static str, Blend);

impl MaterialKind for Blended {
    fn name(&self) -> &'static str {
        self.0
    }
    fn shader(&self) -> ShaderDesc {
        builtin::UNLIT
    }
    fn queue(&self, _: &Material) -> Queue {
        Queue::Transparent
    }
    fn state(&self, pass: PassTag, _: &Material) -> Option<PipelineState> {
        (pass == PassTag::Forward).then_some(PipelineState {
            blend: self.1,
            cull: Cull::None,
            depth_write: false,
        })
    }
}

fn with_kinds() -> RendererOptions {
    let mut materials = MaterialRegistry::default();
    materials.register(Arc::new(NormalColor));
    materials.register(Arc::new(Blended("Glow", Blend::Additive)));
    materials.register(Arc::new(Blended("Premultiplied", Blend::Premultiplied)));
    RendererOptions {
        development: true,
        materials,
        ..Default::default()
    }
}

fn one_mesh(material: Material, mesh: engine_core::scene::Primitive) -> SceneAsset {
    let mut b = SceneBuilder::new("kind");
    let m = b.material(material);
    let mesh = b.mesh(mesh, Some(m));
    b.node(Some(mesh), Mat4::IDENTITY);
    b.build()
}

#[test]
fn a_material_kind_from_outside_the_crate_draws_with_its_own_shader() {
    let asset = one_mesh(
        Material {
            shader: Some("NormalColor".into()),
            ..Default::default()
        },
        ground(4.0),
    );
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, with_kinds()).unwrap();
    let f = r
        .render(&asset, scene, &overhead(), &settings([0.0; 3]))
        .unwrap();
    // The ground's normal is +Y: (0.5, 1.0, 0.5) everywhere it covers.
    for (x, y) in [(16, 16), (4, 4), (27, 27)] {
        let p = f.hdr.texel(x, y);
        assert!(
            (p[0] - 0.5).abs() < 2e-3 && (p[1] - 1.0).abs() < 2e-3 && (p[2] - 0.5).abs() < 2e-3,
            "{x},{y}: {p:?}"
        );
    }
    assert_eq!(f.stats.unsupported, 0, "a registered kind is not magenta");
    assert_eq!(
        r.variants(),
        vec![
            ("shaders/post_fx/final.wgsl", Keywords::NONE),
            ("tests/normal_color.wgsl", Keywords::NONE)
        ]
    );
    // Without the registration the same file is unsupported (magenta in development).
    let mut plain = Renderer::new(
        &ctx,
        &Pc,
        &asset,
        scene,
        RendererOptions {
            development: true,
            ..Default::default()
        },
    )
    .unwrap();
    let f = plain
        .render(&asset, scene, &overhead(), &settings([0.0; 3]))
        .unwrap();
    assert_eq!(f.stats.unsupported, 1);
    assert_eq!(f.stats.passes, ["opaque", "unsupported", "final"]);
    drop((r, plain));
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn kinds_blend_additively_and_premultiplied() {
    let bg = [0.1, 0.2, 0.3];
    // Additive: src·a + dst; premultiplied: src + dst·(1 − a).
    let cases = [
        ("Glow", Vec4::new(0.25, 0.5, 0.0, 1.0)),
        ("Premultiplied", Vec4::new(0.2, 0.2, 0.2, 0.5)),
    ];
    let ctx = context();
    let messages = ctx.validation_messages();
    for (kind, colour) in cases {
        let asset = one_mesh(
            Material {
                shader: Some(kind.into()),
                base_color: colour,
                alpha_mode: AlphaMode::Blend,
                ..Default::default()
            },
            cuboid(Vec3::splat(0.5)),
        );
        let scene = asset.main_scene().unwrap();
        let mut r = Renderer::new(&ctx, &Pc, &asset, scene, with_kinds()).unwrap();
        let f = r.render(&asset, scene, &overhead(), &settings(bg)).unwrap();
        assert_eq!(f.stats.passes, ["opaque", "transparent", "final"], "{kind}");
        // The box's top face covers the centre; culling off, but depth writes are off too,
        // so both the top and the bottom face blend there: two layers.
        let once = |dst: [f32; 3]| -> [f32; 3] {
            let a = colour.w;
            std::array::from_fn(|c| match kind {
                "Glow" => colour[c] * a + dst[c],
                _ => colour[c] + dst[c] * (1.0 - a),
            })
        };
        let two = once(once(bg));
        let p = f.hdr.texel(16, 16);
        for c in 0..3 {
            assert!((p[c] - two[c]).abs() < 2e-3, "{kind}: {p:?} vs {two:?}");
        }
        // A corner sees only the background.
        let q = f.hdr.texel(0, 0);
        assert!((q[0] - bg[0]).abs() < 1e-3, "{kind}: {q:?}");
    }
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

/// An HDR effect that replaces the colour by the scene's depth (the depth image becomes
/// sampled because this effect declares it: nothing else changes in the renderer).
struct DepthView;

const DEPTH_VIEW: ShaderDesc = ShaderDesc::plain(
    "tests/depth_view.wgsl",
    r#"@group(0) @binding(0) var depth: texture_depth_2d;
#include "common/fullscreen.wgsl"
@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let d = textureLoad(depth, vec2<i32>(p.xy), 0);
    return vec4<f32>(d, d, d, 1.0);
}
"#,
);

impl PostEffect for DepthView {
    fn name(&self) -> &'static str {
        "depth view"
    }
    fn add<'f>(
        &mut self,
        g: &mut FrameGraph<'f>,
        gpu: &mut GpuCache<'_, '_>,
        _view: &ViewInfo,
        input: PostInput,
    ) -> Result<Img, GpuError> {
        let dst = intermediate(g, "depth view", input.color, input.target);
        let format = g.desc(dst).unwrap().format;
        let p = gpu.fullscreen_pipeline(&DEPTH_VIEW, format, 1, 0)?;
        fullscreen(g, "depth view", p, &[input.depth], dst, Vec::new());
        Ok(dst)
    }
}

/// Switched off: must cost nothing.
struct Off;

impl PostEffect for Off {
    fn name(&self) -> &'static str {
        "off"
    }
    fn active(&self, _: &ViewInfo) -> bool {
        false
    }
    fn add<'f>(
        &mut self,
        _: &mut FrameGraph<'f>,
        _: &mut GpuCache<'_, '_>,
        _: &ViewInfo,
        _: PostInput,
    ) -> Result<Img, GpuError> {
        panic!("an inactive effect is never asked for passes")
    }
}

fn ground_asset() -> SceneAsset {
    one_mesh(
        Material {
            base_color: Vec4::new(0.6, 0.5, 0.4, 1.0),
            unlit: true,
            ..Default::default()
        },
        // 1 m: the camera 3 m above sees ±0.93 m, so the corners see nothing.
        ground(1.0),
    )
}

#[test]
fn a_post_effect_can_sample_depth_and_reads_the_projected_depth() {
    let asset = ground_asset();
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    // Without MSAA and with 4x, where the depth is resolved (sample 0) for the effect.
    for msaa in [1, 4] {
        let options = RendererOptions {
            msaa,
            ..Default::default()
        };
        let mut r = Renderer::new(&ctx, &Pc, &asset, scene, options).unwrap();
        r.post_fx()
            .insert(Position::Before("final"), Box::new(DepthView))
            .unwrap();
        let camera = overhead();
        let f = r
            .render(&asset, scene, &camera, &settings([0.0; 3]))
            .unwrap();
        if msaa == 1 {
            assert_eq!(f.stats.passes, ["opaque", "depth view", "final"]);
        } else {
            // The effect reads depth only: the colour's resolve is culled.
            assert_eq!(
                f.stats.passes,
                ["opaque", "msaa depth resolve", "depth view", "final"]
            );
        }
        // The ground is 3 m below the eye: depth = clip.z / clip.w of that point (Vulkan's
        // 0..1).
        let clip = camera.proj * camera.view * Vec4::new(0.0, 0.0, 0.0, 1.0);
        let d = clip.z / clip.w;
        assert!(d > 0.9 && d < 1.0, "{d}");
        let want = engine_core::image::linear_to_srgb(d) * 255.0;
        let got = f.ldr.pixel(16, 16)[0] as f32;
        assert!((got - want).abs() <= 1.5, "msaa {msaa}: {got} vs {want}");
        // Where nothing was drawn depth keeps its clear value, 1.
        assert_eq!(f.ldr.pixel(0, 0)[0], 255);
    }
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn an_inactive_effect_costs_nothing_and_changes_no_byte() {
    let asset = ground_asset();
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    let camera = overhead();
    let mut plain = Renderer::new(&ctx, &Pc, &asset, scene, Default::default()).unwrap();
    let a = plain
        .render(&asset, scene, &camera, &settings([0.1; 3]))
        .unwrap();
    let mut with_off = Renderer::new(&ctx, &Pc, &asset, scene, Default::default()).unwrap();
    with_off
        .post_fx()
        .insert(Position::Before("final"), Box::new(Off))
        .unwrap();
    let b = with_off
        .render(&asset, scene, &camera, &settings([0.1; 3]))
        .unwrap();
    assert_eq!(a.ldr.pixels, b.ldr.pixels);
    assert_eq!(
        a.hdr
            .pixels
            .iter()
            .flatten()
            .map(|f| f.to_bits())
            .collect::<Vec<_>>(),
        b.hdr
            .pixels
            .iter()
            .flatten()
            .map(|f| f.to_bits())
            .collect::<Vec<_>>()
    );
    assert_eq!(a.stats.passes, b.stats.passes);
    assert_eq!(a.stats.pipelines, b.stats.pipelines);
    assert_eq!(a.stats.memory, b.stats.memory);
    assert_eq!(
        plain.graph_images_created(),
        with_off.graph_images_created()
    );
    // A second frame allocates no image: the pool reuses the first frame's.
    let before = with_off.graph_images_created();
    with_off
        .render(&asset, scene, &camera, &settings([0.1; 3]))
        .unwrap();
    assert_eq!(with_off.graph_images_created(), before);
    drop((plain, with_off));
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

#[test]
fn the_stack_keeps_hdr_effects_before_ldr_ones_and_names_unique() {
    let mut s = engine_render::PostStack::standard();
    // Design order: fog -> bloom -> user HDR effects -> grading + tone mapping -> FXAA -> user
    // LDR.
    assert_eq!(s.names(), ["fog", "bloom", "final", "fxaa"]);
    s.insert(Position::End, Box::new(DepthView)).unwrap();
    assert_eq!(
        s.names(),
        ["fog", "bloom", "depth view", "final", "fxaa"],
        "End of the HDR stage"
    );
    assert_eq!(
        s.insert(Position::After("final"), Box::new(Off)),
        Err(PostFxError::WrongStage("off"))
    );
    assert_eq!(
        s.insert(Position::Before("haze"), Box::new(Off)),
        Err(PostFxError::NoAnchor("haze"))
    );
    assert_eq!(
        s.insert(Position::End, Box::new(DepthView)),
        Err(PostFxError::Duplicate("depth view"))
    );
    // The messages in full.
    assert_eq!(
        PostFxError::WrongStage("off").to_string(),
        "\"off\" would put an HDR effect after an LDR one (HDR effects come first)"
    );
    assert_eq!(
        PostFxError::NoAnchor("haze").to_string(),
        "there is no post effect named \"haze\" to insert next to"
    );
    assert_eq!(
        PostFxError::Duplicate("depth view").to_string(),
        "there is already a post effect named \"depth view\""
    );
    assert!(s.get_mut::<DepthView>("depth view").is_some());
    assert!(s.get_mut::<Off>("depth view").is_none(), "wrong type");
    assert!(s.remove("depth view").is_some());
    assert_eq!(s.names(), ["fog", "bloom", "final", "fxaa"]);
    assert_eq!(DepthView.stage(), PostStage::Hdr);
}

#[test]
fn a_stack_that_cannot_write_the_output_is_an_error_not_a_crash() {
    let asset = ground_asset();
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, Default::default()).unwrap();
    r.post_fx().remove("final").unwrap();
    let e = r
        .render(&asset, scene, &overhead(), &settings([0.0; 3]))
        .unwrap_err();
    assert!(matches!(e, GpuError::PostFx(_)), "{e}");
    r.post_fx()
        .insert(Position::End, Box::new(DepthView))
        .unwrap();
    let e = r
        .render(&asset, scene, &overhead(), &settings([0.0; 3]))
        .unwrap_err();
    assert!(e.to_string().contains("HDR"), "{e}");
    // Put back, it renders again.
    r.post_fx()
        .insert(
            Position::End,
            Box::new(engine_render::post_fx::FinalPass::default()),
        )
        .unwrap();
    r.render(&asset, scene, &overhead(), &settings([0.0; 3]))
        .unwrap();
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}

/// A kind whose fragment reads its material's block from the storage buffer at an index
/// past the buffer's end, one the compiler cannot see (the draw's material slot plus 3).
struct OutOfRange;

const OUT_OF_RANGE: ShaderDesc = ShaderDesc::plain(
    "tests/out_of_range.wgsl",
    r#"#include "common/scene.wgsl"
struct VsIn {
    @builtin(instance_index) instance: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};
struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) @interpolate(flat) material: u32,
};
@vertex
fn vs_main(v: VsIn) -> VsOut {
    let d = draws[v.instance];
    var o: VsOut;
    o.clip = frame.view_proj * d.world * vec4<f32>(v.position, 1.0);
    o.normal = v.normal;
    o.material = d.material.x;
    return o;
}
@fragment
fn fs_main(i: VsOut) -> @location(0) vec4<f32> {
    return materials[i.material + 3u].base_color;
}
"#,
);

impl MaterialKind for OutOfRange {
    fn name(&self) -> &'static str {
        "OutOfRange"
    }
    fn shader(&self) -> ShaderDesc {
        OUT_OF_RANGE
    }
}

#[test]
fn an_index_past_a_buffers_end_reads_its_last_element_not_other_memory() {
    let colour = Vec4::new(0.125, 0.25, 0.375, 0.5);
    let asset = one_mesh(
        Material {
            shader: Some("OutOfRange".into()),
            base_color: colour,
            ..Default::default()
        },
        ground(4.0),
    );
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut options = with_kinds();
    options.materials.register(Arc::new(OutOfRange));
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, options).unwrap();
    let f = r
        .render(&asset, scene, &overhead(), &settings([0.0; 3]))
        .unwrap();
    // The buffer holds the one drawn material's block: slot 0 + 3 reads slot 0 (exact in f16).
    for (x, y) in [(16, 16), (4, 4), (27, 27)] {
        assert_eq!(f.hdr.texel(x, y), colour.to_array(), "{x},{y}");
    }
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
}
