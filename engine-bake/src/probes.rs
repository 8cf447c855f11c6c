//! Light probes: the radiance arriving at a point, projected onto L2 spherical harmonics
//! (engine-core's basis, the renderer's), and a regular grid of them that a moving object
//! samples with trilinear weights.
//!
//! Why a grid and not Unity's tetrahedra: a grid needs no tetrahedralisation (a robust 3D
//! Delaunay is a project of its own), its lookup is a division, and its weights are continuous
//! everywhere and sum to one by construction. It spends probes where nothing moves; authored
//! probe groups with tetrahedral interpolation remain open (docs/baking.md).

use engine_core::math::{UVec3, Vec3};
use engine_core::sh::sh_basis;

use crate::{BakeScene, Pcg32, TraceSettings};

/// A probe: radiance SH coefficients (not convolved; `engine_core::sh::irradiance_over_pi`
/// gives the renderer's ambient form) and their standard errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    pub radiance: [Vec3; 9],
    pub standard_error: [Vec3; 9],
    /// The share of its directions whose first hit is a back face: near 1 inside a wall or
    /// outside the level's shell, near 0 in open space.
    pub back_faces: f32,
}

impl Probe {
    /// Whether it stands in open space: under a quarter of its directions meet back faces
    /// (a probe buried in geometry sees nothing but them and would darken what blends it).
    pub fn valid(&self) -> bool {
        self.back_faces < 0.25
    }
}

/// A direction uniform on the unit sphere.
pub fn sphere_sample(rng: &mut Pcg32) -> Vec3 {
    let z = 1.0 - 2.0 * rng.next_f32();
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * rng.next_f32();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

impl BakeScene {
    /// The radiance arriving at `p` projected onto L2 SH: `c_i = 4π / N Σ L(ω_k) Y_i(ω_k)` over
    /// `samples` uniform directions (the punctual lights reach it through the surfaces they
    /// light), plus, for each light whose direct light is baked, its delta lobe projected
    /// exactly: `E Y_i(ω_light)` (the mixed lights' direct light is drawn in real time).
    pub fn probe(
        &self,
        p: Vec3,
        samples: u32,
        seed: u64,
        stream: u64,
        settings: &TraceSettings,
    ) -> Probe {
        let mut rng = Pcg32::new(seed, stream);
        let mut sum = [[0.0f64; 3]; 9];
        let mut sum_sq = [[0.0f64; 3]; 9];
        let w = 4.0 * std::f64::consts::PI;
        let mut backs = 0u32;
        for _ in 0..samples {
            let d = sphere_sample(&mut rng);
            backs += self.hits_back_face(p, d) as u32;
            let (l, _) = self.trace(p, d, &mut rng, settings);
            for (i, y) in sh_basis(d).into_iter().enumerate() {
                for (k, x) in (l * y).to_array().into_iter().enumerate() {
                    let v = x as f64 * w;
                    sum[i][k] += v;
                    sum_sq[i][k] += v * v;
                }
            }
        }
        let n = samples.max(1) as f64;
        let mean = |i: usize| -> [f64; 3] { std::array::from_fn(|k| sum[i][k] / n) };
        let lobes = self.incident_baked(p);
        Probe {
            radiance: std::array::from_fn(|i| {
                let m = mean(i);
                let exact: Vec3 = lobes.iter().map(|(wi, e)| *e * sh_basis(*wi)[i]).sum();
                Vec3::new(m[0] as f32, m[1] as f32, m[2] as f32) + exact
            }),
            standard_error: std::array::from_fn(|i| {
                let m = mean(i);
                let se: [f64; 3] = std::array::from_fn(|k| {
                    if samples > 1 {
                        (((sum_sq[i][k] - n * m[k] * m[k]) / (n - 1.0)).max(0.0) / n).sqrt()
                    } else {
                        0.0
                    }
                });
                Vec3::new(se[0] as f32, se[1] as f32, se[2] as f32)
            }),
            back_faces: backs as f32 / samples.max(1) as f32,
        }
    }
}

/// A regular grid of probes: `counts` along x, y, z (each at least 1), the first at `origin`,
/// `spacing` apart.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeGrid {
    pub origin: Vec3,
    pub spacing: Vec3,
    pub counts: UVec3,
    /// x fastest, then y, then z.
    pub probes: Vec<Probe>,
}

/// Where a grid's probes stand: `counts` along x, y, z, the first at `origin`, `spacing` apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    pub origin: Vec3,
    pub spacing: Vec3,
    pub counts: UVec3,
}

impl ProbeGrid {
    /// Bakes every probe of the grid with `samples` directions each, over `threads` threads
    /// (0: all cores); probe `k` uses stream `k` of `seed`, whatever the thread count.
    /// None for a grid that is empty, not finite or has a spacing that is not above 0.
    pub fn bake(
        scene: &BakeScene,
        spec: GridSpec,
        samples: u32,
        seed: u64,
        threads: usize,
        settings: &TraceSettings,
    ) -> Option<ProbeGrid> {
        let GridSpec {
            origin,
            spacing,
            counts,
        } = spec;
        if counts.min_element() == 0
            || !origin.is_finite()
            || !spacing.is_finite()
            || spacing.min_element() <= 0.0
        {
            return None;
        }
        let total = counts.x as usize * counts.y as usize * counts.z as usize;
        let at = |k: usize| {
            let (nx, ny) = (counts.x as usize, counts.y as usize);
            let c = UVec3::new(
                (k % nx) as u32,
                ((k / nx) % ny) as u32,
                (k / (nx * ny)) as u32,
            );
            origin + spacing * c.as_vec3()
        };
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        let chunk = total.div_ceil(threads.max(1)).max(1);
        let probes = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..total)
                .step_by(chunk)
                .map(|start| {
                    scope.spawn(move || {
                        (start..(start + chunk).min(total))
                            .map(|k| scene.probe(at(k), samples, seed, k as u64, settings))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().expect("a probe thread panicked"))
                .collect()
        });
        Some(ProbeGrid {
            origin,
            spacing,
            counts,
            probes,
        })
    }

    /// The probes around `p` and their trilinear weights (8 pairs; weights ≥ 0 summing to 1).
    /// Outside the grid, the nearest face's probes (clamped); a non-finite `p`, the first.
    pub fn weights(&self, p: Vec3) -> [(usize, f32); 8] {
        engine_core::scene::SceneProbes::trilinear(self.origin, self.spacing, self.counts, p)
    }

    /// The radiance SH at `p`, blended from the surrounding probes.
    pub fn sample(&self, p: Vec3) -> [Vec3; 9] {
        let mut out = [Vec3::ZERO; 9];
        for (k, w) in self.weights(p) {
            for (o, c) in out.iter_mut().zip(self.probes[k].radiance) {
                *o += c * w;
            }
        }
        out
    }
}
