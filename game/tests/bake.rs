//! `game bake` end to end: a floor and a board under a glTF sun pointing down (mode "baked")
//! become an EXR lightmap whose texels are the sun's 3 lux where lit and 0 in the board's
//! shadow, with progress on standard error and a bake file; a second run skips the unchanged
//! scene and an edit bakes it again; `game render` draws the level with its lightmap (the lit
//! floor at albedo × 0.96 × 3 lux / π, the board's shadow dark, the sun not drawn in real
//! time); bad options are refused with a message.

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
             "extensions": {"KHR_lights_punctual": {"light": 0}},
             "extras": {"mode": "baked"}}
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
        "--sky",
        "0",
        "0",
        "0",
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(stderr.contains("100.0%"), "no progress shown: {stderr}");
    assert!(stderr.contains("wrote 1 lightmap(s)"), "{stderr}");
    assert!(out.join("yard.bake.json").is_file());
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

/// `level()` with a grey floor and board (albedo `a`, rough dielectric) and the sun's mode.
fn grey_level(a: f64, mode: &str) -> serde_json::Value {
    let mut doc = level();
    doc["materials"][0]["pbrMetallicRoughness"] = serde_json::json!({
        "baseColorFactor": [a, a, a, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0
    });
    doc["nodes"][2]["extras"]["mode"] = mode.into();
    // A crate (it moves: not baked, lit by the probes) beside the board.
    doc["nodes"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({
            "name": "crate", "mesh": 1, "translation": [1.2, -0.5, 1.2], "extras": {"crate": {}}
        }));
    doc["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(3.into());
    doc
}

fn bake(file: &std::path::Path, extra: &[&str]) -> String {
    let mut args = vec!["bake", file.to_str().unwrap(), "--density", "4"];
    args.extend_from_slice(&["--samples", "16", "--sky", "0", "0", "0"]);
    args.extend_from_slice(extra);
    let run = game(&args);
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
    assert!(run.status.success(), "{stderr}");
    stderr
}

#[test]
fn a_second_bake_skips_the_unchanged_scene_and_an_edit_bakes_it_again() {
    let dir = std::env::temp_dir().join(format!("alone-bake-again-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("yard.gltf");
    std::fs::write(
        &file,
        serde_json::to_vec(&grey_level(0.5, "baked")).unwrap(),
    )
    .unwrap();
    let exr = dir.join("yard.scene0.lightmap.exr");
    assert!(bake(&file, &[]).contains("wrote 1 lightmap(s), 0 scene(s) unchanged"));
    let first = std::fs::read(&exr).unwrap();
    std::fs::write(&exr, b"not touched").unwrap();
    // Unchanged: skipped, the atlas left as it is.
    let again = bake(&file, &[]);
    assert!(
        again.contains("wrote 0 lightmap(s), 1 scene(s) unchanged"),
        "{again}"
    );
    assert_eq!(std::fs::read(&exr).unwrap(), b"not touched");
    // --force bakes it; the same seed gives the same bytes.
    assert!(bake(&file, &["--force"]).contains("wrote 1 lightmap(s)"));
    assert_eq!(std::fs::read(&exr).unwrap(), first);
    // Another seed, then a brighter sun: baked again.
    assert!(bake(&file, &["--seed", "2"]).contains("wrote 1 lightmap(s)"));
    let mut brighter = grey_level(0.5, "baked");
    brighter["extensions"]["KHR_lights_punctual"]["lights"][0]["intensity"] = 6.0.into();
    std::fs::write(&file, serde_json::to_vec(&brighter).unwrap()).unwrap();
    assert!(bake(&file, &["--seed", "2"]).contains("wrote 1 lightmap(s)"));
    std::fs::remove_dir_all(&dir).ok();
}

/// The linear HDR pixels `game render` writes for `file` (no post effects, its automatic
/// camera), its standard error and its frame statistics.
fn render_hdr(
    file: &std::path::Path,
    dir: &std::path::Path,
) -> (Vec<[f32; 4]>, String, serde_json::Value) {
    let exr = dir.join("frame.exr");
    let png = dir.join("frame.png");
    let stats = dir.join("stats.json");
    let run = game(&[
        "render",
        file.to_str().unwrap(),
        "--size",
        "64x64",
        "--validation",
        "--no-post-fx",
        "--out",
        png.to_str().unwrap(),
        "--exr",
        exr.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
    assert!(run.status.success(), "{stderr}");
    (
        engine_core::image::HdrImage::load_exr(&exr).unwrap().pixels,
        stderr,
        serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap(),
    )
}

#[test]
fn game_render_draws_a_baked_level_with_its_lightmap() {
    let dir = std::env::temp_dir().join(format!("alone-bake-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("yard.gltf");
    let a = 0.5f32;
    std::fs::write(
        &file,
        serde_json::to_vec(&grey_level(a as f64, "baked")).unwrap(),
    )
    .unwrap();
    bake(&file, &[]);
    let (baked, stderr, stats) = render_hdr(&file, &dir);
    assert!(stderr.contains("lightmap"), "{stderr}");
    // The grid over the yard's static geometry (4 × 1 × 4 m, grown by half a metre on every
    // side, probes 1 m apart: 5 × 2 × 5) and the crate drawn with it.
    assert!(stderr.contains("50 light probes"), "{stderr}");
    assert_eq!(stats["probe_draws"], 1, "{stats}");
    // Without post effects the exposure is 1: a lit texel (3 lux straight down, plus what the
    // board's underside bounces) shows albedo × 0.96 × E / π, plus the ambient SH's small
    // reflection. The most common value is the lit floor.
    let lit = 0.96 * a * 3.0 / std::f32::consts::PI;
    let near = |v: f32, lo: f32, hi: f32| v >= lo && v <= hi;
    let count =
        |px: &[[f32; 4]], lo: f32, hi: f32| px.iter().filter(|p| near(p[1], lo, hi)).count();
    // The automatic camera sees the yard from afar: count among the pixels that are not the
    // background (its constant colour).
    let background = baked[0][1];
    let shown = |px: &[[f32; 4]]| px.iter().filter(|p| p[1] != background).count();
    let lit_pixels = count(&baked, lit, lit * 1.05 + 0.01);
    assert!(
        shown(&baked) > 60 && lit_pixels * 10 > shown(&baked) * 6,
        "{lit_pixels} lit of {} shown",
        shown(&baked)
    );
    // Without the bake file the sun is drawn in real time (the level is not dark unbaked):
    // the same light plus the ambient term's diffuse share (0.1 × 0.96 × albedo) and the
    // sun's specular highlight.
    std::fs::remove_file(dir.join("yard.bake.json")).unwrap();
    let (unbaked, stderr, stats) = render_hdr(&file, &dir);
    assert!(!stderr.contains("lightmap"), "{stderr}");
    assert_eq!(stats["probe_draws"], 0, "{stats}");
    let lit_unbaked = count(&unbaked, lit + 0.1 * 0.96 * a, (lit + 0.1 * 0.96 * a) * 1.1);
    assert!(
        lit_unbaked * 10 > shown(&unbaked) * 6,
        "{lit_unbaked} lit of {} shown unbaked",
        shown(&unbaked)
    );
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

#[test]
fn a_mixed_sun_gets_a_shadow_mask_with_the_boards_shadow() {
    let dir = std::env::temp_dir().join(format!("alone-bake-mask-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("yard.gltf");
    std::fs::write(
        &file,
        serde_json::to_vec(&grey_level(0.5, "mixed")).unwrap(),
    )
    .unwrap();
    let said = bake(&file, &[]);
    assert!(said.contains("1 mixed light(s)"), "{said}");
    let listed: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("yard.bake.json")).unwrap()).unwrap();
    assert_eq!(
        listed["scenes"][0]["shadow_mask"],
        "yard.scene0.shadowmask.exr"
    );
    let mask =
        engine_core::image::HdrImage::load_exr(dir.join("yard.scene0.shadowmask.exr")).unwrap();
    // Floor 16 × 16 texels at 4/m and the board's 4 × 4: the sun straight down sees every
    // texel but the 4 × 4 under the board (dilated edges hold means); green, blue and alpha
    // (no other mixed light) are 1. The coverage is the atlas's alpha.
    let atlas =
        engine_core::image::HdrImage::load_exr(dir.join("yard.scene0.lightmap.exr")).unwrap();
    assert_eq!(atlas.pixels.len(), mask.pixels.len());
    let (mut open, mut shadowed) = (0, 0);
    for (p, _) in mask
        .pixels
        .iter()
        .zip(&atlas.pixels)
        .filter(|(_, a)| a[3] > 0.0)
    {
        assert!(p[1] == 1.0 && p[2] == 1.0 && p[3] == 1.0, "{p:?}");
        if p[0] == 1.0 {
            open += 1;
        } else if p[0] == 0.0 {
            shadowed += 1;
        }
    }
    assert!(open >= 16 * 16 - 4 * 4 + 4 * 4, "{open}");
    assert!(shadowed >= 4 * 4, "{shadowed}");
    // Loading the level attaches it with the atlas (same size).
    let mut asset = engine_core::gltf::load_file(&file).unwrap();
    assert!(engine_bake::baked::load(&mut asset, &file)
        .unwrap()
        .is_empty());
    let lm = asset.scenes[0].lightmap.as_ref().unwrap();
    let m = lm.shadow_mask.as_ref().unwrap();
    assert_eq!((m.width, m.height), (lm.image.width, lm.image.height));
    // Occlusion probes: 5 × 2 × 5 probes 1 m apart from (−2, 0, −2), the layers at y = 0 and
    // 1 (the floor's and the board's planes, ±½ m: the grid is centred on the bounds). The
    // sun shines straight down; the board covers x, z in [−0.5, 0.5] at y = 1: exactly the
    // lower layer's probe under its centre is occluded (the one above is level with the
    // board's plane, at its centre, and its ray starts above it).
    let p = asset.scenes[0].probes.as_ref().unwrap();
    assert_eq!(p.occlusion.len(), 50);
    let blocked: Vec<usize> = (0..50).filter(|&k| p.occlusion[k][0] == 0.0).collect();
    let at = |k: usize| {
        let c =
            engine_core::math::UVec3::new((k % 5) as u32, ((k / 5) % 2) as u32, (k / 10) as u32);
        p.origin + p.spacing * c.as_vec3()
    };
    assert!(!blocked.is_empty(), "no probe in the board's shadow");
    for &k in &blocked {
        let q = at(k);
        assert!(
            q.x.abs() <= 0.5 && q.z.abs() <= 0.5 && q.y < 1.0,
            "probe {k} at {q}"
        );
    }
    assert!(p.occlusion.iter().all(|o| o[1] == 1.0 && o[2] == 1.0));
    // A mask holding a value outside [0, 1] (a broken or foreign file) is not used: a note
    // says so and the scene is drawn without it.
    let mask_file = dir.join("yard.scene0.shadowmask.exr");
    let mut bad = engine_core::image::HdrImage::load_exr(&mask_file).unwrap();
    bad.pixels[0][0] = f32::NAN;
    bad.save_exr(&mask_file).unwrap();
    let mut asset = engine_core::gltf::load_file(&file).unwrap();
    let notes = engine_bake::baked::load(&mut asset, &file).unwrap();
    assert!(
        notes
            .iter()
            .any(|n| format!("{n:?}").contains("outside [0, 1]")),
        "{notes:?}"
    );
    assert!(asset.scenes[0]
        .lightmap
        .as_ref()
        .unwrap()
        .shadow_mask
        .is_none());
    // Baked suns need no mask: none written, none listed.
    std::fs::write(
        &file,
        serde_json::to_vec(&grey_level(0.5, "baked")).unwrap(),
    )
    .unwrap();
    bake(&file, &[]);
    let listed: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("yard.bake.json")).unwrap()).unwrap();
    assert!(listed["scenes"][0].get("shadow_mask").is_none(), "{listed}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Level 1 ships baked (`game bake levels/level1/entry.gltf`, `hall.gltf`): its bake files
/// match its geometry (a note here means the level changed: bake it again).
#[test]
fn level_1s_committed_bake_is_current() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../levels/level1");
    for (name, probes, mask) in [("entry", true, true), ("hall", true, false)] {
        let file = dir.join(format!("{name}.gltf"));
        let mut asset = engine_core::gltf::load_file(&file).unwrap();
        let notes = engine_bake::baked::load(&mut asset, &file).unwrap();
        assert!(notes.is_empty(), "{name}: {notes:?}");
        let s = &asset.scenes[0];
        let lm = s
            .lightmap
            .as_ref()
            .unwrap_or_else(|| panic!("{name}: no lightmap"));
        assert!(!lm.transforms.is_empty());
        assert_eq!(s.probes.is_some(), probes, "{name}");
        assert_eq!(lm.shadow_mask.is_some(), mask, "{name}");
    }
}

/// A scene's `extras.lightmap_density` overrides `--density` for it: the 4 m floor and the
/// 1 m board at 2 texels per metre are (4·2)² + (1·2)² = 68 texels (272 at the command's 4);
/// a value that is not a number is refused naming the scene's key.
#[test]
fn a_scene_sets_its_own_texel_density() {
    let dir = std::env::temp_dir().join(format!("alone-bake-density-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("yard.gltf");
    let mut doc = grey_level(0.5, "mixed");
    doc["scenes"][0]["extras"] = serde_json::json!({"lightmap_density": 2.0});
    std::fs::write(&file, serde_json::to_vec(&doc).unwrap()).unwrap();
    let said = bake(&file, &[]);
    assert!(
        said.contains("at 2.00 texels/m") && said.contains("of 68 texels"),
        "{said}"
    );
    let listed: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("yard.bake.json")).unwrap()).unwrap();
    assert_eq!(listed["scenes"][0]["density"], 2.0);
    doc["scenes"][0]["extras"] = serde_json::json!({"lightmap_density": "dense"});
    std::fs::write(&file, serde_json::to_vec(&doc).unwrap()).unwrap();
    let run = game(&["bake", file.to_str().unwrap()]);
    assert!(!run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("extras.lightmap_density"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Five mixed lights that all overlap (a sun and four point lights without a range): the sun
/// and three points hold the shadow mask's four channels, and `game bake` names the fifth,
/// which gets none.
#[test]
fn a_fifth_overlapping_mixed_light_is_named() {
    let dir = std::env::temp_dir().join(format!("alone-bake-fifth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("yard.gltf");
    let mut doc = grey_level(0.5, "mixed");
    for k in 0..4 {
        doc["extensions"]["KHR_lights_punctual"]["lights"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({"type": "point", "intensity": 5.0}));
        let node = doc["nodes"].as_array().unwrap().len();
        doc["nodes"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({
                "name": format!("p{k}"), "translation": [k as f64, 2.0, 0.0],
                "extensions": {"KHR_lights_punctual": {"light": k + 1}}
            }));
        doc["scenes"][0]["nodes"]
            .as_array_mut()
            .unwrap()
            .push(node.into());
    }
    std::fs::write(&file, serde_json::to_vec(&doc).unwrap()).unwrap();
    let said = bake(&file, &[]);
    assert!(
        said.contains("(4 mixed light(s) in its channels)"),
        "{said}"
    );
    assert!(
        said.contains("mixed light \"p3\" overlaps four lights"),
        "{said}"
    );
    assert!(!said.contains("\"p2\" overlaps"), "{said}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `game bake level.json` bakes every scene file the level lists, each beside itself, and a
/// second run skips them all.
#[test]
fn baking_a_level_bakes_each_of_its_files() {
    let dir = std::env::temp_dir().join(format!("alone-bake-level-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in ["a", "b"] {
        std::fs::write(
            dir.join(format!("{name}.gltf")),
            serde_json::to_vec(&grey_level(0.5, "mixed")).unwrap(),
        )
        .unwrap();
    }
    let manifest = serde_json::json!({"scenes": [
        {"name": "a", "file": "a.gltf", "start": true},
        {"name": "b", "file": "b.gltf"}
    ]});
    let level = dir.join("level.json");
    std::fs::write(&level, serde_json::to_vec(&manifest).unwrap()).unwrap();
    let said = bake(&level, &[]);
    assert!(
        said.contains("wrote 2 lightmap(s), 0 scene(s) unchanged"),
        "{said}"
    );
    for name in ["a", "b"] {
        assert!(dir.join(format!("{name}.bake.json")).is_file());
        assert!(dir.join(format!("{name}.scene0.lightmap.exr")).is_file());
    }
    let again = bake(&level, &[]);
    assert!(
        again.contains("wrote 0 lightmap(s), 2 scene(s) unchanged"),
        "{again}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
