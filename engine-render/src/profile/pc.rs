//! Desktop GPUs: the reference configuration, every subsystem at its default.

use super::{Profile, RenderConfig};

pub struct Pc;

impl Profile for Pc {
    fn name(&self) -> &'static str {
        "pc"
    }

    fn config(&self) -> RenderConfig {
        RenderConfig::default()
    }
}
