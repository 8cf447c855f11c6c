//! Locomotion scenarios with analytic surfaces: flat ground, a slope, stairs, a wall
//! transition, a convex edge and a gravity flip. Every frame asserts the invariants: planted
//! feet do not slide, the documented reach limits hold (97% planted, 98% swinging), the gait
//! matrix holds, no leg starves, and — measured against each scenario's solid written here in
//! f64, not through engine-ik's surfaces — no body sphere, hip or knee ball or bone enters the
//! geometry and no tip goes into a surface. Each scenario bounds the body's tilt against the
//! true face normals of its footholds and its lag behind its input (docs/ik.md).

use std::f32::consts::FRAC_PI_2;

use engine_core::math::{DVec2, DVec3, Quat, Vec2, Vec3};
use engine_ik::surfaces::{Plane, Profile};
use engine_ik::{
    swing_path, GaitMatrix, Input, LegPhase, Locomotion, MoveState, Rig, SurfaceQuery,
};

const DT: f32 = 1.0 / 60.0;

/// Where the body is driven at time t: ground point, forward, gravity up, airborne.
type Path = dyn Fn(f32) -> (Vec3, Vec3, Vec3, bool);

#[derive(Debug, Default)]
struct Stats {
    steps: u32,
    max_wait: f32,
    max_slide: f32,
    frames: u32,
    min_leg_steps: u32,
    /// Largest angle between the body's up and gravity's up after settling.
    max_up_tilt: f32,
    forced: u32,
    body_y: (f32, f32),
    measured: Option<Measured>,
}

/// A scenario's solid, written here from the scenario's description in f64, independently of
/// engine-ik's surfaces: the clearances and normals the checker measures come from it.
enum Solid {
    /// The points with (p − point)·normal < 0.
    HalfSpace {
        point: DVec3,
        normal: DVec3,
    },
    /// A polyline in the XY plane extruded along Z; `inside` says which side is solid.
    Profile {
        points: Vec<DVec2>,
        inside: fn(DVec2) -> bool,
    },
    /// A floor at a height that can change (the raised platform).
    Floor(std::rc::Rc<std::cell::Cell<f32>>),
    Union(Vec<Solid>),
}

impl Solid {
    fn floor() -> Solid {
        Solid::HalfSpace {
            point: DVec3::ZERO,
            normal: DVec3::Y,
        }
    }

    /// Signed distance from the surface (negative inside the solid).
    fn sdf(&self, p: Vec3) -> f64 {
        self.sdf64(p.as_dvec3())
    }

    fn sdf64(&self, p: DVec3) -> f64 {
        match self {
            Solid::HalfSpace { point, normal } => (p - *point).dot(normal.normalize()),
            Solid::Floor(h) => p.y - h.get() as f64,
            Solid::Profile { points, inside } => {
                let q = DVec2::new(p.x, p.y);
                let d = points
                    .windows(2)
                    .map(|w| {
                        let ab = w[1] - w[0];
                        let t = ((q - w[0]).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                        q.distance(w[0] + ab * t)
                    })
                    .fold(f64::INFINITY, f64::min);
                if inside(q) {
                    -d
                } else {
                    d
                }
            }
            Solid::Union(parts) => parts
                .iter()
                .map(|s| s.sdf64(p))
                .fold(f64::INFINITY, f64::min),
        }
    }

    /// The outward normal of the face a surface point `p` lies on (the mean of the faces' at an
    /// edge), from the distance field's gradient 1 mm outside along each candidate face.
    fn normal_at(&self, p: Vec3) -> DVec3 {
        let g = |q: DVec3| {
            let h = 1e-6;
            let f = |d: DVec3| self.sdf64(q + d);
            DVec3::new(
                f(DVec3::X * h) - f(-DVec3::X * h),
                f(DVec3::Y * h) - f(-DVec3::Y * h),
                f(DVec3::Z * h) - f(-DVec3::Z * h),
            )
            .normalize_or_zero()
        };
        // Probe the field a millimetre off the surface in the directions around it; the
        // gradients found there are the normals of the faces meeting at `p`.
        let p = p.as_dvec3();
        let mut faces: Vec<DVec3> = Vec::new();
        for k in 0..16 {
            let a = k as f64 / 16.0 * std::f64::consts::TAU;
            let dir = DVec3::new(a.cos(), a.sin(), 0.0);
            let q = p + dir * 1e-3;
            if self.sdf64(q) > 0.5e-3 {
                let n = g(q);
                if !faces.iter().any(|f| f.dot(n) > 0.999) {
                    faces.push(n);
                }
            }
        }
        faces.iter().sum::<DVec3>().normalize_or_zero()
    }
}

/// What the checker measured over a scenario: the least clearances (m, from the solid) and the
/// largest reach fractions, lag and tilt.
#[derive(Debug, Clone, Copy)]
struct Measured {
    /// Body spheres: distance of each sphere's surface from the geometry.
    body: f64,
    /// Hips and knees: distance of each joint's ball surface from the geometry.
    joints: f64,
    /// Points along each bone (quarters), centre line.
    bones: f64,
    /// Foot tips (0 when planted).
    tips: f64,
    planted_reach: f32,
    swing_reach: f32,
    /// Body origin's distance from its input point across the body's own up (the body is
    /// meant to stand over its input point along its up).
    lag: f32,
    /// Body up against the mean true normal at its footholds — the planted feet and the
    /// swinging feet's landing points (radians), after the first 0.5 s.
    tilt: f32,
    /// The same once every foothold has been on one face for more than 0.1 s.
    tilt_one_face: f32,
    /// The lag on the last frame measured.
    final_lag: f32,
    /// Where the least joint and bone clearances happened: (t, leg, phase).
    worst_joint: (f32, usize, &'static str),
    worst_bone: (f32, usize, &'static str),
}

impl Default for Measured {
    fn default() -> Self {
        Measured {
            body: f64::INFINITY,
            joints: f64::INFINITY,
            bones: f64::INFINITY,
            tips: f64::INFINITY,
            planted_reach: 0.0,
            swing_reach: 0.0,
            lag: 0.0,
            tilt: 0.0,
            tilt_one_face: 0.0,
            final_lag: 0.0,
            worst_joint: (0.0, 0, ""),
            worst_bone: (0.0, 0, ""),
        }
    }
}

/// The claims docs/ik.md makes for every frame of every scenario: the gait matrix respected,
/// every foot and tip finite, no foot target beyond its leg's reach, a foot planted on two
/// frames unmoved (1e-5 m), no leg starving. Each scenario calls `check` after each update.
struct Checker {
    prev_tips: Vec<Vec3>,
    prev_grounded: Vec<bool>,
    /// The test moved the surface since the last frame: planted feet ride with it once.
    surface_moved: bool,
    /// Consecutive frames with every foothold on one face.
    one_face_frames: u32,
    solid: Solid,
    measured: Measured,
}

impl Checker {
    fn new(loco: &Locomotion, solid: Solid) -> Checker {
        Checker {
            prev_tips: loco.legs.iter().map(|l| l.pose.tip()).collect(),
            prev_grounded: loco.legs.iter().map(|l| l.phase.grounded()).collect(),
            surface_moved: false,
            one_face_frames: 0,
            solid,
            measured: Measured::default(),
        }
    }

    /// Measures the robot against the solid and asserts, for this frame, what docs/ik.md
    /// ("Clearance and reach") promises: no body sphere, hip or knee ball, or bone enters the
    /// geometry; no foot tip is inside a surface (beyond rounding, 0.1 mm); no planted foot is
    /// farther from its hip than 97% of its leg's reach, no swinging one than 98%. Keeps the
    /// least clearances and the largest lag and tilt for the scenario's own bounds.
    fn measure(&mut self, t: f32, loco: &Locomotion, input: Vec3) {
        let mut m = self.measured;
        for (c, r) in &loco.rig.body {
            let p = loco.body_position + loco.body_rotation * *c;
            let gap = self.solid.sdf(p) - *r as f64;
            assert!(
                gap >= 0.0,
                "t {t}: a body sphere is {gap} m into the geometry"
            );
            m.body = m.body.min(gap);
        }
        let mut normal = DVec3::ZERO;
        let mut faces: Vec<DVec3> = Vec::new();
        for (i, leg) in loco.legs.iter().enumerate() {
            let phase = match leg.phase {
                LegPhase::Moving { .. } => "moving",
                LegPhase::Tucked => "tucked",
                _ => "planted",
            };
            let j = &leg.pose.joints;
            for (k, p) in j[..j.len() - 1].iter().enumerate() {
                let c = self.solid.sdf(*p) - loco.rig.joint_radius as f64;
                assert!(
                    c >= 0.0,
                    "t {t}: leg {i} ({phase}) joint {k} is {c} m into the geometry"
                );
                if c < m.joints {
                    m.joints = c;
                    m.worst_joint = (t, i, phase);
                }
            }
            for (b, w) in j.windows(2).enumerate() {
                for k in 1..4 {
                    let c = self.solid.sdf(w[0].lerp(w[1], k as f32 / 4.0));
                    assert!(
                        c >= 0.0,
                        "t {t}: leg {i} ({phase}) bone {b} is {c} m into the geometry"
                    );
                    if c < m.bones {
                        m.bones = c;
                        m.worst_bone = (t, i, phase);
                    }
                }
            }
            let tip = self.solid.sdf(leg.pose.tip());
            assert!(
                tip >= -1e-4,
                "t {t}: leg {i} ({phase}) tip is {tip} m inside a surface"
            );
            m.tips = m.tips.min(tip);
            let reach = leg.foot.distance(loco.hip(i)) / loco.rig.legs[i].chain.reach();
            match leg.phase {
                LegPhase::Ready | LegPhase::Done => {
                    assert!(
                        reach <= engine_ik::locomotion::PLANTED_REACH + 1e-4,
                        "t {t}: planted leg {i} at {reach} of its reach"
                    );
                    m.planted_reach = m.planted_reach.max(reach);
                    let n = self.solid.normal_at(leg.foot);
                    normal += n;
                    faces.push(n);
                }
                LegPhase::Moving { end, .. } => {
                    assert!(
                        reach <= engine_ik::locomotion::SWING_REACH + 1e-4,
                        "t {t}: swinging leg {i} at {reach} of its reach"
                    );
                    m.swing_reach = m.swing_reach.max(reach);
                    let n = self.solid.normal_at(end);
                    normal += n;
                    faces.push(n);
                }
                LegPhase::Tucked => {}
            }
        }
        let up = loco.body_up();
        let off = loco.body_position - input;
        m.lag = m.lag.max((off - up * off.dot(up)).length());
        m.final_lag = (off - up * off.dot(up)).length();
        if t > 0.5 {
            if let Some(n) = normal.try_normalize() {
                let tilt = up.angle_between(n.as_vec3());
                m.tilt = m.tilt.max(tilt);
                if faces.iter().all(|f| f.dot(faces[0]) > 0.9999) {
                    self.one_face_frames += 1;
                    // The body turns to a new face over a few frames (its pose is eased
                    // where the full turn would block a leg): judged from 0.1 s on.
                    if self.one_face_frames > 6 {
                        m.tilt_one_face = m.tilt_one_face.max(tilt);
                    }
                } else {
                    self.one_face_frames = 0;
                }
            }
        }
        self.measured = m;
    }

    fn check(
        &mut self,
        t: f32,
        loco: &Locomotion,
        report: &engine_ik::locomotion::FrameReport,
        stats: &mut Stats,
    ) {
        // The gait matrix, checked against the legs' phases before this frame's starts.
        for (i, grounded) in &report.started {
            for (j, down) in grounded.iter().enumerate() {
                if loco.gait.waits_for(*i, j) {
                    assert!(*down, "t {t}: leg {i} started while leg {j} was lifted");
                }
            }
        }
        for (i, leg) in loco.legs.iter().enumerate() {
            let tip = leg.pose.tip();
            assert!(
                tip.is_finite() && leg.foot.is_finite(),
                "t {t}: leg {i} not finite"
            );
            // (Reach limits: `measure`.)
            let reach = loco.rig.legs[i].chain.reach();
            // A foot planted on both frames does not move.
            if leg.phase.grounded() && self.prev_grounded[i] && !self.surface_moved {
                let slide = tip.distance(self.prev_tips[i]);
                stats.max_slide = stats.max_slide.max(slide);
                assert!(
                    slide <= 1e-5,
                    "t {t}: planted leg {i} slid {slide}: {:?}, foot at {:.3} of reach, violation {}",
                    leg.report,
                    leg.foot.distance(loco.hip(i)) / reach,
                    loco.rig.legs[i].chain.violation(&leg.pose, loco.body_rotation)
                );
            }
            if let Some(w) = leg.waiting {
                stats.max_wait = stats.max_wait.max(w);
            }
            // No leg starves: a leg that asks to step is served once the others have had one
            // step each at most (the timid gait's worst case), plus two frames.
            let duration = loco.walk.duration.max(loco.run.duration);
            let bound = (loco.legs.len() - 1) as f32 * duration + 2.0 * DT;
            assert!(
                leg.waiting.unwrap_or(0.0) < bound,
                "t {t}: leg {i} starves ({:?}, gait {:?})",
                leg.waiting,
                loco.gait
            );
        }
        self.prev_tips = loco.legs.iter().map(|l| l.pose.tip()).collect();
        self.prev_grounded = loco.legs.iter().map(|l| l.phase.grounded()).collect();
        self.surface_moved = false;
    }
}

fn run(
    gait: GaitMatrix,
    surface: &dyn SurfaceQuery,
    solid: Solid,
    seconds: f32,
    path: &Path,
) -> (Locomotion, Stats) {
    let (p0, f0, u0, _) = path(0.0);
    let mut loco = Locomotion::new(Rig::robot(), gait.clone(), p0, u0, f0, surface);
    let mut stats = Stats::default();
    let mut checker = Checker::new(&loco, solid);
    let mut per_leg = vec![0u32; loco.legs.len()];
    let frames = (seconds / DT) as u32;
    for k in 1..=frames {
        let t = k as f32 * DT;
        let (position, forward, up, airborne) = path(t);
        let state = MoveState::Walk;
        let report = loco.update(
            DT,
            Input {
                position,
                forward,
                up,
                state,
                airborne,
            },
            surface,
        );
        stats.frames += 1;
        checker.check(t, &loco, &report, &mut stats);
        checker.measure(t, &loco, position);
        for (i, _) in &report.started {
            stats.steps += 1;
            per_leg[*i] += 1;
        }
        stats.forced += report.forced.len() as u32;
        if k == 1 {
            stats.body_y = (f32::INFINITY, f32::NEG_INFINITY);
        }
        stats.body_y = (
            stats.body_y.0.min(loco.body_position.y),
            stats.body_y.1.max(loco.body_position.y),
        );
        if t > 0.5 {
            stats.max_up_tilt = stats.max_up_tilt.max(loco.body_up().angle_between(up));
        }
    }
    stats.min_leg_steps = per_leg.iter().copied().min().unwrap_or(0);
    stats.measured = Some(checker.measured);
    if std::env::var("STATS").is_ok() {
        eprintln!("STATS {stats:?}");
    }
    (loco, stats)
}

fn straight(speed: f32, up: Vec3, dir: Vec3) -> impl Fn(f32) -> (Vec3, Vec3, Vec3, bool) {
    move |t| (dir * speed * t, dir, up, false)
}

fn assert_on(surface: &dyn SurfaceQuery, loco: &Locomotion, tol: f32) {
    for (i, leg) in loco.legs.iter().enumerate() {
        if leg.phase.grounded() {
            let h = surface.closest(leg.foot, 1.0).expect("a surface");
            assert!(
                h.point.distance(leg.foot) < tol,
                "leg {i} foot {} is {} off the surface",
                leg.foot,
                h.point.distance(leg.foot)
            );
        }
    }
}

#[test]
fn flat_ground_every_gait() {
    let floor = Plane {
        point: Vec3::ZERO,
        normal: Vec3::Y,
    };
    for (name, speed) in [
        ("walk", 0.5),
        ("trot", 0.6),
        ("gallop", 0.5),
        ("timid", 0.25),
    ] {
        let gait = GaitMatrix::preset(name, 4).unwrap();
        let (loco, s) = run(
            gait,
            &floor,
            Solid::floor(),
            4.0,
            &straight(speed, Vec3::Y, Vec3::Z),
        );
        assert!(s.steps >= 12, "{name}: {} steps", s.steps);
        assert!(
            s.min_leg_steps >= 3,
            "{name}: a leg stepped only {} times",
            s.min_leg_steps
        );
        let m = s.measured.unwrap();
        // Body up against the floor's true normal; the body over its input point (measured:
        // 0 and at most 2.1 mm, the timid gait's body waiting for its one moving leg).
        assert!(m.tilt < 1e-3, "{name}: tilt {}", m.tilt);
        assert!(m.lag < 5e-3 && m.final_lag < 1e-4, "{name}: {m:?}");
        assert!(s.max_wait < 0.6, "{name}: a leg waited {} s", s.max_wait);
        // The body bobs with its lifted legs: never below the rig's height, at most
        // bob x lift (every leg at the top of its arc) above it.
        let bob = loco.bob * loco.walk.lift;
        assert!(s.body_y.0 >= 0.15 - 1e-5, "{name}: {:?}", s.body_y);
        assert!(
            s.body_y.1 > 0.15 + 0.1 * bob && s.body_y.1 <= 0.15 + bob + 1e-5,
            "{name}: {:?}",
            s.body_y
        );
        assert_on(&floor, &loco, 1e-5);
        // The body kept up: it stands over its input point at the rig's height.
        let (p, _, _, _) = straight(speed, Vec3::Y, Vec3::Z)(s.frames as f32 * DT);
        assert!(
            (loco.body_position.y - 0.15).abs() < 0.03,
            "{name}: body at {}",
            loco.body_position
        );
        assert!(
            (loco.body_position.z - p.z).abs() < 1e-3,
            "{name}: body {} vs {}",
            loco.body_position,
            p
        );
    }
}

#[test]
fn standing_still_takes_no_steps() {
    let floor = Plane {
        point: Vec3::ZERO,
        normal: Vec3::Y,
    };
    let (loco, s) = run(GaitMatrix::walk(4), &floor, Solid::floor(), 2.0, &|_| {
        (Vec3::ZERO, Vec3::Z, Vec3::Y, false)
    });
    assert_eq!(s.steps, 0);
    assert!(loco.legs.iter().all(|l| l.phase == LegPhase::Ready));
    assert_eq!(s.max_slide, 0.0);
}

#[test]
fn slope() {
    let angle = 20f32.to_radians();
    let n = Vec3::new(-angle.sin(), angle.cos(), 0.0);
    let slope = Plane {
        point: Vec3::ZERO,
        normal: n,
    };
    let uphill = Vec3::new(angle.cos(), angle.sin(), 0.0);
    let (loco, s) = run(
        GaitMatrix::walk(4),
        &slope,
        Solid::HalfSpace {
            point: DVec3::ZERO,
            normal: n.as_dvec3(),
        },
        4.0,
        &straight(0.4, n, uphill),
    );
    assert!(s.steps >= 10);
    // On a plane the body's up is the plane's normal (the feet polygon lies in it), and the
    // body stays over its input point (measured 0).
    let m = s.measured.unwrap();
    assert!(m.tilt < 1e-3, "tilt {}", m.tilt);
    assert!(m.lag < 5e-3 && m.final_lag < 1e-4, "{m:?}");
    assert!(loco.body_up().angle_between(n) < 1e-3);
    assert_on(&slope, &loco, 1e-5);
}

#[test]
fn stairs() {
    let stairs = Profile::stairs(0.5, 8, 0.3, 0.05);
    // The input rides the stairs' mean slope.
    let path = |t: f32| {
        let x = 0.35 * t;
        let y = ((x - 0.5).max(0.0) / 0.3 * 0.05).min(0.4);
        (Vec3::new(x, y, 0.0), Vec3::X, Vec3::Y, false)
    };
    // The solid below the treads: 0.05 m more per 0.3 m tread from x = 0.5, 8 steps.
    let solid = Solid::Profile {
        points: stairs.points.iter().map(|p| p.as_dvec2()).collect(),
        inside: |q| {
            let k = ((q.x - 0.5) / 0.3).floor() + 1.0;
            q.y < 0.05 * k.clamp(0.0, 8.0)
        },
    };
    let (loco, s) = run(GaitMatrix::walk(4), &stairs, solid, 6.0, &path);
    assert!(s.steps >= 14);
    // The body's up follows the feet polygon's plane, which rides the stairs' mean slope
    // parallel to itself: measured 0.000° from the vertical over the whole climb (the earlier
    // bound, 2 × the 9.5° slope, accepted a body tilted by 19°). Bound: the measurement plus
    // 1°.
    assert!(
        s.max_up_tilt < 1f32.to_radians(),
        "tilt {}° vs measured 0°",
        s.max_up_tilt.to_degrees()
    );
    // Against the true normals of its footholds (treads: +Y) likewise; the body keeps within
    // 1.5 cm of its input point across its up (measured 8.2 mm: it waits a moment at a riser
    // for a leg that would otherwise cut a nosing) and ends over it.
    let m = s.measured.unwrap();
    assert!(m.tilt < 1f32.to_radians(), "tilt {}°", m.tilt.to_degrees());
    assert!(m.lag < 0.015 && m.final_lag < 1e-3, "{m:?}");
    assert_on(&stairs, &loco, 1e-5);
}

/// Ground point, tangent and up along a path from the floor onto a wall through a concave
/// corner (floor y = 0, wall x = 1) with a turning radius r.
fn corner_path(t: f32) -> (Vec3, Vec3, Vec3, bool) {
    let speed = 0.3;
    let r = 0.25;
    let s = speed * t;
    let straight_len = 1.0 - r;
    let arc_len = FRAC_PI_2 * r;
    if s < straight_len {
        (Vec3::new(s, 0.0, 0.0), Vec3::X, Vec3::Y, false)
    } else if s < straight_len + arc_len {
        let a = (s - straight_len) / r; // 0 .. pi/2
        let c = Vec2::new(1.0 - r, r);
        let p = c + Vec2::new(a.sin(), -a.cos()) * r;
        let up = (c - p).normalize();
        let fwd = Vec2::new(a.cos(), a.sin());
        (
            Vec3::new(p.x, p.y, 0.0),
            Vec3::new(fwd.x, fwd.y, 0.0),
            Vec3::new(up.x, up.y, 0.0),
            false,
        )
    } else {
        let y = r + (s - straight_len - arc_len);
        (Vec3::new(1.0, y, 0.0), Vec3::Y, Vec3::NEG_X, false)
    }
}

#[test]
fn wall_transition_while_up_changes() {
    let corner = Profile::corner(1.0);
    let solid = Solid::Profile {
        points: corner.points.iter().map(|p| p.as_dvec2()).collect(),
        inside: |q| q.y < 0.0 || q.x > 1.0,
    };
    let (loco, s) = run(GaitMatrix::walk(4), &corner, solid, 7.0, &corner_path);
    assert!(s.steps >= 16);
    // Against the true normals of its footholds. Mid-transition they lie on floor and wall at
    // once, and their mean jumps (0 → 18.4 → 45 → 71.6 → 90 degrees) each time a foot changes
    // face while the body turns continuously: measured 26.6 degrees, bound 30. Once every
    // foothold has been on one face for 0.1 s the body's up is that face's normal (measured 0,
    // bound 2). The body keeps within 5 cm of its input point across its up (measured 2.8) and
    // ends over it.
    let m = s.measured.unwrap();
    assert!(m.tilt < 30f32.to_radians(), "tilt {}°", m.tilt.to_degrees());
    assert!(
        m.tilt_one_face < 2f32.to_radians(),
        "{}°",
        m.tilt_one_face.to_degrees()
    );
    assert!(m.lag < 0.05 && m.final_lag < 1e-3, "{m:?}");
    // At the end all four feet stand on the wall and the body's up is the wall's normal.
    assert!(
        loco.body_up().angle_between(Vec3::NEG_X) < 2f32.to_radians(),
        "up {}",
        loco.body_up()
    );
    for leg in &loco.legs {
        if leg.phase.grounded() {
            assert!((leg.foot.x - 1.0).abs() < 1e-5, "foot {}", leg.foot);
        }
    }
}

#[test]
fn over_a_convex_edge() {
    let edge = Profile::edge();
    let r = 0.0;
    let path = move |t: f32| {
        let s = 0.3 * t - 1.0;
        if s < r {
            (Vec3::new(s, 0.0, 0.0), Vec3::X, Vec3::Y, false)
        } else {
            // Around the edge the ground point stays on it while up turns from +Y to +X.
            let a = ((s - r) / 0.2).min(FRAC_PI_2);
            let up = Vec3::new(a.sin(), a.cos(), 0.0);
            let fwd = Vec3::new(a.cos(), -a.sin(), 0.0);
            let along = (s - r - 0.2 * FRAC_PI_2).max(0.0);
            (Vec3::new(0.0, -along, 0.0), fwd, up, false)
        }
    };
    let solid = Solid::Profile {
        points: edge.points.iter().map(|p| p.as_dvec2()).collect(),
        inside: |q| q.x < 0.0 && q.y < 0.0,
    };
    let (loco, s) = run(GaitMatrix::walk(4), &edge, solid, 8.0, &path);
    assert!(s.steps >= 16);
    // Against the true normals of its footholds (as for the concave corner). Here the body
    // also waits, turned part of the way, while a rear leg still behind the edge would cut it if
    // the body turned on: measured 29.2 degrees, bound 35; 0 once on the side (bound 2). The
    // body keeps within 8 cm of its input point across its up while it waits (measured 5.6 cm)
    // and ends over it.
    let m = s.measured.unwrap();
    assert!(m.tilt < 35f32.to_radians(), "tilt {}°", m.tilt.to_degrees());
    assert!(
        m.tilt_one_face < 2f32.to_radians(),
        "{}°",
        m.tilt_one_face.to_degrees()
    );
    assert!(m.lag < 0.08 && m.final_lag < 1e-3, "{m:?}");
    assert!(
        loco.body_up().angle_between(Vec3::X) < 2f32.to_radians(),
        "up {}",
        loco.body_up()
    );
    assert_on(&edge, &loco, 1e-5);
}

#[test]
fn gravity_flip_through_the_air_onto_the_ceiling() {
    let floor = Plane {
        point: Vec3::ZERO,
        normal: Vec3::Y,
    };
    let ceiling = Plane {
        point: Vec3::new(0.0, 1.2, 0.0),
        normal: Vec3::NEG_Y,
    };
    let room = engine_ik::surfaces::Union(vec![&floor, &ceiling]);
    let path = |t: f32| {
        let z = 0.3 * t;
        if t < 1.5 {
            (Vec3::new(0.0, 0.0, z), Vec3::Z, Vec3::Y, false)
        } else if t < 2.1 {
            // Falling up, gravity flipped: the body rises from 0.15 m to 1.05 m (0.15 m under
            // the ceiling); the ground point is 0.15 m from it along the new down (+Y).
            let k = (t - 1.5) / 0.6;
            (Vec3::new(0.0, 0.3 + 0.9 * k, z), Vec3::Z, Vec3::NEG_Y, true)
        } else {
            (Vec3::new(0.0, 1.2, z), Vec3::Z, Vec3::NEG_Y, false)
        }
    };
    // Run through the air phase and check the tuck.
    let room_solid = || {
        Solid::Union(vec![
            Solid::floor(),
            Solid::HalfSpace {
                point: DVec3::new(0.0, 1.2, 0.0),
                normal: DVec3::NEG_Y,
            },
        ])
    };
    let (loco, _) = run(GaitMatrix::walk(4), &room, room_solid(), 1.8, &path);
    for (i, leg) in loco.legs.iter().enumerate() {
        assert_eq!(leg.phase, LegPhase::Tucked);
        let tuck = loco.body_position + loco.body_rotation * loco.rig.legs[i].tuck;
        assert!(leg.foot.distance(tuck) < 1e-6);
    }
    assert!(
        loco.body_up().angle_between(Vec3::NEG_Y) < 1e-3,
        "flipped up {}",
        loco.body_up()
    );
    // Land and walk on the ceiling.
    let (loco, s) = run(GaitMatrix::walk(4), &room, room_solid(), 4.0, &path);
    assert!(loco.body_up().angle_between(Vec3::NEG_Y) < 1e-3);
    let m = s.measured.unwrap();
    assert!(m.tilt < 1e-3, "tilt {}", m.tilt);
    assert!(m.lag < 5e-3 && m.final_lag < 1e-4, "{m:?}");
    assert!(s.steps > 8);
    for leg in &loco.legs {
        assert!(leg.phase.grounded() || matches!(leg.phase, LegPhase::Moving { .. }));
        if leg.phase.grounded() {
            assert!((leg.foot.y - 1.2).abs() < 1e-5, "foot {}", leg.foot);
        }
    }
}

#[test]
fn any_leg_count_and_a_rig_from_a_scene() {
    // A six-legged rig from a scene: body node plus leg.<name>.<index> joints.
    let mut nodes = vec![r#"{"name":"body","translation":[0,0.2,0],"children":[1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18]}"#.to_string()];
    let mut k = 1;
    for (name, x, z) in [
        ("a0", 1.0, 0.3),
        ("a1", -1.0, 0.3),
        ("b0", 1.0, 0.0),
        ("b1", -1.0, 0.0),
        ("c0", 1.0, -0.3),
        ("c1", -1.0, -0.3),
    ] {
        for (j, (dx, dy)) in [(0.1f32, 0.0f32), (0.2, 0.05), (0.3, -0.2)]
            .iter()
            .enumerate()
        {
            nodes.push(format!(
                r#"{{"name":"leg.{name}.{j}","translation":[{},{},{}]}}"#,
                x * dx,
                dy,
                z
            ));
            k += 1;
        }
    }
    assert_eq!(k, 19);
    let doc = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{}]}}"#,
        nodes.join(",")
    );
    let asset = engine_core::gltf::load_slice(doc.as_bytes(), None, "hexapod.gltf").unwrap();
    let rig = Rig::from_scene(asset.main_scene().unwrap()).unwrap();
    assert_eq!(rig.legs.len(), 6);
    assert_eq!(rig.legs[0].name, "a0");
    assert!((rig.legs[0].hip() - Vec3::new(0.1, 0.0, 0.3)).length() < 1e-6);
    assert!((rig.legs[1].rest_foot - Vec3::new(-0.3, -0.2, 0.3)).length() < 1e-6);
    assert!((rig.body_height - 0.2).abs() < 1e-6);
    // It walks, with the tripod gait.
    let floor = Plane {
        point: Vec3::ZERO,
        normal: Vec3::Y,
    };
    let mut loco = Locomotion::new(
        rig,
        GaitMatrix::walk(6),
        Vec3::ZERO,
        Vec3::Y,
        Vec3::Z,
        &floor,
    );
    let mut steps = 0;
    let mut checker = Checker::new(&loco, Solid::floor());
    let mut stats = Stats::default();
    for k in 1..=240 {
        let p = Vec3::Z * 0.3 * k as f32 * DT;
        let r = loco.update(
            DT,
            Input {
                position: p,
                forward: Vec3::Z,
                up: Vec3::Y,
                state: MoveState::Walk,
                airborne: false,
            },
            &floor,
        );
        checker.check(k as f32 * DT, &loco, &r, &mut stats);
        checker.measure(k as f32 * DT, &loco, p);
        steps += r.started.len();
    }
    assert!(steps >= 12, "{steps}");
    // Naming mistakes are typed errors.
    let bad = r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0,1,2]}],"nodes":[{"name":"body"},{"name":"leg.a.0"},{"name":"leg.a.2"}]}"#;
    let asset = engine_core::gltf::load_slice(bad.as_bytes(), None, "bad.gltf").unwrap();
    assert!(matches!(
        Rig::from_scene(asset.main_scene().unwrap()),
        Err(engine_ik::RigError::Gap { .. })
    ));
    let none = r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"name":"torso"}]}"#;
    let asset = engine_core::gltf::load_slice(none.as_bytes(), None, "none.gltf").unwrap();
    assert!(matches!(
        Rig::from_scene(asset.main_scene().unwrap()),
        Err(engine_ik::RigError::NoBody(_))
    ));
    let _ = Quat::IDENTITY;
}

/// A floor whose height can change while the robot walks (a platform rising mid-step).
struct Lift(std::rc::Rc<std::cell::Cell<f32>>);

impl SurfaceQuery for Lift {
    fn closest(&self, p: Vec3, max_distance: f32) -> Option<engine_ik::SurfaceHit> {
        Plane {
            point: Vec3::new(0.0, self.0.get(), 0.0),
            normal: Vec3::Y,
        }
        .closest(p, max_distance)
    }
}

/// The floor rises 3 cm right after the first step starts. With re-checks the stepping foot
/// finds the new height during its swing and lands on it when its step ends; without them it
/// finds out only at landing, where its end lies inside the raised floor, and steps again, so it
/// lands on the new height a step later. Either way no foot is ever planted inside the floor:
/// the planted ones ride up with it.
#[test]
fn moving_legs_recheck_their_landing_every_k_frames() {
    let step_frames = (StepStyleRef::walk().0 / DT).ceil() as u32;
    for recheck in [2u32, 0] {
        let floor = Lift(std::rc::Rc::new(std::cell::Cell::new(0.0)));
        let mut loco = Locomotion::new(
            Rig::robot(),
            GaitMatrix::walk(4),
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Z,
            &floor,
        );
        loco.recheck_every = recheck;
        let mut first: Option<(usize, u32)> = None;
        let mut landed = None;
        let mut checker = Checker::new(&loco, Solid::Floor(floor.0.clone()));
        let mut stats = Stats::default();
        for k in 1..=120 {
            let p = Vec3::Z * 0.5 * k as f32 * DT;
            let r = loco.update(
                DT,
                Input {
                    position: p,
                    forward: Vec3::Z,
                    up: Vec3::Y,
                    state: MoveState::Walk,
                    airborne: false,
                },
                &floor,
            );
            checker.check(k as f32 * DT, &loco, &r, &mut stats);
            checker.measure(k as f32 * DT, &loco, p);
            if first.is_none() {
                if let Some((i, _)) = r.started.first() {
                    first = Some((*i, k));
                    floor.0.set(0.03);
                    checker.surface_moved = true;
                }
            } else if let (Some((i, k0)), None) = (first, landed) {
                if loco.legs[i].phase == LegPhase::Done {
                    landed = Some((k - k0, loco.legs[i].foot.y));
                }
            }
        }
        let (frames, y) = landed.expect("the first step landed");
        assert!(
            (y - 0.03).abs() < 1e-5,
            "recheck every {recheck}: landed at {y}"
        );
        if recheck > 0 {
            assert_eq!(frames, step_frames, "landed when its step ended");
        } else {
            assert!(
                frames > step_frames,
                "stepped again: landed after {frames} frames"
            );
        }
        let m = checker.measured;
        assert!(m.tips >= -1e-4, "a foot went into the floor: {m:?}");
        for leg in loco.legs.iter().filter(|l| l.phase.grounded()) {
            assert!((leg.foot.y - 0.03).abs() < 1e-5, "foot {}", leg.foot);
        }
    }
}

#[test]
fn each_movement_state_steps_with_its_own_curves() {
    let floor = Plane {
        point: Vec3::ZERO,
        normal: Vec3::Y,
    };
    // Frames one step takes, and its highest lift, per state.
    let mut seen = Vec::new();
    for state in [MoveState::Walk, MoveState::Run] {
        let mut loco = Locomotion::new(
            Rig::robot(),
            GaitMatrix::walk(4),
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Z,
            &floor,
        );
        let mut frames_moving = 0;
        let mut max_lift = 0.0f32;
        let mut tracking: Option<usize> = None;
        let mut checker = Checker::new(&loco, Solid::floor());
        let mut stats = Stats::default();
        for k in 1..=180 {
            let r = loco.update(
                DT,
                Input {
                    position: Vec3::Z * 0.5 * k as f32 * DT,
                    forward: Vec3::Z,
                    up: Vec3::Y,
                    state,
                    airborne: false,
                },
                &floor,
            );
            checker.check(k as f32 * DT, &loco, &r, &mut stats);
            checker.measure(k as f32 * DT, &loco, Vec3::Z * 0.5 * k as f32 * DT);
            if tracking.is_none() {
                tracking = r.started.first().map(|s| s.0);
            }
            if let Some(i) = tracking {
                match loco.legs[i].phase {
                    LegPhase::Moving { .. } => {
                        frames_moving += 1;
                        max_lift = max_lift.max(loco.legs[i].foot.y);
                    }
                    _ if frames_moving > 0 => break,
                    _ => {}
                }
            }
        }
        seen.push((frames_moving, max_lift));
    }
    let (walk, run) = (StepStyleRef::walk(), StepStyleRef::run());
    // A step lasts its style's duration (in whole frames) and lifts to its style's height.
    assert_eq!(seen[0].0, (walk.0 / DT).ceil() as u32);
    assert_eq!(seen[1].0, (run.0 / DT).ceil() as u32);
    assert!((seen[0].1 - walk.1).abs() < 2e-3, "{seen:?}");
    assert!((seen[1].1 - run.1).abs() < 2e-3, "{seen:?}");
}

/// (duration, lift) of the built-in styles, read independently of the controller.
struct StepStyleRef;
impl StepStyleRef {
    fn walk() -> (f32, f32) {
        let s = engine_ik::StepStyle::walk();
        (s.duration, s.lift)
    }
    fn run() -> (f32, f32) {
        let s = engine_ik::StepStyle::run();
        (s.duration, s.lift)
    }
}

#[test]
fn a_swing_goes_round_a_convex_edge_and_straight_elsewhere() {
    // A box top (y = 0, x < 0) and a face turning down from it by `turn` at the origin; the
    // solid is below both planes. Heights over the planes are computed here from the planes,
    // not from the surfaces' closest points.
    let m = 0.02;
    for turn in [30f32, 60.0, 90.0, 120.0, 150.0] {
        let t = turn.to_radians();
        let dir = Vec2::new(t.cos(), -t.sin());
        let profile = Profile {
            points: vec![Vec2::new(-10.0, 0.0), Vec2::ZERO, dir * 10.0],
        };
        let n_top = Vec3::Y;
        let n_side = Vec3::new(-dir.y, dir.x, 0.0);
        for (a_len, b_len) in [(0.02, 0.2), (0.1, 0.1), (0.21, 0.214), (0.3, 0.05)] {
            // From the side (a_len from the edge) onto the top (b_len in), and back.
            let side = Vec3::new(dir.x, dir.y, 0.0) * a_len + Vec3::Z * 0.3;
            let top = Vec3::new(-b_len, 0.0, 0.3);
            for (start, end, ns, ne) in [(side, top, n_side, n_top), (top, side, n_top, n_side)] {
                let (a, b) = (ne.dot(end - start), ns.dot(start - end));
                let mut lowest_inside = f32::INFINITY;
                for k in 1..400 {
                    let s = k as f32 / 400.0;
                    let p = swing_path(&profile, start, end, s, m);
                    let (u, v) = (n_side.dot(p), n_top.dot(p));
                    lowest_inside = lowest_inside.min(u.max(v));
                    // The straight line would have been inside in the middle.
                    let q = start.lerp(end, s);
                    assert!(
                        !(0.3..=0.7).contains(&s) || n_side.dot(q).max(n_top.dot(q)) < 0.0,
                        "{turn}° {s}"
                    );
                }
                assert!(
                    lowest_inside > 0.0,
                    "{turn}° {a_len} {b_len}: {lowest_inside}"
                );
                // Where it passes the edge it is as high over both faces as stated.
                let s_star = a.sqrt() / (a.sqrt() + b.sqrt());
                let p = swing_path(&profile, start, end, s_star, m);
                let want = 4.0 * (a * b).sqrt() * m / (a.sqrt() + b.sqrt()).powi(2);
                let (u, v) = (ns.dot(p - start), ne.dot(p - end));
                assert!(
                    (u - want).abs() < 1e-5 && (v - want).abs() < 1e-5,
                    "{turn}° {a_len} {b_len}: {u} {v} want {want}"
                );
                // It starts and ends where the step does.
                assert!(swing_path(&profile, start, end, 0.0, m).distance(start) < 1e-6);
                assert!(swing_path(&profile, start, end, 1.0, m).distance(end) < 1e-6);
            }
        }
    }
    // Straight where no convex edge lies between: one face, a shallow turn (10°, under the
    // 18° threshold), a concave corner, and a thin plate's rim (170°).
    let shallow = {
        let t = 10f32.to_radians();
        Profile {
            points: vec![
                Vec2::new(-10.0, 0.0),
                Vec2::ZERO,
                Vec2::new(t.cos(), -t.sin()) * 10.0,
            ],
        }
    };
    let rim = {
        let t = 170f32.to_radians();
        Profile {
            points: vec![
                Vec2::new(-10.0, 0.0),
                Vec2::ZERO,
                Vec2::new(t.cos(), -t.sin()) * 10.0,
            ],
        }
    };
    let cases: [(&dyn SurfaceQuery, Vec3, Vec3); 4] = [
        (
            &Plane {
                point: Vec3::ZERO,
                normal: Vec3::Y,
            },
            Vec3::new(-0.2, 0.0, 0.0),
            Vec3::new(0.1, 0.0, 0.0),
        ),
        (
            &shallow,
            Vec3::new(-0.2, 0.0, 0.0),
            Vec3::new(
                0.2 * 10f32.to_radians().cos(),
                -0.2 * 10f32.to_radians().sin(),
                0.0,
            ),
        ),
        (
            &Profile::corner(0.0),
            Vec3::new(-0.2, 0.0, 0.0),
            Vec3::new(0.0, 0.2, 0.0),
        ),
        (
            &rim,
            Vec3::new(-0.2, 0.0, 0.0),
            Vec3::new(
                0.2 * 170f32.to_radians().cos(),
                -0.2 * 170f32.to_radians().sin(),
                0.0,
            ),
        ),
    ];
    for (k, (surface, start, end)) in cases.into_iter().enumerate() {
        for s in [0.0, 0.25, 0.5, 0.9, 1.0] {
            let p = swing_path(surface, start, end, s, m);
            assert!(
                p.distance(start.lerp(end, s)) < 1e-6,
                "case {k} at {s}: {p}"
            );
        }
    }
}
