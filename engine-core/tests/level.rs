//! Multi-scene levels: the manifest and its errors, streaming volumes, GUID references across
//! scenes (resolve, unresolve, re-resolve; missing targets and duplicates named), the checks of
//! `game check-level`, and the streamer's states, cancellation, failures and determinism.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use engine_core::level::{
    check_level, resolve_references, stream_volumes, LevelError, LevelManifest,
};
use engine_core::math::Vec3;
use engine_core::streaming::{Event, Prepare, SceneState, Streamer, Timing};

fn stream_level() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../levels/stream/level.json")
}

fn temp_level(name: &str, edit: impl FnOnce(&Path)) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("alone-level-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let src = stream_level().parent().unwrap().to_path_buf();
    for f in ["level.json", "hub.gltf", "east.gltf", "west.gltf"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    edit(&dir);
    dir.join("level.json")
}

#[test]
fn manifests_are_checked() {
    let m = LevelManifest::load(&stream_level()).unwrap();
    assert_eq!(
        m.scenes
            .iter()
            .map(|s| (s.name.as_str(), s.start))
            .collect::<Vec<_>>(),
        [("hub", true), ("east", false), ("west", false)]
    );
    let p = Path::new("levels/x/level.json");
    let bad = |text: &str| LevelManifest::parse(text, p).unwrap_err();
    assert!(matches!(bad("{"), LevelError::Manifest { .. }));
    assert!(matches!(
        bad(r#"{"scenes": []}"#),
        LevelError::Manifest { .. }
    ));
    assert!(
        bad(r#"{"scenes": [{"name": "a", "file": "a.gltf", "stat": true}]}"#)
            .to_string()
            .contains("stat")
    );
    // The manifest's messages in full.
    assert_eq!(
        bad(r#"{"scenes": [{"name": "a", "file": "a.gltf", "stat": true}]}"#).to_string(),
        "levels/x/level.json: cannot read the level manifest: unknown field `stat`, expected one of `name`, `file`, `start` at line 1 column 50"
    );
    assert_eq!(
        bad(r#"{"scenes": [{"name": "a", "file": "../secret.gltf"}]}"#).to_string(),
        "levels/x/level.json: scene \"a\" names file \"../secret.gltf\", which leaves the level's folder"
    );
    assert_eq!(
        bad(r#"{"scenes": [{"name": "a", "file": "a.gltf"}, {"name": "a", "file": "b.gltf"}]}"#)
            .to_string(),
        "levels/x/level.json: scene \"a\" is listed twice"
    );
    assert_eq!(
        bad(r#"{"scenes": [{"name": "a", "file": "a.gltf"}, {"name": "a", "file": "b.gltf"}]}"#),
        LevelError::DuplicateScene {
            file: "levels/x/level.json".into(),
            scene: "a".into()
        }
    );
    // Larger than a manifest may be: refused from its size, before it is read.
    let dir = std::env::temp_dir().join(format!("alone-manifest-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let big = dir.join("level.json");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(engine_core::level::MAX_MANIFEST_BYTES + 1)
        .unwrap();
    let e = LevelManifest::load(&big).unwrap_err().to_string();
    assert!(e.contains("more than the 1048576"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
    for outside in ["../secret.gltf", "/etc/level.gltf", "a/../../b.gltf", ""] {
        let text = format!(r#"{{"scenes": [{{"name": "a", "file": "{outside}"}}]}}"#);
        assert!(
            matches!(bad(&text), LevelError::OutsideLevel { .. }),
            "{outside}"
        );
    }
}

#[test]
fn the_example_level_checks_clean_and_its_volumes_read() {
    let m = LevelManifest::load(&stream_level()).unwrap();
    assert_eq!(check_level(&m), Vec::<LevelError>::new());
    let hub = engine_core::gltf::load_file(m.file_of("hub").unwrap()).unwrap();
    let vs = stream_volumes("hub.gltf", hub.main_scene().unwrap()).unwrap();
    assert_eq!(vs.len(), 2);
    let east = vs.iter().find(|v| v.node == "to-east").unwrap();
    assert_eq!(east.load, ["east"]);
    // Centred on (9, 1, 0), 4 × 6 × 20.
    assert!(east.contains(Vec3::new(9.0, 1.0, 0.0)));
    assert!(east.contains(Vec3::new(10.9, -1.9, 9.9)));
    assert!(!east.contains(Vec3::new(11.1, 1.0, 0.0)));
    assert!(!east.contains(Vec3::new(0.0, 1.0, 0.0)));
}

#[test]
fn check_level_names_the_file_and_node_of_each_problem() {
    // A reference to a GUID nobody has, a GUID shared by two scenes, a volume naming an unknown
    // scene, a scene file that does not parse.
    let level = temp_level("broken", |dir| {
        let hub = std::fs::read_to_string(dir.join("hub.gltf")).unwrap();
        let hub = hub.replace(
            "5e1f0a00-0000-4000-8000-0000000000e1",
            "5e1f0a00-0000-4000-8000-00000000dead",
        );
        let hub = hub.replace("\"east\"\n", "\"north\"\n");
        std::fs::write(dir.join("hub.gltf"), hub).unwrap();
        let west = std::fs::read_to_string(dir.join("west.gltf")).unwrap();
        // The west scene's volume takes the hub generator's GUID.
        let west = west.replace(
            "\"extras\": {\n    \"stream\"",
            "\"extras\": {\n    \"guid\": \"5e1f0a00-0000-4000-8000-0000000000a1\",\n    \"stream\"",
        );
        std::fs::write(dir.join("west.gltf"), west).unwrap();
        std::fs::write(dir.join("east.gltf"), "{ not json").unwrap();
    });
    let m = LevelManifest::load(&level).unwrap();
    let errors = check_level(&m);
    let text: Vec<String> = errors.iter().map(|e| e.to_string()).collect();
    // The messages in full, as `game check-level` prints them.
    let d = level.parent().unwrap().display();
    assert_eq!(
        text,
        [
            format!("{d}/east.gltf: scene \"east\" cannot be loaded: the glTF JSON is invalid at line 1, column 3: key must be a string"),
            format!("{d}/hub.gltf, node \"to-east\": extras.stream names scene \"north\", which the level does not have"),
            format!("GUID 5e1f0a00-0000-4000-8000-0000000000a1 belongs to node \"generator\" of {d}/hub.gltf and to node \"west-leaves-east\" of {d}/west.gltf; GUIDs must be unique across the level"),
            format!("{d}/hub.gltf, node \"generator\": extras.generator.toggles refers to 5e1f0a00-0000-4000-8000-00000000dead, which no scene of the level contains"),
        ]
    );
    assert!(
        errors.iter().any(|e| matches!(e, LevelError::Load { scene, file, .. } if scene == "east" && file.ends_with("east.gltf"))),
        "{text:#?}"
    );
    assert!(
        errors.iter().any(|e| matches!(e, LevelError::MissingTarget { node, path, file, .. }
            if node == "generator" && path == "extras.generator.toggles" && file.ends_with("hub.gltf"))),
        "{text:#?}"
    );
    assert!(
        errors.iter().any(|e| matches!(e, LevelError::DuplicateGuid { first_file, first_node, second_file, second_node, .. }
            if first_file.ends_with("hub.gltf") && first_node == "generator"
                && second_file.ends_with("west.gltf") && second_node == "west-leaves-east")),
        "{text:#?}"
    );
    assert!(
        errors.iter().any(|e| matches!(e, LevelError::UnknownScene { scene, node, .. } if scene == "north" && node == "to-east")),
        "{text:#?}"
    );
    std::fs::remove_dir_all(level.parent().unwrap()).ok();
}

#[test]
fn references_resolve_unresolve_and_resolve_again() {
    let m = LevelManifest::load(&stream_level()).unwrap();
    let load = |n: &str| engine_core::gltf::load_file(m.file_of(n).unwrap()).unwrap();
    let (hub, east) = (load("hub"), load("east"));
    let (h, e) = (hub.main_scene().unwrap(), east.main_scene().unwrap());
    let generator = h
        .nodes
        .iter()
        .position(|n| n.name.as_deref() == Some("generator"))
        .unwrap();
    let source = e
        .nodes
        .iter()
        .position(|n| n.name.as_deref() == Some("east-gravity"))
        .unwrap();
    // Both active: resolved to the east scene's gravity node.
    let r = resolve_references(&[("hub", "hub.gltf", h), ("east", "east.gltf", e)]).unwrap();
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].from, ("hub".to_string(), generator));
    assert_eq!(r[0].to, Some(("east".to_string(), source)));
    // East unloaded: unresolved, not dangling.
    let r = resolve_references(&[("hub", "hub.gltf", h)]).unwrap();
    assert_eq!(r[0].to, None);
    // Loaded again (a fresh import): resolved again.
    let east2 = load("east");
    let r = resolve_references(&[
        ("hub", "hub.gltf", h),
        ("east", "east.gltf", east2.main_scene().unwrap()),
    ])
    .unwrap();
    assert_eq!(r[0].to, Some(("east".to_string(), source)));
    // The same scene twice is a duplicate-GUID error naming both.
    let e = resolve_references(&[
        ("east", "east.gltf", e),
        ("east2", "east-copy.gltf", east2.main_scene().unwrap()),
    ])
    .unwrap_err();
    assert!(
        e.to_string().contains("east.gltf") && e.to_string().contains("east-copy.gltf"),
        "{e}"
    );
}

/// A prepare step that counts triangles (what the game does is a BVH and upload data).
fn triangles() -> Prepare<usize> {
    Arc::new(|asset, scene| Ok(engine_core::summary::SceneSummary::of(asset, scene).triangles))
}

/// Runs a scripted session: hub at start, east requested at frame 2, west at 3 and cancelled
/// at 4, east unloaded at 8; returns every event with its frame and the final states.
fn session(workers: usize, level: &Path) -> (Vec<(u64, Event)>, Vec<SceneState>) {
    let m = LevelManifest::load(level).unwrap();
    let mut s = Streamer::new(m, triangles(), workers, Timing::Frames(3));
    let mut log = Vec::new();
    s.request_load("hub");
    for frame in 1..=14u64 {
        match frame {
            2 => assert!(s.request_load("east")),
            3 => assert!(s.request_load("west")),
            4 => assert!(s.request_unload("west")),
            8 => assert!(s.request_unload("east")),
            _ => {}
        }
        for e in s.update() {
            log.push((frame, e));
        }
        for loaded in s.take_ready() {
            assert!(loaded.payload > 0);
        }
        for name in s.unloading() {
            s.finished_unload(&name);
        }
    }
    let states = ["hub", "east", "west"]
        .iter()
        .map(|n| s.state(n).unwrap().clone())
        .collect();
    (log, states)
}

#[test]
fn the_streamer_moves_scenes_through_their_states() {
    let m = LevelManifest::load(&stream_level()).unwrap();
    let mut s = Streamer::new(m, triangles(), 1, Timing::Frames(2));
    assert!(!s.request_load("north"), "an unknown scene");
    assert!(s.request_load("hub"));
    assert_eq!(s.state("hub"), Some(&SceneState::Queued));
    assert_eq!(s.update(), [Event::Queued("hub".into())]);
    assert!(matches!(s.state("hub"), Some(SceneState::Loading(_))));
    assert!(s.take_ready().is_empty(), "not before its frame");
    assert_eq!(s.update(), [Event::Ready("hub".into())]);
    assert_eq!(s.progress("hub"), Some(1.0));
    let ready = s.take_ready();
    assert_eq!(ready.len(), 1);
    assert_eq!(
        ready[0].payload, 24,
        "the hub's two boxes, 12 triangles each"
    );
    assert!(ready[0].times.bytes > 0);
    assert_eq!(s.state("hub"), Some(&SceneState::Active));
    s.request_unload("hub");
    assert_eq!(s.state("hub"), Some(&SceneState::Unloading));
    assert_eq!(s.unloading(), ["hub"]);
    s.finished_unload("hub");
    assert_eq!(s.state("hub"), Some(&SceneState::Unloaded));
    assert_eq!(s.update(), [Event::Unloaded("hub".into())]);
}

#[test]
fn the_same_timeline_gives_the_same_states_with_or_without_threads() {
    let (inline, states) = session(0, &stream_level());
    let (threaded, states2) = session(2, &stream_level());
    assert_eq!(inline, threaded);
    assert_eq!(states, states2);
    // What the timeline says (a load asked for before update k is ready at update k − 1 + 3):
    // hub ready at 3, east (asked before update 2) at 4, west cancelled before update 4 (never
    // ready), east's unload reported by update 9 (released after update 8); hub still active.
    assert!(
        inline.contains(&(3, Event::Ready("hub".into()))),
        "{inline:?}"
    );
    assert!(
        inline.contains(&(4, Event::Ready("east".into()))),
        "{inline:?}"
    );
    assert!(
        inline.contains(&(4, Event::Cancelled("west".into()))),
        "{inline:?}"
    );
    assert!(!inline
        .iter()
        .any(|(_, e)| *e == Event::Ready("west".into())));
    assert!(
        inline.contains(&(9, Event::Unloaded("east".into()))),
        "{inline:?}"
    );
    assert_eq!(
        states,
        [
            SceneState::Active,
            SceneState::Unloaded,
            SceneState::Unloaded
        ]
    );
}

#[test]
fn a_broken_scene_fails_alone_with_its_file_named() {
    let level = temp_level("fail", |dir| {
        std::fs::write(dir.join("east.gltf"), b"glTF\x02\0\0\0\x10\0\0\0garbage!").unwrap();
        std::fs::remove_file(dir.join("west.gltf")).unwrap();
    });
    let m = LevelManifest::load(&level).unwrap();
    let mut s = Streamer::new(m, triangles(), 2, Timing::Frames(1));
    for n in ["hub", "east", "west"] {
        s.request_load(n);
    }
    s.update();
    s.update();
    assert_eq!(s.state("hub"), Some(&SceneState::Ready));
    for (n, file) in [("east", "east.gltf"), ("west", "west.gltf")] {
        match s.state(n) {
            Some(SceneState::Failed(LevelError::Load { file: f, scene, .. })) => {
                assert!(f.ends_with(file) && scene == n, "{f} {scene}")
            }
            other => panic!("{n}: {other:?}"),
        }
    }
    assert_eq!(s.take_ready().len(), 1);
    // A failed scene can be asked for again (and fails again, cleanly).
    assert!(s.request_load("west"));
    s.update();
    s.update();
    assert!(matches!(s.state("west"), Some(SceneState::Failed(_))));
    drop(s);
    std::fs::remove_dir_all(level.parent().unwrap()).ok();
}

/// Streaming-volume and reference mistakes, in full: the file, the node and the field.
#[test]
fn volume_and_reference_messages_in_full() {
    let scene_with = |extras: serde_json::Value| {
        let mut b = engine_core::procedural::SceneBuilder::new("s");
        b.node(None, engine_core::math::Mat4::IDENTITY);
        let mut asset = b.build();
        asset.scenes[0].nodes[0].name = Some("door".into());
        asset.scenes[0].nodes[0].extras = Some(extras);
        asset
    };
    let a = scene_with(serde_json::json!({"stream": {"size": [2, 0, 2], "load": ["east"]}}));
    assert_eq!(
        stream_volumes("hub.gltf", &a.scenes[0]).unwrap_err().to_string(),
        "hub.gltf, node \"door\": extras.stream: size [2.0, 0.0, 2.0] must be three positive numbers"
    );
    let a = scene_with(serde_json::json!({"stream": {"size": [2, 2, 2]}}));
    assert_eq!(
        stream_volumes("hub.gltf", &a.scenes[0])
            .unwrap_err()
            .to_string(),
        "hub.gltf, node \"door\": extras.stream: neither load nor unload lists a scene"
    );
    let a = scene_with(serde_json::json!({"generator": {"toggles": [{"ref": "nope"}]}}));
    assert_eq!(
        engine_core::level::references("hub.gltf", &a.scenes[0])
            .unwrap_err()
            .to_string(),
        "hub.gltf, node \"door\": extras.generator.toggles[0]: 'nope' is not a GUID: expected 32 hexadecimal digits as 8-4-4-4-12, e.g. 67e55044-10b1-426f-9247-bb680e5fe0c8"
    );
    // Deeper than any file can be (a scene built in code): an error, not a skipped reference.
    let mut deep = serde_json::json!({"ref": "67e55044-10b1-426f-9247-bb680e5fe0c8"});
    for _ in 0..300 {
        deep = serde_json::json!([deep]);
    }
    let a = scene_with(deep);
    assert!(engine_core::level::references("hub.gltf", &a.scenes[0])
        .unwrap_err()
        .to_string()
        .ends_with("[0]: nested over 256 levels deep"));
}

/// The attach hook runs on the loading thread with the scene file's path before `prepare`,
/// and what it adds is in the asset handed over (a game attaches baked light there); its error
/// fails that load with the file named.
#[test]
fn the_attach_hook_adds_to_each_file_before_prepare() {
    let m = LevelManifest::load(&stream_level()).unwrap();
    let attach: engine_core::streaming::Attach = Arc::new(|asset, path| {
        if path.ends_with("east.gltf") {
            return Err("no bake for the east".into());
        }
        asset.scenes[0].name = Some(format!("attached {}", path.display()));
        Ok(())
    });
    // `prepare` sees the attached name.
    let prepare: Prepare<bool> = Arc::new(|_, scene| {
        Ok(scene
            .name
            .as_deref()
            .is_some_and(|n| n.starts_with("attached")))
    });
    let mut s = Streamer::with_attach(m, Some(attach), prepare, 1, Timing::Frames(1));
    s.request_load("hub");
    s.request_load("east");
    let mut ready = Vec::new();
    let mut failed = Vec::new();
    for _ in 0..50 {
        for e in s.update() {
            if let Event::Failed(name) = e {
                let why = match s.state(&name) {
                    Some(SceneState::Failed(e)) => e.to_string(),
                    other => format!("{other:?}"),
                };
                failed.push((name, why));
            }
        }
        ready.extend(s.take_ready());
        if !ready.is_empty() && !failed.is_empty() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert_eq!(ready.len(), 1);
    assert!(ready[0].payload, "prepare ran before the hook");
    let name = ready[0].asset.scenes[0].name.clone().unwrap();
    assert!(name.ends_with("hub.gltf"), "{name}");
    assert_eq!(failed.len(), 1, "{failed:?}");
    assert!(
        failed[0].0 == "east" && failed[0].1.contains("no bake for the east"),
        "{failed:?}"
    );
}

/// With deterministic timing an update waits for a load that is due and not done, and says
/// how long; as-soon-as-done timing never waits.
#[test]
fn an_update_says_how_long_it_waited_for_a_due_load() {
    let slow: Prepare<()> = Arc::new(|_, _| {
        std::thread::sleep(std::time::Duration::from_millis(60));
        Ok(())
    });
    let m = LevelManifest::load(&stream_level()).unwrap();
    let mut s = Streamer::new(m.clone(), slow.clone(), 1, Timing::Frames(1));
    assert_eq!(s.waited(), std::time::Duration::ZERO);
    s.request_load("hub");
    // Due at the first update: it blocks until the worker's 60 ms prepare is done.
    assert_eq!(
        s.update(),
        [Event::Queued("hub".into()), Event::Ready("hub".into())]
    );
    assert!(
        s.waited() >= std::time::Duration::from_millis(50),
        "{:?}",
        s.waited()
    );
    // The next update has nothing to wait for.
    s.update();
    assert_eq!(s.waited(), std::time::Duration::ZERO);
    let mut s = Streamer::new(m, slow, 1, Timing::AsSoonAsDone);
    s.request_load("hub");
    let mut ready = false;
    for _ in 0..100 {
        ready |= s.update().iter().any(|e| *e == Event::Ready("hub".into()));
        assert_eq!(s.waited(), std::time::Duration::ZERO);
        if ready {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(ready);
}
