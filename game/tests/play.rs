//! `game play --replay … --headless`: the committed replay of the Blender level runs without
//! a window, writes its frames, and ends in the same state every time; one changed input ends
//! elsewhere.

use std::path::Path;
use std::process::Command;

fn play(replay: &Path, out: &Path) -> (String, serde_json::Value) {
    let o = Command::new(env!("CARGO_BIN_EXE_game"))
        .args([
            "play",
            "--headless",
            "--every",
            "100",
            "--size",
            "96x54",
            "--validation",
        ])
        .arg("--replay")
        .arg(replay)
        .arg("--out")
        .arg(out)
        .output()
        .expect("game runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    let state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("state.json")).unwrap()).unwrap();
    (stdout, state)
}

#[test]
fn a_replay_is_deterministic_headless_and_one_changed_input_changes_the_end() {
    let dir = std::env::temp_dir().join(format!("alone-play-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../test-assets/blender");
    let replay = assets.join("walk.replay.json");
    let (out, a) = play(&replay, &dir.join("a"));
    let (_, b) = play(&replay, &dir.join("b"));
    assert_eq!(a["steps"], 301);
    assert_eq!(a["hash"], b["hash"], "the same replay, the same end");
    assert!(out.contains(&format!("final state hash {}", a["hash"].as_str().unwrap())));
    // Frames at steps 0, 100, 200, 300 and the last, 301.
    let frames = a["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 5);
    for f in frames {
        let img = image::open(f.as_str().unwrap()).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (96, 54));
    }
    // It walked: 1.5 s forward at the robot's 1.2 m/s along -Z first (then turned).
    let start_z = 4.0;
    let z = a["position"][2].as_f64().unwrap();
    assert!(start_z - z > 1.5, "z {z}");
    // One input changed (a held forward of 1.0 made 0.9): another end.
    let text = std::fs::read_to_string(&replay).unwrap();
    let changed = text.replacen(
        r#"{ "repeat": 90, "forward": 1.0 }"#,
        r#"{ "repeat": 90, "forward": 0.9 }"#,
        1,
    );
    assert_ne!(changed, text, "the replay holds the line changed here");
    // Beside the others, with the level named by its absolute path.
    let level = assets.join("blender_level.gltf");
    let changed = changed.replacen(
        r#""level": "blender_level.gltf""#,
        &format!("\"level\": {:?}", level.to_str().unwrap()),
        1,
    );
    let other = dir.join("changed.replay.json");
    std::fs::write(&other, changed).unwrap();
    let (_, c) = play(&other, &dir.join("c"));
    assert_ne!(a["hash"], c["hash"]);
    // A bad replay is an error that names it, not a crash.
    let bad = dir.join("bad.replay.json");
    std::fs::write(
        &bad,
        r#"{"level": "nowhere.gltf", "spawn": [0,0,0], "forward": [0,0,1], "inputs": []}"#,
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_game"))
        .args(["play", "--headless", "--replay"])
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("d"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nowhere.gltf"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_committed_level_1_replay_completes_it_headless_the_same_twice() {
    let dir = std::env::temp_dir().join(format!("alone-play-l1-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let replay =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../levels/level1/complete.replay.json");
    let (_, a) = play(&replay, &dir.join("a"));
    let (_, b) = play(&replay, &dir.join("b"));
    assert_eq!(a["completed"], true, "the exit was reached");
    assert_eq!(a["respawns"], 0);
    assert_eq!(a["hash"], b["hash"]);
    // The contact sheet: the frames (steps 0, 100, ..., 900 and the last) tiled 4 wide at
    // half size, a caption row under each.
    let frames = a["frames"].as_array().unwrap().len() as u32;
    let sheet = image::open(dir.join("a/contact_sheet.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(sheet.width(), 4 * 48);
    assert_eq!(sheet.height(), frames.div_ceil(4) * (27 + 12));
    // One input changed (the last generator press a step later): another end.
    let text = std::fs::read_to_string(&replay).unwrap();
    let changed = text.replacen(
        r#"{ "repeat": 309, "forward": 1.0 }"#,
        r#"{ "repeat": 310, "forward": 1.0 }"#,
        1,
    );
    assert_ne!(changed, text, "the replay holds the line changed here");
    let level = replay.parent().unwrap().join("level.json");
    let changed = changed.replacen(
        r#""level": "level.json""#,
        &format!("\"level\": {:?}", level.to_str().unwrap()),
        1,
    );
    let other = dir.join("changed.replay.json");
    std::fs::write(&other, changed).unwrap();
    let (_, c) = play(&other, &dir.join("c"));
    assert_ne!(a["hash"], c["hash"]);
    std::fs::remove_dir_all(&dir).ok();
}
