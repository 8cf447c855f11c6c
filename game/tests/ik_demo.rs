//! `game ik-demo` end to end: it writes the frames and the overview, the robot moves, and no
//! part of it ever enters the box it walks over.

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

/// Signed distance to the demo's box (x in [-2, 0], y in [-2, 0], z in [-2, 2]), written from
/// the demo's description: the exact box distance, negative inside.
fn box_sdf(p: [f64; 3]) -> f64 {
    let (c, h) = ([-1.0, -1.0, 0.0], [1.0, 1.0, 2.0]);
    let q: Vec<f64> = (0..3).map(|k| (p[k] - c[k]).abs() - h[k]).collect();
    let outside = q.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>().sqrt();
    let inside = q[0].max(q[1]).max(q[2]).min(0.0);
    outside + inside
}

#[test]
fn the_robot_never_enters_the_box() {
    let dir = std::env::temp_dir().join(format!("alone-ik-clear-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .args([
            "ik-demo",
            "--out",
            dir.to_str().unwrap(),
            "--seconds",
            "8",
            "--every",
            "4",
        ])
        .output()
        .expect("game runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("points.csv")).unwrap();
    let mut least = std::collections::HashMap::new();
    let mut rows = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let n = |k: usize| f[k].parse::<f64>().unwrap();
        let gap = box_sdf([n(3), n(4), n(5)]) - n(6);
        let e = least
            .entry(f[1].to_string())
            .or_insert((f64::INFINITY, 0.0));
        if gap < e.0 {
            *e = (gap, n(0));
        }
        rows += 1;
    }
    // 8 s at 60 frames a second, frame 0 included; 6 body spheres and 4 legs of 3 joints
    // (hip and knees), 3 bones of 3 points and a tip each.
    assert_eq!(rows, 481 * (6 + 4 * (3 + 9 + 1)));
    for part in ["body", "joint", "bone"] {
        let (gap, t) = least[part];
        assert!(gap >= 0.0, "a {part} is {gap} m inside the box at t = {t}");
    }
    let (gap, t) = least["tip"];
    assert!(
        gap >= -1e-4,
        "a foot tip is {gap} m inside the box at t = {t}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
