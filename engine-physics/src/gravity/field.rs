//! The gravity field: sources in tiers, toggled at run time, sampled at a point.
//!
//! Tiers, as in Super Mario Galaxy: every enabled **normal** source whose region contains the
//! point is summed; **last-resort** sources are summed only where no normal source's region
//! contains the point; the **global** gravity applies only where no source of either tier
//! does. Regions decide, not magnitudes: a normal source's zero-strength falloff band still
//! shadows the last-resort tier there.

use engine_core::math::{Quat, Vec3};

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

    /// World-space acceleration, or `None` outside the source's region.
    pub fn acceleration(&self, p: Vec3) -> Option<Vec3> {
        let local = self.rotation.inverse() * (p - self.position);
        self.shape
            .eval(local)
            .map(|a| self.rotation * a * self.strength)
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

#[derive(Debug, Clone, PartialEq)]
pub struct GravitySample {
    pub acceleration: Vec3,
    /// Unit vector opposite the acceleration; the caller's previous up where the acceleration
    /// is (near) zero.
    pub up: Vec3,
    pub tier: Applied,
    /// Sources whose region contains the point, in the tier that applied.
    pub sources: Vec<SourceId>,
}

/// Below this magnitude (m/s²) the field has no direction and `up` is kept.
pub const MIN_ACCELERATION: f32 = 1e-5;

#[derive(Debug, Clone, Default)]
pub struct GravityField {
    sources: Vec<GravitySource>,
    /// Acceleration of the global gravity, when there is one.
    pub global: Option<Vec3>,
}

impl GravityField {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn add(&mut self, source: GravitySource) -> SourceId {
        self.sources.push(source);
        SourceId(self.sources.len() as u32 - 1)
    }

    pub fn source(&self, id: SourceId) -> Option<&GravitySource> {
        self.sources.get(id.0 as usize)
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

    pub fn sample(&self, p: Vec3, previous_up: Vec3) -> GravitySample {
        let mut result = None;
        for tier in [Tier::Normal, Tier::LastResort] {
            let mut sum = Vec3::ZERO;
            let mut ids = Vec::new();
            for (i, s) in self.sources.iter().enumerate() {
                if s.enabled && s.tier == tier {
                    if let Some(a) = s.acceleration(p) {
                        sum += a;
                        ids.push(SourceId(i as u32));
                    }
                }
            }
            if !ids.is_empty() {
                let applied = if tier == Tier::Normal {
                    Applied::Normal
                } else {
                    Applied::LastResort
                };
                result = Some((sum, applied, ids));
                break;
            }
        }
        let (mut acceleration, tier, sources) = result.unwrap_or_else(|| match self.global {
            Some(g) => (g, Applied::Global, Vec::new()),
            None => (Vec3::ZERO, Applied::Nothing, Vec::new()),
        });
        if !acceleration.is_finite() {
            acceleration = Vec3::ZERO;
        }
        let keep = previous_up.try_normalize().unwrap_or(Vec3::Y);
        let m = acceleration.length();
        let up = if m > MIN_ACCELERATION {
            -acceleration / m
        } else {
            keep
        };
        GravitySample {
            acceleration,
            up,
            tier,
            sources,
        }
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
        assert_eq!(s.sources.len(), 2);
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
        let s = f.sample(Vec3::new(0.0, 19.99, 0.0), Vec3::Y);
        assert_eq!(s.tier, Applied::Normal);
        assert_eq!(s.sources, vec![sphere]);
        // Outside it, the plane applies.
        let s = f.sample(Vec3::new(0.0, 25.0, 0.0), Vec3::Y);
        assert_eq!(s.tier, Applied::LastResort);
        assert_eq!(s.sources, vec![floor]);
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
            (len(), len(), len(), len(), len(), len(), len()).prop_map(
                |(x, y, z, i, fi, o, fo)| Shape::Box {
                    half: Vec3::new(x, y, z),
                    inner: i.min(fi),
                    inner_falloff: i.max(fi),
                    outer: o.min(fo),
                    outer_falloff: o.max(fo)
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
            let s = f.sample(Vec3::new(p.0, p.1, p.2), Vec3::new(0.0, 0.0, 2.0));
            prop_assert!(s.acceleration.is_finite());
            prop_assert!(s.up.is_finite());
            prop_assert!((s.up.length() - 1.0).abs() < 1e-4);
        }
    }
}
