//! `game bake` end to end: a floor and a board under a glTF sun pointing down become an EXR
//! lightmap whose texels are the sun's 3 lux where lit and 0 in the board's shadow, with
//! progress on standard error; bad options are refused with a message.

use std::process::Command;

/// A 4 m floor (y = 0) and a 1 m board 1 m above its centre, both facing up and black (so
/// nothing bounces), and a directional light of 3 lux on a node turned -90 degrees about X
/// (shining down).
fn level() -> serde_json::Value {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "directional", "color": [1.0, 1.0, 1.0], "intensity": 3.0}
        ]}},
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"name": "floor", "mesh": 0},
            {"name": "board", "mesh": 1},
            {"name": "sun", "rotation": [-h, 0.0, 0.0, h],
             "extensions": {"KHR_lights_punctual": {"light": 0}}}
        ],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": 0}, "indices": 2, "material": 0}]},
            {"primitives": [{"attributes": {"POSITION": 1}, "indices": 3, "material": 0}]}
        ],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0]}}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [-2.0, 0.0, -2.0], "max": [2.0, 0.0, 2.0]},
            {"bufferView": 0, "byteOffset": 48, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [-0.5, 1.0, -0.5], "max": [0.5, 1.0, 0.5]},
            {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"},
            {"bufferView": 1, "byteOffset": 12, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteLength": 96},
            {"buffer": 0, "byteOffset": 96, "byteLength": 24}
        ],
        "buffers": [{"byteLength": 120, "uri": "data:application/octet-stream;base64,AAAAwAAAAAAAAADAAAAAwAAAAAAAAABAAAAAQAAAAAAAAABAAAAAQAAAAAAAAADAAAAAvwAAgD8AAAC/AAAAvwAAgD8AAAA/AAAAPwAAgD8AAAA/AAAAPwAAgD8AAAC/AAABAAIAAAACAAMAAAABAAIAAAACAAMA"}]
    })
}

fn game(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_game"))
        .args(args)
        .output()
        .expect("game runs")
}

#[test]
fn bake_writes_a_lightmap_with_the_suns_light_and_the_boards_shadow() {
    let dir = std::env::temp_dir().join(format!("alone-bake-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("yard.gltf");
    std::fs::write(&file, serde_json::to_vec(&level()).unwrap()).unwrap();
    let out = dir.join("baked");
    let run = game(&[
        "bake",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--density",
        "4",
        "--samples",
        "4",
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(stderr.contains("100.0%"), "no progress shown: {stderr}");
    assert!(stderr.contains("wrote 1 lightmap(s)"), "{stderr}");
    let exr = out.join("yard.scene0.lightmap.exr");
    let img = engine_core::image::HdrImage::load_exr(&exr).unwrap();
    // Floor 16 x 16 texels at 4/m plus the board's 4 x 4: every baked texel is 3 lux (lit, the
    // board's top included) or 0 (the floor under the board: 4 x 4 texels).
    let (mut lit, mut dark) = (0, 0);
    for p in &img.pixels {
        if p[3] == 0.0 {
            continue;
        }
        let v = p[0];
        assert!(p[0] == p[1] && p[1] == p[2], "{p:?}");
        if (v - 3.0).abs() < 1e-5 {
            lit += 1;
        } else if v == 0.0 {
            dark += 1;
        } else {
            // Dilated edge texels between a lit and a shadowed texel hold a mean.
            assert!(v > 0.0 && v < 3.0, "{v}");
        }
    }
    assert!(lit >= 16 * 16 - 4 * 4 + 4 * 4, "{lit} lit texels");
    assert!(dark >= 4 * 4, "{dark} shadowed texels");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_bake_options_are_refused_with_a_message() {
    let run = game(&["bake", "no-such-file.gltf"]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("no-such-file.gltf"));
    let dir = std::env::temp_dir().join(format!("alone-bake-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("yard.gltf");
    std::fs::write(&file, serde_json::to_vec(&level()).unwrap()).unwrap();
    let run = game(&["bake", file.to_str().unwrap(), "--samples", "0"]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("--samples 0"));
    std::fs::remove_dir_all(&dir).ok();
}
