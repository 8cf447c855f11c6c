//! `EmissionGradient`: Lit plus energy moving along the mesh — the source's cables feeding a
//! generator — a material kind of its own registered like a user's
//! (shaders/emission_gradient.wgsl, sharing Lit's surface through shaders/common/forward.wgsl).
//! Bands of HDR emission run along an object-space axis or TEXCOORD_0's u or v, at a speed, a
//! spacing and a width, over a floor glow; `on` / `switched_at` / `transition` switch it like a
//! generator. Its parameters are the material's `extras` (docs/level-format.md), checked with
//! errors naming the parameter. Every variant reads the object-space position and UV0
//! ([`Keyword::SurfaceCoords`], always on for this shader).

use engine_core::scene::Material;

use super::gpu::MaterialData;
use super::kind::MaterialKind;
use super::library::{builtin::LIT_KEYWORDS, keywords, ShaderDesc};
use super::params::{Params, Switch};
use super::variant::Keyword;

pub const SHADER: ShaderDesc = ShaderDesc {
    file: "shaders/emission_gradient.wgsl",
    source: include_str!("../../../shaders/emission_gradient.wgsl"),
    keywords: LIT_KEYWORDS.union(keywords(&[Keyword::SurfaceCoords])),
    axes: &[super::library::builtin::SHADOW_PCF],
    always: keywords(&[Keyword::SurfaceCoords]),
    requires: &[],
};

/// What the energy runs along.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Along {
    /// An object-space direction (normalised).
    Axis([f32; 3]),
    /// TEXCOORD_0's u.
    U,
    /// TEXCOORD_0's v.
    V,
}

/// The parameters, with the defaults a material that names none gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GradientParams {
    pub along: Along,
    /// HDR colour of a band.
    pub color: [f32; 3],
    /// Units of the coordinate per second (negative: the other way).
    pub speed: f32,
    /// Distance between band centres, and a band's width (units of the coordinate).
    pub spacing: f32,
    pub width: f32,
    /// The glow between bands, as a fraction of a band's (0..1).
    pub floor: f32,
    pub intensity: f32,
    /// On or off, the seconds a switch takes, and when the state last changed (frame clock).
    pub switch: Switch,
}

impl Default for GradientParams {
    fn default() -> Self {
        GradientParams {
            along: Along::Axis([0.0, 1.0, 0.0]),
            color: [0.3, 1.6, 4.0],
            speed: 1.0,
            spacing: 1.0,
            width: 0.3,
            floor: 0.05,
            intensity: 1.0,
            switch: Switch::default(),
        }
    }
}

/// The keys the kind reads from `extras`.
pub const KEYS: &[&str] = &[
    "along",
    "axis",
    "color",
    "speed",
    "spacing",
    "width",
    "floor",
    "intensity",
    "on",
    "transition",
    "switched_at",
];

impl GradientParams {
    /// `m`'s parameters (defaults for those it does not name), or the first wrong one and why.
    pub fn of(m: &Material) -> Result<GradientParams, String> {
        let e = Params(&m.extras);
        let d = GradientParams::default();
        let axis = e.direction("axis")?;
        let along = match e.choice("along", &["axis", "u", "v"])? {
            None | Some(0) => Along::Axis(axis.unwrap_or([0.0, 1.0, 0.0])),
            Some(1) => Along::U,
            _ => Along::V,
        };
        if axis.is_some() && !matches!(along, Along::Axis(_)) {
            return Err(
                "`axis` is only read with `along: \"axis\"` (a UV gradient has none)".into(),
            );
        }
        let p = GradientParams {
            along,
            color: e.colour("color")?.unwrap_or(d.color),
            speed: e.number("speed", -1.0e3, 1.0e3)?.unwrap_or(d.speed),
            spacing: e.number("spacing", 1.0e-3, 1.0e4)?.unwrap_or(d.spacing),
            width: e.number("width", 1.0e-4, 1.0e4)?.unwrap_or(d.width),
            floor: e.number("floor", 0.0, 1.0)?.unwrap_or(d.floor),
            intensity: e.number("intensity", 0.0, 1.0e6)?.unwrap_or(d.intensity),
            switch: e.switch()?,
        };
        Ok(p)
    }

    /// The rows of the material block's `extra` the shader reads.
    pub fn rows(&self) -> [[f32; 4]; 8] {
        let (axis, uv) = match self.along {
            Along::Axis(a) => (a, [0.0, 0.0]),
            Along::U => ([0.0; 3], [1.0, 0.0]),
            Along::V => ([0.0; 3], [0.0, 1.0]),
        };
        let [c0, c1, c2] = self.color;
        let mut rows = [[0.0; 4]; 8];
        rows[0] = [c0, c1, c2, self.speed];
        rows[1] = [axis[0], axis[1], axis[2], self.spacing];
        rows[2] = [uv[0], uv[1], self.width, self.floor];
        rows[3] = self.switch.row(self.intensity);
        rows
    }
}

/// The kind.
pub struct EmissionGradient;

impl MaterialKind for EmissionGradient {
    fn name(&self) -> &'static str {
        "EmissionGradient"
    }
    fn shader(&self) -> ShaderDesc {
        SHADER
    }
    fn check(&self, m: &Material) -> Result<(), String> {
        GradientParams::of(m).map(|_| ())
    }
    fn parameters(&self, m: &Material) -> MaterialData {
        let mut d = MaterialData::from_material(m);
        d.extra = GradientParams::of(m).unwrap_or_default().rows();
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::variant::Keywords;
    use serde_json::json;

    fn with(extras: serde_json::Value) -> Material {
        Material {
            shader: Some("EmissionGradient".into()),
            extras: extras.as_object().unwrap().clone(),
            ..Default::default()
        }
    }

    #[test]
    fn parameters_read_with_defaults_and_bad_ones_are_named() {
        assert_eq!(
            GradientParams::of(&with(json!({}))).unwrap(),
            GradientParams::default()
        );
        let p = GradientParams::of(&with(json!({"axis": [2, 0, 0], "speed": -2}))).unwrap();
        assert_eq!(p.along, Along::Axis([1.0, 0.0, 0.0]));
        assert_eq!(p.rows()[1], [1.0, 0.0, 0.0, 1.0]);
        assert_eq!(p.rows()[0][3], -2.0);
        let p = GradientParams::of(&with(json!({"along": "v", "on": false}))).unwrap();
        assert_eq!(p.along, Along::V);
        assert_eq!(p.rows()[1][..3], [0.0; 3]);
        assert_eq!(p.rows()[2][..2], [0.0, 1.0]);
        assert_eq!(p.rows()[3][0], 0.0);
        assert!(
            SHADER.always.has(Keyword::SurfaceCoords)
                && SHADER.keywords.has(Keyword::SurfaceCoords)
        );
        assert_eq!(SHADER.variant(Keywords::NONE), SHADER.always);
        for (extras, says) in [
            (json!({"along": "w"}), "`along` must be one of"),
            (
                json!({"along": "u", "axis": [1, 0, 0]}),
                "`axis` is only read",
            ),
            (json!({"axis": [0, 0, 0]}), "`axis` must not be zero"),
            (json!({"spacing": 0}), "`spacing` must be within"),
            (json!({"width": -1}), "`width` must be within"),
            (json!({"floor": 2}), "`floor` must be within 0 and 1"),
            (json!({"color": [1, 1]}), "`color` must be an array of 3"),
            (json!({"on": "yes"}), "`on` must be true or false"),
        ] {
            let e = GradientParams::of(&with(extras.clone())).unwrap_err();
            assert!(e.starts_with(says), "{extras}: {e}");
        }
    }
}
