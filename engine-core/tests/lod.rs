//! LOD groups as authored in glTF: `MSFT_lod` with `MSFT_screencoverage`, and nodes'
//! `extras.lod`. Expected values are written by hand from the files.

mod common;

use common::{load_json, quad, Bin};
use engine_core::math::Vec3;
use engine_core::{ImportError, ImportWarning};
use serde_json::{json, Value};

/// Nodes drawing the unit quad [0,1]² (z = 0) at `x` offsets.
fn doc(nodes: Value, scene_roots: Value) -> Value {
    let mut bin = Bin::default();
    let prim = quad(&mut bin, true);
    let mut d = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": scene_roots}],
        "nodes": nodes,
        "meshes": [{"primitives": [prim]}],
    });
    bin.embed(&mut d);
    d
}

fn problem(doc: &Value) -> (String, String) {
    match load_json(doc) {
        Err(ImportError::Validation { path, problem }) => (path, problem),
        other => panic!("expected a validation error, got {other:?}"),
    }
}

#[test]
fn extras_lod_takes_the_children_in_order() {
    let d = doc(
        json!([
            {"name": "Crate", "translation": [0.0, 0.0, -5.0], "children": [1, 2, 3],
             "extras": {"lod": {"coverage": [0.6, 0.25, 0.05], "bias": 2.0, "fade_seconds": 0.25}}},
            {"name": "LOD0", "mesh": 0},
            {"name": "LOD1", "mesh": 0, "translation": [1.0, 0.0, 0.0]},
            {"name": "LOD2", "mesh": 0, "translation": [2.0, 0.0, 0.0]}
        ]),
        json!([0]),
    );
    let asset = load_json(&d).unwrap();
    let s = &asset.scenes[0];
    assert_eq!(s.lod_groups.len(), 1);
    let g = &s.lod_groups[0];
    let name = |i: usize| s.nodes[i].name.clone().unwrap();
    assert_eq!(
        g.levels.iter().map(|l| name(l.node)).collect::<Vec<_>>(),
        ["LOD0", "LOD1", "LOD2"]
    );
    assert_eq!(
        g.levels.iter().map(|l| l.coverage).collect::<Vec<_>>(),
        [0.6, 0.25, 0.05]
    );
    assert_eq!((g.bias, g.fade_seconds), (2.0, 0.25));
    assert_eq!(g.anchor.map(name).as_deref(), Some("Crate"));
    // The quads span x in [0, 3], y in [0, 1] at z = -5: the sphere about (1.5, 0.5, -5) of
    // half the diagonal of 3 x 1 x 0, stated in the world.
    let (c, r) = g.world_sphere(s);
    assert!((c - Vec3::new(1.5, 0.5, -5.0)).length() < 1e-6, "{c}");
    assert!((r - 10f32.sqrt() * 0.5).abs() < 1e-6, "{r}");
    let of = engine_core::lod::membership(s, &s.lod_groups);
    assert_eq!(of[0], None);
    assert_eq!(
        (1..4).map(|i| of[i]).collect::<Vec<_>>(),
        [Some((0, 0)), Some((0, 1)), Some((0, 2))]
    );
}

#[test]
fn msft_lod_adopts_levels_outside_the_tree_under_the_hosts_parent() {
    // The host (node 1) under a parent at z = -5; its coarser levels 2 and 3 are in no
    // scene's tree (as MSFT_lod files have them) and take the host's parent.
    let d = doc(
        json!([
            {"name": "Parent", "translation": [0.0, 0.0, -5.0], "children": [1]},
            {"name": "Host", "mesh": 0,
             "extensions": {"MSFT_lod": {"ids": [2, 3]}},
             "extras": {"MSFT_screencoverage": [0.5, 0.2, 0.01], "lod": {"bias": 0.5}}},
            {"name": "Mid", "mesh": 0, "translation": [0.0, 2.0, 0.0]},
            {"name": "Far", "mesh": 0}
        ]),
        json!([0]),
    );
    let mut d = d;
    d["extensionsUsed"] = json!(["MSFT_lod"]);
    let asset = load_json(&d).unwrap();
    assert!(
        !asset
            .warnings
            .iter()
            .any(|w| matches!(w, ImportWarning::UnsupportedExtension { .. })),
        "{:?}",
        asset.warnings
    );
    let s = &asset.scenes[0];
    assert_eq!(s.nodes.len(), 4);
    let find = |n: &str| {
        s.nodes
            .iter()
            .position(|x| x.name.as_deref() == Some(n))
            .unwrap()
    };
    let (parent, mid) = (find("Parent"), find("Mid"));
    assert_eq!(s.nodes[mid].parent, Some(parent));
    assert!(s.nodes[parent].children.contains(&mid));
    // Mid's world: the parent's z = -5 and its own y = 2.
    assert_eq!(
        s.nodes[mid].world.transform_point3(Vec3::ZERO),
        Vec3::new(0.0, 2.0, -5.0)
    );
    let g = &s.lod_groups[0];
    assert_eq!(
        g.levels.iter().map(|l| l.node).collect::<Vec<_>>(),
        [find("Host"), mid, find("Far")]
    );
    assert_eq!(
        g.levels.iter().map(|l| l.coverage).collect::<Vec<_>>(),
        [0.5, 0.2, 0.01]
    );
    assert_eq!(g.bias, 0.5);
    assert_eq!(g.fade_seconds, engine_core::lod::DEFAULT_FADE_SECONDS);
    assert_eq!(g.anchor, Some(parent));
    // Quads at y in [0, 1] and [2, 3] (x in [0, 1], z = -5): centre (0.5, 1.5, -5), half the
    // diagonal of 1 x 3 x 0.
    let (c, r) = g.world_sphere(s);
    assert!((c - Vec3::new(0.5, 1.5, -5.0)).length() < 1e-6, "{c}");
    assert!((r - 10f32.sqrt() * 0.5).abs() < 1e-6, "{r}");
}

#[test]
fn msft_lod_without_coverage_halves_per_level_and_warns() {
    let d = doc(
        json!([
            {"mesh": 0, "extensions": {"MSFT_lod": {"ids": [1, 2]}}},
            {"mesh": 0},
            {"mesh": 0}
        ]),
        json!([0]),
    );
    let asset = load_json(&d).unwrap();
    let g = &asset.scenes[0].lod_groups[0];
    assert_eq!(
        g.levels.iter().map(|l| l.coverage).collect::<Vec<_>>(),
        [0.5, 0.25, 0.0]
    );
    assert!(asset
        .warnings
        .contains(&ImportWarning::LodCoverageDefaulted { node: 0 }));
}

#[test]
fn bad_lod_groups_are_typed_errors_naming_the_field() {
    let level = |extras: Value| {
        doc(
            json!([
                {"name": "G", "children": [1, 2], "extras": extras},
                {"mesh": 0},
                {"mesh": 0}
            ]),
            json!([0]),
        )
    };
    let (p, why) = problem(&level(json!({"lod": {"coverage": [0.5]}})));
    assert_eq!(p, "nodes[0].extras.lod.coverage");
    assert!(why.contains("1 thresholds for 2 children"), "{why}");
    let (p, why) = problem(&level(json!({"lod": {"coverage": [0.2, 0.5]}})));
    assert_eq!(p, "nodes[0] (LOD group)");
    assert!(why.contains("not below level 0"), "{why}");
    let (p, _) = problem(&level(json!({"lod": {"coverage": [0.5, "far"]}})));
    assert_eq!(p, "nodes[0].extras.lod.coverage[1]");
    let (p, why) = problem(&level(json!({"lod": {"coverage": [0.5, 0.1], "bias": -1}})));
    assert_eq!(p, "nodes[0] (LOD group)");
    assert!(why.contains("bias -1"), "{why}");
    let (p, _) = problem(&level(json!({"lod": {"coverage": [0.5, 0.1], "fade": 1}})));
    assert_eq!(p, "nodes[0].extras.lod.fade");
    let (p, why) = problem(&level(json!({"lod": {"bias": 2}})));
    assert_eq!(p, "nodes[0].extras.lod.coverage");
    assert!(why.contains("missing"), "{why}");
    let (p, _) = problem(&level(json!({"lod": [0.5, 0.1]})));
    assert_eq!(p, "nodes[0].extras.lod");

    let host = |ids: Value, cov: Value| {
        doc(
            json!([
                {"mesh": 0, "extensions": {"MSFT_lod": {"ids": ids}},
                 "extras": {"MSFT_screencoverage": cov}},
                {"mesh": 0}
            ]),
            json!([0]),
        )
    };
    let (p, why) = problem(&host(json!([9]), json!([0.5, 0.1])));
    assert_eq!(p, "nodes[0].extensions.MSFT_lod.ids[0]");
    assert!(why.contains("no such node"), "{why}");
    let (p, _) = problem(&host(json!([0]), json!([0.5, 0.1])));
    assert_eq!(p, "nodes[0].extensions.MSFT_lod.ids[0]");
    let (p, why) = problem(&host(json!([1]), json!([0.5])));
    assert_eq!(p, "nodes[0].extras.MSFT_screencoverage");
    assert!(why.contains("1 thresholds for 2 levels"), "{why}");
    let (p, _) = problem(&host(json!("1"), json!([0.5, 0.1])));
    assert_eq!(p, "nodes[0].extensions.MSFT_lod.ids");

    // A level of one group holding another group's level: groups do not nest.
    let nested = doc(
        json!([
            {"name": "Outer", "children": [1, 2], "extras": {"lod": {"coverage": [0.5, 0.1]}}},
            {"name": "Inner", "children": [3, 4], "extras": {"lod": {"coverage": [0.4, 0.2]}}},
            {"mesh": 0},
            {"mesh": 0},
            {"mesh": 0}
        ]),
        json!([0]),
    );
    let (p, why) = problem(&nested);
    assert_eq!(p, "LOD group 'Inner'");
    assert!(why.contains("do not nest"), "{why}");
}
