//! Locomotion scenarios with analytic surfaces: flat ground, a slope, stairs, a wall
//! transition, a convex edge and a gravity flip. Every frame asserts the invariants: planted
//! feet do not slide, legs are never overstretched, the gait matrix holds, no leg starves.

use std::f32::consts::FRAC_PI_2;

use engine_core::math::{Quat, Vec2, Vec3};
use engine_ik::surfaces::{Plane, Profile};
use engine_ik::{GaitMatrix, Input, LegPhase, Locomotion, MoveState, Rig, SurfaceQuery};

const DT: f32 = 1.0 / 60.0;

/// Where the body is driven at time t: ground point, forward, gravity up, airborne.
type Path = dyn Fn(f32) -> (Vec3, Vec3, Vec3, bool);

#[derive(Debug, Default)]
struct Stats {
    steps: u32,
    max_wait: f32,
    max_tilt_settled: f32,
    max_slide: f32,
    frames: u32,
    min_leg_steps: u32,
    /// Largest angle between the body's up and gravity's up after settling.
    max_up_tilt: f32,
    forced: u32,
    body_y: (f32, f32),
}

/// The claims docs/ik.md makes for every frame of every scenario: the gait matrix respected,
/// every foot and tip finite, no foot target beyond its leg's reach, a foot planted on two
/// frames unmoved (1e-5 m), no leg starving. Each scenario calls `check` after each update.
struct Checker {
    prev_tips: Vec<Vec3>,
    prev_grounded: Vec<bool>,
}

impl Checker {
    fn new(loco: &Locomotion) -> Checker {
        Checker {
            prev_tips: loco.legs.iter().map(|l| l.pose.tip()).collect(),
            prev_grounded: loco.legs.iter().map(|l| l.phase.grounded()).collect(),
        }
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
            // Never overstretched: the foot target is within the leg's reach from the hip.
            let reach = loco.rig.legs[i].chain.reach();
            assert!(
                leg.foot.distance(loco.hip(i)) <= reach + 1e-4,
                "t {t}: leg {i} overstretched: {} > {reach} ({:?})",
                leg.foot.distance(loco.hip(i)),
                leg.phase
            );
            // A foot planted on both frames does not move.
            if leg.phase.grounded() && self.prev_grounded[i] {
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
    }
}

fn run(
    gait: GaitMatrix,
    surface: &dyn SurfaceQuery,
    seconds: f32,
    path: &Path,
) -> (Locomotion, Stats) {
    let (p0, f0, u0, _) = path(0.0);
    let mut loco = Locomotion::new(Rig::robot(), gait.clone(), p0, u0, f0, surface);
    let mut stats = Stats::default();
    let mut checker = Checker::new(&loco);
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
            if let Some(e) = report.tilt_error {
                stats.max_tilt_settled = stats.max_tilt_settled.max(e);
            }
        }
    }
    stats.min_leg_steps = per_leg.iter().copied().min().unwrap_or(0);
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
        let (loco, s) = run(gait, &floor, 4.0, &straight(speed, Vec3::Y, Vec3::Z));
        assert!(s.steps >= 12, "{name}: {} steps", s.steps);
        assert!(
            s.min_leg_steps >= 3,
            "{name}: a leg stepped only {} times",
            s.min_leg_steps
        );
        assert!(
            s.max_tilt_settled < 1e-3,
            "{name}: tilt {}",
            s.max_tilt_settled
        );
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
    let (loco, s) = run(GaitMatrix::walk(4), &floor, 2.0, &|_| {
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
    let (loco, s) = run(GaitMatrix::walk(4), &slope, 4.0, &straight(0.4, n, uphill));
    assert!(s.steps >= 10);
    // On a plane the body's up is the plane's normal (the feet polygon lies in it).
    assert!(s.max_tilt_settled < 1e-3, "tilt {}", s.max_tilt_settled);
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
    let (loco, s) = run(GaitMatrix::walk(4), &stairs, 6.0, &path);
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
    let (loco, s) = run(GaitMatrix::walk(4), &corner, 7.0, &corner_path);
    assert!(s.steps >= 16);
    // Mid-transition the footholds are on floor and wall at once and the body turns a quarter
    // turn: bound, half of it (45 degrees; measured 26.6).
    assert!(
        s.max_tilt_settled < 45f32.to_radians(),
        "tilt {}",
        s.max_tilt_settled.to_degrees()
    );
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
    let (loco, s) = run(GaitMatrix::walk(4), &edge, 8.0, &path);
    assert!(s.steps >= 16);
    // Rolling over a 90-degree edge: the body stays within half the turn of its footholds.
    assert!(
        s.max_tilt_settled < 45f32.to_radians(),
        "tilt {}",
        s.max_tilt_settled.to_degrees()
    );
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
            // Falling up: the ground point moves to the ceiling, gravity flipped.
            let k = (t - 1.5) / 0.6;
            (Vec3::new(0.0, 1.2 * k, z), Vec3::Z, Vec3::NEG_Y, true)
        } else {
            (Vec3::new(0.0, 1.2, z), Vec3::Z, Vec3::NEG_Y, false)
        }
    };
    // Run through the air phase and check the tuck.
    let (loco, _) = run(GaitMatrix::walk(4), &room, 1.8, &path);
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
    let (loco, s) = run(GaitMatrix::walk(4), &room, 4.0, &path);
    assert!(loco.body_up().angle_between(Vec3::NEG_Y) < 1e-3);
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
    let mut checker = Checker::new(&loco);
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
struct Lift(std::cell::Cell<f32>);

impl SurfaceQuery for Lift {
    fn closest(&self, p: Vec3, max_distance: f32) -> Option<engine_ik::SurfaceHit> {
        Plane {
            point: Vec3::new(0.0, self.0.get(), 0.0),
            normal: Vec3::Y,
        }
        .closest(p, max_distance)
    }
}

#[test]
fn moving_legs_recheck_their_landing_every_k_frames() {
    for (recheck, lands_on_new) in [(2u32, true), (0, false)] {
        let floor = Lift(std::cell::Cell::new(0.0));
        let mut loco = Locomotion::new(
            Rig::robot(),
            GaitMatrix::walk(4),
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Z,
            &floor,
        );
        loco.recheck_every = recheck;
        let mut raised = false;
        let mut landed = None;
        let mut checker = Checker::new(&loco);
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
            // Raise the floor by 3 cm right after the first step starts.
            if !raised && !r.started.is_empty() {
                floor.0.set(0.03);
                raised = true;
            }
            if raised && landed.is_none() {
                if let Some(l) = loco.legs.iter().find(|l| l.phase == LegPhase::Done) {
                    landed = Some(l.foot.y);
                }
            }
        }
        let y = landed.expect("a step landed");
        if lands_on_new {
            assert!(
                (y - 0.03).abs() < 1e-5,
                "recheck every {recheck}: landed at {y}"
            );
        } else {
            assert!(y.abs() < 1e-5, "no recheck: landed at {y}");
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
        let mut checker = Checker::new(&loco);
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
