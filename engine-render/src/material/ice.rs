//! `Ice`: Lit plus light transmitted through the object after Barré-Brisebois & Bouchard (GDC
//! 2011), a material kind of its own registered like a user's (shaders/ice.wgsl, which shares
//! Lit's surface through shaders/common/forward.wgsl). Ice receives and casts shadows like Lit;
//! the light it transmits carries the shadow at the point where it enters the far side, so a
//! caster between the light and the ice darkens it (the source's figure 62).
//!
//! Thickness and absorption come from glTF's KHR_materials_volume (`thicknessFactor`, the G
//! channel of `thicknessTexture`, `attenuationColor` over `attenuationDistance`); the
//! translucency's look from the material's `extras` (docs/level-format.md), checked with errors
//! naming the parameter.

use engine_core::scene::Material;

use super::gpu::MaterialData;
use super::kind::MaterialKind;
use super::library::{builtin::LIT_KEYWORDS, keywords, ShaderDesc};
use super::params::Params;
use super::variant::Keyword;

pub const SHADER: ShaderDesc = ShaderDesc {
    file: "shaders/ice.wgsl",
    source: include_str!("../../../shaders/ice.wgsl"),
    keywords: LIT_KEYWORDS.union(keywords(&[Keyword::ThicknessMap, Keyword::Fog])),
    axes: &[super::library::builtin::SHADOW_PCF],
    always: super::variant::Keywords::NONE,
    requires: &[],
};

/// The translucency parameters (the Lit part is the material's glTF PBR values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IceParams {
    /// The colour light takes inside the ice (the source's "interior colour"), HDR.
    pub tint: [f32; 3],
    /// How far the surface normal bends the transmitted light (Barré-Brisebois' distortion:
    /// 0 keeps the light's direction).
    pub distortion: f32,
    /// The exponent of the view-dependent lobe (higher: tighter round the light).
    pub power: f32,
    /// The lobe's scale.
    pub scale: f32,
    /// Light transmitted whatever the view (the "ambient" term).
    pub ambient: f32,
    /// The thickness in the mesh's units: `extras.thickness` when given, else
    /// KHR_materials_volume's `thicknessFactor` (0, thin-walled, when the file has none).
    pub thickness: f32,
    /// Beer–Lambert absorption per world unit, per channel: −ln(attenuationColor) /
    /// attenuationDistance (0 for an infinite distance).
    pub sigma: [f32; 3],
}

impl Default for IceParams {
    fn default() -> Self {
        IceParams {
            tint: [0.55, 0.8, 1.0],
            distortion: 0.2,
            power: 4.0,
            scale: 1.0,
            ambient: 0.05,
            thickness: 0.0,
            sigma: [0.0; 3],
        }
    }
}

/// The keys the kind reads from `extras`.
pub const KEYS: &[&str] = &[
    "tint",
    "distortion",
    "power",
    "scale",
    "ambient",
    "thickness",
];

impl IceParams {
    /// `m`'s parameters (defaults for those it does not name), or the first wrong one and why.
    pub fn of(m: &Material) -> Result<IceParams, String> {
        let e = Params(&m.extras);
        let d = IceParams::default();
        let distance = m.attenuation_distance;
        let sigma = m.attenuation_color.to_array().map(|c| {
            if distance.is_finite() && distance > 0.0 {
                // A black attenuation colour absorbs everything within any thickness: a very
                // large coefficient, not an infinite one (0 × ∞ would be NaN at zero thickness).
                -c.clamp(1e-6, 1.0).ln() / distance
            } else {
                0.0
            }
        });
        Ok(IceParams {
            tint: e.colour("tint")?.unwrap_or(d.tint),
            distortion: e.number("distortion", 0.0, 10.0)?.unwrap_or(d.distortion),
            power: e.number("power", 0.01, 64.0)?.unwrap_or(d.power),
            scale: e.number("scale", 0.0, 1.0e3)?.unwrap_or(d.scale),
            ambient: e.number("ambient", 0.0, 1.0e3)?.unwrap_or(d.ambient),
            thickness: match e.number("thickness", 0.0, 1.0e4)? {
                Some(t) => t,
                None if m.thickness.is_finite() => m.thickness.clamp(0.0, 1.0e4),
                None => 0.0,
            },
            sigma,
        })
    }

    /// The rows of the material block's `extra` the shader reads.
    pub fn rows(&self) -> [[f32; 4]; 8] {
        let [t0, t1, t2] = self.tint;
        let [s0, s1, s2] = self.sigma;
        let mut rows = [[0.0; 4]; 8];
        rows[0] = [t0, t1, t2, self.distortion];
        rows[1] = [self.power, self.scale, self.ambient, self.thickness];
        rows[2] = [s0, s1, s2, 0.0];
        rows
    }
}

/// The kind.
pub struct Ice;

impl MaterialKind for Ice {
    fn name(&self) -> &'static str {
        "Ice"
    }
    fn shader(&self) -> ShaderDesc {
        SHADER
    }
    fn check(&self, m: &Material) -> Result<(), String> {
        IceParams::of(m).map(|_| ())
    }
    fn parameters(&self, m: &Material) -> MaterialData {
        let mut d = MaterialData::from_material(m);
        d.extra = IceParams::of(m).unwrap_or_default().rows();
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine_core::math::Vec3;
    use serde_json::json;

    fn with(extras: serde_json::Value) -> Material {
        Material {
            shader: Some("Ice".into()),
            extras: extras.as_object().unwrap().clone(),
            ..Default::default()
        }
    }

    #[test]
    fn parameters_read_with_defaults_volume_and_bad_ones_named() {
        assert_eq!(
            IceParams::of(&with(json!({}))).unwrap(),
            IceParams::default()
        );
        // The volume extension's thickness and absorption: half the light left after 2 m of
        // a 0.5 attenuation colour.
        let mut m = with(json!({"tint": [1, 0.5, 0.25], "power": 8}));
        m.thickness = 0.3;
        m.attenuation_distance = 2.0;
        m.attenuation_color = Vec3::new(0.5, 1.0, 0.0);
        let p = IceParams::of(&m).unwrap();
        assert_eq!(p.tint, [1.0, 0.5, 0.25]);
        assert_eq!(p.power, 8.0);
        assert_eq!(p.thickness, 0.3);
        assert!((f32::exp(-p.sigma[0] * 2.0) - 0.5).abs() < 1e-6);
        assert_eq!(p.sigma[1], 0.0);
        // Black: a millionth left after the attenuation distance, and finite (no NaN at zero
        // thickness).
        assert!(p.sigma[2].is_finite() && (f32::exp(-p.sigma[2] * 2.0) - 1e-6).abs() < 1e-7);
        assert_eq!(p.rows()[1], [8.0, 1.0, 0.05, 0.3]);
        // extras.thickness wins over the file's.
        m.extras.insert("thickness".into(), json!(0.05));
        assert_eq!(IceParams::of(&m).unwrap().thickness, 0.05);
        for (extras, says) in [
            (json!({"tint": [1, 2]}), "`tint` must be an array of 3"),
            (json!({"tint": [1, -2, 0]}), "`tint` must not be negative"),
            (json!({"power": 0}), "`power` must be within 0.01 and 64"),
            (
                json!({"distortion": "bent"}),
                "`distortion` must be a number",
            ),
            (json!({"thickness": -1}), "`thickness` must be within"),
            (json!({"scale": 1e9}), "`scale` must be within"),
        ] {
            let e = IceParams::of(&with(extras.clone())).unwrap_err();
            assert!(e.starts_with(says), "{extras}: {e}");
        }
    }
}
