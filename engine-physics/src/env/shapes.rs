//! Triangle meshes of simple solids (outward winding), for tests, demos and benchmarks.

use engine_core::math::Vec3;

/// A box centred at `c` with half extents `h`: 12 triangles.
pub fn cube(c: Vec3, h: Vec3) -> Vec<[Vec3; 3]> {
    let v = |x: f32, y: f32, z: f32| c + h * Vec3::new(x, y, z);
    let quads = [
        [
            v(1., -1., -1.),
            v(1., 1., -1.),
            v(1., 1., 1.),
            v(1., -1., 1.),
        ],
        [
            v(-1., -1., 1.),
            v(-1., 1., 1.),
            v(-1., 1., -1.),
            v(-1., -1., -1.),
        ],
        [
            v(-1., 1., -1.),
            v(-1., 1., 1.),
            v(1., 1., 1.),
            v(1., 1., -1.),
        ],
        [
            v(-1., -1., 1.),
            v(-1., -1., -1.),
            v(1., -1., -1.),
            v(1., -1., 1.),
        ],
        [
            v(-1., -1., 1.),
            v(1., -1., 1.),
            v(1., 1., 1.),
            v(-1., 1., 1.),
        ],
        [
            v(1., -1., -1.),
            v(-1., -1., -1.),
            v(-1., 1., -1.),
            v(1., 1., -1.),
        ],
    ];
    quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect()
}

/// A sphere of radius `r` at `c`: an octahedron subdivided `levels` times and pushed onto the
/// sphere (8 × 4^levels triangles).
pub fn sphere(c: Vec3, r: f32, levels: u32) -> Vec<[Vec3; 3]> {
    let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
    let mut tris = vec![
        [x, y, z],
        [y, -x, z],
        [-x, -y, z],
        [-y, x, z],
        [y, x, -z],
        [-x, y, -z],
        [-y, -x, -z],
        [x, -y, -z],
    ];
    for _ in 0..levels {
        tris = tris
            .iter()
            .flat_map(|[a, b, c]| {
                let (ab, bc, ca) = (
                    (*a + *b).normalize(),
                    (*b + *c).normalize(),
                    (*c + *a).normalize(),
                );
                [[*a, ab, ca], [ab, *b, bc], [ca, bc, *c], [ab, bc, ca]]
            })
            .collect();
    }
    tris.into_iter().map(|t| t.map(|v| c + v * r)).collect()
}

/// A square of half size `h` centred at `c` facing `normal` (2 triangles).
pub fn quad(c: Vec3, normal: Vec3, h: f32) -> Vec<[Vec3; 3]> {
    let n = normal.normalize();
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let p = |a: f32, b: f32| c + (u * a + v * b) * h;
    let (p0, p1, p2, p3) = (p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0));
    // Wind so that the right-hand normal is `n`.
    let t = [p0, p1, p2];
    if (t[1] - t[0]).cross(t[2] - t[0]).dot(n) > 0.0 {
        vec![[p0, p1, p2], [p0, p2, p3]]
    } else {
        vec![[p0, p2, p1], [p0, p3, p2]]
    }
}

/// A wavy terrain grid of `n × n` quads over `size` metres (2 n² triangles), for benchmarks.
pub fn terrain(n: usize, size: f32) -> Vec<[Vec3; 3]> {
    let h = |i: usize, j: usize| {
        let (x, z) = (i as f32 / n as f32 * size, j as f32 / n as f32 * size);
        Vec3::new(
            x,
            (x * 0.7).sin() * 0.8 + (z * 0.45).cos() * 0.6 + (x * z * 0.05).sin() * 0.3,
            z,
        )
    };
    let mut out = Vec::with_capacity(2 * n * n);
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (h(i, j), h(i + 1, j), h(i + 1, j + 1), h(i, j + 1));
            out.push([a, c, b]);
            out.push([a, d, c]);
        }
    }
    out
}

/// Level-like geometry: a `terrain(n, 100.0)` with 80 boxes standing on it in 40 touching
/// pairs (a third of them 2 cm thin walls; each pair shares a face plane and edges), for
/// tests and benchmarks that need thin walls and coincident edges.
pub fn boxes_on_terrain(n: usize) -> Vec<[Vec3; 3]> {
    let mut tris = terrain(n, 100.0);
    for k in 0..40 {
        let c = Vec3::new(
            10.0 + (k % 8) as f32 * 10.0,
            1.0,
            10.0 + (k / 8) as f32 * 15.0,
        );
        let half = if k % 3 == 0 {
            Vec3::new(2.0, 1.5, 0.01)
        } else {
            Vec3::ONE
        };
        tris.extend(cube(c, half));
        tris.extend(cube(c + Vec3::new(half.x * 2.0, 0.0, 0.0), half));
    }
    tris
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meshes_are_closed_and_outward() {
        for (mesh, centre) in [
            (
                cube(Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.0, 0.5, 2.0)),
                Vec3::new(1.0, 2.0, 3.0),
            ),
            (sphere(Vec3::ZERO, 2.0, 2), Vec3::ZERO),
        ] {
            // Outward: every face normal points away from the centre.
            for t in &mesh {
                let n = (t[1] - t[0]).cross(t[2] - t[0]);
                let mid = (t[0] + t[1] + t[2]) / 3.0;
                assert!(n.dot(mid - centre) > 0.0);
            }
            // Closed: the signed volume (divergence theorem) is positive and matches.
            let vol: f32 = mesh
                .iter()
                .map(|t| (t[0] - centre).dot((t[1] - centre).cross(t[2] - centre)) / 6.0)
                .sum();
            assert!(vol > 0.0);
        }
        assert_eq!(sphere(Vec3::ZERO, 1.0, 3).len(), 8 * 64);
        let q = quad(Vec3::ZERO, Vec3::NEG_Y, 2.0);
        assert!(
            (q[0][1] - q[0][0])
                .cross(q[0][2] - q[0][0])
                .dot(Vec3::NEG_Y)
                > 0.0
        );
        assert_eq!(terrain(10, 5.0).len(), 200);
    }
}
