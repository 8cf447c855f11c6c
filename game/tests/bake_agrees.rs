//! The baker and the renderer read a level's lights the same way: for the Blender level's sun,
//! point and spot lights (Blender's physical glTF units), the baker's direct irradiance at
//! random points and normals equals the renderer's own light model — its directional lights
//! (`Lighting::from_scene`) and punctual lights (`lights_of`, `PunctualLight::attenuation`)
//! times colour × intensity × cos. The geometry is left out of the bake scene so that no
//! shadow intervenes: what is compared is units, directions, cones and ranges.

use engine_bake::scene::from_scene;
use engine_core::math::Vec3;

#[test]
fn baked_direct_light_equals_the_renderers_light_model() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../test-assets/blender/blender_level.gltf");
    let mut asset = engine_core::gltf::load_file(&path).unwrap();
    let k = asset.default_scene.unwrap_or(0);
    let lighting = engine_render::Lighting::from_scene(&asset, &asset.scenes[k]).unwrap();
    let punctual = engine_render::lighting::punctual::lights_of(&asset, &asset.scenes[k]).unwrap();
    assert!(
        lighting.sun.is_some() && punctual.len() >= 2,
        "the level's sun, point and spot"
    );
    // No geometry: no shadows.
    for n in &mut asset.scenes[k].nodes {
        n.mesh = None;
    }
    let built = from_scene(&asset, &asset.scenes[k], Vec3::ZERO).unwrap();
    let suns = std::iter::once(lighting.sun)
        .chain(lighting.more_suns)
        .flatten()
        .collect::<Vec<_>>();
    let mut rng = engine_bake::Pcg32::new(3, 3);
    let mut r = || rng.next_f32() * 2.0 - 1.0;
    let mut compared = 0;
    for _ in 0..500 {
        let p = Vec3::new(r() * 12.0, r() * 3.0 + 1.0, r() * 12.0);
        let Some(n) = Vec3::new(r(), r(), r()).try_normalize() else {
            continue;
        };
        let mut want = Vec3::ZERO;
        for s in &suns {
            want += s.color * s.intensity * n.dot(-s.direction.normalize()).max(0.0);
        }
        for l in &punctual {
            let to = (l.position - p).normalize();
            want += l.color * l.intensity * l.attenuation(p) * n.dot(to).max(0.0);
        }
        let got = built.scene.direct(p, n);
        let scale = want.max_element().max(1e-3);
        assert!(
            (got - want).abs().max_element() <= 1e-3 * scale,
            "at {p} facing {n}: baked {got}, renderer {want}"
        );
        compared += (want.max_element() > 0.0) as u32;
    }
    assert!(compared > 300, "{compared} lit samples");
}
