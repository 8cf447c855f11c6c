//! CPU cost of the light work done per frame before any pass: per-object light lists
//! (`lights_touching`) for every object of the design's §9 reference layout (400 boxes and 48
//! spheres), and the 16 shadow units' importance and assignment, for 9 and 64 lights.
//! `cargo bench -p engine-render --bench lights`. Medians of 21 timed runs after 5 warm-up
//! runs, with [min–max]; the error column counts the objects whose list differs from a brute
//! force evaluation of the same rule (every light tested, sorted, truncated).

use std::time::Instant;

use engine_core::math::Vec3;
use engine_render::camera::{CameraSetup, Frustum};
use engine_render::lighting::punctual::{
    lights_touching, Cone, PunctualLight, ShadowSettings, MAX_LIGHTS_PER_OBJECT,
};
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
            }
        })
        .collect()
}

/// The same rule, evaluated without shortcuts.
fn brute(lights: &[PunctualLight], min: Vec3, max: Vec3) -> Vec<u8> {
    let c = (min + max) * 0.5;
    let mut v: Vec<(f32, usize)> = Vec::new();
    for (i, l) in lights.iter().enumerate() {
        let p = Vec3::new(
            l.position.x.clamp(min.x, max.x),
            l.position.y.clamp(min.y, max.y),
            l.position.z.clamp(min.z, max.z),
        );
        if (p - l.position).length() < l.range.unwrap_or(f32::INFINITY) {
            let d2 = (c - l.position).length_squared().max(1e-4);
            v.push((l.intensity * l.color.max_element() / d2, i));
        }
    }
    v.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    v.truncate(MAX_LIGHTS_PER_OBJECT);
    v.into_iter().map(|x| x.1 as u8).collect()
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
    println!("| lights | objects | light lists µs (median [min–max]) | lights per object (mean) | lists differing from brute force | importance + unit assignment µs | units asked / used |");
    println!("|---:|---:|---:|---:|---:|---:|---:|");
    for n in [9usize, 64] {
        let ls = lights(n);
        let (mut lists, mut units) = (Vec::new(), Vec::new());
        let mut allocator = ShadowUnits::new();
        let mut last = None;
        for run in 0..26 {
            let t = Instant::now();
            let mut total = 0usize;
            for (min, max) in &objects {
                total += std::hint::black_box(lights_touching(&ls, *min, *max)).len();
            }
            let a = t.elapsed().as_secs_f64() * 1e6;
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
                units.push(b);
            }
            last = Some((total, assignment));
        }
        let (total, assignment) = last.expect("ran");
        let differing = objects
            .iter()
            .filter(|(min, max)| lights_touching(&ls, *min, *max) != brute(&ls, *min, *max))
            .count();
        println!(
            "| {n} | {} | {} | {:.2} | {differing} | {} | {} / {} |",
            objects.len(),
            spread(&mut lists),
            total as f64 / objects.len() as f64,
            spread(&mut units),
            assignment.asked,
            assignment.used,
        );
    }
}
