//! A bake scene built from an imported scene: the white furnace built through the scene model
//! (a mesh, a material with emission and a base colour texture, a moved node) still holds
//! E / (1 − a) per channel with a the factor times the texture's mean linear colour, and a
//! glTF directional light pointing down lights a floor with colour × intensity lux.

use engine_bake::scene::from_scene;
use engine_bake::TraceSettings;
use engine_core::math::{Mat4, Quat, Vec3, Vec4};
use engine_core::procedural::{cuboid, ground, uniform_image, SceneBuilder};
use engine_core::scene::{Light, LightKind, Material, TextureUse};

#[test]
fn the_furnace_through_the_scene_model_uses_factor_times_texture_albedo() {
    let mut b = SceneBuilder::new("furnace");
    // sRGB 128 is linear 0.2158605; times the factor (1, 0.5, 1).
    let tex = b.texture(
        uniform_image("grey", 4, [128, 128, 128, 255]),
        TextureUse::BaseColor,
    );
    let e = Vec3::new(1.0, 0.5, 0.25);
    let m = b.material(Material {
        base_color: Vec4::new(1.0, 0.5, 1.0, 1.0),
        base_texture: Some(tex),
        emissive: e,
        ..Default::default()
    });
    let mesh = b.mesh(cuboid(Vec3::ONE), Some(m));
    let at = Vec3::new(10.0, -3.0, 2.0);
    b.node(Some(mesh), Mat4::from_translation(at));
    let asset = b.build();
    let built = from_scene(&asset, &asset.scenes[0], Vec3::ZERO).unwrap();
    assert_eq!(built.triangles.len(), 12);
    assert!(built.sources.iter().all(|s| s.0 == 0 && s.1 == mesh));
    let lin = 0.215_860_5f32;
    let albedo = Vec3::new(lin, 0.5 * lin, lin);
    let exact = e / (Vec3::ONE - albedo);
    let est = built.scene.radiance(
        at + Vec3::new(0.2, 0.1, -0.3),
        Vec3::X,
        20_000,
        4,
        &TraceSettings::default(),
    );
    for c in 0..3 {
        let (m, se, x) = (est.mean[c], est.standard_error[c], exact[c]);
        assert!(
            (m - x).abs() < 4.0 * se + 1e-5,
            "channel {c}: {m} vs {x} (se {se})"
        );
    }
}

#[test]
fn a_gltf_sun_pointing_down_lights_the_floor_with_its_lux() {
    let mut b = SceneBuilder::new("sun");
    let m = b.material(Material::default());
    let floor = b.mesh(ground(10.0), Some(m));
    b.node(Some(floor), Mat4::IDENTITY);
    // A node turned -90 degrees about X: its -Z points down.
    let sun = b.node(
        None,
        Mat4::from_quat(Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2)),
    );
    let mut asset = b.build();
    asset.lights.push(Light {
        name: Some("sun".into()),
        kind: LightKind::Directional,
        color: [1.0, 0.9, 0.8],
        intensity: 4.0,
        range: None,
    });
    asset.scenes[0].nodes[sun].light = Some(0);
    let built = from_scene(&asset, &asset.scenes[0], Vec3::ZERO).unwrap();
    let e = built.scene.direct(Vec3::new(1.0, 0.0, -2.0), Vec3::Y);
    let want = Vec3::new(4.0, 3.6, 3.2);
    assert!((e - want).abs().max_element() < 1e-5, "{e} vs {want}");
    // From below the floor, the sun is blocked by it.
    assert_eq!(
        built.scene.direct(Vec3::new(1.0, -0.5, -2.0), Vec3::Y),
        Vec3::ZERO
    );
}
