//! Fog from the depth texture on lavapipe with validation: every pixel of a ground plane seen at
//! a grazing angle against the fog formula evaluated in f64 at the distance and heights the
//! pixel's ray gives (`post_fx::reference::fog_share`, whose height fog is integrated
//! numerically), for each distance mode, height fog, both, and a capped opacity; the sky left
//! alone unless asked; fog off costs nothing.

mod common;
use common::pixel_ray;
use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{ground, SceneBuilder};
use engine_core::scene::{Material, SceneAsset};
use engine_render::camera::CameraSetup;
use engine_render::post_fx::{
    reference::fog_share, FogMode, FogSettings, HeightFog, PostFxSettings,
};
use engine_render::profile::Pc;
use engine_render::{FrameSettings, Renderer};

const W: u32 = 96;
const H: u32 = 64;
const EYE: Vec3 = Vec3::new(0.0, 1.5, 6.0);
const BACKGROUND: [f32; 3] = [0.1, 0.2, 0.6];

/// A 100 m Unlit ground (its HDR value is its colour everywhere).
fn plane() -> SceneAsset {
    let mut b = SceneBuilder::new("fog");
    let m = b.material(Material {
        base_color: Vec4::new(0.8, 0.5, 0.3, 1.0),
        unlit: true,
        ..Default::default()
    });
    let g = b.mesh(ground(100.0), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    b.build()
}

fn camera() -> CameraSetup {
    let at = Vec3::new(0.0, 0.0, -20.0);
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(EYE, at, Vec3::Y),
        proj: CameraSetup::vulkan_perspective(0.9, W as f32 / H as f32, 0.1, 200.0),
        position: EYE,
    }
}

fn frame(
    r: &mut Renderer<'_>,
    asset: &SceneAsset,
    fog: FogSettings,
) -> (Vec<[f32; 4]>, Vec<String>) {
    r.set_post_fx(&PostFxSettings {
        fog,
        ..PostFxSettings::none()
    });
    let settings = FrameSettings {
        width: W,
        height: H,
        background: BACKGROUND,
        read_hdr: true,
        ..Default::default()
    };
    let f = r
        .render(asset, asset.main_scene().unwrap(), &camera(), &settings)
        .unwrap();
    (
        f.hdr.pixels,
        f.stats.passes.iter().map(|p| p.to_string()).collect(),
    )
}

/// The ground's pixels: (index, distance from the eye) where the pixel's ray meets y = 0 within
/// the plane.
fn ground_pixels() -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    for y in 0..H {
        for x in 0..W {
            let (o, d) = pixel_ray(&camera(), x, y, W, H);
            if d.y >= -1e-3 {
                continue;
            }
            let p = o + d * (-o.y / d.y);
            if p.x.abs() < 49.0 && p.z.abs() < 49.0 {
                out.push(((y * W + x) as usize, (p - EYE).length() as f64));
            }
        }
    }
    out
}

#[test]
fn fogged_pixels_follow_the_formula_for_every_mode_and_height_fog() {
    let asset = plane();
    let pixels = ground_pixels();
    assert!(pixels.len() > 2000, "{}", pixels.len());
    let far = pixels.iter().map(|p| p.1).fold(0.0, f64::max);
    assert!(far > 40.0, "the view reaches {far} m");
    let colour = [0.6f32, 0.65, 0.7];
    let base = FogSettings {
        color: colour,
        ..FogSettings::OFF
    };
    let cases = [
        (
            "linear",
            FogSettings {
                mode: Some(FogMode::Linear),
                start: 4.0,
                end: 30.0,
                ..base
            },
        ),
        (
            "exponential",
            FogSettings {
                mode: Some(FogMode::Exponential),
                start: 2.0,
                density: 0.06,
                ..base
            },
        ),
        (
            "exponential squared",
            FogSettings {
                mode: Some(FogMode::ExponentialSquared),
                density: 0.04,
                ..base
            },
        ),
        (
            "height",
            FogSettings {
                height: Some(HeightFog {
                    base: 0.0,
                    falloff: 0.8,
                    density: 0.15,
                }),
                ..base
            },
        ),
        (
            "height and exponential, capped",
            FogSettings {
                mode: Some(FogMode::Exponential),
                density: 0.03,
                height: Some(HeightFog {
                    base: -1.0,
                    falloff: 0.3,
                    density: 0.05,
                }),
                max_opacity: 0.7,
                ..base
            },
        ),
    ];
    common::validated(|ctx| {
        let mut r = Renderer::new(
            ctx,
            &Pc,
            &asset,
            asset.main_scene().unwrap(),
            Default::default(),
        )
        .unwrap();
        let (clear, passes) = frame(&mut r, &asset, FogSettings::OFF);
        assert!(
            !passes.iter().any(|p| p == "fog"),
            "off: no fog pass ({passes:?})"
        );
        for (name, fog) in cases {
            let (px, passes) = frame(&mut r, &asset, fog);
            assert!(passes.iter().any(|p| p == "fog"), "{name}: {passes:?}");
            let (mut worst, mut most) = (0.0f64, 0.0f64);
            for &(i, d) in &pixels {
                let share = fog_share(&fog, d, EYE.y as f64, 0.0);
                most = most.max(share);
                for c in 0..3 {
                    let want = clear[i][c] as f64 * (1.0 - share) + colour[c] as f64 * share;
                    worst = worst.max((px[i][c] as f64 - want).abs() / want);
                }
            }
            println!("{name}: worst relative error {worst:.2e}, fog up to {most:.3}");
            // Half-float targets (2^-11 relative) and the shader's f32 closed form against the
            // f64 integral: measured under 1e-3. A wrong distance (view depth instead of the
            // ray's length), a mode's exponent or the height integral's sign is percents.
            assert!(worst < 2e-3, "{name}: worst relative error {worst}");
            assert!(most > 0.3, "{name}: the fog shows ({most})");
            // Sky pixels (nothing drawn) keep the background.
            assert_eq!(px[0], clear[0], "{name}: the sky is not fogged");
        }
        // Asked to, the sky is fogged as at its distance.
        let sky = FogSettings {
            mode: Some(FogMode::Exponential),
            density: 0.01,
            sky: true,
            sky_distance: 50.0,
            ..base
        };
        let (px, _) = frame(&mut r, &asset, sky);
        // Pixel 0 looks up: its height at 50 m does not matter without height fog.
        let share = fog_share(&sky, 50.0, 0.0, 0.0);
        for c in 0..3 {
            let want = BACKGROUND[c] as f64 * (1.0 - share) + colour[c] as f64 * share;
            assert!(
                (px[0][c] as f64 - want).abs() < 2e-3 * want,
                "sky {c}: {} vs {want}",
                px[0][c]
            );
        }
    });
}

#[test]
fn fog_settings_are_read_from_json_with_errors_naming_the_field() {
    let base = PostFxSettings::none();
    let s = PostFxSettings::from_json(
        &serde_json::json!({"fog": {"mode": "exponential_squared", "density": 0.2,
            "color": [0.5, 0.5, 0.6], "height": {"falloff": 1.5}, "sky": true}}),
        base,
        "test",
    )
    .unwrap();
    assert_eq!(s.fog.mode, Some(FogMode::ExponentialSquared));
    assert_eq!(s.fog.density, 0.2);
    assert_eq!(s.fog.color, [0.5, 0.5, 0.6]);
    assert!(s.fog.sky && s.fog.is_on());
    assert_eq!(s.fog.height.unwrap().falloff, 1.5);
    for (json, path) in [
        (
            serde_json::json!({"fog": {"mode": "thick"}}),
            "post_fx.fog.mode",
        ),
        (
            serde_json::json!({"fog": {"mode": "linear", "start": 10, "end": 5}}),
            "post_fx.fog.end",
        ),
        (
            serde_json::json!({"fog": {"density": -1}}),
            "post_fx.fog.density",
        ),
        (
            serde_json::json!({"fog": {"height": {"falloff": "fast"}}}),
            "post_fx.fog.height.falloff",
        ),
        (
            serde_json::json!({"fog": {"colour": [1, 1, 1]}}),
            "post_fx.fog.colour",
        ),
        (
            serde_json::json!({"fog": {"max_opacity": 2}}),
            "post_fx.fog.max_opacity",
        ),
    ] {
        let e = PostFxSettings::from_json(&json, base, "test").unwrap_err();
        assert_eq!(e.path, path, "{json}: {e}");
    }
}
