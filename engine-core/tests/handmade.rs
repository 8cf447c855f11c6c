//! Handcrafted files for what the samples do not cover: lights, GLB, external files, the
//! material extensions, the MOES mask, GUIDs from extras, tangents. Expected values are
//! written by hand from the glTF specification.

mod common;

use common::{load_json, png_uri, quad, temp_dir, Bin};
use engine_core::math::{Vec2, Vec3, Vec4};
use engine_core::scene::{AlphaMode, ColorSpace, LightKind, TextureUse};
use engine_core::{gltf, Guid, ImportError, ImportWarning};
use serde_json::json;

fn base_doc(bin: &mut Bin) -> serde_json::Value {
    let prim = quad(bin, true);
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [prim]}],
    })
}

#[test]
fn punctual_lights_with_their_parameters() {
    let mut bin = Bin::default();
    let mut doc = base_doc(&mut bin);
    doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "directional", "color": [1.0, 0.9, 0.8], "intensity": 3.0},
        {"type": "point", "intensity": 20.0, "range": 5.0, "name": "lamp"},
        {"type": "spot", "intensity": 100.0, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}},
        {"type": "spot", "spot": {}}
    ]}});
    doc["nodes"] = json!([
        {"children": [1, 2, 3, 4]},
        {"extensions": {"KHR_lights_punctual": {"light": 0}}, "rotation": [-std::f32::consts::FRAC_1_SQRT_2, 0.0, 0.0, std::f32::consts::FRAC_1_SQRT_2]},
        {"extensions": {"KHR_lights_punctual": {"light": 1}}, "translation": [0.0, 2.0, 0.0]},
        {"extensions": {"KHR_lights_punctual": {"light": 2}}},
        {"extensions": {"KHR_lights_punctual": {"light": 3}}, "mesh": 0}
    ]);
    bin.embed(&mut doc);
    let asset = load_json(&doc).unwrap();
    assert_eq!(asset.lights.len(), 4);
    assert_eq!(asset.lights[0].kind, LightKind::Directional);
    assert_eq!(asset.lights[0].color, [1.0, 0.9, 0.8]);
    assert_eq!(asset.lights[0].intensity, 3.0);
    assert_eq!(asset.lights[0].range, None);
    assert_eq!(asset.lights[1].kind, LightKind::Point);
    assert_eq!(asset.lights[1].range, Some(5.0));
    assert_eq!(asset.lights[1].name.as_deref(), Some("lamp"));
    assert_eq!(
        asset.lights[2].kind,
        LightKind::Spot {
            inner_cone_angle: 0.2,
            outer_cone_angle: 0.5
        }
    );
    // Spec defaults: intensity 1, white, inner 0, outer pi/4.
    assert_eq!(
        asset.lights[3].kind,
        LightKind::Spot {
            inner_cone_angle: 0.0,
            outer_cone_angle: std::f32::consts::FRAC_PI_4
        }
    );
    assert_eq!(asset.lights[3].intensity, 1.0);
    assert_eq!(asset.lights[3].color, [1.0, 1.0, 1.0]);
    // The directional light node is rotated -90 degrees about X: its -Z points down (-Y).
    let scene = &asset.scenes[0];
    let sun = scene.nodes.iter().find(|n| n.light == Some(0)).unwrap();
    let dir = sun.world.transform_vector3(-Vec3::Z);
    assert!((dir - -Vec3::Y).length() < 1e-6, "{dir}");
    let s = engine_core::summary::SceneSummary::of(&asset, scene);
    assert_eq!(
        (s.lights.directional, s.lights.point, s.lights.spot),
        (1, 1, 2)
    );
}

#[test]
fn invalid_light_parameters_are_refused() {
    for light in [
        json!({"type": "point", "range": 0.0}),
        json!({"type": "point", "intensity": -1.0}),
        json!({"type": "spot", "spot": {"innerConeAngle": 0.6, "outerConeAngle": 0.5}}),
        json!({"type": "spot", "spot": {"outerConeAngle": 2.0}}),
    ] {
        let mut bin = Bin::default();
        let mut doc = base_doc(&mut bin);
        doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [light]}});
        doc["nodes"][0]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
        bin.embed(&mut doc);
        assert!(
            matches!(load_json(&doc), Err(ImportError::Validation { .. })),
            "{light}"
        );
    }
}

#[test]
fn glb_and_external_files_give_the_same_asset() {
    let dir = temp_dir("formats");
    let mut bin = Bin::default();
    let mut doc = base_doc(&mut bin);
    let glb = bin.glb(&mut doc.clone());
    std::fs::write(dir.join("quad.glb"), &glb).unwrap();
    let mut ext = doc.clone();
    bin.external(&mut ext, &dir, "quad data.bin");
    // The URI is percent-encoded as RFC 3986 requires.
    ext["buffers"][0]["uri"] = json!("quad%20data.bin");
    std::fs::write(dir.join("quad.gltf"), serde_json::to_vec(&ext).unwrap()).unwrap();
    bin.embed(&mut doc);
    let a = gltf::load_file(dir.join("quad.glb")).unwrap();
    let b = gltf::load_file(dir.join("quad.gltf")).unwrap();
    let c = load_json(&doc).unwrap();
    for asset in [&a, &b, &c] {
        let p = &asset.meshes[0].primitives[0];
        assert_eq!(
            p.positions,
            vec![Vec3::ZERO, Vec3::X, Vec3::new(1., 1., 0.), Vec3::Y]
        );
        assert_eq!(p.indices, vec![0, 1, 2, 0, 2, 3]);
        assert_eq!(p.uv0.as_ref().unwrap()[0], Vec2::new(0.0, 1.0));
    }
    // GLB with the JSON only (no BIN chunk) but a buffer without URI: a typed error.
    let mut no_bin = doc.clone();
    no_bin["buffers"] = json!([{"byteLength": bin.data.len()}]);
    let g = gltf::glb_bytes(&serde_json::to_vec(&no_bin).unwrap(), &[]);
    assert!(matches!(
        gltf::load_slice(&g, None, "x.glb"),
        Err(ImportError::MissingBinChunk { buffer: 0 })
    ));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unreferenced_buffers_are_never_read() {
    // Buffer 1 points at a file that does not exist; nothing reads it, so import succeeds.
    let dir = temp_dir("lazy");
    let mut bin = Bin::default();
    let mut doc = base_doc(&mut bin);
    bin.external(&mut doc, &dir, "mesh.bin");
    doc["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"uri": "animation-not-here.bin", "byteLength": 1000}));
    std::fs::write(dir.join("lazy.gltf"), serde_json::to_vec(&doc).unwrap()).unwrap();
    let asset = gltf::load_file(dir.join("lazy.gltf")).unwrap();
    assert_eq!(asset.meshes[0].primitives[0].triangle_count(), 2);
    // Now reference it: the error names the buffer and the file.
    doc["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 1, "byteLength": 12}));
    let v = doc["bufferViews"].as_array().unwrap().len() - 1;
    doc["accessors"].as_array_mut().unwrap().push(json!({"bufferView": v, "componentType": 5126, "type": "VEC3", "count": 1, "min": [0, 0, 0], "max": [0, 0, 0]}));
    let a = doc["accessors"].as_array().unwrap().len() - 1;
    doc["meshes"][0]["primitives"][0]["attributes"] = json!({"POSITION": a});
    doc["meshes"][0]["primitives"][0]
        .as_object_mut()
        .unwrap()
        .remove("indices");
    std::fs::write(dir.join("lazy.gltf"), serde_json::to_vec(&doc).unwrap()).unwrap();
    let err = gltf::load_file(dir.join("lazy.gltf")).unwrap_err();
    assert!(
        matches!(&err, ImportError::MissingExternalFile { buffer: 1, uri, .. } if uri == "animation-not-here.bin"),
        "{err}"
    );
    assert!(err.to_string().contains("animation-not-here.bin"));
    std::fs::remove_dir_all(&dir).ok();
}

fn material_doc(material: serde_json::Value, images: serde_json::Value) -> serde_json::Value {
    let mut bin = Bin::default();
    let mut doc = base_doc(&mut bin);
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    doc["materials"] = json!([material]);
    let n = images.as_array().unwrap().len();
    doc["images"] = images;
    doc["textures"] = json!((0..n).map(|i| json!({"source": i})).collect::<Vec<_>>());
    doc["extensionsUsed"] = json!([
        "KHR_materials_emissive_strength",
        "KHR_texture_transform",
        "KHR_materials_unlit"
    ]);
    bin.embed(&mut doc);
    doc
}

#[test]
fn material_factors_and_extensions() {
    let doc = material_doc(
        json!({
            "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1.0, 0.5], "metallicFactor": 0.3, "roughnessFactor": 0.8,
                                      "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.0], "rotation": 1.0, "scale": [2.0, 2.0], "texCoord": 1}}}},
            "emissiveFactor": [1.0, 0.5, 0.0],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}, "KHR_materials_unlit": {}},
            "alphaMode": "MASK", "alphaCutoff": 0.3, "doubleSided": true
        }),
        json!([{"uri": png_uri(2, 2, |_, _| [255, 0, 0, 255])}]),
    );
    let asset = load_json(&doc).unwrap();
    let m = &asset.materials[0];
    assert_eq!(m.base_color, Vec4::new(0.5, 0.25, 1.0, 0.5));
    assert_eq!(m.metallic, 0.3);
    assert!((m.smoothness() - 0.2).abs() < 1e-6);
    assert_eq!(m.emissive, Vec3::new(4.0, 2.0, 0.0));
    assert!(m.unlit && m.double_sided);
    assert_eq!(m.alpha_mode, AlphaMode::Mask);
    assert_eq!(m.alpha_cutoff, 0.3);
    let base = m.base_texture.unwrap();
    assert_eq!(
        base.tex_coord, 1,
        "texCoord override of KHR_texture_transform"
    );
    assert_eq!(base.transform.offset, Vec2::new(0.5, 0.0));
    assert_eq!(base.transform.rotation, 1.0);
    assert_eq!(base.transform.scale, Vec2::new(2.0, 2.0));
    assert!(
        m.mask_texture.is_none(),
        "no metallicRoughness/occlusion/emissive texture: no mask"
    );
    assert_eq!(asset.textures.len(), 1);
}

#[test]
fn khr_materials_volume_gives_thickness_its_map_and_absorption() {
    let doc = material_doc(
        json!({
            "extensions": {"KHR_materials_volume": {
                "thicknessFactor": 0.2,
                "thicknessTexture": {"index": 0, "texCoord": 1},
                "attenuationDistance": 0.5,
                "attenuationColor": [0.5, 0.8, 1.0]
            }}
        }),
        json!([{"uri": png_uri(2, 2, |x, _| [0, if x == 0 { 255 } else { 51 }, 0, 255])}]),
    );
    let asset = load_json(&doc).unwrap();
    let m = &asset.materials[0];
    assert_eq!(m.thickness, 0.2);
    assert_eq!(m.attenuation_distance, 0.5);
    assert_eq!(m.attenuation_color, Vec3::new(0.5, 0.8, 1.0));
    let t = m.thickness_texture.expect("the thickness map");
    assert_eq!(t.tex_coord, 1);
    let tex = &asset.textures[t.texture];
    assert_eq!(
        (tex.usage, tex.color_space),
        (TextureUse::Thickness, ColorSpace::Linear),
        "a thickness is data, not a colour"
    );
    // The G channel as written (no sRGB decoding).
    let img = &asset.images[tex.image];
    assert_eq!((img.texel(0, 0)[1], img.texel(1, 0)[1]), (255, 51));
    assert_eq!(m.texture_refs().count(), 1);
    // Without the extension: thin-walled, nothing absorbed.
    let plain = load_json(&material_doc(json!({}), json!([]))).unwrap();
    let p = &plain.materials[0];
    assert_eq!(p.thickness, 0.0);
    assert!(p.thickness_texture.is_none());
    assert_eq!(p.attenuation_distance, f32::INFINITY);
    assert_eq!(p.attenuation_color, Vec3::ONE);
}

/// `extras.layers` names extra colour layers by glTF texture index (integers or `{"index": n}`):
/// each decoded once, sRGB like a base map, in order, kept in `extras` too; bad entries are a
/// validation error naming the entry.
#[test]
fn extras_layers_are_imported_as_srgb_textures_in_order() {
    let images = json!([
        {"uri": png_uri(1, 1, |_, _| [200, 0, 0, 255])},
        {"uri": png_uri(1, 1, |_, _| [0, 200, 0, 255])},
        {"uri": png_uri(1, 1, |_, _| [0, 0, 200, 255])}
    ]);
    let doc = material_doc(
        json!({
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
            "extras": {"shader": "TriplanarEnvironment", "layers": [2, {"index": 1}]}
        }),
        images.clone(),
    );
    let asset = load_json(&doc).unwrap();
    let m = &asset.materials[0];
    let texel = |r: &engine_core::scene::TextureRef| {
        let t = &asset.textures[r.texture];
        assert_eq!(t.color_space, ColorSpace::Srgb);
        asset.images[t.image].texel(0, 0)
    };
    assert_eq!(texel(&m.layers[0].unwrap()), [0, 0, 200, 255]);
    assert_eq!(texel(&m.layers[1].unwrap()), [0, 200, 0, 255]);
    assert!(m.layers[2].is_none());
    assert_eq!(m.texture_refs().count(), 3);
    assert_eq!(m.extras["layers"], json!([2, {"index": 1}]));
    // The same image as base map and as a layer is one texture.
    let doc = material_doc(
        json!({
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
            "extras": {"layers": [0]}
        }),
        images.clone(),
    );
    let asset = load_json(&doc).unwrap();
    assert_eq!(asset.textures.len(), 1);
    assert_eq!(asset.images.len(), 1, "unused images are not decoded");
    for (layers, says) in [
        (json!(3), "extras.layers"),
        (json!([0, 1, 2, 0]), "at most 3"),
        (json!(["stone"]), "extras.layers[0]"),
        (json!([9]), "texture 9"),
    ] {
        let doc = material_doc(json!({"extras": {"layers": layers}}), images.clone());
        let e = load_json(&doc).unwrap_err().to_string();
        assert!(e.contains(says), "{layers}: {e}");
    }
}

#[test]
fn moes_mask_packs_three_sources_into_one_texture() {
    // metallicRoughness: G (roughness) 51, B (metal) 204; occlusion R 102; emissive pure green.
    let doc = material_doc(
        json!({
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicRoughnessTexture": {"index": 1}},
            "occlusionTexture": {"index": 2, "strength": 0.5},
            "emissiveTexture": {"index": 3},
            "emissiveFactor": [1.0, 1.0, 1.0],
            "normalTexture": {"index": 4, "scale": 0.7}
        }),
        json!([
            {"uri": png_uri(4, 4, |_, _| [10, 20, 30, 255])},
            {"uri": png_uri(4, 4, |_, _| [0, 51, 204, 255])},
            {"uri": png_uri(2, 2, |_, _| [102, 0, 0, 255])},
            {"uri": png_uri(4, 4, |x, _| if x < 2 { [0, 255, 0, 255] } else { [0, 0, 0, 255] })},
            {"uri": png_uri(4, 4, |_, _| [128, 128, 255, 255])}
        ]),
    );
    let asset = load_json(&doc).unwrap();
    let m = &asset.materials[0];
    // Exactly three textures: base (sRGB), normal (linear), mask (linear).
    assert_eq!(asset.textures.len(), 3);
    assert_eq!(m.texture_refs().count(), 3);
    let mask = &asset.textures[m.mask_texture.unwrap().texture];
    assert_eq!(
        (mask.usage, mask.color_space),
        (TextureUse::Mask, ColorSpace::Linear)
    );
    assert_eq!(
        asset.textures[m.normal_texture.unwrap().texture].color_space,
        ColorSpace::Linear
    );
    assert_eq!(
        asset.textures[m.base_texture.unwrap().texture].color_space,
        ColorSpace::Srgb
    );
    assert_eq!(m.normal_scale, 0.7);
    assert_eq!(m.occlusion_strength, 0.5);
    let img = &asset.images[mask.image];
    assert_eq!((img.width, img.height), (4, 4));
    // R metal 204, G occlusion 102 (upsampled constant), B emission 255 where green,
    // 0 where black, A smoothness 255 - 51.
    assert_eq!(img.texel(0, 0), [204, 102, 255, 204]);
    assert_eq!(img.texel(3, 3), [204, 102, 0, 204]);
    // Emission colour: factor x the texture's hue (green).
    assert!(
        (m.emissive - Vec3::new(0.0, 1.0, 0.0)).length() < 1e-6,
        "{}",
        m.emissive
    );
    // Only the images the engine keeps: base, normal, mask (the 3 sources are consumed).
    assert_eq!(asset.images.len(), 3);
    // The normal map asks for tangents; the quad had none: MikkTSpace generated them.
    let p = &asset.meshes[0].primitives[0];
    let t = p
        .tangents
        .as_ref()
        .expect("tangents generated for the normal map");
    assert!(t
        .iter()
        .all(|t| (t.truncate() - Vec3::X).length() < 1e-6 && t.w == -1.0));
    assert!(asset.warnings.contains(&ImportWarning::GeneratedTangents {
        mesh: 0,
        primitive: 0
    }));
}

#[test]
fn unused_materials_and_images_cost_nothing() {
    // Material 1 and image 1 exist but no primitive uses them; image 1 is not even a PNG.
    let mut doc = material_doc(
        json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}),
        json!([{"uri": png_uri(2, 2, |_, _| [1, 2, 3, 255])}, {"uri": "data:image/png;base64,AAAA"}]),
    );
    doc["materials"]
        .as_array_mut()
        .unwrap()
        .push(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 1}}}));
    let asset = load_json(&doc).unwrap();
    assert_eq!(asset.materials.len(), 1);
    assert_eq!(asset.images.len(), 1);
    assert_eq!(asset.textures.len(), 1);
    // Once used, the broken image is an error that names it.
    doc["meshes"][0]["primitives"][0]["material"] = json!(1);
    let err = load_json(&doc).unwrap_err();
    assert!(
        matches!(err, ImportError::ImageDecode { image: 1, .. }),
        "{err}"
    );
}

#[test]
fn extras_guid_and_gameplay_data_are_kept() {
    let mut bin = Bin::default();
    let mut doc = base_doc(&mut bin);
    doc["nodes"] = json!([
        {"name": "Door", "mesh": 0, "extras": {"guid": "67e55044-10b1-426f-9247-bb680e5fe0c8", "gravity": {"type": "sphere", "strength": 9.8}}},
        {"name": "Door"},
        {"name": "Door"}
    ]);
    doc["scenes"] = json!([{"nodes": [0, 1, 2]}]);
    bin.embed(&mut doc);
    let asset = load_json(&doc).unwrap();
    let n = &asset.scenes[0].nodes;
    assert_eq!(
        n[0].guid,
        "67e55044-10b1-426f-9247-bb680e5fe0c8"
            .parse::<Guid>()
            .unwrap()
    );
    assert_eq!(
        n[0].extras.as_ref().unwrap()["gravity"]["strength"],
        json!(9.8)
    );
    // Siblings with the same name get an occurrence suffix in their derived path.
    assert_eq!(n[1].guid, Guid::derive(&["test.gltf", "Door[1]"]));
    assert_eq!(n[2].guid, Guid::derive(&["test.gltf", "Door[2]"]));

    let mut bad = doc.clone();
    bad["nodes"][1]["extras"] = json!({"guid": "not-a-guid"});
    assert!(matches!(
        load_json(&bad),
        Err(ImportError::InvalidGuid { node: 1, .. })
    ));
    bad["nodes"][1]["extras"] = json!({"guid": 42});
    assert!(matches!(
        load_json(&bad),
        Err(ImportError::InvalidGuid { node: 1, .. })
    ));
    bad["nodes"][1]["extras"] = json!({"guid": "67e55044-10b1-426f-9247-bb680e5fe0c8"});
    assert!(matches!(
        load_json(&bad),
        Err(ImportError::DuplicateGuid {
            first: 0,
            second: 1,
            ..
        })
    ));
}

#[test]
fn strips_fans_and_non_triangle_modes() {
    let mut bin = Bin::default();
    let mut doc = base_doc(&mut bin);
    let mut strip = doc["meshes"][0]["primitives"][0].clone();
    strip["mode"] = json!(5);
    strip.as_object_mut().unwrap().remove("indices");
    let mut points = strip.clone();
    points["mode"] = json!(0);
    doc["meshes"][0]["primitives"] = json!([strip, points]);
    bin.embed(&mut doc);
    let asset = load_json(&doc).unwrap();
    let prims = &asset.meshes[0].primitives;
    assert_eq!(prims.len(), 1, "points are skipped");
    assert_eq!(prims[0].indices, vec![0, 1, 2, 1, 3, 2]);
    assert!(asset.warnings.iter().any(|w| matches!(
        w,
        ImportWarning::SkippedNonTrianglePrimitive { primitive: 1, .. }
    )));
}

#[test]
fn rotation_that_is_not_unit_is_normalised_with_a_warning() {
    let mut bin = Bin::default();
    let mut doc = base_doc(&mut bin);
    doc["nodes"][0]["rotation"] = json!([0.0, 0.0, 0.0, 2.0]);
    bin.embed(&mut doc);
    let asset = load_json(&doc).unwrap();
    assert_eq!(
        asset.scenes[0].nodes[0].transform.rotation,
        engine_core::math::Quat::IDENTITY
    );
    assert!(asset
        .warnings
        .contains(&ImportWarning::NormalisedRotation { node: 0 }));
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

        /// Any well-formed indexed mesh round-trips exactly through GLB (positions, normals,
        /// indices), and its world AABB equals the brute-force box of the translated vertices.
        #[test]
        fn random_meshes_round_trip(
            verts in proptest::collection::vec((-1e4f32..1e4, -1e4f32..1e4, -1e4f32..1e4), 3..40),
            tri_seed in proptest::collection::vec(any::<u16>(), 3..90),
            offset in (-100f32..100.0, -100f32..100.0, -100f32..100.0),
        ) {
            let positions: Vec<[f32; 3]> = verts.iter().map(|&(x, y, z)| [x, y, z]).collect();
            let n = positions.len() as u16;
            let count = tri_seed.len() / 3 * 3;
            let indices: Vec<u16> = tri_seed[..count].iter().map(|i| i % n).collect();
            let mut bin = Bin::default();
            let pos = bin.vec3(&positions);
            let nrm = bin.vec3(&vec![[0.0, 1.0, 0.0]; positions.len()]);
            let idx = bin.indices_u16(&indices);
            let mut doc = json!({
                "asset": {"version": "2.0"},
                "scenes": [{"nodes": [0]}],
                "nodes": [{"mesh": 0, "translation": [offset.0, offset.1, offset.2]}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx}]}],
            });
            let glb = bin.glb(&mut doc);
            let asset = gltf::load_slice(&glb, None, "p.glb").unwrap();
            let p = &asset.meshes[0].primitives[0];
            prop_assert_eq!(p.positions.iter().map(|v| v.to_array()).collect::<Vec<_>>(), positions.clone());
            prop_assert_eq!(p.indices.iter().map(|&i| i as u16).collect::<Vec<_>>(), indices);
            prop_assert!(p.normals.iter().all(|v| *v == Vec3::Y));
            let t = Vec3::new(offset.0, offset.1, offset.2);
            let mut lo = Vec3::splat(f32::INFINITY);
            let mut hi = Vec3::splat(f32::NEG_INFINITY);
            for q in &positions {
                let w = Vec3::from_array(*q) + t;
                lo = lo.min(w);
                hi = hi.max(w);
            }
            let b = asset.scenes[0].world_aabb(&asset);
            prop_assert_eq!((b.min, b.max), (lo, hi));
        }

        #[test]
        fn guid_text_round_trips(v in any::<u128>()) {
            let g = Guid(v);
            prop_assert_eq!(g.to_string().parse::<Guid>().unwrap(), g);
        }
    }
}

#[test]
fn normalised_integer_uvs_and_colours_import_end_to_end() {
    // TEXCOORD_0 as normalised u8 and COLOR_0 as normalised u16 VEC4: c/255 and c/65535.
    let mut bin = Bin::default();
    let mut doc = base_doc(&mut bin);
    let uv = bin.view(&[0, 255, 255, 255, 255, 0, 51, 102]);
    let uv = bin.accessor(uv, 5121, "VEC2", 4);
    bin.accessors[uv]["normalized"] = json!(true);
    let colors: Vec<u8> = [65535u16, 0, 32768, 65535]
        .repeat(4)
        .iter()
        .flat_map(|c| c.to_le_bytes())
        .collect();
    let col = bin.view(&colors);
    let col = bin.accessor(col, 5123, "VEC4", 4);
    bin.accessors[col]["normalized"] = json!(true);
    doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(uv);
    doc["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = json!(col);
    bin.embed(&mut doc);
    let asset = load_json(&doc).unwrap();
    let p = &asset.meshes[0].primitives[0];
    let uv = p.uv0.as_ref().unwrap();
    assert_eq!(uv[0], Vec2::new(0.0, 1.0));
    assert_eq!(uv[2], Vec2::new(1.0, 0.0));
    assert_eq!(uv[3], Vec2::new(0.2, 0.4));
    let c = p.colors.as_ref().unwrap()[1];
    assert_eq!(c, Vec4::new(1.0, 0.0, 32768.0 / 65535.0, 1.0));
}

/// A GLB assembled byte by byte from the glTF 2.0 specification (section 4.4, "Binary glTF
/// Layout"), not by the project's writer: a 12-byte header (magic `glTF` = 0x46546C67,
/// version 2, total length), a JSON chunk padded with spaces to 4 bytes, a BIN chunk padded
/// with zeros (its length may exceed the buffer's byteLength by up to 3), and a chunk of an
/// unknown type, which readers must skip.
#[test]
fn a_glb_built_from_the_specification_imports() {
    let le32 = |v: u32| v.to_le_bytes();
    // Three positions (f32 x, y, z) then three u16 indices (6 bytes): 42 bytes of data.
    let mut bin: Vec<u8> = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 3.0, -1.0]] {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    assert_eq!(bin.len(), 42);
    let json = r#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"scene":0,"nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],"buffers":[{"byteLength":42}],"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,-1],"max":[2,3,0]},{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}]}"#;
    let mut json = json.as_bytes().to_vec();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let mut bin_chunk = bin.clone();
    while bin_chunk.len() % 4 != 0 {
        bin_chunk.push(0);
    }
    assert_eq!(bin_chunk.len(), 44, "2 bytes of padding past byteLength 42");
    let unknown = b"ABCD";
    let total = 12 + 8 + json.len() + 8 + bin_chunk.len() + 8 + unknown.len();
    let mut glb = Vec::new();
    glb.extend_from_slice(&le32(0x4654_6C67));
    glb.extend_from_slice(&le32(2));
    glb.extend_from_slice(&le32(total as u32));
    glb.extend_from_slice(&le32(json.len() as u32));
    glb.extend_from_slice(&le32(0x4E4F_534A));
    glb.extend_from_slice(&json);
    glb.extend_from_slice(&le32(bin_chunk.len() as u32));
    glb.extend_from_slice(&le32(0x004E_4942));
    glb.extend_from_slice(&bin_chunk);
    glb.extend_from_slice(&le32(unknown.len() as u32));
    glb.extend_from_slice(&le32(0x1234_5678));
    glb.extend_from_slice(unknown);
    assert_eq!(&glb[..4], b"glTF");
    assert_eq!(glb.len(), total);

    let asset = gltf::load_slice(&glb, None, "spec.glb").unwrap();
    let p = &asset.meshes[0].primitives[0];
    assert_eq!(
        p.positions,
        vec![
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 3.0, -1.0)
        ]
    );
    assert_eq!(p.indices, vec![0, 1, 2]);

    // The same bytes with the header's length one short, the version 1, or the BIN chunk
    // shorter than the buffer's byteLength are refused with an error, not read.
    let mut short = glb.clone();
    short[8..12].copy_from_slice(&le32(total as u32 - 1));
    let e = gltf::load_slice(&short, None, "spec.glb").unwrap_err();
    assert!(
        e.to_string()
            .contains(&format!("{} bytes but the file has {total}", total - 1)),
        "{e}"
    );
    let e = gltf::load_slice(&glb[..total - 3], None, "spec.glb").unwrap_err();
    assert!(e.to_string().contains("truncated"), "{e}");
    let mut v1 = glb.clone();
    v1[4..8].copy_from_slice(&le32(1));
    assert!(gltf::load_slice(&v1, None, "spec.glb").is_err());
    let mut small_bin = glb.clone();
    let at = 12 + 8 + json.len();
    small_bin[at..at + 4].copy_from_slice(&le32(40));
    assert!(gltf::load_slice(&small_bin, None, "spec.glb").is_err());
}

/// External files are read only inside the asset root (the opened file's folder by default),
/// checked after percent-decoding; nothing outside is read, and no message quotes a file that
/// was not a valid asset.
#[test]
fn external_files_stay_inside_the_asset_root() {
    let top = temp_dir("asset-root");
    let level = top.join("level");
    let shared = top.join("shared");
    std::fs::create_dir_all(level.join("sub")).unwrap();
    std::fs::create_dir_all(&shared).unwrap();
    let mut bin = Bin::default();
    let doc = base_doc(&mut bin);
    std::fs::write(level.join("quad.bin"), &bin.data).unwrap();
    std::fs::write(shared.join("quad.bin"), &bin.data).unwrap();
    std::fs::write(top.join("secret.bin"), b"TOPSECRET-TOPSECRET-TOPSECRET").unwrap();
    let with_uri = |uri: &str| {
        let mut d = doc.clone();
        bin.external(&mut d, &level, "quad.bin");
        d["buffers"][0]["uri"] = json!(uri);
        let path = level.join("t.gltf");
        std::fs::write(&path, serde_json::to_vec(&d).unwrap()).unwrap();
        path
    };
    // Inside: plain, through a subfolder and back.
    for ok in ["quad.bin", "sub/../quad.bin", "./quad.bin"] {
        let r = gltf::load_file(with_uri(ok));
        assert!(r.is_ok(), "{ok}: {:?}", r.err());
    }
    // Outside, however spelled.
    for bad in [
        "../secret.bin",
        "%2E%2E/secret.bin",
        "..%2Fsecret.bin",
        "%2E%2E%2Fsecret.bin",
        "sub/../../secret.bin",
        "%2Fetc%2Fpasswd",
        "%2F..%2Fsecret.bin",
        "../shared/quad.bin",
    ] {
        match gltf::load_file(with_uri(bad)) {
            Err(ImportError::OutsideAssetRoot { uri, .. }) => {
                assert!(!uri.contains('%'), "the decoded path is reported: {uri}")
            }
            other => panic!("{bad}: {other:?}"),
        }
    }
    // A shared root lets the level use the shared folder, and still nothing above it.
    assert!(gltf::load_file_in(with_uri("../shared/quad.bin"), Some(&top)).is_ok());
    let e = gltf::load_file_in(with_uri("../../x.bin"), Some(&top)).unwrap_err();
    assert!(matches!(e, ImportError::OutsideAssetRoot { .. }), "{e:?}");
    // A link inside the level that points outside is refused too.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(top.join("secret.bin"), level.join("link.bin")).unwrap();
        let e = gltf::load_file(with_uri("link.bin")).unwrap_err();
        assert!(matches!(e, ImportError::OutsideAssetRoot { .. }), "{e:?}");
        assert!(!e.to_string().contains("TOPSECRET"), "{e}");
    }
    // Images follow the same rule.
    let mut d = doc.clone();
    bin.external(&mut d, &level, "quad.bin");
    d["images"] = json!([{"uri": "..%2Fsecret.bin"}]);
    d["textures"] = json!([{"source": 0}]);
    d["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
    d["meshes"][0]["primitives"][0]["material"] = json!(0);
    let path = level.join("img.gltf");
    std::fs::write(&path, serde_json::to_vec(&d).unwrap()).unwrap();
    match gltf::load_file(&path) {
        Err(e @ ImportError::OutsideAssetRoot { .. }) => {
            assert!(e.to_string().starts_with("image 0:"), "{e}");
            assert!(!e.to_string().contains("TOPSECRET"));
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&top).ok();
}

/// Derived GUIDs: injective over sibling names (`a`, `a`, `a[1]` were two "a[1]"s and a
/// duplicate-GUID error), equal to the documented derivation (checked by hand on a chain), and
/// derived in linear time for deep chains (100,000 nested nodes; the bench has the timing).
#[test]
fn derived_guids_are_injective_documented_and_linear() {
    let doc = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [{"name": "a"}, {"name": "a"}, {"name": "a[1]", "children": [3]}, {"name": "b/c"}],
    });
    let asset = load_json(&doc).unwrap();
    let s = &asset.scenes[0];
    let guid_of = |gltf: usize| s.nodes.iter().find(|n| n.gltf_index == gltf).unwrap().guid;
    let ids: Vec<_> = (0..4).map(guid_of).collect();
    assert_eq!(
        ids.iter().collect::<std::collections::HashSet<_>>().len(),
        4
    );
    // By the documented rule (docs/scene-model.md): file name, then the path of labels.
    let file = asset.source.clone();
    assert_eq!(ids[0], Guid::derive(&[&file, "a"]));
    assert_eq!(ids[1], Guid::derive(&[&file, "a[1]"]));
    assert_eq!(ids[2], Guid::derive(&[&file, "a\\[1]"]));
    assert_eq!(ids[3], Guid::derive(&[&file, "a\\[1]/b\\/c"]));
    // A chain of 100,000 nodes imports, and its deepest node's GUID follows the rule.
    let n = 100_000;
    let nodes: Vec<serde_json::Value> = (0..n)
        .map(|i| {
            if i + 1 < n {
                json!({"name": "n", "children": [i + 1]})
            } else {
                json!({"name": "n"})
            }
        })
        .collect();
    let doc = json!({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": nodes});
    let asset = load_json(&doc).unwrap();
    let deepest = asset.scenes[0]
        .nodes
        .iter()
        .find(|x| x.gltf_index == n - 1)
        .unwrap();
    let path = vec!["n"; n].join("/");
    assert_eq!(deepest.guid, Guid::derive(&[&asset.source, &path]));
}

/// An accessor without a bufferView is valid glTF: all zeros (it was refused as "a required
/// property is missing"). Sparse values patch it as usual.
#[test]
fn an_accessor_without_a_buffer_view_reads_as_zeros() {
    let mut bin = Bin::default();
    let values = bin.vec3(&[[1.0, 2.0, 3.0]]);
    let indices = bin.view(
        &[2u16, 0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<u8>>(),
    );
    let mut doc = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 1}}]}],
    });
    bin.embed(&mut doc);
    let value_view = doc["accessors"][values]["bufferView"].clone();
    let accessors = doc["accessors"].as_array_mut().unwrap();
    accessors.push(json!({"componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 2, 3],
        "sparse": {"count": 1, "indices": {"bufferView": indices, "componentType": 5123}, "values": {"bufferView": value_view}}}));
    let last = accessors.len() - 1;
    doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(last);
    let asset = load_json(&doc).unwrap();
    assert_eq!(
        asset.meshes[0].primitives[0].positions,
        vec![Vec3::ZERO, Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0)]
    );
    // Without sparse: three zeros.
    doc["accessors"][last]
        .as_object_mut()
        .unwrap()
        .remove("sparse");
    doc["accessors"][last]["max"] = json!([0, 0, 0]);
    let asset = load_json(&doc).unwrap();
    assert_eq!(asset.meshes[0].primitives[0].positions, vec![Vec3::ZERO; 3]);
}
