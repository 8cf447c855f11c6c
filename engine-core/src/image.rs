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
#[derive(Debug, Clone, PartialEq)]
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
        let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
            .map_err(|e| e.to_string())?;
        for header in &meta.headers {
            let size = header.layer_size;
            if size.width() > MAX_DIMENSION as usize || size.height() > MAX_DIMENSION as usize {
                return Err(format!(
                    "{}x{} exceeds the {MAX_DIMENSION} pixel limit",
                    size.width(),
                    size.height()
                ));
            }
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
            .map_err(|e| e.to_string())?;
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
}
