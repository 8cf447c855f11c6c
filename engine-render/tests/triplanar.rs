//! The triplanar kinds on lavapipe with validation, every pixel against a CPU reference built
//! from a rule stated independently of the shader's formulas: each face of an axis-aligned cube
//! shows the texture upright and unmirrored seen from outside — +Y up on the walls, −Z up on
//! the top, +Z up on the bottom, the image's x to the right — which is also how
//! engine_core::procedural::cuboid lays its UVs. Checked: the simple kind's texels on all six
//! faces (nearest-filtered 4×4 texture, so a texel is a colour, no filtering in between), the
//! blend of a rotated cube (weights |n|^k), object space (the texture rides with the object),
//! the normal-mapped kind's lighting from a constant tilted normal map per face (a mirrored or
//! swapped frame tilts the wrong way), the environment's vertex-colour layers, the vegetation's
//! top layer, shadows cast and received through the sun's cascades, and bad materials.

mod common;
use common::pixel_ray;
use engine_core::image::srgb_to_linear;
use engine_core::math::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, SceneBuilder};
use engine_core::scene::{Filter, Image, Material, SceneAsset, TextureRef, TextureUse};
use engine_render::brdf::{shade, AmbientSh, DirectionalLight, Surface};
use engine_render::camera::CameraSetup;
use engine_render::lighting::punctual::ShadowSettings;
use engine_render::profile::Pc;
use engine_render::{FrameSettings, Renderer};
use serde_json::json;

const SIZE: u32 = 128;
/// The cube's half size.
const H: f32 = 0.5;
const SMOOTHNESS: f32 = 0.4;

/// Texel (x, y) of the 4×4 test texture: sixteen distinct sRGB colours.
fn palette(x: u32, y: u32) -> [u8; 4] {
    [
        (40 + 60 * x) as u8,
        (40 + 60 * y) as u8,
        (230 - 25 * (x + 2 * y)) as u8,
        255,
    ]
}

fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Image {
    let mut pixels = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            pixels.extend_from_slice(&f(x, y));
        }
    }
    Image {
        source: "test".into(),
        width: w,
        height: h,
        pixels,
    }
}

/// Every texture of `asset` sampled nearest, without mipmaps.
fn make_nearest(asset: &mut SceneAsset) {
    for t in &mut asset.textures {
        t.sampler.mag_filter = Filter::Nearest;
        t.sampler.min_filter = Filter::Nearest;
        t.sampler.mipmap_filter = None;
    }
}

fn linear(c: [u8; 4]) -> Vec3 {
    Vec3::new(
        srgb_to_linear(c[0] as f32 / 255.0),
        srgb_to_linear(c[1] as f32 / 255.0),
        srgb_to_linear(c[2] as f32 / 255.0),
    )
}

/// The face rule: for a face of outward normal `n` (an axis), its (right, up) directions.
fn face_axes(n: Vec3) -> (Vec3, Vec3) {
    let up = if n.y.abs() > 0.5 {
        Vec3::new(0.0, 0.0, -n.y.signum())
    } else {
        Vec3::Y
    };
    (up.cross(n), up)
}

/// The texel the face of normal `n` shows at point `p` (projection space, scaled): image x
/// along `right`, image y down `up`, one texture per unit, repeating. None within `margin`
/// (in texels) of a texel's edge.
fn texel_at(p: Vec3, n: Vec3, margin: f32) -> Option<(u32, u32)> {
    let (right, up) = face_axes(n);
    let st = Vec2::new(p.dot(right), -p.dot(up)) * 4.0;
    let f = st - st.floor();
    if f.min_element() < margin || f.max_element() > 1.0 - margin {
        return None;
    }
    let w = |v: f32| (v.floor().rem_euclid(4.0)) as u32;
    Some((w(st.x), w(st.y)))
}

/// The ray through pixel (x, y) against the cube [-H, H]³ under `world`: (world point,
/// object point, object normal), and how far the object point is from the face's edges.
fn hit_cube(camera: &CameraSetup, world: Mat4, x: u32, y: u32) -> Option<(Vec3, Vec3, Vec3, f32)> {
    let (o, d) = pixel_ray(camera, x, y, SIZE, SIZE);
    let inv = world.inverse();
    let (oo, dd) = (inv.transform_point3(o), inv.transform_vector3(d));
    let (mut t0, mut t1, mut axis) = (f32::NEG_INFINITY, f32::INFINITY, 0);
    for a in 0..3 {
        let (lo, hi) = ((-H - oo[a]) / dd[a], (H - oo[a]) / dd[a]);
        let (lo, hi) = (lo.min(hi), lo.max(hi));
        if lo > t0 {
            t0 = lo;
            axis = a;
        }
        t1 = t1.min(hi);
    }
    if t0 > t1 || t0 < 0.0 {
        return None;
    }
    let po = oo + dd * t0;
    let mut n = Vec3::ZERO;
    n[axis] = po[axis].signum();
    let edge = (0..3)
        .filter(|a| *a != axis)
        .map(|a| H - po[a].abs())
        .fold(f32::INFINITY, f32::min);
    Some((world.transform_point3(po), po, n, edge))
}

fn material(shader: &str, extras: serde_json::Value, base: Option<TextureRef>) -> Material {
    let mut e = extras.as_object().unwrap().clone();
    e.insert("shader".into(), json!(shader));
    Material {
        name: Some("surface".into()),
        shader: Some(shader.into()),
        extras: e,
        base_texture: base,
        metallic: 0.0,
        roughness: 1.0 - SMOOTHNESS,
        ..Default::default()
    }
}

fn sun() -> DirectionalLight {
    DirectionalLight {
        direction: Vec3::new(-0.3, -1.0, -0.5).normalize(),
        color: Vec3::new(1.0, 0.95, 0.9),
        intensity: 3.0,
    }
}

fn ambient() -> AmbientSh {
    AmbientSh::constant(Vec3::new(0.15, 0.17, 0.2))
}

fn look(eye: Vec3, target: Vec3) -> CameraSetup {
    common::look_at(eye, target, 0.9)
}

/// The HDR frame of `asset` from `camera` under [`sun`] and [`ambient`], shadows `shadows`.
fn render(
    ctx: &engine_render::vk::GpuContext,
    asset: &SceneAsset,
    cameras: &[CameraSetup],
    shadows: ShadowSettings,
) -> Vec<Vec<[f32; 4]>> {
    let scene = asset.main_scene().unwrap();
    let mut r = Renderer::new(ctx, &Pc, asset, scene, Default::default()).unwrap();
    r.lighting.sun = Some(sun());
    r.lighting.shadows[0] = shadows;
    r.lighting.ambient = ambient();
    let settings = FrameSettings {
        width: SIZE,
        height: SIZE,
        background: [0.0; 3],
        read_hdr: true,
        ..Default::default()
    };
    cameras
        .iter()
        .map(|c| r.render(asset, scene, c, &settings).unwrap().hdr.pixels)
        .collect()
}

/// The Lit colour of a point of albedo `albedo`, unit normal `n`, seen along `d`.
fn lit(albedo: Vec3, n: Vec3, d: Vec3, sun_on: bool) -> Vec3 {
    let s = Surface {
        normal: n,
        view: -d,
        color: albedo,
        metallic: 0.0,
        smoothness: SMOOTHNESS,
        occlusion: 1.0,
        fresnel_strength: 1.0,
    };
    let mut light = sun();
    if !sun_on {
        light.intensity = 0.0;
    }
    shade(&s, &light, &ambient(), Vec3::ZERO)
}

/// Relative error of `got` against `want` (floor 0.05, RGBA16F's step included).
fn error(got: [f32; 4], want: Vec3) -> f32 {
    (0..3)
        .map(|c| (got[c] - want[c]).abs() / want[c].max(0.05))
        .fold(0.0, f32::max)
}

/// Two views from opposite corners: every face of the cube is seen by one of them.
fn corners() -> [CameraSetup; 2] {
    [
        look(Vec3::new(1.6, 1.3, 1.9), Vec3::ZERO),
        look(Vec3::new(-1.6, -1.3, -1.9), Vec3::ZERO),
    ]
}

fn cube(m: Material, world: Mat4, textures: Vec<Image>) -> SceneAsset {
    let mut b = SceneBuilder::new("triplanar cube");
    let mut m = m;
    let mut refs: Vec<TextureRef> = textures
        .into_iter()
        .map(|i| b.texture(i, TextureUse::BaseColor))
        .collect();
    if !refs.is_empty() {
        m.base_texture = Some(refs.remove(0));
    }
    for (slot, r) in m.layers.iter_mut().zip(refs) {
        *slot = Some(r);
    }
    let id = b.material(m);
    let mut prim = cuboid(Vec3::splat(H));
    // The triplanar kinds read neither; drop them so the test shows they are not needed.
    prim.uv0 = None;
    prim.tangents = None;
    let g = b.mesh(prim, Some(id));
    b.node(Some(g), world);
    let mut asset = b.build();
    make_nearest(&mut asset);
    asset
}

/// Compares every cube pixel of the two corner views against `want(world point, object point,
/// object normal, ray direction)` (None: not compared); returns (compared, worst error, faces
/// seen).
fn compare(
    frames: &[Vec<[f32; 4]>],
    world: Mat4,
    want: impl Fn(Vec3, Vec3, Vec3, Vec3) -> Option<Vec3>,
) -> (usize, f32, usize) {
    let (mut compared, mut worst) = (0, 0.0f32);
    let mut faces = std::collections::HashSet::new();
    for (frame, camera) in frames.iter().zip(corners()) {
        for y in 0..SIZE {
            for x in 0..SIZE {
                let Some((pw, po, n, edge)) = hit_cube(&camera, world, x, y) else {
                    continue;
                };
                if edge < 0.02 {
                    continue;
                }
                let (_, d) = pixel_ray(&camera, x, y, SIZE, SIZE);
                let Some(w) = want(pw, po, n, d) else {
                    continue;
                };
                worst = worst.max(error(frame[(y * SIZE + x) as usize], w));
                compared += 1;
                faces.insert([n.x as i32, n.y as i32, n.z as i32]);
            }
        }
    }
    (compared, worst, faces.len())
}

#[test]
fn each_face_of_a_cube_shows_its_projection_texel_for_texel() {
    let tex = image(4, 4, palette);
    common::validated(|ctx| {
        let asset = cube(
            material("Triplanar", json!({"sharpness": 4}), None),
            Mat4::IDENTITY,
            vec![tex.clone()],
        );
        let frames = render(ctx, &asset, &corners(), ShadowSettings::none());
        let normal = Mat3::IDENTITY;
        let (n_px, worst, faces) = compare(&frames, Mat4::IDENTITY, |pw, _, n, d| {
            let (tx, ty) = texel_at(pw, n, 0.08)?;
            Some(lit(linear(palette(tx, ty)), normal * n, d, true))
        });
        println!("simple: {n_px} pixels on {faces} faces, worst relative error {worst:.2e}");
        assert_eq!(faces, 6);
        assert!(n_px > 4000, "{n_px}");
        // Measured 4e-3 (half floats, the sRGB decode); a mirrored or transposed face shows
        // another of the sixteen colours (tens of percent).
        assert!(worst < 0.02, "worst {worst}");
    });
}

#[test]
fn a_rotated_cube_blends_the_projections_by_the_normal_and_object_space_rides_along() {
    let tex = image(4, 4, palette);
    // 30° about Y and 20° about X: every face sees two or three projections.
    let rotation = Quat::from_rotation_y(0.52) * Quat::from_rotation_x(0.35);
    let world = Mat4::from_rotation_translation(rotation, Vec3::new(0.1, -0.05, 0.0));
    common::validated(|ctx| {
        for (space, k) in [("world", 4.0f32), ("world", 1.0), ("object", 4.0)] {
            let asset = cube(
                material(
                    "Triplanar",
                    json!({"sharpness": k, "space": space, "scale": 1.0}),
                    None,
                ),
                world,
                vec![tex.clone()],
            );
            let frames = render(ctx, &asset, &corners(), ShadowSettings::none());
            let (n_px, worst, _) = compare(&frames, world, |pw, po, n_obj, d| {
                let n_world = rotation * n_obj;
                let (p, n) = if space == "object" {
                    (po, n_obj)
                } else {
                    (pw, n_world)
                };
                // Each axis's projection is the face rule of the axis face on n's side.
                let w = n.abs().powf(k);
                let w = w / (w.x + w.y + w.z);
                let mut albedo = Vec3::ZERO;
                for a in 0..3 {
                    let mut axis = Vec3::ZERO;
                    axis[a] = if n[a] < 0.0 { -1.0 } else { 1.0 };
                    if w[a] < 1e-4 {
                        continue;
                    }
                    let (tx, ty) = texel_at(p, axis, 0.08)?;
                    albedo += linear(palette(tx, ty)) * w[a];
                }
                Some(lit(albedo, n_world, d, true))
            });
            println!("{space} space, sharpness {k}: {n_px} pixels, worst {worst:.2e}");
            assert!(n_px > 1500, "{space} {k}: {n_px}");
            assert!(worst < 0.02, "{space} {k}: worst {worst}");
        }
    });
}

/// A constant normal map tilted right and down the image: each face's shading is that of the
/// normal right·x + up·y + n·z of the face rule.
#[test]
fn the_normal_mapped_kind_tilts_each_face_by_its_own_tangent_frame() {
    let texel = [190u8, 90, 230, 255];
    let dec = |v: u8| v as f32 / 255.0 * 2.0 - 1.0;
    let tn = Vec3::new(dec(texel[0]), dec(texel[1]), dec(texel[2]));
    let base = Vec3::new(0.6, 0.55, 0.5);
    common::validated(|ctx| {
        let mut b = SceneBuilder::new("normal-mapped cube");
        let map = b.texture(image(2, 2, |_, _| texel), TextureUse::Normal);
        let mut m = material("TriplanarNormal", json!({}), None);
        m.base_color = base.extend(1.0);
        m.normal_texture = Some(map);
        let id = b.material(m);
        let mut prim = cuboid(Vec3::splat(H));
        prim.uv0 = None;
        prim.tangents = None;
        let g = b.mesh(prim, Some(id));
        b.node(Some(g), Mat4::IDENTITY);
        let mut asset = b.build();
        make_nearest(&mut asset);
        let frames = render(ctx, &asset, &corners(), ShadowSettings::none());
        let mapped = |n: Vec3| {
            let (right, up) = face_axes(n);
            (right * tn.x + up * tn.y + n * tn.z).normalize()
        };
        let (n_px, worst, faces) = compare(&frames, Mat4::IDENTITY, |_, _, n, d| {
            Some(lit(base, mapped(n), d, true))
        });
        println!("normal-mapped: {n_px} pixels on {faces} faces, worst {worst:.2e}");
        assert_eq!(faces, 6);
        assert!(worst < 0.02, "worst {worst}");
        // The test can tell a wrong frame: a mirrored tangent on any lit face is far off.
        let mut wrong = 0.0f32;
        for n in [Vec3::X, Vec3::Y, Vec3::Z] {
            let (right, up) = face_axes(n);
            let mirrored = (-right * tn.x + up * tn.y + n * tn.z).normalize();
            let d = -(n + Vec3::splat(0.3)).normalize();
            wrong = wrong.max(
                (lit(base, mirrored, d, true) - lit(base, mapped(n), d, true))
                    .abs()
                    .max_element(),
            );
        }
        assert!(wrong > 0.05, "{wrong}");
    });
}

/// Four quads of one TriplanarEnvironment material painted black, red, green and blue (and a
/// fifth half red): each shows its layer (black the base), the half one the linear mix.
#[test]
fn environment_layers_follow_the_vertex_colour_channels() {
    let colours = [
        [90u8, 80, 70, 255],
        [200, 40, 30, 255],
        [30, 180, 60, 255],
        [40, 60, 210, 255],
    ];
    let paints = [
        Vec4::new(0.0, 0.0, 0.0, 1.0),
        Vec4::new(1.0, 0.0, 0.0, 1.0),
        Vec4::new(0.0, 1.0, 0.0, 1.0),
        Vec4::new(0.0, 0.0, 1.0, 1.0),
        Vec4::new(0.5, 0.0, 0.0, 1.0),
    ];
    common::validated(|ctx| {
        let mut b = SceneBuilder::new("painted");
        let refs: Vec<_> = colours
            .iter()
            .map(|c| b.texture(image(1, 1, |_, _| *c), TextureUse::BaseColor))
            .collect();
        let mut m = material("TriplanarEnvironment", json!({}), Some(refs[0]));
        m.layers = [Some(refs[1]), Some(refs[2]), Some(refs[3])];
        let id = b.material(m);
        for (k, paint) in paints.iter().enumerate() {
            let mut q = ground(0.5);
            q.uv0 = None;
            q.colors = Some(vec![*paint; q.positions.len()]);
            let g = b.mesh(q, Some(id));
            b.node(
                Some(g),
                Mat4::from_translation(Vec3::new(k as f32 * 0.6 - 1.2, 0.0, 0.0)),
            );
        }
        let mut asset = b.build();
        make_nearest(&mut asset);
        let camera = look(Vec3::new(0.0, 3.0, 0.6), Vec3::ZERO);
        let frame = &render(ctx, &asset, &[camera], ShadowSettings::none())[0];
        let layer = colours.map(linear);
        let mut worst = 0.0f32;
        for (k, paint) in paints.iter().enumerate() {
            let albedo = layer[0]
                .lerp(layer[1], paint.x)
                .lerp(layer[2], paint.y)
                .lerp(layer[3], paint.z);
            let centre = Vec3::new(k as f32 * 0.6 - 1.2, 0.0, 0.0);
            let (mut n, mut sum) = (0, 0.0f32);
            for y in 0..SIZE {
                for x in 0..SIZE {
                    let (o, d) = pixel_ray(&camera, x, y, SIZE, SIZE);
                    let p = o + d * (-o.y / d.y);
                    if (p - centre).abs().max_element() > 0.2 {
                        continue;
                    }
                    let e = error(
                        frame[(y * SIZE + x) as usize],
                        lit(albedo, Vec3::Y, d, true),
                    );
                    worst = worst.max(e);
                    sum += e;
                    n += 1;
                }
            }
            assert!(n > 50, "quad {k}: {n} pixels");
            println!(
                "paint {paint}: {n} pixels, mean error {:.2e}",
                sum / n as f32
            );
        }
        assert!(worst < 0.02, "worst {worst}");
    });
}

/// TriplanarVegetation on a cube: the top face is the top layer, the walls the base (their
/// normal is 90° from `up`), and a cube painted red 0 shows the base everywhere.
#[test]
fn vegetation_covers_what_faces_up_where_painted() {
    let (stone, moss) = ([120u8, 110, 100, 255], [50u8, 150, 40, 255]);
    common::validated(|ctx| {
        for paint in [None, Some(0.0f32)] {
            let mut b = SceneBuilder::new("moss");
            let base = b.texture(image(1, 1, |_, _| stone), TextureUse::BaseColor);
            let top = b.texture(image(1, 1, |_, _| moss), TextureUse::BaseColor);
            let mut m = material(
                "TriplanarVegetation",
                json!({"cover": 0.5, "softness": 0.2}),
                Some(base),
            );
            m.layers[0] = Some(top);
            let id = b.material(m);
            let mut prim = cuboid(Vec3::splat(H));
            prim.uv0 = None;
            prim.tangents = None;
            if let Some(r) = paint {
                prim.colors = Some(vec![Vec4::new(r, 1.0, 1.0, 1.0); prim.positions.len()]);
            }
            let g = b.mesh(prim, Some(id));
            b.node(Some(g), Mat4::IDENTITY);
            let mut asset = b.build();
            make_nearest(&mut asset);
            let frames = render(ctx, &asset, &corners(), ShadowSettings::none());
            let (n_px, worst, faces) = compare(&frames, Mat4::IDENTITY, |_, _, n, d| {
                let covered = n.y > 0.5 && paint.is_none();
                Some(lit(linear(if covered { moss } else { stone }), n, d, true))
            });
            println!(
                "vegetation, paint {paint:?}: {n_px} pixels on {faces} faces, worst {worst:.2e}"
            );
            assert_eq!(faces, 6);
            assert!(worst < 0.02, "paint {paint:?}: worst {worst}");
        }
    });
}

/// A triplanar board over a triplanar floor under the shadowed sun: the floor is lit where the
/// ray to the sun is free and ambient-only where the board blocks it (the board casts, the
/// floor receives), except within 5 cm of the shadow's edge.
#[test]
fn triplanar_surfaces_cast_and_receive_sun_shadows() {
    let floor_colour = Vec3::new(0.5, 0.5, 0.5);
    let board_at = Vec3::new(0.0, 0.6, 0.0);
    let board_half = Vec3::new(0.35, 0.03, 0.35);
    common::validated(|ctx| {
        let mut b = SceneBuilder::new("shadowed");
        let mut m = material("Triplanar", json!({}), None);
        m.base_color = floor_colour.extend(1.0);
        let id = b.material(m);
        let g = b.mesh(ground(4.0), Some(id));
        b.node(Some(g), Mat4::IDENTITY);
        let g = b.mesh(cuboid(board_half), Some(id));
        b.node(Some(g), Mat4::from_translation(board_at));
        let asset = b.build();
        // From the side the shadow falls to (the sun shines towards −z), so that the board hides
        // little of it.
        let camera = look(Vec3::new(0.4, 2.4, -2.0), Vec3::new(0.0, 0.0, -0.3));
        let frame = &render(ctx, &asset, &[camera], ShadowSettings::default())[0];
        let to_sun = -sun().direction;
        let blocked = |p: Vec3| {
            // The ray p + t·to_sun against the board's box.
            let (lo, hi) = (board_at - board_half, board_at + board_half);
            let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
            for a in 0..3 {
                let (u, v) = ((lo[a] - p[a]) / to_sun[a], (hi[a] - p[a]) / to_sun[a]);
                t0 = t0.max(u.min(v));
                t1 = t1.min(u.max(v));
            }
            t0 <= t1
        };
        let (mut lit_px, mut shadowed_px, mut worst) = (0, 0, 0.0f32);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let (o, d) = pixel_ray(&camera, x, y, SIZE, SIZE);
                let p = o + d * (-o.y / d.y);
                if p.x.abs() > 1.9 || p.z.abs() > 1.9 {
                    continue;
                }
                // Skip the board itself (pixels whose ray meets it first) and the edge band.
                let (lo, hi) = (board_at - board_half, board_at + board_half);
                let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
                for a in 0..3 {
                    let (u, v) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
                    t0 = t0.max(u.min(v));
                    t1 = t1.min(u.max(v));
                }
                if t0 <= t1 {
                    continue;
                }
                let around = [Vec3::ZERO, Vec3::X, -Vec3::X, Vec3::Z, -Vec3::Z]
                    .map(|o| blocked(p + o * 0.05));
                if around.iter().any(|b| *b != around[0]) {
                    continue;
                }
                let want = lit(floor_colour, Vec3::Y, d, !around[0]);
                worst = worst.max(error(frame[(y * SIZE + x) as usize], want));
                if around[0] {
                    shadowed_px += 1;
                } else {
                    lit_px += 1;
                }
            }
        }
        println!("shadows: {lit_px} lit and {shadowed_px} shadowed pixels, worst {worst:.2e}");
        assert!(shadowed_px > 300 && lit_px > 3000, "{lit_px} {shadowed_px}");
        assert!(worst < 0.03, "worst {worst}");
    });
}

#[test]
fn bad_triplanar_materials_are_a_typed_error_naming_the_material() {
    common::validated(|ctx| {
        for (shader, extras, says) in [
            (
                "Triplanar",
                json!({"sharpness": 0}),
                "`sharpness` must be within",
            ),
            (
                "Triplanar",
                json!({"space": "uv"}),
                "`space` must be one of",
            ),
            (
                "TriplanarNormal",
                json!({"cover": 0.5}),
                "`up`, `cover` and `softness` are read",
            ),
            (
                "TriplanarEnvironment",
                json!({}),
                "TriplanarEnvironment needs a base colour texture",
            ),
        ] {
            let mut b = SceneBuilder::new("bad");
            let id = b.material(material(shader, extras.clone(), None));
            let g = b.mesh(cuboid(Vec3::splat(H)), Some(id));
            b.node(Some(g), Mat4::IDENTITY);
            let asset = b.build();
            let e = common::refused(ctx, &asset);
            common::assert_material_error(&e, "surface", shader, says);
        }
    });
}

/// The golden of the four kinds (tests/goldens/triplanar.png, FLIP; `UPDATE_GOLDENS=1`
/// rewrites it), also the docs' picture (`ALONE_TRIPLANAR_PICTURE=docs/images/triplanar.png`):
/// on a floor under the sun, left to right a Triplanar sphere, a TriplanarNormal box, a
/// TriplanarVegetation sphere (moss on what faces up) and a TriplanarEnvironment box painted
/// through its vertex colours, none with UVs, through the level defaults' post effects.
#[test]
fn golden_of_the_four_triplanar_kinds() {
    let brick = image(8, 8, |x, y| {
        if (x + (y / 2) * 2) % 4 == 0 || y % 2 == 1 && x % 4 == 2 {
            [90, 80, 75, 255]
        } else {
            [150, 70, 50, 255]
        }
    });
    let bumps = image(8, 8, |x, y| {
        let d = |v: u32| if v % 4 < 2 { 168 } else { 88 };
        [d(x), d(y), 230, 255]
    });
    common::validated(|ctx| {
        let mut b = SceneBuilder::new("triplanar picture");
        let floor = b.material(Material {
            base_color: Vec4::new(0.35, 0.34, 0.33, 1.0),
            metallic: 0.0,
            roughness: 0.8,
            ..Default::default()
        });
        let g = b.mesh(ground(6.0), Some(floor));
        b.node(Some(g), Mat4::IDENTITY);
        let brick_ref = b.texture(brick, TextureUse::BaseColor);
        let bumps_ref = b.texture(bumps, TextureUse::Normal);
        let moss = b.texture(
            image(1, 1, |_, _| [60, 150, 50, 255]),
            TextureUse::BaseColor,
        );
        let paints = [[200u8, 60, 40, 255], [40, 180, 70, 255], [40, 70, 210, 255]]
            .map(|c| b.texture(image(1, 1, |_, _| c), TextureUse::BaseColor));
        let kinds = [
            ("Triplanar", json!({"scale": 2.5})),
            ("TriplanarNormal", json!({"scale": 2.5})),
            (
                "TriplanarVegetation",
                json!({"scale": 2.5, "cover": 0.3, "softness": 0.2}),
            ),
            ("TriplanarEnvironment", json!({"scale": 2.5})),
        ];
        for (k, (shader, extras)) in kinds.into_iter().enumerate() {
            let mut m = material(shader, extras, Some(brick_ref));
            match k {
                1 => m.normal_texture = Some(bumps_ref),
                2 => m.layers[0] = Some(moss),
                3 => m.layers = paints.map(Some),
                _ => {}
            }
            let id = b.material(m);
            let mut prim = if k % 2 == 0 {
                engine_core::procedural::uv_sphere(0.32, 48, 24)
            } else {
                cuboid(Vec3::splat(0.28))
            };
            prim.uv0 = None;
            prim.tangents = None;
            if k == 3 {
                // One colour per face: unpainted, red, green, blue, half red, red.
                let faces = [
                    Vec4::new(0.0, 0.0, 0.0, 1.0),
                    Vec4::new(1.0, 0.0, 0.0, 1.0),
                    Vec4::new(0.0, 1.0, 0.0, 1.0),
                    Vec4::new(0.0, 0.0, 1.0, 1.0),
                    Vec4::new(0.5, 0.0, 0.0, 1.0),
                    Vec4::new(1.0, 0.0, 0.0, 1.0),
                ];
                prim.colors = Some((0..prim.positions.len()).map(|v| faces[v / 4]).collect());
            }
            let g = b.mesh(prim, Some(id));
            let y = if k % 2 == 0 { 0.32 } else { 0.28 };
            b.node(
                Some(g),
                Mat4::from_rotation_translation(
                    Quat::from_rotation_y(0.5),
                    Vec3::new(k as f32 * 0.7 - 1.05, y, 0.0),
                ),
            );
        }
        let asset = b.build();
        let mut r = common::renderer(ctx, &asset);
        r.lighting.sun = Some(sun());
        r.lighting.ambient = ambient();
        let camera = common::look_at(Vec3::new(0.0, 1.5, 3.4), Vec3::new(0.0, 0.25, 0.0), 0.8);
        let size = 160;
        let rgb = common::picture(&mut r, &asset, &camera, size, [0.05, 0.06, 0.08], 0.0);
        common::assert_picture("triplanar", "ALONE_TRIPLANAR_PICTURE", &rgb, size);
    });
}
