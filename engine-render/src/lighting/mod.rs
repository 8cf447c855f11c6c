//! The light of a frame (today one directional light and L2 SH ambient; point and spot
//! lights, shadows and baked GI come as files here) and the CPU reference of the Lit BRDF.

pub mod brdf;
pub mod punctual;
pub mod shadow_units;
pub mod tiles;

use engine_core::math::Vec3;
use engine_core::scene::{Scene, SceneAsset};

use brdf::{AmbientSh, DirectionalLight};

/// The light of a frame: one directional light and the ambient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    pub sun: Option<DirectionalLight>,
    pub ambient: AmbientSh,
}

/// The ambient radiance of scenes that do not say (issue "Vulkan render foundation").
pub const DEFAULT_AMBIENT: f32 = 0.1;

impl Lighting {
    /// The scene's first directional light (shining along its node's -Z), else the default
    /// sun; ambient 0.1 either way (glTF has no ambient). Point and spot lights are not drawn
    /// yet (they come with the lights and shadows work).
    pub fn from_scene(asset: &SceneAsset, scene: &Scene) -> Lighting {
        let mut any_light = false;
        let mut sun = None;
        for node in &scene.nodes {
            let Some(light) = node.light.and_then(|l| asset.lights.get(l)) else {
                continue;
            };
            any_light = true;
            if sun.is_none() && light.kind == engine_core::scene::LightKind::Directional {
                let dir = node.world.transform_vector3(-Vec3::Z).normalize_or_zero();
                if dir != Vec3::ZERO {
                    sun = Some(DirectionalLight {
                        direction: dir,
                        color: Vec3::from(light.color),
                        intensity: light.intensity,
                    });
                }
            }
        }
        Lighting {
            sun: if any_light {
                sun
            } else {
                Some(DirectionalLight::default_sun())
            },
            ambient: AmbientSh::constant(Vec3::splat(DEFAULT_AMBIENT)),
        }
    }
}
