//! The bridge between engine-physics and engine-ik: the robot's feet find surfaces through
//! the environment queries (engine-ik only knows the `SurfaceQuery` trait).

use engine_core::math::Vec3;
use engine_ik::{SurfaceHit, SurfaceQuery};
use engine_physics::env::EnvironmentQueries;

/// Closest-point queries of the loaded level, as footholds (the pseudo-normal, so a foot on
/// an edge or corner gets the mean of the faces there).
pub struct LevelSurfaces<'a>(pub &'a EnvironmentQueries);

impl SurfaceQuery for LevelSurfaces<'_> {
    fn closest(&self, p: Vec3, max_distance: f32) -> Option<SurfaceHit> {
        self.0.closest_point(p, max_distance).map(|h| SurfaceHit {
            point: h.point,
            normal: h.normal,
        })
    }

    fn crosses(&self, a: Vec3, b: Vec3) -> Option<bool> {
        let d = b - a;
        let len = d.length();
        if !(len > 1e-6 && len.is_finite()) {
            return Some(false);
        }
        Some(self.0.ray_any(a, d / len, len))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine_ik::{GaitMatrix, Input, LegPhase, Locomotion, MoveState, Rig};
    use engine_physics::env::shapes::cube;
    use engine_physics::env::{BuildPreset, SceneGeometry};

    #[test]
    fn the_robot_walks_on_level_geometry() {
        // A 4 m box; the robot walks along its top.
        let mut env = EnvironmentQueries::new();
        env.add(SceneGeometry::from_triangles(
            cube(Vec3::ZERO, Vec3::splat(2.0)),
            vec![],
            BuildPreset::Fast,
        ));
        let surfaces = LevelSurfaces(&env);
        let start = Vec3::new(-1.0, 2.0, 0.0);
        let mut loco = Locomotion::new(
            Rig::robot(),
            GaitMatrix::walk(4),
            start,
            Vec3::Y,
            Vec3::X,
            &surfaces,
        );
        let mut steps = 0;
        for k in 1..=120 {
            let r = loco.update(
                1.0 / 60.0,
                Input {
                    position: start + Vec3::X * 0.5 * k as f32 / 60.0,
                    forward: Vec3::X,
                    up: Vec3::Y,
                    state: MoveState::Walk,
                    airborne: false,
                },
                &surfaces,
            );
            steps += r.started.len();
        }
        assert!(steps >= 6, "{steps} steps");
        // Every planted foot stands on the box's top face.
        for leg in loco
            .legs
            .iter()
            .filter(|l| l.phase == LegPhase::Ready || l.phase == LegPhase::Done)
        {
            assert!((leg.foot.y - 2.0).abs() < 1e-5, "foot {}", leg.foot);
        }
    }
}
