//! The environment query system: level geometry in one BVH per loaded scene, queried for the
//! closest surface point (what the robot's feet use), ray casts, sphere sweeps (the player)
//! and overlaps. Every query is exact: it returns what a brute-force scan of every triangle
//! returns (tested), only faster. `docs/environment.md` has the numbers and decisions.

pub mod geometry;
pub mod shapes;
pub mod tri;

use engine_core::math::Vec3;

pub use geometry::{BuildPreset, SceneGeometry, TriangleSource};
pub use tri::Feature;

use geometry::Tri;

/// A loaded scene's slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SceneSlot(pub u32);

/// A triangle: its scene and its index in that scene's geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TriangleId {
    pub scene: SceneSlot,
    pub triangle: u32,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestHit {
    pub point: Vec3,
    pub distance: f32,
    pub face_normal: Vec3,
    /// The face normal on the face; the edge's or vertex's angle-weighted pseudo-normal on an
    /// edge or corner (it points out of a closed mesh wherever the point is).
    pub normal: Vec3,
    pub feature: Feature,
    pub triangle: TriangleId,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    pub t: f32,
    pub point: Vec3,
    /// Face normal, turned toward the ray's origin.
    pub normal: Vec3,
    pub triangle: TriangleId,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepHit {
    /// Distance travelled along the direction at first contact (0: already touching).
    pub t: f32,
    /// Sphere centre at contact.
    pub centre: Vec3,
    /// From the contact point to the centre.
    pub normal: Vec3,
    pub triangle: TriangleId,
}

/// Every loaded scene's geometry. Adding or removing a scene touches no other scene's BVH.
#[derive(Debug, Default)]
pub struct EnvironmentQueries {
    scenes: Vec<Option<SceneGeometry>>,
}

/// `x >= 0`, false for NaN.
#[inline]
fn non_negative(x: f32) -> bool {
    x >= 0.0
}

/// Rounding slack for box tests: a few ulps of the coordinates involved, so that pruning stays
/// conservative far from the origin (at 3e5 m an f32 ulp is 3 cm).
#[inline]
fn slack(p: Vec3, min: Vec3, max: Vec3) -> f32 {
    4e-7 * p.abs().max(min.abs()).max(max.abs()).max_element()
}

/// Squared distance from `p` to the box (min, max), less a rounding `slack`.
#[inline]
fn box_distance2(p: Vec3, (min, max): (Vec3, Vec3), slack: f32) -> f32 {
    let d = (min - p).max(p - max) - slack;
    d.max(Vec3::ZERO).length_squared()
}

/// The rounding slack for box tests of queries at `p` in geometry `g` (one value a query).
#[inline]
fn query_slack(p: Vec3, g: &SceneGeometry) -> f32 {
    if g.bounds.is_empty() {
        return 0.0;
    }
    slack(p, g.bounds.min, g.bounds.max)
}

/// Slab test: the entry distance of the unit ray into the box grown by `pad`, if within
/// [0, max_t]. Axes the ray is parallel to are tested by containment (no 0 × ∞).
#[inline]
fn ray_box(o: Vec3, inv: Vec3, max_t: f32, (min, max): (Vec3, Vec3), pad: f32) -> Option<f32> {
    let (mut lo, mut hi) = (0.0f32, max_t);
    for a in 0..3 {
        let (bmin, bmax) = (min[a] - pad, max[a] + pad);
        if inv[a].is_finite() {
            let t1 = (bmin - o[a]) * inv[a];
            let t2 = (bmax - o[a]) * inv[a];
            lo = lo.max(t1.min(t2));
            hi = hi.min(t1.max(t2));
        } else if o[a] < bmin || o[a] > bmax {
            return None;
        }
    }
    (lo <= hi).then_some(lo)
}

thread_local! {
    /// Traversal stack, reused by every query on this thread (no allocation per query).
    static STACK: std::cell::RefCell<Vec<(u32, f32)>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Walks `g`'s BVH nearest-first: `key(node box)` is a lower bound of what the node can hold
/// (None: prune); `leaf(tri index, tri)` tests a triangle; `bound()` is the current best
/// (nodes with a key above it are skipped).
#[inline]
fn walk(
    g: &SceneGeometry,
    mut key: impl FnMut((Vec3, Vec3)) -> Option<f32>,
    mut leaf: impl FnMut(u32, &[Vec3; 3]),
    bound: impl Fn() -> f32,
) {
    if g.nodes.is_empty() {
        return;
    }
    STACK.with(|cell| {
        // A query issued from inside another's callback would find the stack borrowed: it
        // then uses its own.
        let mut own = Vec::new();
        let mut guard = cell.try_borrow_mut();
        let stack: &mut Vec<(u32, f32)> = match guard.as_deref_mut() {
            Ok(s) => s,
            Err(_) => &mut own,
        };
        stack.clear();
        walk_with(g, stack, &mut key, &mut leaf, &bound);
    });
}

#[inline]
fn walk_with(
    g: &SceneGeometry,
    stack: &mut Vec<(u32, f32)>,
    key: &mut impl FnMut((Vec3, Vec3)) -> Option<f32>,
    leaf: &mut impl FnMut(u32, &[Vec3; 3]),
    bound: &impl Fn() -> f32,
) {
    if let Some(k) = key(g.node_aabb(0)) {
        stack.push((0, k));
    }
    while let Some((n, k)) = stack.pop() {
        if k > bound() {
            continue;
        }
        let node = &g.nodes[n as usize];
        if node.is_leaf() {
            for i in node.first_index..node.first_index + node.prim_count {
                // Report the triangle's id, not its leaf entry (an entry may repeat a triangle).
                leaf(g.original[i as usize], &g.corners[i as usize]);
            }
            continue;
        }
        let (l, r) = (node.first_index, node.first_index + 1);
        let kl = key(g.node_aabb(l as usize));
        let kr = key(g.node_aabb(r as usize));
        // Push the farther first so the nearer is visited first.
        match (kl, kr) {
            (Some(a), Some(b)) if a <= b => {
                stack.push((r, b));
                stack.push((l, a));
            }
            (Some(a), Some(b)) => {
                stack.push((l, a));
                stack.push((r, b));
            }
            (Some(a), None) => stack.push((l, a)),
            (None, Some(b)) => stack.push((r, b)),
            (None, None) => {}
        }
    }
}

impl EnvironmentQueries {
    pub fn new() -> Self {
        Self::default()
    }

    /// Loads a scene's geometry; other scenes are untouched.
    pub fn add(&mut self, geometry: SceneGeometry) -> SceneSlot {
        if let Some(i) = self.scenes.iter().position(Option::is_none) {
            self.scenes[i] = Some(geometry);
            return SceneSlot(i as u32);
        }
        self.scenes.push(Some(geometry));
        SceneSlot(self.scenes.len() as u32 - 1)
    }

    /// Unloads a scene (its slot may be reused). Returns its geometry.
    pub fn remove(&mut self, slot: SceneSlot) -> Option<SceneGeometry> {
        self.scenes.get_mut(slot.0 as usize).and_then(Option::take)
    }

    pub fn scene(&self, slot: SceneSlot) -> Option<&SceneGeometry> {
        self.scenes.get(slot.0 as usize).and_then(Option::as_ref)
    }

    pub fn scenes(&self) -> impl Iterator<Item = (SceneSlot, &SceneGeometry)> {
        self.scenes
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.as_ref().map(|g| (SceneSlot(i as u32), g)))
    }

    /// Builds a scene's geometry on another thread (join the handle and [`Self::add`] it).
    pub fn build_in_background(
        corners: Vec<[Vec3; 3]>,
        sources: Vec<TriangleSource>,
        preset: BuildPreset,
    ) -> std::thread::JoinHandle<SceneGeometry> {
        std::thread::spawn(move || SceneGeometry::from_triangles(corners, sources, preset))
    }

    /// The closest surface point to `p` within `max_distance` over every loaded scene.
    pub fn closest_point(&self, p: Vec3, max_distance: f32) -> Option<ClosestHit> {
        if !p.is_finite() || !non_negative(max_distance) {
            return None;
        }
        let best_d2 = std::cell::Cell::new(max_distance * max_distance);
        let mut best: Option<(f32, Vec3, Feature, TriangleId, Tri)> = None;
        for (slot, g) in self.scenes() {
            let mut local: Option<(f32, Vec3, Feature, u32)> = None;
            let sl = query_slack(p, g);
            walk(
                g,
                |b| {
                    let d2 = box_distance2(p, b, sl);
                    // A relative margin keeps the prune conservative under rounding.
                    (d2 <= best_d2.get() * (1.0 + 1e-5)).then_some(d2)
                },
                |i, t| {
                    let (q, f) = tri::closest_point(p, t[0], t[1], t[2]);
                    let d2 = p.distance_squared(q);
                    if d2 < best_d2.get()
                        || (d2 == best_d2.get() && local.is_none() && best.is_none())
                    {
                        best_d2.set(d2);
                        local = Some((d2, q, f, i));
                    }
                },
                || best_d2.get() * (1.0 + 1e-5),
            );
            if let Some((d2, q, f, i)) = local {
                best = Some((
                    d2,
                    q,
                    f,
                    TriangleId {
                        scene: slot,
                        triangle: i,
                    },
                    *g.tri(i),
                ));
            }
        }
        best.map(|(d2, q, f, id, t)| ClosestHit {
            point: q,
            distance: d2.sqrt(),
            face_normal: t.normal,
            normal: t.feature_normal(f),
            feature: f,
            triangle: id,
        })
    }

    /// The same answer by testing every triangle (the reference the BVH is tested against).
    pub fn closest_point_brute(&self, p: Vec3, max_distance: f32) -> Option<ClosestHit> {
        if !p.is_finite() || !non_negative(max_distance) {
            return None;
        }
        let mut best: Option<ClosestHit> = None;
        let mut best_d2 = max_distance * max_distance;
        for (slot, g) in self.scenes() {
            for i in 0..g.triangle_count() {
                let (t, n) = (g.triangle(i as u32), g.tri(i as u32));
                let (q, f) = tri::closest_point(p, t[0], t[1], t[2]);
                let d2 = p.distance_squared(q);
                if d2 < best_d2 || (d2 == best_d2 && best.is_none()) {
                    best_d2 = d2;
                    best = Some(ClosestHit {
                        point: q,
                        distance: d2.sqrt(),
                        face_normal: n.normal,
                        normal: n.feature_normal(f),
                        feature: f,
                        triangle: TriangleId {
                            scene: slot,
                            triangle: i as u32,
                        },
                    });
                }
            }
        }
        best
    }

    fn ray_impl(&self, origin: Vec3, dir: Vec3, max_t: f32, any: bool) -> Option<RayHit> {
        let dir = dir.try_normalize()?;
        if !origin.is_finite() || !non_negative(max_t) {
            return None;
        }
        let inv = dir.recip();
        let best_t = std::cell::Cell::new(max_t);
        let mut best: Option<(f32, TriangleId, Vec3)> = None;
        let done = std::cell::Cell::new(false);
        for (slot, g) in self.scenes() {
            let sl = query_slack(origin, g);
            walk(
                g,
                |b| ray_box(origin, inv, best_t.get(), b, sl),
                |i, t| {
                    if done.get() {
                        return;
                    }
                    if let Some(h) = tri::ray(origin, dir, best_t.get(), t[0], t[1], t[2]) {
                        if best.is_none() || h < best_t.get() {
                            best_t.set(h);
                            best = Some((
                                h,
                                TriangleId {
                                    scene: slot,
                                    triangle: i,
                                },
                                g.tri(i).normal,
                            ));
                            if any {
                                done.set(true);
                            }
                        }
                    }
                },
                || {
                    if done.get() {
                        f32::NEG_INFINITY
                    } else {
                        best_t.get()
                    }
                },
            );
            if done.get() {
                break;
            }
        }
        best.map(|(t, id, n)| RayHit {
            t,
            point: origin + dir * t,
            normal: if n.dot(dir) > 0.0 { -n } else { n },
            triangle: id,
        })
    }

    /// The closest hit of the ray from `origin` along `dir` within `max_t` (either face).
    pub fn ray_cast(&self, origin: Vec3, dir: Vec3, max_t: f32) -> Option<RayHit> {
        self.ray_impl(origin, dir, max_t, false)
    }

    /// Any hit within `max_t` (stops at the first found; for line of sight).
    pub fn ray_any(&self, origin: Vec3, dir: Vec3, max_t: f32) -> bool {
        self.ray_impl(origin, dir, max_t, true).is_some()
    }

    pub fn ray_cast_brute(&self, origin: Vec3, dir: Vec3, max_t: f32) -> Option<RayHit> {
        let dir = dir.try_normalize()?;
        let mut best: Option<RayHit> = None;
        let mut best_t = max_t;
        for (slot, g) in self.scenes() {
            for i in 0..g.triangle_count() {
                let t = g.triangle(i as u32);
                if let Some(h) = tri::ray(origin, dir, best_t, t[0], t[1], t[2]) {
                    if best.is_none() || h < best_t {
                        best_t = h;
                        best = Some(RayHit {
                            t: h,
                            point: origin + dir * h,
                            normal: {
                                let n = g.tri(i as u32).normal;
                                if n.dot(dir) > 0.0 {
                                    -n
                                } else {
                                    n
                                }
                            },
                            triangle: TriangleId {
                                scene: slot,
                                triangle: i as u32,
                            },
                        });
                    }
                }
            }
        }
        best
    }

    /// First contact of a sphere (centre, radius) moving along `dir` for up to `max_t`.
    pub fn sphere_sweep(
        &self,
        centre: Vec3,
        radius: f32,
        dir: Vec3,
        max_t: f32,
    ) -> Option<SweepHit> {
        let dir = dir.try_normalize()?;
        if !centre.is_finite() || !non_negative(radius) || !non_negative(max_t) {
            return None;
        }
        let inv = dir.recip();
        let best_t = std::cell::Cell::new(max_t);
        let mut best: Option<(f32, Vec3, TriangleId)> = None;
        for (slot, g) in self.scenes() {
            let sl = query_slack(centre, g);
            walk(
                g,
                |b| ray_box(centre, inv, best_t.get(), b, radius + sl),
                |i, t| {
                    if let Some((h, n)) =
                        tri::sphere_sweep(centre, radius, dir, best_t.get(), t[0], t[1], t[2])
                    {
                        if best.is_none() || h < best_t.get() {
                            best_t.set(h);
                            best = Some((
                                h,
                                n,
                                TriangleId {
                                    scene: slot,
                                    triangle: i,
                                },
                            ));
                        }
                    }
                },
                || best_t.get(),
            );
        }
        best.map(|(t, normal, triangle)| SweepHit {
            t,
            centre: centre + dir * t,
            normal,
            triangle,
        })
    }

    pub fn sphere_sweep_brute(
        &self,
        centre: Vec3,
        radius: f32,
        dir: Vec3,
        max_t: f32,
    ) -> Option<SweepHit> {
        let dir = dir.try_normalize()?;
        let mut best: Option<SweepHit> = None;
        let mut best_t = max_t;
        for (slot, g) in self.scenes() {
            for i in 0..g.triangle_count() {
                let t = g.triangle(i as u32);
                if let Some((h, n)) =
                    tri::sphere_sweep(centre, radius, dir, best_t, t[0], t[1], t[2])
                {
                    if best.is_none() || h < best_t {
                        best_t = h;
                        best = Some(SweepHit {
                            t: h,
                            centre: centre + dir * h,
                            normal: n,
                            triangle: TriangleId {
                                scene: slot,
                                triangle: i as u32,
                            },
                        });
                    }
                }
            }
        }
        best
    }

    /// Every triangle within `radius` of `p`, sorted.
    pub fn overlap(&self, p: Vec3, radius: f32) -> Vec<TriangleId> {
        let mut out = Vec::new();
        if !p.is_finite() || !non_negative(radius) {
            return out;
        }
        let r2 = radius * radius;
        for (slot, g) in self.scenes() {
            let sl = query_slack(p, g);
            walk(
                g,
                |b| {
                    let d2 = box_distance2(p, b, sl);
                    (d2 <= r2 * (1.0 + 1e-5)).then_some(d2)
                },
                |i, t| {
                    let (q, _) = tri::closest_point(p, t[0], t[1], t[2]);
                    if p.distance_squared(q) <= r2 {
                        out.push(TriangleId {
                            scene: slot,
                            triangle: i,
                        });
                    }
                },
                || f32::INFINITY,
            );
        }
        out.sort();
        out.dedup();
        out
    }

    pub fn overlap_brute(&self, p: Vec3, radius: f32) -> Vec<TriangleId> {
        let mut out = Vec::new();
        for (slot, g) in self.scenes() {
            for i in 0..g.triangle_count() {
                let t = g.triangle(i as u32);
                let (q, _) = tri::closest_point(p, t[0], t[1], t[2]);
                if p.distance_squared(q) <= radius * radius {
                    out.push(TriangleId {
                        scene: slot,
                        triangle: i as u32,
                    });
                }
            }
        }
        out.sort();
        out.dedup();
        out
    }
}
