//! The light of a frame — up to four directional lights, L2 SH ambient (this file), point and
//! spot lights (`punctual`), their screen tiles (`tiles`) and shadow units (`shadow_units`);
//! shadows and baked GI come as files here — and the CPU reference of the Lit BRDF (`brdf`).

pub mod brdf;
pub mod cascades;
pub mod punctual;
pub mod shadow_units;
pub mod tiles;

use engine_core::math::Vec3;
use engine_core::scene::{Scene, SceneAsset};

use brdf::{AmbientSh, DirectionalLight};
use punctual::{shadow_settings, LightError, ShadowSettings};

/// The most directional lights a frame draws (the sun and three more).
pub const MAX_DIRECTIONAL: usize = 4;

/// The light of a frame: up to four directional lights (`sun` first) and the ambient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    pub sun: Option<DirectionalLight>,
    /// The scene's second to fourth directional lights, in node order.
    pub more_suns: [Option<DirectionalLight>; MAX_DIRECTIONAL - 1],
    /// The directional lights' shadow settings: `[0]` the sun's, `[k + 1]` `more_suns[k]`'s.
    pub shadows: [ShadowSettings; MAX_DIRECTIONAL],
    pub ambient: AmbientSh,
    /// The directional lights' shadow-mask channels, in the same order: 1 + the channel of a
    /// mixed sun (`engine_core::light::mask_channels`), 0 for none. Lightmapped draws of a
    /// scene with a shadow mask read it beyond the shadow distance (docs/baking.md).
    pub mask_channels: [u32; MAX_DIRECTIONAL],
}

/// The ambient radiance of scenes that do not say (issue "Vulkan render foundation").
pub const DEFAULT_AMBIENT: f32 = 0.1;

impl Lighting {
    /// The scene's first four directional lights (each shining along its node's -Z, with the
    /// shadow settings of its node's extras: soft shadows unless they say otherwise), else
    /// the default sun, which casts no shadow; ambient 0.1 either way (glTF has no ambient).
    /// Point and spot lights are `punctual::lights_of`'s. A fifth directional light is not
    /// drawn.
    pub fn from_scene(asset: &SceneAsset, scene: &Scene) -> Result<Lighting, LightError> {
        let mut any_light = false;
        let mut suns: Vec<DirectionalLight> = Vec::new();
        let mut shadows = [ShadowSettings::none(); MAX_DIRECTIONAL];
        let channels = engine_core::light::mask_channels(asset, scene);
        let mut mask_channels = [0u32; MAX_DIRECTIONAL];
        for (i, node) in scene.nodes.iter().enumerate() {
            let Some(light) = node.light.and_then(|l| asset.lights.get(l)) else {
                continue;
            };
            any_light = true;
            let label = match &node.name {
                Some(n) => format!("{n:?} (#{i})"),
                None => format!("#{i}"),
            };
            // A baked sun of a baked scene is in the lightmap.
            if !punctual::drawn_in_real_time(scene, &label, node.extras.as_ref())? {
                continue;
            }
            if suns.len() < MAX_DIRECTIONAL
                && light.kind == engine_core::scene::LightKind::Directional
            {
                let dir = node.world.transform_vector3(-Vec3::Z).normalize_or_zero();
                if dir != Vec3::ZERO {
                    shadows[suns.len()] = shadow_settings(&label, node.extras.as_ref())?;
                    mask_channels[suns.len()] = channels
                        .iter()
                        .find(|(n, _)| *n == i)
                        .map_or(0, |(_, c)| *c as u32 + 1);
                    suns.push(DirectionalLight {
                        direction: dir,
                        color: Vec3::from(light.color),
                        intensity: light.intensity,
                    });
                }
            }
        }
        let mut more_suns = [None; MAX_DIRECTIONAL - 1];
        for (slot, s) in more_suns.iter_mut().zip(suns.iter().skip(1)) {
            *slot = Some(*s);
        }
        Ok(Lighting {
            sun: if any_light {
                suns.first().copied()
            } else {
                Some(DirectionalLight::default_sun())
            },
            more_suns,
            shadows,
            ambient: AmbientSh::constant(Vec3::splat(DEFAULT_AMBIENT)),
            mask_channels,
        })
    }
}
