//! Directional shadows on lavapipe with validation, against an independent ground truth: a
//! CPU ray cast from each pixel's surface point towards the light through the same box. The
//! shadow term of a pixel is measured as the ratio of two renders of the same frame, one with
//! the light's shadows and one without (ambient off), so it does not depend on the BRDF.

mod common;
use common::{context, pixel_ray};
use engine_core::math::{Mat4, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, SceneBuilder};
use engine_core::scene::{Material, SceneAsset};
use engine_render::brdf::AmbientSh;
use engine_render::camera::CameraSetup;
use engine_render::lighting::cascades::{cascades, CascadeBlend};
use engine_render::lighting::punctual::{ShadowMode, ShadowSettings};
use engine_render::profile::Pc;
use engine_render::{FrameSettings, Renderer};

fn look(eye: Vec3, at: Vec3, fov: f32) -> CameraSetup {
    CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, at, Vec3::Y),
        proj: CameraSetup::vulkan_perspective(fov, 1.0, 0.1, 100.0),
        position: eye,
    }
}

/// Slab test in f64: the entry distance of the ray into the box, if it hits.
fn ray_box(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> Option<f64> {
    let (o, d) = (o.as_dvec3(), d.as_dvec3());
    let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
    let mut t0 = f64::NEG_INFINITY;
    let mut t1 = f64::INFINITY;
    for a in 0..3 {
        if d[a].abs() < 1e-12 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
            continue;
        }
        let (a0, a1) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
        t0 = t0.max(a0.min(a1));
        t1 = t1.min(a0.max(a1));
    }
    (t1 >= t0.max(0.0)).then_some(t0)
}

/// 1 m boxes resting on a 20 m ground plane at `xs` along X (one material, grey and rough).
fn boxes_on_plane(xs: &[f32]) -> SceneAsset {
    let mut b = SceneBuilder::new("boxes on plane");
    let m = b.material(Material {
        base_color: Vec4::new(0.8, 0.8, 0.8, 1.0),
        metallic: 0.0,
        roughness: 1.0,
        ..Default::default()
    });
    let g = b.mesh(ground(20.0), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    let c = b.mesh(cuboid(Vec3::splat(0.5)), Some(m));
    for &x in xs {
        b.node(Some(c), Mat4::from_translation(Vec3::new(x, 0.5, 0.0)));
    }
    b.build()
}

/// A box resting on a 20 m ground plane: the scene and the box's corners.
fn box_on_plane() -> (SceneAsset, Vec3, Vec3) {
    let centre = Vec3::new(0.0, 0.5, 0.0);
    (boxes_on_plane(&[0.0]), centre - 0.5, centre + 0.5)
}

/// Luminance of each pixel.
fn luma(px: [f32; 4]) -> f32 {
    0.2126 * px[0] + 0.7152 * px[1] + 0.0722 * px[2]
}

struct Ground {
    /// Per pixel: the ground point it sees (None: the box, or nothing).
    points: Vec<Option<Vec3>>,
}

fn ground_points(camera: &CameraSetup, w: u32, h: u32, lo: Vec3, hi: Vec3) -> Ground {
    ground_points_within(camera, w, h, lo, hi, 9.5)
}

/// `ground_points` on a ground whose half-size is `extent`.
fn ground_points_within(
    camera: &CameraSetup,
    w: u32,
    h: u32,
    lo: Vec3,
    hi: Vec3,
    extent: f32,
) -> Ground {
    let mut points = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (o, d) = pixel_ray(camera, x, y, w, h);
            let t = -o.y / d.y;
            let p = o + d * t;
            let on_ground = t > 0.0 && p.x.abs() < extent && p.z.abs() < extent;
            let blocked = ray_box(o, d, lo, hi).is_some_and(|tb| tb < t as f64);
            points.push((on_ground && !blocked).then_some(p));
        }
    }
    Ground { points }
}

/// The truth: is the ground point `p` in the box's shadow?
fn shadowed(p: Vec3, to_light: Vec3, lo: Vec3, hi: Vec3) -> bool {
    ray_box(p + to_light * 1e-4, to_light, lo, hi).is_some()
}

/// Distance from `p`, measured across the light (in the shadow map's plane, where a texel
/// is a texel), to the nearest point where the truth changes, searched up to `max` (None:
/// farther).
fn edge_distance(p: Vec3, to_light: Vec3, lo: Vec3, hi: Vec3, max: f32) -> Option<f32> {
    let here = shadowed(p, to_light, lo, hi);
    let u = to_light.cross(Vec3::Y).normalize();
    let v = to_light.cross(u);
    let steps = 64;
    for i in 1..=steps {
        let r = max * i as f32 / steps as f32;
        for k in 0..48 {
            let a = k as f32 / 48.0 * std::f32::consts::TAU;
            let q = p + (u * a.cos() + v * a.sin()) * r;
            if shadowed(q, to_light, lo, hi) != here {
                return Some(r);
            }
        }
    }
    None
}

/// The shadow term per pixel: luminance with shadows over luminance without.
fn shadow_terms(
    r: &mut Renderer<'_>,
    asset: &SceneAsset,
    camera: &CameraSetup,
    w: u32,
    h: u32,
) -> (Vec<f32>, Vec<f32>, engine_render::FrameStats) {
    let scene = asset.main_scene().unwrap();
    let settings = FrameSettings {
        width: w,
        height: h,
        background: [0.0; 3],
        ..Default::default()
    };
    let with = r.render(asset, scene, camera, &settings).unwrap();
    let keep = r.lighting.shadows[0];
    r.lighting.shadows[0] = ShadowSettings::none();
    let without = r.render(asset, scene, camera, &settings).unwrap();
    r.lighting.shadows[0] = keep;
    let lit: Vec<f32> = without.hdr.pixels.iter().map(|p| luma(*p)).collect();
    let terms = with
        .hdr
        .pixels
        .iter()
        .zip(&lit)
        .map(|(a, b)| if *b > 1e-3 { luma(*a) / b } else { 1.0 })
        .collect();
    (terms, lit, with.stats)
}

/// The texel size of the cascade the shader reads at `p` (the coarser one where the soft
/// blend mixes two).
fn texel_at(cs: &[engine_render::lighting::cascades::Cascade], fade: f32, p: Vec3) -> f32 {
    let Some(i) = cs
        .iter()
        .position(|c| p.distance_squared(c.center) < c.radius * c.radius)
    else {
        return f32::INFINITY;
    };
    let d2 = p.distance_squared(cs[i].center) / (cs[i].radius * cs[i].radius);
    if d2 > (1.0 - fade) * (1.0 - fade) && i + 1 < cs.len() {
        cs[i + 1].texel
    } else {
        cs[i].texel
    }
}

/// Peter-panning, in metres: the widest gap between the box's base and its shadow — ground the
/// ray-cast truth shadows right beside the base on its shadowed sides (+x, +z: the light travels
/// that way), drawn lit (`terms` ≥ 0.5), and not explained by the outline (more than two texels
/// from a true edge).
fn contact_gap(
    ground: &Ground,
    terms: &[f32],
    to_light: Vec3,
    lo: Vec3,
    hi: Vec3,
    cs: &[engine_render::lighting::cascades::Cascade],
    fade: f32,
) -> f32 {
    let mut gap = 0.0f32;
    for (i, p) in ground.points.iter().enumerate() {
        let Some(p) = *p else { continue };
        if !shadowed(p, to_light, lo, hi) || terms[i] < 0.5 {
            continue;
        }
        let texel = texel_at(cs, fade, p);
        let d = edge_distance(p, to_light, lo, hi, 8.0 * texel).unwrap_or(f32::INFINITY);
        let beside_x = p.x > hi.x && (lo.z..=hi.z).contains(&p.z);
        let beside_z = p.z > hi.z && (lo.x..=hi.x).contains(&p.x);
        if (beside_x || beside_z) && d > 2.0 * texel {
            gap = gap.max((p.x - hi.x).max(p.z - hi.z));
        }
    }
    gap
}

/// A white 3 lux sun shining along `direction` (the shadow settings are the test's).
fn sun(r: &mut Renderer<'_>, direction: Vec3) {
    r.lighting.sun = Some(engine_render::brdf::DirectionalLight {
        direction,
        color: Vec3::ONE,
        intensity: 3.0,
    });
}

fn sun_dir() -> Vec3 {
    Vec3::new(0.6, -1.0, 0.25).normalize()
}

#[test]
fn a_box_on_a_plane_casts_the_ray_cast_shadow_within_a_texel_of_its_edge() {
    let (asset, lo, hi) = box_on_plane();
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        sun(&mut r, sun_dir());
        r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
        let camera = look(Vec3::new(2.6, 2.4, 2.8), Vec3::new(0.6, 0.0, 0.2), 0.8);
        let (w, h) = (128, 128);
        let ground = ground_points(&camera, w, h, lo, hi);
        let to_light = -sun_dir();
        let tile = engine_render::profile::Profile::config(&Pc)
            .shadows
            .directional_tile;
        for mode in [ShadowMode::Hard, ShadowMode::Soft] {
            r.lighting.shadows[0] = ShadowSettings {
                mode,
                ..Default::default()
            };
            let (terms, _, stats) = shadow_terms(&mut r, &asset, &camera, w, h);
            if let Some(dir) = std::env::var_os("ALONE_DEBUG_SHADOWS") {
                let img: Vec<u8> = terms
                    .iter()
                    .map(|t| (t.clamp(0.0, 1.0) * 255.0) as u8)
                    .collect();
                let truth: Vec<u8> = ground
                    .points
                    .iter()
                    .map(|p| match p {
                        Some(p) => {
                            if shadowed(*p, to_light, lo, hi) {
                                0
                            } else {
                                255
                            }
                        }
                        None => 128,
                    })
                    .collect();
                let dir = std::path::PathBuf::from(dir);
                image::save_buffer(
                    dir.join(format!("{mode:?}.png")),
                    &img,
                    w,
                    h,
                    image::ColorType::L8,
                )
                .unwrap();
                image::save_buffer(dir.join("truth.png"), &truth, w, h, image::ColorType::L8)
                    .unwrap();
            }
            println!(
                "{:?} casters {} draws {} tiles {} reused {} variants {:?}",
                stats.passes,
                stats.shadow_casters,
                stats.shadow_draws,
                stats.shadow_tiles_rendered,
                stats.shadow_tiles_reused,
                r.variants()
            );
            assert_eq!((stats.shadowed_lights, stats.cascades), (1, 4));
            let cs = cascades(
                camera.view,
                camera.proj,
                to_light,
                &r.shadow_cascades,
                tile,
                0.1,
            );
            let (mut compared, mut in_shadow, mut worst) = (0, 0, 0.0f32);
            for (i, p) in ground.points.iter().enumerate() {
                let Some(p) = *p else { continue };
                let truth = shadowed(p, to_light, lo, hi);
                let seen = terms[i] < 0.5;
                compared += 1;
                in_shadow += truth as u32;
                if truth != seen {
                    let texel = texel_at(&cs, r.shadow_cascades.cascade_fade, p);
                    let d =
                        edge_distance(p, to_light, lo, hi, 8.0 * texel).unwrap_or(f32::INFINITY);
                    worst = worst.max(d / texel);
                }
            }
            let gap = contact_gap(
                &ground,
                &terms,
                to_light,
                lo,
                hi,
                &cs,
                r.shadow_cascades.cascade_fade,
            );
            // The bound: a texel (rasterisation and the filter's half-way point), plus how far the
            // normal bias shrinks the caster across the light: normal_bias texels × the filter's
            // scale (1 hard; 2.5 for the 5 × 5 tent) × (1 − N·L) of the box's lit faces.
            let settings = r.lighting.shadows[0];
            let filter = if mode == ShadowMode::Hard { 1.0 } else { 2.5 };
            let lit_faces = [Vec3::Y, Vec3::NEG_X, Vec3::NEG_Z];
            let shrink = lit_faces
                .iter()
                .map(|n| 1.0 - n.dot(to_light))
                .fold(0.0f32, f32::max);
            let bound = 1.0 + settings.normal_bias * filter * shrink;
            let texel0 = cs[0].texel;
            println!(
            "{mode:?}: {compared} ground pixels, {in_shadow} in shadow, worst mismatch {worst:.2} \
             texels from the edge (bound {bound:.2}), contact gap {gap:.4} m ({:.2} texels)",
            gap / texel0
        );
            assert!(
                compared > 10000 && in_shadow > 500,
                "{compared} {in_shadow}"
            );
            assert!(
                worst <= bound,
                "{mode:?}: a mismatch {worst} texels from the true edge (bound {bound})"
            );
            // No gap between the box and its shadow beyond the biases' reach (in world units).
            let bias_reach = (settings.depth_bias + settings.normal_bias) * filter * texel0;
            assert!(
                gap <= bias_reach,
                "{mode:?}: a {gap} m gap under the box (bias reach {bias_reach})"
            );
        }
        // The gap measurement's counter-case: a depth bias 20 times the default detaches the
        // shadow from the box (peter-panning); the same measurement must see a gap wider than
        // the default settings' reach. (Its sensitivity, measured: 20x gives a 7 cm gap, 12x
        // none it can see at this resolution — a bias below ~20x the default would pass.)
        let defaults = ShadowSettings::default();
        r.lighting.shadows[0] = ShadowSettings {
            mode: ShadowMode::Hard,
            depth_bias: defaults.depth_bias * 20.0,
            ..defaults
        };
        let (terms, _, _) = shadow_terms(&mut r, &asset, &camera, w, h);
        let cs = cascades(
            camera.view,
            camera.proj,
            to_light,
            &r.shadow_cascades,
            tile,
            0.1,
        );
        let gap = contact_gap(
            &ground,
            &terms,
            to_light,
            lo,
            hi,
            &cs,
            r.shadow_cascades.cascade_fade,
        );
        let default_reach = (defaults.depth_bias + defaults.normal_bias) * cs[0].texel;
        println!("20x depth bias: contact gap {gap:.4} m (default reach {default_reach:.4} m)");
        assert!(
            gap > default_reach,
            "a 20x depth bias must show a gap: {gap} m vs {default_reach} m"
        );
        drop(r);
    });
}

#[test]
fn a_plane_lit_at_80_degrees_has_no_acne() {
    let mut b = SceneBuilder::new("plane");
    let m = b.material(Material {
        roughness: 1.0,
        ..Default::default()
    });
    let g = b.mesh(ground(20.0), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
        let camera = look(Vec3::new(0.0, 3.0, 5.0), Vec3::new(0.0, 0.0, -2.0), 0.9);
        let (w, h) = (128, 128);
        let mut worst = 0.0f32;
        // The defaults at 80° and 60°, hard and soft; then no bias at all, which must show acne
        // (the check can fail).
        for (incidence, mode, db, nb) in [
            (80f32, ShadowMode::Soft, 1.0, 1.0),
            (80.0, ShadowMode::Hard, 1.0, 1.0),
            (60.0, ShadowMode::Soft, 1.0, 1.0),
            (80.0, ShadowMode::Soft, 0.0, 0.0),
        ] {
            let e = (90.0 - incidence).to_radians();
            // Towards the light: elevation 10°, from the side (across the view).
            let to_light = Vec3::new(e.cos() * 0.8, e.sin(), e.cos() * 0.6);
            sun(&mut r, -to_light);
            r.lighting.shadows[0] = ShadowSettings {
                mode,
                depth_bias: db,
                normal_bias: nb,
                ..Default::default()
            };
            let (terms, lit, _) = shadow_terms(&mut r, &asset, &camera, w, h);
            let on_plane: Vec<f32> = terms
                .iter()
                .zip(&lit)
                .filter(|(_, l)| **l > 1e-3)
                .map(|(t, _)| *t)
                .collect();
            let acne = on_plane.iter().filter(|t| **t < 0.9).count() as f32 / on_plane.len() as f32;
            let darkest = on_plane.iter().copied().fold(1.0, f32::min);
            println!(
            "{incidence}° {mode:?} {db} {nb}: {} plane pixels, {:.4}% below 0.9, darkest {darkest:.3}",
            on_plane.len(),
            acne * 100.0
        );
            assert!(on_plane.len() > 8000);
            if db == 0.0 && nb == 0.0 {
                assert!(
                    acne > 0.5,
                    "without bias the plane should shadow itself: {acne}"
                );
            } else {
                worst = worst.max(acne);
            }
        }
        // Measured: 0 pixels below 0.9 (darkest 0.98) with the default biases.
        assert!(worst < 0.001, "self-shadowed fraction {worst}");
        drop(r);
    });
}

/// Per pixel of `camera`'s frame: the cascade a fit to `fit` gives the pixel's ground point
/// and whether it lies in a blend band (None: off the ground or outside every cascade).
fn cascade_map(
    r: &Renderer<'_>,
    ground: &Ground,
    fit: &CameraSetup,
    to_light: Vec3,
) -> Vec<Option<(usize, bool)>> {
    let tile = engine_render::profile::Profile::config(&Pc)
        .shadows
        .directional_tile;
    let s = &r.shadow_cascades;
    let cs = cascades(fit.view, fit.proj, to_light, s, tile, 0.1);
    ground
        .points
        .iter()
        .map(|p| {
            let p = (*p)?;
            let i = cs
                .iter()
                .position(|c| p.distance_squared(c.center) < c.radius * c.radius)?;
            let d2 = p.distance_squared(cs[i].center) / (cs[i].radius * cs[i].radius);
            let band = d2 > (1.0 - s.cascade_fade).powi(2) * 0.98;
            Some((i, band))
        })
        .collect()
}

#[test]
fn stable_cascades_do_not_shimmer_when_the_camera_moves_or_turns() {
    let (asset, lo, hi) = box_on_plane();
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        sun(&mut r, sun_dir());
        r.lighting.shadows[0] = ShadowSettings {
            mode: ShadowMode::Hard,
            ..Default::default()
        };
        r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
        let to_light = -sun_dir();
        let eye = Vec3::new(2.6, 2.4, 2.8);
        let at = Vec3::new(0.6, 0.0, 0.2);
        let observer = look(eye, at, 0.8);
        let (w, h) = (128, 128);
        let ground = ground_points(&observer, w, h, lo, hi);
        let tile = engine_render::profile::Profile::config(&Pc)
            .shadows
            .directional_tile;
        let texel = cascades(
            observer.view,
            observer.proj,
            to_light,
            &r.shadow_cascades,
            tile,
            0.1,
        )[0]
        .texel;
        // The fits: the observer's own; moved by 0.3 texel across the view; turned by 2°.
        let side = (at - eye).cross(Vec3::Y).normalize();
        let moved = look(eye + side * 0.3 * texel, at + side * 0.3 * texel, 0.8);
        let turned = {
            let rot = Mat4::from_rotation_y(2f32.to_radians());
            look(eye, eye + rot.transform_vector3(at - eye), 0.8)
        };
        let mut results = Vec::new();
        for stable in [true, false] {
            r.shadow_cascades.stable = stable;
            r.shadow_camera = Some(observer);
            let (base, _, _) = shadow_terms(&mut r, &asset, &observer, w, h);
            let base_map = cascade_map(&r, &ground, &observer, to_light);
            let mut worst = 0.0f32;
            let mut compared = 0;
            for fit in [moved, turned] {
                r.shadow_camera = Some(fit);
                let (terms, _, _) = shadow_terms(&mut r, &asset, &observer, w, h);
                let map = cascade_map(&r, &ground, &fit, to_light);
                for i in 0..terms.len() {
                    // Static pixels: the same cascade under both fits, outside blend bands.
                    match (base_map[i], map[i]) {
                        (Some((a, false)), Some((b, false))) if a == b => {}
                        _ => continue,
                    }
                    compared += 1;
                    worst = worst.max((terms[i] - base[i]).abs());
                }
            }
            println!("stable {stable}: {compared} static pixels, largest change of the shadow term {worst:.5}");
            assert!(compared > 10000, "{compared}");
            results.push(worst);
        }
        // Snapped: unchanged to float noise; without snapping edges shimmer by tenths.
        assert!(
            results[0] <= 1e-3,
            "stable cascades changed by {}",
            results[0]
        );
        assert!(
            results[1] > 0.05,
            "unstable cascades changed by only {}",
            results[1]
        );
        drop(r);
    });
}

#[test]
fn soft_cascade_blend_leaves_no_seam_and_dither_is_deterministic() {
    // A long thin wall along z: its shadow's edge runs away from the camera across every
    // cascade boundary.
    let mut b = SceneBuilder::new("wall");
    let m = b.material(Material {
        roughness: 1.0,
        ..Default::default()
    });
    let g = b.mesh(ground(80.0), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    let half = Vec3::new(0.05, 1.0, 30.0);
    let c = b.mesh(cuboid(half), Some(m));
    let centre = Vec3::new(0.0, 1.0, -28.0);
    b.node(Some(c), Mat4::from_translation(centre));
    let asset = b.build();
    let (lo, hi) = (centre - half, centre + half);
    let scene = asset.main_scene().unwrap();
    let ctx = context();
    let messages = ctx.validation_messages();
    let mut r = Renderer::new(&ctx, &Pc, &asset, scene, Default::default()).unwrap();
    let to_light = Vec3::new(0.7, 1.0, 0.0).normalize();
    sun(&mut r, -to_light);
    r.lighting.shadows[0] = ShadowSettings::default();
    r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
    // The cascades are fitted to a camera looking along the wall (-z), so their boundaries
    // cross the shadow's edge; the frame is seen from straight above, orthographic, so that
    // an image column is a line of constant world x: along it the true shadow is constant
    // (the wall runs along z), and any step is the renderer's.
    let fit = look(Vec3::new(-0.7, 1.5, 2.0), Vec3::new(-0.7, 1.5, -10.0), 0.8);
    r.shadow_camera = Some(fit);
    let (x0, z0, half_w, half_h) = (-1.35f32, -11.0f32, 0.25f32, 12.0f32);
    let observer = CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(
            Vec3::new(x0, 10.0, z0),
            Vec3::new(x0, 0.0, z0),
            Vec3::NEG_Z,
        ),
        // x across, y flipped (Vulkan), depth 0 at 1 m to 1 at 20 m below the eye.
        proj: Mat4::from_cols(
            Vec4::new(1.0 / half_w, 0.0, 0.0, 0.0),
            Vec4::new(0.0, -1.0 / half_h, 0.0, 0.0),
            Vec4::new(0.0, 0.0, -1.0 / 19.0, 0.0),
            Vec4::new(0.0, 0.0, -1.0 / 19.0, 1.0),
        ),
        position: Vec3::new(x0, 10.0, z0),
    };
    let (w, h) = (32, 256);
    let ground = ground_points_within(&observer, w, h, lo, hi, 39.0);
    let map = cascade_map(&r, &ground, &fit, to_light);
    let mut jumps = Vec::new();
    for blend in [CascadeBlend::Hard, CascadeBlend::Soft, CascadeBlend::Dither] {
        r.shadow_cascades.blend = blend;
        let (terms, _, _) = shadow_terms(&mut r, &asset, &observer, w, h);
        if let Some(dir) = std::env::var_os("ALONE_DEBUG_SHADOWS") {
            let img: Vec<u8> = terms
                .iter()
                .map(|t| (t.clamp(0.0, 1.0) * 255.0) as u8)
                .collect();
            let dir = std::path::PathBuf::from(dir);
            image::save_buffer(
                dir.join(format!("seam-{blend:?}.png")),
                &img,
                w,
                h,
                image::ColorType::L8,
            )
            .unwrap();
            let cm: Vec<u8> = map
                .iter()
                .map(|m| m.map_or(0, |(i, b)| 60 + 60 * i as u8 + if b { 20 } else { 0 }))
                .collect();
            image::save_buffer(dir.join("seam-map.png"), &cm, w, h, image::ColorType::L8).unwrap();
        }
        // Along each column: the largest change of the shadow term between neighbours in
        // different cascades, and between neighbours in the same one.
        let (mut across, mut within) = (0.0f32, 0.0f32);
        for y in 0..h - 1 {
            for x in 0..w {
                let (i, j) = ((y * w + x) as usize, ((y + 1) * w + x) as usize);
                let (Some((a, _)), Some((b, _))) = (map[i], map[j]) else {
                    continue;
                };
                let d = (terms[i] - terms[j]).abs();
                if a != b {
                    across = across.max(d);
                } else {
                    within = within.max(d);
                }
            }
        }
        println!(
            "{blend:?}: largest step across a cascade boundary {across:.3}, within one {within:.3}"
        );
        jumps.push((across, within));
        if blend == CascadeBlend::Dither {
            let (again, _, _) = shadow_terms(&mut r, &asset, &observer, w, h);
            assert_eq!(again, terms, "dither must be the same for the same frame");
        }
    }
    drop(r);
    drop(ctx);
    assert_eq!(messages.take(), Vec::<String>::new());
    // Measured (pc: 1024² tiles, 5 × 5 tent): Hard steps by 0.32 at a boundary (the penumbra
    // widens with the texel) and 0.001 elsewhere; Soft spreads the change over its band: no
    // step above 0.1 anywhere, across a boundary or not.
    let [(hard, hard_within), (soft, soft_within), _] = jumps[..] else {
        unreachable!()
    };
    assert!(
        hard > 0.2 && hard_within < 0.01,
        "the hard seam: {hard} / {hard_within}"
    );
    assert!(
        soft <= 0.1 && soft_within <= 0.1,
        "a soft seam: {soft} / {soft_within}"
    );
}

#[test]
fn shadows_cost_nothing_unless_used_and_unchanged_tiles_are_not_drawn_again() {
    let (asset, _, _) = box_on_plane();
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let camera = look(Vec3::new(2.6, 2.4, 2.8), Vec3::new(0.6, 0.0, 0.2), 0.8);
        let settings = FrameSettings {
            width: 64,
            height: 64,
            ..Default::default()
        };
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        // The scene has no light: the default sun, which casts no shadow.
        assert_eq!(r.lighting.shadows[0].mode, ShadowMode::None);
        let f = r.render(&asset, scene, &camera, &settings).unwrap();
        let shadow_variants = |r: &Renderer<'_>| {
            r.variants()
                .iter()
                .filter(|(file, k)| {
                    *file == "shaders/shadow_caster.wgsl"
                        || k.has(engine_render::material::variant::Keyword::Shadows)
                })
                .count()
        };
        assert!(!f.stats.passes.contains(&"shadows"));
        assert_eq!((f.stats.cascades, f.stats.shadow_atlas_bytes), (0, 0));
        assert_eq!(shadow_variants(&r), 0);
        let before = f.stats.memory.render_targets;
        // Shadows on: one atlas of 4 × 1024² D32 tiles, the caster and one shadowed Lit variant.
        r.lighting.shadows[0] = ShadowSettings::default();
        let first = r.render(&asset, scene, &camera, &settings).unwrap();
        assert!(first.stats.passes.contains(&"shadows"));
        assert_eq!(first.stats.shadow_atlas_bytes, 4 * 1024 * 1024 * 4);
        assert!(first.stats.memory.render_targets >= before + first.stats.shadow_atlas_bytes);
        assert_eq!(shadow_variants(&r), 2);
        assert_eq!(
            (
                first.stats.shadow_tiles_rendered,
                first.stats.shadow_tiles_reused
            ),
            (4, 0)
        );
        // Nothing moved: no tile is drawn and the pass is not even added; the image is the same.
        let second = r.render(&asset, scene, &camera, &settings).unwrap();
        assert_eq!(
            (
                second.stats.shadow_tiles_rendered,
                second.stats.shadow_tiles_reused
            ),
            (0, 4)
        );
        assert!(!second.stats.passes.contains(&"shadows"));
        assert_eq!(second.ldr, first.ldr);
        // The box moves: the tiles it casts into are drawn again and the shadow follows.
        let mut moved = scene.clone();
        let node = moved
            .nodes
            .iter()
            .position(|n| n.world.w_axis.y > 0.4)
            .unwrap();
        moved.nodes[node].world = Mat4::from_translation(Vec3::new(0.3, 0.5, 0.0));
        let third = r.render(&asset, &moved, &camera, &settings).unwrap();
        assert!(third.stats.shadow_tiles_rendered >= 1);
        assert_eq!(
            third.stats.shadow_tiles_rendered + third.stats.shadow_tiles_reused,
            4
        );
        assert_ne!(third.ldr, first.ldr);
        // The light turns off its shadows again: nothing of them is drawn or read.
        r.lighting.shadows[0] = ShadowSettings::none();
        let off = r.render(&asset, &moved, &camera, &settings).unwrap();
        assert!(!off.stats.passes.contains(&"shadows"));
        assert_eq!(off.stats.cascades, 0);
        // Once no frame in flight can read it, the atlas is freed.
        let mut last = off;
        for _ in 0..3 {
            last = r.render(&asset, &moved, &camera, &settings).unwrap();
        }
        assert_eq!(last.stats.shadow_atlas_bytes, 0);
        assert_eq!(last.stats.memory.render_targets, before);
        drop(r);
    });
}

/// Spot and point light shadows of the box against the ray cast towards the light's
/// position; for the point light the ground spans several cube faces (their edges run under
/// the light along |x| = |y| and |z| = |y|), and no unoccluded pixel may be darkened (a seam).
#[test]
fn spot_and_point_shadows_match_the_ray_cast_and_cube_faces_do_not_seam() {
    use engine_render::lighting::punctual::{Cone, PunctualLight};
    let (asset, lo, hi) = box_on_plane();
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        r.lighting.sun = None;
        r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
        let camera = look(Vec3::new(0.5, 4.5, 4.5), Vec3::new(0.5, 0.0, 0.3), 1.0);
        let (w, h) = (128, 128);
        let ground = ground_points(&camera, w, h, lo, hi);
        let unit_tile = engine_render::profile::Profile::config(&Pc)
            .shadows
            .unit_tile;
        let position = Vec3::new(-0.8, 1.6, -0.6);
        let spot = PunctualLight {
            node: 0,
            position,
            direction: (Vec3::new(0.6, 0.0, 0.5) - position).normalize(),
            color: Vec3::ONE,
            intensity: 30.0,
            range: Some(12.0),
            cone: Some(Cone {
                inner: 0.5,
                outer: 0.8,
            }),
            shadows: ShadowSettings::default(),
            mask: None,
        };
        let point = PunctualLight {
            cone: None,
            direction: Vec3::ZERO,
            ..spot.clone()
        };
        for light in [spot, point.clone()] {
            let kind = if light.cone.is_some() {
                "spot"
            } else {
                "point"
            };
            let units = light.units();
            r.lights = vec![light.clone()];
            let scene = asset.main_scene().unwrap();
            let settings = FrameSettings {
                width: w,
                height: h,
                background: [0.0; 3],
                ..Default::default()
            };
            let with = r.render(&asset, scene, &camera, &settings).unwrap();
            assert_eq!(
                (with.stats.shadow_units_used, with.stats.shadow_units_asked),
                (units, units)
            );
            assert!(with.stats.passes.contains(&"shadow units"));
            assert_eq!(with.stats.cascades, 0, "no sun: no cascade");
            r.lights[0].shadows = ShadowSettings::none();
            let without = r.render(&asset, scene, &camera, &settings).unwrap();
            // The tangent of the unit's half field of view: the cone's (widened a little) or 45°.
            let tan = light.cone.map_or(1.0, |c| c.outer.tan()) * 1.02;
            let (mut compared, mut in_shadow, mut worst, mut darkest_open) = (0, 0, 0.0f32, 1.0f32);
            for (i, p) in ground.points.iter().enumerate() {
                let Some(p) = *p else { continue };
                let (a, b) = (luma(with.hdr.pixels[i]), luma(without.hdr.pixels[i]));
                if b < 1e-3 {
                    continue;
                }
                let term = a / b;
                let to = position - p;
                let dist = to.length();
                let truth = ray_box(p + to / dist * 1e-4, to / dist, lo, hi)
                    .is_some_and(|t| (t as f32) < dist);
                compared += 1;
                in_shadow += truth as u32;
                let texel = 2.0 * dist * tan / unit_tile as f32;
                // Across the ray, in texels of the unit at this distance, to where the truth
                // changes (searched up to 8 texels).
                let edge = || {
                    let dir = to / dist;
                    let u = dir.cross(Vec3::Y).normalize();
                    let v = dir.cross(u);
                    for step in 1..=64 {
                        let rr = 8.0 * texel * step as f32 / 64.0;
                        for k in 0..48 {
                            let an = k as f32 / 48.0 * std::f32::consts::TAU;
                            let q = p + (u * an.cos() + v * an.sin()) * rr;
                            let tq = position - q;
                            let hit = ray_box(q + tq.normalize() * 1e-4, tq.normalize(), lo, hi)
                                .is_some_and(|t| (t as f32) < tq.length());
                            if hit != truth {
                                return rr / texel;
                            }
                        }
                    }
                    f32::INFINITY
                };
                if truth != (term < 0.5) {
                    worst = worst.max(edge());
                }
                // Unoccluded and more than 4 texels from every shadow edge: fully lit (a seam
                // between cube faces, or acne, would darken it).
                if !truth && term < 0.98 && edge() > 4.0 {
                    darkest_open = darkest_open.min(term);
                }
            }
            println!(
            "{kind}: {compared} lit ground pixels, {in_shadow} in shadow, worst mismatch {worst:.2} texels, darkest open ground {darkest_open:.4}"
        );
            assert!(compared > 4000 && in_shadow > 300, "{compared} {in_shadow}");
            // A texel plus the soft filter's normal-bias shrink (2.5 texels at most).
            assert!(
                worst <= 3.5,
                "{kind}: a mismatch {worst} texels from the true edge"
            );
            assert!(
                darkest_open > 0.98,
                "{kind}: open ground darkened to {darkest_open}"
            );
            r.lights[0].shadows = ShadowSettings::default();
        }
        // Three shadowed point lights ask for 18 units: the two most important get 12, the third
        // is drawn unshadowed; the next frame keeps the assignment and redraws no unit.
        r.lights = (0..3)
            .map(|k| PunctualLight {
                position: Vec3::new(-1.0 + k as f32, 1.6, -0.6),
                intensity: 10.0 + 10.0 * k as f32,
                ..point.clone()
            })
            .collect();
        let settings = FrameSettings {
            width: 64,
            height: 64,
            ..Default::default()
        };
        let a = r.render(&asset, scene, &camera, &settings).unwrap();
        assert_eq!(
            (a.stats.shadow_units_used, a.stats.shadow_units_asked),
            (12, 18)
        );
        assert_eq!(a.stats.shadowed_lights, 2);
        let b = r.render(&asset, scene, &camera, &settings).unwrap();
        assert_eq!(
            (b.stats.unit_tiles_rendered, b.stats.unit_tiles_reused),
            (0, 12)
        );
        assert_eq!(b.ldr, a.ldr);
        drop(r);
    });
}

/// Only objects a light holding shadow units reaches are drawn with the units' variant (an
/// object lit only by unshadowed lights must not pay for unit lookups), and in a cluster that
/// lists lights with and without units each keeps its own shadow.
#[test]
fn only_objects_a_light_with_units_reaches_look_units_up() {
    use engine_render::lighting::punctual::PunctualLight;
    use engine_render::material::variant::Keyword;
    let asset = boxes_on_plane(&[0.0, 6.0]);
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        r.lighting.sun = None;
        // A shadowed point light over the first box, an unshadowed one over the second; each
        // range (3 m) reaches the ground and its own box only (the boxes are 6 m apart).
        let light = |x: f32, shadows: ShadowSettings| PunctualLight {
            node: 0,
            position: Vec3::new(x, 1.6, -1.0),
            direction: Vec3::ZERO,
            color: Vec3::ONE,
            intensity: 20.0,
            range: Some(3.0),
            cone: None,
            shadows,
            mask: None,
        };
        r.lights = vec![
            light(0.0, ShadowSettings::default()),
            light(6.0, ShadowSettings::none()),
        ];
        let camera = look(Vec3::new(3.0, 6.0, 8.0), Vec3::new(3.0, 0.0, 0.0), 1.0);
        let settings = FrameSettings {
            width: 64,
            height: 64,
            ..Default::default()
        };
        let f = r.render(&asset, scene, &camera, &settings).unwrap();
        assert_eq!(f.stats.shadow_units_used, 6);
        let lit = |units: bool| {
            r.variants().iter().any(|(file, k)| {
                file.ends_with("lit.wgsl")
                    && k.has(Keyword::AdditionalLights)
                    && k.has(Keyword::UnitShadows) == units
            })
        };
        // The ground and the first box with units, the second box without.
        assert!(lit(true), "{:?}", r.variants());
        assert!(lit(false), "{:?}", r.variants());
        // Where a light with units and one without both reach (the unshadowed one listed
        // first, so the cluster lists must reorder them), the frame is the sum of the two
        // lights' frames (ambient off): each light keeps its own shadow.
        r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
        let settings = FrameSettings {
            background: [0.0; 3],
            ..settings
        };
        let near = light(1.0, ShadowSettings::none());
        let shadowed = light(0.0, ShadowSettings::default());
        let mut hdr = |lights: Vec<PunctualLight>| {
            r.lights = lights;
            r.render(&asset, scene, &camera, &settings)
                .unwrap()
                .hdr
                .pixels
        };
        let both = hdr(vec![near.clone(), shadowed.clone()]);
        let (a, b) = (hdr(vec![near]), hdr(vec![shadowed.clone()]));
        let unshadowed = hdr(vec![PunctualLight {
            shadows: ShadowSettings::none(),
            ..shadowed
        }]);
        let mut in_shadow = 0;
        for i in 0..both.len() {
            for c in 0..3 {
                let sum = a[i][c] + b[i][c];
                assert!(
                    (both[i][c] - sum).abs() <= 2e-3 * sum + 1e-5,
                    "pixel {i}: {} against {} + {}",
                    both[i][c],
                    a[i][c],
                    b[i][c]
                );
            }
            in_shadow += (b[i][1] < 0.5 * unshadowed[i][1]) as u32;
        }
        // (The box's shadow is in the frame: the sum is not trivially the unshadowed one.)
        assert!(in_shadow > 50, "{in_shadow}");
        drop(r);
    });
}

#[test]
fn the_switch_profile_draws_fewer_smaller_cascades_and_units_with_the_same_16() {
    use engine_render::lighting::punctual::PunctualLight;
    use engine_render::profile::{Profile, Switch};
    let (asset, _, _) = box_on_plane();
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let camera = look(Vec3::new(2.6, 2.4, 2.8), Vec3::new(0.6, 0.0, 0.2), 0.8);
        let settings = FrameSettings {
            width: 64,
            height: 64,
            ..Default::default()
        };
        let mut bytes = Vec::new();
        for profile in [&Pc as &dyn Profile, &Switch] {
            let cfg = profile.config().shadows;
            let mut r = Renderer::new(ctx, profile, &asset, scene, Default::default()).unwrap();
            sun(&mut r, sun_dir());
            r.lighting.shadows[0] = ShadowSettings::default();
            r.lights = vec![PunctualLight {
                node: 0,
                position: Vec3::new(-0.8, 1.6, -0.6),
                direction: Vec3::ZERO,
                color: Vec3::ONE,
                intensity: 20.0,
                range: Some(10.0),
                cone: None,
                shadows: ShadowSettings::default(),
                mask: None,
            }];
            let f = r.render(&asset, scene, &camera, &settings).unwrap();
            assert_eq!(f.stats.cascades, cfg.cascades, "{}", profile.name());
            assert_eq!(f.stats.shadow_units_used, 6);
            // Cascade tiles in a grid as square as it gets, plus the 4 × 4 units, D32.
            let (cols, rows) = match cfg.cascades {
                1 => (1, 1),
                2 => (2, 1),
                _ => (2, 2),
            };
            let sun = (cols * rows * cfg.directional_tile * cfg.directional_tile * 4) as u64;
            let units = (16 * cfg.unit_tile * cfg.unit_tile * 4) as u64;
            assert_eq!(
                f.stats.shadow_atlas_bytes,
                sun + units,
                "{}",
                profile.name()
            );
            bytes.push(f.stats.shadow_atlas_bytes);
        }
        // pc: 16 MiB + 16 MiB; switch: 2 MiB + 4 MiB.
        assert_eq!(bytes, [32 << 20, 6 << 20]);
    });
}

#[test]
fn alpha_clipped_casters_cast_the_shadow_of_what_they_draw() {
    use engine_core::scene::{AlphaMode, Image, TextureUse};
    // A 2 m square 1 m above the ground, its texture a 2 × 2 checker of opaque and clear
    // quarters (alpha test at 0.5), under a sun straight down: the ground under the clear
    // quarters is lit.
    let mut b = SceneBuilder::new("checker");
    let plain = b.material(Material {
        roughness: 1.0,
        ..Default::default()
    });
    let g = b.mesh(ground(20.0), Some(plain));
    b.node(Some(g), Mat4::IDENTITY);
    let mut pixels = Vec::new();
    for y in 0..8u32 {
        for x in 0..8u32 {
            let opaque = (x < 4) == (y < 4);
            pixels.extend_from_slice(&[200, 200, 200, if opaque { 255 } else { 0 }]);
        }
    }
    let tex = b.texture(
        Image {
            source: "checker".into(),
            width: 8,
            height: 8,
            pixels,
        },
        TextureUse::BaseColor,
    );
    let clipped = b.material(Material {
        base_texture: Some(tex),
        alpha_mode: AlphaMode::Mask,
        alpha_cutoff: 0.5,
        roughness: 1.0,
        ..Default::default()
    });
    let q = b.mesh(ground(2.0), Some(clipped));
    b.node(Some(q), Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0)));
    let asset = b.build();
    let scene = asset.main_scene().unwrap();
    common::validated(|ctx| {
        let mut r = Renderer::new(ctx, &Pc, &asset, scene, Default::default()).unwrap();
        sun(&mut r, Vec3::NEG_Y);
        r.lighting.shadows[0] = ShadowSettings {
            mode: ShadowMode::Hard,
            ..Default::default()
        };
        r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
        let camera = look(Vec3::new(0.0, 4.0, 3.0), Vec3::ZERO, 0.9);
        let (w, h) = (128, 128);
        let (terms, _, stats) = shadow_terms(&mut r, &asset, &camera, w, h);
        assert_eq!(stats.shadow_casters, 2);
        let tile = engine_render::profile::Profile::config(&Pc)
            .shadows
            .directional_tile;
        let cs = cascades(
            camera.view,
            camera.proj,
            Vec3::Y,
            &r.shadow_cascades,
            tile,
            0.1,
        );
        // The truth: straight up from a ground point, the square's texel there is opaque.
        let opaque_above =
            |p: Vec3| p.x.abs() < 1.0 && p.z.abs() < 1.0 && (p.x < 0.0) == (p.z < 0.0);
        let (mut lit_holes, mut shadowed_quarters, mut worst) = (0, 0, 0.0f32);
        for y in 0..h {
            for x in 0..w {
                let (o, d) = pixel_ray(&camera, x, y, w, h);
                // Seen through the square's plane at y = 1 inside it: not a ground pixel.
                let t1 = (1.0 - o.y) / d.y;
                let q = o + d * t1;
                if q.x.abs() < 1.0 && q.z.abs() < 1.0 {
                    continue;
                }
                let p = o + d * (-o.y / d.y);
                let i = (y * w + x) as usize;
                let truth = opaque_above(p);
                let seen = terms[i] < 0.5;
                if p.x.abs() < 1.0 && p.z.abs() < 1.0 {
                    if truth && seen {
                        shadowed_quarters += 1;
                    }
                    if !truth && !seen {
                        lit_holes += 1;
                    }
                }
                if truth != seen {
                    // Distance to the nearest checker edge (x = 0, z = 0, |x| = 1, |z| = 1).
                    let edge = [
                        p.x.abs(),
                        p.z.abs(),
                        (p.x.abs() - 1.0).abs(),
                        (p.z.abs() - 1.0).abs(),
                    ]
                    .into_iter()
                    .fold(f32::INFINITY, f32::min);
                    worst = worst.max(edge / texel_at(&cs, r.shadow_cascades.cascade_fade, p));
                }
            }
        }
        println!("alpha-clipped caster: {shadowed_quarters} pixels under opaque quarters shadowed, {lit_holes} under clear ones lit, worst mismatch {worst:.2} texels from an edge");
        assert!(
            shadowed_quarters > 300 && lit_holes > 300,
            "{shadowed_quarters} {lit_holes}"
        );
        assert!(
            worst <= 2.0,
            "a mismatch {worst} texels from the checker's edges"
        );
        drop(r);
    });
}

/// A profile from outside the crate, as a porter would write one: pc's configuration with the
/// directional shadows' fit replaced (one tile over every caster).
struct SmallLevel;

impl engine_render::profile::Profile for SmallLevel {
    fn name(&self) -> &'static str {
        "small level"
    }
    fn config(&self) -> engine_render::profile::RenderConfig {
        engine_render::profile::Profile::config(&Pc)
    }
    fn shadow_fit(
        &self,
        _: &engine_render::profile::RenderConfig,
    ) -> std::sync::Arc<dyn engine_render::lighting::cascades::ShadowFit> {
        std::sync::Arc::new(engine_render::lighting::cascades::WholeScene)
    }
}

#[test]
fn a_profile_replaces_the_shadow_fit_and_a_whole_scene_tile_is_drawn_once() {
    use engine_render::lighting::cascades::{FitInput, ShadowFit, WholeScene};
    let (asset, lo, hi) = box_on_plane();
    let scene = asset.main_scene().unwrap();
    let to_light = -sun_dir();
    let tile = engine_render::profile::Profile::config(&Pc)
        .shadows
        .directional_tile;
    // The casters' sphere, from the geometry: the 20 m ground's half-diagonal holds the
    // ground and the box on it; so one texel is 2R / tile.
    let radius = 10.0 * std::f32::consts::SQRT_2;
    let texel = 2.0 * radius / tile as f32;
    common::validated(|ctx| {
        let mut r = Renderer::new(ctx, &SmallLevel, &asset, scene, Default::default()).unwrap();
        assert_eq!(r.shadow_fit.name(), "whole scene");
        sun(&mut r, sun_dir());
        r.lighting.ambient = AmbientSh::constant(Vec3::ZERO);
        r.lighting.shadows[0] = ShadowSettings {
            mode: ShadowMode::Hard,
            ..Default::default()
        };
        let camera = look(Vec3::new(2.6, 2.4, 2.8), Vec3::new(0.6, 0.0, 0.2), 0.8);
        let (w, h) = (128, 128);
        let ground = ground_points(&camera, w, h, lo, hi);
        let (terms, _, stats) = shadow_terms(&mut r, &asset, &camera, w, h);
        assert_eq!((stats.shadowed_lights, stats.cascades), (1, 1));
        // The fit the renderer used is the one over that sphere (the same texel).
        let settings = r.shadow_cascades;
        let fit = WholeScene.fit(&FitInput {
            view: camera.view,
            proj: camera.proj,
            to_light,
            settings: &settings,
            tile,
            pull_back: r.lighting.shadows[0].near_plane,
            casters: Some((Vec3::ZERO, radius)),
        });
        assert_eq!(fit.len(), 1);
        assert!((fit[0].texel - texel).abs() < 1e-6, "{}", fit[0].texel);
        let (mut compared, mut in_shadow, mut worst) = (0, 0, 0.0f32);
        for (i, p) in ground.points.iter().enumerate() {
            let Some(p) = *p else { continue };
            let truth = shadowed(p, to_light, lo, hi);
            compared += 1;
            in_shadow += truth as u32;
            if truth != (terms[i] < 0.5) {
                let d = edge_distance(p, to_light, lo, hi, 8.0 * texel).unwrap_or(f32::INFINITY);
                worst = worst.max(d / texel);
            }
        }
        // The same bound as the view-fitted test's, hard filter: a texel plus the normal
        // bias's shrink of the box's lit faces.
        let shrink = [Vec3::Y, Vec3::NEG_X, Vec3::NEG_Z]
            .iter()
            .map(|n| 1.0 - n.dot(to_light))
            .fold(0.0f32, f32::max);
        let bound = 1.0 + r.lighting.shadows[0].normal_bias * shrink;
        println!(
            "whole-scene fit: {compared} ground pixels, {in_shadow} in shadow, worst mismatch \
             {worst:.2} texels of {texel:.4} m (bound {bound:.2})"
        );
        assert!(
            compared > 10000 && in_shadow > 300,
            "{compared} {in_shadow}"
        );
        assert!(worst <= bound, "a mismatch {worst} texels from the edge");

        // The camera moves and turns: the whole-scene tile is not drawn again; the engine's
        // view-fitted cascades are.
        let settings = FrameSettings {
            width: 64,
            height: 64,
            background: [0.0; 3],
            ..Default::default()
        };
        let moved = look(Vec3::new(3.4, 2.0, 1.5), Vec3::new(0.0, 0.3, -0.5), 0.8);
        let frames = |r: &mut Renderer<'_>| {
            let a = r.render(&asset, scene, &camera, &settings).unwrap().stats;
            let b = r.render(&asset, scene, &moved, &settings).unwrap().stats;
            (
                a.shadow_tiles_rendered + a.shadow_tiles_reused,
                b.shadow_tiles_rendered,
                b.shadow_tiles_reused,
            )
        };
        let whole = frames(&mut r);
        r.shadow_fit = std::sync::Arc::new(engine_render::lighting::cascades::ViewCascades);
        let view = frames(&mut r);
        println!("tiles (first frame's, then drawn and reused after the move): whole scene {whole:?}, view cascades {view:?}");
        assert_eq!(whole, (1, 0, 1));
        assert_eq!(view.0, 4);
        assert!(view.1 >= 1, "{view:?}");
    });
}
