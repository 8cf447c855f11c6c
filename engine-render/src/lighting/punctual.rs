//! Point and spot lights (`KHR_lights_punctual`) in world space, their per-light shadow
//! settings from the light node's `extras`, and the attenuation of design §3 on the CPU: what
//! the shader evaluates per pixel, with what can be precomputed (1/range², the spot cone's
//! scale and offset) done here once per light.
//!
//! Distance attenuation: `1 / max(d², MIN_DISTANCE²)` (candela → lux at `d`) times the range fade
//! `max(0, 1 − (d²/r²)²)²`; no range: the inverse square alone. Spot falloff:
//! `saturate((cos θ − cos outer) / (cos inner − cos outer))²` with θ the angle from the cone's
//! axis and glTF's half angles.

use engine_core::math::{Mat4, Vec3};
use engine_core::scene::{LightKind, Scene, SceneAsset};

// The formulas live in engine-core, shared with the light baker.
pub use engine_core::light::{distance_attenuation, spot_falloff, MIN_CONE_WIDTH, MIN_DISTANCE};

/// How a light casts shadows (`extras.shadows`; glTF has no shadow flag, and Blender-authored
/// levels must look right untouched, so lights cast soft shadows unless told otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShadowMode {
    None,
    Hard,
    #[default]
    Soft,
}

/// A light's shadow settings (`extras` of its node; docs/level-format.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowSettings {
    pub mode: ShadowMode,
    /// 0 (no shadow) ..= 1 (full shadow).
    pub strength: f32,
    /// Depth bias, in shadow-map texels.
    pub depth_bias: f32,
    /// Normal bias, in shadow-map texels.
    pub normal_bias: f32,
    /// Near plane of the light's shadow projection (metres).
    pub near_plane: f32,
}

impl ShadowSettings {
    /// No shadow (the other fields at their defaults).
    pub fn none() -> ShadowSettings {
        ShadowSettings {
            mode: ShadowMode::None,
            ..ShadowSettings::default()
        }
    }

    /// Whether it casts a shadow at all (a mode other than none and a strength above 0).
    pub fn casts(&self) -> bool {
        self.mode != ShadowMode::None && self.strength > 0.0
    }
}

impl Default for ShadowSettings {
    fn default() -> Self {
        ShadowSettings {
            mode: ShadowMode::Soft,
            strength: 1.0,
            depth_bias: 1.0,
            normal_bias: 1.0,
            near_plane: 0.1,
        }
    }
}

/// A light node's shadow settings that cannot be used: names the node and the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LightError {
    #[error("node {node}: extras.{field}: {problem}")]
    Setting {
        node: String,
        field: &'static str,
        problem: String,
    },
}

/// The cone of a spot light: half angles from its axis (radians), as glTF gives them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cone {
    pub inner: f32,
    pub outer: f32,
}

impl Cone {
    /// `(scale, offset)` with falloff = saturate(cos θ × scale + offset)²: precomputed per light.
    pub fn scale_offset(&self) -> (f32, f32) {
        engine_core::light::cone_scale_offset(self.inner, self.outer)
    }
}

/// A point or spot light of a scene, in world space.
#[derive(Debug, Clone, PartialEq)]
pub struct PunctualLight {
    /// The light node's index in its scene.
    pub node: usize,
    pub position: Vec3,
    /// Where a spot light shines (its node's −Z, unit); zero for a point light.
    pub direction: Vec3,
    /// Linear RGB.
    pub color: Vec3,
    /// Candela.
    pub intensity: f32,
    /// Metres; `None`: infinite (inverse square only).
    pub range: Option<f32>,
    pub cone: Option<Cone>,
    pub shadows: ShadowSettings,
    /// Its place in its scene's shadow mask (a mixed light of a baked scene; `LightMask::of`).
    pub mask: Option<super::LightMask>,
}

impl PunctualLight {
    /// How far it reaches: `None` for an infinite range (`range: None`, or +∞); 0 for a range
    /// that is not a positive number (0, negative, NaN: such a light lights nothing); else the
    /// range. Every use of the range goes through this.
    pub fn reach(&self) -> Option<f32> {
        match self.range {
            None => None,
            Some(r) if r == f32::INFINITY => None,
            Some(r) if r > 0.0 => Some(r),
            Some(_) => Some(0.0),
        }
    }

    /// Whether its range reaches some point of the box `min..max` (finite corners).
    pub fn reaches_box(&self, min: Vec3, max: Vec3) -> bool {
        let nearest = self.position.clamp(min, max);
        match self.reach() {
            Some(r) => nearest.distance_squared(self.position) < r * r,
            None => self.position.is_finite(),
        }
    }

    /// 1 / range² (0 for an infinite range), precomputed for the range fade.
    pub fn inv_range2(&self) -> f32 {
        match self.range {
            Some(r) if r > 0.0 && r.is_finite() => 1.0 / (r * r),
            _ => 0.0,
        }
    }

    /// The attenuation at `p`: distance × range fade × spot falloff (0 where the light does not
    /// reach; 0 for a non-finite point).
    pub fn attenuation(&self, p: Vec3) -> f32 {
        if self.reach() == Some(0.0) {
            return 0.0;
        }
        let to = p - self.position;
        let d2 = to.length_squared();
        if !d2.is_finite() {
            return 0.0;
        }
        let mut a = distance_attenuation(d2, self.inv_range2());
        if let Some(cone) = self.cone {
            let cos = if d2 > 0.0 {
                (to / d2.sqrt()).dot(self.direction)
            } else {
                1.0
            };
            let (scale, offset) = cone.scale_offset();
            a *= spot_falloff(cos, scale, offset);
        }
        a
    }

    /// The light's radiance factor at `p` (colour × candela × attenuation): the shader
    /// multiplies π × BRDF × cos by this / π, as for the sun (`DirectionalLight`).
    pub fn illuminance(&self, p: Vec3) -> Vec3 {
        self.color.max(Vec3::ZERO) * self.intensity.max(0.0) * self.attenuation(p)
    }

    /// The shadow units it asks for: a spot light 1, a point light 6 (cube faces); none without
    /// shadows.
    pub fn units(&self) -> u32 {
        match (self.shadows.mode, self.cone) {
            (ShadowMode::None, _) => 0,
            (_, Some(_)) => 1,
            (_, None) => 6,
        }
    }
}

/// The most point and spot lights a frame draws (a draw's list holds 8-bit indices); lights
/// beyond are not drawn.
pub const MAX_LIGHTS: usize = 256;

/// One light as the Lit shader reads it (`LightData` in shaders/lit.wgsl; checked against
/// naga's reflection by tests/gpu_layouts.rs).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LightData {
    /// xyz position, w 1 / range² (0: infinite range).
    pub position: [f32; 4],
    /// rgb colour × candela / π, w (an integer) bit 0 hard shadows, bits 1.. its shadow-mask
    /// code (`LightMask::code`; 0: none).
    pub color: [f32; 4],
    /// xyz where a spot shines, w the falloff's scale (0 for a point light).
    pub direction: [f32; 4],
    /// x the falloff's offset (1 for a point light: full strength everywhere); y 1 + its first
    /// shadow unit (0: no unit this frame), z its unit count (the renderer fills y and z for
    /// the lights that got units), w its shadow strength (for its units and its mask).
    pub spot: [f32; 4],
}

impl PunctualLight {
    /// What the shader reads, with the per-light precomputation done.
    pub fn gpu(&self) -> LightData {
        let i = if self.intensity.is_finite() {
            self.intensity.max(0.0)
        } else {
            0.0
        };
        let c = self.color.max(Vec3::ZERO) * (i / std::f32::consts::PI);
        let (scale, offset) = self.cone.map_or((0.0, 1.0), |c| c.scale_offset());
        let hard = (self.shadows.mode == ShadowMode::Hard) as u32;
        let mask = self.mask.map_or(0, |m| m.code());
        LightData {
            position: self.position.extend(self.inv_range2()).to_array(),
            color: c.extend((hard | mask << 1) as f32).to_array(),
            direction: self.direction.extend(scale).to_array(),
            spot: [offset, 0.0, 0.0, self.shadows.strength.clamp(0.0, 1.0)],
        }
    }
}

/// Whether a light node is drawn in real time: every light but a baked one (`extras.mode`
/// "baked") of a scene that has baked light (a lightmap or probes: docs/baking.md) — that one's light is in the
/// lightmap and costs nothing at run time. A bad mode is an error naming the node.
pub fn drawn_in_real_time(
    scene: &Scene,
    label: &str,
    extras: Option<&serde_json::Value>,
) -> Result<bool, LightError> {
    let mode = engine_core::light::LightMode::from_extras(extras).map_err(|problem| {
        LightError::Setting {
            node: label.to_string(),
            field: "mode",
            problem,
        }
    })?;
    let baked = scene.lightmap.is_some() || scene.probes.is_some();
    Ok(!(mode == engine_core::light::LightMode::Baked && baked))
}

/// The scene's point and spot lights, in node order, with their shadow settings. Directional
/// lights are the sun (`Lighting::from_scene`). Baked lights of a baked scene are not there.
pub fn lights_of(asset: &SceneAsset, scene: &Scene) -> Result<Vec<PunctualLight>, LightError> {
    let mut out = Vec::new();
    let channels = engine_core::light::mask_channels(asset, scene);
    for (i, node) in scene.nodes.iter().enumerate() {
        let Some(light) = node.light.and_then(|l| asset.lights.get(l)) else {
            continue;
        };
        let label = match &node.name {
            Some(n) => format!("{n:?} (#{i})"),
            None => format!("#{i}"),
        };
        if !drawn_in_real_time(scene, &label, node.extras.as_ref())? {
            continue;
        }
        let cone = match light.kind {
            LightKind::Directional => continue,
            LightKind::Point => None,
            LightKind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => Some(Cone {
                inner: inner_cone_angle,
                outer: outer_cone_angle,
            }),
        };
        let world: Mat4 = node.world;
        let direction = if cone.is_some() {
            world.transform_vector3(-Vec3::Z).normalize_or_zero()
        } else {
            Vec3::ZERO
        };
        out.push(PunctualLight {
            node: i,
            position: world.w_axis.truncate(),
            direction,
            color: Vec3::from(light.color),
            intensity: light.intensity,
            range: light.range,
            cone,
            shadows: shadow_settings(&label, node.extras.as_ref())?,
            mask: super::LightMask::of(&channels, scene, i, &label)?,
        });
    }
    Ok(out)
}

/// Marks `lights` (one scene's, from `lights_of`) as that scene's, the renderer's slot `id`:
/// their shadow masks are then read only on its draws (`LightMask::scene`).
pub fn set_mask_scene(lights: &mut [PunctualLight], id: crate::SceneId) {
    for m in lights.iter_mut().filter_map(|l| l.mask.as_mut()) {
        m.scene = Some(id);
    }
}

/// Reads `shadows`, `shadow_strength`, `depth_bias`, `normal_bias`, `near_plane` from a light
/// node's extras (each optional; anything else in the extras is not ours and is left alone).
pub fn shadow_settings(
    node: &str,
    extras: Option<&serde_json::Value>,
) -> Result<ShadowSettings, LightError> {
    let mut s = ShadowSettings::default();
    let Some(extras) = extras else {
        return Ok(s);
    };
    let err = |field: &'static str, problem: String| LightError::Setting {
        node: node.to_string(),
        field,
        problem,
    };
    if let Some(v) = extras.get("shadows") {
        s.mode = match v.as_str() {
            Some("none") => ShadowMode::None,
            Some("hard") => ShadowMode::Hard,
            Some("soft") => ShadowMode::Soft,
            _ => {
                return Err(err(
                    "shadows",
                    format!("{v} is not one of \"none\", \"hard\", \"soft\""),
                ))
            }
        };
    }
    let number = |field: &'static str, ok: fn(f64) -> bool, rule: &str| match extras.get(field) {
        None => Ok(None),
        Some(v) => match v.as_f64() {
            Some(x) if ok(x) => Ok(Some(x as f32)),
            _ => Err(err(field, format!("{v} must be {rule}"))),
        },
    };
    if let Some(x) = number(
        "shadow_strength",
        |x| (0.0..=1.0).contains(&x),
        "a number in [0, 1]",
    )? {
        s.strength = x;
    }
    let bias = |x: f64| (0.0..=100.0).contains(&x);
    if let Some(x) = number("depth_bias", bias, "a number of texels in [0, 100]")? {
        s.depth_bias = x;
    }
    if let Some(x) = number("normal_bias", bias, "a number of texels in [0, 100]")? {
        s.normal_bias = x;
    }
    if let Some(x) = number(
        "near_plane",
        |x| x > 0.0 && x <= 1e4,
        "a distance in metres above 0 (at most 10000)",
    )? {
        s.near_plane = x;
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The formulas evaluated again in f64, written from design §3.
    fn reference(light: &PunctualLight, p: Vec3) -> f64 {
        let to = (p - light.position).as_dvec3();
        let d2 = to.length_squared();
        let mut a = 1.0 / d2.max((MIN_DISTANCE as f64).powi(2));
        if let Some(r) = light.range {
            let x = d2 / (r as f64 * r as f64);
            a *= (1.0 - x * x).max(0.0).powi(2);
        }
        if let Some(c) = light.cone {
            let cos = if d2 > 0.0 {
                to.normalize().dot(light.direction.as_dvec3())
            } else {
                1.0
            };
            let (ci, co) = ((c.inner as f64).cos(), (c.outer as f64).cos());
            let t = ((cos - co) / (ci - co).max(MIN_CONE_WIDTH as f64)).clamp(0.0, 1.0);
            a *= t * t;
        }
        a
    }

    fn spot() -> PunctualLight {
        PunctualLight {
            node: 0,
            position: Vec3::new(0.0, 3.0, 0.0),
            direction: Vec3::NEG_Y,
            color: Vec3::ONE,
            intensity: 100.0,
            range: Some(10.0),
            cone: Some(Cone {
                inner: 0.3,
                outer: 0.6,
            }),
            shadows: ShadowSettings::default(),
            mask: None,
        }
    }

    #[test]
    fn attenuation_matches_the_formulas() {
        let mut worst = 0.0f64;
        let point = PunctualLight {
            cone: None,
            ..spot()
        };
        let infinite = PunctualLight {
            range: None,
            ..point.clone()
        };
        for light in [spot(), point, infinite] {
            for k in 0..2000 {
                let f = k as f32;
                let p = Vec3::new(
                    (f * 0.37).sin() * 8.0,
                    (f * 0.11).cos() * 4.0,
                    (f * 0.23).sin() * 8.0,
                );
                let (got, want) = (light.attenuation(p) as f64, reference(&light, p));
                // The error of the dimensionless factor (range fade × spot falloff, in
                // [0, 1]): relative errors blow up where the fade approaches 0, where f32
                // rounding of 1 − x² is all that is left.
                let d2 = (p - light.position).as_dvec3().length_squared().max(1e-4);
                worst = worst.max((got - want).abs() * d2);
            }
        }
        assert!(worst < 1e-6, "max error of fade × falloff {worst}");
    }

    #[test]
    fn hard_cases_have_defined_values() {
        let s = spot();
        // On the axis, inside the inner cone: inverse square times the range fade.
        let p = Vec3::new(0.0, 1.0, 0.0);
        let want = (1.0 / 4.0) * (1.0f32 - (4.0f32 / 100.0).powi(2)).powi(2);
        assert!((s.attenuation(p) - want).abs() < 1e-6);
        // At and beyond the range: exactly 0.
        assert_eq!(s.attenuation(Vec3::new(0.0, -7.0, 0.0)), 0.0);
        assert_eq!(s.attenuation(Vec3::new(0.0, -70.0, 0.0)), 0.0);
        // Outside the outer cone: 0; at the light itself: finite (the minimum distance).
        assert_eq!(s.attenuation(Vec3::new(3.0, 2.9, 0.0)), 0.0);
        let at = s.attenuation(s.position);
        assert!(at.is_finite() && at > 0.0, "{at}");
        assert!((at - 1.0 / (MIN_DISTANCE * MIN_DISTANCE)).abs() / at < 1e-3);
        // NaN and infinite points: 0, not NaN.
        assert_eq!(s.attenuation(Vec3::new(f32::NAN, 0.0, 0.0)), 0.0);
        assert_eq!(s.attenuation(Vec3::splat(f32::INFINITY)), 0.0);
        // Equal inner and outer angles: a hard edge, no division by zero.
        let edge = PunctualLight {
            cone: Some(Cone {
                inner: 0.5,
                outer: 0.5,
            }),
            ..spot()
        };
        let inside = edge.attenuation(Vec3::new(0.0, 0.0, 0.0));
        assert!(inside.is_finite() && inside > 0.0);
        assert_eq!(edge.attenuation(Vec3::new(3.0, 2.0, 0.0)), 0.0);
        // A huge and a tiny range.
        let far = PunctualLight {
            range: Some(1e30),
            ..spot()
        };
        assert!((far.attenuation(Vec3::ZERO) - 1.0 / 9.0).abs() < 1e-6);
        let tiny = PunctualLight {
            range: Some(1e-3),
            ..spot()
        };
        assert_eq!(tiny.attenuation(Vec3::ZERO), 0.0);
        // A range that is no positive number lights nothing (a negative one is not its
        // magnitude); +∞ is an infinite range.
        for bad in [0.0, -5.0, f32::NAN, f32::NEG_INFINITY] {
            let l = PunctualLight {
                range: Some(bad),
                ..spot()
            };
            assert_eq!(l.reach(), Some(0.0), "{bad}");
            assert_eq!(l.attenuation(Vec3::new(0.0, 2.5, 0.0)), 0.0, "{bad}");
            assert!(!l.reaches_box(Vec3::splat(-10.0), Vec3::splat(10.0)));
        }
        let inf = PunctualLight {
            range: Some(f32::INFINITY),
            ..spot()
        };
        assert_eq!((inf.reach(), inf.inv_range2()), (None, 0.0));
        assert!(inf.attenuation(Vec3::new(0.0, -100.0, 0.0)) > 0.0);
    }

    /// Against brute force: a light reaches a box when some point of the box (sampled on a
    /// fine grid) is within its range; only clear cases (farther than a grid step from the
    /// range's edge) are decided.
    #[test]
    fn a_light_reaches_a_box_when_a_point_of_it_is_in_range() {
        let mut lights = Vec::new();
        for k in 0..12 {
            let f = k as f32;
            lights.push(PunctualLight {
                node: k,
                position: Vec3::new(
                    (f * 1.7).sin() * 6.0,
                    1.0 + (f * 0.9).cos(),
                    (f * 2.3).cos() * 6.0,
                ),
                range: if k == 11 {
                    None
                } else {
                    Some(1.0 + (k % 4) as f32)
                },
                ..spot()
            });
        }
        let (mut yes, mut no) = (0, 0);
        for b in 0..300 {
            let f = b as f32;
            let c = Vec3::new(
                (f * 0.31).sin() * 7.0,
                (f * 0.17).cos(),
                (f * 0.53).cos() * 7.0,
            );
            let h = Vec3::new(
                0.2 + (f * 0.7).sin().abs(),
                0.3,
                0.2 + (f * 1.1).cos().abs(),
            );
            let (min, max) = (c - h, c + h);
            for l in &lights {
                let Some(r) = l.range else {
                    assert!(l.reaches_box(min, max));
                    continue;
                };
                let n = 12;
                let mut d = f32::INFINITY;
                for x in 0..=n {
                    for y in 0..=n {
                        for z in 0..=n {
                            let t = Vec3::new(x as f32, y as f32, z as f32) / n as f32;
                            d = d.min((min + (max - min) * t).distance(l.position));
                        }
                    }
                }
                let step = (max - min).length() / n as f32;
                if d < r - step {
                    assert!(l.reaches_box(min, max), "box {b}: {d} < {r}");
                    yes += 1;
                } else if d > r + step {
                    assert!(!l.reaches_box(min, max), "box {b}: {d} > {r}");
                    no += 1;
                }
            }
        }
        assert!(yes > 50 && no > 500, "{yes} {no}");
    }

    #[test]
    fn shadow_settings_default_to_soft_and_mistakes_name_the_field() {
        assert_eq!(
            shadow_settings("\"lamp\" (#3)", None),
            Ok(ShadowSettings::default())
        );
        let s = shadow_settings(
            "n",
            Some(&serde_json::json!({"shadows": "hard", "shadow_strength": 0.5, "depth_bias": 2, "normal_bias": 0, "near_plane": 0.05, "guid": "x"})),
        )
        .unwrap();
        assert_eq!(
            s,
            ShadowSettings {
                mode: ShadowMode::Hard,
                strength: 0.5,
                depth_bias: 2.0,
                normal_bias: 0.0,
                near_plane: 0.05
            }
        );
        let e = |v: serde_json::Value| {
            shadow_settings("\"lamp\" (#3)", Some(&v))
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            e(serde_json::json!({"shadows": "blurry"})),
            "node \"lamp\" (#3): extras.shadows: \"blurry\" is not one of \"none\", \"hard\", \"soft\""
        );
        assert_eq!(
            e(serde_json::json!({"shadow_strength": 2})),
            "node \"lamp\" (#3): extras.shadow_strength: 2 must be a number in [0, 1]"
        );
        assert_eq!(
            e(serde_json::json!({"depth_bias": -1})),
            "node \"lamp\" (#3): extras.depth_bias: -1 must be a number of texels in [0, 100]"
        );
        assert_eq!(
            e(serde_json::json!({"normal_bias": "1"})),
            "node \"lamp\" (#3): extras.normal_bias: \"1\" must be a number of texels in [0, 100]"
        );
        assert_eq!(
            e(serde_json::json!({"near_plane": 0})),
            "node \"lamp\" (#3): extras.near_plane: 0 must be a distance in metres above 0 (at most 10000)"
        );
    }

    #[test]
    fn lights_are_read_from_the_scene_with_their_settings() {
        let doc = r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_lights_punctual"],
            "extensions":{"KHR_lights_punctual":{"lights":[
                {"type":"directional","intensity":3},
                {"type":"point","intensity":50,"color":[1,0.5,0.25],"range":8},
                {"type":"spot","intensity":200,"spot":{"innerConeAngle":0.2,"outerConeAngle":0.5}}]}},
            "scene":0,"scenes":[{"nodes":[0,1,2]}],
            "nodes":[
                {"name":"sun","extensions":{"KHR_lights_punctual":{"light":0}}},
                {"name":"bulb","translation":[1,2,3],"extensions":{"KHR_lights_punctual":{"light":1}},"extras":{"shadows":"none"}},
                {"name":"lamp","translation":[0,4,0],"rotation":[-0.70710678,0,0,0.70710678],"extensions":{"KHR_lights_punctual":{"light":2}}}]}"#;
        let asset = engine_core::gltf::load_slice(doc.as_bytes(), None, "lights.gltf").unwrap();
        let lights = lights_of(&asset, asset.main_scene().unwrap()).unwrap();
        assert_eq!(lights.len(), 2, "the sun is not a punctual light");
        let (bulb, lamp) = (&lights[0], &lights[1]);
        assert_eq!((bulb.node, lamp.node), (1, 2));
        assert!((bulb.position - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-6);
        assert_eq!(bulb.color, Vec3::new(1.0, 0.5, 0.25));
        assert_eq!((bulb.range, bulb.cone), (Some(8.0), None));
        assert_eq!(bulb.shadows.mode, ShadowMode::None);
        assert_eq!(bulb.units(), 0);
        // Rotated -90° about X, the lamp's -Z points down.
        assert!(
            (lamp.direction - Vec3::NEG_Y).length() < 1e-5,
            "{}",
            lamp.direction
        );
        assert_eq!(
            lamp.cone,
            Some(Cone {
                inner: 0.2,
                outer: 0.5
            })
        );
        assert_eq!(lamp.shadows.mode, ShadowMode::Soft, "soft by default");
        assert_eq!(lamp.units(), 1);
        let point = PunctualLight {
            shadows: ShadowSettings::default(),
            ..bulb.clone()
        };
        assert_eq!(point.units(), 6);
    }
}
