//! `game check-level` and `game stream-demo` end to end: the example level checks clean and a
//! broken copy names its problems with exit code 1; the demo walks through the level with
//! validation on, every frame uploads at most the profile's budget, the scenes load and unload
//! as the walk passes their volumes, and the files it promises are written.

use std::path::Path;
use std::process::Command;

fn level() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../levels/stream/level.json")
}

#[test]
fn check_level_passes_the_example_and_names_problems() {
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .arg("check-level")
        .arg(level())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("3 scenes, no problems"));
    // A copy whose hub refers to a GUID nobody has.
    let dir = std::env::temp_dir().join(format!("alone-check-level-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let src = level().parent().unwrap().to_path_buf();
    for f in ["level.json", "east.gltf", "west.gltf"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let hub = std::fs::read_to_string(src.join("hub.gltf"))
        .unwrap()
        .replace("0000000000e1", "00000000beef");
    std::fs::write(dir.join("hub.gltf"), hub).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .arg("check-level")
        .arg(dir.join("level.json"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("hub.gltf, node \"generator\": extras.generator.toggles refers to 5e1f0a00-0000-4000-8000-00000000beef"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn stream_demo_walks_through_the_level_within_budget() {
    let out_dir = std::env::temp_dir().join(format!("alone-stream-demo-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .arg("stream-demo")
        .arg(level())
        .arg("--out")
        .arg(&out_dir)
        .args([
            "--frames",
            "120",
            "--every",
            "60",
            "--size",
            "96x64",
            "--validation",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "frames.csv",
        "scenes.csv",
        "timeline.png",
        "frame_0000.png",
        "frame_0060.png",
    ] {
        assert!(out_dir.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(out_dir.join("frames.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 120);
    // pc's budget: 8 MiB a frame (plus one texture row).
    for r in &rows {
        let bytes: u64 = r[3].parse().unwrap();
        assert!(bytes <= (8 << 20) + 4096, "frame {}: {bytes}", r[0]);
    }
    // Only the first frame makes pipelines on the render thread (the sky's and the final
    // pass's); every scene's come from the background compiler, so activation compiles
    // nothing.
    let created: Vec<u32> = rows.iter().map(|r| r[6].parse().unwrap()).collect();
    assert!(created[0] > 0);
    assert!(created[1..].iter().all(|c| *c == 0), "{created:?}");
    let events: Vec<&str> = rows.iter().map(|r| r[8]).collect();
    let frame_of = |what: &str| events.iter().position(|e| e.contains(what));
    // The walk goes east (x 0 → 30), then west (30 → −30), then home.
    let (east, west, east_gone) = (
        frame_of("Ready(\"east\")").expect("east loads"),
        frame_of("Ready(\"west\")").expect("west loads"),
        frame_of("Unloaded(\"east\")").expect("east unloads"),
    );
    assert!(
        east < west && west <= east_gone,
        "{east} {west} {east_gone}"
    );
    // While east is unloaded, three scenes are never drawn at once.
    let drawn: Vec<u32> = rows.iter().map(|r| r[5].parse().unwrap()).collect();
    assert!(drawn[east_gone + 1..].iter().all(|d| *d <= 2), "{drawn:?}");
    assert!(drawn.contains(&2));
    std::fs::remove_dir_all(&out_dir).ok();
}
