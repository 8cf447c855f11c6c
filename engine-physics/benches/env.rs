//! Environment query benchmark: `cargo bench -p engine-physics --bench env`.
//!
//! Terrain meshes of 10k, 100k and 1M triangles: BVH build time and memory per triangle per
//! obvhs preset; closest-point queries per second with the BVH, by brute force and with
//! parry3d's `TriMesh::project_local_point` (the baseline of the design, used here only), and
//! the largest distance disagreement between them (the exactness check); ray casts and sphere
//! sweeps per second. Then protocol B against parry3d (best layouts, near and far points,
//! level-like geometry, medians of 7 passes); `-- parry` runs that alone.

use std::hint::black_box;
use std::time::Instant;

use engine_core::math::Vec3;
use engine_physics::env::shapes::terrain;
use engine_physics::env::{BuildPreset, EnvironmentQueries, SceneGeometry};
use parry3d::query::PointQuery;

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

fn per_second(n: usize, secs: f64) -> String {
    let q = n as f64 / secs;
    if q > 1e6 {
        format!("{:.2} M", q / 1e6)
    } else if q > 1e3 {
        format!("{:.1} k", q / 1e3)
    } else {
        format!("{q:.0}")
    }
}

fn main() {
    // `cargo bench -p engine-physics --bench env -- parry` runs protocol B only.
    if std::env::args().any(|a| a == "parry") {
        against_parry();
        return;
    }
    println!("## Build, per preset\n");
    println!("| triangles | preset | build ms | bytes per triangle | BVH depth | closest µs |");
    println!("|---:|---|---:|---:|---:|---:|");
    for n in [71usize, 224, 707] {
        let tris = terrain(n, 100.0);
        for preset in [
            BuildPreset::Fastest,
            BuildPreset::Fast,
            BuildPreset::Medium,
            BuildPreset::Slow,
        ] {
            let t = Instant::now();
            let g = SceneGeometry::from_triangles(tris.clone(), vec![], preset);
            let build = t.elapsed().as_secs_f64() * 1e3;
            let (bytes, depth, count) = (g.heap_bytes(), g.depth(), g.triangle_count());
            let mut env = EnvironmentQueries::new();
            env.add(g);
            let mut r = Rng(5);
            let pts: Vec<Vec3> = (0..20_000)
                .map(|_| Vec3::new(r.f() * 100.0, r.f() * 6.0 - 2.0, r.f() * 100.0))
                .collect();
            let t = Instant::now();
            for p in &pts {
                black_box(env.closest_point(*p, f32::INFINITY));
            }
            let us = t.elapsed().as_secs_f64() * 1e6 / pts.len() as f64;
            println!(
                "| {count} | {preset:?} | {build:.1} | {:.1} | {depth} | {us:.3} |",
                bytes as f64 / count as f64
            );
        }
    }

    println!(
        "\n## Closest point: BVH (Slow preset, the default) against brute force and parry3d\n"
    );
    println!("| triangles | BVH build ms | BVH queries/s | brute force queries/s | speedup | parry3d build ms | parry3d queries/s | BVH vs parry3d | max |Δd| vs brute | max |Δd| vs parry3d |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for n in [71usize, 224, 707] {
        let tris = terrain(n, 100.0);
        let count = tris.len();
        let t = Instant::now();
        let g = SceneGeometry::from_triangles(tris.clone(), vec![], BuildPreset::Slow);
        let build = t.elapsed().as_secs_f64() * 1e3;
        let mut env = EnvironmentQueries::new();
        env.add(g);
        let t = Instant::now();
        let verts: Vec<parry3d::math::Vector> = tris
            .iter()
            .flat_map(|t| t.iter().map(|v| parry3d::math::Vector::new(v.x, v.y, v.z)))
            .collect();
        let idx: Vec<[u32; 3]> = (0..count as u32)
            .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
            .collect();
        let mesh = parry3d::shape::TriMesh::new(verts, idx).expect("valid mesh");
        let parry_build = t.elapsed().as_secs_f64() * 1e3;

        let mut r = Rng(9);
        let pts: Vec<Vec3> = (0..20_000)
            .map(|_| Vec3::new(r.f() * 100.0, r.f() * 6.0 - 2.0, r.f() * 100.0))
            .collect();
        let t = Instant::now();
        let ours: Vec<f32> = pts
            .iter()
            .map(|p| env.closest_point(*p, f32::INFINITY).unwrap().distance)
            .collect();
        let ours_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let theirs: Vec<f32> = pts
            .iter()
            .map(|p| {
                let q = parry3d::math::Vector::new(p.x, p.y, p.z);
                let proj = mesh.project_local_point(q, false);
                let d = proj.point - q;
                (d.x * d.x + d.y * d.y + d.z * d.z).sqrt()
            })
            .collect();
        let parry_s = t.elapsed().as_secs_f64();
        let brute_n = if count > 200_000 { 20 } else { 200 };
        let t = Instant::now();
        let brute: Vec<f32> = pts[..brute_n]
            .iter()
            .map(|p| env.closest_point_brute(*p, f32::INFINITY).unwrap().distance)
            .collect();
        let brute_s = t.elapsed().as_secs_f64();
        let dev_brute = brute
            .iter()
            .zip(&ours)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        let dev_parry = theirs
            .iter()
            .zip(&ours)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        let speedup = (brute_s / brute_n as f64) / (ours_s / pts.len() as f64);
        println!(
            "| {count} | {build:.1} | {} | {} | {speedup:.0}× | {parry_build:.1} | {} | {:.2}× | {dev_brute:.1e} | {dev_parry:.1e} |",
            per_second(pts.len(), ours_s),
            per_second(brute_n, brute_s),
            per_second(pts.len(), parry_s),
            parry_s / ours_s,
        );
        if count > 200_000 {
            // Rays and sweeps on the biggest mesh.
            let mut r = Rng(3);
            let rays: Vec<(Vec3, Vec3)> = (0..20_000)
                .map(|_| {
                    let o = Vec3::new(r.f() * 100.0, 5.0, r.f() * 100.0);
                    let d = Vec3::new(r.f() - 0.5, -1.0, r.f() - 0.5).normalize();
                    (o, d)
                })
                .collect();
            let t = Instant::now();
            for (o, d) in &rays {
                black_box(env.ray_cast(*o, *d, 100.0));
            }
            let ray_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            for (o, d) in &rays {
                black_box(env.sphere_sweep(*o, 0.25, *d, 100.0));
            }
            let sweep_s = t.elapsed().as_secs_f64();
            println!(
                "\nOn {count} triangles: ray casts {} /s, sphere sweeps (r = 0.25 m) {} /s.",
                per_second(rays.len(), ray_s),
                per_second(rays.len(), sweep_s)
            );
        }
    }

    against_parry();
}

/// Median, min and max of `runs` timed passes (after one warm-up pass) of `f`, in seconds.
fn timed(runs: usize, mut f: impl FnMut()) -> [f64; 3] {
    f();
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    [t[runs / 2], t[0], t[runs - 1]]
}

/// Protocol B (ours): each library in its best layout — our BVH (Slow preset) over the
/// triangle soup, parry3d's `TriMesh` over an indexed mesh welded by exact position — on
/// terrain and on level-like geometry (boxes with 2 cm walls sharing faces and edges, on a
/// terrain), query points near the surface (within 0.5 m of a random triangle) and far from it
/// (20-200 m above); closest point, 20,000 points a pass, median of 7 passes after a warm-up,
/// with min and max; and the largest distance disagreement.
fn against_parry() {
    use std::collections::HashMap;
    println!("\n## Closest point against parry3d (protocol B: best layouts, near and far points, medians of 7)\n");
    println!("| mesh | triangles | points | ours: M queries/s, median [min–max] | parry3d: M queries/s, median [min–max] | ours ÷ parry3d | max |Δd| |");
    println!("|---|---:|---|---:|---:|---:|---:|");
    let boxes = engine_physics::env::shapes::boxes_on_terrain(50);
    for (name, tris) in [
        ("terrain", terrain(71, 100.0)),
        ("terrain", terrain(224, 100.0)),
        ("boxes on terrain", boxes),
    ] {
        let count = tris.len();
        let mut env = EnvironmentQueries::new();
        env.add(SceneGeometry::from_triangles(
            tris.clone(),
            vec![],
            BuildPreset::Slow,
        ));
        // parry3d: indexed, welded by exact position.
        let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
        let mut verts = Vec::new();
        let idx: Vec<[u32; 3]> = tris
            .iter()
            .map(|t| {
                t.map(|v| {
                    let key = [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
                    *ids.entry(key).or_insert_with(|| {
                        verts.push(parry3d::math::Vector::new(v.x, v.y, v.z));
                        verts.len() as u32 - 1
                    })
                })
            })
            .collect();
        let mesh = parry3d::shape::TriMesh::new(verts, idx).expect("valid mesh");
        let mut r = Rng(21);
        let near: Vec<Vec3> = (0..20_000)
            .map(|_| {
                let t = tris[(r.f() * count as f32) as usize % count];
                let (a, b) = (r.f(), r.f());
                let (a, b) = if a + b > 1.0 {
                    (1.0 - a, 1.0 - b)
                } else {
                    (a, b)
                };
                let on = t[0] + (t[1] - t[0]) * a + (t[2] - t[0]) * b;
                let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
                on + n * (r.f() - 0.5)
            })
            .collect();
        let far: Vec<Vec3> = (0..20_000)
            .map(|_| Vec3::new(r.f() * 100.0, 20.0 + r.f() * 180.0, r.f() * 100.0))
            .collect();
        for (which, pts) in [("near", &near), ("far", &far)] {
            let ours = timed(7, || {
                for p in pts.iter() {
                    black_box(env.closest_point(*p, f32::INFINITY));
                }
            });
            let theirs = timed(7, || {
                for p in pts.iter() {
                    let q = parry3d::math::Vector::new(p.x, p.y, p.z);
                    black_box(mesh.project_local_point(q, false));
                }
            });
            let dev = pts
                .iter()
                .map(|p| {
                    let a = env.closest_point(*p, f32::INFINITY).unwrap().distance;
                    let q = parry3d::math::Vector::new(p.x, p.y, p.z);
                    let pr = mesh.project_local_point(q, false).point - q;
                    let b = (pr.x * pr.x + pr.y * pr.y + pr.z * pr.z).sqrt();
                    (a - b).abs()
                })
                .fold(0.0f32, f32::max);
            let mq = |t: f64| pts.len() as f64 / t / 1e6;
            println!(
                "| {name} | {count} | {which} | {:.3} [{:.3}–{:.3}] | {:.3} [{:.3}–{:.3}] | {:.2}× | {dev:.1e} |",
                mq(ours[0]),
                mq(ours[2]),
                mq(ours[1]),
                mq(theirs[0]),
                mq(theirs[2]),
                mq(theirs[1]),
                theirs[0] / ours[0],
            );
        }
    }
}
