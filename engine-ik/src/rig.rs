//! Legged rigs: where each leg attaches, its chain and where its foot rests, in the body's
//! frame (+Y up, +Z forward, +X to the body's left). The robot is a preset; any rig can be
//! read from a scene whose joint nodes follow the naming convention of `docs/ik.md`.

use engine_core::math::{Mat4, Vec3};
use engine_core::scene::Scene;

use crate::chain::{Chain, ChainError, Frame, Joint, Swing};

#[derive(Debug, Clone, PartialEq)]
pub struct LegRig {
    pub name: String,
    /// Rest joints in the body frame, hip first, tip last.
    pub chain: Chain,
    /// Where the foot rests on flat ground (body frame).
    pub rest_foot: Vec3,
    /// Where the foot goes in the air (body frame).
    pub tuck: Vec3,
}

impl LegRig {
    pub fn hip(&self) -> Vec3 {
        self.chain.rest()[0]
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    pub legs: Vec<LegRig>,
    /// Height of the body origin above flat ground at rest.
    pub body_height: f32,
    /// The body's volume as spheres (centre in the body frame, radius): the controller keeps
    /// each out of the geometry (`docs/ik.md`, "Clearance").
    pub body: Vec<(Vec3, f32)>,
    /// Radius of the ball around each hip and knee kept out of the geometry.
    pub joint_radius: f32,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    #[error("the scene has no node named {0:?}")]
    NoBody(String),
    #[error("no leg joints: expected nodes named leg.<name>.<index> (docs/ik.md)")]
    NoLegs,
    #[error("leg {leg:?}: joint indices must run 0, 1, 2, ... without gaps; found {found:?}")]
    Gap { leg: String, found: Vec<usize> },
    #[error("leg {leg:?}: {source}")]
    Chain { leg: String, source: ChainError },
    #[error("node {0:?}: a leg joint name is leg.<name>.<index> with a whole-number index")]
    BadName(String),
    #[error("the body node's world transform cannot be inverted")]
    SingularBody,
}

/// Hinge limits of `spread` radians either side of a bone's rest angle about its parent
/// frame's right axis (the knee plane).
fn knee(chain_rest: &[Vec3], bone: usize, spread: f32) -> Joint {
    let probe = Chain::new(chain_rest.to_vec()).expect("rest chain");
    let pose = probe.rest_pose(Vec3::ZERO, engine_core::math::Quat::IDENTITY);
    let frames = probe.frames(&pose, engine_core::math::Quat::IDENTITY);
    let parent: Frame = frames[bone - 1];
    let d = frames[bone].forward;
    let r = parent.right();
    let rest = parent.forward.cross(d).dot(r).atan2(parent.forward.dot(d));
    Joint {
        swing: Swing::Hinge {
            axis: Vec3::X,
            min: rest - spread,
            max: rest + spread,
        },
        twist: (0.0, 0.0),
    }
}

impl Rig {
    /// The robot: a 0.4 × 0.3 m body, four legs of three bones (two elbows and a tip).
    /// Hips have a 40° cone around their rest direction (42° above the horizontal, so a hip
    /// never points straight up); both elbows hinge in the leg's
    /// vertical plane, ±75° around their rest bend.
    pub fn robot() -> Rig {
        let mut legs = Vec::new();
        for (name, x, z) in [
            ("front_left", 1.0f32, 1.0f32),
            ("front_right", -1.0, 1.0),
            ("back_left", 1.0, -1.0),
            ("back_right", -1.0, -1.0),
        ] {
            let hip = Vec3::new(0.12 * x, 0.0, 0.16 * z);
            // Outward, splayed 30 degrees toward the leg's end of the body.
            let out = Vec3::new(x * 0.866, 0.0, z * 0.5);
            let up = Vec3::Y;
            let j1 = hip + out * 0.09 + up * 0.08;
            let j2 = j1 + out * 0.10 - up * 0.10;
            let tip = j2 + out * 0.03 - up * 0.13;
            let rest = vec![hip, j1, j2, tip];
            let joints = vec![
                Joint {
                    swing: Swing::Ellipse {
                        up: 40f32.to_radians(),
                        down: 85f32.to_radians(),
                        left: 85f32.to_radians(),
                        right: 85f32.to_radians(),
                    },
                    twist: (0.0, 0.0),
                },
                knee(&rest, 1, 85f32.to_radians()),
                knee(&rest, 2, 85f32.to_radians()),
            ];
            let chain = Chain::with_joints(rest, joints, Vec3::Y).expect("robot leg");
            legs.push(LegRig {
                name: name.into(),
                rest_foot: tip,
                tuck: hip + out * 0.12 - up * 0.06,
                chain,
            });
        }
        // The body: a 0.24 x 0.10 x 0.36 m slab of six 5 cm spheres around the origin
        // (between the hips, at their height).
        let mut body = Vec::new();
        for x in [-0.07f32, 0.07] {
            for z in [-0.13f32, 0.0, 0.13] {
                body.push((Vec3::new(x, 0.0, z), 0.05));
            }
        }
        Rig {
            legs,
            body_height: 0.15,
            body,
            joint_radius: 0.01,
        }
    }

    /// Reads a rig from `scene`: the node named `body` is the body frame; nodes named
    /// `leg.<name>.<index>` are the joints of leg `<name>` in index order (0 = hip, the
    /// highest index = the tip); the tip's rest position is the rest foot and
    /// `body_height` is the body's height above the lowest rest foot. Legs have free joints;
    /// add limits on the result.
    pub fn from_scene(scene: &Scene) -> Result<Rig, RigError> {
        let body = scene
            .find("body")
            .ok_or_else(|| RigError::NoBody("body".into()))?;
        let inv: Mat4 = body.world.inverse();
        if !inv.is_finite() {
            return Err(RigError::SingularBody);
        }
        let mut legs: std::collections::BTreeMap<String, Vec<(usize, Vec3)>> = Default::default();
        for node in &scene.nodes {
            let Some(name) = node.name.as_deref() else {
                continue;
            };
            let Some(rest) = name.strip_prefix("leg.") else {
                continue;
            };
            let (leg, index) = rest
                .rsplit_once('.')
                .ok_or_else(|| RigError::BadName(name.into()))?;
            let index: usize = index.parse().map_err(|_| RigError::BadName(name.into()))?;
            let p = inv.transform_point3(node.world.w_axis.truncate());
            legs.entry(leg.to_string()).or_default().push((index, p));
        }
        if legs.is_empty() {
            return Err(RigError::NoLegs);
        }
        let mut out = Vec::new();
        for (name, mut joints) in legs {
            joints.sort_by_key(|j| j.0);
            let found: Vec<usize> = joints.iter().map(|j| j.0).collect();
            if found.iter().enumerate().any(|(k, &i)| k != i) {
                return Err(RigError::Gap { leg: name, found });
            }
            let rest: Vec<Vec3> = joints.iter().map(|j| j.1).collect();
            let tip = *rest.last().expect("non-empty");
            let hip = rest[0];
            let chain = Chain::new(rest).map_err(|source| RigError::Chain {
                leg: name.clone(),
                source,
            })?;
            out.push(LegRig {
                name,
                rest_foot: tip,
                tuck: hip + (tip - hip) * 0.5,
                chain,
            });
        }
        let lowest = out
            .iter()
            .map(|l| l.rest_foot.y)
            .fold(f32::INFINITY, f32::min);
        // The body: one sphere at its origin reaching halfway to the nearest hip (replace it
        // with the real shape on the result).
        let nearest_hip = out
            .iter()
            .map(|l| l.hip().length())
            .fold(f32::INFINITY, f32::min);
        Ok(Rig {
            legs: out,
            body_height: -lowest,
            body: vec![(Vec3::ZERO, 0.5 * nearest_hip)],
            joint_radius: 0.01,
        })
    }
}
