//! `game inspect` end to end: the binary's output for every sample model, and its exit code
//! and message on bad input.

use std::path::{Path, PathBuf};
use std::process::Command;

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../test-assets")
}

fn inspect(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_game"))
        .arg("inspect")
        .args(args)
        .output()
        .expect("game runs")
}

#[test]
fn json_for_every_sample_matches_the_reference() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../engine-core/tests/data/sample_expectations.json"),
    )
    .unwrap();
    let expected: serde_json::Value = serde_json::from_str(&text).unwrap();
    for (rel, want) in expected.as_object().unwrap() {
        let path = assets().join("gltf").join(rel);
        let out = inspect(&[path.to_str().unwrap(), "--json"]);
        assert!(
            out.status.success(),
            "{rel}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let scenes = got["scenes"].as_array().unwrap();
        assert_eq!(
            scenes.len(),
            want["scenes"].as_array().unwrap().len(),
            "{rel}"
        );
        for (g, w) in scenes.iter().zip(want["scenes"].as_array().unwrap()) {
            for key in [
                "nodes",
                "primitives",
                "vertices",
                "triangles",
                "materials",
                "textures",
                "lights",
                "cameras",
            ] {
                assert_eq!(g[key], w[key], "{rel} {key}");
            }
            // The exact world bounds, against the independent Python decoder's.
            assert_eq!(g["aabb"].is_null(), w["aabb"].is_null(), "{rel}");
            if let (Some(ga), Some(wa)) = (g["aabb"].as_array(), w["aabb"].as_array()) {
                for (gc, wc) in ga
                    .iter()
                    .zip(wa)
                    .flat_map(|(gv, wv)| gv.as_array().unwrap().iter().zip(wv.as_array().unwrap()))
                {
                    let (gc, wc) = (gc.as_f64().unwrap(), wc.as_f64().unwrap());
                    assert!(
                        (gc - wc).abs() <= 1e-5 * (1.0 + wc.abs()),
                        "{rel} aabb {ga:?} vs {wa:?}"
                    );
                }
            }
        }
        assert!(got["warnings"].is_array());
        assert_eq!(got["default_scene"], want["default_scene"], "{rel}");
    }
}

#[test]
fn warnings_are_reported_with_kind_and_message() {
    let out = inspect(&[
        assets()
            .join("gltf/Triangle/Triangle.gltf")
            .to_str()
            .unwrap(),
        "--json",
    ]);
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let w = &got["warnings"][0];
    assert_eq!(w["kind"], "generated_flat_normals");
    assert!(w["message"].as_str().unwrap().contains("flat normals"));
    let text = inspect(&[assets()
        .join("gltf/Triangle/Triangle.gltf")
        .to_str()
        .unwrap()]);
    let s = String::from_utf8(text.stdout).unwrap();
    assert!(
        s.contains("triangles   1") && s.contains("flat normals generated"),
        "{s}"
    );
}

#[test]
fn bad_input_exits_non_zero_with_a_message() {
    let dir = std::env::temp_dir().join(format!("alone-game-inspect-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.gltf");
    std::fs::write(&bad, b"{\"asset\": ").unwrap();
    for (path, needle) in [
        (bad.clone(), "invalid"),
        (dir.join("nope.gltf"), "not found"),
    ] {
        let out = inspect(&[path.to_str().unwrap()]);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{err}");
        assert!(out.stdout.is_empty());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn asset_root_confines_and_widens_where_external_files_are_read() {
    // A scene whose buffer lives in a sibling folder: refused by default (it leaves the
    // scene's folder), read with --asset-root set to their common parent.
    let top = std::env::temp_dir().join(format!("alone-inspect-root-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&top);
    std::fs::create_dir_all(top.join("scene")).unwrap();
    std::fs::create_dir_all(top.join("data")).unwrap();
    let src = assets().join("gltf/Triangle/Triangle.gltf");
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&src).unwrap()).unwrap();
    let uri = doc["buffers"][0]["uri"].as_str().unwrap().to_string();
    let payload = uri.split_once(',').unwrap().1;
    use base64::Engine;
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(payload)
        .unwrap();
    std::fs::write(top.join("data/tri.bin"), bytes).unwrap();
    doc["buffers"][0]["uri"] = serde_json::json!("../data/tri.bin");
    let scene = top.join("scene/tri.gltf");
    std::fs::write(&scene, doc.to_string()).unwrap();
    let out = inspect(&[scene.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("leaves the asset root"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = inspect(&[
        scene.to_str().unwrap(),
        "--asset-root",
        top.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&top).ok();
}

/// Every file of the broken-input corpus under a 4 GB address-space limit: `game inspect` ends
/// with exit 0 (imported) or 1 (a typed error, printed), never by a signal (an abort or a
/// failed allocation).
#[test]
fn the_broken_corpus_never_takes_the_process_down_under_4_gb() {
    let corpus = assets().join("broken");
    let mut files: Vec<_> = std::fs::read_dir(&corpus)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 10);
    for f in files {
        let out = Command::new("bash")
            .arg("-c")
            .arg(format!(
                "ulimit -v 4194304 && exec '{}' inspect '{}'",
                env!("CARGO_BIN_EXE_game"),
                f.display()
            ))
            .output()
            .unwrap();
        let code = out.status.code();
        assert!(
            matches!(code, Some(0) | Some(1)),
            "{}: ended with {:?}: {}",
            f.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        if code == Some(1) {
            assert!(
                String::from_utf8_lossy(&out.stderr).starts_with("error: "),
                "{}",
                f.display()
            );
        }
    }
}

#[test]
fn lod_groups_are_listed_with_each_levels_triangles() {
    // A one-triangle mesh drawn by two children of a LOD group node.
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"name": "Lamp", "children": [1, 2],
             "extras": {"lod": {"coverage": [0.5, 0.1], "fade_seconds": 0.25}}},
            {"name": "Lamp LOD0", "mesh": 0},
            {"name": "Lamp LOD1", "mesh": 0}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "buffers": [{"byteLength": 36, "uri":
            "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]
    });
    let dir = std::env::temp_dir().join(format!("alone-inspect-lod-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("lod.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let out = inspect(&[path.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let scene = &got["scenes"][0];
    // The file holds both levels' triangles; the group lists one each.
    assert_eq!(scene["triangles"], 2);
    let group = &scene["lod_groups"][0];
    assert_eq!(group["name"], "Lamp");
    assert_eq!(group["fade_seconds"], 0.25);
    assert_eq!(group["bias"], 1.0);
    let levels: Vec<(String, f64, u64)> = group["levels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| {
            (
                l["node"].as_str().unwrap().to_string(),
                l["coverage"].as_f64().unwrap(),
                l["triangles"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        levels,
        [
            ("Lamp LOD0".to_string(), 0.5, 1),
            ("Lamp LOD1".to_string(), 0.1, 1)
        ]
    );
    let text = inspect(&[path.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("  lod groups  1\n"), "{text}");
    assert!(
        text.contains("'Lamp' (bias 1, fade 0.25 s): 'Lamp LOD0' 1 triangles from coverage 0.5, 'Lamp LOD1' 1 triangles from coverage 0.1"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
