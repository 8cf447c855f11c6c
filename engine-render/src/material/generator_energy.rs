//! `GeneratorEnergy`: the source's energetic generator core, a material kind of its own
//! registered like a user's (shaders/generator_energy.wgsl). Unlit HDR emission from masks —
//! fresnel rim, scrolling gradient noise with an overlay, an inner colour, a screen-space
//! starfield in the centre zone — with an on/off state and a transition time, so that a
//! puzzle can switch it and a player tells at once (on and off differ by `1 / off_glow` in
//! luminance). Its parameters are the material's `extras` (docs/level-format.md), checked
//! with errors naming the parameter; they ride in the material block's `extra` rows.

use engine_core::scene::Material;

use super::gpu::MaterialData;
use super::kind::{MaterialKind, PipelineState, Queue};
use super::library::ShaderDesc;
use super::params::{Params, Switch};
use super::PassTag;

pub const SHADER: ShaderDesc = ShaderDesc {
    file: "shaders/generator_energy.wgsl",
    source: include_str!("../../../shaders/generator_energy.wgsl"),
    keywords: super::library::keywords(&[super::variant::Keyword::LodFade]),
    axes: &[],
    always: super::variant::Keywords::NONE,
    requires: &[],
};

/// The parameters, with the defaults a material that names none gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneratorParams {
    /// HDR colour of the fresnel rim, and its exponent (higher: a thinner rim).
    pub rim_color: [f32; 3],
    pub rim_power: f32,
    /// HDR colour the noise modulates.
    pub inner_color: [f32; 3],
    /// Noise frequency over the object (per object-space unit).
    pub noise_scale: f32,
    /// Unit direction the noise scrolls in (object space) and its speed (noise cells per
    /// second at scale 1).
    pub noise_direction: [f32; 3],
    pub noise_speed: f32,
    /// Rotation of the noise's domain about the object's +Y (degrees).
    pub noise_rotation: f32,
    /// The overlay noise: its frequency, vertical speed and how much it modulates (0..1).
    pub overlay_scale: f32,
    pub overlay_speed: f32,
    pub overlay_strength: f32,
    /// The centre zone: how far from head-on (1 − |N·V|) it reaches (0..1; 0: none), its
    /// stars' HDR colour, the fraction of screen cells holding a star (0..1) and the cell
    /// size (pixels).
    pub window_size: f32,
    pub window_color: [f32; 3],
    pub star_density: f32,
    pub star_cell: f32,
    /// On or off; the seconds a switch takes; the frame time of the last switch (a puzzle sets
    /// it with `on` through `Renderer::update_material`); the fraction of the glow left when
    /// off (0..1).
    pub switch: Switch,
    pub off_glow: f32,
    /// Multiplies everything.
    pub intensity: f32,
}

impl Default for GeneratorParams {
    fn default() -> Self {
        GeneratorParams {
            rim_color: [0.25, 1.1, 2.8],
            rim_power: 3.0,
            inner_color: [0.15, 0.9, 2.4],
            noise_scale: 4.0,
            noise_direction: [0.0, 1.0, 0.0],
            noise_speed: 0.8,
            noise_rotation: 0.0,
            overlay_scale: 11.0,
            overlay_speed: -0.5,
            overlay_strength: 0.5,
            window_size: 0.1,
            window_color: [3.0, 3.0, 3.5],
            star_density: 0.12,
            star_cell: 3.0,
            switch: Switch::default(),
            off_glow: 0.03,
            intensity: 1.0,
        }
    }
}

/// The keys the kind reads (anything else in `extras` is left alone: other systems keep their
/// data there too).
pub const KEYS: &[&str] = &[
    "rim_color",
    "rim_power",
    "inner_color",
    "noise_scale",
    "noise_direction",
    "noise_speed",
    "noise_rotation",
    "overlay_scale",
    "overlay_speed",
    "overlay_strength",
    "window_size",
    "window_color",
    "star_density",
    "star_cell",
    "on",
    "transition",
    "switched_at",
    "off_glow",
    "intensity",
];

impl GeneratorParams {
    /// The parameters of `m`'s `extras` (defaults for those it does not name), or the first
    /// one that is wrong and why.
    pub fn of(m: &Material) -> Result<GeneratorParams, String> {
        let mut p = GeneratorParams::default();
        let e = Params(&m.extras);
        let set = |x: &mut f32, v: Option<f32>| {
            if let Some(v) = v {
                *x = v;
            }
        };
        let paint = |x: &mut [f32; 3], v: Option<[f32; 3]>| {
            if let Some(v) = v {
                *x = v;
            }
        };
        paint(&mut p.rim_color, e.colour("rim_color")?);
        set(&mut p.rim_power, e.number("rim_power", 0.01, 64.0)?);
        paint(&mut p.inner_color, e.colour("inner_color")?);
        set(&mut p.noise_scale, e.number("noise_scale", 0.0, 1.0e4)?);
        paint(&mut p.noise_direction, e.direction("noise_direction")?);
        set(&mut p.noise_speed, e.number("noise_speed", -1.0e3, 1.0e3)?);
        set(&mut p.noise_rotation, e.any_number("noise_rotation")?);
        set(&mut p.overlay_scale, e.number("overlay_scale", 0.0, 1.0e4)?);
        set(
            &mut p.overlay_speed,
            e.number("overlay_speed", -1.0e3, 1.0e3)?,
        );
        set(
            &mut p.overlay_strength,
            e.number("overlay_strength", 0.0, 1.0)?,
        );
        set(&mut p.window_size, e.number("window_size", 0.0, 1.0)?);
        paint(&mut p.window_color, e.colour("window_color")?);
        set(&mut p.star_density, e.number("star_density", 0.0, 1.0)?);
        set(&mut p.star_cell, e.number("star_cell", 1.0, 4096.0)?);
        p.switch = e.switch()?;
        set(&mut p.off_glow, e.number("off_glow", 0.0, 1.0)?);
        set(&mut p.intensity, e.number("intensity", 0.0, 1.0e6)?);
        Ok(p)
    }

    /// The rows of the material block's `extra` the shader reads.
    pub fn rows(&self) -> [[f32; 4]; 8] {
        let [r0, r1, r2] = self.rim_color;
        let [i0, i1, i2] = self.inner_color;
        let d = self.noise_direction.map(|x| x * self.noise_speed);
        let [w0, w1, w2] = self.window_color;
        [
            [r0, r1, r2, self.rim_power],
            [i0, i1, i2, self.noise_scale],
            [d[0], d[1], d[2], self.noise_rotation.to_radians()],
            [
                self.overlay_scale,
                self.overlay_speed,
                self.overlay_strength,
                self.window_size,
            ],
            [w0, w1, w2, self.star_density],
            self.switch.row(self.off_glow),
            [self.intensity, self.star_cell, 0.0, 0.0],
            [0.0; 4],
        ]
    }
}

/// The kind.
pub struct GeneratorEnergy;

impl MaterialKind for GeneratorEnergy {
    fn name(&self) -> &'static str {
        "GeneratorEnergy"
    }
    fn shader(&self) -> ShaderDesc {
        SHADER
    }
    /// Opaque (the source's core is a solid glowing mass), drawn in the forward pass and not
    /// a shadow caster: it is the light, not something in its way.
    fn queue(&self, _: &Material) -> Queue {
        Queue::Opaque
    }
    fn state(&self, pass: PassTag, _: &Material) -> Option<PipelineState> {
        (pass == PassTag::Forward).then_some(PipelineState::OPAQUE)
    }
    fn check(&self, m: &Material) -> Result<(), String> {
        GeneratorParams::of(m).map(|_| ())
    }
    fn parameters(&self, m: &Material) -> MaterialData {
        let mut d = MaterialData::from_material(m);
        d.extra = GeneratorParams::of(m).unwrap_or_default().rows();
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn with(extras: serde_json::Value) -> Material {
        Material {
            shader: Some("GeneratorEnergy".into()),
            extras: extras.as_object().unwrap().clone(),
            ..Default::default()
        }
    }

    #[test]
    fn parameters_read_with_defaults_and_bad_ones_are_named() {
        let p = GeneratorParams::of(&with(json!({}))).unwrap();
        assert_eq!(p, GeneratorParams::default());
        let p = GeneratorParams::of(&with(json!({
            "rim_color": [1, 2, 3], "on": false, "noise_direction": [0, 0, 2],
            "noise_speed": 2.0, "off_glow": 0.1, "unrelated": "kept for others"
        })))
        .unwrap();
        assert_eq!(p.rim_color, [1.0, 2.0, 3.0]);
        assert!(!p.switch.on);
        assert_eq!(p.noise_direction, [0.0, 0.0, 1.0]);
        let rows = p.rows();
        assert_eq!(rows[2][..3], [0.0, 0.0, 2.0]);
        assert_eq!(rows[5][0], 0.0);
        assert_eq!(rows[5][3], 0.1);
        for (extras, says) in [
            (
                json!({"rim_power": "strong"}),
                "`rim_power` must be a number",
            ),
            (
                json!({"rim_color": [1, 2]}),
                "`rim_color` must be an array of 3",
            ),
            (
                json!({"inner_color": [1, -2, 0]}),
                "`inner_color` must not be negative",
            ),
            (
                json!({"off_glow": 1.5}),
                "`off_glow` must be within 0 and 1",
            ),
            (json!({"on": 1}), "`on` must be true or false"),
            (
                json!({"noise_direction": [0, 0, 0]}),
                "`noise_direction` must not be zero",
            ),
            (json!({"transition": -1}), "`transition` must be within"),
            (json!({"star_cell": 0}), "`star_cell` must be within"),
        ] {
            let e = GeneratorParams::of(&with(extras.clone())).unwrap_err();
            assert!(e.starts_with(says), "{extras}: {e}");
        }
    }
}
