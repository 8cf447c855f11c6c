//! Reading a material kind's parameters from the material's `extras`: each accessor returns
//! the value (None when the key is absent: the kind keeps its default) or an error naming the
//! parameter and why, which the renderer prefixes with the material's name. Public, so that a
//! user's kind validates the same way.

use serde_json::{Map, Value};

/// The `extras` of one material, read parameter by parameter.
#[derive(Clone, Copy)]
pub struct Params<'a>(pub &'a Map<String, Value>);

fn number(v: &Value, name: &str) -> Result<f32, String> {
    let x = v
        .as_f64()
        .ok_or_else(|| format!("`{name}` must be a number, not {v}"))? as f32;
    if !x.is_finite() {
        return Err(format!("`{name}` must be finite, not {v}"));
    }
    Ok(x)
}

fn triple(v: &Value, name: &str) -> Result<[f32; 3], String> {
    let a = v
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| format!("`{name}` must be an array of 3 numbers, not {v}"))?;
    let mut out = [0.0; 3];
    for (o, x) in out.iter_mut().zip(a) {
        *o = number(x, name)?;
    }
    Ok(out)
}

impl Params<'_> {
    /// A finite number (f32) within `lo..=hi`.
    pub fn number(&self, name: &str, lo: f32, hi: f32) -> Result<Option<f32>, String> {
        let Some(v) = self.0.get(name) else {
            return Ok(None);
        };
        let x = number(v, name)?;
        if x < lo || x > hi {
            return Err(format!("`{name}` must be within {lo} and {hi}, not {x}"));
        }
        Ok(Some(x))
    }

    /// Any finite number.
    pub fn any_number(&self, name: &str) -> Result<Option<f32>, String> {
        self.0.get(name).map(|v| number(v, name)).transpose()
    }

    /// An RGB colour: three finite numbers, none negative (HDR: no upper bound).
    pub fn colour(&self, name: &str) -> Result<Option<[f32; 3]>, String> {
        let Some(v) = self.0.get(name) else {
            return Ok(None);
        };
        let c = triple(v, name)?;
        if c.iter().any(|x| *x < 0.0) {
            return Err(format!("`{name}` must not be negative, not {c:?}"));
        }
        Ok(Some(c))
    }

    /// A direction: three finite numbers, not all zero, returned normalised.
    pub fn direction(&self, name: &str) -> Result<Option<[f32; 3]>, String> {
        let Some(v) = self.0.get(name) else {
            return Ok(None);
        };
        let d = triple(v, name)?;
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if len.is_nan() || len <= 1e-6 {
            return Err(format!("`{name}` must not be zero, not {d:?}"));
        }
        Ok(Some(d.map(|x| x / len)))
    }

    /// `true` or `false`.
    pub fn boolean(&self, name: &str) -> Result<Option<bool>, String> {
        self.0
            .get(name)
            .map(|v| {
                v.as_bool()
                    .ok_or_else(|| format!("`{name}` must be true or false, not {v}"))
            })
            .transpose()
    }

    /// One of `choices` (a string).
    pub fn choice(&self, name: &str, choices: &[&'static str]) -> Result<Option<usize>, String> {
        let Some(v) = self.0.get(name) else {
            return Ok(None);
        };
        v.as_str()
            .and_then(|s| choices.iter().position(|c| *c == s))
            .map(Some)
            .ok_or_else(|| format!("`{name}` must be one of {choices:?}, not {v}"))
    }
}

/// An on/off state that fades from the old state to the new one over `transition` seconds
/// since `switched_at` (frame clock): the switch of GeneratorEnergy and EmissionGradient (a
/// puzzle sets `on` and `switched_at` through `Renderer::update_material`). On the GPU it is
/// one row `[on, transition, switched_at, w]` read by `switch_level` in
/// shaders/common/scene.wgsl.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Switch {
    pub on: bool,
    pub transition: f32,
    pub switched_at: f32,
}

impl Default for Switch {
    /// On since long before the level started, half a second to switch.
    fn default() -> Self {
        Switch {
            on: true,
            transition: 0.5,
            switched_at: -1.0e6,
        }
    }
}

impl Switch {
    /// The keys it reads from `extras`.
    pub const KEYS: [&'static str; 3] = ["on", "transition", "switched_at"];

    /// The row the shaders read, with `w` in the fourth lane (a kind's own parameter).
    pub fn row(&self, w: f32) -> [f32; 4] {
        [self.on as u32 as f32, self.transition, self.switched_at, w]
    }
}

impl Params<'_> {
    /// The switch (defaults for the keys it does not name).
    pub fn switch(&self) -> Result<Switch, String> {
        let d = Switch::default();
        Ok(Switch {
            on: self.boolean("on")?.unwrap_or(d.on),
            transition: self
                .number("transition", 0.0, 3600.0)?
                .unwrap_or(d.transition),
            switched_at: self.any_number("switched_at")?.unwrap_or(d.switched_at),
        })
    }
}
