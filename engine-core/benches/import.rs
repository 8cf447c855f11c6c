//! Import benchmark: `cargo bench -p engine-core --bench import`.
//!
//! Prints, per Khronos sample model, the median import time of repeated runs and the
//! throughput in MB/s of file bytes; then the same for a synthetic 2-million-triangle GLB
//! (the samples are all small); and the peak heap during import and the heap retained by the
//! scene model, per triangle, measured with a counting global allocator.

use std::path::Path;
use std::time::Instant;

// Counts heap bytes (current and peak); `peak_alloc` keeps the `unsafe` of a global allocator
// out of our code.
#[global_allocator]
static ALLOC: peak_alloc::PeakAlloc = peak_alloc::PeakAlloc;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn time_import(bytes: &[u8], base: Option<&Path>, runs: usize) -> f64 {
    let mut t = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        let asset = engine_core::gltf::load_slice(bytes, base, "bench").expect("imports");
        t.push(start.elapsed().as_secs_f64());
        std::hint::black_box(asset);
    }
    median(t)
}

/// Peak heap while importing, and heap still held by the returned asset.
fn memory(bytes: &[u8], base: Option<&Path>) -> (usize, usize, usize) {
    let before = ALLOC.current_usage();
    ALLOC.reset_peak_usage();
    let asset = engine_core::gltf::load_slice(bytes, base, "bench").expect("imports");
    let peak = ALLOC.peak_usage() - before;
    let retained = ALLOC.current_usage() - before;
    let tris: usize = asset
        .meshes
        .iter()
        .flat_map(|m| &m.primitives)
        .map(|p| p.triangle_count())
        .sum();
    drop(asset);
    (peak, retained, tris)
}

/// An n x n grid of quads (2 n^2 triangles) with normals and UVs, as GLB.
fn grid_glb(n: u32) -> Vec<u8> {
    let v = n + 1;
    let mut bin = Vec::new();
    for y in 0..v {
        for x in 0..v {
            for c in [x as f32, 0.0, y as f32] {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    let pos_len = bin.len();
    for _ in 0..v * v {
        for c in [0.0f32, 1.0, 0.0] {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let nrm_len = bin.len() - pos_len;
    for y in 0..v {
        for x in 0..v {
            for c in [x as f32 / n as f32, y as f32 / n as f32] {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    let uv_len = bin.len() - pos_len - nrm_len;
    let idx_off = bin.len();
    for y in 0..n {
        for x in 0..n {
            let i = y * v + x;
            for k in [i, i + v, i + 1, i + 1, i + v, i + v + 1] {
                bin.extend_from_slice(&k.to_le_bytes());
            }
        }
    }
    let idx_len = bin.len() - idx_off;
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3}]}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_len},
            {"buffer": 0, "byteOffset": pos_len, "byteLength": nrm_len},
            {"buffer": 0, "byteOffset": pos_len + nrm_len, "byteLength": uv_len},
            {"buffer": 0, "byteOffset": idx_off, "byteLength": idx_len}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "type": "VEC3", "count": v * v, "min": [0, 0, 0], "max": [n, 0, n]},
            {"bufferView": 1, "componentType": 5126, "type": "VEC3", "count": v * v},
            {"bufferView": 2, "componentType": 5126, "type": "VEC2", "count": v * v},
            {"bufferView": 3, "componentType": 5125, "type": "SCALAR", "count": 6 * n * n}
        ]
    });
    engine_core::gltf::glb_bytes(&serde_json::to_vec(&doc).unwrap(), &bin)
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../test-assets/gltf");
    let mut models: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    models.sort();
    println!(
        "{:<24} {:>9} {:>8} {:>11} {:>9}",
        "model", "bytes", "tris", "import ms", "MB/s"
    );
    for dir in models {
        let Some(file) = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .find(|p| p.extension().is_some_and(|e| e == "gltf"))
        else {
            continue;
        };
        let bytes = std::fs::read(&file).unwrap();
        let runs = 30;
        let t = time_import(&bytes, Some(&dir), runs);
        let (_, _, tris) = memory(&bytes, Some(&dir));
        let name = dir.file_name().unwrap().to_string_lossy();
        println!(
            "{name:<24} {:>9} {tris:>8} {:>11.3} {:>9.1}",
            bytes.len(),
            t * 1e3,
            bytes.len() as f64 / t / 1e6
        );
    }
    println!();
    let duck = std::fs::read(root.join("Duck/Duck.gltf")).unwrap();
    let glb = grid_glb(1000);
    let t = time_import(&glb, None, 5);
    println!(
        "synthetic grid GLB: {} bytes, 2000000 triangles: {:.1} ms, {:.0} MB/s",
        glb.len(),
        t * 1e3,
        glb.len() as f64 / t / 1e6
    );
    // Hierarchies: import time per node must not grow with depth (derived GUIDs continue their
    // parent's hash state) or width.
    println!();
    println!(
        "{:<28} {:>10} {:>12} {:>14}",
        "hierarchy", "nodes", "import ms", "µs per node"
    );
    for n in [10_000usize, 100_000] {
        for deep in [true, false] {
            let nodes: Vec<String> = (0..n)
                .map(|i| {
                    if deep && i + 1 < n {
                        format!(r#"{{"name":"n","children":[{}]}}"#, i + 1)
                    } else {
                        r#"{"name":"n"}"#.to_string()
                    }
                })
                .collect();
            let roots: Vec<String> = if deep {
                vec!["0".into()]
            } else {
                (0..n).map(|i| i.to_string()).collect()
            };
            let doc = format!(
                r#"{{"asset":{{"version":"2.0"}},"scenes":[{{"nodes":[{}]}}],"nodes":[{}]}}"#,
                roots.join(","),
                nodes.join(",")
            );
            let t = time_import(doc.as_bytes(), None, 3);
            let label = if deep {
                "chain (each node the child of the last)"
            } else {
                "flat (all roots, one name)"
            };
            println!(
                "{label:<28} {n:>10} {:>12.1} {:>14.2}",
                t * 1e3,
                t * 1e6 / n as f64
            );
        }
    }
    println!();
    println!(
        "{:<20} {:>12} {:>14} {:>16} {:>18}",
        "memory", "triangles", "peak bytes", "peak B/triangle", "retained B/triangle"
    );
    for (name, bytes, base) in [
        ("Duck", &duck, Some(root.join("Duck"))),
        ("synthetic grid", &glb, None),
    ] {
        let (peak, retained, tris) = memory(bytes, base.as_deref());
        println!(
            "{name:<20} {tris:>12} {peak:>14} {:>16.1} {:>18.1}",
            peak as f64 / tris as f64,
            retained as f64 / tris as f64
        );
    }
}
