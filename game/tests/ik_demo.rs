//! `game ik-demo` end to end: it writes the frames and the overview, and the robot moves.

use std::process::Command;

#[test]
fn writes_frames_that_show_a_moving_robot() {
    let dir = std::env::temp_dir().join(format!("alone-ik-demo-{}", std::process::id()));
    // A folder left by an earlier run with the same PID would make the absence checks below
    // meaningless: start empty.
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .args([
            "ik-demo",
            "--out",
            dir.to_str().unwrap(),
            "--seconds",
            "2",
            "--every",
            "0.5",
        ])
        .output()
        .expect("game runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let frame = |k: usize| {
        image::open(dir.join(format!("frame_{k:03}.png")))
            .unwrap()
            .to_rgb8()
    };
    let (a, b) = (frame(0), frame(4));
    assert_eq!(a.dimensions(), (720, 560));
    assert!(dir.join("overview.png").exists());
    assert!(
        !dir.join("frame_005.png").exists(),
        "2 s every 0.5 s is frames 0..=4"
    );
    // Body outline pixels (blue) exist, and the robot moved between the first and last frame.
    let blue = |img: &image::RgbImage| img.pixels().filter(|p| p.0 == [30, 60, 160]).count();
    assert!(blue(&a) > 100 && blue(&b) > 100);
    let differing = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    assert!(differing > 1000, "{differing} pixels changed");
    let bad = Command::new(env!("CARGO_BIN_EXE_game"))
        .args(["ik-demo", "--out", dir.to_str().unwrap(), "--seconds", "-1"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    std::fs::remove_dir_all(&dir).ok();
}

/// `--out` naming an existing file says that a folder is needed (it printed "File exists (os
/// error 17)"), for every command whose --out is a folder.
#[test]
fn out_naming_a_file_says_a_folder_is_needed() {
    let file = std::env::temp_dir().join(format!("alone-out-file-{}", std::process::id()));
    std::fs::write(&file, b"not a folder").unwrap();
    let level = concat!(env!("CARGO_MANIFEST_DIR"), "/../levels/stream/level.json");
    for args in [
        vec!["ik-demo", "--out"],
        vec!["player-demo", "--out"],
        vec!["stream-demo", level, "--out"],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_game"))
            .args(&args)
            .arg(&file)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("that is a file; --out names a folder"),
            "{args:?}: {err}"
        );
    }
    // The file is untouched.
    assert_eq!(std::fs::read(&file).unwrap(), b"not a folder");
    std::fs::remove_file(&file).ok();
}
