//! A bake scene from an imported glTF scene: every mesh instance's triangles in world space,
//! a surface per triangle from its material, the scene's `KHR_lights_punctual` lights.
//!
//! Albedo: the base colour factor times the base colour texture's mean linear colour (a
//! texture's detail is finer than a lightmap texel, and bounced light averages it anyway; a
//! per-texel lookup through TEXCOORD_0 would be exact, and is not built). Emission: the
//! material's linear emission (factor × strength). Unlit and transparent materials are
//! surfaces like the others. Lights: a directional light's illuminance is colour × intensity
//! (lux) along the node's −Z; point and spot lights colour × intensity (candela) at the node,
//! spots along −Z, with their range — the units and conventions the renderer uses.

use engine_core::image::srgb_to_linear;
use engine_core::math::{Vec3, Vec4};
use engine_core::scene::{LightKind, Scene, SceneAsset};

use crate::{BakeError, BakeScene, Light, Surface};

/// What `from_scene` built: the scene and, per triangle, where it came from.
pub struct FromScene {
    pub scene: BakeScene,
    /// World-space triangles, in the order of the scene's surfaces.
    pub triangles: Vec<[Vec3; 3]>,
    /// Per triangle: (node, mesh, primitive, triangle index in the primitive).
    pub sources: Vec<(usize, usize, usize, u32)>,
}

/// The mean linear RGB of a texture's image (white for a reference that names nothing).
fn mean_colour(asset: &SceneAsset, texture: usize) -> Vec3 {
    let Some(image) = asset
        .textures
        .get(texture)
        .and_then(|t| asset.images.get(t.image))
    else {
        return Vec3::ONE;
    };
    let mut sum = [0.0f64; 3];
    let n = image.pixels.len() / 4;
    if n == 0 {
        return Vec3::ONE;
    }
    for px in image.pixels.chunks_exact(4) {
        for (s, &c) in sum.iter_mut().zip(px) {
            *s += srgb_to_linear(c as f32 / 255.0) as f64;
        }
    }
    Vec3::new(
        (sum[0] / n as f64) as f32,
        (sum[1] / n as f64) as f32,
        (sum[2] / n as f64) as f32,
    )
}

/// Builds the bake scene of `scene` under a constant `sky`.
pub fn from_scene(asset: &SceneAsset, scene: &Scene, sky: Vec3) -> Result<FromScene, BakeError> {
    let default = engine_core::scene::Material::default();
    let mut triangles = Vec::new();
    let mut surfaces = Vec::new();
    let mut sources = Vec::new();
    for (ni, node) in scene.nodes.iter().enumerate() {
        let Some((mi, mesh)) = node.mesh.and_then(|m| asset.meshes.get(m).map(|x| (m, x))) else {
            continue;
        };
        for (pi, p) in mesh.primitives.iter().enumerate() {
            let m = p
                .material
                .and_then(|m| asset.materials.get(m))
                .unwrap_or(&default);
            let base: Vec4 = m.base_color;
            let tex = m
                .base_texture
                .map_or(Vec3::ONE, |t| mean_colour(asset, t.texture));
            let surface = Surface {
                albedo: (base.truncate() * tex).clamp(Vec3::ZERO, Vec3::ONE),
                emission: m.emissive.max(Vec3::ZERO),
            };
            for (k, t) in p.indices.chunks_exact(3).enumerate() {
                let corner = |i: u32| {
                    p.positions
                        .get(i as usize)
                        .map_or(Vec3::NAN, |v| node.world.transform_point3(*v))
                };
                triangles.push([corner(t[0]), corner(t[1]), corner(t[2])]);
                surfaces.push(surface);
                sources.push((ni, mi, pi, k as u32));
            }
        }
    }
    let mut lights = Vec::new();
    for node in &scene.nodes {
        let Some(l) = node.light.and_then(|l| asset.lights.get(l)) else {
            continue;
        };
        let colour = Vec3::from_array(l.color) * l.intensity;
        let position = node.world.transform_point3(Vec3::ZERO);
        let forward = node
            .world
            .transform_vector3(Vec3::NEG_Z)
            .normalize_or_zero();
        lights.push(match l.kind {
            LightKind::Directional => Light::Directional {
                direction: forward,
                illuminance: colour,
            },
            LightKind::Point => Light::Point {
                position,
                intensity: colour,
                range: l.range,
            },
            LightKind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => Light::Spot {
                position,
                direction: forward,
                intensity: colour,
                range: l.range,
                inner: inner_cone_angle,
                outer: outer_cone_angle,
            },
        });
    }
    let scene = BakeScene::new(triangles.clone(), surfaces, sky)?.with_lights(lights)?;
    Ok(FromScene {
        scene,
        triangles,
        sources,
    })
}
