//! What ties a bake to the renderer: charts that stay within one drawn primitive, authored
//! TEXCOORD_1 placed by an affine map that lands on the texels the baker used, generated
//! TEXCOORD_1 given to each vertex (split where charts meet) with the geometry unchanged,
//! light modes (mixed: bounced light only; realtime: none; baked: all), and the bake file:
//! stale geometry and file names outside the level's folder are caught.

use engine_bake::baked::{self, BakeFile, BakedScene};
use engine_bake::scene::{from_scene, static_geometry};
use engine_bake::uv::generate_grouped;
use engine_core::image::HdrImage;
use engine_core::math::{Mat4, Vec2, Vec3, Vec4};
use engine_core::procedural::{ground, SceneBuilder};
use engine_core::scene::{Light, LightKind, Material, SceneAsset};

/// Two 2 m floors side by side (x in [−2, 0] and [0, 2], sharing an edge, coplanar): the
/// first without TEXCOORD_1, the second with an authored one (its TEXCOORD_0 squeezed into
/// u ∈ [0.5, 1]); a crate (skipped: it moves) and a sun whose mode is `mode`.
fn level(mode: &str) -> SceneAsset {
    let mut b = SceneBuilder::new("yard");
    let m = b.material(Material {
        base_color: Vec4::new(0.5, 0.5, 0.5, 1.0),
        ..Default::default()
    });
    let a = b.mesh(ground(2.0), Some(m));
    let mut p = ground(2.0);
    p.uv1 = p
        .uv0
        .as_ref()
        .map(|uv| uv.iter().map(|t| Vec2::new(0.5 + 0.5 * t.x, t.y)).collect());
    let authored = b.mesh(p, Some(m));
    b.node(Some(a), Mat4::from_translation(Vec3::new(-1.0, 0.0, 0.0)));
    b.node(
        Some(authored),
        Mat4::from_translation(Vec3::new(1.0, 0.0, 0.0)),
    );
    let crate_node = b.node(Some(a), Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0)));
    let sun = b.node(None, Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2));
    let mut asset = b.build();
    asset.scenes[0].nodes[crate_node].extras = Some(serde_json::json!({"crate": {}}));
    asset.lights.push(Light {
        name: None,
        kind: LightKind::Directional,
        color: [1.0; 3],
        intensity: 2.0,
        range: None,
    });
    let s = &mut asset.scenes[0].nodes[sun];
    s.light = Some(0);
    s.extras = Some(serde_json::json!({ "mode": mode }));
    asset
}

#[test]
fn charts_stay_in_their_primitive_and_authored_uvs_map_onto_the_baked_texels() {
    let asset = level("baked");
    let g = static_geometry(&asset, &asset.scenes[0]);
    // The crate is not static: two floors of two triangles.
    assert_eq!(g.triangles.len(), 4);
    assert_eq!(g.groups, vec![(0, 0), (1, 0)]);
    let layout = generate_grouped(&g.triangles, &g.group_of, &g.authored, 8.0, 2, 1024).unwrap();
    // The floors are coplanar and share an edge, but are two charts, one per group.
    assert_eq!(layout.charts.len(), 2);
    for c in &layout.charts {
        for &t in &c.triangles {
            assert_eq!(g.group_of[t as usize], c.group);
        }
    }
    let authored = layout
        .charts
        .iter()
        .find(|c| c.uv1_transform.is_some())
        .expect("the authored floor's chart");
    assert_eq!(authored.group, 1);
    // The map takes each authored corner to the texel corner the baker used for it.
    let t = authored.uv1_transform.unwrap();
    let size = layout.size.as_vec2();
    for &tri in &authored.triangles {
        let uv1 = g.authored[tri as usize].unwrap();
        let texels = layout.uv[tri as usize].unwrap();
        for k in 0..3 {
            let mapped = (uv1[k] * Vec2::new(t.x, t.y) + Vec2::new(t.z, t.w)) * size;
            assert!(
                (mapped - texels[k]).length() < 1e-3,
                "{mapped} {}",
                texels[k]
            );
        }
    }
    // 2 m at 8 texels per metre: a 16-texel square (the authored half-width U range is
    // stretched back to the floor's aspect by the world area over the UV area: 2 × 16 × 8).
    let generated = layout
        .charts
        .iter()
        .find(|c| c.uv1_transform.is_none())
        .unwrap();
    assert_eq!(generated.size.to_array(), [16 + 4, 16 + 4]);
}

#[test]
fn attach_gives_generated_primitives_their_uvs_and_keeps_the_geometry() {
    let mut asset = level("baked");
    let g = static_geometry(&asset, &asset.scenes[0]);
    let layout = generate_grouped(&g.triangles, &g.group_of, &g.authored, 8.0, 2, 1024).unwrap();
    let meshes_before = asset.meshes.len();
    let image = HdrImage {
        width: layout.size.x,
        height: layout.size.y,
        pixels: vec![[1.0; 4]; (layout.size.x * layout.size.y) as usize],
    };
    let count = baked::attach(&mut asset, 0, &g, &layout, image).unwrap();
    assert_eq!(count, 2);
    let scene = &asset.scenes[0];
    let lm = scene.lightmap.as_ref().unwrap();
    // The generated floor has a mesh of its own; the authored one and the crate keep theirs.
    assert_eq!(asset.meshes.len(), meshes_before + 1);
    assert_eq!(scene.nodes[0].mesh, Some(meshes_before));
    assert_eq!(scene.nodes[1].mesh, Some(1));
    assert_eq!(scene.nodes[2].mesh, Some(0));
    assert_eq!(lm.transforms[&(0, 0)], Vec4::new(1.0, 1.0, 0.0, 0.0));
    assert!(lm.transforms[&(1, 0)].x > 0.0);
    assert!(
        !lm.transforms.contains_key(&(2, 0)),
        "the crate is not baked"
    );
    // Every triangle has the same corners as before, and its TEXCOORD_1 is the layout's.
    let p = &asset.meshes[meshes_before].primitives[0];
    let uv1 = p.uv1.as_ref().unwrap();
    let world = scene.nodes[0].world;
    for (j, t) in p.indices.chunks_exact(3).enumerate() {
        let tri = g
            .sources
            .iter()
            .position(|s| s.0 == 0 && s.3 == j as u32)
            .unwrap();
        for k in 0..3 {
            let pos = world.transform_point3(p.positions[t[k] as usize]);
            assert!((pos - g.triangles[tri][k]).length() < 1e-6);
            let want = layout.uv[tri].unwrap()[k] / layout.size.as_vec2();
            assert!((uv1[t[k] as usize] - want).length() < 1e-6);
        }
    }
    // A wrong-sized image is refused.
    let mut again = level("baked");
    let small = HdrImage {
        width: 1,
        height: 1,
        pixels: vec![[0.0; 4]],
    };
    assert!(baked::attach(&mut again, 0, &g, &layout, small).is_err());
    assert!(again.scenes[0].lightmap.is_none());
}

#[test]
fn light_modes_decide_what_a_texel_receives() {
    // A lone floor under a 2-lux sun shining straight down: no bounce, no sky.
    let texel = |mode: &str| {
        let asset = level(mode);
        let built = from_scene(&asset, &asset.scenes[0], Vec3::ZERO).unwrap();
        built
            .scene
            .irradiance(
                Vec3::new(-1.0, 0.0, 0.0),
                Vec3::Y,
                16,
                1,
                0,
                &Default::default(),
            )
            .mean
    };
    assert!((texel("baked") - Vec3::splat(2.0)).abs().max_element() < 1e-4);
    // Mixed: the renderer draws its direct light; nothing bounces here, so nothing is baked.
    assert_eq!(texel("mixed"), Vec3::ZERO);
    assert_eq!(texel("realtime"), Vec3::ZERO);
    // A bad mode names the node's problem.
    let asset = level("sometimes");
    let e = from_scene(&asset, &asset.scenes[0], Vec3::ZERO)
        .err()
        .unwrap();
    assert!(e.to_string().contains("\"sometimes\""), "{e}");
}

#[test]
fn mixed_lights_still_bounce() {
    // A white floor and a white wall: the sun lights the floor, whose light reaches the wall.
    // Mixed: the wall gets that bounce but the floor not the sun's direct light.
    let mut t = Vec::new();
    let quad = |t: &mut Vec<[Vec3; 3]>, c: Vec3, u: Vec3, v: Vec3| {
        let (a, b, cc, d) = (c - u - v, c + u - v, c + u + v, c - u + v);
        t.push([a, b, cc]);
        t.push([a, cc, d]);
    };
    quad(&mut t, Vec3::ZERO, Vec3::X * 2.0, Vec3::NEG_Z * 2.0);
    quad(&mut t, Vec3::new(0.0, 1.0, -1.0), Vec3::X * 2.0, Vec3::Y);
    let surfaces = vec![
        engine_bake::Surface {
            albedo: Vec3::ONE,
            emission: Vec3::ZERO,
        };
        t.len()
    ];
    let sun = engine_bake::Light::Directional {
        direction: Vec3::NEG_Y,
        illuminance: Vec3::splat(10.0),
    };
    let scene = engine_bake::BakeScene::new(t, surfaces, Vec3::ZERO)
        .unwrap()
        .with_lights(vec![sun])
        .unwrap()
        .with_indirect_only(vec![true])
        .unwrap();
    let floor = scene.irradiance(
        Vec3::new(0.0, 0.0, 0.5),
        Vec3::Y,
        256,
        1,
        0,
        &Default::default(),
    );
    let wall = scene.irradiance(
        Vec3::new(0.0, 1.0, -0.99),
        Vec3::Z,
        256,
        1,
        1,
        &Default::default(),
    );
    assert!(floor.mean.x < 10.0 * 0.5, "{:?}", floor.mean);
    assert!(
        wall.mean.x > 1.0,
        "the wall sees the lit floor: {:?}",
        wall.mean
    );
    assert!(scene.with_indirect_only(vec![]).is_err());
}

#[test]
fn the_bake_file_catches_stale_geometry_and_foreign_paths() {
    let dir = std::env::temp_dir().join(format!("alone-baked-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let level_path = dir.join("yard.gltf");
    let mut asset = level("baked");
    let g = static_geometry(&asset, &asset.scenes[0]);
    let layout = generate_grouped(&g.triangles, &g.group_of, &g.authored, 8.0, 2, 1024).unwrap();
    let image = HdrImage {
        width: layout.size.x,
        height: layout.size.y,
        pixels: vec![[5.0, 6.0, 7.0, 1.0]; (layout.size.x * layout.size.y) as usize],
    };
    image
        .save_exr(dir.join("yard.scene0.lightmap.exr"))
        .unwrap();
    let entry = BakedScene {
        scene: 0,
        name: None,
        lightmap: "yard.scene0.lightmap.exr".into(),
        size: layout.size.to_array(),
        density: 8.0,
        padding: 2,
        max_size: 1024,
        layout_hash: baked::layout_hash(&layout).hex(),
        geometry_hash: baked::geometry_hash(&g).hex(),
        inputs_hash: "0".into(),
        samples: 1,
        seed: 1,
        probes: None,
        shadow_mask: None,
    };
    let write = |e: &BakedScene| {
        baked::write(
            &baked::bake_file_path(&level_path),
            &BakeFile {
                format: baked::FORMAT,
                scenes: vec![e.clone()],
            },
        )
        .unwrap()
    };
    write(&entry);
    // Loaded as written: attached, the atlas's texels as baked.
    let notes = baked::load(&mut asset, &level_path).unwrap();
    assert!(notes.is_empty(), "{notes:?}");
    let lm = asset.scenes[0].lightmap.as_ref().unwrap();
    assert_eq!(lm.image.pixels[0], [5.0, 6.0, 7.0, 1.0]);
    // With probes: a 9 × 2 image for a 2 × 1 × 1 grid comes back as the scene's probes (the
    // first buried); a 9 × 3 one is a note, and the lightmap still attaches.
    let probe_image = |rows: u32| HdrImage {
        width: 9,
        height: rows,
        pixels: (0..9 * rows)
            .map(|i| [i as f32, 1.0, 2.0, if i < 9 { 0.0 } else { 1.0 }])
            .collect(),
    };
    let with_probes = BakedScene {
        probes: Some(baked::BakedProbes {
            file: "yard.scene0.probes.exr".into(),
            origin: [0.0, 1.0, 0.0],
            spacing: [1.5; 3],
            counts: [2, 1, 1],
            samples: 4,
        }),
        ..entry.clone()
    };
    write(&with_probes);
    probe_image(2)
        .save_exr(dir.join("yard.scene0.probes.exr"))
        .unwrap();
    let mut a = level("baked");
    assert!(baked::load(&mut a, &level_path).unwrap().is_empty());
    let p = a.scenes[0].probes.as_ref().unwrap();
    assert_eq!(p.valid, vec![false, true]);
    assert_eq!(p.coefficients[1][3], Vec3::new(12.0, 1.0, 2.0));
    assert_eq!(p.spacing, Vec3::splat(1.5));
    probe_image(3)
        .save_exr(dir.join("yard.scene0.probes.exr"))
        .unwrap();
    let mut a = level("baked");
    let notes = baked::load(&mut a, &level_path).unwrap();
    assert!(
        notes.len() == 1 && notes[0].message.contains("probe image"),
        "{notes:?}"
    );
    assert!(a.scenes[0].probes.is_none() && a.scenes[0].lightmap.is_some());
    write(&entry);
    // The floor moved since the bake: stale, drawn unbaked, and said so.
    let mut moved = level("baked");
    moved.scenes[0].nodes[0].world = Mat4::from_translation(Vec3::new(-1.5, 0.0, 0.0));
    let notes = baked::load(&mut moved, &level_path).unwrap();
    assert_eq!(notes.len(), 1);
    assert!(
        notes[0].message.contains("game bake"),
        "{}",
        notes[0].message
    );
    assert!(moved.scenes[0].lightmap.is_none());
    // An atlas named outside the folder is refused before anything is read.
    for name in ["../yard.scene0.lightmap.exr", "/etc/passwd", "sub/x.exr"] {
        // (The probe file's name is held to the same rule.)
        let mut bad_probes = with_probes.clone();
        bad_probes.probes.as_mut().unwrap().file = name.into();
        write(&bad_probes);
        let e = baked::load(&mut level("baked"), &level_path).unwrap_err();
        assert!(e.to_string().contains("file name"), "{e}");
        write(&BakedScene {
            lightmap: name.into(),
            ..entry.clone()
        });
        let mut a = level("baked");
        let e = baked::load(&mut a, &level_path).unwrap_err();
        assert!(e.to_string().contains("file name"), "{e}");
    }
    // Layout inputs beyond the atlas budget are refused before a layout is made.
    for bad in [
        BakedScene {
            max_size: 1 << 30,
            ..entry.clone()
        },
        BakedScene {
            density: -1.0,
            ..entry.clone()
        },
        BakedScene {
            padding: 1000,
            ..entry.clone()
        },
    ] {
        write(&bad);
        let e = baked::load(&mut level("baked"), &level_path).unwrap_err();
        assert!(e.to_string().contains("atlas sides within"), "{e}");
    }
    // A scene the level does not have, an unknown field, another format: errors.
    write(&BakedScene {
        scene: 3,
        ..entry.clone()
    });
    assert!(baked::load(&mut level("baked"), &level_path).is_err());
    std::fs::write(
        baked::bake_file_path(&level_path),
        r#"{"format": 1, "scenes": [], "extra": 1}"#,
    )
    .unwrap();
    assert!(baked::load(&mut level("baked"), &level_path).is_err());
    std::fs::write(
        baked::bake_file_path(&level_path),
        r#"{"format": 9, "scenes": []}"#,
    )
    .unwrap();
    let e = baked::load(&mut level("baked"), &level_path).unwrap_err();
    assert!(e.to_string().contains("format 9"), "{e}");
    // No bake file: nothing attached, no error.
    std::fs::remove_file(baked::bake_file_path(&level_path)).unwrap();
    let mut plain = level("baked");
    assert!(baked::load(&mut plain, &level_path).unwrap().is_empty());
    assert!(plain.scenes[0].lightmap.is_none());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn probes_add_baked_lights_exactly_and_know_when_they_are_buried() {
    let probe = |mode: &str, at: Vec3| {
        let asset = level(mode);
        let built = from_scene(&asset, &asset.scenes[0], Vec3::ZERO).unwrap();
        built.scene.probe(at, 512, 7, 0, &Default::default())
    };
    let above = Vec3::new(-1.0, 0.5, 0.0);
    let (baked, mixed) = (probe("baked", above), probe("mixed", above));
    // Same seed, same paths (a mixed light still lights every bounce): the difference is the
    // baked sun's delta lobe alone, 2 lux from straight up, E × Y_i(+Y).
    let y = engine_core::sh::sh_basis(Vec3::Y);
    for (i, y) in y.iter().enumerate() {
        let d = baked.radiance[i] - mixed.radiance[i];
        assert!(
            (d - Vec3::splat(2.0 * y)).abs().max_element() < 1e-4,
            "{i}: {d}"
        );
    }
    // The floor lit by the sun bounces into the lower half: c0 above zero in both.
    assert!(mixed.radiance[0].x > 0.0);
    // Above the floor: front faces only. Half a metre under it the 4 × 2 m floor's back
    // fills 0.320 of the sphere (the rectangle's solid angle, Σ atan(ab / (d √(a² + b² + d²)))
    // over the four quarters about the foot point, over 4π).
    assert!(baked.valid() && baked.back_faces == 0.0);
    let under = probe("baked", Vec3::new(-1.0, -0.5, 0.0));
    assert!(!under.valid(), "{}", under.back_faces);
    assert!(
        (under.back_faces - 0.320).abs() < 0.06,
        "{}",
        under.back_faces
    );
}

#[test]
fn the_probe_grid_covers_the_static_bounds_within_its_budget() {
    use engine_bake::baked::probe_grid_spec;
    // A 4 × 0 × 2 m floor, 1 m apart: grown to 5 × 1 × 3, so 5 × 2 × 3 probes centred on it,
    // a layer half a metre above and one below.
    let g = probe_grid_spec(
        Vec3::new(-2.0, 0.0, -1.0),
        Vec3::new(2.0, 0.0, 1.0),
        1.0,
        1000,
    )
    .unwrap();
    assert_eq!(g.counts.to_array(), [5, 2, 3]);
    assert_eq!(g.spacing, Vec3::ONE);
    assert_eq!(g.origin, Vec3::new(-2.0, -0.5, -1.0));
    // A 100 m cube at 1 m would be 101³: the spacing grows until at most 5,000 remain, and the
    // grid still spans the box.
    let big = probe_grid_spec(Vec3::ZERO, Vec3::splat(100.0), 1.0, 5000).unwrap();
    let n = big.counts.x * big.counts.y * big.counts.z;
    assert!(n <= 5000 && n > 1000, "{n}");
    let far = big.origin + big.spacing * (big.counts - engine_core::math::UVec3::ONE).as_vec3();
    assert!(big.origin.max_element() <= 0.0 && far.min_element() >= 100.0);
    // Nothing to cover, or no spacing: none.
    assert!(probe_grid_spec(Vec3::ONE, Vec3::ZERO, 1.0, 100).is_none());
    assert!(probe_grid_spec(Vec3::ZERO, Vec3::ONE, 0.0, 100).is_none());
    assert!(probe_grid_spec(Vec3::ZERO, Vec3::splat(f32::NAN), 1.0, 100).is_none());
}

#[test]
fn a_generators_glow_is_not_baked() {
    // The first floor glows; the sun is real time (not baked): the glow is the only light.
    let glowing = |generator: bool| {
        let mut asset = level("realtime");
        asset.materials.push(Material {
            base_color: Vec4::new(0.5, 0.5, 0.5, 1.0),
            emissive: Vec3::splat(2.0),
            ..Default::default()
        });
        let m = asset.materials.len() - 1;
        let mesh = asset.scenes[0].nodes[0].mesh.unwrap();
        asset.meshes[mesh].primitives[0].material = Some(m);
        if generator {
            asset.scenes[0].nodes[0].extras = Some(serde_json::json!({"generator": {}}));
        }
        let built = from_scene(&asset, &asset.scenes[0], Vec3::ZERO).unwrap();
        // Half a metre above the glowing floor, facing it.
        built
            .scene
            .irradiance(
                Vec3::new(-1.0, 0.5, 0.0),
                Vec3::NEG_Y,
                64,
                1,
                0,
                &Default::default(),
            )
            .mean
    };
    assert!(glowing(false).x > 1.0, "{}", glowing(false));
    // A generator switches its glow at run time: nothing of it is baked.
    assert_eq!(glowing(true), Vec3::ZERO);
}

#[test]
fn bounced_light_takes_the_textures_colour_where_it_lands() {
    // A 2 m floor whose base map is red on its left half and green on its right (16 × 1,
    // sRGB), under an open sky of radiance 1: a point 2 cm above each half, facing down, sees
    // its own half's colour (the texture's mean would give both the same yellow).
    let mut b = SceneBuilder::new("painted");
    let mut pixels = Vec::new();
    for x in 0..16 {
        pixels.extend_from_slice(if x < 8 {
            &[255, 0, 0, 255]
        } else {
            &[0, 255, 0, 255]
        });
    }
    let tex = b.texture(
        engine_core::scene::Image {
            source: "halves".into(),
            width: 16,
            height: 1,
            pixels,
        },
        engine_core::scene::TextureUse::BaseColor,
    );
    let m = b.material(Material {
        base_color: Vec4::ONE,
        base_texture: Some(tex),
        ..Default::default()
    });
    let g = b.mesh(ground(2.0), Some(m));
    b.node(Some(g), Mat4::IDENTITY);
    let asset = b.build();
    let built = from_scene(&asset, &asset.scenes[0], Vec3::ONE).unwrap();
    let at = |x: f32| {
        built
            .scene
            .irradiance(
                Vec3::new(x, 0.02, 0.0),
                Vec3::NEG_Y,
                256,
                1,
                0,
                &Default::default(),
            )
            .mean
    };
    let (left, right) = (at(-0.5), at(0.5));
    assert!(left.x > 5.0 * left.y && left.x > 2.0, "{left}");
    assert!(right.y > 5.0 * right.x && right.y > 2.0, "{right}");
    assert!(left.z < 0.1 && right.z < 0.1, "{left} {right}");
}

/// Occlusion probes and the mask's rule for a point light (`mask_visibility`): above the
/// floor a probe sees a light above it (1), under the floor it does not (0), and beyond the
/// light's range it keeps 1 whatever lies between; a sun sharing no channel keeps its own.
#[test]
fn occlusion_probes_see_point_lights_within_their_range_only() {
    let asset = level("mixed");
    let built = from_scene(&asset, &asset.scenes[0], Vec3::ZERO).unwrap();
    let point = engine_bake::MaskLight {
        channel: 3,
        source: engine_bake::MaskSource::Local {
            position: Vec3::new(-1.0, 2.0, 0.0),
            range: Some(3.0),
        },
    };
    let sun = engine_bake::MaskLight {
        channel: 0,
        source: engine_bake::MaskSource::Directional {
            direction: Vec3::NEG_Y,
        },
    };
    // Probes at x = −1, y = −0.5 and 0.5, z = 0 (under and over the first floor), and far
    // out at x = −1, y = −0.5, z = 4: 4.7 m from the light, beyond its range.
    let probe = || built.scene.probe(Vec3::ZERO, 1, 1, 0, &Default::default());
    let grid = |origin: Vec3, counts: engine_core::math::UVec3| engine_bake::ProbeGrid {
        origin,
        spacing: Vec3::ONE,
        counts,
        probes: (0..counts.x * counts.y * counts.z)
            .map(|_| probe())
            .collect(),
    };
    let near = grid(
        Vec3::new(-1.0, -0.5, 0.0),
        engine_core::math::UVec3::new(1, 2, 1),
    );
    let o = baked::probe_occlusion(&built.scene, &near, &[point, sun]);
    assert_eq!(o, vec![[0.0, 1.0, 1.0, 0.0], [1.0, 1.0, 1.0, 1.0]]);
    let far = grid(Vec3::new(-1.0, -0.5, 4.0), engine_core::math::UVec3::ONE);
    let o = baked::probe_occlusion(&built.scene, &far, &[point]);
    assert_eq!(
        o,
        vec![[1.0; 4]],
        "beyond the range the point light has no say"
    );
    // The same rule at a floor point, facing up and facing down.
    let p = Vec3::new(-1.0, 0.0, 0.0);
    assert_eq!(built.scene.mask_visibility(p, Vec3::Y, &point), Some(true));
    assert_eq!(
        built.scene.mask_visibility(p, Vec3::NEG_Y, &point),
        Some(false)
    );
    let out = Vec3::new(-1.0, 0.0, 3.5);
    assert_eq!(built.scene.mask_visibility(out, Vec3::Y, &point), None);
}

/// Cut-outs (alpha mode MASK) let light through where the renderer discards: a board 1 m over
/// a floor under a sun straight down, its base map's alpha 0 on the left half and 1 on the
/// right (cutoff 0.5): the floor under the left half gets the sun's 3 lux, under the right
/// none; the same board opaque shadows both. Without a map the base colour's alpha decides.
#[test]
fn cut_out_texels_let_light_through() {
    let build = |mode: engine_core::scene::AlphaMode, textured: bool, alpha: f32| {
        let mut b = SceneBuilder::new("grate");
        let mut pixels = Vec::new();
        for x in 0..16 {
            pixels.extend_from_slice(&[40, 40, 40, if x < 8 { 0 } else { 255 }]);
        }
        let tex = b.texture(
            engine_core::scene::Image {
                source: "half-cut".into(),
                width: 16,
                height: 1,
                pixels,
            },
            engine_core::scene::TextureUse::BaseColor,
        );
        let floor = b.material(Material {
            base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
            ..Default::default()
        });
        let board = b.material(Material {
            base_color: Vec4::new(1.0, 1.0, 1.0, alpha),
            base_texture: textured.then_some(tex),
            alpha_mode: mode,
            alpha_cutoff: 0.5,
            ..Default::default()
        });
        let f = b.mesh(ground(4.0), Some(floor));
        b.node(Some(f), Mat4::IDENTITY);
        let g = b.mesh(ground(2.0), Some(board));
        b.node(Some(g), Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0)));
        b.sun(Vec3::NEG_Y, 3.0, Some(serde_json::json!({"mode": "baked"})));
        let asset = b.build();
        from_scene(&asset, &asset.scenes[0], Vec3::ZERO)
            .unwrap()
            .scene
    };
    let under =
        |scene: &engine_bake::BakeScene, x: f32| scene.direct(Vec3::new(x, 0.0, 0.0), Vec3::Y).x;
    use engine_core::scene::AlphaMode::{Mask, Opaque};
    let cut = build(Mask, true, 1.0);
    assert!(
        (under(&cut, -0.5) - 3.0).abs() < 1e-5,
        "{}",
        under(&cut, -0.5)
    );
    assert_eq!(under(&cut, 0.5), 0.0);
    // Rays along the floor's normal cross the cut-out half only.
    assert!(cut.sees_along(Vec3::new(-0.5, 0.0, 0.0), Vec3::Y, Vec3::Y));
    assert!(!cut.sees_along(Vec3::new(0.5, 0.0, 0.0), Vec3::Y, Vec3::Y));
    let opaque = build(Opaque, true, 1.0);
    assert_eq!((under(&opaque, -0.5), under(&opaque, 0.5)), (0.0, 0.0));
    // Untextured: alpha 0.2 under the cutoff is not there, 0.8 is.
    let faint = build(Mask, false, 0.2);
    assert!((under(&faint, 0.5) - 3.0).abs() < 1e-5);
    let solid = build(Mask, false, 0.8);
    assert_eq!(under(&solid, -0.5), 0.0);
}
