//! `game render` end to end on lavapipe with validation: the PNG, the EXR, the stats.

use std::path::Path;
use std::process::Command;

#[test]
fn renders_the_duck_with_stats_and_no_validation_messages() {
    let dir = std::env::temp_dir().join(format!("alone-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../test-assets/gltf/Duck/Duck.gltf");
    let (png, exr, stats) = (dir.join("f.png"), dir.join("f.exr"), dir.join("s.json"));
    let out = Command::new(env!("CARGO_BIN_EXE_game"))
        .arg("render")
        .arg(&scene)
        .args(["--size", "64x48", "--validation", "--no-post-fx"])
        .arg("--out")
        .arg(&png)
        .arg("--exr")
        .arg(&exr)
        .arg("--stats")
        .arg(&stats)
        .output()
        .expect("game runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 48));
    // The corner is the documented background, sRGB-encoded.
    let bg = [0.02f32, 0.025, 0.035]
        .map(|c| (engine_core::image::linear_to_srgb(c) * 255.0).round() as u8);
    assert_eq!(img.get_pixel(0, 0).0, bg);
    // The duck covers the middle: yellow (its texture), not the background and not the
    // magenta of a missing shader.
    let [r, g, b] = img.get_pixel(32, 24).0;
    assert_ne!([r, g, b], bg);
    assert!(
        r > 60 && g > 40 && b < g / 2 && r >= g,
        "the duck's yellow, not magenta or grey: {:?}",
        [r, g, b]
    );
    let hdr = engine_core::image::HdrImage::load_exr(&exr).unwrap();
    assert_eq!((hdr.width, hdr.height), (64, 48));
    assert!(
        (hdr.texel(0, 0)[0] - 0.02).abs() < 1e-3,
        "linear background in the EXR"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["draws"], 1);
    assert_eq!(s["triangles"], 4212);
    assert_eq!(s["validation_messages"], 0);
    assert_eq!(s["profile"], "pc");
    assert!(
        s["gpu_memory"]["render_targets"].as_u64().unwrap() >= 64 * 48 * 12,
        "colour + depth"
    );
    assert_eq!(s["post_fx"]["tone_mapping"], "none");
    let bad = Command::new(env!("CARGO_BIN_EXE_game"))
        .arg("render")
        .arg(&scene)
        .args(["--size", "0x5", "--out"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("1..=8192"));
    let bad = Command::new(env!("CARGO_BIN_EXE_game"))
        .arg("render")
        .arg(&scene)
        .args(["--profile", "ps9", "--out"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown profile"));
    std::fs::remove_dir_all(&dir).ok();
}

fn game(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_game"))
        .args(args)
        .output()
        .expect("game runs")
}

#[test]
fn cameras_skies_and_their_errors() {
    let dir = std::env::temp_dir().join(format!("alone-render-cam-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../test-assets/gltf");
    let cameras = root.join("Cameras/Cameras.gltf");
    let png = dir.join("c.png");
    let stats = dir.join("c.json");
    let os = |s: &str| std::ffi::OsString::from(s);
    let render = |scene: &Path, extra: &[&str]| {
        let mut args = vec![os("render"), scene.into(), os("--size"), os("48x32")];
        // Exact pixel positions and the background: no post effects.
        args.push(os("--no-post-fx"));
        args.extend([os("--validation"), os("--out"), png.clone().into()]);
        args.extend([os("--stats"), stats.clone().into()]);
        args.extend(extra.iter().map(|s| os(s)));
        let refs: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
        game(&refs)
    };
    // The file's two cameras and the automatic one all see the quad, each differently.
    let mut images = Vec::new();
    for camera in ["0", "1", "auto"] {
        let out = render(&cameras, &["--camera", camera]);
        assert!(
            out.status.success(),
            "--camera {camera}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        assert_eq!(s["draws"], 1, "--camera {camera}");
        assert_eq!(s["passes"], serde_json::json!(["opaque", "final"]));
        images.push(image::open(&png).unwrap().to_rgb8());
    }
    assert_ne!(images[0], images[1]);
    assert_ne!(images[0], images[2]);
    assert_ne!(images[1], images[2]);
    // Where the quad's corners land, from the file's numbers by hand: the quad (0,0,0) to
    // (1,1,0) is turned -45° about X, so (1,1,0) becomes (1, 0.7071, -0.7071); both cameras
    // sit at (0.5, 0.5, 3) looking down -Z. Camera 0: perspective, yfov 0.7, the file's
    // aspect 1 (f = 1/tan 0.35 = 2.7395 on both axes); camera 1: orthographic, xmag = ymag = 1.
    // Pixel = ((x_ndc + 1)/2 · 48, (1 − y_ndc)/2 · 32), y up in the image.
    let f = 1.0 / 0.35f32.tan();
    let persp = |p: [f32; 3]| {
        let (x, y, z) = (p[0] - 0.5, p[1] - 0.5, p[2] - 3.0);
        (f * x / -z, f * y / -z)
    };
    let ortho = |p: [f32; 3]| (p[0] - 0.5, p[1] - 0.5);
    let bg_of = |img: &image::RgbImage| img.get_pixel(0, 0).0;
    for (img, project) in [
        (&images[0], &persp as &dyn Fn([f32; 3]) -> (f32, f32)),
        (&images[1], &ortho),
    ] {
        let px = |p: [f32; 3]| {
            let (x, y) = project(p);
            ((x + 1.0) / 2.0 * 48.0, (1.0 - y) / 2.0 * 32.0)
        };
        let lo = px([0.0, 0.0, 0.0]);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let hi = px([1.0, s, -s]);
        let bg = bg_of(img);
        let at = |x: f32, y: f32| img.get_pixel(x as u32, y as u32).0;
        // Inside, 2 px in from each of the two corners, the quad; 2 px beyond them, nothing.
        assert_ne!(at(lo.0 + 2.0, lo.1 - 2.0), bg, "inside near {lo:?}");
        assert_ne!(at(hi.0 - 2.0, hi.1 + 2.0), bg, "inside near {hi:?}");
        assert_eq!(at(lo.0 - 2.0, lo.1 + 2.0), bg, "outside beyond {lo:?}");
        assert_eq!(at(hi.0 + 2.0, hi.1 - 2.0), bg, "outside beyond {hi:?}");
    }
    let out = render(&cameras, &["--camera", "2"]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("2 camera node(s); there is no camera 2"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = render(&cameras, &["--camera", "front"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("expected auto or a camera index"));

    // An equirectangular sky from an EXR: a uniform panorama shows its colour behind the
    // triangle (linear 0.2, 0.4, 0.8 -> sRGB).
    let exr = dir.join("sky.exr");
    engine_core::image::HdrImage {
        width: 16,
        height: 8,
        pixels: vec![[0.2, 0.4, 0.8, 1.0]; 128],
    }
    .save_exr(&exr)
    .unwrap();
    let triangle = root.join("Triangle/Triangle.gltf");
    let out = render(&triangle, &["--sky-exr", exr.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(&png).unwrap().to_rgb8();
    let want =
        [0.2f32, 0.4, 0.8].map(|c| (engine_core::image::linear_to_srgb(c) * 255.0).round() as u8);
    let corner = img.get_pixel(0, 0).0;
    assert!(
        corner.iter().zip(want).all(|(a, b)| a.abs_diff(b) <= 1),
        "{corner:?} vs {want:?}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["passes"], serde_json::json!(["opaque", "sky", "final"]));
    // A missing EXR is an error naming the file.
    let out = render(&triangle, &["--sky-exr", "/no/such/sky.exr"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/sky.exr"));
    // The quad moved 1e20 m from the origin: the automatic camera says why it cannot frame it
    // (f32 positions there are 8.8e12 m apart) instead of drawing nothing.
    let mut far: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cameras).unwrap()).unwrap();
    far["nodes"][0]["translation"] = serde_json::json!([1e20, 1e20, 1e20]);
    let far_path = dir.join("far.gltf");
    std::fs::write(&far_path, far.to_string()).unwrap();
    let out = render(&far_path, &["--camera", "auto"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot frame") && err.contains("nearer the origin"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn post_fx_and_msaa_come_from_the_level_and_the_command_line() {
    let dir = std::env::temp_dir().join(format!("alone-render-fx-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../test-assets/gltf/Duck/Duck.gltf");
    let (png, stats, file) = (dir.join("f.png"), dir.join("s.json"), dir.join("fx.json"));
    let render = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_game"))
            .arg("render")
            .arg(&scene)
            .args(["--size", "64x48", "--validation"])
            .args(extra)
            .arg("--out")
            .arg(&png)
            .arg("--stats")
            .arg(&stats)
            .output()
            .expect("game runs")
    };
    let ok = |extra: &[&str]| -> serde_json::Value {
        let out = render(extra);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        assert_eq!(s["validation_messages"], 0, "{extra:?}");
        s
    };
    let passes = |s: &serde_json::Value| -> Vec<String> {
        s["passes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_str().unwrap().to_string())
            .collect()
    };
    // The level defaults (the Duck says nothing): AgX through a LUT, a modest scattering
    // bloom, FXAA; the Duck has no glTF lights, so no physical exposure.
    let s = ok(&[]);
    assert_eq!(s["post_fx"]["tone_mapping"], "agx");
    assert_eq!(s["post_fx"]["bloom"], "scattering");
    assert_eq!(s["post_fx"]["fxaa"], "medium");
    assert_eq!(s["post_fx"]["ev100"], serde_json::Value::Null);
    assert_eq!(s["post_fx"]["persistent_bytes"], 32 * 32 * 32 * 8);
    let p = passes(&s);
    for want in ["bloom prefilter", "bloom", "lut bake", "final", "fxaa"] {
        assert!(p.iter().any(|x| x == want), "{want} in {p:?}");
    }
    // A settings file overrides the level; a mistake in it is named.
    std::fs::write(
        &file,
        r#"{"tone_mapping": "aces", "fxaa": "off", "bloom": {"mode": "off"}}"#,
    )
    .unwrap();
    let s = ok(&["--post-fx", file.to_str().unwrap()]);
    assert_eq!(s["post_fx"]["tone_mapping"], "aces");
    assert_eq!(
        passes(&s),
        ["opaque", "lut bake (linear)", "lut bake", "final"]
    );
    std::fs::write(&file, r#"{"bloom": {"treshold": 2}}"#).unwrap();
    let bad = render(&["--post-fx", file.to_str().unwrap()]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("post_fx.bloom.treshold") && err.contains("unknown setting"),
        "{err}"
    );
    // Auto exposure settles before the still frame and says where.
    std::fs::write(&file, r#"{"exposure": {"auto": true}}"#).unwrap();
    let s = ok(&["--post-fx", file.to_str().unwrap()]);
    assert_eq!(s["post_fx"]["auto_exposure"], true);
    assert!(s["post_fx"]["exposed_at_ev100"].as_f64().is_some());
    assert!(passes(&s).iter().any(|p| p == "luminance histogram"));
    // MSAA 4x: the scene passes resolve before the post effects; 3x is refused by name.
    let s = ok(&["--msaa", "4"]);
    assert_eq!(s["msaa"], 4);
    assert!(passes(&s).iter().any(|p| p == "msaa resolve"));
    let bad = render(&["--msaa", "3"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("3x MSAA"));
    std::fs::remove_dir_all(&dir).ok();
}

/// Every special shader of the source built so far draws in `game render`: no magenta, no
/// unsupported material, each object showing its kind (test-assets/special, made by
/// tools/make_special_shaders.py; `game view` is checked on the same file in view.rs).
#[test]
fn every_special_shader_draws_without_magenta() {
    let dir = std::env::temp_dir().join(format!("alone-render-special-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../test-assets/special/special_shaders.gltf");
    let (png, stats) = (dir.join("s.png"), dir.join("s.json"));
    let out = game(&[
        "render".as_ref(),
        scene.as_os_str(),
        "--size".as_ref(),
        "256x144".as_ref(),
        "--validation".as_ref(),
        "--out".as_ref(),
        png.as_os_str(),
        "--stats".as_ref(),
        stats.as_os_str(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["draws"], 9, "{s}");
    assert_eq!(s["unsupported_materials"], 0, "{s}");
    assert_eq!(s["validation_messages"], 0);
    let img = image::open(&png).unwrap().to_rgb8();
    let magenta = img
        .pixels()
        .filter(|p| p.0[0] > 200 && p.0[1] < 60 && p.0[2] > 200)
        .count();
    assert_eq!(magenta, 0, "no magenta pixel");
    // Each object's pixels: the centre half of its bounds projected through the file's camera
    // (so the checks follow the scene, not rectangles picked by looking at the picture), and
    // the share of them `test` accepts.
    let asset = engine_core::gltf::load_file(&scene).unwrap();
    let sc = asset.main_scene().unwrap();
    let (w, h) = (img.width() as f32, img.height() as f32);
    let camera = engine_render::camera::CameraSetup::from_scene(&asset, sc, 0, w / h).unwrap();
    let share = |name: &str, test: &dyn Fn([u8; 3]) -> bool| {
        let node = sc
            .nodes
            .iter()
            .find(|n| n.name.as_deref() == Some(name))
            .unwrap();
        let b = asset.meshes[node.mesh.unwrap()].primitives[0].bounds;
        let (c, half) = ((b.min + b.max) * 0.5, (b.max - b.min) * 0.25);
        let (mut lo, mut hi) = (engine_core::math::Vec2::MAX, engine_core::math::Vec2::MIN);
        for k in 0..8 {
            let s = engine_core::math::Vec3::new(
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            );
            let clip =
                camera.proj * camera.view * node.world.transform_point3(c + half * s).extend(1.0);
            let ndc = clip.truncate().truncate() / clip.w;
            let px = (ndc + 1.0) * 0.5 * engine_core::math::Vec2::new(w, h);
            lo = lo.min(px);
            hi = hi.max(px);
        }
        let (mut n, mut yes) = (0, 0);
        for y in lo.y.max(0.0) as u32..(hi.y.min(h) as u32) {
            for x in lo.x.max(0.0) as u32..(hi.x.min(w) as u32) {
                n += 1;
                yes += test(img.get_pixel(x, y).0) as u32;
            }
        }
        assert!(n > 20, "{name}: {n} pixels");
        println!("{name}: {yes} of {n}");
        yes as f32 / n as f32
    };
    // The glowing kinds are the brightest things in the frame (near white-blue) and the Lit box
    // has none of that (measured: generator 23 %, cable 25 %, Lit 0; the generator's noise and
    // starfield leave dimmer cells between bright ones).
    let glow = |[_, g, b]: [u8; 3]| b > 200 && g > 150;
    assert!(share("generator", &glow) > 0.1, "the generator glows");
    assert!(share("cable", &glow) > 0.1, "the cable's bands glow");
    assert_eq!(share("lit", &glow), 0.0, "the Lit box does not");
    // The triplanar boxes show their textures without UVs: brick red (measured 83 %); moss
    // green on the vegetation's front (its `up` is +Z; 100 %); the environment's front face
    // painted green (98 %), no brick left on it.
    let brick = |[r, g, _]: [u8; 3]| r as i32 > g as i32 + 20;
    let green = |[r, g, b]: [u8; 3]| g as i32 > r as i32 + 30 && g > b;
    assert!(share("triplanar", &brick) > 0.4, "triplanar brick");
    assert!(
        share("triplanar normal", &brick) > 0.4,
        "triplanar normal brick"
    );
    assert!(share("vegetation", &green) > 0.5, "moss on the front");
    assert!(share("environment", &green) > 0.5, "the green front");
    assert!(share("environment", &brick) < 0.1, "painted over the brick");
    assert_eq!(
        share("triplanar", &green),
        0.0,
        "no moss on plain triplanar"
    );
    std::fs::remove_dir_all(&dir).ok();
}
