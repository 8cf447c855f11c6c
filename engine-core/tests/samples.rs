//! The Khronos sample models, checked against numbers computed without the importer:
//! `tools/gltf_reference.py` (its own decoding and matrix maths) wrote
//! `tests/data/sample_expectations.json`; the rest are values read off the files by hand.

mod common;

use common::sample;
use engine_core::math::{Mat4, Quat, Vec3, Vec4};
use engine_core::scene::{AlphaMode, Camera, ColorSpace, Filter, TextureUse, Wrap};
use engine_core::summary::SceneSummary;
use engine_core::{gltf, Guid, ImportWarning};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-5 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn every_sample_matches_the_independent_reference() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/sample_expectations.json"
    ))
    .unwrap();
    let expected: serde_json::Value = serde_json::from_str(&text).unwrap();
    let models = expected.as_object().unwrap();
    assert_eq!(models.len(), 16, "every sample model has a reference");
    for (rel, want) in models {
        let asset = gltf::load_file(sample(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert_eq!(
            asset.default_scene.map(|s| s as u64),
            want["default_scene"].as_u64(),
            "{rel}"
        );
        let want_scenes = want["scenes"].as_array().unwrap();
        assert_eq!(asset.scenes.len(), want_scenes.len(), "{rel}: scene count");
        for (scene, w) in asset.scenes.iter().zip(want_scenes) {
            let got = serde_json::to_value(SceneSummary::of(&asset, scene)).unwrap();
            for key in [
                "nodes",
                "primitives",
                "vertices",
                "triangles",
                "materials",
                "textures",
                "cameras",
                "lights",
            ] {
                assert_eq!(got[key], w[key], "{rel}: {key}");
            }
            match (got["aabb"].as_array(), w["aabb"].as_array()) {
                (None, None) => {}
                (Some(g), Some(e)) => {
                    for (gv, ev) in g
                        .iter()
                        .flat_map(|c| c.as_array().unwrap())
                        .zip(e.iter().flat_map(|c| c.as_array().unwrap()))
                    {
                        assert!(
                            close(gv.as_f64().unwrap(), ev.as_f64().unwrap()),
                            "{rel}: aabb {g:?} vs {e:?}"
                        );
                    }
                }
                other => panic!("{rel}: aabb presence differs: {other:?}"),
            }
        }
    }
}

#[test]
fn nested_matrix_and_trs_world_transforms() {
    // BoxTextured: node 0 has the matrix that maps +Y to -Z... read by hand from the file:
    // columns (1,0,0), (0,0,-1), (0,1,0): a -90 degree rotation about X; node 1 is its child.
    let asset = gltf::load_file(sample("BoxTextured/BoxTextured.gltf")).unwrap();
    let scene = &asset.scenes[0];
    let child = scene.nodes.iter().find(|n| n.gltf_index == 1).unwrap();
    let parent = &scene.nodes[child.parent.unwrap()];
    assert_eq!(parent.gltf_index, 0);
    assert_eq!(parent.children.len(), 1);
    let p = child.world.transform_point3(Vec3::new(0.0, 1.0, 0.0));
    assert!((p - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6, "{p}");
    let expected_rot = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    assert!((parent.transform.rotation.dot(expected_rot).abs() - 1.0).abs() < 1e-6);

    // OrientationTest ArrowX1: TRS, rotation about X by 2*asin(0.3007) = -35 degrees.
    let asset = gltf::load_file(sample("OrientationTest/OrientationTest.gltf")).unwrap();
    let arrow = asset.scenes[0].find("ArrowX1").unwrap();
    let angle = 2.0 * 0.300_705_76f32.asin();
    let want = Mat4::from_translation(Vec3::new(5.0, 0.0, 0.0)) * Mat4::from_rotation_x(-angle);
    assert!(arrow.world.abs_diff_eq(want, 1e-5), "{:?}", arrow.world);
    assert!((angle.to_degrees() - 35.0).abs() < 0.01);

    // Duck: the mesh node under a 0.01 scale matrix root; the camera node's world matrix is
    // the product of the two matrices.
    let asset = gltf::load_file(sample("Duck/Duck.gltf")).unwrap();
    let scene = &asset.scenes[0];
    let cam = scene.nodes.iter().find(|n| n.camera.is_some()).unwrap();
    let t = cam.world.w_axis.truncate();
    assert!(
        (t - Vec3::new(4.001_13, 4.632_64, -4.310_78)).length() < 1e-5,
        "{t}"
    );
}

#[test]
fn camera_parameters() {
    let asset = gltf::load_file(sample("Cameras/Cameras.gltf")).unwrap();
    assert_eq!(asset.cameras.len(), 2);
    assert_eq!(
        asset.cameras[0],
        Camera::Perspective {
            yfov: 0.7,
            aspect_ratio: Some(1.0),
            znear: 0.01,
            zfar: Some(100.0)
        }
    );
    assert_eq!(
        asset.cameras[1],
        Camera::Orthographic {
            xmag: 1.0,
            ymag: 1.0,
            znear: 0.01,
            zfar: 100.0
        }
    );
    let scene = &asset.scenes[0];
    let ortho = scene.nodes.iter().find(|n| n.gltf_index == 2).unwrap();
    assert_eq!(ortho.camera, Some(1));
    assert_eq!(ortho.world.w_axis, Vec4::new(0.5, 0.5, 3.0, 1.0));
}

#[test]
fn sparse_accessor_substitutes_values() {
    // Values decoded by hand from the file's base64: elements 8, 10, 12 move to y = 2, 3, 4.
    let asset = gltf::load_file(sample("SimpleSparseAccessor/SimpleSparseAccessor.gltf")).unwrap();
    let p = &asset.meshes[0].primitives[0];
    // No normals in the file: flat normals unweld the vertices, so look the positions up
    // through the authored indices (the first triangle uses 0, 8, 7).
    let distinct: std::collections::BTreeSet<[u32; 3]> = p
        .positions
        .iter()
        .map(|v| v.to_array().map(f32::to_bits))
        .collect();
    for (x, y) in [
        (1.0f32, 2.0f32),
        (3.0, 3.0),
        (5.0, 4.0),
        (0.0, 1.0),
        (6.0, 0.0),
    ] {
        assert!(
            distinct.contains(&[x.to_bits(), y.to_bits(), 0f32.to_bits()]),
            "({x}, {y}) missing"
        );
    }
    // The dense values these replaced (y = 1 at x = 1, 3, 5) are gone.
    for x in [1.0f32, 3.0, 5.0] {
        assert!(!distinct.contains(&[x.to_bits(), 1f32.to_bits(), 0f32.to_bits()]));
    }
    assert!(asset
        .warnings
        .contains(&ImportWarning::GeneratedFlatNormals {
            mesh: 0,
            primitive: 0
        }));
    assert!(p.normals.iter().all(|n| *n == Vec3::Z || *n == -Vec3::Z));
}

#[test]
fn non_indexed_primitive_gets_sequential_indices() {
    let asset =
        gltf::load_file(sample("TriangleWithoutIndices/TriangleWithoutIndices.gltf")).unwrap();
    let p = &asset.meshes[0].primitives[0];
    assert_eq!(p.indices, vec![0, 1, 2]);
    assert_eq!(p.positions, vec![Vec3::ZERO, Vec3::X, Vec3::Y]);
    // Counter-clockwise seen from +Z: flat normal +Z.
    assert_eq!(p.normals, vec![Vec3::Z; 3]);
}

#[test]
fn textures_know_their_colour_space_and_sampler() {
    let asset = gltf::load_file(sample("BoxTextured/BoxTextured.gltf")).unwrap();
    let m = &asset.materials[0];
    assert_eq!(m.metallic, 0.0);
    assert_eq!(m.alpha_mode, AlphaMode::Opaque);
    let t = &asset.textures[m.base_texture.unwrap().texture];
    assert_eq!(t.color_space, ColorSpace::Srgb);
    assert_eq!(t.usage, TextureUse::BaseColor);
    // Sampler 9729 / 9986 / 10497: linear mag, nearest-mipmap-linear min, repeat.
    assert_eq!(t.sampler.mag_filter, Filter::Linear);
    assert_eq!(t.sampler.min_filter, Filter::Nearest);
    assert_eq!(t.sampler.mipmap_filter, Some(Filter::Linear));
    assert_eq!(t.sampler.wrap_u, Wrap::Repeat);
    let img = &asset.images[t.image];
    assert_eq!((img.width, img.height), (256, 256));
    assert_eq!(img.pixels.len(), 256 * 256 * 4);
    // No normal map and no metallicRoughness/occlusion/emissive: 1 texture, no tangents.
    assert!(m.mask_texture.is_none() && m.normal_texture.is_none());
    assert!(asset.meshes[0].primitives[0].tangents.is_none());
}

#[test]
fn duck_texture_decodes_to_the_declared_size() {
    let asset = gltf::load_file(sample("Duck/Duck.gltf")).unwrap();
    assert_eq!(asset.images.len(), 1);
    let img = &asset.images[0];
    // The Duck's DuckCM.png is 512 x 512 (PNG header of the embedded data URI).
    assert_eq!((img.width, img.height), (512, 512));
    assert!(asset.meshes[0].primitives[0].uv0.is_some());
}

#[test]
fn guids_are_derived_from_the_node_path_and_stable() {
    let a = gltf::load_file(sample("OrientationTest/OrientationTest.gltf")).unwrap();
    let b = gltf::load_file(sample("OrientationTest/OrientationTest.gltf")).unwrap();
    let arrow = a.scenes[0].find("ArrowX1").unwrap();
    assert_eq!(
        arrow.guid,
        Guid::derive(&["OrientationTest.gltf", "ArrowX1"])
    );
    assert_eq!(arrow.guid, b.scenes[0].find("ArrowX1").unwrap().guid);
    // Unnamed nested nodes: BoxTextured's root is "node", its child "node/node".
    let t = gltf::load_file(sample("BoxTextured/BoxTextured.gltf")).unwrap();
    let child = t.scenes[0]
        .nodes
        .iter()
        .find(|n| n.gltf_index == 1)
        .unwrap();
    assert_eq!(child.guid, Guid::derive(&["BoxTextured.gltf", "node/node"]));
    let all: std::collections::HashSet<Guid> = a.scenes[0].nodes.iter().map(|n| n.guid).collect();
    assert_eq!(all.len(), 13);
}

#[test]
fn skins_morphs_and_animations_import_with_warnings() {
    for (rel, what) in [
        ("SimpleSkin/SimpleSkin.gltf", "skins"),
        ("RiggedSimple/RiggedSimple.gltf", "skins"),
        ("SimpleMorph/SimpleMorph.gltf", "morph targets"),
        ("BoxAnimated/BoxAnimated.gltf", "animations"),
    ] {
        let asset = gltf::load_file(sample(rel)).unwrap();
        assert!(
            asset
                .warnings
                .iter()
                .any(|w| matches!(w, ImportWarning::Ignored { what: w, .. } if w == what)),
            "{rel}: {:?}",
            asset.warnings
        );
    }
}

#[test]
fn invalid_box_is_read_correctly() {
    // Two accessors share a bufferView without byteStride: tightly packed, so they read as
    // NORMAL then POSITION (values decoded by hand: first normal (0,0,1), first position
    // (-0.5,-0.5,0.5)).
    let asset = gltf::load_file(common::assets().join("gltf-invalid/Box/Box.gltf")).unwrap();
    let p = &asset.meshes[0].primitives[0];
    assert_eq!(p.normals[0], Vec3::Z);
    assert_eq!(p.positions[0], Vec3::new(-0.5, -0.5, 0.5));
    assert_eq!(p.positions.len(), 24);
    assert_eq!(p.triangle_count(), 12);
}
