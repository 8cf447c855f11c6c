//! A picture of the gravity field on an axis-aligned plane, for level designers
//! (`game gravity --slice`). Legend (also in `docs/gravity.md`):
//!
//! - hue: the direction of the pull within the plane (0° red = toward +u, 90° yellow-green =
//!   toward +v, 180° cyan = toward -u, 270° violet = toward -v);
//! - saturation: how much of the pull lies in the plane (white-ish = pulling through it);
//! - brightness: magnitude relative to the largest in the picture (a region's zero band is dim
//!   but not black); last-resort and global tiers at half brightness; black where nothing
//!   applies;
//! - white lines: region outlines (where the set of applying sources changes);
//! - black arrows on a grid: the direction of the pull.
//!
//! Image axes: slicing `y` looks down from +Y with +X to the right and -Z up; slicing `z`
//! looks from +Z with +X right and +Y up; slicing `x` looks from +X with -Z right and +Y up.

pub use engine_core::canvas::hsv;
use engine_core::canvas::{Canvas, BLACK, WHITE};
use engine_core::math::{Vec2, Vec3};

use super::{Applied, GravityField, MIN_ACCELERATION};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    /// World directions of the image's u (right) and v (up) axes.
    pub fn basis(self) -> (Vec3, Vec3) {
        match self {
            Axis::X => (Vec3::NEG_Z, Vec3::Y),
            Axis::Y => (Vec3::X, Vec3::NEG_Z),
            Axis::Z => (Vec3::X, Vec3::Y),
        }
    }

    pub fn normal(self) -> Vec3 {
        match self {
            Axis::X => Vec3::X,
            Axis::Y => Vec3::Y,
            Axis::Z => Vec3::Z,
        }
    }

    /// The world point at plane coordinates (u, v) on the plane `axis = offset`.
    pub fn point(self, offset: f32, uv: Vec2) -> Vec3 {
        let (u, v) = self.basis();
        self.normal() * offset + u * uv.x + v * uv.y
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slice {
    pub axis: Axis,
    pub offset: f32,
    /// Plane coordinates of the picture's lower-left and upper-right corners.
    pub min: Vec2,
    pub max: Vec2,
    /// Pixels along the longer side.
    pub size: u32,
}

impl Slice {
    /// A slice framing every bounded source whose bounds cross the plane, with a 10% margin
    /// (a 20 m square around the origin when none does).
    pub fn framing(field: &GravityField, axis: Axis, offset: f32, size: u32) -> Slice {
        let (bu, bv) = axis.basis();
        let n = axis.normal();
        let mut min = Vec2::splat(f32::INFINITY);
        let mut max = Vec2::splat(f32::NEG_INFINITY);
        for s in field.sources() {
            let Some((lo, hi)) = s.world_bounds() else {
                continue;
            };
            if !(lo.dot(n) <= offset && offset <= hi.dot(n)) {
                continue;
            }
            for corner in 0..8 {
                let c = Vec3::new(
                    if corner & 1 == 0 { lo.x } else { hi.x },
                    if corner & 2 == 0 { lo.y } else { hi.y },
                    if corner & 4 == 0 { lo.z } else { hi.z },
                );
                let uv = Vec2::new(c.dot(bu), c.dot(bv));
                min = min.min(uv);
                max = max.max(uv);
            }
        }
        if !(min.is_finite() && max.is_finite()) {
            min = Vec2::splat(-10.0);
            max = Vec2::splat(10.0);
        }
        let margin = (max - min).max_element().max(1.0) * 0.1;
        Slice {
            axis,
            offset,
            min: min - margin,
            max: max + margin,
            size,
        }
    }

    /// Checks that the slice can be drawn: finite offset and corners, `min < max` with a
    /// finite span on both axes (`u1 - u0` can overflow although both are finite), and a size
    /// of 1..=8192 pixels.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.offset.is_finite() && self.min.is_finite() && self.max.is_finite()) {
            return Err(format!(
                "the slice must be finite (offset {}, u {}..{}, v {}..{})",
                self.offset, self.min.x, self.max.x, self.min.y, self.max.y
            ));
        }
        let span = self.max - self.min;
        if !span.is_finite() {
            return Err(format!(
                "the slice's span overflows (u {}..{}, v {}..{}): each side must be below {:e} m",
                self.min.x,
                self.max.x,
                self.min.y,
                self.max.y,
                f32::MAX
            ));
        }
        if !(span.x > 0.0 && span.y > 0.0) {
            return Err(format!(
                "the slice needs u0 < u1 and v0 < v1 (u {}..{}, v {}..{})",
                self.min.x, self.max.x, self.min.y, self.max.y
            ));
        }
        if self.size == 0 || self.size > 8192 {
            return Err(format!(
                "the slice size must be 1..=8192 pixels, got {}",
                self.size
            ));
        }
        Ok(())
    }

    /// Picture size in pixels (the longer side is `size`, the other keeps the aspect).
    pub fn dimensions(&self) -> (u32, u32) {
        let e = (self.max - self.min).max(Vec2::splat(1e-6));
        let size = self.size.max(1);
        if e.x >= e.y {
            (size, ((size as f32 * e.y / e.x).round() as u32).max(1))
        } else {
            (((size as f32 * e.x / e.y).round() as u32).max(1), size)
        }
    }

    /// Plane coordinates of the centre of pixel (i, j), j counted downward.
    pub fn pixel_uv(&self, i: u32, j: u32) -> Vec2 {
        let (w, h) = self.dimensions();
        Vec2::new(
            self.min.x + (i as f32 + 0.5) / w as f32 * (self.max.x - self.min.x),
            self.max.y - (j as f32 + 0.5) / h as f32 * (self.max.y - self.min.y),
        )
    }
}

/// The picture and the magnitude that maps to full brightness (m/s²).
#[derive(Debug, Clone)]
pub struct Picture {
    pub canvas: Canvas,
    pub max_magnitude: f32,
}

/// Spacing of the arrow grid, in pixels.
pub const ARROW_SPACING: u32 = 24;

/// Draws the slice; an invalid one ([`Slice::validate`]) is an error, nothing is drawn.
pub fn render(field: &GravityField, slice: &Slice) -> Result<Picture, String> {
    slice.validate()?;
    let (w, h) = slice.dimensions();
    let (bu, bv) = slice.axis.basis();
    let mut samples = Vec::with_capacity((w * h) as usize);
    let mut max_magnitude = 0.0f32;
    for j in 0..h {
        for i in 0..w {
            let p = slice.axis.point(slice.offset, slice.pixel_uv(i, j));
            let (s, ids) = field.sample_with_sources(p, Vec3::Y);
            // Region identity: tier and the applying ids (FNV-1a over them).
            let mut key = 0xcbf2_9ce4_8422_2325u64 ^ s.tier as u64;
            for id in &ids {
                key = (key ^ u64::from(id.0)).wrapping_mul(0x100_0000_01b3);
            }
            max_magnitude = max_magnitude.max(s.acceleration.length());
            samples.push((s, key));
        }
    }
    let mut canvas = Canvas::new(w, h, BLACK);
    for j in 0..h {
        for i in 0..w {
            let (s, key) = samples[(j * w + i) as usize];
            let a = s.acceleration;
            let m = a.length();
            let colour = if s.tier == Applied::Nothing {
                [0, 0, 0]
            } else {
                let inplane = Vec2::new(a.dot(bu), a.dot(bv));
                let hue = inplane.y.atan2(inplane.x).to_degrees();
                let sat = if m > MIN_ACCELERATION {
                    inplane.length() / m
                } else {
                    0.0
                };
                let rel = if max_magnitude > 0.0 {
                    m / max_magnitude
                } else {
                    0.0
                };
                let mut v = 0.15 + 0.85 * rel;
                if matches!(s.tier, Applied::LastResort | Applied::Global) {
                    v *= 0.5;
                }
                hsv(hue, sat, v)
            };
            let edge = (i + 1 < w && samples[(j * w + i + 1) as usize].1 != key)
                || (j + 1 < h && samples[((j + 1) * w + i) as usize].1 != key);
            canvas.put(i as i64, j as i64, if edge { WHITE } else { colour });
        }
    }
    // Arrows at the centre of each grid cell.
    let half = ARROW_SPACING / 2;
    for j in (half..h).step_by(ARROW_SPACING as usize) {
        for i in (half..w).step_by(ARROW_SPACING as usize) {
            let (s, _) = samples[(j * w + i) as usize];
            if s.acceleration.length() <= MIN_ACCELERATION {
                continue;
            }
            let a = s.acceleration;
            // Image y grows downward.
            let d = Vec2::new(a.dot(bu), -a.dot(bv));
            let c = Vec2::new(i as f32, j as f32);
            if d.length() < 0.2 * a.length() {
                // Pulling through the plane: a dot.
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    canvas.put(i as i64 + di, j as i64 + dj, BLACK);
                }
                continue;
            }
            let d = d.normalize();
            let len = ARROW_SPACING as f32 * 0.4;
            let tip = c + d * len;
            canvas.line(c - d * len, tip, BLACK);
            let side = Vec2::new(-d.y, d.x);
            canvas.line(tip, tip - d * 4.0 + side * 3.0, BLACK);
            canvas.line(tip, tip - d * 4.0 - side * 3.0, BLACK);
        }
    }
    Ok(Picture {
        canvas,
        max_magnitude,
    })
}
