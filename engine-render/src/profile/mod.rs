//! Platform profiles: what a class of device gets. A [`Profile`] returns its configuration
//! ([`RenderConfig`]: formats, texture limit, and as the features land shadow tile resolution,
//! cascade count, bloom mips, LUT size) and builds the replaceable subsystems, each with a
//! default, so that a profile overrides only what differs. `pc` is the reference; `switch` is
//! the first low-memory profile. docs/porting.md shows how to add one: a file here and one line
//! in [`PROFILES`].

mod pc;
mod switch;

pub use pc::Pc;
pub use switch::Switch;

use std::sync::Arc;

use crate::lighting::cascades::{ShadowFit, ViewCascades};
use crate::post_fx::PostStack;

/// Formats of the HDR colour target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HdrFormat {
    /// 8 bytes a pixel, alpha kept.
    Rgba16Float,
    /// 4 bytes a pixel, no alpha, no negative values, ~6 bits of mantissa for red and green, 5
    /// for blue.
    B10G11R11Ufloat,
}

impl HdrFormat {
    pub fn bytes_per_pixel(self) -> u64 {
        match self {
            HdrFormat::Rgba16Float => 8,
            HdrFormat::B10G11R11Ufloat => 4,
        }
    }
}

/// The shadow maps a profile affords. The 16 shadow units of spot and point lights are the
/// same everywhere (design §3); a weaker profile lowers resolutions, cascades and filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShadowConfig {
    /// Texels on a side of one cascade's tile in the directional atlas.
    pub directional_tile: u32,
    /// Cascades per shadowed directional light, 1..=4.
    pub cascades: u32,
    /// Width in texels of the tent filter over the depth comparisons: 2 (one bilinear
    /// tap), 3, 5 or 7 (the `SHADOW_PCF` shader axis).
    pub pcf: u32,
    /// Texels on a side of one of the 16 shadow units.
    pub unit_tile: u32,
}

impl Default for ShadowConfig {
    /// pc: 1024² cascades, four of them, a 5 × 5 tent, 512² units.
    fn default() -> Self {
        ShadowConfig {
            directional_tile: 1024,
            cascades: 4,
            pcf: 5,
            unit_tile: 512,
        }
    }
}

impl ShadowConfig {
    /// The `SHADOW_PCF` axis value, or None for a width the shaders do not have.
    pub fn pcf_axis(&self) -> Option<&'static str> {
        match self.pcf {
            2 => Some("2"),
            3 => Some("3"),
            5 => Some("5"),
            7 => Some("7"),
            _ => None,
        }
    }
}

/// What a profile configures. Built once when a renderer is created.
/// What a profile gives the post effects: the grading LUT's size (n³ entries), bloom's level
/// count and the prefilter's resolution divisor (2: half the view, 4: a quarter).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PostConfig {
    pub lut_size: u32,
    pub bloom_levels: u32,
    pub bloom_start: u32,
}

impl Default for PostConfig {
    fn default() -> Self {
        PostConfig {
            lut_size: 32,
            bloom_levels: 6,
            bloom_start: 2,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct RenderConfig {
    pub hdr_format: HdrFormat,
    /// Textures (and sky panoramas) larger than this on either side are halved on upload.
    pub max_texture_size: u32,
    /// Values of the global shader axes (`#if AXIS_VALUE` in WGSL), by axis name; an axis
    /// not listed takes its first value. `SHADOW_PCF` comes from `shadows` (see
    /// [`RenderConfig::globals`]).
    pub shader_globals: Vec<(&'static str, &'static str)>,
    /// Bytes a frame may upload for streamed scenes (geometry and texture pixels), through a
    /// staging ring of this size per frame in flight.
    pub upload_budget: u64,
    pub shadows: ShadowConfig,
    pub post: PostConfig,
    /// The most MSAA samples a renderer of this profile may ask for (1: none).
    pub max_msaa: u32,
    /// Multiplies every LOD group's screen coverage before it selects a level (frame/lod.rs):
    /// below 1 drops detail sooner.
    pub lod_bias: f32,
    /// Times a scene's lightmap atlas is halved on load (0: as baked), each halving averaging
    /// 2×2 texels weighted by coverage (docs/baking.md): a quarter of the memory each.
    pub lightmap_halvings: u32,
}

impl RenderConfig {
    /// Every global axis value of the run: `shader_globals` and the shadow filter. An error
    /// names a shadow setting the renderer cannot honour.
    pub fn globals(&self) -> Result<Vec<(&'static str, &'static str)>, String> {
        let s = &self.shadows;
        let pcf = s
            .pcf_axis()
            .ok_or_else(|| format!("shadow filter width {} (2, 3, 5 or 7)", s.pcf))?;
        let p = &self.post;
        if !(4..=64).contains(&p.lut_size) {
            return Err(format!("a colour LUT of {}³ (4 to 64)", p.lut_size));
        }
        if !(2..=8).contains(&p.bloom_levels) || !matches!(p.bloom_start, 1 | 2 | 4) {
            return Err(format!(
                "bloom of {} levels from 1/{} (2 to 8 levels, from 1/1, 1/2 or 1/4)",
                p.bloom_levels, p.bloom_start
            ));
        }
        if !self.lod_bias.is_finite() || self.lod_bias <= 0.0 {
            return Err(format!("a LOD bias of {} (above 0)", self.lod_bias));
        }
        if self.lightmap_halvings > 4 {
            return Err(format!(
                "{} lightmap halvings (0 to 4)",
                self.lightmap_halvings
            ));
        }
        if !(1..=4).contains(&s.cascades) {
            return Err(format!("{} shadow cascades (1 to 4)", s.cascades));
        }
        for (what, t) in [("cascade", s.directional_tile), ("unit", s.unit_tile)] {
            if !(16..=8192).contains(&t) {
                return Err(format!("shadow {what} tiles of {t} texels (16 to 8192)"));
            }
        }
        let mut g: Vec<_> = self
            .shader_globals
            .iter()
            .copied()
            .filter(|(a, _)| *a != "SHADOW_PCF")
            .collect();
        g.push(("SHADOW_PCF", pcf));
        Ok(g)
    }
}

impl Default for RenderConfig {
    /// The reference (pc) configuration.
    fn default() -> Self {
        RenderConfig {
            hdr_format: HdrFormat::Rgba16Float,
            max_texture_size: 8192,
            shader_globals: Vec::new(),
            upload_budget: 8 << 20,
            shadows: ShadowConfig::default(),
            post: PostConfig::default(),
            max_msaa: 4,
            lod_bias: 1.0,
            lightmap_halvings: 0,
        }
    }
}

pub trait Profile: Send + Sync {
    fn name(&self) -> &'static str;

    /// The configuration; start from `RenderConfig::default()` and change what differs.
    fn config(&self) -> RenderConfig;

    /// The post-effect stack a renderer starts with (users insert and remove effects later).
    fn post_effects(&self, _config: &RenderConfig) -> PostStack {
        PostStack::standard()
    }

    /// Where directional shadows' tiles go (`lighting::cascades::ShadowFit`): stable cascades
    /// over the view unless a profile brings its own (e.g. `WholeScene`, one tile over every
    /// caster for a small level on a weak device).
    fn shadow_fit(&self, _config: &RenderConfig) -> Arc<dyn ShadowFit> {
        Arc::new(ViewCascades)
    }
}

/// The profiles `by_name` knows, in the order `--profile` lists them.
pub const PROFILES: &[&dyn Profile] = &[&Pc, &Switch];

/// The profile called `name`.
pub fn by_name(name: &str) -> Option<&'static dyn Profile> {
    PROFILES.iter().copied().find(|p| p.name() == name)
}

/// The names of [`PROFILES`].
pub fn names() -> Vec<&'static str> {
    PROFILES.iter().map(|p| p.name()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_are_found_by_name_and_switch_differs_only_where_it_says() {
        assert_eq!(names(), ["pc", "switch"]);
        assert_eq!(
            by_name("switch")
                .unwrap()
                .config()
                .hdr_format
                .bytes_per_pixel(),
            4
        );
        assert!(by_name("ps9").is_none());
        let (pc, sw) = (Pc.config(), Switch.config());
        assert!(sw.max_texture_size <= 1024 && pc.max_texture_size >= 4096);
        assert_eq!(pc, RenderConfig::default());
        assert_eq!(sw.shader_globals, pc.shader_globals);
        // Same 16 units everywhere; switch: smaller tiles, fewer cascades, a narrower filter.
        assert!(sw.shadows.directional_tile < pc.shadows.directional_tile);
        assert!(sw.shadows.unit_tile < pc.shadows.unit_tile);
        assert!(sw.shadows.cascades < pc.shadows.cascades);
        assert!(sw.shadows.pcf < pc.shadows.pcf);
        // Switch drops LOD detail sooner.
        assert!(sw.lod_bias < pc.lod_bias);
        assert_eq!(pc.globals().unwrap(), [("SHADOW_PCF", "5")]);
        assert_eq!(sw.globals().unwrap(), [("SHADOW_PCF", "3")]);
        let bad = |f: fn(&mut ShadowConfig)| {
            let mut c = RenderConfig::default();
            f(&mut c.shadows);
            c.globals().unwrap_err()
        };
        assert_eq!(bad(|s| s.pcf = 4), "shadow filter width 4 (2, 3, 5 or 7)");
        assert_eq!(bad(|s| s.cascades = 0), "0 shadow cascades (1 to 4)");
        assert_eq!(
            bad(|s| s.unit_tile = 9000),
            "shadow unit tiles of 9000 texels (16 to 8192)"
        );
    }
}
