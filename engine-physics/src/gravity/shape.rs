//! Gravity source shapes, evaluated in the source's local frame (origin at the source, +Y its
//! up). Each returns `None` where the point is outside the shape's region (the source does not
//! apply there) and `Some(acceleration)` inside it — possibly a weak or zero vector in a falloff
//! band: the region, not the magnitude, decides whether a source applies.
//!
//! Plane, sphere and box follow Catlike Coding's "Complex Gravity" (strength g in m/s², linear
//! falloff bands); the other shapes are built from the same pieces.

use engine_core::math::{Vec2, Vec3};

/// Distances below this are treated as "at the centre": the direction is undefined there, so
/// the acceleration is zero (the field then keeps the caller's previous up).
pub const EPS: f32 = 1e-6;

/// `1 - (x - start) / (end - start)` clamped to [0, 1]; a zero-width band is a step.
fn fall(x: f32, start: f32, end: f32) -> f32 {
    if end - start <= EPS {
        return if x <= start { 1.0 } else { 0.0 };
    }
    (1.0 - (x - start) / (end - start)).clamp(0.0, 1.0)
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Infinite plane through the origin with normal +Y: full strength on and below it, linear
    /// falloff to zero at `range` above it. Applies where height <= range.
    Plane { range: f32 },
    /// Attracting sphere (negative strength repels): zero inside `inner_falloff`, rising to
    /// full at `inner`, full up to `outer`, falling to zero at `outer_falloff`.
    /// Applies where inner_falloff <= r <= outer_falloff.
    Sphere {
        inner_falloff: f32,
        inner: f32,
        outer: f32,
        outer_falloff: f32,
    },
    /// Box of half extents `half`. Outside: pulls toward the nearest point of the box, full up
    /// to `outer` from the surface, falling to zero at `outer_falloff`. Inside: pulls toward
    /// the nearest face, full up to `inner` from that face, falling to zero at `inner_falloff`.
    /// Applies where the distance to the surface is within the matching falloff distance.
    Box {
        half: Vec3,
        inner: f32,
        inner_falloff: f32,
        outer: f32,
        outer_falloff: f32,
    },
    /// Rectangle in the XZ plane (half extents `half` along X and Z) with normal +Y, pulling
    /// along -Y over the rectangle's footprint, from height 0 up to `range` with linear falloff.
    /// Past the edges it does not apply (a finite plane is a footprint, not a plane).
    FinitePlane { half: Vec2, range: f32 },
}

impl Shape {
    /// Acceleration per unit strength at local point `p` (so `strength * result` is m/s²).
    pub fn eval(&self, p: Vec3) -> Option<Vec3> {
        match *self {
            Shape::Plane { range } => {
                let h = p.y;
                if h > range {
                    return None;
                }
                let k = if h > 0.0 { fall(h, 0.0, range) } else { 1.0 };
                Some(Vec3::new(0.0, -k, 0.0))
            }
            Shape::Sphere {
                inner_falloff,
                inner,
                outer,
                outer_falloff,
            } => {
                let r = p.length();
                if r > outer_falloff || r < inner_falloff {
                    return None;
                }
                let k = if r > outer {
                    fall(r, outer, outer_falloff)
                } else if r < inner {
                    // Rising from 0 at inner_falloff to 1 at inner.
                    1.0 - fall(r, inner_falloff, inner)
                } else {
                    1.0
                };
                if r < EPS {
                    return Some(Vec3::ZERO);
                }
                Some(-p / r * k)
            }
            Shape::Box {
                half,
                inner,
                inner_falloff,
                outer,
                outer_falloff,
            } => {
                let outside = p.abs().cmpgt(half);
                if outside.any() {
                    // Vector from p to the nearest point of the box.
                    let nearest = p.clamp(-half, half);
                    let v = nearest - p;
                    let d = v.length();
                    if d > outer_falloff {
                        return None;
                    }
                    let k = fall(d, outer, outer_falloff);
                    return Some(if d < EPS { Vec3::ZERO } else { v / d * k });
                }
                // Inside: the face with the smallest distance; ties broken by axis order
                // X, then Y, then Z, and on an axis by the positive face (documented).
                let dist = half - p.abs();
                let mut axis = 0;
                for a in 1..3 {
                    if dist[a] < dist[axis] {
                        axis = a;
                    }
                }
                let d = dist[axis];
                if d > inner_falloff {
                    return None;
                }
                let k = fall(d, inner, inner_falloff);
                let mut v = Vec3::ZERO;
                v[axis] = if p[axis] >= 0.0 { k } else { -k };
                Some(v)
            }
            Shape::FinitePlane { half, range } => {
                if p.x.abs() > half.x || p.z.abs() > half.y || p.y < 0.0 || p.y > range {
                    return None;
                }
                Some(Vec3::new(0.0, -fall(p.y, 0.0, range), 0.0))
            }
        }
    }

    /// A local-space box that contains the whole region (for the spatial index); `None` for
    /// unbounded regions (the infinite plane).
    pub fn local_bounds(&self) -> Option<(Vec3, Vec3)> {
        match *self {
            Shape::Plane { .. } => None,
            Shape::Sphere { outer_falloff, .. } => {
                Some((Vec3::splat(-outer_falloff), Vec3::splat(outer_falloff)))
            }
            Shape::Box {
                half,
                outer_falloff,
                ..
            } => Some((-half - outer_falloff, half + outer_falloff)),
            Shape::FinitePlane { half, range } => Some((
                Vec3::new(-half.x, 0.0, -half.y),
                Vec3::new(half.x, range, half.y),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn plane_full_below_linear_above_none_past_range() {
        let s = Shape::Plane { range: 4.0 };
        assert_eq!(s.eval(Vec3::new(3.0, -10.0, 7.0)), Some(-Vec3::Y));
        assert_eq!(s.eval(Vec3::new(0.0, 0.0, 0.0)), Some(-Vec3::Y));
        // 1 m above a 4 m range: 1 - 1/4 = 0.75.
        assert!(close(
            s.eval(Vec3::new(0.0, 1.0, 0.0)).unwrap(),
            Vec3::new(0.0, -0.75, 0.0)
        ));
        // At the range the region still applies with zero magnitude; past it, not at all.
        assert_eq!(
            s.eval(Vec3::new(0.0, 4.0, 0.0)),
            Some(Vec3::new(0.0, -0.0, 0.0))
        );
        assert_eq!(s.eval(Vec3::new(0.0, 4.001, 0.0)), None);
    }

    #[test]
    fn sphere_bands() {
        let s = Shape::Sphere {
            inner_falloff: 1.0,
            inner: 2.0,
            outer: 10.0,
            outer_falloff: 15.0,
        };
        // Full strength between inner and outer, toward the centre.
        assert!(close(
            s.eval(Vec3::new(5.0, 0.0, 0.0)).unwrap(),
            Vec3::new(-1.0, 0.0, 0.0)
        ));
        // Outer band: r = 12 -> 1 - 2/5 = 0.6.
        assert!(close(
            s.eval(Vec3::new(0.0, 12.0, 0.0)).unwrap(),
            Vec3::new(0.0, -0.6, 0.0)
        ));
        // Inner band: r = 1.5 -> halfway from 1 to 2 -> 0.5.
        assert!(close(
            s.eval(Vec3::new(0.0, 0.0, 1.5)).unwrap(),
            Vec3::new(0.0, 0.0, -0.5)
        ));
        assert_eq!(s.eval(Vec3::new(0.5, 0.0, 0.0)), None);
        assert_eq!(s.eval(Vec3::new(16.0, 0.0, 0.0)), None);
        // The centre of a solid sphere: applies, zero, finite.
        let solid = Shape::Sphere {
            inner_falloff: 0.0,
            inner: 0.0,
            outer: 1.0,
            outer_falloff: 2.0,
        };
        assert_eq!(solid.eval(Vec3::ZERO), Some(Vec3::ZERO));
    }

    #[test]
    fn box_outside_faces_edges_corners_and_inside() {
        let s = Shape::Box {
            half: Vec3::splat(1.0),
            inner: 0.5,
            inner_falloff: 1.0,
            outer: 1.0,
            outer_falloff: 3.0,
        };
        // Above the top face, within `outer`: straight down at full strength.
        assert!(close(s.eval(Vec3::new(0.2, 1.5, -0.3)).unwrap(), -Vec3::Y));
        // Off an edge: toward the edge, direction (-1, -1, 0)/sqrt2, distance sqrt(2)*1 ->
        // falloff 1 - (1.414 - 1)/2.
        let d = 2f32.sqrt();
        let k = 1.0 - (d - 1.0) / 2.0;
        assert!(close(
            s.eval(Vec3::new(2.0, 2.0, 0.0)).unwrap(),
            Vec3::new(-1.0, -1.0, 0.0) / d * k
        ));
        // Past a corner beyond the falloff: none.
        assert_eq!(s.eval(Vec3::splat(3.0)), None);
        // Inside near the +X face (distance 0.2 < inner): pulled toward +X at full strength.
        assert!(close(s.eval(Vec3::new(0.8, 0.1, 0.0)).unwrap(), Vec3::X));
        // Inside, 0.75 from the nearest face: falloff 1 - (0.75-0.5)/0.5 = 0.5.
        assert!(close(
            s.eval(Vec3::new(0.0, -0.25, 0.0)).unwrap(),
            Vec3::new(0.0, -0.5, 0.0)
        ));
        // The exact centre is 1 from every face: the inner falloff boundary, zero, applies.
        assert_eq!(s.eval(Vec3::ZERO), Some(Vec3::ZERO));
    }

    #[test]
    fn finite_plane_footprint() {
        let s = Shape::FinitePlane {
            half: Vec2::new(2.0, 1.0),
            range: 2.0,
        };
        assert!(close(
            s.eval(Vec3::new(1.9, 1.0, -0.9)).unwrap(),
            Vec3::new(0.0, -0.5, 0.0)
        ));
        assert_eq!(s.eval(Vec3::new(2.1, 1.0, 0.0)), None);
        assert_eq!(s.eval(Vec3::new(0.0, -0.1, 0.0)), None);
        assert_eq!(s.eval(Vec3::new(0.0, 2.5, 0.0)), None);
    }

    #[test]
    fn zero_width_bands_are_steps_not_nan() {
        let s = Shape::Sphere {
            inner_falloff: 1.0,
            inner: 1.0,
            outer: 1.0,
            outer_falloff: 1.0,
        };
        let v = s.eval(Vec3::new(1.0, 0.0, 0.0)).unwrap();
        assert!(v.is_finite());
        let p = Shape::Plane { range: 0.0 };
        assert!(p.eval(Vec3::new(0.0, 0.0, 0.0)).unwrap().is_finite());
    }
}
