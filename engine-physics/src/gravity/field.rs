//! The gravity field: sources in tiers, toggled at run time, sampled at a point.
//!
//! Tiers, as in Super Mario Galaxy: every enabled **normal** source whose region contains the
//! point is summed; **last-resort** sources are summed only where no normal source's region
//! contains the point; the **global** gravity applies only where no source of either tier
//! does. Regions decide, not magnitudes: a normal source's zero-strength falloff band still
//! shadows the last-resort tier there.

use engine_core::math::{Mat3, Quat, Vec3};

use super::index::SourceIndex;
use super::Shape;

/// Index of a source in its field (stable for the field's lifetime).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SourceId(pub u32);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tier {
    Normal,
    LastResort,
}

#[derive(Debug, Clone, PartialEq)]
pub struct GravitySource {
    pub shape: Shape,
    /// m/s² at full strength; negative repels.
    pub strength: f32,
    pub position: Vec3,
    pub rotation: Quat,
    pub tier: Tier,
    pub enabled: bool,
}

impl GravitySource {
    pub fn new(shape: Shape, strength: f32) -> Self {
        Self {
            shape,
            strength,
            position: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            tier: Tier::Normal,
            enabled: true,
        }
    }

    pub fn at(mut self, position: Vec3, rotation: Quat) -> Self {
        self.position = position;
        self.rotation = rotation.normalize();
        self
    }

    pub fn last_resort(mut self) -> Self {
        self.tier = Tier::LastResort;
        self
    }

    /// A world-space box containing the source's region, `None` when unbounded.
    pub fn world_bounds(&self) -> Option<(Vec3, Vec3)> {
        let (min, max) = self.shape.local_bounds()?;
        let centre = (min + max) * 0.5;
        let half = (max - min) * 0.5;
        let m = Mat3::from_quat(self.rotation);
        let world_half =
            m.x_axis.abs() * half.x + m.y_axis.abs() * half.y + m.z_axis.abs() * half.z;
        let c = self.position + self.rotation * centre;
        // Widened by a relative epsilon so rounding in the rotation never drops a point on the
        // region's boundary.
        let pad = world_half.abs() * 1e-5 + c.abs() * 1e-6 + 1e-6;
        Some((c - world_half - pad, c + world_half + pad))
    }

    /// World-space acceleration, or `None` outside the source's region.
    pub fn acceleration(&self, p: Vec3) -> Option<Vec3> {
        let m = Mat3::from_quat(self.rotation);
        self.acceleration_in(&m.transpose(), &m, p)
    }

    /// The same with the rotation given as matrices (the field caches them). Both paths do the
    /// same arithmetic, so a point on a region's boundary gets the same answer from either.
    #[inline]
    fn acceleration_in(&self, to_local: &Mat3, to_world: &Mat3, p: Vec3) -> Option<Vec3> {
        self.shape
            .eval(*to_local * (p - self.position))
            .map(|a| *to_world * a * self.strength)
    }
}

/// Which tier produced a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Applied {
    Normal,
    LastResort,
    Global,
    Nothing,
}

impl Applied {
    pub fn name(self) -> &'static str {
        match self {
            Applied::Normal => "normal",
            Applied::LastResort => "last_resort",
            Applied::Global => "global",
            Applied::Nothing => "nothing",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravitySample {
    pub acceleration: Vec3,
    /// Unit vector opposite the acceleration; the caller's previous up where the acceleration
    /// is (near) zero.
    pub up: Vec3,
    pub tier: Applied,
    /// How many sources of that tier contain the point.
    pub applying: u32,
}

/// Below this magnitude (m/s²) the field has no direction and `up` is kept.
pub const MIN_ACCELERATION: f32 = 1e-5;

/// Sources in tiers, with a spatial index per tier over their world bounds.
///
/// Adding a source or moving one rebuilds the index (O(n log n), done when a level loads or a
/// source moves); switching one on or off touches one flag.
#[derive(Debug, Clone, Default)]
pub struct GravityField {
    sources: Vec<GravitySource>,
    /// Acceleration of the global gravity, when there is one.
    pub global: Option<Vec3>,
    normal: SourceIndex,
    last_resort: SourceIndex,
    /// Per source, its rotation as matrices (world-to-local and local-to-world), cached at
    /// rebuild: two 3x3 products are cheaper than two quaternion rotations per evaluation.
    frames: Vec<(Mat3, Mat3)>,
}

impl GravityField {
    pub fn new() -> Self {
        Self::default()
    }

    /// Builds a field from many sources with one index build.
    pub fn from_sources(sources: Vec<GravitySource>, global: Option<Vec3>) -> Self {
        let mut f = GravityField {
            sources,
            global,
            ..Default::default()
        };
        f.rebuild();
        f
    }

    fn rebuild(&mut self) {
        let of_tier = |tier: Tier| {
            self.sources
                .iter()
                .enumerate()
                .filter(move |(_, s)| s.tier == tier)
                .map(|(i, s)| (i as u32, s.world_bounds()))
        };
        self.normal = SourceIndex::build(of_tier(Tier::Normal));
        self.last_resort = SourceIndex::build(of_tier(Tier::LastResort));
        self.frames = self
            .sources
            .iter()
            .map(|s| {
                let m = Mat3::from_quat(s.rotation);
                (m.transpose(), m)
            })
            .collect();
    }

    pub fn add(&mut self, source: GravitySource) -> SourceId {
        self.sources.push(source);
        self.rebuild();
        SourceId(self.sources.len() as u32 - 1)
    }

    pub fn source(&self, id: SourceId) -> Option<&GravitySource> {
        self.sources.get(id.0 as usize)
    }

    pub fn sources(&self) -> &[GravitySource] {
        &self.sources
    }

    /// Switches a source on or off: O(1), nothing is rebuilt. Returns false for an unknown id.
    pub fn set_enabled(&mut self, id: SourceId, enabled: bool) -> bool {
        match self.sources.get_mut(id.0 as usize) {
            Some(s) => {
                s.enabled = enabled;
                true
            }
            None => false,
        }
    }

    /// Moves a source (a moving platform); rebuilds the index. False for an unknown id.
    pub fn set_transform(&mut self, id: SourceId, position: Vec3, rotation: Quat) -> bool {
        match self.sources.get_mut(id.0 as usize) {
            Some(s) => {
                s.position = position;
                s.rotation = rotation.normalize();
                self.rebuild();
                true
            }
            None => false,
        }
    }

    /// Sums the enabled sources of `index` whose region contains `p`.
    #[inline]
    fn sum_tier(&self, index: &SourceIndex, p: Vec3, mut each: impl FnMut(u32)) -> (Vec3, u32) {
        let mut sum = Vec3::ZERO;
        let mut n = 0;
        index.for_each_containing(p, |i| {
            let s = &self.sources[i as usize];
            if s.enabled {
                let (to_local, to_world) = &self.frames[i as usize];
                if let Some(a) = s.acceleration_in(to_local, to_world, p) {
                    sum += a;
                    n += 1;
                    each(i);
                }
            }
        });
        (sum, n)
    }

    /// Where no source applies: the global gravity, or nothing.
    fn fallback(&self) -> (Vec3, Applied, u32) {
        match self.global {
            Some(g) => (g, Applied::Global, 0),
            None => (Vec3::ZERO, Applied::Nothing, 0),
        }
    }

    fn sample_inner(&self, p: Vec3, previous_up: Vec3, mut each: impl FnMut(u32)) -> GravitySample {
        let (acceleration, tier, applying) = match self.sum_tier(&self.normal, p, &mut each) {
            (a, n) if n > 0 => (a, Applied::Normal, n),
            _ => match self.sum_tier(&self.last_resort, p, &mut each) {
                (a, n) if n > 0 => (a, Applied::LastResort, n),
                _ => self.fallback(),
            },
        };
        finish(acceleration, tier, applying, previous_up)
    }

    /// How many sources a sample at `p` would evaluate (those whose bounds contain it, in both
    /// tiers, plus the unbounded ones): the cost model of [`Self::sample`].
    pub fn candidates(&self, p: Vec3) -> usize {
        let mut n = 0;
        self.normal.for_each_containing(p, |_| n += 1);
        self.last_resort.for_each_containing(p, |_| n += 1);
        n
    }

    /// The field at `p`. Never allocates; never NaN or infinite for a finite point.
    pub fn sample(&self, p: Vec3, previous_up: Vec3) -> GravitySample {
        self.sample_inner(p, previous_up, |_| {})
    }

    /// The field at `p` and the sources that applied (sorted by id), for tools and tests.
    pub fn sample_with_sources(
        &self,
        p: Vec3,
        previous_up: Vec3,
    ) -> (GravitySample, Vec<SourceId>) {
        let mut ids = Vec::new();
        let s = self.sample_inner(p, previous_up, |i| ids.push(SourceId(i)));
        ids.sort();
        (s, ids)
    }

    /// The same answer as [`Self::sample`] by evaluating every source (the reference the index
    /// is tested against, and the benchmark's baseline).
    pub fn sample_linear(&self, p: Vec3, previous_up: Vec3) -> GravitySample {
        let mut result = None;
        for (tier, applied) in [
            (Tier::Normal, Applied::Normal),
            (Tier::LastResort, Applied::LastResort),
        ] {
            let mut sum = Vec3::ZERO;
            let mut n = 0;
            for s in self.sources.iter().filter(|s| s.enabled && s.tier == tier) {
                if let Some(a) = s.acceleration(p) {
                    sum += a;
                    n += 1;
                }
            }
            if n > 0 {
                result = Some((sum, applied, n));
                break;
            }
        }
        let (acceleration, tier, applying) = result.unwrap_or(self.fallback());
        finish(acceleration, tier, applying, previous_up)
    }
}

/// A sample from a summed acceleration: non-finite sums become zero, and a (near) zero field
/// keeps the caller's previous up (+Y when that is not a usable vector).
fn finish(acceleration: Vec3, tier: Applied, applying: u32, previous_up: Vec3) -> GravitySample {
    let acceleration = if acceleration.is_finite() {
        acceleration
    } else {
        Vec3::ZERO
    };
    // Normalised after dividing by the largest component, so a sum whose length overflows
    // f32 (finite components, infinite length) still gives a unit `up` (it gave zero).
    let big = acceleration.abs().max_element();
    let scaled = if big > 0.0 {
        acceleration / big
    } else {
        Vec3::ZERO
    };
    let scaled_len = scaled.length(); // in [1, √3] when big > 0
    let up = if big > 0.0 && big * scaled_len > MIN_ACCELERATION {
        -scaled / scaled_len
    } else {
        unit_or_y(previous_up)
    };
    GravitySample {
        acceleration,
        up,
        tier,
        applying,
    }
}

/// `v` normalised (dividing by its largest component first, so huge vectors work), or +Y
/// where it has no direction.
fn unit_or_y(v: Vec3) -> Vec3 {
    let big = v.abs().max_element();
    if big.is_finite() && big > 0.0 {
        (v / big).normalize()
    } else {
        Vec3::Y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planet() -> GravitySource {
        GravitySource::new(
            Shape::Sphere {
                inner_falloff: 0.0,
                inner: 0.0,
                outer: 10.0,
                outer_falloff: 20.0,
            },
            9.81,
        )
    }

    #[test]
    fn normal_sources_sum() {
        let mut f = GravityField::new();
        f.add(planet());
        f.add(planet().at(Vec3::new(30.0, 0.0, 0.0), Quat::IDENTITY));
        // At x = 15 both spheres are 15 away, in their outer bands (k = 0.5), opposite: cancel.
        let s = f.sample(Vec3::new(15.0, 0.0, 0.0), Vec3::Z);
        assert!(s.acceleration.length() < 1e-5);
        assert_eq!(s.up, Vec3::Z, "zero field keeps the previous up");
        assert_eq!(s.applying, 2);
        // At x = 5 only the first applies: 9.81 toward the origin.
        let s = f.sample(Vec3::new(5.0, 0.0, 0.0), Vec3::Y);
        assert!((s.acceleration - Vec3::new(-9.81, 0.0, 0.0)).length() < 1e-5);
        assert_eq!(s.up, Vec3::X);
    }

    #[test]
    fn tiers_decided_by_region_not_magnitude() {
        let mut f = GravityField::new();
        let sphere = f.add(planet());
        let floor = f.add(
            GravitySource::new(Shape::Plane { range: 1000.0 }, 9.81)
                .at(Vec3::new(0.0, -100.0, 0.0), Quat::IDENTITY)
                .last_resort(),
        );
        f.global = Some(Vec3::new(0.0, 0.0, -1.0));
        // Inside the sphere's region the last-resort plane is ignored, even in the outer band
        // at the region's edge where the sphere is almost zero.
        let (s, ids) = f.sample_with_sources(Vec3::new(0.0, 19.99, 0.0), Vec3::Y);
        assert_eq!(s.tier, Applied::Normal);
        assert_eq!(ids, vec![sphere]);
        // Outside it, the plane applies.
        let (s, ids) = f.sample_with_sources(Vec3::new(0.0, 25.0, 0.0), Vec3::Y);
        assert_eq!(s.tier, Applied::LastResort);
        assert_eq!(ids, vec![floor]);
        // Outside both: global.
        let s = f.sample(Vec3::new(0.0, 2000.0, 0.0), Vec3::Y);
        assert_eq!(s.tier, Applied::Global);
        assert_eq!(s.acceleration, Vec3::new(0.0, 0.0, -1.0));
        assert_eq!(s.up, Vec3::Z);
        // Toggling the sphere off hands its region to the last-resort tier.
        assert!(f.set_enabled(sphere, false));
        assert_eq!(
            f.sample(Vec3::new(0.0, 5.0, 0.0), Vec3::Y).tier,
            Applied::LastResort
        );
        assert!(f.set_enabled(sphere, true));
        assert_eq!(
            f.sample(Vec3::new(0.0, 5.0, 0.0), Vec3::Y).tier,
            Applied::Normal
        );
        assert!(!f.set_enabled(SourceId(99), true));
        // Nothing at all: zero, previous up kept (a bad previous up falls back to +Y).
        let empty = GravityField::new();
        let s = empty.sample(Vec3::ONE, Vec3::ZERO);
        assert_eq!(
            (s.tier, s.acceleration, s.up),
            (Applied::Nothing, Vec3::ZERO, Vec3::Y)
        );
        let s = empty.sample(Vec3::ONE, Vec3::splat(f32::NAN));
        assert_eq!(s.up, Vec3::Y);
    }

    #[test]
    fn rotated_sources() {
        // A plane rotated so its up is +X: pulls along -X.
        let mut f = GravityField::new();
        f.add(GravitySource::new(Shape::Plane { range: 5.0 }, 2.0).at(
            Vec3::ZERO,
            Quat::from_rotation_z(-std::f32::consts::FRAC_PI_2),
        ));
        let s = f.sample(Vec3::new(0.0, 3.0, 0.0), Vec3::Y);
        assert!(
            (s.acceleration - Vec3::new(-2.0, 0.0, 0.0)).length() < 1e-5,
            "{}",
            s.acceleration
        );
        assert!((s.up - Vec3::X).length() < 1e-5);
    }
}

#[cfg(test)]
mod properties {
    use super::*;
    use engine_core::math::Vec2;
    use proptest::prelude::*;

    fn coord() -> impl Strategy<Value = f32> {
        prop_oneof![
            -1e30f32..1e30,
            -10f32..10.0,
            Just(0.0),
            Just(1.0),
            Just(-1.0),
            Just(1e-30)
        ]
    }

    fn len() -> impl Strategy<Value = f32> {
        prop_oneof![0f32..100.0, Just(0.0), Just(1e-30), Just(1e30)]
    }

    fn shape() -> impl Strategy<Value = Shape> {
        prop_oneof![
            len().prop_map(|range| Shape::Plane { range }),
            (len(), len(), len(), len()).prop_map(|(a, b, c, d)| {
                let mut r = [a, b, c, d];
                r.sort_by(|x, y| x.total_cmp(y));
                Shape::Sphere {
                    inner_falloff: r[0],
                    inner: r[1],
                    outer: r[2],
                    outer_falloff: r[3],
                }
            }),
            ((len(), len(), len()), (len(), len(), len(), len()), 0u8..64).prop_map(
                |((x, y, z), (i, fi, o, fo), faces)| Shape::Box {
                    half: Vec3::new(x, y, z),
                    inner: i.min(fi),
                    inner_falloff: i.max(fi),
                    outer: o.min(fo),
                    outer_falloff: o.max(fo),
                    faces: super::super::Faces(faces),
                }
            ),
            (len(), len(), len(), len(), any::<bool>()).prop_map(|(r, h, o, fo, caps)| {
                Shape::Cylinder {
                    radius: r,
                    half_height: h,
                    outer: o.min(fo),
                    outer_falloff: o.max(fo),
                    caps,
                }
            }),
            (len(), len(), len(), len(), len(), any::<bool>()).prop_map(
                |(radius, floor, wall, half_depth, range, inside)| Shape::LShape {
                    radius,
                    floor,
                    wall,
                    half_depth,
                    range,
                    side: if inside {
                        super::super::LSide::Inside
                    } else {
                        super::super::LSide::Outside
                    },
                }
            ),
            (len(), len(), len()).prop_map(|(x, z, range)| Shape::FinitePlane {
                half: Vec2::new(x, z),
                range
            }),
        ]
    }

    proptest! {
        /// Never NaN or infinite, and `up` is always a unit vector, for any finite point,
        /// degenerate or huge parameters and several overlapping sources (equal and opposite
        /// ones included).
        #[test]
        fn field_is_always_finite(
            shapes in proptest::collection::vec((shape(), -100f32..100.0, (coord(), coord(), coord())), 1..6),
            p in (coord(), coord(), coord()),
            angle in -7f32..7.0,
        ) {
            let mut f = GravityField::new();
            for (s, strength, (x, y, z)) in shapes {
                let pos = Vec3::new(x, y, z).clamp(Vec3::splat(-1e6), Vec3::splat(1e6));
                f.add(GravitySource::new(s, strength).at(pos, Quat::from_rotation_y(angle)));
                f.add(GravitySource::new(s, -strength).at(pos, Quat::from_rotation_y(angle)));
            }
            let p = Vec3::new(p.0, p.1, p.2);
            let s = f.sample(p, Vec3::new(0.0, 0.0, 2.0));
            prop_assert!(s.acceleration.is_finite());
            prop_assert!(s.up.is_finite());
            prop_assert!((s.up.length() - 1.0).abs() < 1e-4);
            // The index never changes which sources apply.
            let l = f.sample_linear(p, Vec3::new(0.0, 0.0, 2.0));
            prop_assert_eq!((s.tier, s.applying), (l.tier, l.applying));
        }

        /// The test above holds partly by construction (`finish` sanitises a non-finite sum
        /// and the paired sources cancel). Here each source is alone, and the *unsanitised*
        /// evaluation is checked: every source's own acceleration is finite wherever it
        /// applies, the field is exactly their sum, and `up` is `-a/|a|` whenever the field is
        /// not (near) zero. Checked against planted bugs: a sphere whose direction divides by
        /// the distance without its 1e-6 cut-off gives NaN at the centre (caught by the
        /// first assertion); `finish` returning the previous up for every field (caught by
        /// the last).
        #[test]
        fn unpaired_sources_evaluate_finite_and_up_opposes_the_field(
            shapes in proptest::collection::vec((shape(), -100f32..100.0, (coord(), coord(), coord())), 1..4),
            p in (coord(), coord(), coord()),
            angle in -7f32..7.0,
        ) {
            let mut f = GravityField::new();
            let mut sources = Vec::new();
            for (s, strength, (x, y, z)) in shapes {
                let pos = Vec3::new(x, y, z).clamp(Vec3::splat(-1e6), Vec3::splat(1e6));
                let src = GravitySource::new(s, strength).at(pos, Quat::from_rotation_y(angle));
                sources.push(src.clone());
                f.add(src);
            }
            let p = Vec3::new(p.0, p.1, p.2);
            let mut sum = Vec3::ZERO;
            for src in sources.iter().filter(|s| s.tier == Tier::Normal) {
                if let Some(a) = src.acceleration(p) {
                    prop_assert!(a.is_finite(), "{:?} at {p}: {a}", src.shape);
                    sum += a;
                }
            }
            let s = f.sample(p, Vec3::new(0.0, 0.0, 2.0));
            prop_assert!(s.acceleration.is_finite());
            if s.tier == Applied::Normal {
                prop_assert!((s.acceleration - sum).length() <= 1e-5 * (1.0 + sum.length()));
            }
            let m = s.acceleration.length();
            if m > MIN_ACCELERATION {
                let want = -s.acceleration / m;
                prop_assert!((s.up - want).length() < 1e-5, "up {} vs {want}", s.up);
            } else {
                prop_assert!((s.up - Vec3::Z).length() < 1e-6, "previous up kept: {}", s.up);
            }
        }
    }
}
