//! Lightmaps on lavapipe with validation: a floor with TEXCOORD_1 and a scene lightmap shows
//! exactly albedo × (1 − 0.04) × E / π of the atlas texel under it, per channel (the formula
//! written here, the exposure computed here from EV100), through the draw's atlas transform;
//! the scene's baked light costs nothing at run time; a scene without baked data has no
//! LIGHTMAP variant and no lightmap texture; switch's atlas is half the size each way.

mod common;
use engine_core::image::HdrImage;
use engine_core::math::{Mat4, Vec2, Vec3, Vec4};
use engine_core::procedural::{ground, SceneBuilder};
use engine_core::scene::{Light, LightKind, Material, SceneAsset, SceneLightmap};
use engine_render::brdf::AmbientSh;
use engine_render::camera::CameraSetup;
use engine_render::material::variant::Keyword;
use engine_render::post_fx::PostFxSettings;
use engine_render::profile::{Pc, Profile, Switch};
use engine_render::Renderer;

const SIZE: u32 = 64;
const FOV: f32 = 0.8;
/// The floor: 2 m square at y = 0, TEXCOORD_1 = its TEXCOORD_0 (u along +X, v along +Z).
const HALF: f32 = 1.0;
/// What the camera sees of the floor plane, half a side: the floor fills the middle 80 %.
const SEEN: f32 = 1.25;
const ALBEDO: f32 = 0.5;
/// The atlas: 64 × 16 texels, the left 32 columns `LEFT`, the right 32 `RIGHT` (distinct per
/// channel, so that a swapped channel shows).
const LEFT: [f32; 3] = [300.0, 600.0, 900.0];
const RIGHT: [f32; 3] = [900.0, 150.0, 450.0];

fn atlas() -> HdrImage {
    let mut pixels = Vec::new();
    for _y in 0..16 {
        for x in 0..64 {
            let e = if x < 32 { LEFT } else { RIGHT };
            pixels.push([e[0], e[1], e[2], 1.0]);
        }
    }
    HdrImage {
        width: 64,
        height: 16,
        pixels,
    }
}

/// The floor (rough, non-metallic grey) and a 50,000-lux sun whose mode is "baked": with a
/// lightmap it is not drawn (were it drawn, the floor would be far brighter); `transform`
/// the floor's TEXCOORD_1 → atlas map, None for a scene without baked data.
fn floor(transform: Option<Vec4>) -> SceneAsset {
    let mut b = SceneBuilder::new("lightmapped");
    let m = b.material(Material {
        base_color: Vec4::new(ALBEDO, ALBEDO, ALBEDO, 1.0),
        metallic: 0.0,
        roughness: 1.0,
        ..Default::default()
    });
    let mut p = ground(2.0 * HALF);
    p.uv1 = p.uv0.clone();
    let g = b.mesh(p, Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    b.node(None, Mat4::from_rotation_x(-1.0));
    let mut asset = b.build();
    asset.lights.push(Light {
        name: None,
        kind: LightKind::Directional,
        color: [1.0; 3],
        intensity: 50_000.0,
        range: None,
    });
    let sun = &mut asset.scenes[0].nodes[1];
    sun.light = Some(0);
    sun.extras = Some(serde_json::json!({"mode": "baked"}));
    if let Some(t) = transform {
        asset.scenes[0].lightmap = Some(SceneLightmap {
            image: atlas(),
            transforms: [((0, 0), t)].into_iter().collect(),
            shadow_mask: None,
        });
    }
    asset
}

/// Straight down from above the origin, image up = −Z: pixel x runs along +X, y along +Z.
fn camera() -> CameraSetup {
    let eye = Vec3::new(0.0, SEEN / (FOV * 0.5).tan(), 0.0);
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::NEG_Z),
        proj: CameraSetup::vulkan_perspective(FOV, 1.0, 0.1, 20.0),
        position: eye,
    }
}

/// The floor's TEXCOORD_1 at pixel (x, y).
fn uv_at(x: u32, y: u32) -> Vec2 {
    let w = |i: u32| ((i as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0) * SEEN;
    Vec2::new((w(x) + HALF) / (2.0 * HALF), (w(y) + HALF) / (2.0 * HALF))
}

fn render(r: &mut Renderer<'_>, asset: &SceneAsset, ev100: Option<f32>) -> Vec<[f32; 4]> {
    let mut post = PostFxSettings::none();
    post.exposure.ev100 = ev100;
    r.set_post_fx(&post);
    r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
    common::hdr_frame(r, asset, &camera(), SIZE, 0.0).0
}

/// Pixels whose footprint lies well inside one half of the atlas (away from the floor's edge
/// and from the middle, where bilinear filtering mixes the halves), with that half.
fn sampled() -> Vec<(u32, u32, f32)> {
    let mut out = Vec::new();
    for y in (4..SIZE).step_by(6) {
        for x in (2..SIZE).step_by(5) {
            let uv = uv_at(x, y);
            let inside = |v: f32| (0.05..=0.95).contains(&v);
            if inside(uv.x) && inside(uv.y) && (uv.x - 0.5).abs() > 0.1 {
                out.push((x, y, uv.x));
            }
        }
    }
    out
}

fn expected(e: [f32; 3], exposure: f32) -> [f32; 3] {
    // Lit's diffuse: albedo × (1 − the minimum reflectivity 0.04) × E / π, pre-exposed.
    e.map(|c| ALBEDO * 0.96 * c / std::f32::consts::PI * exposure)
}

fn assert_close(px: [f32; 4], want: [f32; 3], at: (u32, u32)) {
    for c in 0..3 {
        // RGBA16F rounding (2^-11 relative) twice, and the light's f32 path.
        let tol = want[c].abs() * 2e-3 + 1e-6;
        assert!(
            (px[c] - want[c]).abs() <= tol,
            "pixel {at:?} channel {c}: {} against {}",
            px[c],
            want[c]
        );
    }
}

#[test]
fn the_floor_shows_albedo_times_the_atlas_irradiance_over_pi() {
    common::validated(|ctx| {
        let asset = floor(Some(Vec4::new(1.0, 1.0, 0.0, 0.0)));
        let mut r = Renderer::new(ctx, &Pc, &asset, &asset.scenes[0], Default::default()).unwrap();
        // The baked sun is not a real-time light of this scene.
        assert!(r.lighting.sun.is_none());
        let points = sampled();
        assert!(points.len() > 40, "{}", points.len());
        // Without a physical exposure (factor 1), then at EV100 9.15: 1 / (1.2 × 2^9.15).
        for (ev, exposure) in [(None, 1.0), (Some(9.15f32), 1.0 / (1.2 * 2f32.powf(9.15)))] {
            let hdr = render(&mut r, &asset, ev);
            for &(x, y, u) in &points {
                let e = if u < 0.5 { LEFT } else { RIGHT };
                assert_close(hdr[(y * SIZE + x) as usize], expected(e, exposure), (x, y));
            }
        }
        assert!(r
            .variants()
            .iter()
            .any(|(f, k)| f.ends_with("lit.wgsl") && k.has(Keyword::Lightmap)));
    });
}

#[test]
fn the_draws_atlas_transform_places_its_uv1_in_its_rectangle() {
    common::validated(|ctx| {
        // u × 0.5 + 0.5: the whole floor reads the right half of the atlas.
        let asset = floor(Some(Vec4::new(0.5, 1.0, 0.5, 0.0)));
        let mut r = Renderer::new(ctx, &Pc, &asset, &asset.scenes[0], Default::default()).unwrap();
        let hdr = render(&mut r, &asset, None);
        for (x, y, u) in sampled() {
            // The left edge of the rectangle blends with texel 31 (bilinear): skip its texel.
            if u * 0.5 + 0.5 < 0.5 + 1.0 / 64.0 {
                continue;
            }
            assert_close(hdr[(y * SIZE + x) as usize], expected(RIGHT, 1.0), (x, y));
        }
    });
}

#[test]
fn without_baked_data_nothing_of_lightmaps_exists_and_baked_lights_are_drawn() {
    common::validated(|ctx| {
        let asset = floor(None);
        let mut r = Renderer::new(ctx, &Pc, &asset, &asset.scenes[0], Default::default()).unwrap();
        // An unbaked level is not dark: its baked sun is drawn in real time.
        assert!(r.lighting.sun.is_some());
        let mut post = PostFxSettings::none();
        post.exposure.ev100 = None;
        r.set_post_fx(&post);
        let (_, stats) = common::hdr_frame(&mut r, &asset, &camera(), SIZE, 0.0);
        assert_eq!(stats.memory.textures, 0, "a texture was made");
        assert!(
            r.variants().iter().all(|(_, k)| !k.has(Keyword::Lightmap)),
            "{:?}",
            r.variants()
        );
    });
}

#[test]
fn switch_loads_the_atlas_at_half_resolution() {
    common::validated(|ctx| {
        let asset = floor(Some(Vec4::new(1.0, 1.0, 0.0, 0.0)));
        let bytes = |profile: &dyn Profile| {
            let mut r =
                Renderer::new(ctx, profile, &asset, &asset.scenes[0], Default::default()).unwrap();
            let (hdr, stats) = common::hdr_frame(&mut r, &asset, &camera(), SIZE, 0.0);
            (stats.memory.textures, hdr)
        };
        let (pc, _) = bytes(&Pc);
        let (switch, _) = bytes(&Switch);
        // RGBA16F: 8 bytes a texel; 64 × 16 on pc, 32 × 8 on switch.
        assert_eq!(pc, 8 * 64 * 16);
        assert_eq!(switch, 8 * 32 * 8);
    });
}

/// A 40 m lightmapped floor seen along its length from 1.5 m up, a shadowed sun shining
/// down at a slant, and nothing to cast a shadow; the floor's shadow mask (`occluded`)
/// says the sun is blocked everywhere. Returns the HDR frame and each pixel's depth along the
/// view (None off the floor).
fn masked_floor(
    ctx: &engine_render::vk::GpuContext,
    mask: Option<f32>,
    mode: &str,
) -> (Vec<[f32; 4]>, Vec<Option<f32>>) {
    let mut b = SceneBuilder::new("masked");
    let m = b.material(Material {
        base_color: Vec4::new(ALBEDO, ALBEDO, ALBEDO, 1.0),
        metallic: 0.0,
        roughness: 1.0,
        ..Default::default()
    });
    let mut p = ground(40.0);
    p.uv1 = p.uv0.clone();
    let g = b.mesh(p, Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    b.node(None, Mat4::from_rotation_x(-0.9));
    let mut asset = b.build();
    asset.lights.push(Light {
        name: None,
        kind: LightKind::Directional,
        color: [1.0; 3],
        intensity: 2.0,
        range: None,
    });
    let sun = &mut asset.scenes[0].nodes[1];
    sun.light = Some(0);
    sun.extras = Some(serde_json::json!({ "mode": mode }));
    let pixels = vec![[0.1, 0.1, 0.1, 1.0]; 64];
    asset.scenes[0].lightmap = Some(SceneLightmap {
        image: HdrImage {
            width: 8,
            height: 8,
            pixels,
        },
        transforms: [((0, 0), Vec4::new(1.0, 1.0, 0.0, 0.0))]
            .into_iter()
            .collect(),
        shadow_mask: mask.map(|o| HdrImage {
            width: 8,
            height: 8,
            pixels: vec![[o, 1.0, 1.0, 1.0]; 64],
        }),
    });
    let mut r = Renderer::new(ctx, &Pc, &asset, &asset.scenes[0], Default::default()).unwrap();
    r.shadow_cascades.distance = 8.0;
    r.shadow_cascades.distance_fade = 0.1;
    let mut post = PostFxSettings::none();
    post.exposure.ev100 = None;
    r.set_post_fx(&post);
    r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
    let eye = Vec3::new(0.0, 1.5, 15.0);
    let cam = CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(
            eye,
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::Y,
        ),
        proj: CameraSetup::vulkan_perspective(FOV, 1.0, 0.1, 100.0),
        position: eye,
    };
    let (hdr, _) = common::hdr_frame(&mut r, &asset, &cam, SIZE, 0.0);
    let forward = (Vec3::ZERO - eye).normalize();
    let depth = (0..SIZE * SIZE)
        .map(|i| {
            let (o, d) = common::pixel_ray(&cam, i % SIZE, i / SIZE, SIZE, SIZE);
            if d.y >= -1e-4 {
                return None;
            }
            let hit = o + d * (-o.y / d.y);
            (hit.x.abs() < 19.0 && hit.z.abs() < 19.0).then(|| (hit - eye).dot(forward))
        })
        .collect();
    (hdr, depth)
}

#[test]
fn a_mixed_suns_shadow_mask_takes_over_beyond_the_shadow_distance() {
    common::validated(|ctx| {
        // Shadow distance 8 m, fading over its last tenth (7.2 to 8 m).
        let (masked, depth) = masked_floor(ctx, Some(0.0), "mixed");
        let (unmasked, _) = masked_floor(ctx, None, "mixed");
        // The reference without the sun: the same lightmap alone (a baked sun is not drawn).
        let (dark, _) = masked_floor(ctx, Some(0.0), "baked");
        let (mut near, mut far) = (0, 0);
        for (i, d) in depth.iter().enumerate() {
            let Some(d) = *d else { continue };
            let (a, b, c) = (masked[i][1], unmasked[i][1], dark[i][1]);
            if d < 7.0 {
                // Within the distance: real-time shadows (nothing casts), the mask unread.
                assert!((a - b).abs() <= 1e-3 * b, "depth {d}: {a} against {b}");
                assert!(a > c * 2.0, "depth {d}: lit {a}, unlit {c}");
                near += 1;
            } else if d > 8.5 {
                // Beyond: the mask's occlusion, so the sun's light is gone ...
                assert!(
                    (a - c).abs() <= 1e-3 * c + 1e-5,
                    "depth {d}: {a} against {c}"
                );
                // ... where without a mask nothing shadows it.
                assert!(b > c * 2.0, "depth {d}: {b} against {c}");
                far += 1;
            }
        }
        assert!(near > 100 && far > 100, "{near} near, {far} far pixels");
    });
}
