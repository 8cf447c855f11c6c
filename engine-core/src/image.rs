//! Image decoding: PNG and JPEG to 8-bit RGBA (`image` crate, only those two codecs), and
//! OpenEXR to a linear floating-point [`HdrImage`] (`exr` crate) for lightmaps and
//! environment maps.

use std::path::Path;

use crate::error::ImportError;
use crate::scene::Image;

/// Largest width or height accepted from a file: 16384 (Vulkan's common maxImageDimension2D).
pub const MAX_DIMENSION: u32 = 16384;
/// Largest decoder allocation accepted (bounds memory on hostile headers).
pub const MAX_DECODE_BYTES: u64 = 1 << 30;

/// Decodes PNG or JPEG bytes (format sniffed from the content) into RGBA8.
/// Errors are plain strings; the importer wraps them with the image's index and URI.
pub fn decode_rgba8(bytes: &[u8], source: &str) -> Result<Image, String> {
    let format = image::guess_format(bytes)
        .map_err(|_| "not a PNG or JPEG file (unrecognised signature)".to_string())?;
    if !matches!(format, image::ImageFormat::Png | image::ImageFormat::Jpeg) {
        return Err(format!(
            "{format:?} images are not supported (PNG and JPEG only)"
        ));
    }
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_DIMENSION);
    limits.max_image_height = Some(MAX_DIMENSION);
    limits.max_alloc = Some(MAX_DECODE_BYTES);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| e.to_string())?;
    let rgba = img.into_rgba8();
    Ok(Image {
        source: source.to_string(),
        width: rgba.width(),
        height: rgba.height(),
        pixels: rgba.into_raw(),
    })
}

/// A linear HDR image: RGBA `f32`, rows top to bottom.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HdrImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 4]>,
}

impl HdrImage {
    pub fn texel(&self, x: u32, y: u32) -> [f32; 4] {
        self.pixels[(y * self.width + x) as usize]
    }

    /// Reads the first RGBA layer of an OpenEXR file (a missing alpha channel reads as 1).
    pub fn load_exr(path: impl AsRef<Path>) -> Result<HdrImage, ImportError> {
        let path = path.as_ref();
        if !path.exists() {
            return Err(ImportError::FileNotFound {
                path: path.to_path_buf(),
            });
        }
        let bytes = std::fs::read(path).map_err(|e| ImportError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::decode_exr(&bytes).map_err(|message| ImportError::Exr {
            path: path.to_path_buf(),
            message,
        })
    }

    /// Decodes OpenEXR bytes.
    pub fn decode_exr(bytes: &[u8]) -> Result<HdrImage, String> {
        use exr::prelude::*;
        // Check the declared size before the pixel storage is allocated from it.
        // The exr crate swaps an inverted data window's corners silently; read the windows as
        // written and refuse one whose maximum lies before its minimum.
        for [x0, y0, x1, y1] in raw_data_windows(bytes)? {
            if x1 < x0 || y1 < y0 {
                return Err(format!(
                    "the data window is inverted (min {x0},{y0}, max {x1},{y1}): the maximum corner must not lie before the minimum"
                ));
            }
        }
        let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
            .map_err(|e| format!("not a readable OpenEXR file ({e})"))?;
        let mut chunks = 0usize;
        for header in &meta.headers {
            let size = header.layer_size;
            if size.width() > MAX_DIMENSION as usize || size.height() > MAX_DIMENSION as usize {
                return Err(format!(
                    "{}x{} exceeds the {MAX_DIMENSION} pixel limit",
                    size.width(),
                    size.height()
                ));
            }
            let decoded = size.area().saturating_mul(std::mem::size_of::<[f32; 4]>());
            if decoded > MAX_HDR_BYTES {
                return Err(format!(
                    "{}x{} decodes to {} MiB of RGBA floats, over the {} MiB budget for one HDR image",
                    size.width(),
                    size.height(),
                    decoded >> 20,
                    MAX_HDR_BYTES >> 20
                ));
            }
            chunks = chunks.saturating_add(header.chunk_count);
        }
        // Every chunk has an 8-byte offset-table entry and at least an 8-byte header of its
        // own: a file shorter than that cannot hold the pixels it declares (checked before the
        // pixel storage is allocated from the declared size).
        let least = chunks.saturating_mul(16);
        if bytes.len() < least {
            return Err(format!(
                "the file is {} bytes but its header declares {chunks} blocks of pixels, which need at least {least} bytes: it is truncated",
                bytes.len()
            ));
        }
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .rgba_channels(
                |resolution, _channels| {
                    let w = resolution.width();
                    let h = resolution.height();
                    HdrImage {
                        width: w as u32,
                        height: h as u32,
                        pixels: vec![[0.0; 4]; w * h],
                    }
                },
                |img: &mut HdrImage, pos, (r, g, b, a): (f32, f32, f32, f32)| {
                    let i = pos.y() * img.width as usize + pos.x();
                    img.pixels[i] = [r, g, b, a];
                },
            )
            .first_valid_layer()
            .all_attributes()
            .non_parallel()
            .from_buffered(std::io::Cursor::new(bytes))
            .map_err(|e| {
                format!(
                    "its pixels cannot be read: the file is damaged or truncated (decoder: {e})"
                )
            })?;
        Ok(image.layer_data.channel_data.pixels)
    }

    /// Writes the image as a 32-bit float RGBA OpenEXR file.
    pub fn save_exr(&self, path: impl AsRef<Path>) -> Result<(), String> {
        use exr::prelude::*;
        let w = self.width as usize;
        write_rgba_file(path, w, self.height as usize, |x, y| {
            let p = self.pixels[y * w + x];
            (p[0], p[1], p[2], p[3])
        })
        .map_err(|e| e.to_string())
    }
}

/// The largest decoded OpenEXR image, in bytes of RGBA `f32` (1 GiB: 16384 × 4096 or 8192²);
/// checked before anything is allocated from the file's declared size.
pub const MAX_HDR_BYTES: usize = 1 << 30;

/// The data windows of every header of an OpenEXR file as written (xMin, yMin, xMax, yMax),
/// read without the exr crate (which normalises them). Bounded by the bytes present.
fn raw_data_windows(bytes: &[u8]) -> Result<Vec<[i32; 4]>, String> {
    const MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];
    let truncated = || "the file ends inside its header: it is truncated".to_string();
    if bytes.len() < 8 || bytes[..4] != MAGIC {
        return Err("not an OpenEXR file (no OpenEXR signature)".into());
    }
    let flags = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]);
    let multipart = flags & 0x1000 != 0;
    let cstr = |at: usize| -> Result<(&[u8], usize), String> {
        let rest = bytes.get(at..).ok_or_else(truncated)?;
        let n = rest.iter().position(|&b| b == 0).ok_or_else(truncated)?;
        Ok((&rest[..n], at + n + 1))
    };
    let mut windows = Vec::new();
    let mut at = 8;
    loop {
        // One header: attributes until an empty name.
        let mut window = None;
        loop {
            let (name, next) = cstr(at)?;
            if name.is_empty() {
                at = next;
                break;
            }
            let (kind, next) = cstr(next)?;
            let size = bytes.get(next..next + 4).ok_or_else(truncated)?;
            let size = i32::from_le_bytes([size[0], size[1], size[2], size[3]]);
            let size = usize::try_from(size).map_err(|_| "an attribute has a negative size")?;
            let value = bytes.get(next + 4..next + 4 + size).ok_or_else(truncated)?;
            if name == b"dataWindow" && kind == b"box2i" && value.len() == 16 {
                let v = |k: usize| {
                    i32::from_le_bytes([value[k], value[k + 1], value[k + 2], value[k + 3]])
                };
                window = Some([v(0), v(4), v(8), v(12)]);
            }
            at = next + 4 + size;
        }
        windows.extend(window);
        // Multi-part files list headers until an empty one.
        if !multipart || bytes.get(at) == Some(&0) || bytes.get(at).is_none() {
            break;
        }
    }
    Ok(windows)
}

/// sRGB electro-optical transfer: encoded [0,1] -> linear.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear -> sRGB encoded, clamped to [0,1]; NaN encodes as 0.
pub fn linear_to_srgb(c: f32) -> f32 {
    if c.is_nan() {
        return 0.0;
    }
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve_known_values() {
        // sRGB 0.5 is 0.21404 linear (IEC 61966-2-1); both ends are fixed points.
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-5);
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        for i in 0..=255 {
            let c = i as f32 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 1e-5);
        }
        assert_eq!(linear_to_srgb(-3.0), 0.0);
        assert!((linear_to_srgb(f32::INFINITY) - 1.0).abs() < 1e-6);
        assert_eq!(linear_to_srgb(f32::NAN), 0.0);
    }

    #[test]
    fn png_round_trip_and_rejections() {
        let mut png = Vec::new();
        let src = image::RgbaImage::from_fn(3, 2, |x, y| {
            image::Rgba([x as u8 * 80, y as u8 * 200, 7, 255])
        });
        src.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let img = decode_rgba8(&png, "t.png").unwrap();
        assert_eq!((img.width, img.height), (3, 2));
        assert_eq!(img.texel(2, 1), [160, 200, 7, 255]);
        // Truncated file, garbage, and an unsupported format all fail with a message.
        assert!(decode_rgba8(&png[..png.len() / 2], "t.png").is_err());
        assert!(decode_rgba8(b"hello world", "x")
            .unwrap_err()
            .contains("signature"));
        assert!(decode_rgba8(b"GIF89a\x01\x00\x01\x00", "x")
            .unwrap_err()
            .contains("not supported"));
    }

    #[test]
    fn png_with_absurd_dimensions_is_rejected_without_allocating() {
        // A valid PNG signature + IHDR claiming 100000 x 100000 pixels.
        let mut png = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
        let mut ihdr = Vec::new();
        ihdr.extend_from_slice(b"IHDR");
        ihdr.extend_from_slice(&100_000u32.to_be_bytes());
        ihdr.extend_from_slice(&100_000u32.to_be_bytes());
        ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
        png.extend_from_slice(&13u32.to_be_bytes());
        png.extend_from_slice(&ihdr);
        png.extend_from_slice(&crc32(&ihdr).to_be_bytes());
        let err = decode_rgba8(&png, "huge.png").unwrap_err();
        assert!(
            err.to_lowercase().contains("limit") || err.contains("dimension"),
            "{err}"
        );
    }

    fn crc32(data: &[u8]) -> u32 {
        let mut c = 0xffff_ffffu32;
        for &b in data {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }

    #[test]
    fn exr_round_trip_keeps_hdr_values() {
        let dir = std::env::temp_dir().join(format!("alone-exr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.exr");
        let img = HdrImage {
            width: 4,
            height: 3,
            pixels: (0..12)
                .map(|i| [i as f32 * 10.5, 1e-4, -2.0, 0.5])
                .collect(),
        };
        img.save_exr(&path).unwrap();
        let back = HdrImage::load_exr(&path).unwrap();
        assert_eq!((back.width, back.height), (4, 3));
        assert_eq!(back.texel(3, 2), [115.5, 1e-4, -2.0, 0.5]);
        assert_eq!(back, img);
        // Not an EXR, and a missing file: typed errors.
        std::fs::write(dir.join("bad.exr"), b"definitely not exr").unwrap();
        assert!(matches!(
            HdrImage::load_exr(dir.join("bad.exr")),
            Err(ImportError::Exr { .. })
        ));
        assert!(matches!(
            HdrImage::load_exr(dir.join("none.exr")),
            Err(ImportError::FileNotFound { .. })
        ));
        let bytes = std::fs::read(&path).unwrap();
        assert!(HdrImage::decode_exr(&bytes[..bytes.len() / 2]).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Overwrites a box2i attribute's value in an EXR file's header.
    fn patch_window(bytes: &mut [u8], name: &[u8], v: [i32; 4]) {
        let pos = bytes.windows(name.len()).position(|w| w == name).unwrap();
        let at = pos + name.len() + b"box2i\0".len() + 4;
        for (k, x) in v.iter().enumerate() {
            bytes[at + 4 * k..at + 4 * k + 4].copy_from_slice(&x.to_le_bytes());
        }
    }

    fn small_exr() -> Vec<u8> {
        // One folder per call: tests run in parallel in one process and each removes its own.
        static CALLS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("alone-exr-w-{}-{call}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let img = HdrImage {
            width: 4,
            height: 3,
            pixels: vec![[1.0, 2.0, 3.0, 1.0]; 12],
        };
        img.save_exr(dir.join("t.exr")).unwrap();
        let b = std::fs::read(dir.join("t.exr")).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        b
    }

    /// An inverted data window was read as if its corners were swapped (the exr crate
    /// normalises it): it is an error saying so.
    #[test]
    fn exr_inverted_data_window_is_an_error() {
        let good = small_exr();
        assert_eq!(raw_data_windows(&good).unwrap(), vec![[0, 0, 3, 2]]);
        let mut inv = good.clone();
        patch_window(&mut inv, b"dataWindow\0", [3, 2, 0, 0]);
        let e = HdrImage::decode_exr(&inv).unwrap_err();
        assert!(e.contains("data window is inverted"), "{e}");
        let mut inv_y = good.clone();
        patch_window(&mut inv_y, b"dataWindow\0", [0, 2, 3, 0]);
        assert!(HdrImage::decode_exr(&inv_y)
            .unwrap_err()
            .contains("inverted"));
        // A header cut short is a truncation, not a panic.
        for n in [0, 4, 8, 20, 40, 80] {
            assert!(HdrImage::decode_exr(&good[..n]).is_err(), "{n} bytes");
        }
    }

    /// A header declaring 16384² pixels with no pixel data is refused from the sizes alone,
    /// before the decoder allocates the image; one within the dimension limit but over the HDR
    /// budget is refused with the budget named.
    #[test]
    fn exr_declared_size_is_checked_against_data_and_budget() {
        let good = small_exr();
        let mut huge = good.clone();
        patch_window(&mut huge, b"dataWindow\0", [0, 0, 16383, 16383]);
        patch_window(&mut huge, b"displayWindow\0", [0, 0, 16383, 16383]);
        let e = HdrImage::decode_exr(&huge).unwrap_err();
        assert!(e.contains("budget"), "{e}");
        let mut wide = good.clone();
        // 16384 × 2048: 512 MiB, within the budget, but 2048 rows of blocks are not there.
        patch_window(&mut wide, b"dataWindow\0", [0, 0, 16383, 2047]);
        patch_window(&mut wide, b"displayWindow\0", [0, 0, 16383, 2047]);
        let e = HdrImage::decode_exr(&wide).unwrap_err();
        assert!(e.contains("truncated"), "{e}");
    }
}
