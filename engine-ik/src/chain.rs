//! Chains of bones with joint constraints, and the frames the constraints are measured in.
//!
//! A chain is described by its rest pose: joint positions in the chain's base frame (root
//! first, tip last). Bone lengths come from the rest pose once and never change.
//!
//! Every bone has a frame: its direction `forward` and an `up` perpendicular to it. The base
//! frame (the first bone's parent) is the base rotation applied to the first bone's rest
//! direction and the chain's `base_up`. The first bone's own frame takes the base up made
//! perpendicular to its direction; each following bone's frame is its parent's frame carried
//! along by the smallest rotation from the parent's direction to its own (parallel
//! transport). Every bone's frame is then turned about its direction by its twist. A joint's constraint limits a bone's direction
//! in its parent's frame, in coordinates x = right (up × forward), y = up, z = forward.

use engine_core::math::{Quat, Vec3};

/// Lengths below this are zero-length bones; directions below it are undefined.
pub const EPS: f32 = 1e-7;

/// How a bone's direction may deviate from its parent's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Swing {
    Free,
    /// Rotation about `axis` (parent-frame coordinates) only, by an angle from the parent's
    /// forward in `min..=max` radians (right-hand rule about the axis).
    Hinge {
        axis: Vec3,
        min: f32,
        max: f32,
    },
    /// Within `angle` radians of the parent's forward (0..=π).
    Cone {
        angle: f32,
    },
    /// Within an elliptical cone: the paper's four angles (radians, each below π/2) toward
    /// the parent frame's +up, -up, -right ("left") and +right.
    Ellipse {
        up: f32,
        down: f32,
        left: f32,
        right: f32,
    },
}

/// One joint: the swing limit of the bone it starts, and its twist range about its own axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    pub swing: Swing,
    /// Allowed twist in radians, `min <= 0 <= max`; `(0, 0)` holds the bone's roll fixed.
    pub twist: (f32, f32),
}

impl Default for Joint {
    fn default() -> Self {
        Joint {
            swing: Swing::Free,
            twist: (0.0, 0.0),
        }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainError {
    #[error("a chain needs at least two joints, got {0}")]
    TooShort(usize),
    #[error("rest joint {0} is not finite")]
    NonFinite(usize),
    #[error("joint {joint}: {problem}")]
    BadConstraint { joint: usize, problem: String },
    #[error("expected {expected} joints, got {got}")]
    WrongJointCount { expected: usize, got: usize },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    rest: Vec<Vec3>,
    lengths: Vec<f32>,
    rest_dirs: Vec<Vec3>,
    joints: Vec<Joint>,
    base_up: Vec3,
    reach: f32,
}

impl Chain {
    /// A chain from rest joint positions (base frame), every joint free.
    pub fn new(rest: Vec<Vec3>) -> Result<Chain, ChainError> {
        let n = rest.len();
        Self::with_joints(rest, vec![Joint::default(); n.saturating_sub(1)], Vec3::Y)
    }

    /// A chain with one [`Joint`] per bone and the base frame's up (base coordinates).
    pub fn with_joints(
        rest: Vec<Vec3>,
        joints: Vec<Joint>,
        base_up: Vec3,
    ) -> Result<Chain, ChainError> {
        if rest.len() < 2 {
            return Err(ChainError::TooShort(rest.len()));
        }
        if let Some(i) = rest.iter().position(|p| !p.is_finite()) {
            return Err(ChainError::NonFinite(i));
        }
        if joints.len() != rest.len() - 1 {
            return Err(ChainError::WrongJointCount {
                expected: rest.len() - 1,
                got: joints.len(),
            });
        }
        for (i, j) in joints.iter().enumerate() {
            validate(j).map_err(|problem| ChainError::BadConstraint { joint: i, problem })?;
        }
        let lengths: Vec<f32> = rest.windows(2).map(|w| w[0].distance(w[1])).collect();
        // Directions of zero-length bones borrow the nearest defined one (or +Y).
        let mut rest_dirs: Vec<Option<Vec3>> = rest
            .windows(2)
            .map(|w| (w[1] - w[0]).try_normalize())
            .collect();
        let first = rest_dirs
            .iter()
            .flatten()
            .next()
            .copied()
            .unwrap_or(Vec3::Y);
        let mut last = first;
        for d in rest_dirs.iter_mut() {
            match d {
                Some(v) => last = *v,
                None => *d = Some(last),
            }
        }
        let reach = lengths.iter().sum();
        Ok(Chain {
            rest,
            lengths,
            rest_dirs: rest_dirs.into_iter().map(|d| d.unwrap_or(first)).collect(),
            joints,
            base_up: base_up.try_normalize().unwrap_or(Vec3::Y),
            reach,
        })
    }

    pub fn rest(&self) -> &[Vec3] {
        &self.rest
    }
    pub fn lengths(&self) -> &[f32] {
        &self.lengths
    }
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    pub fn bones(&self) -> usize {
        self.lengths.len()
    }
    /// Total length: the farthest the tip can be from the root.
    pub fn reach(&self) -> f32 {
        self.reach
    }
    pub fn is_constrained(&self) -> bool {
        self.joints
            .iter()
            .any(|j| j.swing != Swing::Free || j.twist != (0.0, 0.0))
    }

    /// The rest pose placed at `root` with rotation `base`.
    pub fn rest_pose(&self, root: Vec3, base: Quat) -> Pose {
        let joints: Vec<Vec3> = self
            .rest
            .iter()
            .map(|p| root + base * (*p - self.rest[0]))
            .collect();
        let mut pose = Pose {
            joints,
            twists: vec![0.0; self.bones()],
            ups: vec![Vec3::Y; self.bones()],
            dirs: self.rest_dirs.iter().map(|d| base * *d).collect(),
        };
        pose.ups = self.frames(&pose, base).into_iter().map(|f| f.up).collect();
        pose
    }

    /// The base frame: forward = the first bone's rest direction, rotated by `base`.
    pub fn base_frame(&self, base: Quat) -> Frame {
        Frame::new(base * self.rest_dirs[0], base * self.base_up)
    }

    /// A bone's direction at `pose`, falling back to its rest direction (rotated by `base`)
    /// when the bone has zero length or its joints coincide.
    pub fn direction(&self, pose: &Pose, i: usize, base: Quat) -> Vec3 {
        let seg = pose.joints[i + 1] - pose.joints[i];
        // The direction the solver gave the bone, while the joints still agree with it: exact
        // even for bones too short for their joints' rounding (a 20 µm bone 3 m from the
        // origin), and the only record for a zero-length bone.
        if let Some(d) = pose.dirs.get(i).and_then(|d| d.try_normalize()) {
            let scale = 1.0 + pose.joints[i].abs().max_element();
            if (seg - d * self.lengths[i]).length() <= 1e-5 * scale {
                return d;
            }
        }
        if self.lengths[i] > EPS {
            if let Some(d) = seg.try_normalize() {
                return d;
            }
        }
        base * self.rest_dirs[i]
    }

    /// The frame of bone `i` with direction `d` and `twist`, given its parent's frame. The
    /// first bone's up is the base up made perpendicular to it (so a hinged limb's plane stays
    /// upright however the hip turns; the hip's limits keep it away from pointing along the
    /// base up); each later bone carries its parent's frame along (parallel transport).
    pub fn next_frame(&self, parent: &Frame, i: usize, d: Vec3, twist: f32, base: Quat) -> Frame {
        if i == 0 {
            let f = Frame::new(d, base * self.base_up);
            Frame::new(d, Quat::from_axis_angle(f.forward, twist) * f.up)
        } else {
            parent.child(d, twist)
        }
    }

    /// Every bone's frame at `pose`, propagated from the base frame.
    pub fn frames(&self, pose: &Pose, base: Quat) -> Vec<Frame> {
        let mut parent = self.base_frame(base);
        (0..self.bones())
            .map(|i| {
                let f = self.next_frame(
                    &parent,
                    i,
                    self.direction(pose, i, base),
                    pose.twists[i],
                    base,
                );
                parent = f;
                f
            })
            .collect()
    }

    /// True when some joint at `pose` is within `margin` radians of one of its swing limits
    /// (the pose would violate the limits shrunk by `margin`): the limb is near the edge of
    /// its workspace.
    pub fn near_limit(&self, pose: &Pose, base: Quat, margin: f32) -> bool {
        let mut parent = self.base_frame(base);
        for i in 0..self.bones() {
            let d = self.direction(pose, i, base);
            let shrunk = match self.joints[i].swing {
                Swing::Free => Swing::Free,
                Swing::Hinge { axis, min, max } => {
                    let mid = 0.5 * (min + max);
                    Swing::Hinge {
                        axis,
                        min: (min + margin).min(mid),
                        max: (max - margin).max(mid),
                    }
                }
                Swing::Cone { angle } => Swing::Cone {
                    angle: (angle - margin).max(0.0),
                },
                Swing::Ellipse {
                    up,
                    down,
                    left,
                    right,
                } => {
                    let s = |a: f32| (a - margin).max(1e-3);
                    Swing::Ellipse {
                        up: s(up),
                        down: s(down),
                        left: s(left),
                        right: s(right),
                    }
                }
            };
            if d.angle_between(constrain(shrunk, &parent, d)) > 1e-4 {
                return true;
            }
            parent = self.next_frame(&parent, i, d, pose.twists[i], base);
        }
        false
    }

    /// The largest violation of any joint's limits at `pose` (radians; 0 when all hold) —
    /// for tests and reports.
    pub fn violation(&self, pose: &Pose, base: Quat) -> f32 {
        let mut parent = self.base_frame(base);
        let mut worst = 0.0f32;
        for i in 0..self.bones() {
            let d = self.direction(pose, i, base);
            let c = constrain(self.joints[i].swing, &parent, d);
            worst = worst.max(d.angle_between(c));
            let (lo, hi) = self.joints[i].twist;
            let t = pose.twists[i];
            worst = worst.max(lo - t).max(t - hi);
            parent = self.next_frame(&parent, i, d, t, base);
        }
        worst
    }
}

fn validate(j: &Joint) -> Result<(), String> {
    let ok = |v: f32| v.is_finite();
    match j.swing {
        Swing::Free => {}
        Swing::Hinge { axis, min, max } => {
            if !axis.is_finite() || axis.length() < 1e-6 {
                return Err(format!("hinge axis {axis} is not a direction"));
            }
            if !(ok(min) && ok(max) && min <= max) {
                return Err(format!(
                    "hinge limits {min}..{max} rad are not an interval (min <= max, both finite)"
                ));
            }
        }
        Swing::Cone { angle } => {
            if !(ok(angle) && (0.0..=std::f32::consts::PI).contains(&angle)) {
                return Err(format!("cone angle {angle} rad must be within 0..=pi rad"));
            }
        }
        Swing::Ellipse {
            up,
            down,
            left,
            right,
        } => {
            for v in [up, down, left, right] {
                if !(ok(v) && v > 0.0 && v < std::f32::consts::FRAC_PI_2) {
                    return Err(format!(
                        "ellipse angles must be in (0, pi/2) rad, got up {up}, down {down}, left {left}, right {right}"
                    ));
                }
            }
        }
    }
    let (lo, hi) = j.twist;
    if !(ok(lo) && ok(hi) && lo <= 0.0 && hi >= 0.0) {
        return Err(format!("twist range {lo}..{hi} rad must contain 0"));
    }
    Ok(())
}

/// Joint positions and per-bone twist; `ups` and `dirs` cache every bone's frame from the last
/// solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    pub joints: Vec<Vec3>,
    pub twists: Vec<f32>,
    pub ups: Vec<Vec3>,
    /// Every bone's direction from the last solve: the only record of where a zero-length
    /// bone points (its joints coincide).
    pub dirs: Vec<Vec3>,
}

impl Pose {
    pub fn tip(&self) -> Vec3 {
        *self.joints.last().expect("a pose has joints")
    }
}

/// An orthonormal bone frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub forward: Vec3,
    pub up: Vec3,
}

impl Frame {
    /// A frame with `forward` and the part of `up_hint` perpendicular to it (any perpendicular
    /// when the hint is parallel or not usable).
    pub fn new(forward: Vec3, up_hint: Vec3) -> Frame {
        let forward = forward.try_normalize().unwrap_or(Vec3::Y);
        let up = (up_hint - forward * up_hint.dot(forward))
            .try_normalize()
            .unwrap_or_else(|| forward.any_orthonormal_vector());
        Frame { forward, up }
    }

    pub fn right(&self) -> Vec3 {
        self.up.cross(self.forward)
    }

    /// World vector of frame coordinates (x right, y up, z forward).
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.right() * v.x + self.up * v.y + self.forward * v.z
    }

    /// The frame of a child bone with direction `dir` and `twist`: this frame carried along
    /// by the smallest rotation from `forward` to `dir`, then turned about `dir`.
    pub fn child(&self, dir: Vec3, twist: f32) -> Frame {
        let dot = self.forward.dot(dir);
        // Folded back onto the parent (within ~0.8° of 180°), the smallest rotation's axis is
        // rounding noise: turn about this frame's right instead, so the child's frame does not
        // depend on the last bits of its direction.
        let r = if dot < -0.9999 {
            let right = self.right();
            let axis = (right - dir * right.dot(dir))
                .try_normalize()
                .unwrap_or(self.up);
            Quat::from_axis_angle(axis, dot.clamp(-1.0, 1.0).acos())
        } else {
            Quat::from_rotation_arc(self.forward, dir)
        };
        let up = Quat::from_axis_angle(dir, twist) * (r * self.up);
        Frame::new(dir, up)
    }

    /// Orientation taking +Z to forward and +Y to up.
    pub fn rotation(&self) -> Quat {
        Quat::from_mat3(&engine_core::math::Mat3::from_cols(
            self.right(),
            self.up,
            self.forward,
        ))
    }
}

/// Rotates `v` about unit `axis` by `angle`.
fn rotate(v: Vec3, axis: Vec3, angle: f32) -> Vec3 {
    Quat::from_axis_angle(axis, angle) * v
}

/// Signed angle from `a` to `b` about `axis` (both perpendicular to it).
fn signed_angle(a: Vec3, b: Vec3, axis: Vec3) -> f32 {
    a.cross(b).dot(axis).atan2(a.dot(b))
}

/// `d` projected into the plane perpendicular to unit `axis`, at an angle from `reference`
/// (also projected) about `axis` clamped to `min..=max`. Along the axis itself the direction in
/// the plane is undefined: the allowed angle nearest the reference is taken.
fn hinge(axis: Vec3, reference: Vec3, d: Vec3, min: f32, max: f32) -> Vec3 {
    let r = (reference - axis * reference.dot(axis))
        .try_normalize()
        .unwrap_or_else(|| axis.any_orthonormal_vector());
    let angle = match (d - axis * d.dot(axis)).try_normalize() {
        Some(dp) => signed_angle(r, dp, axis),
        None => 0.0,
    };
    rotate(r, axis, angle.clamp(min, max))
}

/// The direction nearest `d` (unit) allowed by `swing` in `parent`'s frame. Hinge and cone give
/// the exact nearest direction; the ellipse scales the offending direction radially onto the
/// ellipse (keeping its azimuth), which is inside the cone and deterministic.
pub fn constrain(swing: Swing, parent: &Frame, d: Vec3) -> Vec3 {
    let f = parent.forward;
    match swing {
        Swing::Free => d,
        Swing::Hinge { axis, min, max } => hinge(parent.to_world(axis).normalize(), f, d, min, max),
        Swing::Cone { angle } => {
            let cos = d.dot(f).clamp(-1.0, 1.0);
            if cos.acos() <= angle {
                return d;
            }
            // The direction of d away from f. Near d = -f it is mostly rounding: orthogonalise
            // twice, and below 1e-4 use the frame's up (perpendicular to f by construction).
            let w = d - f * cos;
            let w = w - f * w.dot(f);
            let w = if w.length() > 1e-4 {
                w.normalize()
            } else {
                parent.up
            };
            (f * angle.cos() + w * angle.sin()).normalize()
        }
        Swing::Ellipse {
            up,
            down,
            left,
            right,
        } => {
            let (r, u) = (parent.right(), parent.up);
            let (x, y, z) = (d.dot(r), d.dot(u), d.dot(f));
            let ax = if x >= 0.0 { right.tan() } else { left.tan() };
            let ay = if y >= 0.0 { up.tan() } else { down.tan() };
            if z > EPS {
                let (px, py) = (x / z, y / z);
                let k = (px / ax).powi(2) + (py / ay).powi(2);
                if k <= 1.0 {
                    return d;
                }
                let s = 1.0 / k.sqrt();
                return (r * px * s + u * py * s + f).normalize();
            }
            // At or behind the frame's plane: the boundary point in the direction of (x, y).
            let (cx, cy) = match engine_core::math::Vec2::new(x, y).try_normalize() {
                Some(v) => (v.x, v.y),
                None => (0.0, 1.0),
            };
            let t = 1.0 / ((cx / ax).powi(2) + (cy / ay).powi(2)).sqrt();
            (r * cx * t + u * cy * t + f).normalize()
        }
    }
}

/// The same limit seen from the child: the direction nearest `d` for a *parent* bone, given
/// the child's direction `child` and the joint's frame `frame` (used by FABRIK's forward
/// pass). Hinge and cone are exact mirrors; the ellipse is relaxed to the cone of its largest
/// angle. The backward pass then enforces every limit exactly.
pub fn constrain_reverse(swing: Swing, frame: &Frame, child: Vec3, d: Vec3) -> Vec3 {
    match swing {
        Swing::Free => d,
        Swing::Hinge { axis, min, max } => {
            hinge(frame.to_world(axis).normalize(), child, d, -max, -min)
        }
        Swing::Cone { angle } => constrain(Swing::Cone { angle }, &Frame::new(child, frame.up), d),
        Swing::Ellipse {
            up,
            down,
            left,
            right,
        } => {
            let angle = up.max(down).max(left).max(right);
            constrain(Swing::Cone { angle }, &Frame::new(child, frame.up), d)
        }
    }
}
