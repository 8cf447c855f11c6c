//! The attenuation of punctual lights (design §3), shared by the renderer (which evaluates it
//! per pixel, with the per-light constants precomputed) and the light baker (which must light a
//! texel exactly as the renderer lights a pixel).
//!
//! Distance attenuation: `1 / max(d², MIN_DISTANCE²)` (candela → lux at `d`) times the range fade
//! `max(0, 1 − (d²/r²)²)²`; no range: the inverse square alone. Spot falloff:
//! `saturate((cos θ − cos outer) / (cos inner − cos outer))²` with θ the angle from the cone's
//! axis and glTF's half angles.

/// Distances below this (metres) count as this: a light on a surface does not divide by zero.
pub const MIN_DISTANCE: f32 = 0.01;

/// The smallest `cos inner − cos outer` the falloff divides by: equal angles are a hard edge.
pub const MIN_CONE_WIDTH: f32 = 1e-4;

/// `1 / max(d², MIN_DISTANCE²) × max(0, 1 − (d² × inv_r2)²)²` (`inv_r2` = 1 / range², 0 for an
/// infinite range).
pub fn distance_attenuation(d2: f32, inv_r2: f32) -> f32 {
    let inverse_square = 1.0 / d2.max(MIN_DISTANCE * MIN_DISTANCE);
    let x = d2 * inv_r2;
    let fade = (1.0 - x * x).max(0.0);
    inverse_square * fade * fade
}

/// `(scale, offset)` of a spot cone (half angles `inner`, `outer` in radians) such that the
/// falloff is `saturate(cos θ × scale + offset)²`.
pub fn cone_scale_offset(inner: f32, outer: f32) -> (f32, f32) {
    let (ci, co) = (inner.cos(), outer.cos());
    let scale = 1.0 / (ci - co).max(MIN_CONE_WIDTH);
    (scale, -co * scale)
}

/// `saturate(cos θ × scale + offset)²`.
pub fn spot_falloff(cos: f32, scale: f32, offset: f32) -> f32 {
    let t = (cos * scale + offset).clamp(0.0, 1.0);
    t * t
}

/// How a light's contribution is produced (light node `extras.mode`; docs/baking.md): the
/// source's Realtime / Mixed / Baked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LightMode {
    /// Drawn each frame; the baker leaves it out (no bounced light from it).
    Realtime,
    /// Direct light drawn each frame (with real-time shadows); its bounced light baked.
    #[default]
    Mixed,
    /// Direct and bounced light baked: once the scene has baked light (a lightmap or probes),
    /// it costs nothing at run time (until then it is drawn as a real-time light, so an
    /// unbaked level is not dark).
    Baked,
}

impl LightMode {
    /// The mode in a light node's `extras` (`"mode": "realtime" | "mixed" | "baked"`; Mixed
    /// when absent). Anything else is an error saying what is allowed.
    pub fn from_extras(extras: Option<&serde_json::Value>) -> Result<LightMode, String> {
        match extras.and_then(|e| e.get("mode")) {
            None => Ok(LightMode::Mixed),
            Some(v) => match v.as_str() {
                Some("realtime") => Ok(LightMode::Realtime),
                Some("mixed") => Ok(LightMode::Mixed),
                Some("baked") => Ok(LightMode::Baked),
                _ => Err(format!(
                    "mode: {v} is not one of \"realtime\", \"mixed\", \"baked\""
                )),
            },
        }
    }
}

/// How a mixed light's baked shadows combine with its real-time ones (light node
/// `extras.shadow_mask`; docs/baking.md "Shadow mask"): Unity's Distance Shadowmask and
/// Shadowmask modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MaskMode {
    /// Real-time shadows (static and dynamic casters) within the shadow distance, the baked
    /// mask beyond it.
    #[default]
    Distance,
    /// Static casters' shadows always from the mask (their real-time shadow maps draw only
    /// what moves), dynamic casters' in real time within the shadow distance.
    Always,
}

impl MaskMode {
    /// The mode in a light node's `extras` (`"shadow_mask": "distance" | "always"`; Distance
    /// when absent). Anything else is an error saying what is allowed.
    pub fn from_extras(extras: Option<&serde_json::Value>) -> Result<MaskMode, String> {
        match extras.and_then(|e| e.get("shadow_mask")) {
            None => Ok(MaskMode::Distance),
            Some(v) => match v.as_str() {
                Some("distance") => Ok(MaskMode::Distance),
                Some("always") => Ok(MaskMode::Always),
                _ => Err(format!(
                    "shadow_mask: {v} is not one of \"distance\", \"always\""
                )),
            },
        }
    }
}

/// The channels of a shadow mask (red, green, blue, alpha).
pub const MASK_CHANNELS: usize = 4;

/// Where a light of the shadow mask reaches: a sphere (a point or spot light's range), or
/// everywhere (a directional light, or a light without a finite range).
fn mask_reach(
    light: &crate::scene::Light,
    position: crate::math::Vec3,
) -> Option<(crate::math::Vec3, f32)> {
    match (light.kind, light.range) {
        (crate::scene::LightKind::Directional, _) => None,
        (_, Some(r)) if r.is_finite() && position.is_finite() => Some((position, r.max(0.0))),
        _ => None,
    }
}

/// The shadow-mask channels of a scene's mixed lights (docs/baking.md, "Shadow mask"), the
/// one rule the baker and the renderer share. In node order, every light whose mode is mixed
/// and whose shadows are not `"none"` takes the lowest of the four channels (red, green,
/// blue, alpha) that no earlier light it overlaps holds — so that no texel is reached by two
/// lights of one channel, the way Unity assigns them. A directional light, or a point or spot
/// light without a finite range, overlaps every light; point and spot lights overlap when
/// their range spheres meet. A light left without a channel (a fifth overlapping one) gets
/// no baked shadows: its shadows are real time only. Pairs of (node index, channel).
pub fn mask_channels(
    asset: &crate::scene::SceneAsset,
    scene: &crate::scene::Scene,
) -> Vec<(crate::scene::NodeId, u8)> {
    assign_channels(asset, scene).0
}

/// The mixed, shadowed lights [`mask_channels`] leaves without a channel (each overlaps four
/// that hold one): their shadows are real time only (`game bake` names them).
pub fn unmasked_lights(
    asset: &crate::scene::SceneAsset,
    scene: &crate::scene::Scene,
) -> Vec<crate::scene::NodeId> {
    assign_channels(asset, scene).1
}

/// [`mask_channels`] and [`unmasked_lights`] at once.
fn assign_channels(
    asset: &crate::scene::SceneAsset,
    scene: &crate::scene::Scene,
) -> (Vec<(crate::scene::NodeId, u8)>, Vec<crate::scene::NodeId>) {
    let mut out: Vec<(crate::scene::NodeId, u8)> = Vec::new();
    let mut left = Vec::new();
    let mut reach: Vec<Option<(crate::math::Vec3, f32)>> = Vec::new();
    for (i, node) in scene.nodes.iter().enumerate() {
        let Some(light) = node.light.and_then(|l| asset.lights.get(l)) else {
            continue;
        };
        let extras = node.extras.as_ref();
        let mixed = LightMode::from_extras(extras) == Ok(LightMode::Mixed);
        let unshadowed = extras
            .and_then(|e| e.get("shadows"))
            .is_some_and(|v| v.as_str() == Some("none"));
        if !mixed || unshadowed {
            continue;
        }
        let mine = mask_reach(light, node.world.w_axis.truncate());
        let overlaps = |other: &Option<(crate::math::Vec3, f32)>| match (mine, other) {
            (Some((a, ra)), Some((b, rb))) => a.distance(*b) < ra + rb,
            _ => true,
        };
        let taken: Vec<u8> = out
            .iter()
            .zip(&reach)
            .filter(|(_, r)| overlaps(r))
            .map(|((_, c), _)| *c)
            .collect();
        match (0..MASK_CHANNELS as u8).find(|c| !taken.contains(c)) {
            Some(c) => {
                out.push((i, c));
                reach.push(mine);
            }
            None => left.push(i),
        }
    }
    (out, left)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat4, Vec3};
    use crate::scene::{Light, LightKind, Node, Scene, SceneAsset};

    fn scene_of(
        lights: &[(LightKind, Option<f32>, Vec3, serde_json::Value)],
    ) -> (SceneAsset, Scene) {
        let mut asset = SceneAsset::default();
        let mut scene = Scene::default();
        for (k, (kind, range, at, extras)) in lights.iter().enumerate() {
            asset.lights.push(Light {
                name: None,
                kind: *kind,
                color: [1.0; 3],
                intensity: 1.0,
                range: *range,
            });
            let world = Mat4::from_translation(*at);
            scene.nodes.push(Node {
                name: None,
                guid: crate::guid::Guid(k as u128 + 1),
                gltf_index: k,
                parent: None,
                children: Vec::new(),
                transform: crate::math::Transform {
                    translation: *at,
                    ..Default::default()
                },
                local: world,
                world,
                mesh: None,
                camera: None,
                light: Some(k),
                extras: (!extras.is_null()).then(|| extras.clone()),
            });
        }
        (asset, scene)
    }

    /// Every pair of lights whose reaches meet holds different channels (brute force over the
    /// pairs); lights far apart share one; a fifth overlapping light, realtime and baked lights
    /// and unshadowed ones get none; suns and range-less lights overlap everything.
    #[test]
    fn mask_channels_never_share_a_channel_where_lights_overlap() {
        let point = LightKind::Point;
        let none = serde_json::Value::Null;
        // Six points 10 m apart with 3 m ranges: disjoint, all on channel 0.
        let far: Vec<_> = (0..6)
            .map(|k| {
                (
                    point,
                    Some(3.0),
                    Vec3::new(10.0 * k as f32, 0.0, 0.0),
                    none.clone(),
                )
            })
            .collect();
        let (a, s) = scene_of(&far);
        assert_eq!(
            mask_channels(&a, &s),
            (0..6).map(|k| (k, 0)).collect::<Vec<_>>()
        );
        // A 3 m spacing with 2 m ranges: neighbours overlap, every second one does not: two
        // channels alternate.
        let chain: Vec<_> = (0..6)
            .map(|k| {
                (
                    point,
                    Some(2.0),
                    Vec3::new(3.0 * k as f32, 0.0, 0.0),
                    none.clone(),
                )
            })
            .collect();
        let (a, s) = scene_of(&chain);
        let c = mask_channels(&a, &s);
        assert_eq!(
            c.iter().map(|x| x.1).collect::<Vec<_>>(),
            [0, 1, 0, 1, 0, 1]
        );
        // Five lights at one spot: four channels, the fifth left out.
        let pile: Vec<_> = (0..5)
            .map(|_| (point, Some(1.0), Vec3::ZERO, none.clone()))
            .collect();
        let (a, s) = scene_of(&pile);
        assert_eq!(mask_channels(&a, &s), vec![(0, 0), (1, 1), (2, 2), (3, 3)]);
        assert_eq!(unmasked_lights(&a, &s), vec![4]);
        // A sun overlaps everything: the far lights move to channel 1; a range-less point
        // light overlaps them all too.
        let mut mixed = vec![(LightKind::Directional, None, Vec3::ZERO, none.clone())];
        mixed.extend(far.iter().take(2).cloned());
        mixed.push((point, None, Vec3::new(1e4, 0.0, 0.0), none.clone()));
        let (a, s) = scene_of(&mixed);
        assert_eq!(mask_channels(&a, &s), vec![(0, 0), (1, 1), (2, 1), (3, 2)]);
        // A light at a position that is not finite (or with a negative or NaN range)
        // overlaps everything: it shares a channel with no one.
        let odd_place = [
            (
                point,
                Some(1.0),
                Vec3::new(f32::NAN, 0.0, 0.0),
                none.clone(),
            ),
            (point, Some(1.0), Vec3::new(50.0, 0.0, 0.0), none.clone()),
            (
                point,
                Some(f32::NAN),
                Vec3::new(-50.0, 0.0, 0.0),
                none.clone(),
            ),
            (point, Some(-3.0), Vec3::new(0.0, 50.0, 0.0), none.clone()),
        ];
        let (a, s) = scene_of(&odd_place);
        let c = mask_channels(&a, &s);
        assert_eq!(c[0], (0, 0));
        assert_eq!(
            c[1],
            (1, 1),
            "the far light may not share the NaN one's channel"
        );
        assert_eq!(c[2], (2, 2));
        // A negative range reaches nowhere: it overlaps only what covers everything (the NaN
        // ones), so it may share the far light's channel.
        assert_eq!(c[3], (3, 1));
        // Not mixed, or unshadowed: no channel, and it takes none from the others.
        let modes = [
            serde_json::json!({"mode": "realtime"}),
            serde_json::json!({"mode": "baked"}),
            serde_json::json!({"shadows": "none"}),
            serde_json::json!({"mode": "mixed", "shadow_mask": "always"}),
        ];
        let odd: Vec<_> = modes
            .iter()
            .map(|e| (point, Some(1.0), Vec3::ZERO, e.clone()))
            .collect();
        let (a, s) = scene_of(&odd);
        assert_eq!(mask_channels(&a, &s), vec![(3, 0)]);
        // Brute force over a random-ish cloud: overlapping pairs never share.
        let cloud: Vec<_> = (0..40)
            .map(|k| {
                let f = k as f32;
                let at = Vec3::new((f * 7.3) % 20.0, (f * 3.1) % 5.0, (f * 11.7) % 20.0);
                (point, Some(1.0 + (f * 0.37) % 3.0), at, none.clone())
            })
            .collect();
        let (a, s) = scene_of(&cloud);
        let c = mask_channels(&a, &s);
        for (x, &(i, ci)) in c.iter().enumerate() {
            for &(j, cj) in &c[x + 1..] {
                let (pi, ri) = (cloud[i].2, cloud[i].1.unwrap());
                let (pj, rj) = (cloud[j].2, cloud[j].1.unwrap());
                if pi.distance(pj) < ri + rj {
                    assert_ne!(ci, cj, "lights {i} and {j} overlap on channel {ci}");
                }
            }
        }
        assert!(
            c.len() > 20 && c.len() < 40,
            "{} of 40 got channels",
            c.len()
        );
    }

    #[test]
    fn mask_mode_reads_its_two_words_and_refuses_others() {
        let m = |v: serde_json::Value| MaskMode::from_extras(Some(&v));
        assert_eq!(MaskMode::from_extras(None), Ok(MaskMode::Distance));
        assert_eq!(
            m(serde_json::json!({"shadow_mask": "always"})),
            Ok(MaskMode::Always)
        );
        assert_eq!(
            m(serde_json::json!({"shadow_mask": "distance"})),
            Ok(MaskMode::Distance)
        );
        assert!(m(serde_json::json!({"shadow_mask": "Always"})).is_err());
        assert!(m(serde_json::json!({"shadow_mask": 1})).is_err());
    }
}
