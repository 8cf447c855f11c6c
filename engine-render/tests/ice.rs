//! Ice on lavapipe with validation: a slab lit from behind transmits the light of the
//! Barré-Brisebois formula, written again here in f64 (the shader's CPU reference), for the
//! sun and a point light; its thickness map and KHR_materials_volume absorption change it as
//! the formula says; a caster between the sun and the slab takes the transmitted light away
//! where the ray from the entry point to the sun is blocked (shadows through translucency) and
//! nowhere else (the ice's own far side does not shadow it); bad parameters are a typed error.

mod common;
use common::pixel_ray;
use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, SceneBuilder};
use engine_core::scene::{Image, Material, SceneAsset, TextureUse};
use engine_render::brdf::{AmbientSh, DirectionalLight};
use engine_render::camera::CameraSetup;
use engine_render::lighting::punctual::{PunctualLight, ShadowMode, ShadowSettings};
use engine_render::profile::Pc;
use engine_render::{FrameSettings, Renderer};
use serde_json::json;

const SIZE: u32 = 96;
/// The slab: 1.8 m square, `HALF_DEPTH` × 2 thick, its front face at z = +HALF_DEPTH.
const HALF: f32 = 0.9;
const HALF_DEPTH: f32 = 0.1;

/// The look the tests give the ice (their reference uses the same numbers).
const TINT: [f64; 3] = [0.6, 0.85, 1.2];
const DISTORTION: f64 = 0.3;
const POWER: f64 = 3.0;
const SCALE: f64 = 2.0;
const AMBIENT: f64 = 0.1;

fn ice_material(shader: &str, thickness: f32) -> Material {
    let mut extras = json!({
        "shader": shader,
        "tint": TINT, "distortion": DISTORTION, "power": POWER, "scale": SCALE,
        "ambient": AMBIENT,
    })
    .as_object()
    .unwrap()
    .clone();
    extras.remove("shader");
    Material {
        name: Some("ice".into()),
        shader: Some(shader.into()),
        extras,
        base_color: Vec4::new(0.8, 0.9, 1.0, 1.0),
        metallic: 0.0,
        roughness: 0.3,
        thickness,
        ..Default::default()
    }
}

/// The slab with `material`, and optionally a 1 × 2 m board behind it at z = −0.7 covering
/// x < 0 (between the slab and a sun behind it).
fn slab(material: Material, board: bool) -> SceneAsset {
    let mut b = SceneBuilder::new("ice");
    let m = b.material(material);
    let g = b.mesh(cuboid(Vec3::new(HALF, HALF, HALF_DEPTH)), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    if board {
        let stone = b.material(Material {
            metallic: 0.0,
            ..Default::default()
        });
        let g = b.mesh(cuboid(Vec3::new(0.75, 1.2, 0.05)), Some(stone));
        b.node(Some(g), Mat4::from_translation(Vec3::new(-0.75, 0.0, -0.7)));
    }
    b.build()
}

fn camera() -> CameraSetup {
    common::look_at(Vec3::new(0.0, 0.0, 2.6), Vec3::ZERO, 0.9)
}

fn render(r: &mut Renderer<'_>, asset: &SceneAsset) -> Vec<[f32; 4]> {
    let settings = FrameSettings {
        width: SIZE,
        height: SIZE,
        background: [0.0; 3],
        read_hdr: true,
        ..Default::default()
    };
    r.render(asset, asset.main_scene().unwrap(), &camera(), &settings)
        .unwrap()
        .hdr
        .pixels
}

/// The HDR frame of `asset` lit by `sun` (its shadow settings `shadows`, if any) and `lights`,
/// without ambient light.
fn lit_by(
    ctx: &engine_render::vk::GpuContext,
    asset: &SceneAsset,
    sun: Option<DirectionalLight>,
    shadows: Option<ShadowSettings>,
    lights: Vec<PunctualLight>,
) -> Vec<[f32; 4]> {
    let mut r = Renderer::new(
        ctx,
        &Pc,
        asset,
        asset.main_scene().unwrap(),
        Default::default(),
    )
    .unwrap();
    r.lighting.sun = sun;
    if let Some(s) = shadows {
        r.lighting.shadows[0] = s;
    }
    r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
    r.lights = lights;
    render(&mut r, asset)
}

/// The front face's points: (pixel index, world point, unit direction from the eye).
fn front_points(margin: f32) -> Vec<(usize, Vec3, Vec3)> {
    let mut out = Vec::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (o, d) = pixel_ray(&camera(), x, y, SIZE, SIZE);
            let t = (HALF_DEPTH - o.z) / d.z;
            let p = o + d * t;
            if p.x.abs() < HALF - margin && p.y.abs() < HALF - margin {
                out.push(((y * SIZE + x) as usize, p, d));
            }
        }
    }
    out
}

/// Barré-Brisebois in f64: what a light of direction `l` (towards it) and radiance `e`
/// transmits to the viewer along `-d` through a surface of normal +Z, after `absorbed`.
fn transmitted(l: Vec3, e: Vec3, d: Vec3, absorbed: [f64; 3]) -> [f64; 3] {
    let (l, v) = (l.as_dvec3(), -d.as_dvec3());
    let n = engine_core::math::DVec3::Z;
    let h = l + n * DISTORTION;
    let through = v.dot(-h).clamp(0.0, 1.0).powf(POWER) * SCALE + AMBIENT;
    let e = e.as_dvec3();
    [0, 1, 2].map(|c| TINT[c] * absorbed[c] * e[c] * through)
}

/// The largest relative error (floor 0.02) between Ice − Lit and `want` over `points`.
fn worst(
    ice: &[[f32; 4]],
    lit: &[[f32; 4]],
    points: &[(usize, Vec3, Vec3)],
    want: impl Fn(Vec3, Vec3) -> [f64; 3],
) -> f64 {
    let mut worst = 0.0f64;
    for &(i, p, d) in points {
        let w = want(p, d);
        for c in 0..3 {
            let got = (ice[i][c] - lit[i][c]) as f64;
            worst = worst.max((got - w[c]).abs() / w[c].max(0.02));
        }
    }
    worst
}

fn sun_behind() -> DirectionalLight {
    DirectionalLight {
        // Shining from behind the slab towards the viewer, a little from the left and above.
        direction: Vec3::new(0.25, -0.15, 1.0).normalize(),
        color: Vec3::new(1.0, 0.95, 0.9),
        intensity: 4.0,
    }
}

#[test]
fn a_slab_lit_from_behind_transmits_the_formula_for_the_sun_and_a_point_light() {
    let ice_asset = slab(ice_material("Ice", 2.0 * HALF_DEPTH), false);
    let lit_asset = slab(ice_material("Lit", 2.0 * HALF_DEPTH), false);
    let points = front_points(0.05);
    assert!(points.len() > 3000, "{}", points.len());
    common::validated(|ctx| {
        // The sun.
        let sun = sun_behind();
        let (ice, lit) = (
            lit_by(ctx, &ice_asset, Some(sun), None, vec![]),
            lit_by(ctx, &lit_asset, Some(sun), None, vec![]),
        );
        let e = sun.radiance_scale();
        let err = worst(&ice, &lit, &points, |_, d| {
            transmitted(sun.to_light(), e, d, [1.0; 3])
        });
        // Half-float colour targets: measured 0.1 %; a missing term (the ambient, the
        // distortion, the tint) or the light's direction flipped is tens of percent.
        assert!(err < 0.01, "sun: worst relative error {err}");
        println!("sun through the slab: worst relative error {err:.5}");
        // The transmitted light is what lights the front: Lit alone leaves it black.
        let lit_peak = points.iter().map(|p| lit[p.0][0]).fold(0.0f32, f32::max);
        let ice_mean = points.iter().map(|p| ice[p.0][0]).sum::<f32>() / points.len() as f32;
        assert!(lit_peak < 1e-3 && ice_mean > 0.05, "{lit_peak} {ice_mean}");

        // A point light 1 m behind, off centre.
        let point = PunctualLight {
            node: 0,
            position: Vec3::new(0.3, 0.2, -1.0),
            direction: Vec3::ZERO,
            color: Vec3::new(1.0, 0.8, 0.6),
            intensity: 6.0,
            range: Some(4.0),
            cone: None,
            shadows: ShadowSettings::none(),
            mask: None,
        };
        let (ice, lit) = (
            lit_by(ctx, &ice_asset, None, None, vec![point.clone()]),
            lit_by(ctx, &lit_asset, None, None, vec![point.clone()]),
        );
        let err = worst(&ice, &lit, &points, |p, d| {
            let to = (point.position - p).as_dvec3();
            let d2 = to.length_squared();
            let x = d2 / (point.range.unwrap() as f64).powi(2);
            let att = (1.0 - x * x).max(0.0).powi(2) / d2.max(1e-4);
            let e = point.color * point.intensity / std::f32::consts::PI * att as f32;
            transmitted(to.normalize().as_vec3(), e, d, [1.0; 3])
        });
        assert!(err < 0.01, "point: worst relative error {err}");
        println!("point light through the slab: worst relative error {err:.5}");
    });
}

#[test]
fn the_thickness_map_and_the_volume_absorption_scale_the_light_by_beer_lambert() {
    // Left half of the map G = 1 (the full 0.2 m), right half G = 0.25 (5 cm); the volume
    // absorbs to 0.3 / 0.6 / 0.9 per 0.25 m.
    let colour = Vec3::new(0.3, 0.6, 0.9);
    let distance = 0.25;
    let build = |shader: &str| {
        let mut b = SceneBuilder::new("ice-map");
        let (w, h) = (64u32, 64u32);
        let mut pixels = Vec::with_capacity((w * h * 4) as usize);
        for _y in 0..h {
            for x in 0..w {
                pixels.extend_from_slice(&[0, if x < w / 2 { 255 } else { 64 }, 0, 255]);
            }
        }
        let map = b.texture(
            Image {
                source: "thickness".into(),
                width: w,
                height: h,
                pixels,
            },
            TextureUse::Thickness,
        );
        let mut m = ice_material(shader, 2.0 * HALF_DEPTH);
        m.thickness_texture = Some(map);
        m.attenuation_color = colour;
        m.attenuation_distance = distance;
        let m = b.material(m);
        let g = b.mesh(cuboid(Vec3::new(HALF, HALF, HALF_DEPTH)), Some(m));
        b.node(Some(g), Mat4::IDENTITY);
        b.build()
    };
    let (ice_asset, lit_asset) = (build("Ice"), build("Lit"));
    // Points clear of the map's middle (bilinear blend over a texel there).
    let points: Vec<_> = front_points(0.05)
        .into_iter()
        .filter(|(_, p, _)| p.x.abs() > 0.08)
        .collect();
    common::validated(|ctx| {
        let sun = sun_behind();
        let (ice, lit) = (
            lit_by(ctx, &ice_asset, Some(sun), None, vec![]),
            lit_by(ctx, &lit_asset, Some(sun), None, vec![]),
        );
        let e = sun.radiance_scale();
        let absorbed = |g: f64| {
            let d = 2.0 * HALF_DEPTH as f64 * g;
            [0, 1, 2].map(|c| (colour[c] as f64).powf(d / distance as f64))
        };
        // (The +Z face's u runs along +x: the left half is the map's left.)
        let err = worst(&ice, &lit, &points, |p, d| {
            let g = if p.x < 0.0 { 1.0 } else { 64.0 / 255.0 };
            transmitted(sun.to_light(), e, d, absorbed(g))
        });
        // 8-bit map texels (64 / 255 exactly representable), half-float targets.
        assert!(err < 0.015, "worst relative error {err}");
        println!("thickness map: worst relative error {err:.5}");
        // What got through on each side over what would without absorption: Beer–Lambert's
        // fraction of red for that side's thickness.
        for (left, g) in [(true, 1.0), (false, 64.0 / 255.0)] {
            let sel: Vec<_> = points.iter().filter(|p| (p.1.x < 0.0) == left).collect();
            let kept = sel
                .iter()
                .map(|p| {
                    let clear = transmitted(sun.to_light(), e, p.2, [1.0; 3])[0];
                    (ice[p.0][0] - lit[p.0][0]) as f64 / clear
                })
                .sum::<f64>()
                / sel.len() as f64;
            let want = absorbed(g)[0];
            assert!(
                (kept - want).abs() < 0.01 * want,
                "G {g}: {kept} of the red got through, Beer–Lambert says {want}"
            );
        }
    });
}

/// Whether the ray from `q` towards `l` hits the board (x in −1.5..0, |y| < 1.2, z in
/// −0.75..−0.65).
fn blocked(q: Vec3, l: Vec3) -> Option<f32> {
    let (lo, hi) = (Vec3::new(-1.5, -1.2, -0.75), Vec3::new(0.0, 1.2, -0.65));
    // Slab test.
    let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
    for a in 0..3 {
        let inv = 1.0 / l[a];
        let (mut ta, mut tb) = ((lo[a] - q[a]) * inv, (hi[a] - q[a]) * inv);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
    }
    (t0 <= t1).then_some(t0)
}

#[test]
fn a_caster_between_the_sun_and_the_ice_takes_the_transmitted_light_away() {
    let ice_asset = slab(ice_material("Ice", 2.0 * HALF_DEPTH), true);
    let lit_asset = slab(ice_material("Lit", 2.0 * HALF_DEPTH), true);
    let points = front_points(0.05);
    common::validated(|ctx| {
        let sun = sun_behind();
        let hard = Some(ShadowSettings {
            mode: ShadowMode::Hard,
            ..Default::default()
        });
        let (ice, lit) = (
            lit_by(ctx, &ice_asset, Some(sun), hard, vec![]),
            lit_by(ctx, &lit_asset, Some(sun), hard, vec![]),
        );
        let l = sun.to_light();
        let e = sun.radiance_scale();
        // The entry point straight through the slab, and how far (along x) it is from the
        // board's shadow edge: points within 6 cm of it (a few cascade texels) are left out.
        let (mut shade, mut light) = (Vec::new(), Vec::new());
        for &(i, p, d) in &points {
            let q = p - Vec3::Z * 2.0 * HALF_DEPTH;
            let near_edge = [-0.06f32, 0.06]
                .iter()
                .any(|dx| blocked(q + Vec3::X * *dx, l).is_some() != blocked(q, l).is_some());
            if near_edge {
                continue;
            }
            if blocked(q, l).is_some() {
                shade.push((i, p, d));
            } else {
                light.push((i, p, d));
            }
        }
        assert!(
            shade.len() > 500 && light.len() > 500,
            "{} {}",
            shade.len(),
            light.len()
        );
        // In the board's shadow only the ambient term's share is gone too: nothing is left.
        let dark = shade
            .iter()
            .map(|p| (ice[p.0][0] - lit[p.0][0]).abs())
            .fold(0.0f32, f32::max);
        assert!(
            dark < 1e-3,
            "transmitted light under the board's shadow: {dark}"
        );
        // Out of it the full transmitted light: the slab's own far side casts no shadow on it.
        let err = worst(&ice, &lit, &light, |_, d| transmitted(l, e, d, [1.0; 3]));
        assert!(
            err < 0.01,
            "unshadowed transmission: worst relative error {err}"
        );
        println!(
            "under the board: at most {dark:.2e}; beside it: worst relative error {err:.5} ({} and {} pixels)",
            shade.len(),
            light.len()
        );
        // A spot light behind the board along the sun's line, its shadow through a unit: the
        // same, the board's shadow (traced to the light's position) takes the transmitted
        // light away, beside it the light comes through.
        let position = Vec3::new(0.0, 0.0, -0.7) + l * 2.0;
        let spot = PunctualLight {
            node: 0,
            position,
            direction: -l,
            color: Vec3::ONE,
            intensity: 30.0,
            range: Some(20.0),
            cone: Some(engine_render::lighting::punctual::Cone {
                inner: 0.6,
                outer: 0.9,
            }),
            shadows: ShadowSettings {
                mode: ShadowMode::Hard,
                ..Default::default()
            },
            mask: None,
        };
        let (ice, lit) = (
            lit_by(ctx, &ice_asset, None, None, vec![spot.clone()]),
            lit_by(ctx, &lit_asset, None, None, vec![spot]),
        );
        let towards = |q: Vec3| (position - q).normalize();
        let (mut shade, mut light) = (Vec::new(), Vec::new());
        for &(i, p, _) in &points {
            let q = p - Vec3::Z * 2.0 * HALF_DEPTH;
            let hit = |q: Vec3| blocked(q, towards(q)).is_some_and(|t| t < q.distance(position));
            if [-0.06f32, 0.06]
                .iter()
                .any(|dx| hit(q + Vec3::X * *dx) != hit(q))
            {
                continue;
            }
            if hit(q) {
                shade.push(i);
            } else {
                light.push(i);
            }
        }
        assert!(
            shade.len() > 300 && light.len() > 300,
            "{} {}",
            shade.len(),
            light.len()
        );
        let dark = shade
            .iter()
            .map(|&i| (ice[i][0] - lit[i][0]).abs())
            .fold(0.0f32, f32::max);
        assert!(
            dark < 1e-3,
            "transmitted spot light under the board: {dark}"
        );
        let through = light
            .iter()
            .map(|&i| ice[i][0] - lit[i][0])
            .fold(f32::INFINITY, f32::min);
        assert!(through > 1e-3, "no spot light through the ice: {through}");
    });
}

#[test]
fn bad_ice_parameters_are_a_typed_error_naming_the_material() {
    let mut m = ice_material("Ice", 0.1);
    m.extras.insert("power".into(), json!(-3));
    let asset = slab(m, false);
    common::validated(|ctx| {
        let e = common::refused(ctx, &asset);
        common::assert_material_error(&e, "ice", "Ice", "`power` must be within");
    });
}

/// The golden of one Ice scene (FLIP against tests/goldens/ice.png; `UPDATE_GOLDENS=1`
/// rewrites it), which is also the docs' picture (`ALONE_ICE_PICTURE=docs/images/ice.png`): two
/// ice blocks on a floor with the sun low behind them, a post in front of the sun shadowing part
/// of the left block through its translucency, a tinted sphere lit from behind by a point light;
/// the level defaults' post effects (AgX, bloom).
#[test]
fn golden_of_an_ice_scene() {
    let mut b = SceneBuilder::new("ice picture");
    let ice = |b: &mut SceneBuilder, tint: [f32; 3], thickness: f32| {
        let mut m = ice_material("Ice", thickness);
        m.extras.insert("tint".into(), json!(tint));
        m.extras.insert("ambient".into(), json!(0.1));
        m.extras.insert("scale".into(), json!(0.8));
        b.material(m)
    };
    let floor = b.material(Material {
        base_color: Vec4::new(0.35, 0.33, 0.3, 1.0),
        metallic: 0.0,
        roughness: 0.8,
        ..Default::default()
    });
    let g = b.mesh(engine_core::procedural::ground(8.0), Some(floor));
    b.node(Some(g), Mat4::IDENTITY);
    let blue = ice(&mut b, [0.5, 0.8, 1.3], 0.3);
    let g = b.mesh(cuboid(Vec3::new(0.45, 0.6, 0.15)), Some(blue));
    b.node(Some(g), Mat4::from_translation(Vec3::new(-0.6, 0.6, 0.0)));
    let green = ice(&mut b, [0.4, 1.2, 0.8], 0.3);
    let g = b.mesh(cuboid(Vec3::new(0.3, 0.45, 0.15)), Some(green));
    b.node(
        Some(g),
        Mat4::from_translation(Vec3::new(0.55, 0.45, 0.1)) * Mat4::from_rotation_y(-0.4),
    );
    let amber = ice(&mut b, [1.3, 0.8, 0.4], 0.5);
    let g = b.mesh(
        engine_core::procedural::uv_sphere(0.25, 32, 16),
        Some(amber),
    );
    b.node(Some(g), Mat4::from_translation(Vec3::new(0.1, 0.25, 0.7)));
    let stone = b.material(Material {
        metallic: 0.0,
        roughness: 0.9,
        ..Default::default()
    });
    let g = b.mesh(cuboid(Vec3::new(0.15, 1.0, 0.1)), Some(stone));
    b.node(Some(g), Mat4::from_translation(Vec3::new(-0.75, 1.0, -1.2)));
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    let size = 160;
    common::validated(|ctx| {
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        r.lighting.sun = Some(DirectionalLight {
            direction: Vec3::new(0.1, -0.35, 1.0).normalize(),
            color: Vec3::new(1.0, 0.92, 0.8),
            intensity: 2.5,
        });
        r.lighting.shadows[0] = ShadowSettings::default();
        r.lighting.ambient = AmbientSh::constant(Vec3::new(0.05, 0.06, 0.08));
        r.lights = vec![PunctualLight {
            node: 0,
            position: Vec3::new(0.2, 0.3, 0.25),
            direction: Vec3::ZERO,
            color: Vec3::new(1.0, 0.7, 0.4),
            intensity: 2.0,
            range: Some(2.0),
            cone: None,
            shadows: ShadowSettings::none(),
            mask: None,
        }];
        let camera = common::look_at(Vec3::new(0.3, 1.1, 3.2), Vec3::new(0.0, 0.45, 0.0), 0.8);
        let rgb = common::picture(&mut r, &asset, &camera, size, [0.05, 0.06, 0.08], 0.0);
        common::assert_picture("ice", "ALONE_ICE_PICTURE", &rgb, size);
    });
}
