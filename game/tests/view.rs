//! `game view` in a real window under Xvfb, with validation: it presents frames (checked on the
//! X server's screen with `xwd`), survives a resize (the swapchain is remade at the new size),
//! a minimise request and ten redraws at a zero window size (nothing drawn, the swapchain
//! remade when the size returns), and exits with zero validation messages.
//!
//! Needs `Xvfb` and `xwd` (packages xvfb and x11-apps; scripts/ensure-system-deps.sh installs
//! them). `ALONE_SKIP_WINDOW_TESTS=1` skips this test explicitly on machines without them.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Xvfb {
    child: Child,
    display: String,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start_xvfb() -> Xvfb {
    // A display number no other test run uses (and no other test of this run: they run in
    // parallel threads of one process).
    static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let offset = NEXT.fetch_add(7, std::sync::atomic::Ordering::Relaxed);
    for n in (100 + (std::process::id() + offset) % 500)..1000 {
        let socket = PathBuf::from(format!("/tmp/.X11-unix/X{n}"));
        if socket.exists() || Path::new(&format!("/tmp/.X{n}-lock")).exists() {
            continue;
        }
        let child = Command::new("Xvfb")
            .args([
                &format!(":{n}"),
                "-screen",
                "0",
                "800x600x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb (package xvfb) is needed; set ALONE_SKIP_WINDOW_TESTS=1 to skip");
        let start = Instant::now();
        while !socket.exists() {
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "Xvfb :{n} did not start"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        return Xvfb {
            child,
            display: format!(":{n}"),
        };
    }
    panic!("no free X display number");
}

/// The root window's pixels from an XWD dump (ZPixmap, 32 bits per pixel, as Xvfb's 24-bit
/// screens give): width, height and RGB rows.
fn read_xwd(d: &[u8]) -> (u32, u32, Vec<[u8; 3]>) {
    let field = |i: usize| u32::from_be_bytes(d[i * 4..i * 4 + 4].try_into().unwrap());
    let (header, format, width, height) = (field(0), field(2), field(4), field(5));
    let (byte_order, bpp, bpl, ncolors) = (field(7), field(11), field(12), field(19));
    assert_eq!((format, bpp), (2, 32), "ZPixmap at 32 bits per pixel");
    let masks = (field(14), field(15), field(16));
    assert_eq!(masks, (0xff0000, 0xff00, 0xff));
    let start = header as usize + ncolors as usize * 12;
    let mut pixels = Vec::with_capacity((width * height) as usize);
    for y in 0..height as usize {
        for x in 0..width as usize {
            let i = start + y * bpl as usize + x * 4;
            let b: [u8; 4] = d[i..i + 4].try_into().unwrap();
            let v = if byte_order == 0 {
                u32::from_le_bytes(b)
            } else {
                u32::from_be_bytes(b)
            };
            pixels.push([(v >> 16) as u8, (v >> 8) as u8, v as u8]);
        }
    }
    (width, height, pixels)
}

#[test]
fn view_presents_resizes_and_exits_cleanly_under_xvfb() {
    if std::env::var_os("ALONE_SKIP_WINDOW_TESTS").is_some() {
        eprintln!("skipped: ALONE_SKIP_WINDOW_TESTS is set");
        return;
    }
    let x = start_xvfb();
    let duck = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../test-assets/gltf/Duck/Duck.gltf"
    );
    let stats = std::env::temp_dir().join(format!("alone-view-{}.json", std::process::id()));
    let mut child = Command::new(env!("CARGO_BIN_EXE_game"))
        .args(["view", duck, "--size", "320x240", "--frames", "60"])
        .args(["--resize-at", "30:400x300", "--minimise-at", "45"])
        .args(["--zero-size-at", "50"])
        .args(["--frame-delay-ms", "15", "--pause-at", "15"])
        .args(["--validation", "--stats"])
        .arg(&stats)
        .env("DISPLAY", &x.display)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let stdout = BufReader::new(child.stdout.take().unwrap());
    let mut screen = None;
    let mut last = String::new();
    for line in stdout.lines() {
        let line = line.unwrap();
        if line == "paused at frame 15" && screen.is_none() {
            // The program holds frame 15 on screen until told to go on (however loaded the
            // machine is): look at the X server's screen, then let it continue.
            let out = Command::new("xwd")
                .args(["-root", "-silent", "-display", &x.display])
                .output()
                .expect("xwd (package x11-apps) is needed");
            assert!(out.status.success());
            screen = Some(read_xwd(&out.stdout));
            use std::io::Write;
            let mut stdin = child.stdin.take().expect("piped stdin");
            writeln!(stdin, "go on").unwrap();
        }
        last = line;
    }
    let status = child.wait().unwrap();
    assert!(status.success(), "game view failed: {status}");
    assert_eq!(
        last, "frame 60 400x300",
        "the last frame is drawn at the new size"
    );

    // What was on the screen: the window at the top left (no window manager), its corner
    // the documented background (linear 0.02, 0.025, 0.035) through the level's default
    // tone curve (AgX, the CPU reference's value), and the yellow Duck in the middle.
    let (w, _, px) = screen.expect("a screenshot was taken");
    let at = |x: u32, y: u32| px[(y * w + x) as usize];
    let corner = at(5, 5);
    let want = engine_render::post_fx::reference::agx([0.02, 0.025, 0.035])
        .map(|c| (engine_render::post_fx::reference::srgb_encode(c) * 255.0).round() as u8);
    assert!(
        corner.iter().zip(want).all(|(a, b)| a.abs_diff(b) <= 3),
        "{corner:?} vs {want:?}"
    );
    let yellow = (0..240)
        .flat_map(|y| (0..320).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let [r, g, b] = at(x, y);
            r > 150 && g > 100 && b < 80
        })
        .count();
    assert!(
        yellow > 2000,
        "{yellow} yellow pixels of the Duck on screen"
    );

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let _ = std::fs::remove_file(&stats);
    assert_eq!(report["frames_presented"], 60);
    assert_eq!(report["validation_messages"], 0);
    assert!(
        report["swapchain_recreations"].as_u64().unwrap() >= 2,
        "{report}"
    );
    assert_eq!(
        report["extents"],
        serde_json::json!([[320, 240], [400, 300]]),
        "{report}"
    );
}

/// Runs `game view FILE ARGS --validation --stats F` on display `x` and returns the stats it
/// wrote (`what` names the run in failures).
fn view_stats(x: &Xvfb, file: &str, args: &[&str], what: &str) -> serde_json::Value {
    let stats = std::env::temp_dir().join(format!(
        "alone-view-{}-{}.json",
        what.replace(' ', "-"),
        std::process::id()
    ));
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .arg("view")
        .arg(file)
        .args(args)
        .args(["--validation", "--stats"])
        .arg(&stats)
        .env("DISPLAY", &x.display)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    std::fs::remove_file(&stats).ok();
    assert_eq!(s["validation_messages"], 0, "{what}: {s}");
    s
}

#[test]
fn view_draws_every_special_shader_without_magenta() {
    if std::env::var_os("ALONE_SKIP_WINDOW_TESTS").is_some() {
        return;
    }
    let x = start_xvfb();
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../test-assets/special/special_shaders.gltf"
    );
    let s = view_stats(&x, file, &["--size", "160x90", "--frames", "3"], "special");
    assert_eq!(s["frames_presented"], 3, "{s}");
    assert_eq!(
        (s["draws"].as_u64(), s["unsupported_materials"].as_u64()),
        (Some(9), Some(0)),
        "{s}"
    );
}

#[test]
fn view_streams_a_multi_scene_level_in_a_window() {
    if std::env::var_os("ALONE_SKIP_WINDOW_TESTS").is_some() {
        return;
    }
    let x = start_xvfb();
    let level = concat!(env!("CARGO_MANIFEST_DIR"), "/../levels/stream/level.json");
    let stats = std::env::temp_dir().join(format!("alone-view-level-{}.json", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .args([
            "view",
            level,
            "--size",
            "160x120",
            "--frames",
            "20",
            "--validation",
            "--stats",
        ])
        .arg(&stats)
        .env("DISPLAY", &x.display)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["frames_presented"], 20);
    assert_eq!(s["validation_messages"], 0);
    std::fs::remove_file(&stats).ok();
}

/// The Blender-exported level (a sun, a point and a spot light, every one casting soft shadows
/// by default) in a window on both profiles: every light shadowed, the profile's cascades,
/// and once the view holds still no shadow tile is drawn again.
#[test]
fn view_draws_every_light_s_shadows_on_pc_and_switch() {
    if std::env::var_os("ALONE_SKIP_WINDOW_TESTS").is_some() {
        return;
    }
    let x = start_xvfb();
    let level = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../test-assets/blender/blender_level.gltf"
    );
    // pc with MSAA 4x (switch allows 2x, which lavapipe does not have): the whole post stack
    // of the level's defaults in a window on both profiles.
    for (profile, cascades, msaa) in [("pc", 4, "4"), ("switch", 2, "1")] {
        let s = view_stats(
            &x,
            level,
            &[
                "--size",
                "160x90",
                "--frames",
                "6",
                "--profile",
                profile,
                "--msaa",
                msaa,
            ],
            profile,
        );
        assert_eq!(s["shadowed_lights"], 3, "{profile}: {s}");
        assert_eq!(s["cascades"], cascades, "{profile}");
        // Point 6 + spot 1 units.
        assert_eq!(s["shadow_units_used"], 7, "{profile}");
        assert_eq!(
            s["shadow_tiles_rendered"], 0,
            "{profile}: a still view redraws nothing"
        );
        assert_eq!(s["shadow_tiles_reused"], cascades + 7, "{profile}");
        let post = s["post_fx"].as_str().unwrap();
        for pass in ["bloom prefilter", "final", "fxaa"] {
            assert!(post.contains(pass), "{profile}: {pass} in {post}");
        }
        assert_eq!(
            post.contains("msaa resolve"),
            msaa == "4",
            "{profile}: {post}"
        );
    }
}

#[test]
fn play_records_a_window_session_that_replays_headless_to_the_same_state() {
    if std::env::var_os("ALONE_SKIP_WINDOW_TESTS").is_some() {
        eprintln!("skipped: ALONE_SKIP_WINDOW_TESTS is set");
        return;
    }
    let x = start_xvfb();
    let dir = std::env::temp_dir().join(format!("alone-play-window-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let level = concat!(env!("CARGO_MANIFEST_DIR"), "/../levels/level1/level.json");
    let record = dir.join("session.replay.json");
    // 40 frames of level 1 in a window (nobody at the keys: the robot stands), recorded.
    let o = Command::new(env!("CARGO_BIN_EXE_game"))
        .args([
            "play",
            level,
            "--size",
            "160x90",
            "--frames",
            "40",
            "--validation",
        ])
        .arg("--record")
        .arg(&record)
        .env("DISPLAY", &x.display)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = stdout
        .lines()
        .find(|l| l.contains("final state hash"))
        .unwrap_or_else(|| panic!("no summary in {stdout}"));
    let window_hash = line.rsplit(' ').next().unwrap().to_string();
    let steps: u64 = line.split(' ').next().unwrap().parse().unwrap();
    assert!(steps > 0, "{line}");
    // The recording replays headless to the same state, step for step.
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&record).unwrap()).unwrap();
    let recorded: u64 = r["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h["repeat"].as_u64().unwrap())
        .sum();
    assert_eq!(recorded, steps);
    let o = Command::new(env!("CARGO_BIN_EXE_game"))
        .args(["play", "--headless", "--every", "1000", "--size", "64x36"])
        .arg("--replay")
        .arg(&record)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains(&format!("final state hash {window_hash}")),
        "window {window_hash}, headless {}",
        String::from_utf8_lossy(&o.stdout)
    );
    std::fs::remove_dir_all(&dir).ok();
}
