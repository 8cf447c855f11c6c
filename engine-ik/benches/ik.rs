//! IK benchmark: `cargo bench -p engine-ik --bench ik`.
//!
//! Reproduces the experiment of Aristidou & Lasenby 2011, Table 1: a chain of 10 unit bones
//! (11 joints, the root fixed), 1,000 random reachable and 1,000 random unreachable targets,
//! every solve from the same straight rest pose, tolerance 0.01; iterations and time to
//! converge for FABRIK and CCD. Then the error after each iteration (plots written to
//! `target/ik-bench/*.png`), µs per solve of the robot's leg, and the per-frame cost of one
//! robot's whole locomotion.

use std::hint::black_box;
use std::time::Instant;

use engine_core::canvas::{Canvas, BLACK};
use engine_core::math::{Quat, Vec2, Vec3};
use engine_ik::surfaces::{Plane, Profile};
use engine_ik::{
    ccd, fabrik, Chain, GaitMatrix, Input, Locomotion, MoveState, Outcome, Rig, SolveOptions,
    SolveReport, SurfaceQuery,
};

type Solver = fn(
    &Chain,
    &mut engine_ik::Pose,
    Vec3,
    Quat,
    Vec3,
    &SolveOptions,
) -> Result<SolveReport, engine_ik::IkError>;

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.f(), self.f(), self.f()) * 2.0 - 1.0;
            if let Some(d) = v.try_normalize().filter(|_| v.length() <= 1.0) {
                return d;
            }
        }
    }
}

const BONES: usize = 10;
const TOL: f32 = 0.01;
/// Where the plots go: the workspace target directory.
const OUT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../target/ik-bench");

fn chain() -> Chain {
    Chain::new((0..=BONES).map(|i| Vec3::Y * i as f32).collect()).unwrap()
}

fn targets(reachable: bool, n: usize, seed: u64) -> Vec<Vec3> {
    let mut r = Rng(seed);
    (0..n)
        .map(|_| {
            let reach = BONES as f32;
            let dist = if reachable {
                reach * 0.95 * r.f().cbrt()
            } else {
                reach * (1.05 + 0.95 * r.f())
            };
            r.dir() * dist
        })
        .collect()
}

struct Row {
    iterations: f64,
    us: f64,
    us_per_iteration: f64,
    reached: f64,
    error: f64,
}

fn run(solver: Solver, targets: &[Vec3], reachable: bool) -> Row {
    let c = chain();
    let opts = SolveOptions {
        tolerance: TOL,
        max_iterations: 10_000,
        // Reachable: iterate until the tolerance (or the cap). Unreachable: converged when an
        // iteration improves the error by under 1% of the tolerance.
        stall: if reachable {
            f32::NEG_INFINITY
        } else {
            TOL * 0.01
        },
        closed_form_unreachable: false,
        ..Default::default()
    };
    let (mut it, mut t, mut ok, mut err) = (0u64, 0.0f64, 0usize, 0.0f64);
    for &target in targets {
        let mut pose = c.rest_pose(Vec3::ZERO, Quat::IDENTITY);
        let start = Instant::now();
        let r = solver(
            &c,
            &mut pose,
            Vec3::ZERO,
            Quat::IDENTITY,
            black_box(target),
            &opts,
        )
        .unwrap();
        t += start.elapsed().as_secs_f64();
        it += r.iterations as u64;
        ok += usize::from(r.outcome == Outcome::Reached);
        // Distance from the best possible tip position (the target, or the point at full
        // reach toward it).
        let best = target.clamp_length_max(c.reach());
        err += pose.tip().distance(best) as f64;
    }
    let n = targets.len() as f64;
    Row {
        iterations: it as f64 / n,
        us: t * 1e6 / n,
        us_per_iteration: t * 1e6 / it.max(1) as f64,
        reached: ok as f64 / n * 100.0,
        error: err / n,
    }
}

/// Mean error after each of the first `k` iterations (continuing one iteration at a time).
fn trace(solver: Solver, targets: &[Vec3], k: usize) -> Vec<f64> {
    let c = chain();
    let one = SolveOptions {
        tolerance: 0.0,
        max_iterations: 1,
        stall: f32::NEG_INFINITY,
        closed_form_unreachable: false,
        ..Default::default()
    };
    let mut sum = vec![0.0f64; k + 1];
    for &target in targets {
        let mut pose = c.rest_pose(Vec3::ZERO, Quat::IDENTITY);
        let best = target.clamp_length_max(c.reach());
        sum[0] += pose.tip().distance(best) as f64;
        for s in sum.iter_mut().skip(1) {
            solver(&c, &mut pose, Vec3::ZERO, Quat::IDENTITY, target, &one).unwrap();
            *s += pose.tip().distance(best).max(1e-7) as f64;
        }
    }
    sum.iter().map(|s| s / targets.len() as f64).collect()
}

/// A named, coloured polyline of (x, y) points.
type Series<'a> = (&'a str, [u8; 3], Vec<(f64, f64)>);

/// A log-y line plot with labelled axes.
fn plot(path: &str, title: &str, x_label: &str, x_max: f64, series: &[Series]) {
    let (w, h) = (720u32, 440u32);
    let (left, right, top, bottom) = (80i64, 20i64, 40i64, 60i64);
    let mut c = Canvas::new(w, h, [255, 255, 255]);
    let (y_lo, y_hi) = (-6.0f64, 1.0f64);
    let px = |x: f64| left as f32 + (x / x_max) as f32 * (w as i64 - left - right) as f32;
    let py = |y: f64| {
        let l = y.max(1e-12).log10().clamp(y_lo, y_hi);
        top as f32 + ((y_hi - l) / (y_hi - y_lo)) as f32 * (h as i64 - top - bottom) as f32
    };
    // Grid and axes.
    for e in (y_lo as i32)..=(y_hi as i32) {
        let y = py(10f64.powi(e));
        c.line(
            Vec2::new(left as f32, y),
            Vec2::new((w as i64 - right) as f32, y),
            [225, 225, 225],
        );
        c.text(8, y as i64 - 3, &format!("1E{e}"), 1, BLACK);
    }
    for k in 0..=5 {
        let x = x_max * k as f64 / 5.0;
        let sx = px(x);
        c.line(
            Vec2::new(sx, top as f32),
            Vec2::new(sx, (h as i64 - bottom) as f32),
            [225, 225, 225],
        );
        let label = if x_max >= 10.0 {
            format!("{x:.0}")
        } else {
            format!("{x:.1}")
        };
        c.text(
            sx as i64 - Canvas::text_width(&label, 1) / 2,
            h as i64 - bottom + 8,
            &label,
            1,
            BLACK,
        );
    }
    c.line(
        Vec2::new(left as f32, top as f32),
        Vec2::new(left as f32, (h as i64 - bottom) as f32),
        BLACK,
    );
    c.line(
        Vec2::new(left as f32, (h as i64 - bottom) as f32),
        Vec2::new((w as i64 - right) as f32, (h as i64 - bottom) as f32),
        BLACK,
    );
    c.text(left, 12, title, 2, BLACK);
    c.text(
        w as i64 / 2 - Canvas::text_width(x_label, 1) / 2,
        h as i64 - 24,
        x_label,
        1,
        BLACK,
    );
    c.text(8, top - 14, "MEAN ERROR", 1, BLACK);
    for (k, (name, colour, pts)) in series.iter().enumerate() {
        for p in pts.windows(2) {
            if p[1].0 > x_max {
                break;
            }
            c.thick_line(
                Vec2::new(px(p[0].0), py(p[0].1)),
                Vec2::new(px(p[1].0), py(p[1].1)),
                2.0,
                *colour,
            );
        }
        let ly = top + 10 + 16 * k as i64;
        c.fill_rect(w as i64 - 200, ly, w as i64 - 180, ly + 4, *colour);
        c.text(w as i64 - 172, ly - 2, name, 1, BLACK);
    }
    c.save_png(path).unwrap();
}

fn main() {
    // `cargo bench -p engine-ik --bench ik -- locomotion`: only the locomotion table.
    if std::env::args().any(|a| a == "locomotion") {
        locomotion();
        return;
    }
    std::fs::create_dir_all(OUT).ok();
    let reach = targets(true, 1000, 1);
    let unreach = targets(false, 1000, 2);
    println!("## Table 1: 10 unit bones, tolerance {TOL}, 1,000 targets each, from a straight rest pose\n");
    println!("| solver | targets | iterations (mean) | µs per solve | µs per iteration | reached | mean error |");
    println!("|---|---|---:|---:|---:|---:|---:|");
    let mut per_iter = [0.0f64; 2];
    for (k, (name, solver)) in [("FABRIK", fabrik as Solver), ("CCD", ccd as Solver)]
        .into_iter()
        .enumerate()
    {
        for (label, ts, reachable) in [
            ("reachable", &reach, true),
            ("unreachable", &unreach, false),
        ] {
            let r = run(solver, ts, reachable);
            if reachable {
                per_iter[k] = r.us_per_iteration;
            }
            println!(
                "| {name} | {label} | {:.2} | {:.2} | {:.3} | {:.1}% | {:.2e} |",
                r.iterations, r.us, r.us_per_iteration, r.reached, r.error
            );
        }
    }
    // Our production path for unreachable targets (closed form).
    let c = chain();
    let t = Instant::now();
    for &target in &unreach {
        let mut pose = c.rest_pose(Vec3::ZERO, Quat::IDENTITY);
        black_box(
            fabrik(
                &c,
                &mut pose,
                Vec3::ZERO,
                Quat::IDENTITY,
                target,
                &SolveOptions::default(),
            )
            .unwrap(),
        );
    }
    println!(
        "\nFABRIK with the closed form for unreachable targets (the default): 1 iteration, {:.2} µs per solve, exact.",
        t.elapsed().as_secs_f64() * 1e6 / unreach.len() as f64
    );

    // Error against iterations and against time.
    let k = 60;
    let f_r = trace(fabrik, &reach[..200], k);
    let c_r = trace(ccd, &reach[..200], k);
    let f_u = trace(fabrik, &unreach[..200], k);
    let c_u = trace(ccd, &unreach[..200], k);
    let it = |v: &[f64]| {
        v.iter()
            .enumerate()
            .map(|(i, e)| (i as f64, *e))
            .collect::<Vec<_>>()
    };
    plot(
        &format!("{OUT}/error-vs-iterations.png"),
        "IK: MEAN ERROR VS ITERATIONS (10 BONES)",
        "ITERATIONS",
        k as f64,
        &[
            ("FABRIK REACHABLE", [200, 40, 40], it(&f_r)),
            ("CCD REACHABLE", [40, 80, 200], it(&c_r)),
            ("FABRIK UNREACHABLE", [240, 150, 60], it(&f_u)),
            ("CCD UNREACHABLE", [60, 170, 220], it(&c_u)),
        ],
    );
    let us = |v: &[f64], per: f64| {
        v.iter()
            .enumerate()
            .map(|(i, e)| (i as f64 * per, *e))
            .collect::<Vec<_>>()
    };
    let t_max = (k as f64 * per_iter[0].max(per_iter[1])).ceil();
    plot(
        &format!("{OUT}/error-vs-time.png"),
        "IK: MEAN ERROR VS TIME (10 BONES)",
        "MICROSECONDS",
        t_max,
        &[
            ("FABRIK REACHABLE", [200, 40, 40], us(&f_r, per_iter[0])),
            ("CCD REACHABLE", [40, 80, 200], us(&c_r, per_iter[1])),
            ("FABRIK UNREACHABLE", [240, 150, 60], us(&f_u, per_iter[0])),
            ("CCD UNREACHABLE", [60, 170, 220], us(&c_u, per_iter[1])),
        ],
    );
    println!("\nMean error after k iterations (reachable): FABRIK {:.2e} @5 {:.2e} @10 {:.2e} @20; CCD {:.2e} @5 {:.2e} @10 {:.2e} @20", f_r[5], f_r[10], f_r[20], c_r[5], c_r[10], c_r[20]);
    println!("Plots: {OUT}/error-vs-iterations.png, {OUT}/error-vs-time.png");

    sensitivity(&reach, &unreach);
    robot_leg();
    locomotion();
}

/// A protocol variant: name, targets, reachable, start pose, tolerance, stall threshold.
type Variant<'a> = (&'a str, &'a [Vec3], bool, Start, f32, f32);

/// Where a solve starts.
#[derive(Clone, Copy)]
enum Start {
    /// The straight rest pose (the base protocol).
    Straight,
    /// Every bone in a random direction (seeded; the same poses for both solvers).
    Random,
    /// The previous target's solution (the first from straight).
    Warm,
}

fn random_pose(c: &Chain, r: &mut Rng) -> engine_ik::Pose {
    let mut pose = c.rest_pose(Vec3::ZERO, Quat::IDENTITY);
    for i in 0..BONES {
        let d = r.dir();
        pose.joints[i + 1] = pose.joints[i] + d;
        pose.dirs[i] = d;
    }
    pose
}

/// Iterations (mean), µs per solve (median of 5 timed runs after one warm-up, with min and
/// max) and mean error of one solver under one protocol variant.
fn variant(
    solver: Solver,
    targets: &[Vec3],
    reachable: bool,
    start: Start,
    tolerance: f32,
    stall: f32,
) -> (f64, [f64; 3], f64) {
    let c = chain();
    let opts = SolveOptions {
        tolerance,
        max_iterations: 10_000,
        stall: if reachable { f32::NEG_INFINITY } else { stall },
        closed_form_unreachable: false,
        ..Default::default()
    };
    let once = || {
        let mut r = Rng(99);
        let mut prev = c.rest_pose(Vec3::ZERO, Quat::IDENTITY);
        let (mut it, mut err) = (0u64, 0.0f64);
        let t = Instant::now();
        for &target in targets {
            let mut pose = match start {
                Start::Straight => c.rest_pose(Vec3::ZERO, Quat::IDENTITY),
                Start::Random => random_pose(&c, &mut r),
                Start::Warm => prev.clone(),
            };
            let rep = solver(
                &c,
                &mut pose,
                Vec3::ZERO,
                Quat::IDENTITY,
                black_box(target),
                &opts,
            )
            .unwrap();
            it += rep.iterations as u64;
            err += pose.tip().distance(target.clamp_length_max(c.reach())) as f64;
            prev = pose;
        }
        (t.elapsed().as_secs_f64(), it, err)
    };
    once();
    let mut times = Vec::new();
    let mut last = (0u64, 0.0f64);
    for _ in 0..5 {
        let (t, it, err) = once();
        times.push(t * 1e6 / targets.len() as f64);
        last = (it, err);
    }
    times.sort_by(f64::total_cmp);
    let n = targets.len() as f64;
    (
        last.0 as f64 / n,
        [times[2], times[0], times[4]],
        last.1 / n,
    )
}

/// How much the Table 1 numbers depend on the protocol's choices: each row changes one
/// choice from the base (straight start, 95% ball, tolerance 1e-2, unreachable stall 1% of
/// the tolerance).
fn sensitivity(reach: &[Vec3], unreach: &[Vec3]) {
    println!("\n## Sensitivity of the Table 1 protocol (our choices), 1,000 targets each\n");
    println!("| variant | FABRIK iterations | FABRIK µs per solve, median [min–max] | FABRIK mean error | CCD iterations | CCD µs per solve, median [min–max] | CCD mean error | CCD ÷ FABRIK iterations |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    let ball = |f: f32| -> Vec<Vec3> {
        let mut r = Rng(7);
        (0..1000)
            .map(|_| r.dir() * BONES as f32 * f * r.f().cbrt())
            .collect()
    };
    let ball50 = ball(0.5);
    let ball99 = ball(0.99);
    let rows: Vec<Variant> = vec![
        ("reachable, base", reach, true, Start::Straight, TOL, 0.0),
        (
            "reachable, tolerance 1e-3",
            reach,
            true,
            Start::Straight,
            1e-3,
            0.0,
        ),
        (
            "reachable, tolerance 1e-4",
            reach,
            true,
            Start::Straight,
            1e-4,
            0.0,
        ),
        (
            "reachable, random start pose",
            reach,
            true,
            Start::Random,
            TOL,
            0.0,
        ),
        (
            "reachable, warm start (previous solution)",
            reach,
            true,
            Start::Warm,
            TOL,
            0.0,
        ),
        (
            "reachable, ball 50% of reach",
            &ball50,
            true,
            Start::Straight,
            TOL,
            0.0,
        ),
        (
            "reachable, ball 99% of reach",
            &ball99,
            true,
            Start::Straight,
            TOL,
            0.0,
        ),
        (
            "unreachable, base (stall 1e-4)",
            unreach,
            false,
            Start::Straight,
            TOL,
            TOL * 0.01,
        ),
        (
            "unreachable, stall 1e-2",
            unreach,
            false,
            Start::Straight,
            TOL,
            1e-2,
        ),
        (
            "unreachable, stall 1e-6",
            unreach,
            false,
            Start::Straight,
            TOL,
            1e-6,
        ),
        (
            "unreachable, random start pose",
            unreach,
            false,
            Start::Random,
            TOL,
            TOL * 0.01,
        ),
        (
            "unreachable, warm start",
            unreach,
            false,
            Start::Warm,
            TOL,
            TOL * 0.01,
        ),
    ];
    for (name, ts, reachable, start, tol, stall) in rows {
        let f = variant(fabrik, ts, reachable, start, tol, stall);
        let c = variant(ccd, ts, reachable, start, tol, stall);
        let us = |t: [f64; 3]| format!("{:.2} [{:.2}–{:.2}]", t[0], t[1], t[2]);
        println!(
            "| {name} | {:.2} | {} | {:.2e} | {:.2} | {} | {:.2e} | {:.1} |",
            f.0,
            us(f.1),
            f.2,
            c.0,
            us(c.1),
            c.2,
            c.0 / f.0.max(1e-9)
        );
    }
}

/// µs per solve of one robot leg (hip ellipse + two knee hinges, pole plane) to random feet
/// within 1-8 cm of where the foot was (a frame's motion), warm-started, and from the rest
/// pose to random reachable targets; with the final error.
fn robot_leg() {
    let rig = Rig::robot();
    let leg = &rig.legs[0];
    let c = &leg.chain;
    let base = Quat::IDENTITY;
    let root = c.rest()[0];
    let opts = SolveOptions {
        tolerance: 2e-6,
        max_iterations: 128,
        stall: 1e-9,
        pole: Some(Vec3::Y),
        bend_hint: Some(Vec3::Y),
        ..Default::default()
    };
    let mut r = Rng(7);
    println!("\n## Robot leg (3 bones: hip ellipse, two knee hinges)\n");
    println!("| case | solves | µs per solve | iterations (mean) | max error (m) | reached |");
    println!("|---|---:|---:|---:|---:|---:|");
    for (name, warm) in [
        ("warm start, foot moved 1-8 cm", true),
        ("cold start from rest, random foot", false),
    ] {
        let n = 5000;
        let mut pose = c.rest_pose(root, base);
        let mut foot = leg.rest_foot;
        let (mut t, mut it, mut worst, mut ok) = (0.0f64, 0u64, 0.0f32, 0usize);
        for _ in 0..n {
            let target = if warm {
                let next = foot + r.dir() * (0.01 + 0.07 * r.f());
                // Keep the walk near the rest foot.
                leg.rest_foot + (next - leg.rest_foot).clamp_length_max(0.08)
            } else {
                leg.rest_foot + r.dir() * 0.08 * r.f().cbrt()
            };
            foot = target;
            if !warm {
                pose = c.rest_pose(root, base);
            }
            let start = Instant::now();
            let rep = fabrik(c, &mut pose, root, base, black_box(target), &opts).unwrap();
            t += start.elapsed().as_secs_f64();
            it += rep.iterations as u64;
            worst = worst.max(rep.error);
            ok += usize::from(rep.outcome == Outcome::Reached);
        }
        println!(
            "| {name} | {n} | {:.2} | {:.1} | {:.1e} | {:.1}% |",
            t * 1e6 / n as f64,
            it as f64 / n as f64,
            worst,
            ok as f64 / n as f64 * 100.0
        );
    }
}

/// A named surface and the body's path over it (ground point, forward, up at time t).
type Scenario<'a> = (
    &'a str,
    &'a dyn SurfaceQuery,
    &'a dyn Fn(f32) -> (Vec3, Vec3, Vec3),
);

/// Per-frame cost of one robot's whole locomotion (4 legs: stepping logic, surface queries,
/// clearance, IK), walking on flat ground and over a convex edge: 7 runs of 480 frames after
/// one warm-up run; medians of the runs' mean and worst frame with their ranges, and what the
/// runs reached: the largest planted-foot IK residual and the least clearance of the body and
/// of the legs (hips, knees, bones) from the surface, measured through the exact analytic
/// surfaces.
fn locomotion() {
    println!("\n## Locomotion, one robot, 60 Hz\n");
    println!("| scenario | frames × runs | µs per frame, mean (median [min–max] of runs) | µs, worst frame (median [min–max]) | max planted residual (m) | least body clearance (m) | least leg clearance (m) |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let floor = Plane {
        point: Vec3::ZERO,
        normal: Vec3::Y,
    };
    let edge = Profile::edge();
    let dt = 1.0 / 60.0;
    let flat_path = |t: f32| (Vec3::Z * 0.5 * t, Vec3::Z, Vec3::Y);
    let edge_path = |t: f32| {
        let s = 0.3 * t - 1.0;
        if s < 0.0 {
            (Vec3::new(s, 0.0, 0.0), Vec3::X, Vec3::Y)
        } else {
            let a = (s / 0.2).min(std::f32::consts::FRAC_PI_2);
            let along = (s - 0.2 * std::f32::consts::FRAC_PI_2).max(0.0);
            (
                Vec3::new(0.0, -along, 0.0),
                Vec3::new(a.cos(), -a.sin(), 0.0),
                Vec3::new(a.sin(), a.cos(), 0.0),
            )
        }
    };
    let scenarios: [Scenario; 2] = [
        ("walking on flat ground, 0.5 m/s", &floor, &flat_path),
        ("over a 90° convex edge, 0.3 m/s", &edge, &edge_path),
    ];
    let frames = 480;
    for (name, surface, path) in scenarios {
        let mut means = Vec::new();
        let mut worsts = Vec::new();
        let (mut residual, mut body, mut legs) = (0.0f32, f32::INFINITY, f32::INFINITY);
        for run in 0..8 {
            let (p0, f0, u0) = path(0.0);
            let mut loco = Locomotion::new(Rig::robot(), GaitMatrix::walk(4), p0, u0, f0, surface);
            let (mut total, mut worst) = (0.0f64, 0.0f64);
            for k in 1..=frames {
                let (position, forward, up) = path(k as f32 * dt);
                let start = Instant::now();
                black_box(loco.update(
                    dt,
                    Input {
                        position,
                        forward,
                        up,
                        state: MoveState::Walk,
                        airborne: false,
                    },
                    surface,
                ));
                let e = start.elapsed().as_secs_f64() * 1e6;
                total += e;
                worst = worst.max(e);
                for (i, leg) in loco.legs.iter().enumerate() {
                    if leg.phase.grounded() {
                        residual = residual.max(leg.report.error);
                    }
                    legs = legs.min(loco.leg_clearance(i, surface));
                }
                body = body.min(loco.body_clearance(surface));
            }
            // The first run warms caches and the branch predictor up; it is not counted.
            if run > 0 {
                means.push(total / frames as f64);
                worsts.push(worst);
            }
        }
        let stat = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            format!("{:.1} [{:.1}–{:.1}]", v[v.len() / 2], v[0], v[v.len() - 1])
        };
        // Nothing within the clearance queries' reach (6 cm past a body sphere, 5 cm past a
        // joint ball) reads as infinite.
        let gap = |v: f32, far: &str| {
            if v.is_finite() {
                format!("{v:.4}")
            } else {
                far.to_string()
            }
        };
        println!(
            "| {name} | {frames} × {} | {} | {} | {residual:.1e} | {} | {} |",
            means.len(),
            stat(&mut means),
            stat(&mut worsts),
            gap(body, "> 0.06"),
            gap(legs, "> 0.05"),
        );
    }
}
