//! `game gravity` end to end on the example level: JSON at points, the slice PNG, bad input.

use std::path::{Path, PathBuf};
use std::process::Command;

fn level() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../levels/gravity-playground.gltf")
}

fn gravity(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_game"))
        .arg("gravity")
        .arg(level())
        .args(args)
        .output()
        .expect("game runs")
}

#[test]
fn json_at_points() {
    let out = gravity(&[
        "--at", "0,5,0", "--at", "-20,0,-4", "--at", "0,170,0", "--up", "0,0,1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let points = v.as_array().unwrap();
    assert_eq!(points.len(), 3);
    // 5 m from the planet (outer 4, falloff 8): 9.81 * 0.75 downward.
    let p = &points[0];
    assert_eq!(p["tier"], "normal");
    assert_eq!(p["sources"][0]["name"], "planet");
    assert_eq!(p["sources"][0]["shape"], "sphere");
    assert!((p["acceleration"][1].as_f64().unwrap() + 9.81 * 0.75).abs() < 1e-4);
    assert_eq!(p["up"], serde_json::json!([0.0, 1.0, 0.0]));
    // The centre of the room: 3 from the floor and 5 from the walls, past every inner
    // falloff (2.5), so the room does not apply; the last-resort floor does.
    assert_eq!(points[1]["tier"], "last_resort");
    assert_eq!(points[1]["sources"][0]["name"], "floor");
    // Above the floor's range: the global gravity, 1 m/s² down, no sources.
    assert_eq!(points[2]["tier"], "global");
    assert_eq!(points[2]["sources"], serde_json::json!([]));
    assert_eq!(
        points[2]["acceleration"],
        serde_json::json!([0.0, -1.0, 0.0])
    );
}

#[test]
fn slice_writes_a_picture_of_the_requested_size() {
    let dir = std::env::temp_dir().join(format!("alone-gravity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("field.png");
    let out = gravity(&[
        "--slice",
        "y=0",
        "--out",
        png.to_str().unwrap(),
        "--size",
        "200",
        "--extent",
        "-10,-10,10,10",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (200, 200));
    // The planet at the origin fills the middle; its pull at u = 2.05, v = 0 is toward -u:
    // cyan (hue 180), full brightness.
    let px = img.get_pixel(120, 100).0;
    assert!(px[0] < 10 && px[1] > 240 && px[2] > 240, "{px:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_arguments_are_clear_errors() {
    for (args, needle) in [
        (vec!["--at", "1,2"], "expected x,y,z"),
        (vec!["--at", "1,nan,2"], "not a finite number"),
        (
            vec!["--slice", "w=3", "--out", "/tmp/x.png"],
            "slice axis must be x, y or z",
        ),
        (vec!["--slice", "y=0"], "--out"),
        (
            vec!["--slice", "y=0", "--out", "/tmp/x.png", "--size", "0"],
            "--size must be 1..=8192",
        ),
        (
            vec![
                "--slice",
                "y=0",
                "--out",
                "/tmp/x.png",
                "--extent",
                "1,1,0,0",
            ],
            "u0 < u1",
        ),
        (
            vec![
                "--slice",
                "y=0",
                "--out",
                "/tmp/x.png",
                "--extent",
                "-3e38,0,3e38,1",
            ],
            "overflow",
        ),
        (vec![], "nothing to do"),
    ] {
        let out = gravity(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .args(["gravity", "/nonexistent/level.gltf", "--at", "0,0,0"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/level.gltf"));
}
