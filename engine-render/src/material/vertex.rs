//! Vertex layouts: the streams a variant reads, interleaved in one buffer per layout.

use ash::vk;

use super::variant::{Keyword, Keywords};

/// The vertex streams a variant reads, interleaved in this order after position and normal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub(crate) struct VertexLayout {
    pub uv0: bool,
    pub uv1: bool,
    pub tangent: bool,
    pub color: bool,
}

impl VertexLayout {
    /// The layout of a variant with `k` (already masked by its shader's keywords).
    pub fn of(k: Keywords) -> VertexLayout {
        // A triplanar variant projects its maps: neither UVs nor tangents.
        let mapped = !k.has(Keyword::Triplanar);
        VertexLayout {
            uv0: mapped
                && (k.has(Keyword::BaseMap)
                    || k.has(Keyword::NormalMap)
                    || k.has(Keyword::MaskMap)
                    || k.has(Keyword::ThicknessMap))
                || k.has(Keyword::SurfaceCoords),
            // A lightmap is read through TEXCOORD_1 whatever the maps are projected with.
            uv1: mapped && k.has(Keyword::Uv1) || k.has(Keyword::Lightmap),
            tangent: mapped && k.has(Keyword::NormalMap),
            color: k.has(Keyword::VertexColor),
        }
    }

    pub fn floats(self) -> usize {
        6 + 2 * self.uv0 as usize
            + 2 * self.uv1 as usize
            + 4 * self.tangent as usize
            + 4 * self.color as usize
    }

    pub fn attributes(self) -> Vec<vk::VertexInputAttributeDescription> {
        let mut out = Vec::new();
        let mut offset = 0;
        let mut push = |location: u32, format: vk::Format, floats: u32| {
            out.push(vk::VertexInputAttributeDescription {
                location,
                binding: 0,
                format,
                offset,
            });
            offset += 4 * floats;
        };
        push(0, vk::Format::R32G32B32_SFLOAT, 3);
        push(1, vk::Format::R32G32B32_SFLOAT, 3);
        if self.uv0 {
            push(2, vk::Format::R32G32_SFLOAT, 2);
        }
        if self.uv1 {
            push(3, vk::Format::R32G32_SFLOAT, 2);
        }
        if self.tangent {
            push(4, vk::Format::R32G32B32A32_SFLOAT, 4);
        }
        if self.color {
            push(5, vk::Format::R32G32B32A32_SFLOAT, 4);
        }
        out
    }
}
