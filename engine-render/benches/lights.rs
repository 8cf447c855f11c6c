//! CPU cost of the light work a frame does before any pass, for 9 and 64 lights: which lights
//! reach each object of the design's §9 reference layout (400 boxes and 48 spheres;
//! `reaches_box`, as the draw list does), the clusters' light lists at 640×360
//! (`light_tiles`), and the 16 shadow units' importance and assignment (what a shadowed
//! frame does, `frame/shadow_plan.rs`). `cargo bench -p engine-render --bench lights`. Medians of 21 timed runs after 5
//! warm-up runs, with [min–max]. The correctness of each step is in the unit tests (brute
//! force: box distances, points seen at pixels).

use std::time::Instant;

use engine_core::math::Vec3;
use engine_render::camera::{CameraSetup, Frustum};
use engine_render::lighting::punctual::{Cone, PunctualLight, ShadowSettings};
use engine_render::lighting::shadow_units::{importance, ShadowUnits, UnitRequest};

/// The reference layout's object boxes: a 20 × 20 grid of 0.8 m boxes 2 m apart, and 48
/// spheres of 0.5 m above them.
fn boxes() -> Vec<(Vec3, Vec3)> {
    let mut out = Vec::new();
    for i in 0..20 {
        for j in 0..20 {
            let c = Vec3::new(i as f32 * 2.0 - 19.0, 0.4, j as f32 * 2.0 - 19.0);
            out.push((c - 0.4, c + 0.4));
        }
    }
    for k in 0..48 {
        let a = k as f32 / 48.0 * std::f32::consts::TAU;
        let c = Vec3::new(a.cos() * 12.0, 1.5, a.sin() * 12.0);
        out.push((c - 0.5, c + 0.5));
    }
    out
}

fn lights(n: usize) -> Vec<PunctualLight> {
    (0..n)
        .map(|k| {
            let f = k as f32;
            PunctualLight {
                node: k,
                position: Vec3::new((f * 2.4).sin() * 16.0, 2.5, (f * 1.3).cos() * 16.0),
                direction: if k % 3 == 0 { Vec3::NEG_Y } else { Vec3::ZERO },
                color: Vec3::ONE,
                intensity: 50.0 + f,
                range: Some(6.0),
                cone: (k % 3 == 0).then_some(Cone {
                    inner: 0.4,
                    outer: 0.7,
                }),
                shadows: ShadowSettings::default(),
                mask: None,
            }
        })
        .collect()
}

fn spread(v: &mut [f64]) -> String {
    v.sort_by(f64::total_cmp);
    format!("{:.1} [{:.1}–{:.1}]", v[v.len() / 2], v[0], v[v.len() - 1])
}

fn main() {
    let objects = boxes();
    let eye = Vec3::new(0.0, 12.0, 28.0);
    let camera = CameraSetup {
        view: engine_core::math::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::Y),
        proj: CameraSetup::vulkan_perspective(0.9, 16.0 / 9.0, 0.1, 200.0),
        position: eye,
    };
    let frustum = Frustum::from_clip(camera.proj * camera.view);
    println!("| lights | objects | object reach µs (median [min–max]) | lights per object (mean) | clusters µs (640×360, 16 slices) | lights per non-empty cluster (mean) | importance + unit assignment µs | units asked / used |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for n in [9usize, 64] {
        let ls = lights(n);
        let (mut lists, mut tiles, mut units) = (Vec::new(), Vec::new(), Vec::new());
        let mut allocator = ShadowUnits::new();
        let mut last = None;
        for run in 0..26 {
            let t = Instant::now();
            let mut total = 0usize;
            for (min, max) in &objects {
                total += ls
                    .iter()
                    .filter(|l| std::hint::black_box(l.reaches_box(*min, *max)))
                    .count();
            }
            let a = t.elapsed().as_secs_f64() * 1e6;
            let t = Instant::now();
            let grid = std::hint::black_box(engine_render::lighting::tiles::light_tiles(
                &ls,
                &[],
                camera.view,
                camera.proj,
                640,
                360,
            ));
            let g = t.elapsed().as_secs_f64() * 1e6;
            let t = Instant::now();
            let requests: Vec<UnitRequest> = ls
                .iter()
                .map(|l| UnitRequest {
                    light: l.node as u64,
                    units: l.units(),
                    importance: importance(l, camera.position, &frustum),
                })
                .collect();
            let assignment = std::hint::black_box(allocator.assign(&requests));
            let b = t.elapsed().as_secs_f64() * 1e6;
            if run >= 5 {
                lists.push(a);
                tiles.push(g);
                units.push(b);
            }
            // Mean lights listed per non-empty cluster (tile × depth slice).
            let counts: Vec<u32> = (0..grid.tiles_x * grid.tiles_y * grid.slices)
                .map(|i| {
                    grid.words[engine_render::lighting::tiles::HEADER_WORDS
                        + i as usize * engine_render::lighting::tiles::TILE_WORDS]
                })
                .filter(|c| *c > 0)
                .collect();
            let per_tile = counts.iter().sum::<u32>() as f64 / counts.len().max(1) as f64;
            last = Some((total, per_tile, assignment));
        }
        let (total, per_tile, assignment) = last.expect("ran");
        println!(
            "| {n} | {} | {} | {:.2} | {} | {per_tile:.2} | {} | {} / {} |",
            objects.len(),
            spread(&mut lists),
            total as f64 / objects.len() as f64,
            spread(&mut tiles),
            spread(&mut units),
            assignment.asked,
            assignment.used,
        );
    }
}
