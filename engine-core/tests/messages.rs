//! Every import error a level designer can meet, produced from a real broken file through the
//! public API, with the whole message it prints: the wording is part of the interface. Each
//! message names what to look for in the file (the mesh, node, accessor or image by index and
//! name, the URI, the JSON path as written) and says what is wrong in plain words — no Rust
//! type names, no decoder jargon. (`GeometryBudget` needs over 1 GiB of declared geometry; its
//! message is checked in `gltf::accessor`'s unit tests with a small budget.)

mod common;

use common::{embedded, good, load_json};
use engine_core::image::HdrImage;
use engine_core::{gltf, ImportError};
use serde_json::{json, Value};

/// The good file with one edit, read from `dir` (so that relative URIs resolve there).
fn in_dir(
    dir: &std::path::Path,
    edit: impl FnOnce(&mut Value),
) -> Result<engine_core::SceneAsset, ImportError> {
    let (mut doc, bin) = good();
    bin.embed(&mut doc);
    edit(&mut doc);
    gltf::load_slice(&serde_json::to_vec(&doc).unwrap(), Some(dir), "level.gltf")
}

fn textured(image: Value) -> impl FnOnce(&mut Value) {
    move |d| {
        d["images"] = json!([image]);
        d["textures"] = json!([{"source": 0}]);
        d["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
        d["meshes"][0]["primitives"][0]["material"] = json!(0);
    }
}

/// Asserts that `result` failed with the variant `$pat` and exactly the message `want`.
macro_rules! says {
    ($result:expr, $pat:pat, $want:expr) => {{
        match $result {
            Err(e) => {
                assert!(matches!(e, $pat), "wrong variant: {e:?}");
                assert_eq!(e.to_string(), $want);
            }
            Ok(_) => panic!("expected an error, it imported"),
        }
    }};
}

#[test]
fn files_containers_and_json() {
    let dir = common::temp_dir("messages-files");
    let d = dir.display();
    says!(
        gltf::load_file(dir.join("level.gltf")),
        ImportError::FileNotFound { .. },
        format!("file not found: {d}/level.gltf")
    );
    says!(
        gltf::load_file(&dir),
        ImportError::Io { .. },
        format!("could not read {d}: it is a folder, not a glTF or GLB file")
    );
    says!(
        gltf::load_slice(b"{\n  \"asset\": {\"version\": 2.0,}\n}", None, "t.gltf"),
        ImportError::InvalidJson { .. },
        "the glTF JSON is invalid at line 2, column 26: invalid type: floating point `2.0`, expected a string"
    );
    let (mut doc, bin) = good();
    let glb = bin.glb(&mut doc);
    says!(
        gltf::load_slice(&glb[..glb.len() / 2], None, "t.glb"),
        ImportError::InvalidGlb { .. },
        format!(
            "the GLB container is malformed: the header declares a total length of {} bytes but the file has {} (truncated)",
            glb.len(),
            glb.len() / 2
        )
    );
    says!(
        gltf::load_slice(b"glTF\x02\x00\x00\x00\x0b\x00\x00\x00", None, "t.glb"),
        ImportError::InvalidGlb { .. },
        "the GLB container is malformed: the header declares a total length of 11 bytes, less than the header itself"
    );
    says!(
        embedded(|d| d["nodes"][0]["mesh"] = json!(3)),
        ImportError::Validation { .. },
        "invalid glTF at nodes[0].mesh: that index is out of range"
    );
    says!(
        embedded(|d| d["extensionsRequired"] = json!(["KHR_draco_mesh_compression"])),
        ImportError::UnsupportedRequiredExtension { .. },
        "the file requires the extension 'KHR_draco_mesh_compression', which this engine does not support (supported: KHR_lights_punctual, KHR_materials_emissive_strength, KHR_texture_transform, KHR_materials_unlit, KHR_materials_volume, MSFT_lod)"
    );
    says!(
        embedded(|d| {
            d["nodes"][0]["extras"] = json!({"lod": {"coverage": [0.5, 0.1]}});
        }),
        ImportError::Validation { .. },
        "invalid glTF at nodes[0].extras.lod.coverage: 2 thresholds for 0 children (each child is a level, in order)"
    );
    says!(
        embedded(|d| {
            d["nodes"][0]["extras"] = json!({"lod": {"coverage": [], "fade": 1}});
        }),
        ImportError::Validation { .. },
        "invalid glTF at nodes[0].extras.lod.fade: unknown field (coverage, bias, fade_seconds)"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn buffers_and_their_uris() {
    let dir = common::temp_dir("messages-buffers");
    let d = dir.display();
    says!(
        embedded(|d| d["buffers"][0]["uri"] = json!("http://example.com/x.bin")),
        ImportError::UnsupportedUri { .. },
        "buffer 0: URI 'http://example.com/x.bin' uses a scheme this engine does not load (only relative file paths and base64 data URIs)"
    );
    says!(
        in_dir(&dir, |d| d["buffers"][0]["uri"] = json!("../secret.bin")),
        ImportError::OutsideAssetRoot { .. },
        format!("buffer 0: the path '../secret.bin' leaves the asset root {d} (files are read only inside it)")
    );
    says!(
        in_dir(&dir, |d| d["buffers"][0]["uri"] = json!("geometry.bin")),
        ImportError::MissingExternalFile { .. },
        format!("buffer 0: the external file 'geometry.bin' was not found (looked for {d}/geometry.bin)")
    );
    says!(
        embedded(|d| {
            d["buffers"][0].as_object_mut().unwrap().remove("uri");
        }),
        ImportError::MissingBinChunk { .. },
        "buffer 0: the file refers to the GLB binary chunk, but there is none"
    );
    says!(
        embedded(|d| d["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,!!!!")),
        ImportError::InvalidDataUri { .. },
        "buffer 0: the data URI is not valid base64 (character '!' at position 0 is not base64)"
    );
    says!(
        embedded(|d| d["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,AAECA")),
        ImportError::InvalidDataUri { .. },
        "buffer 0: the data URI is not valid base64 (5 base64 characters cannot be a whole number of bytes)"
    );
    says!(
        embedded(|d| d["buffers"][0]["uri"] = json!("data:nocomma")),
        ImportError::InvalidDataUri { .. },
        "buffer 0: the data URI is not valid base64 (it has no ',' between header and data)"
    );
    says!(
        embedded(|d| d["buffers"][0]["byteLength"] = json!(100_000)),
        ImportError::BufferTooShort { .. },
        "buffer 0: declares 100000 bytes but only 140 are available"
    );
    says!(
        embedded(|d| d["bufferViews"][0]["byteOffset"] = json!(1_000_000)),
        ImportError::BufferViewOutOfRange { .. },
        "bufferView 0: bytes 1000000..1000048 lie outside buffer 0 of 140 bytes"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn accessors_and_primitives() {
    says!(
        embedded(|d| d["accessors"][0]["byteOffset"] = json!(40)),
        ImportError::AccessorOutOfRange { .. },
        "accessor 0: needs bytes up to 88 of its bufferView, which has only 48"
    );
    says!(
        embedded(|d| d["accessors"][0]["type"] = json!("MAT4")),
        ImportError::InvalidAccessor { .. },
        "accessor 0: is MAT4, but vertex attributes and indices are SCALAR or VEC2..VEC4 (read as POSITION of mesh 0 ('Quad') primitive 0)"
    );
    let (mut doc, mut bin) = good();
    bin.data[0..4].copy_from_slice(&f32::NAN.to_le_bytes());
    bin.embed(&mut doc);
    says!(
        load_json(&doc),
        ImportError::NonFiniteData { .. },
        "accessor 0: contains a NaN or infinite value (element 0)"
    );
    says!(
        embedded(|d| d["accessors"][1]["count"] = json!(3)),
        ImportError::InvalidPrimitive { .. },
        "mesh 0 ('Quad') primitive 0: attribute TEXCOORD_0 has 3 elements but POSITION has 4"
    );
    let (mut doc, mut bin) = good();
    let bad = bin.indices_u16(&[0, 1, 9]);
    doc["meshes"][0]["primitives"][0]["indices"] = json!(bad);
    bin.embed(&mut doc);
    says!(
        load_json(&doc),
        ImportError::IndexOutOfRange { .. },
        "mesh 0 ('Quad') primitive 0: index 9 at position 2 is out of range for 4 vertices"
    );
    // A warning names the primitive mode as the specification does.
    let asset = embedded(|d| d["meshes"][0]["primitives"][0]["mode"] = json!(0)).unwrap();
    assert_eq!(
        asset
            .warnings
            .iter()
            .map(|w| w.to_string())
            .collect::<Vec<_>>(),
        ["mesh 0 primitive 0: mode POINTS (0) is not drawn, primitive skipped"]
    );
}

#[test]
fn nodes_hierarchy_and_guids() {
    says!(
        embedded(|d| d["nodes"][0]["translation"] = json!([1e39, 0, 0])),
        ImportError::NonFiniteTransform { .. },
        "node 0 ('Crate'): its translation is not finite (a value is beyond the range of 32-bit floats, where the engine keeps transforms)"
    );
    says!(
        embedded(|d| d["nodes"][0]["scale"] = json!([1, -1e39, 1])),
        ImportError::NonFiniteTransform { .. },
        "node 0 ('Crate'): its scale is not finite (a value is beyond the range of 32-bit floats, where the engine keeps transforms)"
    );
    says!(
        embedded(|d| d["nodes"] = json!([
            {"name": "Big", "scale": [1e30, 1e30, 1e30], "children": [1]},
            {"name": "Crate", "mesh": 0, "scale": [1e30, 1e30, 1e30]}
        ])),
        ImportError::WorldTransformOverflow { .. },
        "node 1 ('Crate'): its world transform overflows (the product of its ancestors' transforms is not finite)"
    );
    says!(
        embedded(|d| d["nodes"] =
            json!([{"name": "A", "mesh": 0, "children": [1]}, {"name": "B", "children": [0]}])),
        ImportError::NodeCycle { .. },
        "node 0 ('A') is its own ancestor: the node hierarchy has a cycle"
    );
    says!(
        embedded(|d| d["nodes"] =
            json!([{"name": "Shelf", "children": [1, 1]}, {"name": "Crate", "mesh": 0}])),
        ImportError::DuplicateChild { .. },
        "node 0 lists node 1 ('Crate') twice in its children; each child may be listed once"
    );
    says!(
        embedded(|d| d["nodes"] = json!([
            {"name": "A", "children": [2]},
            {"name": "B", "children": [2]},
            {"name": "Crate", "mesh": 0}
        ])),
        ImportError::NodeHasTwoParents { .. },
        "node 2 ('Crate') has more than one parent (nodes 0 and 1); glTF requires a tree"
    );
    says!(
        embedded(|d| d["nodes"][0]["extras"] = json!({"guid": "not-a-guid"})),
        ImportError::InvalidGuid { .. },
        "node 0 ('Crate'): extras.guid 'not-a-guid' is not a GUID: expected 32 hexadecimal digits as 8-4-4-4-12, e.g. 67e55044-10b1-426f-9247-bb680e5fe0c8"
    );
    let guid = "67e55044-10b1-426f-9247-bb680e5fe0c8";
    says!(
        embedded(|d| {
            d["nodes"] = json!([
                {"name": "A", "mesh": 0, "extras": {"guid": guid}},
                {"name": "B", "extras": {"guid": guid}}
            ]);
            d["scenes"][0]["nodes"] = json!([0, 1]);
        }),
        ImportError::DuplicateGuid { .. },
        format!("nodes 0 and 1 both have the GUID {guid}; GUIDs must be unique in a file")
    );
    let deep = "[".repeat(200) + &"]".repeat(200);
    let text = format!(
        r#"{{"asset":{{"version":"2.0"}},"scenes":[{{"nodes":[0]}}],"nodes":[{{"name":"lift","extras":{{"gravity":{deep}}}}}]}}"#
    );
    says!(
        gltf::load_slice(text.as_bytes(), None, "deep.gltf"),
        ImportError::InvalidExtras { .. },
        "node 0 ('lift'): its extras cannot be read (they are nested deeper than the 128 levels the JSON reader allows)"
    );
}

#[test]
fn images() {
    says!(
        embedded(textured(
            json!({"uri": "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAAB"})
        )),
        ImportError::ImageDecode { .. },
        "image 0 ('data:image/png;base64,...'): could not decode: unexpected end of file"
    );
    says!(
        embedded(textured(json!({"uri": "textures/wall%20albedo.png"}))),
        ImportError::ImageSource { .. },
        "image 0 ('textures/wall%20albedo.png'): the texture file was not found (looked for textures/wall albedo.png)"
    );
    let dir = common::temp_dir("messages-exr");
    let d = dir.display();
    let img = HdrImage {
        width: 4,
        height: 3,
        pixels: vec![[1.0, 2.0, 3.0, 1.0]; 12],
    };
    img.save_exr(dir.join("sky.exr")).unwrap();
    let bytes = std::fs::read(dir.join("sky.exr")).unwrap();
    std::fs::write(dir.join("cut.exr"), &bytes[..bytes.len() - 20]).unwrap();
    says!(
        HdrImage::load_exr(dir.join("cut.exr")),
        ImportError::Exr { .. },
        format!("EXR image {d}/cut.exr: its pixels cannot be read: the file is damaged or truncated (decoder: invalid: reference to missing bytes)")
    );
    std::fs::write(dir.join("text.exr"), b"hello").unwrap();
    says!(
        HdrImage::load_exr(dir.join("text.exr")),
        ImportError::Exr { .. },
        format!("EXR image {d}/text.exr: not an OpenEXR file (no OpenEXR signature)")
    );
    std::fs::remove_dir_all(&dir).ok();
}
