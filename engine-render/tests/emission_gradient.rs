//! EmissionGradient on lavapipe with validation: the energy's bands on a quad against the
//! formula written again here in f64 (along an object-space axis and along TEXCOORD_0's v, at
//! two times), the bands moving by speed × Δt, off and on a switch apart, its golden, and bad
//! parameters a typed error naming the material.

mod common;
use common::pixel_ray;
use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{ground, SceneBuilder};
use engine_core::scene::{Material, SceneAsset};
use engine_render::brdf::AmbientSh;
use engine_render::camera::CameraSetup;
use engine_render::profile::Pc;
use engine_render::Renderer;
use serde_json::json;

const SIZE: u32 = 96;
/// Where the quad's node sits (object space = world − this); the quad is 2 m square.
const AT: Vec3 = Vec3::new(0.2, 0.0, -0.1);
const QUAD: f32 = 2.0;

fn quad(params: serde_json::Value) -> SceneAsset {
    let mut b = SceneBuilder::new("cable");
    let m = b.material(Material {
        name: Some("cable".into()),
        shader: Some("EmissionGradient".into()),
        extras: params.as_object().unwrap().clone(),
        base_color: Vec4::new(0.2, 0.2, 0.2, 1.0),
        metallic: 0.0,
        ..Default::default()
    });
    let g = b.mesh(ground(QUAD), Some(m));
    b.node(Some(g), Mat4::from_translation(AT));
    b.build()
}

fn camera() -> CameraSetup {
    common::look_at(Vec3::new(0.0, 2.2, 1.2), AT, 1.0)
}

/// The linear HDR pixels at `time` with no light at all: only the energy shows.
fn render(r: &mut Renderer<'_>, asset: &SceneAsset, time: f32) -> Vec<[f32; 4]> {
    r.lighting.sun = None;
    r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
    common::hdr_frame(r, asset, &camera(), SIZE, time).0
}

/// The formula in f64 at coordinate `c` and time `t` (settled on).
fn band(c: f64, t: f64, speed: f64, spacing: f64, width: f64, floor: f64) -> f64 {
    let x = c - speed * t;
    let k = x - spacing * (x / spacing + 0.5).floor();
    let b = (1.0 - k.abs() / (0.5 * width)).clamp(0.0, 1.0);
    floor + (1.0 - floor) * b * b * (3.0 - 2.0 * b)
}

/// The quad's points: (pixel index, object-space point, its UV), away from the quad's edge.
fn quad_points() -> Vec<(usize, Vec3, [f32; 2])> {
    let mut out = Vec::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (o, d) = pixel_ray(&camera(), x, y, SIZE, SIZE);
            let p = o + d * (-o.y / d.y) - AT;
            let h = QUAD / 2.0 - 0.03;
            if p.x.abs() < h && p.z.abs() < h {
                let uv = [(p.x + QUAD / 2.0) / QUAD, (p.z + QUAD / 2.0) / QUAD];
                out.push(((y * SIZE + x) as usize, p, uv));
            }
        }
    }
    out
}

/// The worst error relative to the band colour's peak (per channel) over `points`.
fn worst(
    px: &[[f32; 4]],
    points: &[(usize, Vec3, [f32; 2])],
    colour: [f64; 3],
    f: impl Fn(Vec3, [f32; 2]) -> f64,
) -> f64 {
    let mut worst = 0.0f64;
    for &(i, p, uv) in points {
        let level = f(p, uv);
        for c in 0..3 {
            worst = worst.max((px[i][c] as f64 - colour[c] * level).abs() / colour[c]);
        }
    }
    worst
}

#[test]
fn the_bands_follow_the_formula_along_an_axis_and_a_uv_and_move_with_time() {
    let colour = [0.5, 2.0, 6.0];
    let axis = Vec3::new(1.0, 0.0, 1.0).normalize();
    let along_axis = quad(json!({
        "axis": [1, 0, 1], "color": colour, "speed": 0.7, "spacing": 0.6, "width": 0.25,
        "floor": 0.1, "intensity": 1.5
    }));
    let along_v = quad(json!({
        "along": "v", "color": colour, "speed": -0.2, "spacing": 0.25, "width": 0.1,
        "floor": 0.0
    }));
    let points = quad_points();
    assert!(points.len() > 3000, "{}", points.len());
    common::validated(|ctx| {
        let mut r = common::renderer(ctx, &along_axis);
        let peak = colour.map(|c| c * 1.5);
        let mut lit_pixels = 0;
        for t in [0.0f32, 1.3] {
            let px = render(&mut r, &along_axis, t);
            let err = worst(&px, &points, peak, |p, _| {
                band(p.dot(axis) as f64, t as f64, 0.7, 0.6, 0.25, 0.1)
            });
            // Half floats: measured 1e-3 of the peak; the band at the wrong phase (a sign of
            // the scroll, a spacing off) is most of it.
            assert!(err < 5e-3, "along the axis at {t} s: {err} of the peak");
            println!("along an axis at {t} s: worst error {err:.2e} of the peak");
            lit_pixels += points.iter().filter(|p| px[p.0][2] > 0.5 * 9.0).count();
        }
        assert!(lit_pixels > 200, "the bands show: {lit_pixels}");
        drop(r);
        let mut r = common::renderer(ctx, &along_v);
        for t in [0.25f32, 2.0] {
            let px = render(&mut r, &along_v, t);
            let err = worst(&px, &points, colour, |_, uv| {
                band(uv[1] as f64, t as f64, -0.2, 0.25, 0.1, 0.0)
            });
            assert!(err < 5e-3, "along v at {t} s: {err} of the peak");
            println!("along v at {t} s: worst error {err:.2e} of the peak");
        }
    });
}

#[test]
fn off_is_dark_and_a_switch_fades_over_its_transition() {
    let on = json!({"axis": [1, 0, 0], "floor": 0.2, "transition": 2.0, "switched_at": 1.0});
    let mut off = on.clone();
    off["on"] = json!(false);
    let (on_asset, off_asset) = (quad(on), quad(off));
    let points = quad_points();
    common::validated(|ctx| {
        let frame = |asset: &SceneAsset, t: f32| {
            let mut r = Renderer::new(
                ctx,
                &Pc,
                asset,
                asset.main_scene().unwrap(),
                Default::default(),
            )
            .unwrap();
            render(&mut r, asset, t)
        };
        let sum = |px: &[[f32; 4]]| points.iter().map(|p| px[p.0][2] as f64).sum::<f64>();
        // Switched on at 1 s over 2 s: at 2 s half-way, at 3 s full; switched off: the reverse.
        let full = sum(&frame(&on_asset, 3.0));
        let half_on = sum(&frame(&on_asset, 2.0));
        let half_off = sum(&frame(&off_asset, 2.0));
        let dark = sum(&frame(&off_asset, 3.0));
        assert!(full > 100.0, "{full}");
        assert_eq!(dark, 0.0, "off: no energy at all");
        // The level multiplies every pixel: half-way, each state's frame is half of the
        // settled frame at the same time (the bands in the same place).
        let at_two = sum(&frame(&quad(json!({"axis": [1, 0, 0], "floor": 0.2})), 2.0));
        for (name, got) in [("switching on", half_on), ("switching off", half_off)] {
            assert!(
                (got / at_two - 0.5).abs() < 0.01,
                "{name}: {} of the settled frame",
                got / at_two
            );
        }
    });
}

/// The golden of a lit scene with the kind (tests/goldens/emission_gradient.png, FLIP;
/// `UPDATE_GOLDENS=1` rewrites it), also the docs' picture
/// (`ALONE_GRADIENT_PICTURE=docs/images/emission-gradient.png`): three cables (boxes) on a floor
/// under the default sun, along x, along another axis, and along v, through the level defaults'
/// post effects.
#[test]
fn golden_of_three_cables() {
    let mut b = SceneBuilder::new("cables");
    let floor = b.material(Material {
        base_color: Vec4::new(0.3, 0.3, 0.32, 1.0),
        metallic: 0.0,
        roughness: 0.7,
        ..Default::default()
    });
    let g = b.mesh(ground(6.0), Some(floor));
    b.node(Some(g), Mat4::IDENTITY);
    for (k, extras) in [
        json!({"axis": [1, 0, 0], "spacing": 0.5, "width": 0.15}),
        json!({"axis": [1, 0, 1], "color": [4.0, 1.2, 0.3], "spacing": 0.35, "width": 0.2, "floor": 0.0}),
        json!({"along": "u", "color": [0.5, 4.0, 0.8], "spacing": 0.25, "width": 0.05, "floor": 0.2}),
    ]
    .into_iter()
    .enumerate()
    {
        let m = b.material(Material {
            shader: Some("EmissionGradient".into()),
            extras: extras.as_object().unwrap().clone(),
            base_color: Vec4::new(0.08, 0.08, 0.09, 1.0),
            metallic: 0.0,
            roughness: 0.4,
            ..Default::default()
        });
        let g = b.mesh(
            engine_core::procedural::cuboid(Vec3::new(1.2, 0.06, 0.06)),
            Some(m),
        );
        b.node(
            Some(g),
            Mat4::from_translation(Vec3::new(0.0, 0.06, k as f32 * 0.5 - 0.5)),
        );
    }
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    let size = 160;
    common::validated(|ctx| {
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        let camera = common::look_at(Vec3::new(0.4, 1.6, 2.0), Vec3::ZERO, 0.8);
        let rgb = common::picture(&mut r, &asset, &camera, size, [0.05, 0.06, 0.08], 0.4);
        common::assert_picture("emission_gradient", "ALONE_GRADIENT_PICTURE", &rgb, size);
    });
}

#[test]
fn bad_gradient_parameters_are_a_typed_error_naming_the_material() {
    let asset = quad(json!({"along": "sideways"}));
    common::validated(|ctx| {
        let e = common::refused(ctx, &asset);
        common::assert_material_error(&e, "cable", "EmissionGradient", "`along` must be one of");
    });
}
