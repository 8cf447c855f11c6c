//! Gravity sources read from glTF node extras (docs/level-format.md).

use engine_core::math::{Vec2, Vec3};
use engine_physics::gravity::{
    level_from_scene, Applied, AuthoringError, Faces, GravityLevel, LSide, Shape, Tier,
};

fn level_of(nodes: &str) -> Result<GravityLevel, AuthoringError> {
    let doc = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[{}]}}],"nodes":[{nodes}]}}"#,
        (0..nodes.matches("\"extras\"").count().max(1))
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(",")
    );
    let asset =
        engine_core::gltf::load_slice(doc.as_bytes(), None, "test.gltf").expect("valid glTF");
    level_from_scene(asset.main_scene().unwrap())
}

fn problem(nodes: &str) -> String {
    match level_of(nodes) {
        Err(AuthoringError::Invalid { problem, .. }) => problem,
        other => panic!("expected Invalid, got {other:?}"),
    }
}

#[test]
fn the_example_level_has_one_source_of_every_kind() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../levels/gravity-playground.gltf"
    );
    let asset = engine_core::gltf::load_file(path).unwrap();
    let level = level_from_scene(asset.main_scene().unwrap()).unwrap();
    let kinds: Vec<&str> = level
        .field
        .sources()
        .iter()
        .map(|s| s.shape.kind())
        .collect();
    assert_eq!(
        kinds,
        [
            "sphere",
            "box",
            "cylinder",
            "l_outside",
            "l_inside",
            "box",
            "sphere",
            "finite_plane",
            "plane"
        ]
    );
    assert_eq!(level.global_from.as_deref(), Some("\"world\" (#9)"));
    assert_eq!(level.field.global, Some(Vec3::new(0.0, -1.0, 0.0)));
    let room = level.field.source(level.find("room").unwrap()).unwrap();
    match room.shape {
        Shape::Box { half, faces, .. } => {
            assert_eq!(half, Vec3::new(5.0, 3.0, 5.0));
            assert!(!faces.contains(Faces::POS_Y));
            assert_eq!(faces.0.count_ones(), 5);
        }
        other => panic!("room is {other:?}"),
    }
    let bridge = level.field.source(level.find("bridge").unwrap()).unwrap();
    assert!(!bridge.enabled, "the bridge starts switched off");
    let floor = level.field.source(level.find("floor").unwrap()).unwrap();
    assert_eq!(floor.tier, Tier::LastResort);
    // The ledge is rotated 90 degrees about X: its top (local +Y) faces world +Z.
    let ledge = level.field.source(level.find("ledge").unwrap()).unwrap();
    assert!((ledge.rotation * Vec3::Y - Vec3::Z).length() < 1e-5);
    assert!(matches!(
        ledge.shape,
        Shape::LShape {
            side: LSide::Outside,
            ..
        }
    ));
    // Spot values: 5 m from the planet's centre (outer 4, falloff to 8): 9.81 * 0.75.
    let s = level.field.sample(Vec3::new(0.0, 5.0, 0.0), Vec3::Y);
    assert!((s.acceleration - Vec3::new(0.0, -9.81 * 0.75, 0.0)).length() < 1e-4);
    // Far above everything: the last-resort floor at y = -40 with range 200.
    let s = level.field.sample(Vec3::new(100.0, 100.0, 100.0), Vec3::Y);
    assert_eq!(s.tier, Applied::LastResort);
    assert!((s.acceleration.y + 9.81 * (1.0 - 140.0 / 200.0)).abs() < 1e-4);
    // Past the floor's range: only the global gravity is left.
    let s = level.field.sample(Vec3::new(0.0, 170.0, 0.0), Vec3::Y);
    assert_eq!(
        (s.tier, s.acceleration),
        (Applied::Global, Vec3::new(0.0, -1.0, 0.0))
    );
}

#[test]
fn every_parameter_reaches_the_shape_and_scale_multiplies_lengths() {
    let level = level_of(
        r#"{"name":"c","translation":[1,2,3],"scale":[2,2,2],"extras":{"note":"x","gravity":{"shape":"cylinder","strength":-4.5,"radius":1,"half_height":2,"outer":0.5,"outer_falloff":1.5,"caps":false,"tier":"last_resort","enabled":false,"name":"pipe"}}}"#,
    )
    .unwrap();
    let s = &level.field.sources()[0];
    assert_eq!(
        s.shape,
        Shape::Cylinder {
            radius: 2.0,
            half_height: 4.0,
            outer: 1.0,
            outer_falloff: 3.0,
            caps: false
        }
    );
    assert_eq!((s.strength, s.position), (-4.5, Vec3::new(1.0, 2.0, 3.0)));
    assert_eq!((s.tier, s.enabled), (Tier::LastResort, false));
    assert_eq!(level.sources[0].name, "pipe");

    let level = level_of(
        r#"{"name":"b","extras":{"gravity":{"shape":"box","strength":1,"half":[1,2,3],"outer_falloff":2,"faces":["-y","+z"]}}},
           {"name":"f","extras":{"gravity":{"shape":"finite_plane","strength":1,"half":[4,5],"range":6}}},
           {"extras":{"gravity":{"shape":"l_inside","strength":1,"radius":1,"floor":2,"wall":3,"half_depth":4,"range":0.5}}}"#,
    )
    .unwrap();
    let shapes: Vec<Shape> = level.field.sources().iter().map(|s| s.shape).collect();
    assert_eq!(
        shapes,
        [
            Shape::Box {
                half: Vec3::new(1.0, 2.0, 3.0),
                inner: 0.0,
                inner_falloff: 0.0,
                outer: 0.0,
                outer_falloff: 2.0,
                faces: Faces::NEG_Y.union(Faces::POS_Z)
            },
            Shape::FinitePlane {
                half: Vec2::new(4.0, 5.0),
                range: 6.0
            },
            Shape::LShape {
                radius: 1.0,
                floor: 2.0,
                wall: 3.0,
                half_depth: 4.0,
                range: 0.5,
                side: LSide::Inside
            },
        ]
    );
    // Names: gravity.name, else the node name, else node<index>.
    let names: Vec<&str> = level.sources.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["b", "f", "node2"]);
    // Nodes without extras.gravity (or with other extras) are not sources.
    let level = level_of(r#"{"name":"a","extras":{"note":"abc"}}"#).unwrap();
    assert!(level.field.sources().is_empty() && level.field.global.is_none());
}

#[test]
fn authoring_mistakes_are_typed_errors_naming_the_node() {
    assert!(
        problem(r#"{"extras":{"gravity":{"shape":"sphere","outer":1,"outer_falloff":2}}}"#)
            .contains("strength")
    );
    assert!(
        problem(r#"{"extras":{"gravity":{"shape":"torus","strength":1}}}"#)
            .contains("unknown shape \"torus\"")
    );
    // A typo in a parameter is caught, not ignored.
    assert!(problem(
        r#"{"extras":{"gravity":{"shape":"sphere","strength":1,"outer":1,"outer_falof":2}}}"#
    )
    .contains("outer_falof"));
    assert!(
        problem(r#"{"extras":{"gravity":{"shape":"sphere","strength":1,"outer":1}}}"#)
            .contains("outer_falloff")
    );
    assert!(problem(
        r#"{"extras":{"gravity":{"shape":"sphere","strength":1,"outer":3,"outer_falloff":2}}}"#
    )
    .contains("outer (3) must not exceed outer_falloff (2)"));
    assert!(problem(
        r#"{"extras":{"gravity":{"shape":"cylinder","strength":1,"radius":-1,"half_height":1,"outer_falloff":1}}}"#
    )
    .contains("radius must be a finite length >= 0"));
    assert!(problem(
        r#"{"extras":{"gravity":{"shape":"box","strength":1,"half":[1,1,1],"outer_falloff":1,"faces":["up"]}}}"#
    )
    .contains("unknown face \"up\""));
    assert!(problem(
        r#"{"extras":{"gravity":{"shape":"plane","strength":1,"range":1,"tier":"high"}}}"#
    )
    .contains("tier"));
    assert!(
        problem(r#"{"extras":{"gravity":{"shape":"plane","strength":"9.81","range":1}}}"#)
            .contains("strength must be a number")
    );
    assert!(
        problem(r#"{"extras":{"gravity":{"shape":"global","strength":1,"range":1}}}"#)
            .contains("range")
    );
    assert!(matches!(
        level_of(r#"{"name":"n","extras":{"gravity":[1,2]}}"#),
        Err(AuthoringError::NotAnObject { node }) if node == "\"n\" (#0)"
    ));
    assert!(matches!(
        level_of(r#"{"scale":[1,2,1],"extras":{"gravity":{"shape":"plane","strength":1,"range":1}}}"#),
        Err(AuthoringError::NonUniformScale { scale, .. }) if scale == [1.0, 2.0, 1.0]
    ));
    assert!(matches!(
        level_of(
            r#"{"scale":[-1,1,1],"extras":{"gravity":{"shape":"plane","strength":1,"range":1}}}"#
        ),
        Err(AuthoringError::NonUniformScale { .. })
    ));
    assert!(matches!(
        level_of(
            r#"{"name":"a","extras":{"gravity":{"shape":"plane","strength":1,"range":1}}},
               {"name":"a","extras":{"gravity":{"shape":"plane","strength":1,"range":1}}}"#
        ),
        Err(AuthoringError::DuplicateName { name, .. }) if name == "a"
    ));
    assert!(matches!(
        level_of(
            r#"{"extras":{"gravity":{"shape":"global","strength":1}}},
               {"extras":{"gravity":{"shape":"global","strength":2}}}"#
        ),
        Err(AuthoringError::DuplicateGlobal { .. })
    ));
    // The error message names the node for the level designer.
    let e = level_of(r#"{"name":"lift","extras":{"gravity":{"shape":"torus","strength":1}}}"#)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("node \"lift\" (#0): extras.gravity: unknown shape"),
        "{e}"
    );
}

#[test]
fn global_direction_follows_the_node() {
    // A node rotated 90 degrees about Z: its -Y points along +X.
    let level = level_of(
        r#"{"rotation":[0,0,0.70710678,0.70710678],"extras":{"gravity":{"shape":"global","strength":3}}}"#,
    )
    .unwrap();
    let g = level.field.global.unwrap();
    assert!((g - Vec3::new(3.0, 0.0, 0.0)).length() < 1e-5, "{g}");
}

/// Strengths beyond ±1e4 m/s² and lengths that overflow once multiplied by the node's scale
/// are authoring errors (they overflowed the field: `up` became zero, magnitudes infinite).
#[test]
fn strengths_and_scaled_lengths_that_overflow_are_errors() {
    assert!(
        level_of(r#"{"extras":{"gravity":{"shape":"plane","strength":1e4,"range":1}}}"#).is_ok()
    );
    let p = problem(r#"{"extras":{"gravity":{"shape":"plane","strength":1.5e4,"range":1}}}"#);
    assert!(p.contains("within ±10000"), "{p}");
    let p = problem(r#"{"extras":{"gravity":{"shape":"plane","strength":-1e30,"range":1}}}"#);
    assert!(p.contains("strength"), "{p}");
    // Each length finite, times the node's scale not.
    let p = problem(
        r#"{"scale":[1e12,1e12,1e12],"extras":{"gravity":{"shape":"sphere","strength":1,"outer":1e30,"outer_falloff":1e30}}}"#,
    );
    assert!(
        p.contains("after the node's scale") && p.contains("outer"),
        "{p}"
    );
    // A large but representable scale is fine and multiplies every length.
    let level = level_of(
        r#"{"scale":[1e3,1e3,1e3],"extras":{"gravity":{"shape":"sphere","strength":1,"outer":2,"outer_falloff":3}}}"#,
    )
    .unwrap();
    assert_eq!(
        level.field.sources()[0].shape,
        Shape::Sphere {
            inner_falloff: 0.0,
            inner: 0.0,
            outer: 2000.0,
            outer_falloff: 3000.0
        }
    );
}

/// A zero scale is reported as a zero scale naming the axis (it read "the world transform is
/// not finite").
#[test]
fn zero_scale_is_said_as_such() {
    match level_of(
        r#"{"name":"lift","scale":[1,0,1],"extras":{"gravity":{"shape":"plane","strength":1,"range":1}}}"#,
    ) {
        Err(e @ AuthoringError::ZeroScale { axis: 'Y', .. }) => {
            let m = e.to_string();
            assert!(
                m.contains("\"lift\"") && m.contains("zero scale on axis Y"),
                "{m}"
            )
        }
        other => panic!("{other:?}"),
    }
}

/// Every authoring error a level designer can meet, in full: each names the node (as written,
/// with its index) and the field, and says what to change.
#[test]
fn every_authoring_message_in_full() {
    let says = |nodes: &str, want: &str| match level_of(nodes) {
        Err(e) => assert_eq!(e.to_string(), want),
        Ok(_) => panic!("expected an error: {nodes}"),
    };
    says(
        r#"{"name":"n","extras":{"gravity":[1,2]}}"#,
        r#"node "n" (#0): extras.gravity must be a JSON object"#,
    );
    says(
        r#"{"name":"lift","extras":{"gravity":{"shape":"torus","strength":1}}}"#,
        r#"node "lift" (#0): extras.gravity: unknown shape "torus"; shapes are plane, sphere, box, finite_plane, cylinder, l_inside, l_outside, global"#,
    );
    says(
        r#"{"name":"lift","scale":[1,2,1],"extras":{"gravity":{"shape":"plane","strength":1,"range":1}}}"#,
        r#"node "lift" (#0): gravity sources need a uniform, unmirrored scale; the world scale is [1.0, 2.0, 1.0]"#,
    );
    says(
        r#"{"name":"lift","scale":[1,0,1],"extras":{"gravity":{"shape":"plane","strength":1,"range":1}}}"#,
        r#"node "lift" (#0): zero scale on axis Y (world scale [1.0, 0.0, 1.0]); a gravity source needs a uniform scale above zero"#,
    );
    says(
        r#"{"name":"a","extras":{"gravity":{"shape":"plane","strength":1,"range":1}}},
           {"name":"a","extras":{"gravity":{"shape":"plane","strength":1,"range":1}}}"#,
        r#"two gravity sources are named "a" (nodes "a" (#0) and "a" (#1)); names must be unique"#,
    );
    says(
        r#"{"name":"g1","extras":{"gravity":{"shape":"global","strength":1}}},
           {"name":"g2","extras":{"gravity":{"shape":"global","strength":2}}}"#,
        r#"two global gravities (nodes "g1" (#0) and "g2" (#1)); a level has at most one"#,
    );
    // A file's world transforms are finite (the importer refuses others); a scene built in code
    // can still hold one.
    let mut b = engine_core::procedural::SceneBuilder::new("code");
    b.node(
        None,
        engine_core::math::Mat4::from_translation(Vec3::new(f32::NAN, 0.0, 0.0)),
    );
    let mut asset = b.build();
    let node = &mut asset.scenes[0].nodes[0];
    node.name = Some("pad".into());
    node.extras =
        Some(serde_json::json!({"gravity": {"shape": "plane", "strength": 1, "range": 1}}));
    assert_eq!(
        level_from_scene(&asset.scenes[0]).unwrap_err().to_string(),
        r#"node "pad" (#0): the world transform is not finite"#
    );
}
