//! Baked lightmaps against what the geometry says: under an open sky every baked texel of a
//! floor holds π S; under the sun a board's shadow is exactly where the board's footprint is
//! (texel world points found here from the layout, not by the baker); dilation fills the
//! padding and nothing else; the same bytes on any number of threads; an EXR round trip.

use engine_bake::lightmap::{bake, Lightmap};
use engine_bake::uv::{generate, LightmapLayout};
use engine_bake::{BakeScene, Light, Surface, TraceSettings};
use engine_core::math::{Vec2, Vec3};

/// A quad facing +Y (counter-clockwise from above) of half size `h` at height `y`.
fn up_quad(t: &mut Vec<[Vec3; 3]>, c: Vec3, h: f32) {
    let (a, b, cc, d) = (
        c + Vec3::new(-h, 0.0, -h),
        c + Vec3::new(-h, 0.0, h),
        c + Vec3::new(h, 0.0, h),
        c + Vec3::new(h, 0.0, -h),
    );
    t.push([a, b, cc]);
    t.push([a, cc, d]);
}

fn black(n: usize) -> Vec<Surface> {
    vec![
        Surface {
            albedo: Vec3::ZERO,
            emission: Vec3::ZERO,
        };
        n
    ]
}

/// The world point at texel (x, y)'s centre of the triangle that covers it (found here by its
/// barycentric coordinates in the layout), if any.
fn world_at(layout: &LightmapLayout, tris: &[[Vec3; 3]], x: u32, y: u32) -> Option<(usize, Vec3)> {
    let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
    for (t, uv) in layout.uv.iter().enumerate() {
        let Some(uv) = uv else { continue };
        let area = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
        let w0 = (uv[1] - p).perp_dot(uv[2] - p) / area;
        let w1 = (uv[2] - p).perp_dot(uv[0] - p) / area;
        let w2 = 1.0 - w0 - w1;
        if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
            let c = tris[t];
            return Some((t, c[0] * w0 + c[1] * w1 + c[2] * w2));
        }
    }
    None
}

#[test]
fn an_open_sky_puts_pi_s_on_every_texel_and_dilation_fills_the_padding() {
    let mut tris = Vec::new();
    up_quad(&mut tris, Vec3::ZERO, 2.0);
    let sky = Vec3::new(0.2, 0.3, 0.5);
    let scene = BakeScene::new(tris.clone(), black(2), sky).unwrap();
    let layout = generate(&tris, 8.0, 2, 256).unwrap();
    let map = bake(&scene, &tris, &layout, 16, 1, 0, &TraceSettings::default());
    let want = sky * std::f32::consts::PI;
    let chart = &layout.charts[0];
    let (mut baked, mut filled) = (0, 0);
    for y in 0..map.size.y {
        for x in 0..map.size.x {
            let i = (y * map.size.x + x) as usize;
            let inside = x >= chart.min.x
                && y >= chart.min.y
                && x < chart.min.x + chart.size.x
                && y < chart.min.y + chart.size.y;
            match map.state[i] {
                0 => {
                    assert_eq!(map.texels[i], Vec3::ZERO);
                    // Inside the rectangle, only texels more than `padding` from any baked one
                    // stay empty: none, for a square chart.
                    assert!(!inside, "({x}, {y}) left empty inside the chart");
                }
                s => {
                    assert!(inside, "({x}, {y}) written outside the chart");
                    assert!(
                        (map.texels[i] - want).abs().max_element() < 1e-5,
                        "{}",
                        map.texels[i]
                    );
                    if s == 2 {
                        baked += 1;
                        assert!(world_at(&layout, &tris, x, y).is_some());
                    } else {
                        filled += 1;
                    }
                }
            }
        }
    }
    // A 4 m floor at 8 texels/m: 32 x 32 baked, the 2-texel ring round it filled.
    assert_eq!(baked, 32 * 32);
    assert_eq!(filled, 36 * 36 - 32 * 32);
}

#[test]
fn the_suns_shadow_falls_exactly_under_the_board() {
    // A black floor, a black 1 m board 1 m above its centre, the sun straight down.
    let mut tris = Vec::new();
    up_quad(&mut tris, Vec3::ZERO, 2.0);
    up_quad(&mut tris, Vec3::Y, 0.5);
    let lux = Vec3::new(5.0, 4.0, 3.0);
    let scene = BakeScene::new(tris.clone(), black(4), Vec3::ZERO)
        .unwrap()
        .with_lights(vec![Light::Directional {
            direction: Vec3::NEG_Y,
            illuminance: lux,
        }])
        .unwrap();
    let layout = generate(&tris, 8.0, 1, 256).unwrap();
    let map = bake(&scene, &tris, &layout, 4, 1, 0, &TraceSettings::default());
    let (mut shadowed, mut lit) = (0, 0);
    for y in 0..map.size.y {
        for x in 0..map.size.x {
            let i = (y * map.size.x + x) as usize;
            if map.state[i] != 2 {
                continue;
            }
            let (t, p) = world_at(&layout, &tris, x, y).expect("a baked texel is on a triangle");
            let v = map.texels[i];
            if t >= 2 {
                // The board's top: in the sun.
                assert_eq!(v, lux);
                continue;
            }
            // The floor: shadowed exactly under the board (texel centres are never on its
            // edge at this density: they sit at odd multiples of 1/16 m).
            if p.x.abs() < 0.5 && p.z.abs() < 0.5 {
                assert_eq!(v, Vec3::ZERO, "{p} should be in shadow");
                shadowed += 1;
            } else {
                assert_eq!(v, lux, "{p} should be lit");
                lit += 1;
            }
        }
    }
    assert_eq!(shadowed, 8 * 8);
    assert_eq!(lit, 32 * 32 - 8 * 8);
}

#[test]
fn the_same_bytes_on_any_thread_count_and_through_exr() {
    let mut tris = Vec::new();
    up_quad(&mut tris, Vec3::ZERO, 1.0);
    up_quad(&mut tris, Vec3::new(0.0, 0.5, 0.0), 0.25);
    let mut s = black(4);
    for x in &mut s {
        x.albedo = Vec3::splat(0.6);
    }
    let scene = BakeScene::new(tris.clone(), s, Vec3::splat(0.5)).unwrap();
    let layout = generate(&tris, 8.0, 1, 128).unwrap();
    let run = |threads| -> Lightmap {
        bake(
            &scene,
            &tris,
            &layout,
            32,
            9,
            threads,
            &TraceSettings::default(),
        )
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    let dir = std::env::temp_dir().join(format!("alone-lightmap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("lightmap.exr");
    one.to_image().save_exr(&path).unwrap();
    let back = engine_core::image::HdrImage::load_exr(&path).unwrap();
    assert_eq!(back, one.to_image());
    std::fs::remove_dir_all(&dir).ok();
}

/// A grey 4 m floor under a sun straight down, a 1 m board 1 m up shadowing its middle, and a
/// grey sky: the floor's texels hold the exact direct light (E or 0: a sharp edge) plus noisy
/// light from the sky and the board's underside. Denoising at 16 paths comes closer to a
/// 1,024-path reference than the raw 16-path bake (RMS over the floor's texels below 0.6×),
/// and does not blur the shadow's edge: no more texels than raw are off by over a quarter of
/// the lit-to-shadow contrast.
#[test]
fn denoising_cuts_the_noise_and_keeps_the_shadow_edge() {
    use engine_bake::lightmap::{bake_with, Quality};
    let mut t = Vec::new();
    up_quad(&mut t, Vec3::ZERO, 2.0);
    up_quad(&mut t, Vec3::Y, 0.5);
    let grey = vec![
        Surface {
            albedo: Vec3::splat(0.5),
            emission: Vec3::ZERO,
        };
        t.len()
    ];
    let e = 3.0;
    let scene = BakeScene::new(t.clone(), grey, Vec3::splat(0.3))
        .unwrap()
        .with_lights(vec![Light::Directional {
            direction: Vec3::NEG_Y,
            illuminance: Vec3::splat(e),
        }])
        .unwrap();
    let layout = generate(&t, 4.0, 2, 256).unwrap();
    let run = |samples, denoise| {
        let q = Quality {
            samples,
            seed: 5,
            threads: 0,
            denoise,
        };
        bake_with(
            &scene,
            &t,
            &layout,
            q,
            &TraceSettings::default(),
            &|_, _| {},
        )
    };
    let reference = run(1024, false);
    let (raw, smooth) = (run(16, false), run(16, true));
    // The floor's baked texels (its chart: the larger one).
    let floor = layout.charts.iter().max_by_key(|c| c.size.x).unwrap();
    let texels: Vec<usize> = (floor.min.y..floor.min.y + floor.size.y)
        .flat_map(|y| (floor.min.x..floor.min.x + floor.size.x).map(move |x| (y, x)))
        .map(|(y, x)| (y * layout.size.x + x) as usize)
        .filter(|&i| reference.state[i] == 2)
        .collect();
    assert_eq!(texels.len(), 16 * 16);
    let rms = |m: &Lightmap| {
        let s: f32 = texels
            .iter()
            .map(|&i| (m.texels[i].x - reference.texels[i].x).powi(2))
            .sum();
        (s / texels.len() as f32).sqrt()
    };
    let off = |m: &Lightmap| {
        texels
            .iter()
            .filter(|&&i| (m.texels[i].x - reference.texels[i].x).abs() > 0.25 * e)
            .count()
    };
    let (r_raw, r_smooth) = (rms(&raw), rms(&smooth));
    eprintln!(
        "RMS {r_smooth} denoised, {r_raw} raw; off {} and {}",
        off(&smooth),
        off(&raw)
    );
    assert!(
        r_smooth < 0.6 * r_raw,
        "RMS {r_smooth} denoised, {r_raw} raw"
    );
    assert!(
        off(&smooth) <= off(&raw),
        "{} off denoised, {} raw",
        off(&smooth),
        off(&raw)
    );
    // The shadow is still there: the darkest floor texel is in it, under the ambient light.
    let darkest = texels
        .iter()
        .map(|&i| smooth.texels[i].x)
        .fold(f32::MAX, f32::min);
    assert!(darkest < 0.5 * e, "{darkest}");
}
