//! The robot's model (`game/assets/robot.gltf`, made by `tools/make_robot.py`): rigid parts
//! whose world matrices follow the simulation every frame — the body at the locomotion's body
//! position and rotation (its bob and tilt), each leg segment from one IK joint to the next.

use engine_core::math::{Mat3, Mat4, Quat, Vec3};
use engine_core::scene::{Scene, SceneAsset};
use engine_ik::{Locomotion, Rig};

/// The model, embedded in the binary (the game runs from any folder).
const ROBOT_GLTF: &[u8] = include_bytes!("../assets/robot.gltf");

pub struct RobotModel {
    pub asset: SceneAsset,
    body: usize,
    /// `segments[leg][s]`: the node of segment `s` of leg `leg`.
    segments: Vec<[usize; 3]>,
}

impl RobotModel {
    /// The embedded model, checked against the rig: a body node, and for each of the rig's legs
    /// three segment nodes whose meshes run along +Y for the bone's length (within 1 mm).
    pub fn load() -> Result<RobotModel, String> {
        Self::from_bytes(ROBOT_GLTF, &Rig::robot())
    }

    pub fn from_bytes(bytes: &[u8], rig: &Rig) -> Result<RobotModel, String> {
        let asset = engine_core::gltf::load_slice(bytes, None, "robot.gltf")
            .map_err(|e| format!("robot.gltf: {e}"))?;
        let scene = asset
            .main_scene()
            .ok_or("robot.gltf: the file has no scene")?;
        let find = |name: &str| {
            scene
                .nodes
                .iter()
                .position(|n| n.name.as_deref() == Some(name))
                .ok_or_else(|| format!("robot.gltf: no node named {name:?}"))
        };
        let body = find("body")?;
        let mut segments = Vec::new();
        for (leg, l) in rig.legs.iter().enumerate() {
            let rest = l.chain.rest();
            let mut nodes = [0usize; 3];
            for (s, node) in nodes.iter_mut().enumerate() {
                let name = format!("leg{leg}.{s}");
                *node = find(&name)?;
                let n = &scene.nodes[*node];
                let Some(mesh) = n.mesh.and_then(|m| asset.meshes.get(m)) else {
                    return Err(format!("robot.gltf: node {name:?} has no mesh"));
                };
                let top = mesh
                    .primitives
                    .iter()
                    .map(|p| p.bounds.max.y)
                    .fold(f32::NEG_INFINITY, f32::max);
                let bone = rest.get(s + 1).map(|b| b.distance(rest[s]));
                match bone {
                    Some(len) if (top - len).abs() <= 1e-3 => {}
                    _ => {
                        return Err(format!(
                            "robot.gltf: {name:?} is {top} m long, the rig's bone {bone:?}"
                        ))
                    }
                }
            }
            segments.push(nodes);
        }
        Ok(RobotModel {
            asset,
            body,
            segments,
        })
    }

    /// The model's scene as authored (what the renderer uploads).
    pub fn scene(&self) -> &Scene {
        self.asset.main_scene().expect("checked at load")
    }

    /// Sets `scene`'s (a copy of the model's) world matrices to the robot's pose.
    pub fn pose(&self, scene: &mut Scene, pose: &RobotPose) {
        let body = Mat4::from_rotation_translation(pose.body_rotation, pose.body_position);
        scene.nodes[self.body].world = body;
        for c in scene.nodes[self.body].children.clone() {
            scene.nodes[c].world = body * scene.nodes[c].local;
        }
        let up = pose.body_rotation * Vec3::Y;
        for (joints, nodes) in pose.legs.iter().zip(&self.segments) {
            for (s, &node) in nodes.iter().enumerate() {
                let (Some(a), Some(b)) = (joints.get(s), joints.get(s + 1)) else {
                    continue;
                };
                scene.nodes[node].world = segment(*a, *b, up);
            }
        }
    }
}

/// What the model shows of the robot: the body's place and turn, each leg's joints.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotPose {
    pub body_position: Vec3,
    pub body_rotation: Quat,
    pub legs: Vec<Vec<Vec3>>,
}

impl RobotPose {
    pub fn of(robot: &Locomotion) -> RobotPose {
        RobotPose {
            body_position: robot.body_position,
            body_rotation: robot.body_rotation,
            legs: robot.legs.iter().map(|l| l.pose.joints.clone()).collect(),
        }
    }

    /// Between `self` (t = 0) and `next` (t = 1): positions lerped, the body's turn slerped
    /// (what a frame between two simulation steps shows).
    pub fn lerp(&self, next: &RobotPose, t: f32) -> RobotPose {
        let t = if t.is_finite() {
            t.clamp(0.0, 1.0)
        } else {
            1.0
        };
        RobotPose {
            body_position: self.body_position.lerp(next.body_position, t),
            body_rotation: self.body_rotation.slerp(next.body_rotation, t).normalize(),
            legs: self
                .legs
                .iter()
                .zip(&next.legs)
                .map(|(a, b)| a.iter().zip(b).map(|(p, q)| p.lerp(*q, t)).collect())
                .collect(),
        }
    }
}

/// The rigid transform taking a part along +Y from the origin to one from `a` towards `b`,
/// its X across the bone and the body's up (any perpendicular when they are parallel).
pub fn segment(a: Vec3, b: Vec3, up: Vec3) -> Mat4 {
    let y = (b - a).try_normalize().unwrap_or(up);
    let x = y
        .cross(up)
        .try_normalize()
        .unwrap_or_else(|| y.any_orthonormal_vector());
    let z = x.cross(y);
    let r = Quat::from_mat3(&Mat3::from_cols(x, y, z)).normalize();
    Mat4::from_rotation_translation(r, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_matches_the_rig_and_its_parts_follow_the_joints() {
        let m = RobotModel::load().unwrap();
        let rig = Rig::robot();
        // Posed at the rig's rest pose: each segment's far end (its mesh's top centre) lands
        // on the next joint, computed here from the rest joints, not from the model.
        let mut scene = m.scene().clone();
        let mut env = engine_physics::env::EnvironmentQueries::new();
        env.add(engine_physics::env::SceneGeometry::from_triangles(
            engine_physics::env::shapes::cube(Vec3::new(0.0, -1.0, 0.0), Vec3::splat(1.0)),
            vec![],
            engine_physics::env::BuildPreset::Fast,
        ));
        let loco = Locomotion::new(
            rig.clone(),
            engine_ik::GaitMatrix::walk(4),
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Z,
            &crate::surfaces::LevelSurfaces(&env),
        );
        m.pose(&mut scene, &RobotPose::of(&loco));
        for (leg, nodes) in m.segments.iter().enumerate() {
            let j = &loco.legs[leg].pose.joints;
            for (s, &n) in nodes.iter().enumerate() {
                let len = j[s].distance(j[s + 1]);
                let tip = scene.nodes[n].world.transform_point3(Vec3::Y * len);
                assert!(tip.distance(j[s + 1]) < 1e-4, "leg {leg} segment {s}");
                let base = scene.nodes[n].world.transform_point3(Vec3::ZERO);
                assert!(base.distance(j[s]) < 1e-5);
            }
        }
        // The body sits at the body position; its front (+Z) along the rig's front hips.
        let w = scene.nodes[m.body].world;
        assert!(w.transform_point3(Vec3::ZERO).distance(loco.body_position) < 1e-5);
        let front = (loco.hip(0) + loco.hip(1)) * 0.5 - loco.body_position;
        assert!(w.transform_vector3(Vec3::Z).dot(front.normalize()) > 0.99);
        // A model whose segment is not the rig's bone length is refused.
        let text = std::str::from_utf8(ROBOT_GLTF).unwrap();
        let mut short = rig.clone();
        let rest: Vec<Vec3> = short.legs[0].chain.rest().to_vec();
        let longer: Vec<Vec3> = rest
            .iter()
            .map(|p| rest[0] + (*p - rest[0]) * 1.1)
            .collect();
        short.legs[0].chain = engine_ik::Chain::new(longer).unwrap();
        let e = RobotModel::from_bytes(text.as_bytes(), &short)
            .err()
            .unwrap();
        assert!(e.contains("leg0.0"), "{e}");
    }

    #[test]
    fn a_pose_between_two_steps_lies_between_them() {
        let a = RobotPose {
            body_position: Vec3::ZERO,
            body_rotation: Quat::IDENTITY,
            legs: vec![vec![Vec3::ZERO, Vec3::X]],
        };
        let b = RobotPose {
            body_position: Vec3::new(0.0, 0.0, -0.02),
            body_rotation: Quat::from_rotation_y(0.2),
            legs: vec![vec![Vec3::Y, Vec3::X + Vec3::Y]],
        };
        assert_eq!(a.lerp(&b, 0.0), a);
        let end = a.lerp(&b, 1.0);
        assert!(end.body_position.distance(b.body_position) < 1e-7);
        assert!(end.body_rotation.angle_between(b.body_rotation) < 1e-5);
        let mid = a.lerp(&b, 0.5);
        assert!(mid.body_position.distance(Vec3::new(0.0, 0.0, -0.01)) < 1e-7);
        // Half the turn, about the same axis.
        let half = Quat::from_rotation_y(0.1);
        assert!(mid.body_rotation.angle_between(half) < 1e-5);
        assert!(mid.legs[0][0].distance(Vec3::Y * 0.5) < 1e-7);
        // Out of range or NaN: clamped to the ends, never extrapolated.
        assert_eq!(a.lerp(&b, -3.0), a);
        assert!(a.lerp(&b, f32::NAN).body_position.distance(b.body_position) < 1e-7);
    }

    #[test]
    fn a_segment_has_a_frame_even_along_the_up() {
        for (a, b) in [
            (Vec3::ZERO, Vec3::Y),
            (Vec3::ZERO, Vec3::ZERO),
            (Vec3::ONE, Vec3::new(1.0, 1.0, 2.0)),
        ] {
            let m = segment(a, b, Vec3::Y);
            assert!(m.is_finite());
            let r = Mat3::from_mat4(m);
            assert!((r.determinant() - 1.0).abs() < 1e-4, "a rotation");
            if a != b {
                let d = m.transform_vector3(Vec3::Y);
                assert!(d.distance((b - a).normalize()) < 1e-5);
            }
        }
    }
}
