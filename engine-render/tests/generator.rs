//! GeneratorEnergy on lavapipe with validation: its pixels against a CPU reference of the
//! shader's formula written again here (hash, gradient noise, masks), the frame at a given time
//! the same across runs and different at another, on and off a stated luminance ratio apart
//! (1 / off_glow, per pixel), the transition half-way at half its time, and bad parameters a
//! typed error naming the material.

mod common;
use common::pixel_ray;
use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{ground, SceneBuilder};
use engine_core::scene::{Material, SceneAsset};
use engine_render::camera::CameraSetup;
use engine_render::profile::Pc;
use engine_render::Renderer;
use serde_json::json;

const SIZE: u32 = 96;
/// Where the quad's node sits (object space = world − this).
const AT: Vec3 = Vec3::new(0.3, 0.0, -0.2);

fn extras(v: serde_json::Value) -> serde_json::Map<String, serde_json::Value> {
    v.as_object().unwrap().clone()
}

/// A 2 m quad (y = 0, facing +Y) at `AT` drawn with GeneratorEnergy and `params`.
fn quad(params: serde_json::Value) -> SceneAsset {
    let mut b = SceneBuilder::new("generator");
    let mut e = extras(params);
    e.insert("shader".into(), json!("GeneratorEnergy"));
    let m = b.material(Material {
        name: Some("core".into()),
        shader: Some("GeneratorEnergy".into()),
        extras: e,
        base_color: Vec4::ONE,
        ..Default::default()
    });
    let g = b.mesh(ground(2.0), Some(m));
    b.node(Some(g), Mat4::from_translation(AT));
    b.build()
}

fn camera() -> CameraSetup {
    common::look_at(Vec3::new(0.1, 1.3, 1.4), AT, 1.1)
}

/// The linear HDR pixels of the quad at `time`.
fn render(r: &mut Renderer<'_>, asset: &SceneAsset, time: f32) -> Vec<[f32; 4]> {
    common::hdr_frame(r, asset, &camera(), SIZE, time).0
}

// The shader's formula, written again (f32, the same operations).

fn hash3(c: [i32; 3]) -> u32 {
    let u = c.map(|x| x as u32);
    let h = u[0].wrapping_mul(0x8da6b343)
        ^ u[1].wrapping_mul(0xd8163841)
        ^ u[2].wrapping_mul(0xcb1ab31f);
    let state = h.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

fn gradient(c: [i32; 3]) -> Vec3 {
    let h = hash3(c);
    Vec3::new(
        (h & 1023) as f32,
        ((h >> 10) & 1023) as f32,
        ((h >> 20) & 1023) as f32,
    ) / 511.5
        - Vec3::ONE
}

fn mix(a: f32, b: f32, t: f32) -> f32 {
    a * (1.0 - t) + b * t
}

fn noise(p: Vec3) -> f32 {
    let fl = p.floor();
    let i = [fl.x as i32, fl.y as i32, fl.z as i32];
    let f = p - fl;
    let u = f * f * f * (f * (f * 6.0 - Vec3::splat(15.0)) + Vec3::splat(10.0));
    let n = |dx: i32, dy: i32, dz: i32| {
        gradient([i[0] + dx, i[1] + dy, i[2] + dz])
            .dot(f - Vec3::new(dx as f32, dy as f32, dz as f32))
    };
    let x00 = mix(n(0, 0, 0), n(1, 0, 0), u.x);
    let x10 = mix(n(0, 1, 0), n(1, 1, 0), u.x);
    let x01 = mix(n(0, 0, 1), n(1, 0, 1), u.x);
    let x11 = mix(n(0, 1, 1), n(1, 1, 1), u.x);
    mix(mix(x00, x10, u.y), mix(x01, x11, u.y), u.z)
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// What the generator's formula gives at world point `p` (normal +Y) seen from `eye` at
/// pixel (x, y), with the parameters of `test_params` (JSON, for the masks), at `t`.
fn reference(p: Vec3, eye: Vec3, x: u32, y: u32, t: f32, on_level: f32) -> (Vec3, [f32; 3]) {
    let rim_color = Vec3::new(0.5, 2.0, 5.0);
    let rim_power = 2.5;
    let inner_color = Vec3::new(0.2, 0.7, 1.5);
    let noise_scale = 3.0;
    let scroll = Vec3::new(0.6, 0.0, 0.8) * 0.9;
    let angle = 30f32.to_radians();
    let (overlay_scale, overlay_speed, overlay_strength) = (9.0, -0.4, 0.6);
    let window_size = 0.45;
    let window_color = Vec3::new(4.0, 3.0, 2.0);
    let (star_density, star_cell) = (0.3, 4.0);
    let intensity = 1.5;

    let n = Vec3::Y;
    let v = (eye - p).normalize();
    let facing = n.dot(v).abs();
    let rim = (1.0 - facing).powf(rim_power);
    let o = p - AT;
    let (c, s) = (angle.cos(), angle.sin());
    let turned = Vec3::new(c * o.x + s * o.z, o.y, c * o.z - s * o.x);
    let n1 = 0.5 + 0.5 * noise(turned * noise_scale - scroll * t);
    let n2 = 0.5 + 0.5 * noise(o * overlay_scale + Vec3::new(0.0, overlay_speed * t, 0.0));
    let energy = smoothstep(0.3, 0.7, n1) * mix(1.0, n2, overlay_strength);
    let inside = smoothstep(1.0 - window_size, 1.0 - window_size * 0.5, facing);
    let frag = (x as f32 + 0.5, y as f32 + 0.5);
    let h = hash3([
        (frag.0 / star_cell).floor() as i32,
        (frag.1 / star_cell).floor() as i32,
        7,
    ]);
    let star_on = if ((h >> 8) as f32 / 16777216.0) >= 1.0 - star_density {
        1.0
    } else {
        0.0
    };
    let star = star_on * (0.5 + 0.5 * (h & 255) as f32 / 255.0);
    let glow =
        rim_color * rim + inner_color * energy * (1.0 - inside) + window_color * star * inside;
    (glow * intensity * on_level, [rim, inside, star])
}

fn params() -> serde_json::Value {
    json!({
        "rim_color": [0.5, 2.0, 5.0], "rim_power": 2.5,
        "inner_color": [0.2, 0.7, 1.5], "noise_scale": 3.0,
        "noise_direction": [0.6, 0.0, 0.8], "noise_speed": 0.9, "noise_rotation": 30,
        "overlay_scale": 9.0, "overlay_speed": -0.4, "overlay_strength": 0.6,
        "window_size": 0.45, "window_color": [4.0, 3.0, 2.0],
        "star_density": 0.3, "star_cell": 4, "intensity": 1.5,
        "transition": 0.8, "off_glow": 0.05
    })
}

fn with(extra: serde_json::Value) -> serde_json::Value {
    let mut p = params();
    for (k, v) in extra.as_object().unwrap() {
        p[k] = v.clone();
    }
    p
}

fn luma(p: [f32; 4]) -> f32 {
    0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
}

#[test]
fn generator_pixels_match_the_cpu_reference_and_switch_by_the_stated_ratio() {
    common::validated(|ctx| {
        let cam = camera();
        let t = 1.25;
        let asset = quad(params());
        let mut r = common::renderer(ctx, &asset);
        let a = render(&mut r, &asset, t);

        // Against the reference, every pixel well inside the quad (a pixel from its edges).
        let (mut compared, mut worst, mut rims, mut zone, mut stars) = (0, 0.0f32, 0, 0, 0);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let (o, d) = pixel_ray(&cam, x, y, SIZE, SIZE);
                let s = -o.y / d.y;
                let p = o + d * s;
                let local = p - AT;
                if !(s > 0.0 && local.x.abs() < 0.95 && local.z.abs() < 0.95) {
                    continue;
                }
                let (want, masks) = reference(p, cam.position, x, y, t, 1.0);
                let got = a[(y * SIZE + x) as usize];
                for (g, w) in [got[0], got[1], got[2]].into_iter().zip(want.to_array()) {
                    let err = (g - w).abs() / w.abs().max(0.25);
                    worst = worst.max(err);
                }
                compared += 1;
                rims += (masks[0] > 0.1) as u32;
                zone += (masks[1] > 0.99) as u32;
                stars += (masks[1] > 0.99 && masks[2] > 0.0) as u32;
            }
        }
        println!("{compared} pixels, worst relative error {worst:.2e}; rim > 0.1 on {rims}, centre zone {zone}, stars there {stars}");
        // Every mask is exercised: the rim, the centre zone, stars within it.
        assert!(
            compared > 3000 && rims > 100 && zone > 200 && stars > 20,
            "{compared} {rims} {zone} {stars}"
        );
        assert!(worst < 2e-3, "worst relative error {worst}");

        // The same time gives the same frame; another time moves the noise.
        let again = render(&mut r, &asset, t);
        assert_eq!(a, again);
        let later = render(&mut r, &asset, t + 0.75);
        let moved = a
            .iter()
            .zip(&later)
            .map(|(p, q)| (luma(*p) - luma(*q)).abs())
            .fold(0.0, f32::max);
        assert!(moved > 0.05, "{moved}");

        // Off: every pixel at off_glow of on (the stated ratio 1 / 0.05 = 20); half-way through
        // a switch on, (off_glow + 1) / 2 of on.
        let mut lum = Vec::new();
        for (name, extra) in [
            ("off", json!({"on": false})),
            ("half on", json!({"on": true, "switched_at": t - 0.4})),
            ("half off", json!({"on": false, "switched_at": t - 0.4})),
        ] {
            let asset = quad(with(extra));
            let mut r = common::renderer(ctx, &asset);
            let b = render(&mut r, &asset, t);
            let k = if name == "off" {
                0.05
            } else {
                (0.05 + 1.0) / 2.0
            };
            let worst = a
                .iter()
                .zip(&b)
                .filter(|(p, _)| luma(**p) > 0.05)
                .map(|(p, q)| (luma(*q) - k * luma(*p)).abs() / (k * luma(*p)))
                .fold(0.0, f32::max);
            println!("{name}: every lit pixel at {k} of on within {worst:.2e}");
            assert!(worst < 1e-3, "{name}: {worst}");
            lum.push(b.iter().map(|p| luma(*p)).sum::<f32>());
        }
        let on: f32 = a.iter().map(|p| luma(*p)).sum();
        let ratio = on / lum[0];
        println!("mean luminance on / off: {ratio:.3}");
        assert!((ratio - 20.0).abs() < 0.02, "{ratio}");
    });
}

#[test]
fn bad_generator_parameters_are_a_typed_error_naming_the_material() {
    common::validated(|ctx| {
        for (extra, says) in [
            (
                json!({"rim_power": "bright"}),
                "`rim_power` must be a number",
            ),
            (
                json!({"off_glow": 2.0}),
                "`off_glow` must be within 0 and 1",
            ),
            (
                json!({"rim_color": [1.0, 2.0]}),
                "`rim_color` must be an array of 3",
            ),
        ] {
            let asset = quad(with(extra.clone()));
            let e = common::refused(ctx, &asset);
            common::assert_material_error(&e, "core", "GeneratorEnergy", says);
        }
    });
}

/// `ALONE_GENERATOR_PICTURE=path cargo test -p engine-render --test generator picture` writes
/// the docs' picture: a sphere with the default parameters on, half-way through switching off
/// and off, through the level defaults' post effects (AgX, bloom). It checks that the three
/// differ in the order the state says, and the "on" frame against its golden.
#[test]
fn picture() {
    common::validated(|ctx| {
        let mut b = SceneBuilder::new("generator picture");
        let m = b.material(Material {
            name: Some("core".into()),
            shader: Some("GeneratorEnergy".into()),
            ..Default::default()
        });
        let g = b.mesh(engine_core::procedural::uv_sphere(0.8, 48, 24), Some(m));
        b.node(Some(g), Mat4::IDENTITY);
        let asset = b.build();
        let scene = asset.main_scene().unwrap();
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        let camera = common::look_at(Vec3::new(0.0, 0.6, 2.6), Vec3::ZERO, 0.75);
        let size = 160;
        let mut strip = Vec::new();
        let mut means = Vec::new();
        for (on, at) in [(true, -1.0e6), (false, 0.75), (false, -1.0e6)] {
            let mut mat = asset.materials[0].clone();
            mat.extras.insert("on".into(), json!(on));
            mat.extras.insert("switched_at".into(), json!(at));
            r.update_material(0, &mat).unwrap();
            let rgb = common::picture(&mut r, &asset, &camera, size, [0.01, 0.012, 0.02], 1.0);
            let px: Vec<[u8; 3]> = rgb.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
            means.push(px.iter().map(|p| p[1] as f32).sum::<f32>() / px.len() as f32);
            strip.push(px);
        }
        assert!(means[0] > means[1] && means[1] > means[2], "{means:?}");
        // The "on" frame is the kind's golden (FLIP against tests/goldens/generator_energy.png;
        // `UPDATE_GOLDENS=1` rewrites it).
        let on: Vec<u8> = strip[0].iter().flatten().copied().collect();
        common::assert_golden("generator_energy", &on, 0.01, size);
        if let Some(path) = std::env::var_os("ALONE_GENERATOR_PICTURE") {
            let mut out = vec![0u8; (size * size * 3 * 3) as usize];
            for (k, px) in strip.iter().enumerate() {
                for y in 0..size {
                    for x in 0..size {
                        let p = px[(y * size + x) as usize];
                        let o = ((y * size * 3 + k as u32 * size + x) * 3) as usize;
                        out[o..o + 3].copy_from_slice(&p);
                    }
                }
            }
            image::save_buffer(path, &out, size * 3, size, image::ColorType::Rgb8).unwrap();
        }
    });
}
