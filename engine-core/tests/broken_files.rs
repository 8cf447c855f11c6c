//! The broken-input corpus, `test-assets/broken/`: one small file per class of hostile or
//! mistaken input that issue #11 found (and a few of our own of each class), with what each
//! gets. Every file of the folder must have an entry here, so a new corpus file cannot go
//! unchecked; the same files seed the fuzzer (docs/fuzzing.md).

use std::path::PathBuf;

use engine_core::{gltf, ImportError, ImportWarning, SceneAsset};

fn folder() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../test-assets/broken")
}

type Check = fn(&Result<SceneAsset, ImportError>) -> bool;

/// (file, what it must give, in words).
const EXPECTED: &[(&str, Check, &str)] = &[
    (
        "accessor-without-buffer-view.gltf",
        |r| {
            r.as_ref().is_ok_and(|a| {
                let n = &a.meshes[0].primitives[0].normals;
                n.len() == 3 && n.iter().all(|v| *v == engine_core::math::Vec3::ZERO)
            })
        },
        "imports, its NORMAL accessor without a bufferView read as three zero vectors",
    ),
    (
        "base-color-factor-out-of-range.gltf",
        |r| matches!(r, Err(ImportError::Validation { path, .. }) if path == "materials[0].pbrMetallicRoughness.baseColorFactor"),
        "Validation naming materials[0].pbrMetallicRoughness.baseColorFactor",
    ),
    (
        "camera-znear-infinite.gltf",
        |r| matches!(r, Err(ImportError::Validation { path, .. }) if path == "cameras[0]"),
        "Validation naming cameras[0]",
    ),
    (
        "child-listed-twice.gltf",
        |r| {
            matches!(
                r,
                Err(ImportError::DuplicateChild {
                    node: 1,
                    parent: 0,
                    ..
                })
            )
        },
        "DuplicateChild: node 0 lists node 1 twice",
    ),
    (
        "colliding-sibling-names.gltf",
        |r| {
            r.as_ref().is_ok_and(|a| {
                let g: std::collections::HashSet<_> =
                    a.scenes[0].nodes.iter().map(|n| n.guid).collect();
                g.len() == a.scenes[0].nodes.len()
            })
        },
        "imports with distinct derived GUIDs for a, a and a[1]",
    ),
    (
        "duplicate-scene-roots.gltf",
        |r| matches!(r, Err(ImportError::Validation { path, .. }) if path == "scenes[0].nodes"),
        "Validation naming scenes[0].nodes",
    ),
    (
        "extras-nested-too-deep.gltf",
        |r| matches!(r, Err(ImportError::InvalidExtras { .. })),
        "InvalidExtras naming the node",
    ),
    (
        "header-length-below-12.glb",
        |r| matches!(r, Err(ImportError::InvalidGlb { .. })),
        "InvalidGlb",
    ),
    (
        "huge-quaternion.gltf",
        |r| {
            r.as_ref().is_ok_and(|a| {
                let q = a.scenes[0].nodes[0].transform.rotation;
                let want = engine_core::math::Quat::from_xyzw(1.0, 0.0, 0.0, 1.0).normalize();
                q.dot(want).abs() > 1.0 - 1e-6
                    && a.warnings
                        .contains(&ImportWarning::NormalisedRotation { node: 0 })
            })
        },
        "imports the rotation it describes (90° about X), with a NormalisedRotation warning",
    ),
    (
        "mask-sources-of-crossed-sizes.gltf",
        |r| {
            r.as_ref().is_ok_and(|a| {
                a.images
                    .iter()
                    .all(|i| i.width as u64 * i.height as u64 <= 16384)
            })
        },
        "imports; the mask is 16384 x 1 (its largest source), not 16384 x 16384",
    ),
    (
        "normal-texture-transform-mistyped.gltf",
        |r| matches!(r, Err(ImportError::Validation { path, .. }) if path == "materials[0].normalTexture.extensions.KHR_texture_transform"),
        "Validation naming materials[0].normalTexture.extensions.KHR_texture_transform",
    ),
    (
        "percent-encoded-absolute-uri.gltf",
        |r| matches!(r, Err(ImportError::OutsideAssetRoot { uri, .. }) if uri == "/etc/passwd"),
        "OutsideAssetRoot naming the decoded path /etc/passwd",
    ),
    (
        "percent-encoded-parent-uri.gltf",
        |r| matches!(r, Err(ImportError::OutsideAssetRoot { uri, .. }) if uri == "../../secret.bin"),
        "OutsideAssetRoot naming the decoded path ../../secret.bin",
    ),
    (
        "position-accessor-mat4.gltf",
        |r| matches!(r, Err(ImportError::InvalidAccessor { accessor: 0, .. })),
        "InvalidAccessor naming accessor 0 and where it is read",
    ),
    (
        "truncated.glb",
        |r| matches!(r, Err(ImportError::InvalidGlb { message }) if message.contains("truncated")),
        "InvalidGlb saying truncated, with the sizes",
    ),
    (
        "world-transform-overflow.gltf",
        |r| matches!(r, Err(ImportError::WorldTransformOverflow { node: 1, .. })),
        "WorldTransformOverflow naming node 1",
    ),
];

#[test]
fn every_corpus_file_gets_what_its_class_gets() {
    let mut files: Vec<String> = std::fs::read_dir(folder())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let listed: Vec<&str> = EXPECTED.iter().map(|e| e.0).collect();
    assert_eq!(
        files, listed,
        "every corpus file has an expectation, and only those"
    );
    for (file, check, what) in EXPECTED {
        let r = gltf::load_file(folder().join(file));
        assert!(check(&r), "{file}: expected {what}, got {r:?}");
    }
}
