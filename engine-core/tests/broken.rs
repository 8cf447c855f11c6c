//! Broken files: each gives its own error variant, never a panic, and never allocates from a
//! declared count before the bytes are known to exist. Ends with a deterministic mutation
//! loop over the samples that checks the invariants of whatever imports.

mod common;

use common::{embedded, good, load_json, quad, sample, Bin};
use engine_core::{gltf, ImportError};
use serde_json::{json, Value};

macro_rules! expect {
    ($result:expr, $pat:pat) => {{
        let r = $result;
        match &r {
            Err(e) => {
                assert!(matches!(e, $pat), "wrong variant: {e:?}");
                // Every message is a sentence a person can read.
                assert!(e.to_string().len() > 10);
            }
            Ok(_) => panic!("expected an error, import succeeded"),
        }
    }};
}

#[test]
fn the_good_file_imports() {
    assert!(embedded(|_| {}).is_ok());
}

#[test]
fn missing_file_and_invalid_json() {
    expect!(
        gltf::load_file("/definitely/not/here.gltf"),
        ImportError::FileNotFound { .. }
    );
    expect!(
        gltf::load_slice(b"{\"asset\": {\"version\": \"2.0\"", None, "t"),
        ImportError::InvalidJson { .. }
    );
    expect!(
        gltf::load_slice(b"", None, "t"),
        ImportError::InvalidJson { .. }
    );
    expect!(
        gltf::load_slice(b"\x00\x01\x02garbage", None, "t"),
        ImportError::InvalidJson { .. }
    );
    match gltf::load_slice(b"{\n  \"asset\": {\"version\": 2.0,}\n}", None, "t") {
        Err(ImportError::InvalidJson { line, .. }) => assert_eq!(line, 2),
        other => panic!("{other:?}"),
    }
}

#[test]
fn truncated_files() {
    let text = std::fs::read(sample("Duck/Duck.gltf")).unwrap();
    for cut in [1, 10, text.len() / 3, text.len() / 2, text.len() - 2] {
        expect!(
            gltf::load_slice(&text[..cut], None, "t"),
            ImportError::InvalidJson { .. }
        );
    }
    let (mut doc, bin) = good();
    let glb = bin.glb(&mut doc);
    for cut in [4, 12, 20, glb.len() / 2, glb.len() - 4] {
        let r = gltf::load_slice(&glb[..cut], None, "t");
        assert!(
            matches!(r, Err(ImportError::InvalidGlb { .. })),
            "cut {cut}: {r:?}"
        );
    }
}

#[test]
fn glb_headers_found_by_the_fuzzer() {
    // The fuzzer's crash input (a GLB header declaring a length below 12), and friends.
    let crash = b"glTF\x20\x04\x00\x00\x00\x00\x00\x00\x00\x20\x5b\xa8\x00";
    expect!(
        gltf::load_slice(crash, None, "t"),
        ImportError::InvalidGlb { .. }
    );
    expect!(
        gltf::load_slice(b"glTF", None, "t"),
        ImportError::InvalidGlb { .. }
    );
    expect!(
        gltf::load_slice(b"glTF\x02\x00\x00\x00\x0b\x00\x00\x00", None, "t"),
        ImportError::InvalidGlb { .. }
    );
    expect!(
        gltf::load_slice(b"glTF\x02\x00\x00\x00\xff\xff\xff\xff", None, "t"),
        ImportError::InvalidGlb { .. }
    );
    expect!(
        gltf::load_slice(b"glTF\x01\x00\x00\x00\x0c\x00\x00\x00", None, "t"),
        ImportError::InvalidGlb { .. }
    );
}

#[test]
fn buffer_problems() {
    expect!(
        embedded(|d| d["buffers"][0]["byteLength"] = json!(100_000)),
        ImportError::BufferTooShort {
            buffer: 0,
            declared: 100_000,
            ..
        }
    );
    expect!(
        embedded(|d| d["buffers"][0]["uri"] = json!("http://example.com/x.bin")),
        ImportError::UnsupportedUri { buffer: 0, .. }
    );
    expect!(
        embedded(|d| d["buffers"][0]["uri"] = json!("/abs/x.bin")),
        ImportError::UnsupportedUri { .. }
    );
    expect!(
        embedded(|d| d["buffers"][0]["uri"] = json!("missing.bin")),
        ImportError::MissingExternalFile { buffer: 0, .. }
    );
    expect!(
        embedded(|d| d["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,!!!!")),
        ImportError::InvalidDataUri { .. }
    );
    expect!(
        embedded(|d| d["bufferViews"][0]["byteOffset"] = json!(1_000_000)),
        ImportError::BufferViewOutOfRange { view: 0, .. }
    );
    expect!(
        embedded(|d| d["bufferViews"][0]["byteLength"] = json!(u64::MAX / 2)),
        ImportError::BufferViewOutOfRange { .. }
    );
}

#[test]
fn accessor_problems_and_absurd_counts() {
    // More elements than the view holds (a "wrong count"), up to absurd values.
    for count in [5u64, 1_000_000, 1 << 40, u32::MAX as u64 * 7] {
        expect!(
            embedded(|d| d["accessors"][0]["count"] = json!(count)),
            ImportError::InvalidPrimitive { .. } | ImportError::AccessorOutOfRange { .. }
        );
    }
    // Same count on every attribute, all absurd: the range check refuses before allocating.
    expect!(
        embedded(|d| {
            for a in [0, 1, 3] {
                d["accessors"][a]["count"] = json!(1u64 << 40);
            }
        }),
        ImportError::AccessorOutOfRange { .. }
    );
    // No bufferView (zeros patched by sparse values) with a huge count.
    expect!(
        embedded(|d| {
            for a in [0, 1, 3] {
                d["accessors"][a]
                    .as_object_mut()
                    .unwrap()
                    .remove("bufferView");
                d["accessors"][a]["count"] = json!(1u64 << 40);
                d["accessors"][a]["sparse"] = json!({"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}});
            }
            d["meshes"][0]["primitives"][0]
                .as_object_mut()
                .unwrap()
                .remove("indices");
        }),
        ImportError::InvalidAccessor { .. }
    );
    expect!(
        embedded(|d| d["accessors"][0]["byteOffset"] = json!(40)),
        ImportError::AccessorOutOfRange { accessor: 0, .. }
    );
    expect!(
        embedded(|d| d["bufferViews"][0]["byteStride"] = json!(4)),
        ImportError::Validation { .. } | ImportError::InvalidAccessor { .. }
    );
    // A type error names the mesh, primitive and attribute that read the accessor.
    match embedded(|d| d["accessors"][0]["type"] = json!("VEC2")) {
        Err(e @ ImportError::InvalidAccessor { accessor: 0, .. }) => {
            let m = e.to_string();
            assert!(
                m.starts_with("accessor 0: has 2 components, expected one of [3]")
                    && m.ends_with("(read as POSITION of mesh 0 ('Quad') primitive 0)"),
                "{m}"
            )
        }
        other => panic!("{other:?}"),
    }
    expect!(
        embedded(|d| d["accessors"][0]["type"] = json!("MAT4")),
        ImportError::InvalidAccessor { accessor: 0, .. }
    );
    expect!(
        embedded(|d| d["accessors"][0]["componentType"] = json!(1234)),
        ImportError::Validation { .. }
    );
    expect!(
        embedded(|d| d["accessors"][2]["componentType"] = json!(5126)),
        ImportError::InvalidAccessor { accessor: 2, .. }
    );
    // Sparse indices read from the index bufferView (u16 0 1 2 0 2 3): a count larger than
    // the accessor's, indices that do not increase (0 1 2 0), and an index out of range
    // (the bytes 00 00 01 00 read as u32 = 65536).
    let sparse = |count: u64, component: u32| {
        move |d: &mut Value| {
            let view = d["accessors"][2]["bufferView"].clone();
            d["accessors"][0]["sparse"] = json!({"count": count, "indices": {"bufferView": view, "componentType": component}, "values": {"bufferView": 0}});
        }
    };
    assert!(
        embedded(sparse(3, 5123)).is_ok(),
        "0 1 2 is a valid sparse index list"
    );
    // Sparse values that differ from the base data replace exactly the indexed elements (the
    // case above replaces positions with themselves, which a reader ignoring sparse passes).
    {
        let mut bin = Bin::default();
        let prim = quad(&mut bin, true);
        let values = bin.view(
            &[[9.0f32, 8.0, 7.0], [6.0, 5.0, 4.0]]
                .iter()
                .flatten()
                .flat_map(|f| f.to_le_bytes())
                .collect::<Vec<u8>>(),
        );
        let indices = bin.view(
            &[1u16, 3]
                .iter()
                .flat_map(|i| i.to_le_bytes())
                .collect::<Vec<u8>>(),
        );
        let mut doc = json!({
            "asset": {"version": "2.0"},
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [prim]}],
        });
        bin.embed(&mut doc);
        doc["accessors"][0]["sparse"] = json!({"count": 2, "indices": {"bufferView": indices, "componentType": 5123}, "values": {"bufferView": values}});
        // The bounds must cover the new values for the file to be valid.
        doc["accessors"][0]["max"] = json!([9.0, 8.0, 7.0]);
        let asset = load_json(&doc).unwrap();
        let p = &asset.meshes[0].primitives[0].positions;
        use engine_core::math::Vec3;
        assert_eq!(
            *p,
            vec![
                Vec3::ZERO,
                Vec3::new(9.0, 8.0, 7.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(6.0, 5.0, 4.0)
            ]
        );
    }
    expect!(
        embedded(sparse(100, 5123)),
        ImportError::InvalidAccessor { .. }
    );
    expect!(
        embedded(sparse(4, 5123)),
        ImportError::InvalidAccessor { .. }
    );
    match embedded(sparse(1, 5125)) {
        Err(ImportError::InvalidAccessor { reason, .. }) => {
            assert!(reason.contains("65536"), "{reason}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn non_finite_data() {
    let mut bin = Bin::default();
    let prim = quad(&mut bin, true);
    // Overwrite the first position with NaN.
    bin.data[0..4].copy_from_slice(&f32::NAN.to_le_bytes());
    let mut doc = json!({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}], "meshes": [{"primitives": [prim]}]});
    bin.embed(&mut doc);
    expect!(
        load_json(&doc),
        ImportError::NonFiniteData {
            accessor: 0,
            element: 0
        }
    );
    // A transform component that overflows f32 (JSON cannot spell NaN) is refused.
    expect!(
        embedded(|d| d["nodes"][0]["translation"] = json!([1e39, 0, 0])),
        ImportError::NonFiniteTransform { node: 0, .. } | ImportError::InvalidJson { .. }
    );
    expect!(
        embedded(|d| d["nodes"][0]["matrix"] =
            json!([1e39, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1])),
        ImportError::NonFiniteTransform { .. } | ImportError::InvalidJson { .. }
    );
}

#[test]
fn primitive_problems() {
    expect!(
        embedded(|d| d["meshes"][0]["primitives"][0]["attributes"]
            .as_object_mut()
            .unwrap()
            .remove("POSITION")
            .map(|_| ())
            .unwrap()),
        ImportError::Validation { .. } | ImportError::InvalidPrimitive { .. }
    );
    // Attribute counts that disagree.
    expect!(
        embedded(|d| d["accessors"][1]["count"] = json!(3)),
        ImportError::InvalidPrimitive { .. }
    );
    // An index past the vertex count: write 9 into the index buffer.
    let (mut doc, mut bin) = good();
    let view = doc["meshes"][0]["primitives"][0]["indices"]
        .as_u64()
        .unwrap() as usize;
    let off = bin.views[view]["byteOffset"].as_u64().unwrap() as usize;
    bin.data[off + 4..off + 6].copy_from_slice(&9u16.to_le_bytes());
    bin.embed(&mut doc);
    match load_json(&doc) {
        Err(ImportError::IndexOutOfRange {
            index: 9,
            position: 2,
            vertex_count: 4,
            name,
            ..
        }) => assert_eq!(name, "Quad"),
        other => panic!("{other:?}"),
    }
    expect!(
        embedded(|d| d["meshes"][0]["primitives"][0]["mode"] = json!(9)),
        ImportError::Validation { .. }
    );
}

#[test]
fn graph_problems() {
    expect!(
        embedded(|d| d["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}])),
        ImportError::NodeCycle { .. } | ImportError::Validation { .. }
    );
    expect!(
        embedded(|d| d["nodes"] = json!([{"mesh": 0, "children": [0]}])),
        ImportError::NodeCycle { node: 0, .. } | ImportError::Validation { .. }
    );
    // A cycle below a proper root: 0 -> 1 -> 2 -> 1.
    expect!(
        embedded(|d| d["nodes"] = json!([{"children": [1]}, {"children": [2]}, {"children": [1]}])),
        ImportError::NodeHasTwoParents { node: 1, .. } | ImportError::Validation { .. }
    );
    // A cycle not reachable from any root: 1 -> 2 -> 1.
    expect!(
        embedded(|d| d["nodes"] = json!([{"mesh": 0}, {"children": [2]}, {"children": [1]}])),
        ImportError::NodeCycle { .. } | ImportError::Validation { .. }
    );
    expect!(
        embedded(|d| d["nodes"] = json!([{"children": [2]}, {"children": [2]}, {"mesh": 0}])),
        ImportError::NodeHasTwoParents {
            node: 2,
            first: 0,
            second: 1,
            ..
        } | ImportError::Validation { .. }
    );
    // A child listed twice by the same parent says so (it read "nodes 0 and 0").
    match embedded(|d| d["nodes"] = json!([{"children": [1, 1]}, {"name": "b", "mesh": 0}])) {
        Err(
            e @ ImportError::DuplicateChild {
                node: 1, parent: 0, ..
            },
        ) => assert_eq!(
            e.to_string(),
            "node 0 lists node 1 ('b') twice in its children; each child may be listed once"
        ),
        other => panic!("{other:?}"),
    }
    expect!(
        embedded(|d| d["nodes"][0]["children"] = json!([7])),
        ImportError::Validation { .. }
    );
    expect!(
        embedded(|d| d["nodes"][0]["mesh"] = json!(3)),
        ImportError::Validation { .. }
    );
    expect!(
        embedded(|d| d["scenes"][0]["nodes"] = json!([0, 1])),
        ImportError::Validation { .. }
    );
    expect!(
        embedded(|d| {
            d["nodes"] = json!([{"children": [1]}, {"mesh": 0}]);
            d["scenes"][0]["nodes"] = json!([1]);
        }),
        ImportError::Validation { .. }
    );
}

#[test]
fn extension_and_image_problems() {
    match embedded(|d| d["extensionsRequired"] = json!(["KHR_draco_mesh_compression"])) {
        Err(ImportError::UnsupportedRequiredExtension { name, supported }) => {
            assert_eq!(name, "KHR_draco_mesh_compression");
            assert!(supported.contains("KHR_lights_punctual"));
        }
        other => panic!("{other:?}"),
    }
    // Required and supported: fine.
    assert!(embedded(|d| {
        d["extensionsRequired"] = json!(["KHR_texture_transform"]);
        d["extensionsUsed"] = json!(["KHR_texture_transform"]);
    })
    .is_ok());
    let with_image = |img: Value| {
        embedded(move |d| {
            d["images"] = json!([img]);
            d["textures"] = json!([{"source": 0}]);
            d["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
            d["meshes"][0]["primitives"][0]["material"] = json!(0);
        })
    };
    match with_image(json!({"uri": "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAAB"})) {
        Err(e @ ImportError::ImageDecode { image: 0, .. }) => {
            assert!(e.to_string().contains("data:image/png;base64"))
        }
        other => panic!("{other:?}"),
    }
    match with_image(json!({"uri": "textures/wall%20albedo.png"})) {
        Err(e @ ImportError::ImageSource { image: 0, .. }) => {
            assert!(e.to_string().contains("wall%20albedo.png"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    expect!(
        with_image(json!({"uri": "https://example.com/a.png"})),
        ImportError::ImageSource { .. }
    );
    expect!(
        with_image(json!({"name": "nothing"})),
        ImportError::ImageSource { .. } | ImportError::Validation { .. }
    );
    expect!(
        with_image(json!({"bufferView": 0, "mimeType": "image/png"})),
        ImportError::ImageDecode { .. }
    );
    expect!(
        with_image(json!({"uri": "data:image/png;base64,R0lGODlhAQABAAAAACw="})),
        ImportError::ImageDecode { .. }
    );
}

#[test]
fn camera_problems() {
    for cam in [
        json!({"type": "perspective", "perspective": {"yfov": 0.0, "znear": 0.1}}),
        json!({"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.0}}),
        json!({"type": "perspective", "perspective": {"yfov": 1.0, "znear": 1.0, "zfar": 0.5}}),
        json!({"type": "orthographic", "orthographic": {"xmag": 0.0, "ymag": 1.0, "znear": 0.0, "zfar": 1.0}}),
        json!({"type": "orthographic", "perspective": {"yfov": 1.0, "znear": 1.0}}),
    ] {
        let r = embedded(|d| {
            d["cameras"] = json!([cam.clone()]);
            d["nodes"][0]["camera"] = json!(0);
        });
        assert!(
            matches!(r, Err(ImportError::Validation { .. })),
            "{cam}: {r:?}"
        );
    }
}

/// Imported data must satisfy the scene model's invariants.
fn check_invariants(asset: &engine_core::SceneAsset) {
    for mesh in &asset.meshes {
        for p in &mesh.primitives {
            let n = p.positions.len();
            assert_eq!(p.normals.len(), n);
            assert_eq!(p.indices.len() % 3, 0);
            assert!(p.indices.iter().all(|&i| (i as usize) < n));
            assert!(p.positions.iter().all(|v| v.is_finite()));
            for len in [
                p.uv0.as_ref().map(Vec::len),
                p.uv1.as_ref().map(Vec::len),
                p.colors.as_ref().map(Vec::len),
                p.tangents.as_ref().map(Vec::len),
            ]
            .into_iter()
            .flatten()
            {
                assert_eq!(len, n);
            }
        }
    }
    for scene in &asset.scenes {
        for (i, node) in scene.nodes.iter().enumerate() {
            assert!(node.world.is_finite());
            if let Some(p) = node.parent {
                assert!(p < i, "parents come first");
            }
        }
    }
    for t in &asset.textures {
        let img = &asset.images[t.image];
        assert_eq!(img.pixels.len(), (img.width * img.height * 4) as usize);
    }
}

#[test]
fn mutated_samples_never_panic_and_what_imports_is_consistent() {
    // A deterministic xorshift drives byte flips, digit edits, truncations and splices.
    let mut state = 0x9e3779b97f4a7c15u64;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let files = [
        "Triangle/Triangle.gltf",
        "SimpleSparseAccessor/SimpleSparseAccessor.gltf",
        "Cameras/Cameras.gltf",
        "BoxTextured/BoxTextured.gltf",
        "OrientationTest/OrientationTest.gltf",
    ];
    let originals: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(sample(f)).unwrap())
        .collect();
    let (mut doc, bin) = good();
    let glb = bin.glb(&mut doc);
    let mut corpus = originals;
    corpus.push(glb);
    let (mut ok, mut err) = (0, 0);
    for round in 0..1500 {
        let mut bytes = corpus[round % corpus.len()].clone();
        let edits = 1 + (rand() % 4) as usize;
        for _ in 0..edits {
            let len = bytes.len().max(1);
            let at = (rand() as usize) % len;
            match rand() % 5 {
                0 => {
                    let i = at.min(bytes.len() - 1);
                    bytes[i] ^= 1 << (rand() % 8);
                }
                1 => {
                    // Replace a digit with another: counts, offsets and indices change.
                    if let Some(p) = bytes[at..].iter().position(|b| b.is_ascii_digit()) {
                        bytes[at + p] = b'0' + (rand() % 10) as u8;
                    }
                }
                2 => bytes.truncate(at),
                3 => {
                    let digits = ["9", "99999999", "4294967295", "-1", "0", "1e30"];
                    if let Some(p) = bytes[at..].iter().position(|b| b.is_ascii_digit()) {
                        let d = digits[(rand() % digits.len() as u64) as usize].as_bytes();
                        bytes.splice(at + p..at + p + 1, d.iter().copied());
                    }
                }
                _ => {
                    let b = (rand() % 256) as u8;
                    bytes.insert(at.min(bytes.len()), b);
                }
            }
            if bytes.is_empty() {
                break;
            }
        }
        match gltf::load_slice(&bytes, None, "mutant.gltf") {
            Ok(asset) => {
                check_invariants(&asset);
                ok += 1;
            }
            Err(e) => {
                assert!(!e.to_string().is_empty());
                err += 1;
            }
        }
    }
    // Both outcomes occur: the mutations are neither all fatal nor all harmless.
    assert!(ok > 50 && err > 50, "ok {ok}, err {err}");
}

/// Output that used to pass silently wrong: duplicate scene roots, world transforms that
/// overflow although every local one is finite, a camera whose znear is infinite, and a
/// rotation with huge components (it must normalise to the same rotation, not identity).
#[test]
fn silently_wrong_transforms_and_cameras_are_errors_or_right() {
    let base = |nodes: Value, roots: Value| json!({"asset": {"version": "2.0"}, "scenes": [{"nodes": roots}], "nodes": nodes});
    let e = load_json(&base(json!([{"name": "a"}]), json!([0, 0]))).unwrap_err();
    assert!(e.to_string().contains("node 0 is listed twice"), "{e}");
    // 1e20 × 1e20 is finite in each node, infinite in the child's world matrix.
    let e = load_json(&base(
        json!([{"name": "big", "scale": [1e20, 1e20, 1e20], "children": [1]}, {"name": "bigger", "scale": [1e20, 1e20, 1e20]}]),
        json!([0]),
    ))
    .unwrap_err();
    assert!(
        matches!(&e, ImportError::WorldTransformOverflow { node: 1, name } if name == "bigger"),
        "{e:?}"
    );
    let cam = |znear: Value| {
        let mut d = base(json!([{"camera": 0}]), json!([0]));
        d["cameras"] =
            json!([{"type": "perspective", "perspective": {"yfov": 0.8, "znear": znear}}]);
        load_json(&d)
    };
    assert!(cam(json!(0.1)).is_ok());
    // JSON cannot write infinity; 1e39 parses to f32 infinity.
    assert!(matches!(
        cam(json!(1e39)),
        Err(ImportError::Validation { .. })
    ));
    // A quarter turn about Y written with huge components: the same quarter turn.
    let s = 3e30f64;
    let a = load_json(&base(json!([{"rotation": [0.0, s, 0.0, s]}]), json!([0]))).unwrap();
    let q = a.scenes[0].nodes[0].transform.rotation;
    let want = engine_core::math::Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    assert!(
        (q.dot(want).abs() - 1.0).abs() < 1e-6 && (q - want).length() < 1e-6,
        "{q:?}"
    );
    assert!(a
        .warnings
        .iter()
        .any(|w| matches!(w, engine_core::ImportWarning::NormalisedRotation { .. })));
}

/// Values that used to pass silently: material factors out of their schema range or not
/// finite, and node extras nested deeper than the JSON reader allows (they were dropped, a
/// gravity source with them). Each is an error naming the object and the field as written.
#[test]
fn material_factors_and_unreadable_extras_are_errors_naming_the_field() {
    let with_material = |m: Value| {
        let (mut doc, bin) = good();
        bin.embed(&mut doc);
        doc["materials"] = json!([m]);
        doc["meshes"][0]["primitives"][0]["material"] = json!(0);
        load_json(&doc)
    };
    assert!(
        with_material(json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0, 1]}})).is_ok()
    );
    for (m, field) in [
        (
            json!({"pbrMetallicRoughness": {"baseColorFactor": [1.5, 0, 0, 1]}}),
            "materials[0].pbrMetallicRoughness.baseColorFactor",
        ),
        (
            json!({"pbrMetallicRoughness": {"baseColorFactor": [1e39, 0, 0, 1]}}),
            "materials[0].pbrMetallicRoughness.baseColorFactor",
        ),
        (
            json!({"pbrMetallicRoughness": {"metallicFactor": -0.1}}),
            "materials[0].pbrMetallicRoughness.metallicFactor",
        ),
        (
            json!({"pbrMetallicRoughness": {"roughnessFactor": 2}}),
            "materials[0].pbrMetallicRoughness.roughnessFactor",
        ),
        (
            json!({"emissiveFactor": [1, 1, 1], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 1e39}}}),
            "materials[0].emissiveFactor",
        ),
        (
            json!({"extensions": {"KHR_materials_volume": {"thicknessFactor": -0.5}}}),
            "materials[0].extensions.KHR_materials_volume.thicknessFactor",
        ),
        (
            json!({"extensions": {"KHR_materials_volume": {"thicknessFactor": 1e39}}}),
            "materials[0].extensions.KHR_materials_volume.thicknessFactor",
        ),
        (
            json!({"extensions": {"KHR_materials_volume": {"attenuationDistance": 0}}}),
            "materials[0].extensions.KHR_materials_volume.attenuationDistance",
        ),
        (
            json!({"extensions": {"KHR_materials_volume": {"attenuationColor": [1.5, 0, 0]}}}),
            "materials[0].extensions.KHR_materials_volume.attenuationColor",
        ),
    ] {
        match with_material(m.clone()) {
            Err(ImportError::Validation { path, .. }) => assert_eq!(path, field, "{m}"),
            other => panic!("{m}: {other:?}"),
        }
    }
    // Extras 200 levels deep: an error naming the node, not a silent loss.
    let deep = "[".repeat(200) + &"]".repeat(200);
    let text = format!(
        r#"{{"asset":{{"version":"2.0"}},"scenes":[{{"nodes":[0]}}],"nodes":[{{"name":"lift","extras":{{"gravity":{deep}}}}}]}}"#
    );
    match gltf::load_slice(text.as_bytes(), None, "deep.gltf") {
        Err(e @ ImportError::InvalidExtras { .. }) => {
            assert!(
                e.to_string()
                    .starts_with("node 0 ('lift'): its extras cannot be read"),
                "{e}"
            )
        }
        other => panic!("{other:?}"),
    }
}

/// KHR_texture_transform is one schema on every texture: on normal and occlusion textures
/// (which the glTF crate keeps as raw JSON) a wrongly typed field is an error naming the
/// field, as it is on base colour (it was silently defaulted), and every slot's transform must
/// be finite.
#[test]
fn texture_transforms_are_checked_on_every_texture() {
    use base64::Engine as _;
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(1, 1, image::Rgba([128, 128, 255, 255]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let uri = format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&png)
    );
    let with_material = |m: Value| {
        let (mut doc, bin) = good();
        bin.embed(&mut doc);
        doc["images"] = json!([{"uri": uri}]);
        doc["textures"] = json!([{"source": 0}]);
        doc["materials"] = json!([m]);
        doc["meshes"][0]["primitives"][0]["material"] = json!(0);
        doc["extensionsUsed"] = json!(["KHR_texture_transform"]);
        load_json(&doc)
    };
    let tt = |t: Value| json!({"index": 0, "extensions": {"KHR_texture_transform": t}});
    // A valid transform on a normal texture is read, texCoord override included.
    let ok = with_material(json!({"normalTexture":
        tt(json!({"offset": [0.25, 0.5], "rotation": 0.5, "scale": [2, 3], "texCoord": 1}))}))
    .unwrap();
    let n = ok.materials[0].normal_texture.unwrap();
    assert_eq!(n.tex_coord, 1);
    assert_eq!(n.transform.offset.to_array(), [0.25, 0.5]);
    assert_eq!(n.transform.rotation, 0.5);
    assert_eq!(n.transform.scale.to_array(), [2.0, 3.0]);
    for (slot, t, field) in [
        ("normalTexture", json!({"offset": "half"}), "normalTexture"),
        ("normalTexture", json!({"scale": [1]}), "normalTexture"),
        (
            "occlusionTexture",
            json!({"rotation": [1, 2]}),
            "occlusionTexture",
        ),
        (
            "occlusionTexture",
            json!({"texCoord": -1}),
            "occlusionTexture",
        ),
        (
            "occlusionTexture",
            json!({"offset": [1e39, 0]}),
            "occlusionTexture",
        ),
        (
            "emissiveTexture",
            json!({"scale": [1e39, 1]}),
            "emissiveTexture",
        ),
    ] {
        let m = match slot {
            "emissiveTexture" => json!({"emissiveFactor": [1, 1, 1], slot: tt(t.clone())}),
            _ => json!({slot: tt(t.clone())}),
        };
        match with_material(m) {
            Err(ImportError::Validation { path, problem }) => {
                assert_eq!(
                    path,
                    format!("materials[0].{field}.extensions.KHR_texture_transform"),
                    "{t}"
                );
                assert!(!problem.is_empty());
            }
            other => panic!("{slot} {t}: {other:?}"),
        }
    }
    // The same typo on base colour is refused too (by the glTF crate's schema).
    assert!(with_material(
        json!({"pbrMetallicRoughness": {"baseColorTexture": tt(json!({"offset": "half"}))}})
    )
    .is_err());
}

/// Validator paths are written as the file writes them: the extension's name, not the glTF
/// crate's field (`extensions.khrLightsPunctual` before).
#[test]
fn validation_paths_name_extensions_as_written() {
    match embedded(|d| {
        d["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        d["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "spot"}]}});
    }) {
        Err(ImportError::Validation { path, .. }) => {
            assert_eq!(path, "extensions.KHR_lights_punctual.lights[0].spot")
        }
        other => panic!("{other:?}"),
    }
}
