//! Clustered light culling: the screen in tiles of [`TILE_PIXELS`]², each cut along the view
//! direction into [`SLICES`] depth slices (exponentially spaced between the camera's near and
//! far planes, as Doom 2016 and Bevy do), each cluster with the list of point and spot lights
//! whose range sphere can reach it: the sphere's bounding box projected onto the screen
//! (conservatively: a box reaching behind the camera covers the whole screen) and its depth
//! range along the view. A lit pixel loops over its cluster's lights only, skipping those out
//! of its range, so a large object (a floor reached by many lights) pays per pixel only for the
//! lights near that pixel — in front or behind it too, not only beside it on screen.

use engine_core::math::{Mat4, Vec3, Vec4};

use super::punctual::{PunctualLight, MAX_LIGHTS};

/// Tile edge in pixels.
pub const TILE_PIXELS: u32 = 32;

/// The most lights a cluster lists (those holding shadow units first, then in index order;
/// lights beyond do not light its pixels).
pub const MAX_LIGHTS_PER_TILE: usize = 32;

/// Words per cluster: the counts (low 16 bits every light listed, high 16 bits how many of
/// them, listed first, hold shadow units), then the 8-bit indices four to a word.
pub const TILE_WORDS: usize = 1 + MAX_LIGHTS_PER_TILE / 4;

/// Depth slices per tile.
pub const SLICES: u32 = 16;

/// Words of the header.
pub const HEADER_WORDS: usize = 12;

/// The cluster grid as the Lit shader reads it (`LightTiles` in shaders/lit.wgsl): a header of
/// [`HEADER_WORDS`] words — tiles across, tile edge in pixels, words per cluster, slices; the
/// slice of view depth d is `floor(ln d × scale + bias)` (two f32); two unused; the camera's
/// forward direction (three f32) and one unused — then [`TILE_WORDS`] per cluster, slice by
/// slice within each tile, tiles row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct LightTiles {
    pub tiles_x: u32,
    pub tiles_y: u32,
    pub slices: u32,
    pub words: Vec<u32>,
}

impl LightTiles {
    /// The lights listed for the cluster holding pixel (`x`, `y`) at view depth `depth`.
    pub fn at(&self, x: u32, y: u32, depth: f32) -> Vec<u8> {
        self.cluster(x, y, depth).0
    }

    /// The cluster's list and how many of its first lights hold shadow units.
    pub fn cluster(&self, x: u32, y: u32, depth: f32) -> (Vec<u8>, usize) {
        let (tx, ty) = (x / TILE_PIXELS, y / TILE_PIXELS);
        if tx >= self.tiles_x || ty >= self.tiles_y {
            return (Vec::new(), 0);
        }
        let slice = self.slice(depth);
        let base =
            HEADER_WORDS + ((ty * self.tiles_x + tx) * self.slices + slice) as usize * TILE_WORDS;
        let n = (self.words[base] & 0xffff) as usize;
        let list = (0..n)
            .map(|k| (self.words[base + 1 + k / 4] >> ((k % 4) * 8)) as u8)
            .collect();
        (list, (self.words[base] >> 16) as usize)
    }

    /// The slice of view depth `depth` (the shader's formula).
    pub fn slice(&self, depth: f32) -> u32 {
        let (scale, bias) = (f32::from_bits(self.words[4]), f32::from_bits(self.words[5]));
        let s = (depth.max(1e-4).ln() * scale + bias).floor();
        (s.max(0.0) as u32).min(self.slices - 1)
    }
}

/// The slicing of a camera's view range: (scale, bias) with slice = ln d × scale + bias, from
/// its near and far planes (one slice for a projection without a usable range).
fn slicing(proj: Mat4) -> (u32, f32, f32) {
    let inv = proj.inverse();
    let depth_at = |z: f32| {
        let p = inv * Vec4::new(0.0, 0.0, z, 1.0);
        -(p.z / p.w)
    };
    let (near, far) = (depth_at(0.0), depth_at(1.0).min(1e5));
    if near.is_finite() && far.is_finite() && near > 0.0 && far > near * 1.01 {
        let scale = SLICES as f32 / (far / near).ln();
        (SLICES, scale, -near.ln() * scale)
    } else {
        (1, 0.0, 0.0)
    }
}

/// The pixel rectangle (inclusive, clamped to the screen) a light's range can cover; None when
/// it is off screen. The range sphere's box is taken along the camera's axes (a box along the
/// world's axes is up to √3 wider on screen when the camera is turned).
fn screen_rect(
    l: &PunctualLight,
    view: Mat4,
    proj: Mat4,
    w: u32,
    h: u32,
) -> Option<(u32, u32, u32, u32)> {
    let view_proj = proj * view;
    // World directions of the camera's axes: the rows of the view rotation.
    let axes = [
        view.row(0).truncate(),
        view.row(1).truncate(),
        view.row(2).truncate(),
    ];
    let full = Some((0, 0, w - 1, h - 1));
    let Some(r) = l.reach() else {
        return full;
    };
    if r <= 0.0 {
        return None;
    }
    if !l.position.is_finite() {
        return None;
    }
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let mut behind = 0;
    for corner in 0..8 {
        let sign = |bit: u32| if corner & bit == 0 { -r } else { r };
        let o = axes[0] * sign(1) + axes[1] * sign(2) + axes[2] * sign(4);
        let c = view_proj * Vec4::from((l.position + o, 1.0));
        if c.w <= 1e-4 {
            behind += 1;
            continue;
        }
        let ndc = c.truncate() / c.w;
        lo = lo.min(ndc);
        hi = hi.max(ndc);
    }
    match behind {
        0 => {}
        // Wholly behind the camera: it lights nothing in view.
        8 => return None,
        // Partly behind: it may cover any pixel.
        _ => return full,
    }
    if hi.x < -1.0 || lo.x > 1.0 || hi.y < -1.0 || lo.y > 1.0 || hi.z < 0.0 {
        return None;
    }
    let px = |v: f32, n: u32| (((v * 0.5 + 0.5) * n as f32).floor().max(0.0) as u32).min(n - 1);
    Some((px(lo.x, w), px(lo.y, h), px(hi.x, w), px(hi.y, h)))
}

/// The tile lists of a `width` × `height` frame seen through `view` and `proj` (Vulkan clip
/// space). The lights whose `with_units` entry is true (they hold shadow units this frame;
/// missing entries are false) come first in every list, counted apart: the shaders look a
/// unit up only on those lights' iterations (lavapipe pays any code inside a loop on every
/// iteration, so a lookup on all of them would cost each). A full list (MAX_LIGHTS_PER_TILE)
/// keeps those lights first, then the others in index order.
pub fn light_tiles(
    lights: &[PunctualLight],
    with_units: &[bool],
    view: Mat4,
    proj: Mat4,
    width: u32,
    height: u32,
) -> LightTiles {
    let (w, h) = (width.max(1), height.max(1));
    let tiles_x = w.div_ceil(TILE_PIXELS);
    let tiles_y = h.div_ceil(TILE_PIXELS);
    let (slices, scale, bias) = slicing(proj);
    let forward = -view.row(2).truncate();
    let mut words = vec![0u32; HEADER_WORDS + (tiles_x * tiles_y * slices) as usize * TILE_WORDS];
    words[..HEADER_WORDS].copy_from_slice(&[
        tiles_x,
        TILE_PIXELS,
        TILE_WORDS as u32,
        slices,
        scale.to_bits(),
        bias.to_bits(),
        0,
        0,
        forward.x.to_bits(),
        forward.y.to_bits(),
        forward.z.to_bits(),
        0,
    ]);
    let grid = LightTiles {
        tiles_x,
        tiles_y,
        slices,
        words: Vec::new(),
    };
    let slice_of = |d: f32| {
        let s = (d.max(1e-4).ln() * scale + bias).floor();
        (s.max(0.0) as u32).min(slices - 1)
    };
    let units = |i: usize| with_units.get(i).copied().unwrap_or(false);
    let order = (0..lights.len().min(MAX_LIGHTS))
        .filter(|&i| units(i))
        .chain((0..lights.len().min(MAX_LIGHTS)).filter(|&i| !units(i)));
    for i in order {
        let l = &lights[i];
        let shadowed = units(i) as u32;
        let Some((x0, y0, x1, y1)) = screen_rect(l, view, proj, w, h) else {
            continue;
        };
        // The view-depth range its range sphere spans (every slice for an infinite range).
        let (s0, s1) = match l.reach() {
            Some(r) if slices > 1 => {
                let d = -(view * l.position.extend(1.0)).z;
                (slice_of(d - r), slice_of(d + r))
            }
            _ => (0, slices - 1),
        };
        for ty in y0 / TILE_PIXELS..=y1 / TILE_PIXELS {
            for tx in x0 / TILE_PIXELS..=x1 / TILE_PIXELS {
                for s in s0..=s1 {
                    let base =
                        HEADER_WORDS + ((ty * tiles_x + tx) * slices + s) as usize * TILE_WORDS;
                    let n = (words[base] & 0xffff) as usize;
                    if n < MAX_LIGHTS_PER_TILE {
                        words[base + 1 + n / 4] |= (i as u32) << ((n % 4) * 8);
                        words[base] += 1 + (shadowed << 16);
                    }
                }
            }
        }
    }
    LightTiles { words, ..grid }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::CameraSetup;
    use crate::lighting::punctual::ShadowSettings;

    /// Against brute force: for world points seen at pixels, every light whose range holds the
    /// point is listed in the pixel's tile.
    #[test]
    fn a_pixel_s_tile_lists_every_light_that_reaches_what_it_sees() {
        let eye = Vec3::new(0.0, 8.0, 14.0);
        let view = engine_core::math::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::Y);
        let proj = CameraSetup::vulkan_perspective(0.9, 16.0 / 9.0, 0.1, 100.0);
        let vp = proj * view;
        let (w, h) = (320u32, 180u32);
        let lights: Vec<PunctualLight> = (0..40)
            .map(|k| {
                let f = k as f32;
                PunctualLight {
                    node: k,
                    position: Vec3::new(
                        (f * 2.1).sin() * 9.0,
                        0.5 + (f * 0.7).cos(),
                        (f * 1.3).cos() * 9.0,
                    ),
                    direction: Vec3::ZERO,
                    color: Vec3::ONE,
                    intensity: 1.0,
                    // Light 39 sits behind the camera and reaches in front of it.
                    range: Some(if k == 39 { 20.0 } else { 1.0 + (k % 3) as f32 }),
                    cone: None,
                    shadows: ShadowSettings::default(),
                    mask: None,
                }
            })
            .map(|mut l| {
                if l.node == 39 {
                    l.position = eye + Vec3::new(0.0, 0.0, 3.0);
                }
                l
            })
            .collect();
        let tiles = light_tiles(&lights, &[], view, proj, w, h);
        assert_eq!((tiles.tiles_x, tiles.tiles_y), (10, 6));
        let mut checked = 0;
        for k in 0..20000 {
            let f = k as f32;
            let p = Vec3::new(
                (f * 0.123).sin() * 12.0,
                (f * 0.071).cos().abs() * 2.0,
                (f * 0.037).sin() * 12.0,
            );
            let c = vp * Vec4::from((p, 1.0));
            if c.w <= 0.1 {
                continue;
            }
            let ndc = c.truncate() / c.w;
            if ndc.x.abs() >= 1.0 || ndc.y.abs() >= 1.0 {
                continue;
            }
            let x = ((ndc.x * 0.5 + 0.5) * w as f32) as u32;
            let y = ((ndc.y * 0.5 + 0.5) * h as f32) as u32;
            let depth = -(view * p.extend(1.0)).z;
            let listed = tiles.at(x, y, depth);
            if listed.len() == MAX_LIGHTS_PER_TILE {
                continue;
            }
            for (i, l) in lights.iter().enumerate() {
                if p.distance(l.position) < l.range.unwrap() {
                    assert!(
                        listed.contains(&(i as u8)),
                        "pixel ({x}, {y}) sees {p}, reached by light {i}: {listed:?}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 1000, "{checked}");
        // A light behind the camera, out of its range of the view, is in no tile.
        let behind = PunctualLight {
            position: eye + Vec3::new(0.0, 0.0, 10.0),
            range: Some(1.0),
            ..lights[0].clone()
        };
        let t = light_tiles(&[behind], &[], view, proj, w, h);
        assert!(t.words[HEADER_WORDS..].iter().all(|w| *w == 0));
        // Depth culls: a small light 5 m in front of the camera is listed at its own depth
        // and not at 30 m behind it, in the same tile.
        let near = PunctualLight {
            position: eye + (Vec3::ZERO - eye).normalize() * 5.0,
            range: Some(0.5),
            ..lights[0].clone()
        };
        let t = light_tiles(std::slice::from_ref(&near), &[], view, proj, w, h);
        let c = vp * near.position.extend(1.0);
        let ndc = c.truncate() / c.w;
        let (x, y) = (
            ((ndc.x * 0.5 + 0.5) * w as f32) as u32,
            ((ndc.y * 0.5 + 0.5) * h as f32) as u32,
        );
        assert_eq!(t.slices, SLICES);
        assert_eq!(t.at(x, y, 5.0), vec![0]);
        assert_eq!(t.at(x, y, 4.6), vec![0]);
        assert_eq!(t.at(x, y, 30.0), Vec::<u8>::new());
        assert_eq!(t.at(x, y, 0.5), Vec::<u8>::new());
    }

    #[test]
    fn tiles_cap_their_lists_and_tiny_frames_work() {
        let proj = CameraSetup::vulkan_perspective(1.0, 1.0, 0.1, 10.0);
        let view =
            engine_core::math::camera::rh::view::look_at_mat4(Vec3::Z * 5.0, Vec3::ZERO, Vec3::Y);
        let many: Vec<PunctualLight> = (0..50)
            .map(|k| PunctualLight {
                node: k,
                position: Vec3::ZERO,
                direction: Vec3::ZERO,
                color: Vec3::ONE,
                intensity: 1.0,
                range: None,
                cone: None,
                shadows: ShadowSettings::default(),
                mask: None,
            })
            .collect();
        let t = light_tiles(&many, &[], view, proj, 1, 1);
        assert_eq!((t.tiles_x, t.tiles_y), (1, 1));
        for depth in [0.1, 1.0, 5.0, 9.9] {
            assert_eq!(
                t.at(0, 0, depth),
                (0..MAX_LIGHTS_PER_TILE as u8).collect::<Vec<_>>()
            );
        }
        // Lights holding units come first, counted apart; a full list keeps them.
        let mut with_units = vec![false; 50];
        for i in [3, 40, 49] {
            with_units[i] = true;
        }
        let t = light_tiles(&many, &with_units, view, proj, 1, 1);
        let (list, shadowed) = t.cluster(0, 0, 1.0);
        assert_eq!(shadowed, 3);
        let others = (0..50u8).filter(|i| ![3, 40, 49].contains(i));
        let want: Vec<u8> = [3, 40, 49].into_iter().chain(others).take(32).collect();
        assert_eq!(list, want);
        let t = light_tiles(&[], &[], view, proj, 0, 0);
        assert_eq!(t.at(0, 0, 1.0), Vec::<u8>::new());
        // A projection without a usable depth range: one slice, tiles only.
        let t = light_tiles(&many[..1], &[], view, Mat4::IDENTITY, 8, 8);
        assert_eq!(t.slices, 1);
        assert_eq!(t.at(0, 0, 3.0), vec![0]);
    }
}
