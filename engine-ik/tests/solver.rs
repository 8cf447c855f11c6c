//! FABRIK and CCD against known answers, the hard cases, and constraint properties.

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use engine_core::math::{Quat, Vec3};
use engine_ik::{ccd, fabrik, Chain, Joint, Outcome, Pose, SolveOptions, Swing};
use proptest::prelude::*;

fn line(n: usize, len: f32) -> Vec<Vec3> {
    (0..=n).map(|i| Vec3::X * len * i as f32).collect()
}

fn lengths_of(p: &Pose) -> Vec<f32> {
    p.joints.windows(2).map(|w| w[0].distance(w[1])).collect()
}

fn assert_lengths(chain: &Chain, pose: &Pose, tol: f32) {
    for (a, b) in lengths_of(pose).iter().zip(chain.lengths()) {
        assert!((a - b).abs() <= tol * b.max(1.0), "length {a} vs rest {b}");
    }
}

fn opts() -> SolveOptions {
    SolveOptions {
        tolerance: 1e-5,
        max_iterations: 500,
        ..Default::default()
    }
}

#[test]
fn two_bone_hinge_has_the_analytic_elbow() {
    // Rest along +X, base up +Y: the base frame's right is +Y x +X = -Z. Both hinges turn
    // about right; the elbow may only turn positively (clockwise seen from +Z).
    let hinge = |min, max| Joint {
        swing: Swing::Hinge {
            axis: Vec3::X,
            min,
            max,
        },
        twist: (0.0, 0.0),
    };
    let chain =
        Chain::with_joints(line(2, 1.0), vec![hinge(-PI, PI), hinge(0.0, PI)], Vec3::Y).unwrap();
    let mut pose = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    let target = Vec3::new(2f32.sqrt(), 0.0, 0.0);
    let r = fabrik(
        &chain,
        &mut pose,
        Vec3::ZERO,
        Quat::IDENTITY,
        target,
        &opts(),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::Reached, "{r:?}");
    // Law of cosines: the elbow is at 45 degrees, above the line (the elbow bends clockwise).
    let h = 2f32.sqrt() / 2.0;
    assert!(
        pose.joints[1].distance(Vec3::new(h, h, 0.0)) < 1e-4,
        "{:?}",
        pose.joints
    );
    assert!(chain.violation(&pose, Quat::IDENTITY) < 1e-5);
}

#[test]
fn reachable_targets_are_reached_exactly_with_rest_lengths() {
    let chain = Chain::new(line(4, 0.5)).unwrap();
    let mut pose = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    for target in [
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(-0.5, 0.3, 0.8),
        Vec3::new(0.0, -1.9, 0.0),
        Vec3::new(0.1, 0.1, 0.1),
    ] {
        for solver in [fabrik, ccd] {
            let r = solver(
                &chain,
                &mut pose,
                Vec3::ZERO,
                Quat::IDENTITY,
                target,
                &opts(),
            )
            .unwrap();
            assert_eq!(r.outcome, Outcome::Reached, "{target}: {r:?}");
            assert!(pose.tip().distance(target) <= 1e-5);
            assert_eq!(pose.joints[0], Vec3::ZERO);
            assert_lengths(&chain, &pose, 1e-5);
        }
    }
}

#[test]
fn unreachable_targets_straighten_toward_the_target() {
    let chain = Chain::new(vec![
        Vec3::ZERO,
        Vec3::X,
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(1.0, 1.0, 2.0),
    ])
    .unwrap();
    let root = Vec3::new(1.0, 2.0, 3.0);
    let target = root + Vec3::new(10.0, 0.0, 5.0);
    let dir = (target - root).normalize();
    let mut pose = chain.rest_pose(root, Quat::IDENTITY);
    let r = fabrik(&chain, &mut pose, root, Quat::IDENTITY, target, &opts()).unwrap();
    assert_eq!((r.outcome, r.iterations), (Outcome::Unreachable, 1));
    assert!((r.error - (target.distance(root) - 4.0)).abs() < 1e-4);
    let mut along = 0.0;
    for (p, len) in pose.joints.iter().skip(1).zip(chain.lengths()) {
        along += len;
        assert!(p.distance(root + dir * along) < 1e-5);
    }
    // Iterated (the paper's way) and with CCD: converges to the same straight line.
    let o = SolveOptions {
        closed_form_unreachable: false,
        ..opts()
    };
    for solver in [fabrik, ccd] {
        let mut pose = chain.rest_pose(root, Quat::IDENTITY);
        let r = solver(&chain, &mut pose, root, Quat::IDENTITY, target, &o).unwrap();
        assert_eq!(r.outcome, Outcome::Unreachable, "{r:?}");
        assert!(pose.tip().distance(root + dir * 4.0) < 1e-2, "{r:?}");
    }
}

#[test]
fn zero_length_bones_and_coincident_joints() {
    let chain = Chain::new(vec![
        Vec3::ZERO,
        Vec3::ZERO,
        Vec3::X,
        Vec3::X,
        Vec3::new(2.0, 0.0, 0.0),
    ])
    .unwrap();
    assert_eq!(chain.lengths(), [0.0, 1.0, 0.0, 1.0]);
    let mut pose = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    // Every joint on the root: every direction undefined.
    pose.joints.iter_mut().for_each(|p| *p = Vec3::ZERO);
    let target = Vec3::new(0.5, 1.2, -0.4);
    let r = fabrik(
        &chain,
        &mut pose,
        Vec3::ZERO,
        Quat::IDENTITY,
        target,
        &opts(),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::Reached, "{r:?}");
    assert!(pose.joints.iter().all(|p| p.is_finite()));
    assert_lengths(&chain, &pose, 1e-5);
    // A chain of only zero-length bones stays at the root; its error is the distance.
    let dot = Chain::new(vec![Vec3::ONE; 3]).unwrap();
    let mut pose = dot.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    let r = fabrik(
        &dot,
        &mut pose,
        Vec3::ZERO,
        Quat::IDENTITY,
        Vec3::X,
        &opts(),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::Unreachable);
    assert!((r.error - 1.0).abs() < 1e-6 && pose.joints.iter().all(|p| *p == Vec3::ZERO));
}

#[test]
fn target_at_the_root_folds_the_chain() {
    let chain = Chain::new(line(2, 1.0)).unwrap();
    let mut pose = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    let r = fabrik(
        &chain,
        &mut pose,
        Vec3::ZERO,
        Quat::IDENTITY,
        Vec3::ZERO,
        &opts(),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::Reached, "{r:?}");
    assert!(pose.tip().length() <= 1e-5);
    assert_lengths(&chain, &pose, 1e-5);
}

#[test]
fn straight_chain_singularity_bends_toward_the_hint() {
    let chain = Chain::new(line(3, 1.0)).unwrap();
    let target = Vec3::new(1.5, 0.0, 0.0);
    for hint in [Vec3::Z, Vec3::NEG_Y] {
        let mut pose = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
        let o = SolveOptions {
            bend_hint: Some(hint),
            ..opts()
        };
        let r = fabrik(&chain, &mut pose, Vec3::ZERO, Quat::IDENTITY, target, &o).unwrap();
        assert_eq!(r.outcome, Outcome::Reached, "{r:?}");
        assert!(
            pose.joints[1].dot(hint) > 0.1,
            "bent toward {hint}: {:?}",
            pose.joints
        );
    }
}

#[test]
fn lengths_never_drift_over_many_solves() {
    let joints = vec![
        Joint {
            swing: Swing::Cone { angle: 1.2 },
            twist: (0.0, 0.0),
        };
        5
    ];
    let chain = Chain::with_joints(line(5, 0.3), joints, Vec3::Y).unwrap();
    let mut pose = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    let o = SolveOptions::default();
    for k in 0..2000 {
        let t = k as f32 * 0.37;
        let target = Vec3::new(t.sin(), (t * 1.3).cos(), (t * 0.7).sin()) * 1.6;
        fabrik(&chain, &mut pose, Vec3::ZERO, Quat::IDENTITY, target, &o).unwrap();
    }
    assert_lengths(&chain, &pose, 1e-5);
}

#[test]
fn bad_input_is_an_error_or_a_reset_never_nan() {
    let chain = Chain::new(line(2, 1.0)).unwrap();
    let mut pose = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    let before = pose.clone();
    assert!(fabrik(
        &chain,
        &mut pose,
        Vec3::ZERO,
        Quat::IDENTITY,
        Vec3::NAN,
        &opts()
    )
    .is_err());
    assert!(ccd(
        &chain,
        &mut pose,
        Vec3::INFINITY,
        Quat::IDENTITY,
        Vec3::X,
        &opts()
    )
    .is_err());
    assert_eq!(pose, before, "an error leaves the pose alone");
    // A pose holding NaN is reset to the rest pose and solved.
    pose.joints[1] = Vec3::NAN;
    let r = fabrik(
        &chain,
        &mut pose,
        Vec3::ZERO,
        Quat::IDENTITY,
        Vec3::new(1.0, 1.0, 0.0),
        &opts(),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::Reached);
    // A pose of the wrong size is an error.
    let mut short = Pose {
        joints: vec![Vec3::ZERO; 2],
        twists: vec![0.0],
        ups: vec![Vec3::Y],
        dirs: vec![Vec3::X],
    };
    assert!(fabrik(
        &chain,
        &mut short,
        Vec3::ZERO,
        Quat::IDENTITY,
        Vec3::X,
        &opts()
    )
    .is_err());
    // Bad chains are typed errors.
    assert!(Chain::new(vec![Vec3::ZERO]).is_err());
    assert!(Chain::new(vec![Vec3::ZERO, Vec3::NAN]).is_err());
    let bad = Joint {
        swing: Swing::Cone { angle: -1.0 },
        twist: (0.0, 0.0),
    };
    assert!(Chain::with_joints(line(1, 1.0), vec![bad], Vec3::Y).is_err());
}

#[test]
fn tip_twist_is_shared_within_limits() {
    // The tip's roll: free on the last bone, the target up is met exactly.
    let free = Joint {
        swing: Swing::Free,
        twist: (-PI, PI),
    };
    let chain = Chain::with_joints(line(2, 1.0), vec![Joint::default(), free], Vec3::Y).unwrap();
    let mut pose = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    let target = Vec3::new(1.2, 0.8, 0.3);
    let o = SolveOptions {
        tip_up: Some(Vec3::Z),
        ..opts()
    };
    fabrik(&chain, &mut pose, Vec3::ZERO, Quat::IDENTITY, target, &o).unwrap();
    let tip = chain.frames(&pose, Quat::IDENTITY)[1];
    let want = (Vec3::Z - tip.forward * Vec3::Z.dot(tip.forward)).normalize();
    assert!(
        tip.up.angle_between(want) < 2e-3,
        "{}",
        tip.up.angle_between(want)
    );
    // Limited to 0.1 rad per bone: the twists stay inside, whatever is asked.
    let lim = Joint {
        swing: Swing::Free,
        twist: (-0.1, 0.1),
    };
    let chain = Chain::with_joints(line(3, 1.0), vec![lim; 3], Vec3::Y).unwrap();
    let mut pose = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    let o = SolveOptions {
        tip_up: Some(Vec3::NEG_Y),
        ..opts()
    };
    fabrik(
        &chain,
        &mut pose,
        Vec3::ZERO,
        Quat::IDENTITY,
        Vec3::new(2.0, 1.0, 0.5),
        &o,
    )
    .unwrap();
    assert!(
        pose.twists.iter().all(|t| t.abs() <= 0.1 + 1e-6),
        "{:?}",
        pose.twists
    );
    assert!(
        pose.twists.iter().any(|t| t.abs() > 0.09),
        "the limit is used: {:?}",
        pose.twists
    );
    assert!(chain.violation(&pose, Quat::IDENTITY) < 1e-5);
}

/// How far `pose` is outside its joints' limits, written out from the limits' definitions
/// (docs/ik.md) independently of `engine_ik::constrain`, which the solver and
/// `Chain::violation` share: hinge — the bone in the plane normal to the axis (angle off it)
/// and its signed angle from the parent's forward within `min..=max`; cone — the angle from
/// the parent's forward at most `angle`; ellipse — one unit ahead, `(x/tan ax)² + (y/tan ay)²
/// ≤ 1` with `ax`, `ay` the angles toward the side the point is on (reported as that sum − 1);
/// twist within its range. Only the frames (where "forward" and "up" are) come from the chain.
fn independent_violation(chain: &Chain, pose: &Pose, base: Quat) -> f32 {
    let mut parent = chain.base_frame(base);
    let mut worst = 0.0f32;
    for (i, joint) in chain.joints().iter().enumerate() {
        let d = chain.direction(pose, i, base);
        let f = parent.forward;
        let v = match joint.swing {
            Swing::Free => 0.0,
            Swing::Cone { angle } => (d.dot(f).clamp(-1.0, 1.0).acos() - angle).max(0.0),
            Swing::Hinge { axis, min, max } => {
                let a = parent.to_world(axis).normalize();
                let off = d.dot(a).clamp(-1.0, 1.0).asin().abs();
                let fp = (f - a * f.dot(a)).normalize();
                let dp = d - a * d.dot(a);
                let angle = if dp.length() < 1e-6 {
                    0.0
                } else {
                    let dp = dp.normalize();
                    fp.cross(dp).dot(a).atan2(fp.dot(dp))
                };
                off.max(min - angle).max(angle - max).max(0.0)
            }
            Swing::Ellipse {
                up,
                down,
                left,
                right,
            } => {
                let (r, u) = (parent.up.cross(f), parent.up);
                let (x, y, z) = (d.dot(r), d.dot(u), d.dot(f));
                if z <= 1e-6 {
                    // Every angle is below 90°: nothing at or behind the frame's plane is in.
                    1.0
                } else {
                    let ax = if x >= 0.0 { right } else { left };
                    let ay = if y >= 0.0 { up } else { down };
                    ((x / z / ax.tan()).powi(2) + (y / z / ay.tan()).powi(2) - 1.0).max(0.0)
                }
            }
        };
        let (lo, hi) = joint.twist;
        let t = pose.twists[i];
        worst = worst.max(v).max(lo - t).max(t - hi);
        parent = chain.next_frame(&parent, i, d, t, base);
    }
    worst
}

fn swing() -> impl Strategy<Value = Swing> {
    prop_oneof![
        Just(Swing::Free),
        (0.0f32..PI).prop_map(|angle| Swing::Cone { angle }),
        (-PI..PI, 0.0f32..PI, 0usize..3).prop_map(|(min, span, axis)| Swing::Hinge {
            axis: [Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)][axis],
            min,
            max: (min + span).min(PI),
        }),
        (0.05f32..1.5, 0.05f32..1.5, 0.05f32..1.5, 0.05f32..1.5).prop_map(
            |(up, down, left, right)| {
                Swing::Ellipse {
                    up,
                    down,
                    left,
                    right,
                }
            }
        ),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(300)))]
    /// FABRIK never returns a pose that violates a joint's limits, never NaN, never changes a
    /// bone's length, for random chains, limits, bases and targets (reachable or not).
    #[test]
    fn constraints_are_never_violated(
        swings in proptest::collection::vec(swing(), 1..6),
        lengths in proptest::collection::vec(0.0f32..2.0, 6),
        target in (-6.0f32..6.0, -6.0f32..6.0, -6.0f32..6.0),
        yaw in -PI..PI,
        pitch in -FRAC_PI_2..FRAC_PI_2,
    ) {
        let mut rest = vec![Vec3::ZERO];
        for (i, _) in swings.iter().enumerate() {
            let dir = Quat::from_rotation_z(0.3 * i as f32) * Vec3::X;
            let last = *rest.last().unwrap();
            rest.push(last + dir * lengths[i]);
        }
        let joints = swings.iter().map(|&swing| Joint { swing, twist: (0.0, 0.0) }).collect();
        let chain = Chain::with_joints(rest, joints, Vec3::Y).unwrap();
        let base = Quat::from_euler(engine_core::math::EulerRot::YXZ, yaw, pitch, 0.0);
        let root = Vec3::new(0.5, -0.25, 1.0);
        let mut pose = chain.rest_pose(root, base);
        let target = Vec3::new(target.0, target.1, target.2);
        let rest_error = pose.joints.last().unwrap().distance(target);
        let r = fabrik(&chain, &mut pose, root, base, target, &SolveOptions { max_iterations: 50, ..Default::default() }).unwrap();
        prop_assert!(r.error.is_finite());
        prop_assert!(pose.joints.iter().all(|p| p.is_finite()));
        prop_assert!(chain.violation(&pose, base) < 1e-3, "violation {}", chain.violation(&pose, base));
        let v = independent_violation(&chain, &pose, base);
        prop_assert!(v < 2e-3, "independent violation {v}");
        // The report says where the tip is, and when the rest pose is within the limits the
        // solve never leaves the tip farther from the target than it was (found by this
        // check: a hinged chain ended 3.83 from a target the rest pose was 3.39 from; the
        // solver now keeps its best pose).
        let error = pose.joints.last().unwrap().distance(target);
        prop_assert!((error - r.error).abs() <= 1e-4 * (1.0 + error), "{error} vs {}", r.error);
        if independent_violation(&chain, &chain.rest_pose(root, base), base) < 1e-5 {
            prop_assert!(error <= rest_error + 1e-4 * (1.0 + rest_error), "{error} vs rest {rest_error}");
        }
        for (a, b) in lengths_of(&pose).iter().zip(chain.lengths()) {
            prop_assert!((a - b).abs() <= 1e-4 * b.max(1.0));
        }
    }
}

#[test]
fn constraints_change_the_answer_where_they_bind() {
    // A 30-degree cone on the first bone around +X: a target straight up is not reachable by
    // pointing the first bone at it.
    let cone = Joint {
        swing: Swing::Cone {
            angle: FRAC_PI_4 / 1.5,
        },
        twist: (0.0, 0.0),
    };
    let chain = Chain::with_joints(line(2, 1.0), vec![cone, Joint::default()], Vec3::Y).unwrap();
    let mut pose = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    fabrik(
        &chain,
        &mut pose,
        Vec3::ZERO,
        Quat::IDENTITY,
        Vec3::new(0.0, 1.9, 0.0),
        &opts(),
    )
    .unwrap();
    let first = (pose.joints[1] - pose.joints[0]).normalize();
    assert!(first.angle_between(Vec3::X) <= FRAC_PI_4 / 1.5 + 1e-5);
    assert!(chain.violation(&pose, Quat::IDENTITY) < 1e-5);
    assert!(independent_violation(&chain, &pose, Quat::IDENTITY) < 1e-5);
}

#[test]
fn the_independent_limit_check_catches_violations() {
    // Poses that break each kind of limit by a known amount: the check must report it.
    let tilt = |angle: f32| vec![Vec3::ZERO, Vec3::new(angle.cos(), angle.sin(), 0.0)];
    let one = |swing| {
        Chain::with_joints(
            line(1, 1.0),
            vec![Joint {
                swing,
                twist: (0.0, 0.0),
            }],
            Vec3::Y,
        )
        .unwrap()
    };
    let pose_of = |chain: &Chain, joints: Vec<Vec3>| {
        let mut p = chain.rest_pose(Vec3::ZERO, Quat::IDENTITY);
        p.dirs = vec![(joints[1] - joints[0]).normalize()];
        p.joints = joints;
        p
    };
    // 0.5 rad from forward against a 0.3 rad cone: 0.2 rad out.
    let cone = one(Swing::Cone { angle: 0.3 });
    let v = independent_violation(&cone, &pose_of(&cone, tilt(0.5)), Quat::IDENTITY);
    assert!((v - 0.2).abs() < 1e-4, "{v}");
    // A hinge about world Z (the parent frame's -right: frame axes are right, up, forward)
    // from 0 to 0.3 rad: 0.5 rad is 0.2 out; -0.1 is 0.1 out.
    let hinge = one(Swing::Hinge {
        axis: Vec3::NEG_X,
        min: 0.0,
        max: 0.3,
    });
    let h = |a| independent_violation(&hinge, &pose_of(&hinge, tilt(a)), Quat::IDENTITY);
    assert!(
        (h(0.5) - 0.2).abs() < 1e-4 && (h(-0.1) - 0.1).abs() < 1e-4 && h(0.2) < 1e-6,
        "{} {}",
        h(0.5),
        h(-0.1)
    );
    // An ellipse of 0.3 rad up: tan(0.5)/tan(0.3) squared, minus 1.
    let ellipse = one(Swing::Ellipse {
        up: 0.3,
        down: 0.3,
        left: 0.3,
        right: 0.3,
    });
    let v = independent_violation(&ellipse, &pose_of(&ellipse, tilt(0.5)), Quat::IDENTITY);
    let want = (0.5f32.tan() / 0.3f32.tan()).powi(2) - 1.0;
    assert!((v - want).abs() < 1e-3, "{v} vs {want}");
    assert!(independent_violation(&ellipse, &pose_of(&ellipse, tilt(0.2)), Quat::IDENTITY) < 1e-6);
}

/// Cases a property test runs: `default`, or `PROPTEST_CASES` when set (for long runs by hand).
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
fn giving_up_early_keeps_what_reaches_and_stops_what_creeps() {
    // The robot's leg (three bones, hinge limits) with the locomotion's settings, over a grid
    // of targets round its hip: inside its workspace, beyond its limits, beyond its reach.
    let rig = engine_ik::Rig::robot();
    let leg = &rig.legs[0];
    let root = leg.hip();
    let base = Quat::IDENTITY;
    let full = SolveOptions {
        tolerance: 2e-6,
        max_iterations: 128,
        stall: 1e-9,
        bend_hint: Some(Vec3::Y),
        pole: Some(Vec3::Y),
        ..Default::default()
    };
    let early = SolveOptions {
        give_up_early: true,
        ..full
    };
    let reach = leg.chain.reach();
    let (mut reached, mut lost, mut creeping, mut saved, mut worse) =
        (0u32, 0u32, 0u32, 0u32, 0f32);
    for i in 0..9 {
        for j in 0..9 {
            for k in 0..9 {
                let t = root
                    + Vec3::new(i as f32 - 4.0, j as f32 - 4.0, k as f32 - 4.0) * (reach / 3.5);
                let mut a = leg.chain.rest_pose(root, base);
                let mut b = a.clone();
                let ra = fabrik(&leg.chain, &mut a, root, base, t, &full).unwrap();
                let rb = fabrik(&leg.chain, &mut b, root, base, t, &early).unwrap();
                if ra.outcome == Outcome::Reached {
                    reached += 1;
                    // Reached without giving up: the same answer, bit for bit, unless the
                    // early solve stopped (counted, and bounded below).
                    if rb.outcome == Outcome::Reached {
                        assert_eq!(ra, rb);
                        assert_eq!(a, b);
                    } else {
                        lost += 1;
                    }
                } else if ra.outcome == Outcome::MaxIterations {
                    creeping += 1;
                    assert!(rb.iterations <= ra.iterations);
                    saved += ra.iterations - rb.iterations;
                    // What stopping early costs: the distance to the target it left.
                    worse = worse.max(rb.error - ra.error);
                } else {
                    // Stalled or unreachable either way: never later than without.
                    assert!(rb.iterations <= ra.iterations, "{t}");
                }
            }
        }
    }
    println!(
        "reached {reached}, lost by giving up {lost}, creeping {creeping}, iterations saved \
         {saved}, worst extra error {worse} m"
    );
    assert!(reached > 40 && creeping > 0, "{reached} {creeping}");
    // The rate seen after GIVE_UP_AFTER passes cannot foresee a solve that creeps and then
    // converges late (measured: 1 of 44 reached targets, which the full solve reached after
    // 76 passes); the heuristic is kept to a stated tolerance of 5% lost.
    assert!(lost as f32 <= 0.05 * reached as f32, "{lost} of {reached}");
    // The solves that crept to the cap stop as soon as they are judged.
    assert!(
        saved >= creeping * (128 - engine_ik::solve::GIVE_UP_AFTER - 2),
        "{saved} for {creeping}"
    );
}
