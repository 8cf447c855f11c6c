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

/// What a profile configures. Built once when a renderer is created.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderConfig {
    pub hdr_format: HdrFormat,
    /// Textures (and sky panoramas) larger than this on either side are halved on upload.
    pub max_texture_size: u32,
    /// Values of the global shader axes (`#if AXIS_VALUE` in WGSL), by axis name; an axis
    /// not listed takes its first value. Empty until the shadow work adds PCF size, cascade
    /// blend and shadow-mask mode.
    pub shader_globals: Vec<(&'static str, &'static str)>,
    /// Bytes a frame may upload for streamed scenes (geometry and texture pixels), through a
    /// staging ring of this size per frame in flight.
    pub upload_budget: u64,
}

impl Default for RenderConfig {
    /// The reference (pc) configuration.
    fn default() -> Self {
        RenderConfig {
            hdr_format: HdrFormat::Rgba16Float,
            max_texture_size: 8192,
            shader_globals: Vec::new(),
            upload_budget: 8 << 20,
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
    }
}
