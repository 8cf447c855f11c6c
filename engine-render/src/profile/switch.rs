//! A low-memory handheld: a packed HDR target (4 bytes a pixel), textures at most 1024², a
//! quarter of pc's streaming upload budget (2 MiB a frame).
//! Every subsystem is the default one; only the configuration differs.

use super::{HdrFormat, Profile, RenderConfig};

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
            ..RenderConfig::default()
        }
    }
}
