//! Point and spot lights on lavapipe with validation: a ground plane lit by a point light, a
//! spot light and ten small points (no sun, no ambient) against the CPU BRDF with design §3's
//! attenuation written here again in f64; objects pay only for the lights that reach them; a scene without point or
//! spot lights compiles no lit variant and allocates no light buffer.

mod common;
use common::pixel_ray;
use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, SceneBuilder};
use engine_core::scene::Material;
use engine_render::brdf::{direct_brdf, AmbientSh, Brdf, Surface};
use engine_render::camera::CameraSetup;
use engine_render::lighting::punctual::{Cone, PunctualLight, ShadowSettings};
use engine_render::material::variant::Keyword;
use engine_render::profile::Pc;
use engine_render::{FrameSettings, Renderer};

fn point(position: Vec3, intensity: f32, range: f32) -> PunctualLight {
    PunctualLight {
        node: 0,
        position,
        direction: Vec3::ZERO,
        color: Vec3::new(1.0, 0.9, 0.8),
        intensity,
        range: Some(range),
        cone: None,
        shadows: ShadowSettings::default(),
        mask: None,
    }
}

/// A square camera at `eye` looking at the origin.
fn look(eye: Vec3, up: Vec3, fov: f32) -> CameraSetup {
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, up),
        proj: CameraSetup::vulkan_perspective(fov, 1.0, 0.1, 50.0),
        position: eye,
    }
}

/// Design §3 in f64: inverse square (1 cm minimum) × range fade × spot falloff.
fn attenuation(l: &PunctualLight, p: Vec3) -> f64 {
    let to = (p - l.position).as_dvec3();
    let d2 = to.length_squared();
    let mut a = 1.0 / d2.max(1e-4);
    if let Some(r) = l.range {
        let x = d2 / (r as f64).powi(2);
        a *= (1.0 - x * x).max(0.0).powi(2);
    }
    if let Some(c) = l.cone {
        let cos = to.normalize().dot(l.direction.as_dvec3());
        let (ci, co) = ((c.inner as f64).cos(), (c.outer as f64).cos());
        a *= ((cos - co) / (ci - co)).clamp(0.0, 1.0).powi(2);
    }
    a
}

#[test]
fn a_plane_under_a_point_and_a_spot_light_matches_the_cpu_reference() {
    let mut b = SceneBuilder::new("plane");
    let mat = Material {
        base_color: Vec4::new(0.7, 0.7, 0.7, 1.0),
        metallic: 0.0,
        roughness: 0.6,
        ..Default::default()
    };
    let m = b.material(mat.clone());
    let g = b.mesh(ground(8.0), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        r.lighting.sun = None;
        r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
        let spot = PunctualLight {
            position: Vec3::new(-1.5, 2.0, 0.5),
            direction: Vec3::NEG_Y,
            intensity: 40.0,
            range: Some(5.0),
            cone: Some(Cone {
                inner: 0.3,
                outer: 0.6,
            }),
            color: Vec3::new(0.6, 0.8, 1.0),
            ..point(Vec3::ZERO, 0.0, 1.0)
        };
        r.lights = vec![point(Vec3::new(1.0, 1.5, 0.0), 20.0, 6.0), spot];
        // Ten more small ones over the plane: twelve lights reach the one ground object, more than
        // an object's list holds; each pixel must still get every light that reaches it (the
        // screen tiles' lists).
        for k in 0..10 {
            let (x, z) = ((k % 5) as f32 * 1.6 - 3.2, (k / 5) as f32 * 3.0 - 1.5);
            r.lights.push(point(Vec3::new(x, 0.6, z), 3.0, 1.2));
        }
        let (w, h) = (96, 96);
        let camera = look(Vec3::new(0.0, 6.0, 0.01), Vec3::NEG_Z, 1.2);
        let settings = FrameSettings {
            width: w,
            height: h,
            background: [0.0; 3],
            ..Default::default()
        };
        let f = r.render(&asset, scene, &camera, &settings).unwrap();
        assert_eq!(
            (f.stats.lights, f.stats.light_refs),
            (12, 12),
            "twelve lights reach the one plane"
        );
        let (mut worst, mut compared, mut lit_by_spot) = (0.0f64, 0, 0);
        for y in 0..h {
            for x in 0..w {
                let (o, d) = pixel_ray(&camera, x, y, w, h);
                let t = -o.y / d.y;
                let p = o + d * t;
                if p.x.abs() > 3.9 || p.z.abs() > 3.9 {
                    continue;
                }
                let s = Surface {
                    normal: Vec3::Y,
                    view: -d,
                    color: mat.base_color.truncate(),
                    metallic: 0.0,
                    smoothness: 0.4,
                    occlusion: 1.0,
                    fresnel_strength: 1.0,
                };
                let brdf = Brdf::new(&s);
                let mut want = Vec3::ZERO;
                for l in &r.lights {
                    let to = (l.position - p).normalize();
                    let radiance =
                        l.color * l.intensity / std::f32::consts::PI * attenuation(l, p) as f32;
                    want += direct_brdf(&s, &brdf, to) * to.y.max(0.0) * radiance;
                }
                if attenuation(&r.lights[1], p) > 0.0 {
                    lit_by_spot += 1;
                }
                let px = f.hdr.texel(x, y);
                for c in 0..3 {
                    let err = ((px[c] - want[c]).abs() / want[c].max(0.05)) as f64;
                    worst = worst.max(err);
                }
                compared += 1;
            }
        }
        assert!(
            compared > 5000 && lit_by_spot > 200,
            "{compared} {lit_by_spot}"
        );
        // Half floats and the tessellation-free plane: measured below 0.5%; a wrong term (no 1/π,
        // the fade not squared, the spot falloff linear) is tens of percent.
        assert!(worst < 0.02, "max relative error {worst}");
        println!("point + spot plane: {compared} pixels, max relative error {worst:.4}");
        drop(r);
    });
}

#[test]
fn objects_pay_only_for_lights_that_reach_them_and_unlit_scenes_pay_nothing() {
    let mut b = SceneBuilder::new("row");
    let m = b.material(Material::default());
    let c = b.mesh(cuboid(Vec3::splat(0.4)), Some(m));
    for i in 0..5 {
        b.node(
            Some(c),
            Mat4::from_translation(Vec3::new(i as f32 * 3.0 - 6.0, 0.4, 0.0)),
        );
    }
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let camera = look(Vec3::new(0.0, 5.0, 12.0), Vec3::Y, 0.9);
        let settings = FrameSettings {
            width: 96,
            height: 96,
            ..Default::default()
        };
        // No point or spot light: no lit variant, no light buffer.
        let mut plain = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        let f = plain.render(&asset, scene, &camera, &settings).unwrap();
        assert_eq!((f.stats.lights, f.stats.light_refs), (0, 0));
        assert!(plain
            .variants()
            .iter()
            .all(|(_, k)| !k.has(Keyword::AdditionalLights)));
        // A light reaching two of the five boxes (range 2 m around x = -4.5), one reaching none.
        let mut lit = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        lit.lights = vec![
            point(Vec3::new(-4.5, 1.0, 0.5), 40.0, 2.0),
            point(Vec3::new(0.0, 1.0, 30.0), 40.0, 2.0),
        ];
        let g = lit.render(&asset, scene, &camera, &settings).unwrap();
        assert_eq!((g.stats.lights, g.stats.light_refs), (2, 2));
        assert!(lit
            .variants()
            .iter()
            .any(|(_, k)| k.has(Keyword::AdditionalLights)));
        assert!(
            g.stats.memory.buffers > f.stats.memory.buffers,
            "the light buffers exist"
        );
        // The boxes no light reaches draw exactly as without lights: every pixel that changed lies
        // left of the world's x = -1.5 (the two lit boxes are at x = -6 and -3), and is brighter.
        let edge = camera.proj * camera.view * Vec4::new(-1.5, 0.4, 0.0, 1.0);
        let edge_px = ((edge.x / edge.w) * 0.5 + 0.5) * 96.0;
        let mut changed = 0;
        for (k, (a, b)) in f
            .ldr
            .pixels
            .chunks(4)
            .zip(g.ldr.pixels.chunks(4))
            .enumerate()
        {
            if a != b {
                changed += 1;
                let x = (k % 96) as f32;
                assert!(x < edge_px, "pixel {k} changed right of the lit boxes");
                assert!(
                    b.iter().zip(a).take(3).all(|(q, p)| q >= p),
                    "pixel {k} got darker"
                );
            }
        }
        assert!(changed > 50, "{changed} pixels lit");
        drop((plain, lit));
    });
}

/// Five directional lights in a scene: the first four are drawn (each as the sun is), the fifth
/// is not. Pixels of a plane against the CPU BRDF's sum of the four.
#[test]
fn up_to_four_directional_lights_add_up() {
    use engine_core::scene::{Light, LightKind};
    let mut b = SceneBuilder::new("suns");
    let m = b.material(Material {
        base_color: Vec4::new(0.6, 0.6, 0.6, 1.0),
        metallic: 0.0,
        roughness: 0.5,
        ..Default::default()
    });
    let g = b.mesh(ground(8.0), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    // Tilted about X and Z by different angles: each shines down at its own slant.
    let tilts = [0.2f32, -0.5, 0.7, -0.9, 0.4];
    for (k, t) in tilts.iter().enumerate() {
        let rot = Mat4::from_rotation_z(*t) * Mat4::from_rotation_x(-1.2 + k as f32 * 0.1);
        b.node(None, rot);
    }
    let mut asset = b.build();
    for k in 0..5 {
        asset.lights.push(Light {
            name: None,
            kind: LightKind::Directional,
            color: [1.0, 0.9 - 0.1 * k as f32, 0.8],
            intensity: 0.5 + k as f32 * 0.25,
            range: None,
        });
        asset.scenes[0].nodes[1 + k].light = Some(k);
    }
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        assert!(r.lighting.sun.is_some() && r.lighting.more_suns.iter().all(|s| s.is_some()));
        r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
        // The four expected, from the scene as written: each node's -Z, each light's colour and
        // intensity (not read back from the renderer's lighting).
        let suns: Vec<engine_render::brdf::DirectionalLight> = (0..4)
            .map(|k| {
                let rot =
                    Mat4::from_rotation_z(tilts[k]) * Mat4::from_rotation_x(-1.2 + k as f32 * 0.1);
                engine_render::brdf::DirectionalLight {
                    direction: rot.transform_vector3(Vec3::NEG_Z),
                    color: Vec3::new(1.0, 0.9 - 0.1 * k as f32, 0.8),
                    intensity: 0.5 + k as f32 * 0.25,
                }
            })
            .collect();
        let camera = look(Vec3::new(0.0, 6.0, 0.01), Vec3::NEG_Z, 1.0);
        let (w, h) = (64, 64);
        let settings = FrameSettings {
            width: w,
            height: h,
            background: [0.0; 3],
            ..Default::default()
        };
        let f = r.render(&asset, scene, &camera, &settings).unwrap();
        let mut worst = 0.0f32;
        for (x, y) in [(32, 32), (10, 20), (50, 45), (20, 55)] {
            let (_, d) = pixel_ray(&camera, x, y, w, h);
            let s = Surface {
                normal: Vec3::Y,
                view: -d,
                color: Vec3::splat(0.6),
                metallic: 0.0,
                smoothness: 0.5,
                occlusion: 1.0,
                fresnel_strength: 1.0,
            };
            let brdf = Brdf::new(&s);
            let mut four = Vec3::ZERO;
            for sun in &suns {
                let l = sun.to_light();
                four += direct_brdf(&s, &brdf, l) * l.y.max(0.0) * sun.radiance_scale();
            }
            let px = f.hdr.texel(x, y);
            for c in 0..3 {
                worst = worst.max((px[c] - four[c]).abs() / four[c].max(0.05));
            }
        }
        assert!(worst < 0.01, "max relative error {worst}");
        drop(r);
    });
}

/// A scene streamed into a world that has point lights: its lit variants are made by the
/// background compiler with the others, so no frame creates a pipeline on the render thread
/// while it arrives, and once drawn its objects are lit.
#[test]
fn a_streamed_scene_gets_its_lit_variants_in_the_background() {
    let mut b = SceneBuilder::new("crates");
    let m = b.material(Material::default());
    let c = b.mesh(cuboid(Vec3::splat(0.4)), Some(m));
    for i in 0..3 {
        b.node(
            Some(c),
            Mat4::from_translation(Vec3::new(i as f32 - 1.0, 0.4, 0.0)),
        );
    }
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let mut r = Renderer::empty(ctx, &Pc, Default::default()).unwrap();
        r.lights = vec![point(Vec3::new(0.0, 1.5, 0.5), 20.0, 3.0)];
        let camera = look(Vec3::new(0.0, 3.0, 5.0), Vec3::Y, 0.9);
        let settings = FrameSettings {
            width: 32,
            height: 32,
            ..Default::default()
        };
        // The renderer's own first frame (final pass, sky) makes its pipelines here; not counted.
        r.render_world(&[], &camera, &settings).unwrap();
        let p = engine_render::prepare_scene(&asset, scene, r.config(), r.kinds()).unwrap();
        let id = r.add_prepared(p, true).unwrap();
        let world = [engine_render::WorldScene {
            id,
            asset: &asset,
            scene,
        }];
        let mut lit = None;
        for _ in 0..1000 {
            let f = r.render_world(&world, &camera, &settings).unwrap();
            assert_eq!(f.stats.pipelines_created, 0, "made on the render thread");
            if f.stats.scenes_drawn == 1 {
                lit = Some(f.stats.light_refs);
                break;
            }
        }
        assert_eq!(lit, Some(3), "drawn, every crate lit");
        assert!(r
            .variants()
            .iter()
            .any(|(_, k)| k.has(Keyword::AdditionalLights)));
        drop(r);
    });
}
