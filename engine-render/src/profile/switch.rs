//! A low-memory handheld: a packed HDR target (4 bytes a pixel), textures at most 1024², a
//! quarter of pc's streaming upload budget (2 MiB a frame), shadows at half pc's resolution
//! with two cascades and a 3 × 3 filter (the same 16 shadow units), a 16³ colour LUT and a
//! bloom of 4 levels from a quarter of the view.
//! Every subsystem is the default one; only the configuration differs.

use super::{HdrFormat, PostConfig, Profile, RenderConfig, ShadowConfig};

pub struct Switch;

impl Profile for Switch {
    fn name(&self) -> &'static str {
        "switch"
    }

    fn config(&self) -> RenderConfig {
        RenderConfig {
            hdr_format: HdrFormat::B10G11R11Ufloat,
            max_texture_size: 1024,
            upload_budget: 2 << 20,
            shadows: ShadowConfig {
                directional_tile: 512,
                cascades: 2,
                pcf: 3,
                unit_tile: 256,
            },
            post: PostConfig {
                lut_size: 16,
                bloom_levels: 4,
                bloom_start: 4,
            },
            max_msaa: 2,
            // Half the coverage: each LOD level gives way at half the distance it does on pc.
            lod_bias: 0.5,
            // Lightmaps at half resolution: a quarter of their memory.
            lightmap_halvings: 1,
            ..RenderConfig::default()
        }
    }
}
