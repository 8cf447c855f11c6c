//! LOD groups: a few versions of one object (levels, most detailed first), of which the renderer
//! draws the one the object's screen coverage selects.
//!
//! A group is authored either with glTF's `MSFT_lod` (the host node is level 0, its `ids` the
//! coarser levels, `extras.MSFT_screencoverage` the thresholds) or with a node's `extras.lod`
//! (its children, in order, are the levels); docs/level-format.md describes both. Here the
//! group is checked and its bounding sphere computed once; selection and cross-fades are the
//! renderer's (`engine-render/src/frame/lod.rs`).
//!
//! Coverage is Unity's screen-relative height: the height of the group's bounding sphere on
//! screen over the viewport's height, `r / (d tan(fov_y / 2))` for a sphere of radius `r` at
//! distance `d` — what exporters from Unity write into `MSFT_screencoverage`. Level `k` draws
//! while the (biased) coverage is at least `coverage[k]`; below the last threshold nothing
//! draws (a last threshold of 0 never culls).

use crate::math::{Aabb, Mat4, Vec3};
use crate::scene::{Mesh, NodeId, Scene};

/// The most levels a group may have.
pub const MAX_LOD_LEVELS: usize = 8;
/// How long a cross-fade between two levels lasts unless the group says otherwise (Unity's
/// default animated cross-fade).
pub const DEFAULT_FADE_SECONDS: f32 = 0.5;
/// The longest cross-fade a group may ask for.
pub const MAX_FADE_SECONDS: f32 = 10.0;

/// One level: the node whose subtree draws it, and the coverage down to which it is used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LodLevel {
    pub node: NodeId,
    pub coverage: f32,
}

/// A checked LOD group of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct LodGroup {
    /// The node that authored it (for messages).
    pub name: String,
    /// The node whose world transform carries the bounding sphere (None: the scene's space).
    pub anchor: Option<NodeId>,
    /// Most detailed first; thresholds strictly decreasing.
    pub levels: Vec<LodLevel>,
    /// Multiplies the coverage before selection: above 1 keeps detail longer.
    pub bias: f32,
    /// Seconds a cross-fade between two levels lasts (0: levels switch at once).
    pub fade_seconds: f32,
    /// The bounding sphere of every level's meshes, in the anchor's space.
    pub center: Vec3,
    pub radius: f32,
}

/// What an author gave for a group, before it is checked.
#[derive(Debug, Clone, PartialEq)]
pub struct LodSpec {
    pub name: String,
    pub anchor: Option<NodeId>,
    pub levels: Vec<LodLevel>,
    pub bias: f32,
    pub fade_seconds: f32,
}

impl LodGroup {
    /// Checks `spec` against `scene` (whose nodes' world matrices are final) and computes the
    /// group's bounding sphere from its levels' meshes. The error says what is wrong; the
    /// importer prefixes where.
    pub fn build(scene: &Scene, meshes: &[Mesh], spec: LodSpec) -> Result<LodGroup, String> {
        let n = spec.levels.len();
        if n == 0 || n > MAX_LOD_LEVELS {
            return Err(format!("{n} levels (a group has 1 to {MAX_LOD_LEVELS})"));
        }
        for (k, l) in spec.levels.iter().enumerate() {
            if l.node >= scene.nodes.len() {
                return Err(format!("level {k}: node {} is not in the scene", l.node));
            }
            if !l.coverage.is_finite() || l.coverage < 0.0 {
                return Err(format!(
                    "level {k}: coverage {} (a finite number, 0 or more)",
                    l.coverage
                ));
            }
            if k > 0 && l.coverage >= spec.levels[k - 1].coverage {
                return Err(format!(
                    "level {k}: coverage {} is not below level {}'s {} (thresholds decrease \
                     from the most detailed level)",
                    l.coverage,
                    k - 1,
                    spec.levels[k - 1].coverage
                ));
            }
            for (j, o) in spec.levels[..k].iter().enumerate() {
                if inside(scene, l.node, o.node) || inside(scene, o.node, l.node) {
                    return Err(format!(
                        "levels {j} and {k} overlap (node {} and node {}: one is the other or \
                         below it)",
                        o.node, l.node
                    ));
                }
            }
        }
        if !spec.bias.is_finite() || spec.bias <= 0.0 {
            return Err(format!("bias {} (a finite number above 0)", spec.bias));
        }
        if !spec.fade_seconds.is_finite() || !(0.0..=MAX_FADE_SECONDS).contains(&spec.fade_seconds)
        {
            return Err(format!(
                "fade_seconds {} (0 to {MAX_FADE_SECONDS})",
                spec.fade_seconds
            ));
        }
        if let Some(a) = spec.anchor.filter(|&a| a >= scene.nodes.len()) {
            return Err(format!("anchor node {a} is not in the scene"));
        }
        // Every level's meshes, in world space, then into the anchor's.
        let mut world = Aabb::EMPTY;
        for l in &spec.levels {
            for i in subtree(scene, l.node) {
                let node = &scene.nodes[i];
                let Some(mesh) = node.mesh.and_then(|m| meshes.get(m)) else {
                    continue;
                };
                for p in &mesh.primitives {
                    if p.bounds.min.cmple(p.bounds.max).all() {
                        for c in corners(p.bounds) {
                            world.grow(node.world.transform_point3(c));
                        }
                    }
                }
            }
        }
        let (center, radius) = if world.min.cmple(world.max).all() {
            let c = (world.min + world.max) * 0.5;
            (c, (world.max - world.min).length() * 0.5)
        } else {
            (Vec3::ZERO, 0.0)
        };
        let anchor_world = spec.anchor.map_or(Mat4::IDENTITY, |a| scene.nodes[a].world);
        let inv = anchor_world.inverse();
        let scale = max_scale(anchor_world);
        let (center, radius) = if inv.is_finite() && scale > 0.0 {
            (inv.transform_point3(center), radius / scale)
        } else {
            (center, radius)
        };
        if !center.is_finite() || !radius.is_finite() {
            return Err("its levels' bounds are not finite".into());
        }
        Ok(LodGroup {
            name: spec.name,
            anchor: spec.anchor,
            levels: spec.levels,
            bias: spec.bias,
            fade_seconds: spec.fade_seconds,
            center,
            radius,
        })
    }

    /// The bounding sphere in world space (centre, radius) for the scene's current transforms.
    pub fn world_sphere(&self, scene: &Scene) -> (Vec3, f32) {
        let m = self
            .anchor
            .and_then(|a| scene.nodes.get(a))
            .map_or(Mat4::IDENTITY, |n| n.world);
        (m.transform_point3(self.center), self.radius * max_scale(m))
    }

    /// The level a (biased) coverage selects: the first whose threshold it reaches, or
    /// `levels.len()` (nothing drawn) below the last. NaN selects nothing.
    pub fn select(&self, coverage: f32) -> usize {
        self.levels
            .iter()
            .position(|l| coverage >= l.coverage)
            .unwrap_or(self.levels.len())
    }
}

/// Which group and level each node of `scene` draws in (None: drawn whatever the LOD). Groups
/// whose levels would nest are refused by [`check_disjoint`], so each node has one at most.
pub fn membership(scene: &Scene, groups: &[LodGroup]) -> Vec<Option<(u32, u8)>> {
    let mut of = vec![None; scene.nodes.len()];
    for (g, group) in groups.iter().enumerate() {
        for (k, l) in group.levels.iter().enumerate() {
            for i in subtree(scene, l.node) {
                of[i] = Some((g as u32, k as u8));
            }
        }
    }
    of
}

/// Refuses groups whose levels share nodes (a level inside another group's level): the index
/// of the later group and why.
pub fn check_disjoint(scene: &Scene, groups: &[LodGroup]) -> Result<(), (usize, String)> {
    let mut of: Vec<Option<usize>> = vec![None; scene.nodes.len()];
    for (g, group) in groups.iter().enumerate() {
        for l in &group.levels {
            for i in subtree(scene, l.node) {
                if let Some(first) = of[i] {
                    return Err((
                        g,
                        format!(
                            "node {i} is in a level of group '{}' too (LOD groups do not nest)",
                            groups[first].name
                        ),
                    ));
                }
                of[i] = Some(g);
            }
        }
    }
    Ok(())
}

/// `node` and every node below it.
pub fn subtree(scene: &Scene, node: NodeId) -> Vec<NodeId> {
    let mut out = Vec::new();
    let mut stack = vec![node];
    while let Some(i) = stack.pop() {
        if i < scene.nodes.len() && !out.contains(&i) {
            out.push(i);
            stack.extend(scene.nodes[i].children.iter().copied());
        }
    }
    out
}

/// Whether `node` is `top` or lies below it.
fn inside(scene: &Scene, node: NodeId, top: NodeId) -> bool {
    let mut at = Some(node);
    let mut steps = 0;
    while let Some(i) = at {
        if i == top {
            return true;
        }
        steps += 1;
        if steps > scene.nodes.len() {
            return false;
        }
        at = scene.nodes.get(i).and_then(|n| n.parent);
    }
    false
}

fn corners(b: Aabb) -> [Vec3; 8] {
    std::array::from_fn(|k| {
        Vec3::new(
            if k & 1 == 0 { b.min.x } else { b.max.x },
            if k & 2 == 0 { b.min.y } else { b.max.y },
            if k & 4 == 0 { b.min.z } else { b.max.z },
        )
    })
}

/// The largest length a unit vector can take under `m` (bounded by its largest column).
fn max_scale(m: Mat4) -> f32 {
    let s = m
        .x_axis
        .truncate()
        .length()
        .max(m.y_axis.truncate().length())
        .max(m.z_axis.truncate().length());
    if s.is_finite() {
        s
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural::{cuboid, SceneBuilder};

    fn two_boxes() -> (crate::scene::SceneAsset, [usize; 2]) {
        let mut b = SceneBuilder::new("lod");
        let m = b.mesh(cuboid(Vec3::ONE), None);
        let a = b.node(Some(m), Mat4::from_translation(Vec3::new(1.0, 0.0, 0.0)));
        let c = b.node(Some(m), Mat4::from_translation(Vec3::new(-1.0, 0.0, 0.0)));
        (b.build(), [a, c])
    }

    fn spec(levels: &[(usize, f32)]) -> LodSpec {
        LodSpec {
            name: "g".into(),
            anchor: None,
            levels: levels
                .iter()
                .map(|&(node, coverage)| LodLevel { node, coverage })
                .collect(),
            bias: 1.0,
            fade_seconds: DEFAULT_FADE_SECONDS,
        }
    }

    #[test]
    fn the_sphere_bounds_every_level_and_selection_follows_the_thresholds() {
        let (asset, [a, c]) = two_boxes();
        let scene = &asset.scenes[0];
        let g = LodGroup::build(scene, &asset.meshes, spec(&[(a, 0.5), (c, 0.1)])).unwrap();
        // The union of [0,2]x[-1,1]^2 and [-2,0]x[-1,1]^2: centre 0, half diagonal of 4x2x2.
        assert!(g.center.length() < 1e-6);
        assert!((g.radius - (16.0f32 + 4.0 + 4.0).sqrt() * 0.5).abs() < 1e-5);
        assert_eq!(g.select(2.0), 0);
        assert_eq!(g.select(0.5), 0);
        assert_eq!(g.select(0.4999), 1);
        assert_eq!(g.select(0.1), 1);
        assert_eq!(g.select(0.0999), 2);
        assert_eq!(g.select(0.0), 2);
        assert_eq!(g.select(f32::NAN), 2);
        let of = membership(scene, std::slice::from_ref(&g));
        assert_eq!(of, vec![Some((0, 0)), Some((0, 1))]);
    }

    #[test]
    fn bad_groups_are_refused_with_the_reason() {
        let (asset, [a, c]) = two_boxes();
        let s = &asset.scenes[0];
        let err = |sp: LodSpec| LodGroup::build(s, &asset.meshes, sp).unwrap_err();
        assert!(err(spec(&[])).contains("0 levels"));
        assert!(err(spec(&[(a, 0.5), (c, 0.5)])).contains("not below level 0"));
        assert!(err(spec(&[(a, f32::NAN)])).contains("coverage NaN"));
        assert!(err(spec(&[(a, -0.1)])).contains("coverage -0.1"));
        assert!(err(spec(&[(a, 0.5), (a, 0.1)])).contains("overlap"));
        assert!(err(spec(&[(7, 0.5)])).contains("node 7 is not in the scene"));
        let mut sp = spec(&[(a, 0.5)]);
        sp.bias = 0.0;
        assert!(err(sp).contains("bias 0"));
        let mut sp = spec(&[(a, 0.5)]);
        sp.fade_seconds = f32::INFINITY;
        assert!(err(sp).contains("fade_seconds inf"));
        // Two groups sharing a level node.
        let g1 = LodGroup::build(s, &asset.meshes, spec(&[(a, 0.5)])).unwrap();
        let g2 = LodGroup::build(s, &asset.meshes, spec(&[(c, 0.5), (a, 0.1)])).unwrap();
        let (which, why) = check_disjoint(s, &[g1, g2]).unwrap_err();
        assert_eq!(which, 1);
        assert!(why.contains("do not nest"), "{why}");
    }

    #[test]
    fn the_world_sphere_follows_a_scaled_anchor() {
        let (mut asset, [a, c]) = two_boxes();
        let anchor = {
            let s = &mut asset.scenes[0];
            let m = Mat4::from_scale_rotation_translation(
                Vec3::splat(2.0),
                Default::default(),
                Vec3::new(0.0, 5.0, 0.0),
            );
            s.nodes[a].world = m;
            a
        };
        let mut sp = spec(&[(c, 0.0)]);
        sp.anchor = Some(anchor);
        let s = &asset.scenes[0];
        let g = LodGroup::build(s, &asset.meshes, sp).unwrap();
        // Level c's box [-2,0]x[-1,1]^2 in world; stated back in world through the anchor.
        let (centre, r) = g.world_sphere(s);
        assert!(
            (centre - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-5,
            "{centre}"
        );
        assert!((r - 3.0f32.sqrt()).abs() < 1e-5, "{r}");
    }
}
