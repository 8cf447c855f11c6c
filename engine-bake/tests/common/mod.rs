//! Geometry the baker's tests and bench share: quads, boxes and the white furnace.

#![allow(dead_code)]

use engine_bake::{BakeScene, Surface};
use engine_core::math::Vec3;

/// The quad centred at `c` spanned by half axes `u` and `v` (two triangles).
pub fn quad(t: &mut Vec<[Vec3; 3]>, c: Vec3, u: Vec3, v: Vec3) {
    let (a, b, cc, d) = (c - u - v, c + u - v, c + u + v, c - u + v);
    t.push([a, b, cc]);
    t.push([a, cc, d]);
}

/// The box of half extents `h` at `c` (two triangles a face).
pub fn cuboid(t: &mut Vec<[Vec3; 3]>, c: Vec3, h: Vec3) {
    for axis in 0..3 {
        for s in [-1.0f32, 1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = s * h[axis];
            let mut u = Vec3::ZERO;
            u[(axis + 1) % 3] = h[(axis + 1) % 3];
            let mut v = Vec3::ZERO;
            v[(axis + 2) % 3] = h[(axis + 2) % 3];
            quad(t, c + n, u, v);
        }
    }
}

/// `n` copies of one surface.
pub fn surfaces(n: usize, albedo: f32, emission: Vec3) -> Vec<Surface> {
    vec![
        Surface {
            albedo: Vec3::splat(albedo),
            emission,
        };
        n
    ]
}

/// The white furnace: the closed box [-1, 1]³ of albedo `albedo` emitting `emission`
/// everywhere, no sky.
pub fn furnace(albedo: f32, emission: Vec3) -> BakeScene {
    let mut t = Vec::new();
    cuboid(&mut t, Vec3::ZERO, Vec3::ONE);
    let n = t.len();
    BakeScene::new(t, surfaces(n, albedo, emission), Vec3::ZERO).expect("a valid furnace")
}
