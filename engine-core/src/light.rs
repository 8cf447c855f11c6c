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

/// The shadow-mask channels of a scene's mixed directional lights (docs/baking.md, "Shadow
/// mask"): in node order, the first three directional lights whose mode is mixed get channels
/// 0 to 2 (red, green, blue; alpha is the atlas's coverage) — the baker bakes their occlusion
/// into those channels and the renderer reads them for the same lights. Pairs of (node
/// index, channel).
pub fn mask_channels(
    asset: &crate::scene::SceneAsset,
    scene: &crate::scene::Scene,
) -> Vec<(crate::scene::NodeId, u8)> {
    let mut out = Vec::new();
    for (i, node) in scene.nodes.iter().enumerate() {
        let Some(light) = node.light.and_then(|l| asset.lights.get(l)) else {
            continue;
        };
        let mixed = LightMode::from_extras(node.extras.as_ref()) == Ok(LightMode::Mixed);
        if light.kind == crate::scene::LightKind::Directional && mixed && out.len() < 3 {
            out.push((i, out.len() as u8));
        }
    }
    out
}
