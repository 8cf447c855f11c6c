//! FABRIK (Aristidou & Lasenby 2011) with joint constraints inside both passes, and CCD with
//! the same interface as the baseline it is measured against.

use engine_core::math::{Quat, Vec3};

use crate::chain::{constrain, constrain_reverse, Chain, Frame, Pose, EPS};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveOptions {
    /// Stop when the tip is this close to the target (metres).
    pub tolerance: f32,
    pub max_iterations: u32,
    /// Stop when an iteration improves the error by less than this (metres): the target is
    /// out of reach or the constraints block it.
    pub stall: f32,
    /// Preferred bend direction (world), used to break the straight-chain singularity.
    pub bend_hint: Option<Vec3>,
    /// Pole vector (world), for planar limbs (legs, arms): before each iteration the chain is
    /// turned about the root-target line so that its bend points toward the pole, and
    /// flattened into the plane through root, target and pole. Hinged limbs need it: a hinge
    /// cannot leave its plane, so the plane must be chosen to contain the target.
    pub pole: Option<Vec3>,
    /// Desired up of the tip bone (world): the twist that aligns it is shared among the bones
    /// from the tip back, each within its twist range.
    pub tip_up: Option<Vec3>,
    /// Unconstrained chains reach for an unreachable target in closed form (one straight
    /// line, 1 iteration). Off, the iterations run as in the paper's experiment.
    pub closed_form_unreachable: bool,
    /// From `GIVE_UP_AFTER` passes on, stop once the error's mean rate of fall over the last
    /// eight could not bring it to `tolerance` within twice the passes left (outcome Stalled
    /// or Unreachable): a solve creeping toward a target its limits keep out of reach does
    /// not run to `max_iterations`. A solve that reaches is the same as without; one that
    /// creeps and then converges late can be given up (tests/solver.rs measures how often).
    /// Off (the default), only `stall` and the patience stop a creeping solve.
    pub give_up_early: bool,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            tolerance: 1e-4,
            max_iterations: 64,
            stall: 1e-7,
            bend_hint: None,
            pole: None,
            tip_up: None,
            closed_form_unreachable: true,
            give_up_early: false,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The tip is within tolerance of the target.
    Reached,
    /// The target is farther than the chain's reach: the chain points at it, as straight as
    /// its constraints allow.
    Unreachable,
    /// Iterations stopped improving before reaching the target (constraints block it).
    Stalled,
    /// The iteration cap was hit while still improving.
    MaxIterations,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveReport {
    /// Forward + backward passes (FABRIK) or sweeps over the chain (CCD) performed.
    pub iterations: u32,
    /// Final distance from the tip to the target.
    pub error: f32,
    pub outcome: Outcome,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    #[error("the target {0} is not finite")]
    NonFiniteTarget(Vec3),
    #[error("the root {0} or the base rotation is not finite")]
    NonFiniteRoot(Vec3),
    #[error("the pose has {got} joints, the chain {expected}")]
    PoseMismatch { expected: usize, got: usize },
}

/// Checks the inputs; resets a pose that holds NaN to the rest pose.
fn prepare(
    chain: &Chain,
    pose: &mut Pose,
    root: Vec3,
    base: Quat,
    target: Vec3,
) -> Result<Quat, IkError> {
    if !target.is_finite() {
        return Err(IkError::NonFiniteTarget(target));
    }
    if !root.is_finite() || !base.is_finite() || base.length_squared() < 1e-12 {
        return Err(IkError::NonFiniteRoot(root));
    }
    if pose.joints.len() != chain.rest().len() {
        return Err(IkError::PoseMismatch {
            expected: chain.rest().len(),
            got: pose.joints.len(),
        });
    }
    let base = base.normalize();
    let sane = pose.joints.iter().all(|p| p.is_finite())
        && pose.twists.len() == chain.bones()
        && pose.twists.iter().all(|t| t.is_finite())
        && pose.ups.len() == chain.bones()
        && pose.dirs.len() == chain.bones()
        && pose.dirs.iter().all(|d| d.is_finite());
    if !sane {
        *pose = chain.rest_pose(root, base);
    }
    Ok(base)
}

/// Rebuilds the joints from `root`, directions and the rest lengths (lengths never drift).
fn rebuild(chain: &Chain, pose: &mut Pose, root: Vec3, dirs: &[Vec3]) {
    pose.joints[0] = root;
    for (i, (d, len)) in dirs.iter().zip(chain.lengths()).enumerate() {
        pose.joints[i + 1] = pose.joints[i] + *d * *len;
    }
}

/// Bends a chain that lies on one line with the target, so that the passes can leave the line.
fn break_singularity(
    chain: &Chain,
    pose: &mut Pose,
    root: Vec3,
    base: Quat,
    target: Vec3,
    hint: Option<Vec3>,
) {
    let n = chain.bones();
    // Out of reach the straight line is the answer; only a target inside the reach needs a bend.
    if n < 2 || root.distance(target) >= chain.reach() {
        return;
    }
    let Some(axis) = (target - root)
        .try_normalize()
        .or_else(|| (pose.tip() - root).try_normalize())
    else {
        return;
    };
    let off_line = |p: Vec3| {
        let v = p - root;
        (v - axis * v.dot(axis)).length()
    };
    let scale = chain.reach().max(EPS);
    if pose.joints.iter().any(|p| off_line(*p) > 1e-4 * scale) {
        return;
    }
    let side = hint
        .and_then(|h| (h - axis * h.dot(axis)).try_normalize())
        .or_else(|| {
            let u = chain.base_frame(base).up;
            (u - axis * u.dot(axis)).try_normalize()
        })
        .unwrap_or_else(|| axis.any_orthonormal_vector());
    // A gentle arc toward `side`: interior joint k moves by sin(pi k / n) * 5% of the reach.
    let mut dirs = Vec::with_capacity(n);
    let mut pts = pose.joints.clone();
    for (k, p) in pts.iter_mut().enumerate().take(n).skip(1) {
        *p += side * (std::f32::consts::PI * k as f32 / n as f32).sin() * 0.05 * scale;
    }
    for i in 0..n {
        dirs.push((pts[i + 1] - pts[i]).try_normalize().unwrap_or(axis));
    }
    rebuild(chain, pose, root, &dirs);
}

/// Turns the joints about the root-target line so that the chain's bend (its joint farthest
/// from the line) points toward `pole`.
fn aim_at_pole(pose: &mut Pose, root: Vec3, target: Vec3, pole: Vec3) {
    let Some(axis) = (target - root).try_normalize() else {
        return;
    };
    let off = |p: Vec3| {
        let v = p - root;
        v - axis * v.dot(axis)
    };
    let Some(want) = off(root + pole).try_normalize() else {
        return;
    };
    let bend = pose
        .joints
        .iter()
        .map(|p| off(*p))
        .max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()));
    let Some(have) = bend.and_then(|b| b.try_normalize()) else {
        return;
    };
    let angle = have.cross(want).dot(axis).atan2(have.dot(want));
    let q = Quat::from_axis_angle(axis, angle);
    for p in pose.joints.iter_mut() {
        *p = root + q * (*p - root);
    }
    // The bone frames turn with the joints (the forward pass reads them).
    for u in pose.ups.iter_mut().chain(pose.dirs.iter_mut()) {
        *u = q * *u;
    }
    // Flatten the limb into the pole plane (root, target, pole). A hinged limb can only reach
    // a target in its plane, and FABRIK corrects an out-of-plane residual only slowly; the
    // passes that follow restore the bone lengths.
    if let Some(n) = axis.cross(want).try_normalize() {
        for p in pose.joints.iter_mut().skip(1) {
            *p -= n * (*p - root).dot(n);
        }
    }
}

/// Shares the twist that turns the tip's up toward `tip_up` among the bones, tip first, each
/// within its range (three refinement rounds: twists of inner bones reach the tip through
/// the frames of the bones after them).
fn distribute_twist(chain: &Chain, pose: &mut Pose, base: Quat, tip_up: Vec3) {
    let n = chain.bones();
    for t in pose.twists.iter_mut() {
        *t = 0.0;
    }
    for _ in 0..3 {
        let frames = chain.frames(pose, base);
        let tip = frames[n - 1];
        let want = tip_up - tip.forward * tip_up.dot(tip.forward);
        let Some(want) = want.try_normalize() else {
            return;
        };
        let mut need = tip.up.cross(want).dot(tip.forward).atan2(tip.up.dot(want));
        for i in (0..n).rev() {
            if need.abs() < 1e-7 {
                break;
            }
            let (lo, hi) = chain.joints()[i].twist;
            let t = (pose.twists[i] + need).clamp(lo, hi);
            need -= t - pose.twists[i];
            pose.twists[i] = t;
        }
    }
}

fn finish(chain: &Chain, pose: &mut Pose, base: Quat, dirs: &[Vec3]) {
    pose.dirs.clear();
    pose.dirs.extend_from_slice(dirs);
    pose.ups = chain.frames(pose, base).into_iter().map(|f| f.up).collect();
}

/// `give_up_early` judges a solve from this many iterations on: the first passes of a solve
/// from a poor start (the rest pose) are slow and then speed up.
pub const GIVE_UP_AFTER: u32 = 16;

/// Convergence bookkeeping: the best error so far and how many iterations failed to beat it.
struct Progress {
    best: f32,
    flat: u32,
    /// Iterations without improvement tolerated before stopping: constrained solves are not
    /// monotonic (a pass may undo part of the previous one), unconstrained ones are.
    patience: u32,
    /// The last eight errors (for `give_up_early`), oldest at `seen % 8`.
    recent: [f32; 8],
    seen: u32,
}

impl Progress {
    fn new(error: f32, constrained: bool) -> Progress {
        Progress {
            best: error,
            flat: 0,
            patience: if constrained { 4 } else { 1 },
            recent: [error; 8],
            seen: 0,
        }
    }

    fn stop(
        &mut self,
        error: f32,
        opts: &SolveOptions,
        dist: f32,
        chain: &Chain,
    ) -> Option<Outcome> {
        if error <= opts.tolerance {
            return Some(Outcome::Reached);
        }
        let outcome = if dist > chain.reach() {
            Outcome::Unreachable
        } else {
            Outcome::Stalled
        };
        let slot = (self.seen % 8) as usize;
        let before = std::mem::replace(&mut self.recent[slot], error);
        self.seen += 1;
        if opts.give_up_early && self.seen >= GIVE_UP_AFTER && error > 0.0 {
            // The error eight iterations ago against now: the mean rate per iteration.
            let rate = (error / before).powf(0.125);
            let left = opts.max_iterations.saturating_sub(self.seen) as f32;
            // (Not falling at all is the patience's to judge: constrained solves may rise
            // for a pass before they fall.)
            if rate < 1.0 && (opts.tolerance / error).ln() / rate.ln() > 2.0 * left {
                return Some(outcome);
            }
        }
        if self.best - error >= opts.stall {
            self.best = error;
            self.flat = 0;
            return None;
        }
        self.flat += 1;
        (self.flat >= self.patience).then_some(outcome)
    }
}

/// Solves `pose` (the initial guess, updated in place) for the chain rooted at `root` with
/// base rotation `base` reaching for `target`.
pub fn fabrik(
    chain: &Chain,
    pose: &mut Pose,
    root: Vec3,
    base: Quat,
    target: Vec3,
    opts: &SolveOptions,
) -> Result<SolveReport, IkError> {
    let base = prepare(chain, pose, root, base, target)?;
    let n = chain.bones();
    let lengths = chain.lengths();
    let dist = root.distance(target);
    let mut dirs: Vec<Vec3> = (0..n).map(|i| chain.direction(pose, i, base)).collect();

    if dist >= chain.reach() && !chain.is_constrained() && opts.closed_form_unreachable {
        let d = (target - root).try_normalize().unwrap_or(dirs[0]);
        dirs.iter_mut().for_each(|x| *x = d);
        rebuild(chain, pose, root, &dirs);
        if let Some(up) = opts.tip_up {
            distribute_twist(chain, pose, base, up);
        }
        finish(chain, pose, base, &dirs);
        let error = pose.tip().distance(target);
        let outcome = if error <= opts.tolerance {
            Outcome::Reached
        } else {
            Outcome::Unreachable
        };
        return Ok(SolveReport {
            iterations: 1,
            error,
            outcome,
        });
    }

    // Put the pose at the root with exact lengths before starting.
    rebuild(chain, pose, root, &dirs);
    let mut error = pose.tip().distance(target);
    if error <= opts.tolerance {
        finish(chain, pose, base, &dirs);
        return Ok(SolveReport {
            iterations: 0,
            error,
            outcome: Outcome::Reached,
        });
    }
    // The best pose so far (the start included): constrained passes are not monotonic, and a
    // solve must never end farther from the target than it started.
    // A start outside the limits is no candidate (the solve must end inside them).
    let start_ok = !chain.is_constrained() || chain.violation(pose, base) <= 1e-4;
    let mut best = Snapshot::of(pose, &dirs, if start_ok { error } else { f32::INFINITY });
    break_singularity(chain, pose, root, base, target, opts.bend_hint);
    for (i, d) in dirs.iter_mut().enumerate() {
        *d = chain.direction(pose, i, base);
    }
    let constrained = chain.is_constrained() || opts.tip_up.is_some();
    let mut progress = Progress::new(error, constrained || opts.pole.is_some());
    let mut iterations = 0;
    let mut outcome = Outcome::MaxIterations;
    while iterations < opts.max_iterations {
        iterations += 1;
        if let Some(pole) = opts.pole {
            aim_at_pole(pose, root, target, pole);
            for (i, d) in dirs.iter_mut().enumerate() {
                *d = chain.direction(pose, i, base);
            }
        }
        // Forward: from the target back to the root.
        let p = &mut pose.joints;
        p[n] = target;
        for i in (0..n).rev() {
            let mut back = (p[i] - p[i + 1]).try_normalize().unwrap_or(-dirs[i]);
            if constrained && i + 1 < n {
                let child = dirs[i + 1];
                let frame = Frame::new(dirs[i], pose.ups[i]);
                back = -constrain_reverse(chain.joints()[i + 1].swing, &frame, child, -back);
            }
            p[i] = p[i + 1] + back * lengths[i];
            dirs[i] = -back;
        }
        if let Some(up) = opts.tip_up {
            distribute_twist(chain, pose, base, up);
        }
        // Backward: from the root out, each bone limited in its parent's frame.
        let p = &mut pose.joints;
        p[0] = root;
        if constrained {
            let mut parent = chain.base_frame(base);
            for i in 0..n {
                let d = (p[i + 1] - p[i]).try_normalize().unwrap_or(dirs[i]);
                let d = constrain(chain.joints()[i].swing, &parent, d);
                p[i + 1] = p[i] + d * lengths[i];
                dirs[i] = d;
                parent = chain.next_frame(&parent, i, d, pose.twists[i], base);
                pose.ups[i] = parent.up;
            }
        } else {
            // No limits: frames are not needed until the end.
            for i in 0..n {
                let d = (p[i + 1] - p[i]).try_normalize().unwrap_or(dirs[i]);
                p[i + 1] = p[i] + d * lengths[i];
                dirs[i] = d;
            }
        }
        error = pose.joints[n].distance(target);
        if error < best.error {
            best.update(pose, &dirs, error);
        }
        if let Some(o) = progress.stop(error, opts, dist, chain) {
            outcome = o;
            break;
        }
    }
    if best.error < error {
        best.restore(pose, &mut dirs);
        error = best.error;
    }
    finish(chain, pose, base, &dirs);
    Ok(SolveReport {
        iterations,
        error,
        outcome,
    })
}

/// A copy of a pose's state and its error.
struct Snapshot {
    joints: Vec<Vec3>,
    twists: Vec<f32>,
    ups: Vec<Vec3>,
    dirs: Vec<Vec3>,
    error: f32,
}

impl Snapshot {
    fn of(pose: &Pose, dirs: &[Vec3], error: f32) -> Snapshot {
        Snapshot {
            joints: pose.joints.clone(),
            twists: pose.twists.clone(),
            ups: pose.ups.clone(),
            dirs: dirs.to_vec(),
            error,
        }
    }

    fn update(&mut self, pose: &Pose, dirs: &[Vec3], error: f32) {
        self.joints.clone_from(&pose.joints);
        self.twists.clone_from(&pose.twists);
        self.ups.clone_from(&pose.ups);
        self.dirs.clone_from_slice(dirs);
        self.error = error;
    }

    fn restore(&self, pose: &mut Pose, dirs: &mut [Vec3]) {
        pose.joints.clone_from(&self.joints);
        pose.twists.clone_from(&self.twists);
        pose.ups.clone_from(&self.ups);
        dirs.copy_from_slice(&self.dirs);
    }
}

/// Cyclic coordinate descent: each sweep turns every bone, tip first, so that the tip points
/// at the target, then limits it in its parent's frame. The baseline for FABRIK.
pub fn ccd(
    chain: &Chain,
    pose: &mut Pose,
    root: Vec3,
    base: Quat,
    target: Vec3,
    opts: &SolveOptions,
) -> Result<SolveReport, IkError> {
    let base = prepare(chain, pose, root, base, target)?;
    let n = chain.bones();
    let dist = root.distance(target);
    let mut dirs: Vec<Vec3> = (0..n).map(|i| chain.direction(pose, i, base)).collect();
    rebuild(chain, pose, root, &dirs);
    let mut error = pose.tip().distance(target);
    if error <= opts.tolerance {
        finish(chain, pose, base, &dirs);
        return Ok(SolveReport {
            iterations: 0,
            error,
            outcome: Outcome::Reached,
        });
    }
    let constrained = chain.is_constrained();
    let mut progress = Progress::new(error, constrained);
    let mut iterations = 0;
    let mut outcome = Outcome::MaxIterations;
    while iterations < opts.max_iterations {
        iterations += 1;
        for i in (0..n).rev() {
            let pivot = pose.joints[i];
            let (Some(to_tip), Some(to_target)) = (
                (pose.joints[n] - pivot).try_normalize(),
                (target - pivot).try_normalize(),
            ) else {
                continue;
            };
            // From the cross product's length and the dot product: exact for the tiny angles
            // of the last sweeps (glam's `from_rotation_arc` rounds angles below ~7e-4 rad to
            // none, which stalls CCD a centimetre from a target eight metres away).
            let axis = to_tip.cross(to_target);
            let Some(unit) = axis.try_normalize() else {
                continue;
            };
            let mut q = Quat::from_axis_angle(unit, axis.length().atan2(to_tip.dot(to_target)));
            if constrained {
                let parent = if i == 0 {
                    chain.base_frame(base)
                } else {
                    let mut f = chain.base_frame(base);
                    for (k, d) in dirs.iter().enumerate().take(i) {
                        f = chain.next_frame(&f, k, *d, pose.twists[k], base);
                    }
                    f
                };
                let d = q * dirs[i];
                let c = constrain(chain.joints()[i].swing, &parent, d);
                q = Quat::from_rotation_arc(d, c) * q;
            }
            for d in dirs.iter_mut().skip(i) {
                *d = (q * *d).normalize();
            }
            rebuild(chain, pose, root, &dirs);
        }
        error = pose.tip().distance(target);
        if let Some(o) = progress.stop(error, opts, dist, chain) {
            outcome = o;
            break;
        }
    }
    finish(chain, pose, base, &dirs);
    Ok(SolveReport {
        iterations,
        error,
        outcome,
    })
}
