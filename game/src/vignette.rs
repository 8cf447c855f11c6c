//! A vignette: the example of a post effect written outside engine-render, in one file, added
//! with one line (`game render --vignette S`: `renderer.post_fx().insert(...)`). It darkens
//! towards the corners of the HDR image before the final pass:
//! `colour × (1 − strength · smoothstep(inner, outer, r))`, with `r` the distance from the
//! centre in units of the half-diagonal (0 at the centre, 1 in the corners). Pixels with
//! `r ≤ inner` are multiplied by exactly 1.

use bytemuck::{Pod, Zeroable};
use engine_render::graph::{FrameGraph, Img};
use engine_render::material::library::ShaderDesc;
use engine_render::post_fx::{fullscreen, intermediate, GpuCache, PostEffect, PostInput, ViewInfo};
use engine_render::vk::GpuError;

const SHADER: ShaderDesc = ShaderDesc::plain(
    "game/src/vignette.rs (WGSL)",
    r#"@group(0) @binding(0) var colour: texture_2d<f32>;
struct Vignette {
    strength: f32,
    inner: f32,
    outer: f32,
    pad: f32,
};
var<immediate> v: Vignette;
#include "common/fullscreen.wgsl"
@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<f32>(textureDimensions(colour));
    let d = (p.xy - size * 0.5) / (size * 0.5);
    let r = length(d) / sqrt(2.0);
    let k = 1.0 - v.strength * smoothstep(v.inner, v.outer, r);
    let c = textureLoad(colour, vec2<i32>(p.xy), 0);
    return vec4<f32>(c.rgb * k, c.a);
}
"#,
);

/// `Vignette` in the shader.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Vignette {
    /// 0: off (the effect is then inactive and costs nothing); 1: black corners.
    pub strength: f32,
    /// Radius where darkening starts and where it is full (half-diagonal units).
    pub inner: f32,
    pub outer: f32,
    pad: f32,
}

impl Vignette {
    pub fn new(strength: f32) -> Vignette {
        Vignette {
            strength: if strength.is_finite() {
                strength.clamp(0.0, 1.0)
            } else {
                0.0
            },
            inner: 0.5,
            outer: 1.0,
            pad: 0.0,
        }
    }

    /// The factor at distance `r` from the centre (the shader's formula, for tests).
    #[cfg(test)]
    pub fn factor(&self, r: f32) -> f32 {
        let t = ((r - self.inner) / (self.outer - self.inner)).clamp(0.0, 1.0);
        1.0 - self.strength * t * t * (3.0 - 2.0 * t)
    }
}

impl PostEffect for Vignette {
    fn name(&self) -> &'static str {
        "vignette"
    }

    fn active(&self, _: &ViewInfo) -> bool {
        self.strength > 0.0
    }

    fn add<'f>(
        &mut self,
        g: &mut FrameGraph<'f>,
        gpu: &mut GpuCache<'_, '_>,
        _view: &ViewInfo,
        input: PostInput,
    ) -> Result<Img, GpuError> {
        let dst = intermediate(g, "vignette", input.color, input.target);
        let format = g
            .desc(dst)
            .map(|d| d.format)
            .expect("an image of this graph");
        let pipeline = gpu.fullscreen_pipeline(&SHADER, format, 1, 16)?;
        fullscreen(
            g,
            "vignette",
            pipeline,
            &[input.color],
            dst,
            bytemuck::bytes_of(self).to_vec(),
        );
        Ok(dst)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine_core::math::{Mat4, Vec3, Vec4};
    use engine_core::procedural::{ground, SceneBuilder};
    use engine_core::scene::Material;
    use engine_render::camera::CameraSetup;
    use engine_render::post_fx::Position;
    use engine_render::profile::Pc;
    use engine_render::vk::{ContextOptions, GpuContext};
    use engine_render::{FrameSettings, Renderer};

    #[test]
    fn the_vignette_darkens_the_corners_by_its_formula_and_leaves_the_centre_alone() {
        // A flat unlit colour over the whole view.
        let mut b = SceneBuilder::new("flat");
        let m = b.material(Material {
            base_color: Vec4::new(0.8, 0.6, 0.4, 1.0),
            unlit: true,
            ..Default::default()
        });
        let mesh = b.mesh(ground(40.0), Some(m));
        b.node(Some(mesh), Mat4::IDENTITY);
        let asset = b.build();
        let scene = asset.main_scene().unwrap();
        let eye = Vec3::new(0.0, 3.0, 0.0);
        let camera = CameraSetup {
            view: engine_core::math::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, -Vec3::Z),
            proj: CameraSetup::vulkan_perspective(0.8, 1.5, 0.1, 100.0),
            position: eye,
        };
        let settings = FrameSettings {
            width: 48,
            height: 32,
            read_hdr: false,
            ..Default::default()
        };
        let ctx = GpuContext::new(&ContextOptions {
            validation: true,
            ..Default::default()
        })
        .unwrap();
        let messages = ctx.validation_messages();
        let mut plain = Renderer::new(&ctx, &Pc, &asset, scene, Default::default()).unwrap();
        let a = plain.render(&asset, scene, &camera, &settings).unwrap();
        let mut r = Renderer::new(&ctx, &Pc, &asset, scene, Default::default()).unwrap();
        // The one registration line:
        r.post_fx()
            .insert(Position::Before("final"), Box::new(Vignette::new(0.8)))
            .unwrap();
        let b = r.render(&asset, scene, &camera, &settings).unwrap();
        assert_eq!(b.stats.passes, ["opaque", "vignette", "final"]);
        let v = Vignette::new(0.8);
        let (w, h) = (48.0f32, 32.0f32);
        let mut darkened = 0;
        for y in 0..32u32 {
            for x in 0..48u32 {
                let d = (
                    (x as f32 + 0.5 - w / 2.0) / (w / 2.0),
                    (y as f32 + 0.5 - h / 2.0) / (h / 2.0),
                );
                let r = (d.0 * d.0 + d.1 * d.1).sqrt() / 2f32.sqrt();
                let (pa, pb) = (a.ldr.pixel(x, y), b.ldr.pixel(x, y));
                if r <= v.inner - 1e-3 {
                    // Inside the inner radius: the same bytes.
                    assert_eq!(pa, pb, "{x},{y} (r {r})");
                    continue;
                }
                for c in 0..3 {
                    let lin = engine_core::image::srgb_to_linear(pa[c] as f32 / 255.0);
                    let want = engine_core::image::linear_to_srgb(lin * v.factor(r)) * 255.0;
                    assert!(
                        (pb[c] as f32 - want).abs() <= 2.0,
                        "{x},{y} channel {c}: {} vs {want} (r {r})",
                        pb[c]
                    );
                }
                if pb[0] + 3 < pa[0] {
                    darkened += 1;
                }
            }
        }
        assert!(darkened > 200, "{darkened} darkened pixels");
        // Strength 0: inactive, the frame is byte-identical to one without the effect.
        r.post_fx()
            .get_mut::<Vignette>("vignette")
            .unwrap()
            .strength = 0.0;
        let c = r.render(&asset, scene, &camera, &settings).unwrap();
        assert_eq!(c.ldr.pixels, a.ldr.pixels);
        assert_eq!(c.stats.passes, ["opaque", "final"]);
        drop((plain, r));
        drop(ctx);
        assert_eq!(messages.take(), Vec::<String>::new());
    }
}
