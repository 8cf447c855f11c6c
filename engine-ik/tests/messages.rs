//! Every error engine-ik returns, produced through its public API, with its whole message:
//! each names the joint, key or rig part and says what is wrong (angles in radians, as the API
//! takes them).

use engine_core::math::{Quat, Vec3};
use engine_ik::{fabrik, Chain, Curve, Joint, Key, Rig, SolveOptions, Swing};

fn leg() -> Vec<Vec3> {
    vec![
        Vec3::ZERO,
        Vec3::new(0.0, -1.0, 0.0),
        Vec3::new(0.0, -2.0, 0.0),
    ]
}

fn chain_error(rest: Vec<Vec3>, joints: Vec<Joint>) -> String {
    Chain::with_joints(rest, joints, Vec3::Y)
        .unwrap_err()
        .to_string()
}

#[test]
fn chain_messages() {
    assert_eq!(
        Chain::new(vec![Vec3::ZERO]).unwrap_err().to_string(),
        "a chain needs at least two joints, got 1"
    );
    assert_eq!(
        Chain::new(vec![Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0)])
            .unwrap_err()
            .to_string(),
        "rest joint 1 is not finite"
    );
    assert_eq!(
        chain_error(leg(), vec![Joint::default()]),
        "expected 2 joints, got 1"
    );
    let with = |swing: Swing, twist: (f32, f32)| {
        chain_error(leg(), vec![Joint::default(), Joint { swing, twist }])
    };
    assert_eq!(
        with(Swing::Cone { angle: 4.0 }, (0.0, 0.0)),
        "joint 1: cone angle 4 rad must be within 0..=pi rad"
    );
    assert_eq!(
        with(
            Swing::Hinge {
                axis: Vec3::ZERO,
                min: 0.0,
                max: 1.0
            },
            (0.0, 0.0)
        ),
        "joint 1: hinge axis [0, 0, 0] is not a direction"
    );
    assert_eq!(
        with(
            Swing::Hinge {
                axis: Vec3::X,
                min: 1.0,
                max: 0.5
            },
            (0.0, 0.0)
        ),
        "joint 1: hinge limits 1..0.5 rad are not an interval (min <= max, both finite)"
    );
    assert_eq!(
        with(
            Swing::Ellipse {
                up: 0.5,
                down: 2.0,
                left: 0.5,
                right: 0.5
            },
            (0.0, 0.0)
        ),
        "joint 1: ellipse angles must be in (0, pi/2) rad, got up 0.5, down 2, left 0.5, right 0.5"
    );
    assert_eq!(
        with(Swing::Free, (0.1, 0.5)),
        "joint 1: twist range 0.1..0.5 rad must contain 0"
    );
}

#[test]
fn curve_and_solve_messages() {
    let key = |t: f32, value: f32| Key {
        t,
        value,
        tangent: 0.0,
    };
    assert_eq!(
        Curve::new(vec![]).unwrap_err().to_string(),
        "a curve needs at least one key"
    );
    assert_eq!(
        Curve::new(vec![key(0.0, 0.0), key(0.5, f32::INFINITY)])
            .unwrap_err()
            .to_string(),
        "key 1 is not finite"
    );
    assert_eq!(
        Curve::new(vec![key(0.0, 0.0), key(0.5, 1.0), key(0.5, 0.0)])
            .unwrap_err()
            .to_string(),
        "key times must increase strictly; key 2 does not"
    );
    let chain = Chain::new(leg()).unwrap();
    let mut pose = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    let opts = SolveOptions::default();
    let solve = |pose: &mut engine_ik::Pose, root: Vec3, target: Vec3| {
        fabrik(&chain, pose, root, Quat::IDENTITY, target, &opts)
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        solve(&mut pose, Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0)),
        "the target [NaN, 0, 0] is not finite"
    );
    assert_eq!(
        solve(&mut pose, Vec3::new(0.0, f32::INFINITY, 0.0), Vec3::X),
        "the root [0, inf, 0] or the base rotation is not finite"
    );
    let mut short = Chain::new(vec![Vec3::ZERO, Vec3::Y])
        .unwrap()
        .rest_pose(Vec3::ZERO, Quat::IDENTITY);
    assert_eq!(
        solve(&mut short, Vec3::ZERO, Vec3::X),
        "the pose has 2 joints, the chain 3"
    );
}

#[test]
fn rig_messages() {
    let rig = |nodes: &str| {
        let doc = format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[{}]}}],"nodes":[{nodes}]}}"#,
            (0..nodes.matches("\"name\"").count())
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(",")
        );
        let asset = engine_core::gltf::load_slice(doc.as_bytes(), None, "rig.gltf").unwrap();
        Rig::from_scene(asset.main_scene().unwrap())
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        rig(r#"{"name":"torso"}"#),
        "the scene has no node named \"body\""
    );
    assert_eq!(
        rig(r#"{"name":"body"}"#),
        "no leg joints: expected nodes named leg.<name>.<index> (docs/ik.md)"
    );
    assert_eq!(
        rig(r#"{"name":"body"},{"name":"leg.a.0"},{"name":"leg.a.2"}"#),
        "leg \"a\": joint indices must run 0, 1, 2, ... without gaps; found [0, 2]"
    );
    assert_eq!(
        rig(r#"{"name":"body"},{"name":"leg.a.x"}"#),
        "node \"leg.a.x\": a leg joint name is leg.<name>.<index> with a whole-number index"
    );
    assert_eq!(
        rig(r#"{"name":"body"},{"name":"leg.a.0"}"#),
        "leg \"a\": a chain needs at least two joints, got 1"
    );
    assert_eq!(
        rig(r#"{"name":"body","scale":[1,0,1]},{"name":"leg.a.0"},{"name":"leg.a.1"}"#),
        "the body node's world transform cannot be inverted"
    );
}
