//! `game play-bench`: what a frame of level 1 costs on the CPU, by part, over the committed
//! replay (docs/benchmarks.md, "The game's frame"). Two phases, each run `runs` times after a
//! warm-up run:
//! 1. the simulation alone, every step: streaming, world (player, generators, crates,
//!    markers), locomotion (camera rig and IK); median, 99th percentile and max per run;
//! 2. with rendering at `size` offscreen, a frame every `every` steps: the presenter (scenes,
//!    crates, glow, robot pose), the renderer's CPU submission (draw list, graph, recording)
//!    and the whole frame's wall time (waiting for the GPU and reading the image back).
//!
//! The table gives the median of the runs' medians and the range of the runs.

use std::path::Path;
use std::time::Instant;

use engine_render::vk::{ContextOptions, GpuContext};
use engine_render::{FrameSettings, Renderer, RendererOptions};

use crate::replay::{sim_of, Replay};

/// Median, 99th percentile and max of `v` (sorted in place).
fn stats(v: &mut [f64]) -> (f64, f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    (v[n / 2], v[(n * 99 / 100).min(n - 1)], v[n - 1])
}

/// The median of the runs and their range, as "m (lo–hi)".
fn summary(runs: &[f64]) -> String {
    let mut r = runs.to_vec();
    r.sort_by(|a, b| a.total_cmp(b));
    if r.is_empty() {
        return "-".into();
    }
    format!("{:.3} ({:.3}–{:.3})", r[r.len() / 2], r[0], r[r.len() - 1])
}

pub fn run(
    replay_path: &Path,
    runs: u32,
    size: (u32, u32),
    every: u64,
    profile: &str,
) -> Result<(), String> {
    let replay = Replay::load(replay_path)?;
    let inputs: Vec<_> = replay.each().collect();
    let runs = runs.max(1);
    // Phase 1: the simulation alone.
    let mut rows: Vec<[Vec<f64>; 4]> = Vec::new();
    // Steps over the 1 ms budget, per run: as measured, and without the streamer's waits for
    // loads that were due (in real time they are done long before; here the steps run back
    // to back).
    let mut over: Vec<f64> = Vec::new();
    let mut over_working: Vec<f64> = Vec::new();
    let mut waits: Vec<f64> = Vec::new();
    for run in 0..=runs {
        let mut sim = sim_of(&replay, replay_path, None)?;
        let (mut st, mut wo, mut lo, mut to) = (vec![], vec![], vec![], vec![]);
        let (mut working, mut waited) = (vec![], 0.0);
        for i in &inputs {
            let t = Instant::now();
            sim.step(i);
            let ms = t.elapsed().as_secs_f64() * 1e3;
            to.push(ms);
            working.push(ms - sim.times.stream_wait_ms);
            waited += sim.times.stream_wait_ms;
            st.push(sim.times.stream_ms);
            wo.push(sim.times.world_ms);
            lo.push(sim.times.locomotion_ms);
        }
        if !sim.completed {
            return Err("the replay did not complete its level".into());
        }
        if run > 0 {
            over.push(to.iter().filter(|&&t| t > 1.0).count() as f64);
            over_working.push(working.iter().filter(|&&t| t > 1.0).count() as f64);
            waits.push(waited);
            let s = [&mut st, &mut wo, &mut lo, &mut to].map(|v| stats(v));
            rows.push(s.map(|(m, p, x)| vec![m, p, x]));
        }
        eprintln!("play-bench: simulation run {run} of {runs} done");
    }
    println!(
        "simulation of {} steps ({} runs after a warm-up), ms per step: median of runs (range)",
        inputs.len(),
        runs
    );
    println!("| part | median | p99 | max |");
    println!("|---|---|---|---|");
    for (k, name) in ["streaming", "world", "locomotion", "whole step"]
        .iter()
        .enumerate()
    {
        let col = |c: usize| summary(&rows.iter().map(|r| r[k][c]).collect::<Vec<_>>());
        println!("| {name} | {} | {} | {} |", col(0), col(1), col(2));
    }
    println!(
        "steps over 1 ms: {} of {} a run (median of runs, range); without the streamer's waits \
         for due loads ({} ms a run; at 60 steps a second level 1's loads finish before they are \
         due): {}",
        summary(&over),
        inputs.len(),
        summary(&waits),
        summary(&over_working),
    );

    // Phase 2: with rendering.
    let p = crate::render::profile_named(profile)?;
    let ctx = GpuContext::new(&ContextOptions {
        device_name: std::env::var("ALONE_GPU").ok(),
        ..Default::default()
    })
    .map_err(|e| e.to_string())?;
    let settings = FrameSettings {
        width: size.0,
        height: size.1,
        background: crate::render::BACKGROUND,
        sky: Some(engine_render::Sky::Gradient(crate::render::SKY)),
        read_hdr: false,
        ..Default::default()
    };
    let aspect = size.0 as f32 / size.1.max(1) as f32;
    let every = every.max(1);
    let mut frame_rows: Vec<[f64; 4]> = Vec::new();
    for run in 0..=runs {
        let mut renderer =
            Renderer::empty(&ctx, p, RendererOptions::default()).map_err(|e| e.to_string())?;
        let render = Some((renderer.config().clone(), renderer.kinds().clone()));
        let mut sim = sim_of(&replay, replay_path, render)?;
        let mut presenter = crate::present::Presenter::new(&mut renderer)?;
        presenter.sync(&mut sim, &mut renderer, true)?;
        renderer.finish_pipelines();
        let (mut sim_ms, mut present, mut submit, mut wall) = (vec![], vec![], vec![], vec![]);
        for (k, i) in inputs.iter().enumerate() {
            let t = Instant::now();
            sim.step(i);
            let step = t.elapsed().as_secs_f64() * 1e3;
            if (k as u64 + 1) % every != 0 {
                continue;
            }
            let t = Instant::now();
            presenter.sync(&mut sim, &mut renderer, false)?;
            let camera = crate::present::follow_camera(&sim, aspect);
            renderer.gizmos.after_fx =
                crate::present::hud_lines(&crate::present::hud_text(&sim), &camera);
            let world = presenter.world(&sim, &mut renderer, 1.0)?;
            let presented = t.elapsed().as_secs_f64() * 1e3;
            let t = Instant::now();
            let settings = FrameSettings {
                time: crate::present::clock(&sim, 1.0),
                ..settings
            };
            let f = renderer
                .render_world(&world, &camera, &settings)
                .map_err(|e| e.to_string())?;
            let w = t.elapsed().as_secs_f64() * 1e3;
            sim_ms.push(step);
            present.push(presented);
            submit.push(f.stats.cpu_ms);
            wall.push(step + presented + w);
        }
        if run > 0 {
            frame_rows
                .push([&mut sim_ms, &mut present, &mut submit, &mut wall].map(|v| stats(v).0));
        }
        eprintln!("play-bench: rendered run {run} of {runs} done");
    }
    println!(
        "\nframes at {}x{} ({} profile, every {every}th step: {} frames a run), ms per frame: median of runs (range)",
        size.0,
        size.1,
        p.name(),
        inputs.len() as u64 / every
    );
    println!("| part | median |");
    println!("|---|---|");
    for (k, name) in [
        "simulation step",
        "presenter (scenes, crates, glow, robot pose, HUD)",
        "render submission (CPU: draw list, graph, recording)",
        "whole frame (wall, GPU wait and readback included)",
    ]
    .iter()
    .enumerate()
    {
        let col: Vec<f64> = frame_rows.iter().map(|r| r[k]).collect();
        println!("| {name} | {} |", summary(&col));
    }
    Ok(())
}
