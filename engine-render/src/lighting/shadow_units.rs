//! The other-light shadow atlas's 16 units, handed out by importance and stable from frame to
//! frame. A spot light takes 1 unit, a point light 6 (its cube faces); the count never changes
//! per platform (a weaker profile lowers the tile resolution). The source gave units first come,
//! first served, and its shadows flickered as lights swapped places; here:
//!
//! - the order is total — importance, then the light's key — so the same requests in any order
//!   give the same assignment;
//! - a light that holds units counts [`KEEP_FACTOR`] times its importance, so it keeps them
//!   until another is clearly more important (hysteresis), and with unchanged inputs the
//!   assignment never changes (the held set is a fixed point of the greedy choice);
//! - a kept light keeps its tiles (the same unit indices), so a static shadow can be reused;
//! - a light without units is still lit, unshadowed.

use std::collections::BTreeMap;

use engine_core::math::Vec3;

use super::punctual::PunctualLight;
use crate::camera::Frustum;

/// Units of the other-light shadow atlas, on every profile.
pub const SHADOW_UNITS: usize = 16;

/// How much more a held light's importance counts when units are handed out again.
pub const KEEP_FACTOR: f32 = 1.5;

/// One light's wish for units this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitRequest {
    /// A key stable across frames (e.g. the light node's GUID, hashed).
    pub light: u64,
    /// 1 for a spot light, 6 for a point light (anything else is not a valid request).
    pub units: u32,
    /// How much its shadow matters this frame ([`importance`]); 0 or less, or NaN: none.
    pub importance: f32,
}

/// What a frame got: each shadowed light's unit indices (0..16), and the totals for the stats.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Assignment {
    pub units: BTreeMap<u64, Vec<u8>>,
    /// Units asked for (valid requests).
    pub asked: u32,
    pub used: u32,
}

/// The allocator's memory between frames: who holds which units.
#[derive(Debug, Clone, Default)]
pub struct ShadowUnits {
    held: BTreeMap<u64, Vec<u8>>,
}

impl ShadowUnits {
    pub fn new() -> ShadowUnits {
        ShadowUnits::default()
    }

    /// Hands out the units for this frame's `requests` and remembers the result.
    pub fn assign(&mut self, requests: &[UnitRequest]) -> Assignment {
        // Valid requests, one per light (a key listed twice: its largest wish).
        let mut wishes: BTreeMap<u64, (u32, f32)> = BTreeMap::new();
        for r in requests {
            let valid = matches!(r.units, 1 | 6) && r.importance > 0.0 && r.importance.is_finite();
            if !valid {
                continue;
            }
            let e = wishes.entry(r.light).or_insert((r.units, r.importance));
            *e = (e.0.max(r.units), e.1.max(r.importance));
        }
        let asked = wishes.values().map(|w| w.0).sum();
        // Held lights count more; ties go to the smaller key. A total order: the request order
        // does not matter.
        let mut order: Vec<(f32, u64, u32)> = wishes
            .iter()
            .map(|(&light, &(units, importance))| {
                let keeps = self
                    .held
                    .get(&light)
                    .is_some_and(|u| u.len() == units as usize);
                let effective = if keeps {
                    importance * KEEP_FACTOR
                } else {
                    importance
                };
                (effective, light, units)
            })
            .collect();
        order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut left = SHADOW_UNITS as u32;
        let mut chosen: Vec<(u64, u32)> = Vec::new();
        for (_, light, units) in order {
            if units <= left {
                left -= units;
                chosen.push((light, units));
            }
        }
        // Kept lights keep their tiles; the others take the lowest free ones.
        let mut taken = [false; SHADOW_UNITS];
        let mut units: BTreeMap<u64, Vec<u8>> = BTreeMap::new();
        for &(light, n) in &chosen {
            if let Some(u) = self.held.get(&light).filter(|u| u.len() == n as usize) {
                for &i in u {
                    taken[i as usize] = true;
                }
                units.insert(light, u.clone());
            }
        }
        for &(light, n) in &chosen {
            if units.contains_key(&light) {
                continue;
            }
            let mut mine = Vec::with_capacity(n as usize);
            for (i, t) in taken.iter_mut().enumerate() {
                if mine.len() == n as usize {
                    break;
                }
                if !*t {
                    *t = true;
                    mine.push(i as u8);
                }
            }
            units.insert(light, mine);
        }
        self.held = units.clone();
        let used = units.values().map(|u| u.len() as u32).sum();
        Assignment { units, asked, used }
    }
}

/// How much a light's shadow matters from `camera`: 0 where its range does not reach the view
/// (`frustum`); otherwise its strength (candela × brightest colour channel) at the camera,
/// by the inverse square of its distance (at least 1 m), times the share of the view its lit
/// region can cover (its range over its distance, at most 1). Our choice, documented: brighter,
/// nearer, larger lights first.
pub fn importance(light: &PunctualLight, camera: Vec3, frustum: &Frustum) -> f32 {
    let reach = light.reach().unwrap_or(f32::INFINITY);
    if reach <= 0.0 {
        return 0.0;
    }
    if reach.is_finite() {
        let r = Vec3::splat(reach);
        if !frustum.intersects_box(light.position - r, light.position + r) {
            return 0.0;
        }
    }
    let d = light.position.distance(camera);
    if !d.is_finite() {
        return 0.0;
    }
    let strength = light.intensity.max(0.0) * light.color.max_element().max(0.0);
    let coverage = (reach / d.max(1e-3)).min(1.0);
    strength / d.max(1.0).powi(2) * coverage
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(light: u64, units: u32, importance: f32) -> UnitRequest {
        UnitRequest {
            light,
            units,
            importance,
        }
    }

    #[test]
    fn three_points_ask_for_18_and_the_two_most_important_get_12() {
        let mut a = ShadowUnits::new();
        let r = [
            req(1, 6, 1.0),
            req(2, 6, 3.0),
            req(3, 6, 2.0),
            req(4, 1, 0.5),
        ];
        let got = a.assign(&r);
        assert_eq!(got.asked, 19);
        assert_eq!(got.used, 13);
        assert_eq!(got.units[&2], vec![0, 1, 2, 3, 4, 5]);
        assert_eq!(got.units[&3], vec![6, 7, 8, 9, 10, 11]);
        assert!(
            !got.units.contains_key(&1),
            "6 units do not fit in the 4 left"
        );
        assert_eq!(got.units[&4], vec![12], "the spot fits");
        // Light 1 becomes a bit more important than light 3: not enough to take its units.
        let got = a.assign(&[
            req(1, 6, 2.5),
            req(2, 6, 3.0),
            req(3, 6, 2.0),
            req(4, 1, 0.5),
        ]);
        assert!(!got.units.contains_key(&1));
        // Clearly more important (above 1.5 x): it takes light 3's place next frame, and light
        // 2 keeps its tiles.
        let got = a.assign(&[
            req(1, 6, 3.5),
            req(2, 6, 3.0),
            req(3, 6, 2.0),
            req(4, 1, 0.5),
        ]);
        assert_eq!(got.units[&2], vec![0, 1, 2, 3, 4, 5]);
        assert_eq!(got.units[&1], vec![6, 7, 8, 9, 10, 11]);
        assert!(!got.units.contains_key(&3));
    }

    #[test]
    fn invalid_requests_get_nothing() {
        let mut a = ShadowUnits::new();
        let got = a.assign(&[
            req(1, 0, 1.0),
            req(2, 3, 1.0),
            req(3, 6, f32::NAN),
            req(4, 1, -1.0),
            req(5, 1, 0.0),
            req(6, 1, f32::INFINITY),
        ]);
        assert_eq!(got, Assignment::default());
    }

    #[test]
    fn importance_prefers_near_bright_visible_lights() {
        let frustum = Frustum::from_clip(
            crate::camera::CameraSetup::vulkan_perspective(1.0, 1.0, 0.1, 100.0)
                * engine_core::math::camera::rh::view::look_at_mat4(
                    Vec3::ZERO,
                    Vec3::NEG_Z,
                    Vec3::Y,
                ),
        );
        let light = |z: f32, intensity: f32, range: Option<f32>| PunctualLight {
            node: 0,
            position: Vec3::new(0.0, 0.0, z),
            direction: Vec3::ZERO,
            color: Vec3::new(1.0, 0.5, 0.5),
            intensity,
            range,
            cone: None,
            shadows: Default::default(),
            mask: None,
        };
        let i = |l: PunctualLight| importance(&l, Vec3::ZERO, &frustum);
        assert!(i(light(-5.0, 10.0, Some(3.0))) > i(light(-10.0, 10.0, Some(3.0))));
        assert!(i(light(-5.0, 20.0, Some(3.0))) > i(light(-5.0, 10.0, Some(3.0))));
        assert!(i(light(-5.0, 10.0, Some(6.0))) > i(light(-5.0, 10.0, Some(3.0))));
        // Behind the camera, its range not reaching the view: none.
        assert_eq!(i(light(10.0, 10.0, Some(3.0))), 0.0);
        // Behind, but reaching into the view: some.
        assert!(i(light(2.0, 10.0, Some(3.0))) > 0.0);
        assert!(
            i(light(10.0, 10.0, None)) > 0.0,
            "an infinite range always reaches"
        );
        assert_eq!(i(light(f32::NAN, 10.0, None)), 0.0);
    }
}
