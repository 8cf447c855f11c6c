//! Procedural legged locomotion: legs step when their foot falls too far behind its rest
//! position, in an order the gait matrix allows, along artist curves, onto the closest
//! surface; the body takes its up from the feet and bobs with them.
//!
//! Each frame ([`Locomotion::update`]):
//! 1. the body follows the input position; its up is the feet's polygon normal (Newell's
//!    normal of the grounded feet around the body) plus the mean surface normal under the
//!    feet, unless that disagrees with gravity's up; its height above the input point is the
//!    rig's body height, plus the feet's mean height where they stand higher, plus a bob from
//!    lifted legs;
//! 2. legs in `Done` become `Ready`; a `Ready` leg whose foot is farther than the trigger
//!    distance from its rest position (or nearer its reach than 95%, or within 10° of a joint
//!    limit, or missed by the last solve) asks to step; askers are
//!    served most urgent first (farthest past the trigger), each if the gait matrix allows;
//!    a leg that has waited longer than a step goes first and the legs it waits for may not
//!    start before it (so no leg starves);
//! 3. a step goes from where the foot is to the closest surface point to the rest position
//!    pushed ahead by the velocity, with height and advance from the current movement
//!    state's curves; every `recheck_every` frames a moving leg's end is found again;
//! 4. in the air, every foot goes to its tuck pose; on landing each foot steps to the surface;
//! 5. each leg is solved with FABRIK from its hip to its foot (in the plane of hip, foot and
//!    body up); a planted foot the solve could not reach is lifted at once if the gait allows
//!    (it has left the leg's workspace; lifting it is better than letting it slide).
//!
//! Nothing of the robot enters the geometry (docs/ik.md, "Clearance and reach"): the body's
//! spheres are pushed out, footholds that need reaching round an edge are refused, knees bend
//! out of a surface, swings lift off edges they cut, and where a pose would still break a
//! clearance or reach limit the body lags — down to not moving, where last frame's state holds.

use engine_core::math::{Mat3, Quat, Vec3};

use crate::chain::Pose;
use crate::curve::Curve;
use crate::gait::GaitMatrix;
use crate::rig::Rig;
use crate::solve::{fabrik, SolveOptions, SolveReport};

/// A solve that misses a planted foot by more than this (metres) has left the workspace.
pub const MISS: f32 = 5e-6;

/// A planted leg this close (radians) to one of its joint limits asks to step.
pub const NEAR_LIMIT: f32 = 0.17;

/// A planted foot farther than this fraction of its leg's reach from the hip asks to step.
pub const ASK_REACH: f32 = 0.95;

/// A planted foot is never farther than this fraction of its leg's reach from the hip: where
/// the body's new pose would stretch it more, the leg lifts or the body lags.
pub const PLANTED_REACH: f32 = 0.97;

/// A swinging foot stays within this fraction of its leg's reach.
pub const SWING_REACH: f32 = 0.98;

/// A foothold nearer the hip than this fraction of the leg's reach would fold the leg past its
/// knees' limits: steps do not end there.
pub const NEAR_HIP: f32 = 0.45;

/// How far (metres) a foot's tip may be inside a surface it touches (rounding).
pub const TIP_TOLERANCE: f32 = 1e-4;

/// Gap (metres) the controller keeps between the body's spheres and the geometry.
pub const BODY_CLEARANCE: f32 = 0.01;

/// A planted leg whose hips and knees come this close (metres, beyond their balls) to the
/// geometry asks to step; at 0 it lifts or the body lags.
pub const LEG_MARGIN: f32 = 0.01;

/// The most a swinging foot is kept off the geometry mid-step (metres; less near the ends of
/// the step, where its height curve is lower).
pub const SWING_CLEARANCE: f32 = 0.02;

/// Distance of `p` from the surface, negative inside the solid (the side the closest point's
/// normal faces away from), with the direction that leads out: None if nothing is within
/// `max_distance`.
fn signed(surface: &dyn SurfaceQuery, p: Vec3, max_distance: f32) -> Option<(f32, Vec3)> {
    let h = surface.closest(p, max_distance)?;
    let d = p - h.point;
    let outside = d.dot(h.normal) >= 0.0;
    let len = d.length();
    let out = if outside {
        d.try_normalize().unwrap_or(h.normal)
    } else {
        h.normal
    };
    Some((if outside { len } else { -len }, out))
}

/// How much deeper (metres) than in the state last kept a swinging leg may be measured (the
/// jitter of a re-solve from the same pose) before it counts as going deeper.
pub const DEEPER: f32 = 1e-4;

/// The clearance counted for a bone that crosses a surface between its samples (metres).
pub const CROSSING_DEPTH: f32 = 0.005;

/// Whether a bone from `a` to `b` crosses a surface (the last bone, ending at the foot, up to
/// [`TIP_TOLERANCE`] short of the tip: a foot touches what it stands on).
fn bone_crosses(surface: &dyn SurfaceQuery, a: Vec3, b: Vec3, last: bool) -> bool {
    let b = if last {
        let d = b - a;
        let len = d.length();
        if len <= TIP_TOLERANCE * 2.0 {
            return false;
        }
        a + d * ((len - TIP_TOLERANCE * 2.0) / len)
    } else {
        b
    };
    surface.crosses(a, b) == Some(true)
}

/// Below this cosine between the surfaces under a step's start and end (about 18°), a step
/// whose end lies behind the start's surface and whose start lies below the end's (a convex
/// edge between them) goes round the edge.
pub const EDGE_COS: f32 = 0.95;

/// Where a step from `start` to `end` is at `s` (0 to 1 along the way): the straight line,
/// or, round a convex edge between them, a quadratic Bézier that stays out of the solid.
///
/// With `u` the height over the start's plane and `v` over the end's (near the edge the solid
/// is where both are negative), `a` the start's depth below the end's plane and `b` the end's
/// behind the start's, a Bézier whose control point is at height `h` over both planes has
/// `u(s) = 2s(1−s)h − s²b` and `v(s) = 2s(1−s)h − (1−s)²a`. Where it passes the edge (equally
/// high over both faces, at `s* = √a / (√a + √b)`) it is `(2√(ab)·h − ab) / (√a + √b)²` high:
/// with `h > √(ab)/2` that is positive and the path is above one face or the other for every
/// `s` in (0, 1). `h = √(ab)/2 + 2·margin` passes the edge `4√(ab)·margin / (√a + √b)²` above
/// both faces: `margin` when `a = b`, less toward a start or end at the edge itself (which
/// needs no lift). Faces that turn by less than about 18° (`EDGE_COS`) or more than about
/// 154° (a thin plate's rim) keep the straight line: the push-out and the lag handle those.
pub fn swing_path(surface: &dyn SurfaceQuery, start: Vec3, end: Vec3, s: f32, margin: f32) -> Vec3 {
    let line = start.lerp(end, s);
    let (Some(hs), Some(he)) = (surface.closest(start, 0.02), surface.closest(end, 0.02)) else {
        return line;
    };
    let (ns, ne) = (hs.normal, he.normal);
    let c = ns.dot(ne);
    let a = ne.dot(end - start);
    let b = ns.dot(start - end);
    if !(c < EDGE_COS && c > -0.9 && a > 0.0 && b > 0.0) {
        return line;
    }
    let h = (a * b).sqrt() * 0.5 + 2.0 * margin;
    let det = 1.0 - c * c;
    let x = ((h + b * 0.5) - c * (h + a * 0.5)) / det;
    let y = ((h + a * 0.5) - c * (h + b * 0.5)) / det;
    let control = (start + end) * 0.5 + ns * x + ne * y;
    let r = 1.0 - s;
    start * (r * r) + control * (2.0 * r * s) + end * (s * s)
}

/// A point on a surface and the surface's normal there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceHit {
    pub point: Vec3,
    pub normal: Vec3,
}

/// What the legs stand on. engine-physics implements it over its BVH; tests use shapes.
pub trait SurfaceQuery {
    /// The closest surface point to `p` within `max_distance`, if any.
    fn closest(&self, p: Vec3, max_distance: f32) -> Option<SurfaceHit>;

    /// Whether the segment from `a` to `b` crosses a surface, where the query can tell
    /// exactly (a ray over a BVH); None where it cannot (the default), and the locomotion
    /// relies on sampled closest points alone. A bone that clips a convex edge between two
    /// samples is found this way.
    fn crosses(&self, _a: Vec3, _b: Vec3) -> Option<bool> {
        None
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MoveState {
    Walk,
    Run,
    Jump,
}

/// How one movement state steps.
#[derive(Debug, Clone, PartialEq)]
pub struct StepStyle {
    /// Lift over the step's normalised time (times `lift`).
    pub height: Curve,
    /// Fraction of the way from start to end over the step's normalised time.
    pub advance: Curve,
    /// Seconds a step takes.
    pub duration: f32,
    /// Metres at the curve's 1.0.
    pub lift: f32,
    /// A grounded foot this far from its rest position (metres) wants to step.
    pub trigger: f32,
    /// Seconds of velocity the step's end is pushed ahead by.
    pub lead: f32,
}

impl StepStyle {
    pub fn walk() -> StepStyle {
        StepStyle {
            height: Curve::default_height(),
            advance: Curve::default_advance(),
            duration: 0.18,
            lift: 0.05,
            trigger: 0.06,
            lead: 0.12,
        }
    }
    pub fn run() -> StepStyle {
        StepStyle {
            duration: 0.12,
            lift: 0.04,
            trigger: 0.08,
            lead: 0.1,
            ..StepStyle::walk()
        }
    }
    pub fn jump() -> StepStyle {
        StepStyle {
            duration: 0.1,
            lift: 0.02,
            trigger: 0.04,
            lead: 0.0,
            ..StepStyle::walk()
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LegPhase {
    Ready,
    Moving {
        start: Vec3,
        end: Vec3,
        t: f32,
    },
    Done,
    /// In the air: the foot follows its tuck pose.
    Tucked,
}

impl LegPhase {
    pub fn grounded(&self) -> bool {
        matches!(self, LegPhase::Ready | LegPhase::Done)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    pub phase: LegPhase,
    /// Where the foot is meant to be (world): the IK target.
    pub foot: Vec3,
    pub pose: Pose,
    pub report: SolveReport,
    /// Time since this leg asked to step (None while it does not want to).
    pub waiting: Option<f32>,
    pub steps: u32,
}

/// What drives the body this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Input {
    /// Where the body's ground point follows (the player sphere's contact point, or its
    /// centre minus radius along up).
    pub position: Vec3,
    /// Facing direction (projected onto the body's plane).
    pub forward: Vec3,
    /// Gravity's up at the body.
    pub up: Vec3,
    pub state: MoveState,
    pub airborne: bool,
}

/// What happened in one update (for tests and tools).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameReport {
    /// Legs that started a step this frame, with the grounded flags they saw.
    pub started: Vec<(usize, Vec<bool>)>,
    /// Of those, the legs lifted because their planted foot left the leg's workspace.
    pub forced: Vec<usize>,
    /// How far the body stayed behind its new pose this frame (0: none, 1: it did not move).
    pub body_lag: f32,
    /// Angle (radians) between the body's up and the mean surface normal of its footholds
    /// (planted feet and the landing points of swinging ones); None in the air.
    pub tilt_error: Option<f32>,
}

pub struct Locomotion {
    pub rig: Rig,
    pub gait: GaitMatrix,
    pub walk: StepStyle,
    pub run: StepStyle,
    pub jump: StepStyle,
    pub legs: Vec<Leg>,
    pub body_position: Vec3,
    pub body_rotation: Quat,
    /// Re-check moving legs' step ends every this many frames (0: never).
    pub recheck_every: u32,
    /// Body rise per metre of mean foot lift.
    pub bob: f32,
    /// How far a step looks for a surface (metres).
    pub search: f32,
    frame: u64,
    /// Per leg, its clearance as the last leg solve left it (`leg_clearance`).
    clearance: Vec<f32>,
    /// Per leg, its clearance in the state the last update kept: a swing may start from a
    /// pose that touches an edge (a foot that landed round one) and leave it, never go deeper.
    kept_clearance: Vec<f32>,
    last_input: Option<Vec3>,
    was_airborne: bool,
    ik: SolveOptions,
}

fn basis(up: Vec3, forward: Vec3) -> Quat {
    let up = up.try_normalize().unwrap_or(Vec3::Y);
    let f = (forward - up * forward.dot(up))
        .try_normalize()
        .unwrap_or_else(|| up.any_orthonormal_vector());
    let left = up.cross(f);
    Quat::from_mat3(&Mat3::from_cols(left, up, f))
}

impl Locomotion {
    /// A rig standing at `position` (its ground point) with `up` and `forward`, feet on the
    /// closest surface to their rest positions.
    pub fn new(
        rig: Rig,
        gait: GaitMatrix,
        position: Vec3,
        up: Vec3,
        forward: Vec3,
        surface: &dyn SurfaceQuery,
    ) -> Locomotion {
        let rotation = basis(up, forward);
        let up = rotation * Vec3::Y;
        let body_position = position + up * rig.body_height;
        let ik = SolveOptions {
            tolerance: 2e-6,
            max_iterations: 128,
            stall: 1e-9,
            bend_hint: Some(up),
            pole: Some(up),
            // A foot its leg cannot reach (a foothold checked, a swing the body outran) is
            // known within a few passes; most of the passes of a stuck frame were such solves
            // running to the cap (docs/ik.md).
            give_up_early: true,
            ..Default::default()
        };
        let mut legs = Vec::new();
        for leg in &rig.legs {
            let rest = body_position + rotation * leg.rest_foot;
            let hit = surface.closest(rest, 1.0);
            let foot = hit.map_or(rest, |h| h.point);
            let root = body_position + rotation * leg.hip();
            let mut pose = leg.chain.rest_pose(root, rotation);
            let report =
                fabrik(&leg.chain, &mut pose, root, rotation, foot, &ik).expect("finite inputs");
            legs.push(Leg {
                phase: LegPhase::Ready,
                foot,
                pose,
                report,
                waiting: None,
                steps: 0,
            });
        }
        let rig_legs = legs.len();
        Locomotion {
            rig,
            gait,
            walk: StepStyle::walk(),
            run: StepStyle::run(),
            jump: StepStyle::jump(),
            legs,
            body_position,
            body_rotation: rotation,
            recheck_every: 4,
            bob: 0.3,
            search: 0.5,
            frame: 0,
            clearance: vec![f32::INFINITY; rig_legs],
            kept_clearance: vec![f32::INFINITY; rig_legs],
            last_input: Some(position),
            was_airborne: false,
            ik,
        }
    }

    pub fn body_up(&self) -> Vec3 {
        self.body_rotation * Vec3::Y
    }

    fn style(&self, s: MoveState) -> &StepStyle {
        match s {
            MoveState::Walk => &self.walk,
            MoveState::Run => &self.run,
            MoveState::Jump => &self.jump,
        }
    }

    /// World position of a leg's hip.
    pub fn hip(&self, i: usize) -> Vec3 {
        self.body_position + self.body_rotation * self.rig.legs[i].hip()
    }

    /// World rest position of a leg's foot.
    pub fn rest_foot(&self, i: usize) -> Vec3 {
        self.body_position + self.body_rotation * self.rig.legs[i].rest_foot
    }

    /// Where a step of leg `i` should end. Probes around the rest position pushed ahead by
    /// `ahead` (from a little above, at, and a little below it; then the same around the rest
    /// position; then halfway from the hip) find footholds on the closest surfaces; among those
    /// within 90% of the leg's reach and facing the body's up within 60°, the best is the one
    /// that faces up most squarely and lies nearest the wanted point (a foot on a step's
    /// nosing or a wall the body is not turning onto is a poor foothold). Failing that, the
    /// reachable foothold nearest the wanted point whatever it faces; then the first hit; then
    /// the rest position.
    fn step_end(&self, i: usize, ahead: Vec3, surface: &dyn SurfaceQuery) -> Vec3 {
        let rest = self.rest_foot(i);
        let hip = self.hip(i);
        let up = self.body_up();
        let full = self.rig.legs[i].chain.reach();
        let reach = 0.9 * full;
        let near_hip = NEAR_HIP * full;
        let want = rest + ahead;
        let (above, below) = (up * 0.1, up * 0.05);
        // Last, under the hip along the body's down: when the rest position lies behind a
        // convex edge the body is rounding, the face the body is turning onto.
        let probes = [
            want + above,
            want,
            want - below,
            rest + above,
            rest,
            rest - below,
            hip.lerp(rest, 0.5),
            hip.lerp(rest, 0.25),
            hip - up * (0.55 * full),
            hip - up * (0.7 * full),
        ];
        // Every probe's hit is found first (closest points only); the checks that cost (a path
        // test and a solve) then run in order of preference, and the first hit that passes
        // them is the answer — the same hit as checking all and taking the best (ties go to
        // the earlier probe), at one check where the preferred hit is usable (flat ground).
        let hits: Vec<SurfaceHit> = probes
            .iter()
            .filter_map(|&probe| surface.closest(probe, self.search))
            .collect();
        let Some(first) = hits.first() else {
            return rest;
        };
        // Probes often land on the same surface point (the three around a point on flat
        // ground): each point's checks run once.
        let mut seen: Vec<(Vec3, bool)> = Vec::with_capacity(hits.len());
        let mut usable = |p: Vec3| -> bool {
            if let Some(&(_, ok)) = seen.iter().find(|(q, _)| *q == p) {
                return ok;
            }
            let d = p.distance(hip);
            let ok = d <= reach
                && d >= near_hip
                && self.path_clear(hip, p, surface)
                && self.reachable(i, p);
            seen.push((p, ok));
            ok
        };
        let near = |h: &SurfaceHit| -h.point.distance(want);
        // Among the footholds facing the body's up within 60°: the most square and nearest.
        let mut order: Vec<(f32, usize)> = hits
            .iter()
            .enumerate()
            .filter(|(_, h)| h.normal.dot(up) >= 0.5)
            .map(|(k, h)| (h.normal.dot(up) + 2.0 * near(h), k))
            .collect();
        order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        if let Some(&(_, k)) = order.iter().find(|&&(_, k)| usable(hits[k].point)) {
            return hits[k].point;
        }
        // Failing that, the nearest reachable whatever it faces.
        let mut order: Vec<(f32, usize)> =
            hits.iter().enumerate().map(|(k, h)| (near(h), k)).collect();
        order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        if let Some(&(_, k)) = order.iter().find(|&&(_, k)| usable(hits[k].point)) {
            return hits[k].point;
        }
        first.point
    }

    /// Whether leg `i`'s joint limits let its foot reach `p` from the body's pose now (a solve
    /// from the rest pose).
    fn reachable(&self, i: usize, p: Vec3) -> bool {
        let chain = &self.rig.legs[i].chain;
        let root = self.hip(i);
        let mut pose = chain.rest_pose(root, self.body_rotation);
        let opts = SolveOptions {
            bend_hint: Some(self.body_up()),
            pole: Some(self.body_up()),
            ..self.ik
        };
        fabrik(chain, &mut pose, root, self.body_rotation, p, &opts).is_ok_and(|r| r.error <= MISS)
    }

    /// Whether the straight line from `a` to `b` stays out of the solid (seven points between
    /// them, the ends excluded): a foothold the leg would have to reach round a corner to is
    /// refused.
    fn path_clear(&self, a: Vec3, b: Vec3, surface: &dyn SurfaceQuery) -> bool {
        (1..8).all(|k| {
            let p = a.lerp(b, k as f32 / 8.0);
            signed(surface, p, 0.05).is_none_or(|(d, _)| d >= 0.0)
        })
    }

    /// The least clearance (metres) of leg `i`'s hips and knees (beyond their balls) and of
    /// its bones (their centre lines, at quarter points) from the geometry; infinite with
    /// nothing near.
    pub fn leg_clearance(&self, i: usize, surface: &dyn SurfaceQuery) -> f32 {
        let r = self.rig.joint_radius;
        let j = &self.legs[i].pose.joints;
        let mut least = f32::INFINITY;
        for p in &j[..j.len().saturating_sub(1)] {
            if let Some((d, _)) = signed(surface, *p, r + 0.05) {
                least = least.min(d - r);
            }
        }
        for (b, w) in j.windows(2).enumerate() {
            for k in 1..4 {
                if let Some((d, _)) = signed(surface, w[0].lerp(w[1], k as f32 / 4.0), 0.05) {
                    least = least.min(d);
                }
            }
            if bone_crosses(surface, w[0], w[1], b + 2 == j.len()) {
                least = least.min(-CROSSING_DEPTH);
            }
        }
        least
    }

    /// The least clearance (metres) of the body's spheres from the geometry.
    pub fn body_clearance(&self, surface: &dyn SurfaceQuery) -> f32 {
        self.rig
            .body
            .iter()
            .filter_map(|(c, r)| {
                let p = self.body_position + self.body_rotation * *c;
                signed(surface, p, r + BODY_CLEARANCE + 0.05).map(|(d, _)| d - r)
            })
            .fold(f32::INFINITY, f32::min)
    }

    /// Moves the body out of the geometry: the sphere deepest inside its clearance is pushed
    /// out along the way out, up to four times (a corner needs one push per face).
    fn push_body_out(&mut self, surface: &dyn SurfaceQuery) {
        for _ in 0..4 {
            let mut worst: Option<(f32, Vec3)> = None;
            for (c, r) in &self.rig.body {
                let p = self.body_position + self.body_rotation * *c;
                let need = r + BODY_CLEARANCE;
                if let Some((d, out)) = signed(surface, p, need + self.search) {
                    if d < need && worst.is_none_or(|(w, _)| need - d > w) {
                        worst = Some((need - d, out));
                    }
                }
            }
            match worst {
                Some((depth, out)) => self.body_position += out * depth,
                None => break,
            }
        }
    }

    /// `p` moved out of the geometry to a joint's radius and 1 cm from every surface (a few
    /// pushes along the way out of the nearest one).
    fn out_of_geometry(&self, mut p: Vec3, surface: &dyn SurfaceQuery) -> Vec3 {
        let need = self.rig.joint_radius + 0.01;
        for _ in 0..4 {
            match signed(surface, p, need + self.search) {
                Some((d, out)) if d < need => p += out * (need - d),
                _ => break,
            }
        }
        p
    }

    /// Normal of the polygon of grounded feet, ordered around the body (Newell's method);
    /// None with fewer than three grounded feet or a degenerate polygon.
    fn feet_normal(&self) -> Option<Vec3> {
        let mut order: Vec<(f32, Vec3)> = self
            .legs
            .iter()
            .zip(&self.rig.legs)
            .filter(|(l, _)| l.phase.grounded())
            .map(|(l, r)| (r.rest_foot.x.atan2(r.rest_foot.z), l.foot))
            .collect();
        if order.len() < 3 {
            return None;
        }
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut n = Vec3::ZERO;
        for k in 0..order.len() {
            let (a, b) = (order[k].1, order[(k + 1) % order.len()].1);
            n += Vec3::new(
                (a.y - b.y) * (a.z + b.z),
                (a.z - b.z) * (a.x + b.x),
                (a.x - b.x) * (a.y + b.y),
            );
        }
        let n = n.try_normalize()?;
        // Newell's sign follows the winding; take the side of the body's up.
        Some(if n.dot(self.body_up()) < 0.0 { -n } else { n })
    }

    /// Solves every leg; lifts planted feet that left their leg's workspace where the gait
    /// allows. True when a planted foot is still out of reach.
    fn solve_legs(
        &mut self,
        airborne: bool,
        velocity: Vec3,
        style: &StepStyle,
        surface: &dyn SurfaceQuery,
        report: &mut FrameReport,
    ) -> bool {
        let up = self.body_up();
        for i in 0..self.legs.len() {
            let root = self.hip(i);
            let rig = &self.rig.legs[i];
            let leg = &mut self.legs[i];
            if matches!(leg.phase, LegPhase::Moving { .. }) {
                // A swinging foot stays within the leg's reach.
                leg.foot =
                    root + (leg.foot - root).clamp_length_max(SWING_REACH * rig.chain.reach());
            }
            let opts = SolveOptions {
                bend_hint: Some(up),
                pole: Some(up),
                ..self.ik
            };
            if let Ok(r) = fabrik(
                &rig.chain,
                &mut leg.pose,
                root,
                self.body_rotation,
                leg.foot,
                &opts,
            ) {
                leg.report = r;
            }
            // A warm start can settle in a poor configuration: try once from the rest pose.
            if leg.report.error > MISS {
                let mut fresh = rig.chain.rest_pose(root, self.body_rotation);
                if let Ok(r) = fabrik(
                    &rig.chain,
                    &mut fresh,
                    root,
                    self.body_rotation,
                    leg.foot,
                    &opts,
                ) {
                    if r.error < leg.report.error {
                        leg.pose = fresh;
                        leg.report = r;
                    }
                }
            }
        }
        // A leg whose knee or bone is in the geometry (bent round a convex edge) tries again
        // with its bend turned out of the surface there. Each leg's clearance is measured once
        // here, for the checks that follow in this pass.
        for i in 0..self.legs.len() {
            let c = self.leg_clearance(i, surface);
            self.clearance[i] = if c < 0.0 {
                self.bend_out(i, up, c, surface)
            } else {
                c
            };
        }
        if airborne {
            return false;
        }
        let mut blocked = self.body_clearance(surface) < 0.0;
        for i in 0..self.legs.len() {
            if !(self.legs[i].phase.grounded() && self.planted_leg_fails(i)) {
                continue;
            }
            let grounded: Vec<bool> = self.legs.iter().map(|l| l.phase.grounded()).collect();
            // A starving leg that waits for this one keeps it down (the body lags instead).
            let reserved = self.legs.iter().enumerate().any(|(j, l)| {
                l.waiting.unwrap_or(0.0) > style.duration && self.gait.waits_for(j, i)
            });
            if !reserved && self.gait.may_lift(i, &grounded) {
                let end = self.step_end(i, velocity * style.lead, surface);
                let leg = &mut self.legs[i];
                leg.phase = LegPhase::Moving {
                    start: leg.foot,
                    end,
                    t: 0.0,
                };
                leg.waiting = None;
                report.started.push((i, grounded));
                report.forced.push(i);
            } else {
                blocked = true;
            }
        }
        blocked
    }

    /// Re-solves leg `i` (whose clearance is `clearance`) from its rest pose with the pole
    /// turned toward the way out of the geometry at its deepest hip, knee or bone point (half
    /// and fully), keeping the pose with the most clearance among those that reach the foot as
    /// well as the current one; returns that clearance.
    fn bend_out(&mut self, i: usize, up: Vec3, clearance: f32, surface: &dyn SurfaceQuery) -> f32 {
        let r = self.rig.joint_radius;
        let j = self.legs[i].pose.joints.clone();
        let mut deepest: Option<(f32, Vec3)> = None;
        let mut consider = |p: Vec3, radius: f32| {
            if let Some((d, out)) = signed(surface, p, radius + 0.05) {
                if deepest.is_none_or(|(w, _)| d - radius < w) {
                    deepest = Some((d - radius, out));
                }
            }
        };
        for p in &j[..j.len().saturating_sub(1)] {
            consider(*p, r);
        }
        for w in j.windows(2) {
            for k in 1..4 {
                consider(w[0].lerp(w[1], k as f32 / 4.0), 0.0);
            }
        }
        // A bone that crosses a surface between its samples: out is away from the surface
        // nearest its middle.
        for (b, w) in j.windows(2).enumerate() {
            if deepest.is_none() && bone_crosses(surface, w[0], w[1], b + 2 == j.len()) {
                let mid = (w[0] + w[1]) * 0.5;
                if let Some(h) = surface.closest(mid, w[0].distance(w[1])) {
                    let out = (mid - h.point).try_normalize().unwrap_or(h.normal);
                    deepest = Some((-CROSSING_DEPTH, out));
                }
            }
        }
        let Some((_, out)) = deepest else {
            return clearance;
        };
        let root = self.hip(i);
        let mut best = (clearance, self.legs[i].pose.clone(), self.legs[i].report);
        let allowed = self.legs[i].report.error.max(MISS);
        for pole in [up + out, out] {
            let Some(pole) = pole.try_normalize() else {
                continue;
            };
            let opts = SolveOptions {
                bend_hint: Some(pole),
                pole: Some(pole),
                ..self.ik
            };
            let chain = &self.rig.legs[i].chain;
            let mut pose = chain.rest_pose(root, self.body_rotation);
            let Ok(report) = fabrik(
                chain,
                &mut pose,
                root,
                self.body_rotation,
                self.legs[i].foot,
                &opts,
            ) else {
                continue;
            };
            if report.error > allowed {
                continue;
            }
            let kept = std::mem::replace(&mut self.legs[i].pose, pose);
            let clearance = self.leg_clearance(i, surface);
            let tried = std::mem::replace(&mut self.legs[i].pose, kept);
            if clearance > best.0 {
                best = (clearance, tried, report);
            }
        }
        self.legs[i].pose = best.1;
        self.legs[i].report = best.2;
        best.0
    }

    /// Whether swinging leg `i` is in the geometry: a hip, knee or bone deeper than in the
    /// state last kept (a swing leaves an edge its leg touches, never goes deeper; from a clear
    /// state it may not enter at all), or its tip (which may touch the surface, not enter it).
    fn swing_fails(&self, i: usize, surface: &dyn SurfaceQuery) -> bool {
        if !matches!(self.legs[i].phase, LegPhase::Moving { .. }) {
            return false;
        }
        let tip = self.legs[i].pose.tip();
        let c = self.clearance[i];
        (c < 0.0 && c < self.kept_clearance[i].min(0.0) - DEEPER)
            || signed(surface, tip, 0.05).is_some_and(|(d, _)| d < -TIP_TOLERANCE)
    }

    /// Whether planted leg `i` cannot stay as it is with the body where it is now: the solve
    /// missed the foot, the foot is beyond [`PLANTED_REACH`], or a hip, knee or bone is in the
    /// geometry.
    /// (The leg's clearance is the one `solve_legs` measured for its pose.)
    fn planted_leg_fails(&self, i: usize) -> bool {
        let leg = &self.legs[i];
        let reach = self.rig.legs[i].chain.reach();
        leg.report.error > MISS
            || leg.foot.distance(self.hip(i)) > PLANTED_REACH * reach
            || self.clearance[i] < 0.0
    }

    pub fn update(&mut self, dt: f32, input: Input, surface: &dyn SurfaceQuery) -> FrameReport {
        let mut report = FrameReport::default();
        if !(dt > 0.0 && dt.is_finite() && input.position.is_finite()) {
            return report;
        }
        self.frame += 1;
        let (previous_position, previous_rotation) = (self.body_position, self.body_rotation);
        // A planted foot the surface has moved into (a platform rising) rides with it: it goes
        // to the surface.
        for leg in self.legs.iter_mut().filter(|l| l.phase.grounded()) {
            if let Some(h) = surface.closest(leg.foot, self.search) {
                if (leg.foot - h.point).dot(h.normal) < -TIP_TOLERANCE {
                    leg.foot = h.point;
                }
            }
        }
        let previous_legs = self.legs.clone();
        let gravity_up = input.up.try_normalize().unwrap_or(self.body_up());
        let velocity = self
            .last_input
            .map_or(Vec3::ZERO, |p| (input.position - p) / dt);
        self.last_input = Some(input.position);

        // 1. Body orientation and height: the feet polygon's normal (it sways with the legs)
        // plus the mean surface normal under the feet (it carries the body round edges and
        // corners when fewer than three feet are down), unless that disagrees with gravity.
        let mut surface_normal = Vec3::ZERO;
        for leg in &self.legs {
            let at = match leg.phase {
                LegPhase::Moving { end, .. } => end,
                LegPhase::Tucked => continue,
                _ => leg.foot,
            };
            if let Some(h) = surface.closest(at, 0.05) {
                surface_normal += h.normal;
            }
        }
        let blended = self.feet_normal().unwrap_or(Vec3::ZERO) + surface_normal.normalize_or_zero();
        let up = match blended.try_normalize() {
            Some(n) if !input.airborne && n.dot(gravity_up) > 0.2 => n,
            _ => gravity_up,
        };
        let forward = if input.forward.is_finite() {
            input.forward
        } else {
            self.body_rotation * Vec3::Z
        };
        self.body_rotation = basis(up, forward);
        let up = self.body_up();
        let grounded: Vec<&Leg> = self.legs.iter().filter(|l| l.phase.grounded()).collect();
        let ground = if input.airborne || grounded.is_empty() {
            0.0
        } else {
            grounded
                .iter()
                .map(|l| (l.foot - input.position).dot(up))
                .sum::<f32>()
                / grounded.len() as f32
        }
        // Feet above the input point (stairs up, a concave corner) raise the body; feet below
        // it (over a convex edge) lower it toward the edge — the push-out below keeps it out
        // of the edge, and the legs are not stretched to stilts.
        ;
        let lift: f32 = self
            .legs
            .iter()
            .map(|l| match l.phase {
                LegPhase::Moving { t, .. } => {
                    let s = self.style(input.state);
                    s.height.eval(t) * s.lift
                }
                _ => 0.0,
            })
            .sum::<f32>()
            / self.legs.len().max(1) as f32;
        self.body_position =
            input.position + up * (ground + self.rig.body_height + self.bob * lift);
        // Nothing of the body enters the geometry (a convex edge the body turns round).
        self.push_body_out(surface);

        let style = self.style(input.state).clone();
        // 4. Air mode and landing.
        if input.airborne {
            for i in 0..self.legs.len() {
                self.legs[i].phase = LegPhase::Tucked;
                let tuck = self.body_position + self.body_rotation * self.rig.legs[i].tuck;
                // A tuck point in the geometry (the body beside a wall, turning through a
                // corner) moves out of it: a foot is never aimed inside a surface.
                self.legs[i].foot = self.out_of_geometry(tuck, surface);
                self.legs[i].waiting = None;
            }
        } else if self.was_airborne {
            for i in 0..self.legs.len() {
                let end = self.step_end(i, Vec3::ZERO, surface);
                let start = self.legs[i].foot;
                self.legs[i].phase = LegPhase::Moving { start, end, t: 0.0 };
            }
        }
        self.was_airborne = input.airborne;

        // 2 and 3. Steps.
        if !input.airborne {
            for leg in self.legs.iter_mut() {
                if leg.phase == LegPhase::Done {
                    leg.phase = LegPhase::Ready;
                }
            }
            let recheck = self.recheck_every > 0 && self.frame % self.recheck_every as u64 == 0;
            for i in 0..self.legs.len() {
                let rest = self.rest_foot(i);
                let reach = self.rig.legs[i].chain.reach();
                let hip = self.hip(i);
                let near_limit = self.rig.legs[i].chain.near_limit(
                    &self.legs[i].pose,
                    self.body_rotation,
                    NEAR_LIMIT,
                );
                let cramped = self.legs[i].phase == LegPhase::Ready
                    && self.leg_clearance(i, surface) < LEG_MARGIN;
                // A step about to land on an end that is out of reach, or that the leg would
                // reach only through the geometry, looks for another.
                let bad_end = |end: Vec3| {
                    let d = end.distance(hip);
                    d > SWING_REACH * reach
                        || d < NEAR_HIP * reach
                        || !self.path_clear(hip, end, surface)
                };
                let fresh_landing = match self.legs[i].phase {
                    LegPhase::Moving { t, end, .. }
                        if t + dt / style.duration >= 1.0 && bad_end(end) =>
                    {
                        Some(self.step_end(i, Vec3::ZERO, surface))
                    }
                    _ => None,
                };
                let (end_out_of_reach, end_is_bad) = match self.legs[i].phase {
                    LegPhase::Moving { end, .. } => {
                        (end.distance(hip) > SWING_REACH * reach, bad_end(end))
                    }
                    _ => (false, false),
                };
                let fresh_end = match self.legs[i].phase {
                    LegPhase::Moving { t, .. } if recheck && t < 0.8 => {
                        Some(self.step_end(i, velocity * style.lead * (1.0 - t), surface))
                    }
                    _ => None,
                };
                let leg = &mut self.legs[i];
                match leg.phase {
                    LegPhase::Ready => {
                        let far = (leg.foot - rest).length() > style.trigger;
                        let stretched = leg.foot.distance(hip) > ASK_REACH * reach;
                        // The last solve missed: the foot is leaving the leg's workspace.
                        let missed = leg.report.error > MISS;
                        if far || stretched || missed || near_limit || cramped {
                            *leg.waiting.get_or_insert(0.0) += dt;
                        } else {
                            leg.waiting = None;
                        }
                    }
                    LegPhase::Moving { start, end, t } => {
                        let t = (t + dt / style.duration).min(1.0);
                        let end = fresh_end.unwrap_or(end);
                        let along =
                            swing_path(surface, start, end, style.advance.eval(t), SWING_CLEARANCE);
                        let height = style.height.eval(t) * style.lift;
                        let mut swing = along + up * height;
                        // Off the geometry (the line from start to end cuts a convex edge).
                        let need = height.clamp(0.0, SWING_CLEARANCE);
                        if let Some((d, out)) = signed(surface, swing, need + 0.05) {
                            if d < need {
                                swing += out * (need - d);
                            }
                        }
                        // (Kept within the leg's reach by `solve_legs`, from the hip where the
                        // body ends up this frame: clamped here toward a hip the body may not
                        // reach, the foot would be pulled into the edge it is rounding.)
                        leg.foot = swing;
                        // (Only toward an end that is better: stepping again onto the same bad
                        // end would keep the leg in the air and its neighbours on the ground.)
                        let better = fresh_landing.is_some_and(|f| f.distance(end) > 1e-3);
                        leg.phase = if t >= 1.0 && (end_out_of_reach || end_is_bad && better) {
                            // The body moved on and the end is out of reach (or behind an
                            // edge): step again from here toward a reachable end.
                            LegPhase::Moving {
                                start: leg.foot,
                                end: fresh_landing.unwrap_or(end),
                                t: 0.0,
                            }
                        } else if t >= 1.0 {
                            leg.foot = end;
                            leg.steps += 1;
                            LegPhase::Done
                        } else {
                            LegPhase::Moving { start, end, t }
                        };
                    }
                    LegPhase::Done | LegPhase::Tucked => {}
                }
            }
            // Serve the askers, most urgent first (the farthest past their trigger, relative
            // to it). An asker that has waited longer than a step may not be overtaken: the
            // legs it waits for cannot start before it does, so no leg starves.
            let urgency = |i: usize| {
                let leg = &self.legs[i];
                leg.foot.distance(self.rest_foot(i)) / style.trigger.max(1e-6)
            };
            let mut askers: Vec<usize> = (0..self.legs.len())
                .filter(|&i| self.legs[i].waiting.is_some())
                .collect();
            askers.sort_by(|&a, &b| urgency(b).total_cmp(&urgency(a)).then(a.cmp(&b)));
            let starving: Vec<usize> = askers
                .iter()
                .copied()
                .filter(|&i| self.legs[i].waiting.unwrap_or(0.0) > style.duration)
                .collect();
            // Starving legs go first, oldest first.
            let mut ordered = starving.clone();
            ordered.sort_by(|&a, &b| {
                self.legs[b]
                    .waiting
                    .unwrap_or(0.0)
                    .total_cmp(&self.legs[a].waiting.unwrap_or(0.0))
                    .then(a.cmp(&b))
            });
            ordered.extend(askers.iter().copied().filter(|i| !starving.contains(i)));
            let askers = ordered;
            let mut reserved = vec![false; self.legs.len()];
            for i in askers {
                let grounded: Vec<bool> = self.legs.iter().map(|l| l.phase.grounded()).collect();
                if !reserved[i] && self.gait.may_lift(i, &grounded) {
                    let end = self.step_end(i, velocity * style.lead, surface);
                    let leg = &mut self.legs[i];
                    leg.phase = LegPhase::Moving {
                        start: leg.foot,
                        end,
                        t: 0.0,
                    };
                    leg.waiting = None;
                    report.started.push((i, grounded));
                } else if self.legs[i].waiting.unwrap_or(0.0) > style.duration {
                    // A starving leg: what it waits for may not lift before it.
                    for (j, r) in reserved.iter_mut().enumerate() {
                        if self.gait.waits_for(i, j) {
                            *r = true;
                        }
                    }
                }
            }
        }

        // 5. Solve the legs. Where a planted foot cannot be kept (unreached, overstretched, or
        // a knee in the geometry) and its leg may not lift, or a swinging leg would enter the
        // geometry, the body lags: it goes only part of the way toward its new pose this frame
        // (halved twice, then not at all) rather than drag the foot or cut the surface.
        let (target_position, target_rotation) = (self.body_position, self.body_rotation);
        let aims: Vec<Vec3> = self.legs.iter().map(|l| l.foot).collect();
        let mut k = 1.0f32;
        loop {
            self.body_position = previous_position.lerp(target_position, k);
            self.body_rotation = previous_rotation.slerp(target_rotation, k).normalize();
            // Every try solves from the poses last kept (not from the last try's): at k = 0
            // a planted leg finds its kept pose again, and a swing starting from it measures
            // the clearance it was kept with.
            // And each aims at the same foot targets: `solve_legs` clamps a swinging foot to
            // the leg's reach from where the hip is in that try, which must not carry over to
            // the next (a foot pulled toward a hip the body then does not reach).
            for ((leg, kept), aim) in self.legs.iter_mut().zip(&previous_legs).zip(&aims) {
                leg.pose.clone_from(&kept.pose);
                leg.foot = *aim;
            }
            let mut blocked =
                self.solve_legs(input.airborne, velocity, &style, surface, &mut report);
            if !input.airborne {
                blocked |= (0..self.legs.len()).any(|i| self.swing_fails(i, surface));
            }
            if !blocked {
                break;
            }
            if k == 0.0 {
                // The body is where it was last frame, where every leg was clear and every
                // planted foot reached: a leg that fails now (a solve that lost last frame's
                // answer, a swing whose next point would enter the geometry) goes back to
                // last frame's state — a swing pauses for a frame.
                for (i, previous) in previous_legs.iter().enumerate() {
                    let fails = match self.legs[i].phase {
                        LegPhase::Ready | LegPhase::Done => self.planted_leg_fails(i),
                        LegPhase::Moving { .. } => self.swing_fails(i, surface),
                        LegPhase::Tucked => false,
                    };
                    if fails && previous.phase != LegPhase::Tucked {
                        let waiting = self.legs[i].waiting;
                        self.legs[i] = previous.clone();
                        self.legs[i].waiting = waiting;
                        // Its state, and so its kept clearance, is last frame's.
                        self.clearance[i] = self.kept_clearance[i];
                    }
                }
                break;
            }
            // Halve twice, then stay where the body was (where every planted foot was reached
            // last frame). Four halvings (down to 1/16 of the move) cost six solves of every
            // leg in a frame where the body stays stuck (level 1's edge wraps: 2.8 ms); two
            // keep the worst frame under 2 ms and the 99th percentile under 1 ms.
            k = if k > 0.3 { k * 0.5 } else { 0.0 };
        }
        report.body_lag = 1.0 - k;
        self.kept_clearance.clone_from(&self.clearance);

        // Tilt error: the body's up against the mean surface normal of its footholds (where
        // the planted feet are and where the swinging ones will land).
        if !input.airborne {
            let mut normal = Vec3::ZERO;
            for leg in &self.legs {
                let at = match leg.phase {
                    LegPhase::Moving { end, .. } => end,
                    _ => leg.foot,
                };
                if let Some(h) = surface.closest(at, 0.05) {
                    normal += h.normal;
                }
            }
            report.tilt_error = normal
                .try_normalize()
                .map(|n| n.angle_between(self.body_up()));
        }
        report
    }
}
