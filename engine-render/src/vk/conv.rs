//! Every mapping from the engine's enums to Vulkan's, as tables in one place (a porter adding
//! a format adds a row here, not a match arm in the renderer).

use ash::vk;

use crate::graph::Load;
use crate::profile::HdrFormat;

/// One HDR target format: its Vulkan format, bytes a pixel and the decoder of its readback.
pub(crate) struct HdrFormatInfo {
    pub format: HdrFormat,
    pub vk: vk::Format,
    pub bytes_per_pixel: u64,
    pub decode: fn(&[u8]) -> [f32; 4],
}

fn decode_rgba16f(px: &[u8]) -> [f32; 4] {
    let h = |i: usize| half::f16::from_le_bytes([px[i], px[i + 1]]).to_f32();
    [h(0), h(2), h(4), h(6)]
}

fn decode_b10g11r11_px(px: &[u8]) -> [f32; 4] {
    let [r, g, b] = decode_b10g11r11(u32::from_le_bytes([px[0], px[1], px[2], px[3]]));
    [r, g, b, 1.0]
}

pub(crate) const HDR_FORMATS: &[HdrFormatInfo] = &[
    HdrFormatInfo {
        format: HdrFormat::Rgba16Float,
        vk: vk::Format::R16G16B16A16_SFLOAT,
        bytes_per_pixel: 8,
        decode: decode_rgba16f,
    },
    HdrFormatInfo {
        format: HdrFormat::B10G11R11Ufloat,
        vk: vk::Format::B10G11R11_UFLOAT_PACK32,
        bytes_per_pixel: 4,
        decode: decode_b10g11r11_px,
    },
];

pub(crate) fn hdr_info(f: HdrFormat) -> &'static HdrFormatInfo {
    HDR_FORMATS
        .iter()
        .find(|i| i.format == f)
        .expect("every HdrFormat has a row in HDR_FORMATS")
}

/// Decodes `pixels` tightly packed pixels of format `f`.
pub(crate) fn decode_hdr(f: HdrFormat, raw: &[u8], pixels: usize) -> Vec<[f32; 4]> {
    let info = hdr_info(f);
    let n = info.bytes_per_pixel as usize;
    raw[..pixels * n].chunks_exact(n).map(info.decode).collect()
}

/// Decodes a B10G11R11 unsigned-float pixel (Vulkan's packed layout: red in bits 0–10, green
/// 11–21, blue 22–31).
pub fn decode_b10g11r11(v: u32) -> [f32; 3] {
    fn unpack(bits: u32, mantissa_bits: u32) -> f32 {
        let m = bits & ((1 << mantissa_bits) - 1);
        let e = bits >> mantissa_bits;
        let scale = (1u32 << mantissa_bits) as f32;
        match e {
            0 => m as f32 / scale * 2f32.powi(-14),
            31 => {
                if m == 0 {
                    f32::INFINITY
                } else {
                    f32::NAN
                }
            }
            _ => (1.0 + m as f32 / scale) * 2f32.powi(e as i32 - 15),
        }
    }
    [
        unpack(v & 0x7ff, 6),
        unpack((v >> 11) & 0x7ff, 6),
        unpack((v >> 22) & 0x3ff, 5),
    ]
}

/// The load op and clear value of a graph load.
pub(crate) fn load_op(l: Load) -> (vk::AttachmentLoadOp, vk::ClearValue) {
    match l {
        Load::Clear(c) => (
            vk::AttachmentLoadOp::CLEAR,
            vk::ClearValue {
                color: vk::ClearColorValue { float32: c },
            },
        ),
        Load::ClearDepth(d) => (
            vk::AttachmentLoadOp::CLEAR,
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: d,
                    stencil: 0,
                },
            },
        ),
        Load::Keep => (vk::AttachmentLoadOp::LOAD, vk::ClearValue::default()),
        Load::DontCare => (vk::AttachmentLoadOp::DONT_CARE, vk::ClearValue::default()),
    }
}

pub(crate) fn store_op(store: bool) -> vk::AttachmentStoreOp {
    if store {
        vk::AttachmentStoreOp::STORE
    } else {
        vk::AttachmentStoreOp::DONT_CARE
    }
}

/// Whether an output format encodes sRGB itself (else the final pass applies the curve).
pub(crate) fn is_srgb(f: vk::Format) -> bool {
    matches!(
        f,
        vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB | vk::Format::A8B8G8R8_SRGB_PACK32
    )
}

/// The sample-count flag of `n` samples per pixel (1, 2, 4, 8; anything else: 1).
pub(crate) fn sample_count(n: u32) -> vk::SampleCountFlags {
    match n {
        2 => vk::SampleCountFlags::TYPE_2,
        4 => vk::SampleCountFlags::TYPE_4,
        8 => vk::SampleCountFlags::TYPE_8,
        _ => vk::SampleCountFlags::TYPE_1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_float_decoding() {
        // 1.0: exponent 15, mantissa 0, in each channel.
        let one = 15 << 6 | (15 << 6) << 11 | (15 << 5) << 22;
        assert_eq!(decode_b10g11r11(one), [1.0, 1.0, 1.0]);
        // 0.5 red (e = 14), 2.0 green (e = 16), 1.5 blue (e = 15, m = 16/32).
        let v = (14 << 6) | ((16 << 6) << 11) | (((15 << 5) | 16) << 22);
        assert_eq!(decode_b10g11r11(v), [0.5, 2.0, 1.5]);
        assert_eq!(decode_b10g11r11(0), [0.0, 0.0, 0.0]);
        assert!(decode_b10g11r11(31 << 6)[0].is_infinite());
    }

    #[test]
    fn every_hdr_format_has_one_row_with_its_size() {
        for f in [HdrFormat::Rgba16Float, HdrFormat::B10G11R11Ufloat] {
            assert_eq!(HDR_FORMATS.iter().filter(|i| i.format == f).count(), 1);
            assert_eq!(hdr_info(f).bytes_per_pixel, f.bytes_per_pixel());
        }
        // 1.0 in half floats is 0x3c00.
        let one = [0x00, 0x3c, 0x00, 0x3c, 0x00, 0x3c, 0x00, 0x3c];
        assert_eq!(decode_hdr(HdrFormat::Rgba16Float, &one, 1), vec![[1.0; 4]]);
    }
}
