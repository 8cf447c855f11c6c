//! The light of a frame — up to four directional lights, L2 SH ambient (this file), point and
//! spot lights (`punctual`), their screen tiles (`tiles`) and shadow units (`shadow_units`);
//! shadows and baked GI come as files here — and the CPU reference of the Lit BRDF (`brdf`).

pub mod brdf;
pub mod cascades;
pub mod probe_volume;
pub mod punctual;
pub mod shadow_units;
pub mod tiles;

use engine_core::light::MaskMode;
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
    /// The directional lights' places in the scene's shadow mask, in the same order (`[0]`
    /// the sun's): set for a mixed light with a channel of a scene that has baked occlusion
    /// (a shadow mask or occlusion probes; docs/baking.md "Shadow mask").
    pub masks: [Option<LightMask>; MAX_DIRECTIONAL],
}

/// A mixed light's place in its scene's shadow mask (docs/baking.md, "Shadow mask"): its
/// channel (`engine_core::light::mask_channels`), how the baked shadows combine with the
/// real-time ones, and the scene whose bake holds them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LightMask {
    /// 0 red, 1 green, 2 blue, 3 alpha.
    pub channel: u8,
    pub mode: MaskMode,
    /// The renderer's slot of the scene the light was baked with: only that scene's mask and
    /// occlusion probes are read for it, and in Always mode only that scene's static casters
    /// leave its shadow maps. None (what `lights_of` and `Lighting::from_scene` give): any
    /// scene's — right for a renderer of one scene; a program drawing several baked scenes
    /// sets it to each light's own scene (the game does).
    pub scene: Option<crate::SceneId>,
}

impl LightMask {
    /// How the shaders read it (`mask_occlusion` in shaders/common/forward.wgsl): bits 0–2
    /// 1 + the channel, bit 3 Always mode, bits 4.. 1 + the scene's slot (0: any scene).
    pub fn code(&self) -> u32 {
        let owner = self.scene.map_or(0, |s| s.0 + 1);
        (self.channel.min(3) as u32 + 1)
            | (((self.mode == MaskMode::Always) as u32) << 3)
            | (owner << 4)
    }

    /// The mask of the light at node `node` of `scene`, if it has a channel and the scene
    /// baked occlusion for it; a bad `extras.shadow_mask` is an error naming the node.
    pub fn of(
        channels: &[(usize, u8)],
        scene: &Scene,
        node: usize,
        label: &str,
    ) -> Result<Option<LightMask>, LightError> {
        let extras = scene.nodes.get(node).and_then(|n| n.extras.as_ref());
        let mode = MaskMode::from_extras(extras).map_err(|problem| LightError::Setting {
            node: label.to_string(),
            field: "shadow_mask",
            problem,
        })?;
        let baked = scene
            .lightmap
            .as_ref()
            .is_some_and(|l| l.shadow_mask.is_some())
            || scene
                .probes
                .as_ref()
                .is_some_and(|p| !p.occlusion.is_empty());
        Ok(channels
            .iter()
            .find(|(n, _)| *n == node)
            .filter(|_| baked)
            .map(|&(_, channel)| LightMask {
                channel,
                mode,
                scene: None,
            }))
    }
}

/// The ambient radiance of scenes that do not say (issue "Vulkan render foundation").
pub const DEFAULT_AMBIENT: f32 = 0.1;

impl Lighting {
    /// Marks the directional lights' shadow masks as the scene's at the renderer's slot `id`
    /// (the scene this lighting came from; `LightMask::scene`).
    pub fn set_mask_scene(&mut self, id: crate::SceneId) {
        for m in self.masks.iter_mut().flatten() {
            m.scene = Some(id);
        }
    }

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
        let mut masks = [None; MAX_DIRECTIONAL];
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
                    masks[suns.len()] = LightMask::of(&channels, scene, i, &label)?;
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
            masks,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shaders' code: 1 + channel in bits 0–2, Always in bit 3, 1 + the scene's slot above.
    #[test]
    fn a_light_mask_packs_as_the_shaders_unpack_it() {
        let m = |channel, mode, scene: Option<u32>| LightMask {
            channel,
            mode,
            scene: scene.map(crate::frame::renderer::SceneId),
        };
        assert_eq!(m(0, MaskMode::Distance, None).code(), 1);
        let c = m(3, MaskMode::Always, Some(41)).code();
        assert_eq!((c & 7, (c >> 3) & 1, c >> 4), (4, 1, 42));
        // As the light record's colour.w carries it (shifted past the hard-shadow bit, in an
        // f32): exact.
        let slot = (1u32 << 18) - 2;
        let c = m(2, MaskMode::Distance, Some(slot)).code();
        let w = (1 | c << 1) as f32;
        assert_eq!((w as u32) >> 1, c);
    }
}
