//! Background loading of a level's scenes. A [`Streamer`] reads, parses (images decoded) and
//! prepares scenes on worker threads — `prepare` is the caller's work for a parsed scene (the
//! game builds the environment BVH and the renderer's CPU-side upload data there) — and moves
//! each through the states `Queued → Loading → Ready → Active → Unloading → Unloaded`, with
//! progress by stage. A load no longer wanted is cancelled (dropped between stages, never
//! activated); a failed load reports a typed error naming the file and leaves the other scenes
//! alone.
//!
//! Determinism: with [`Timing::Frames`] a load requested at frame `f` becomes ready exactly at
//! frame `f + n` (the streamer waits for the worker at that frame if it is not done), so the same
//! level and inputs give the same states whatever the threads do; with zero workers loads run
//! on the calling thread in `update`.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use crate::level::{LevelError, LevelManifest};
use crate::scene::{Scene, SceneAsset};

/// What a loading scene is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Read,
    /// glTF parsing, accessor reading and image decoding.
    Parse,
    /// The caller's `prepare` (BVH, upload data).
    Prepare,
}

#[derive(Debug, Clone, PartialEq)]
pub enum SceneState {
    Unloaded,
    Queued,
    Loading(Stage),
    /// Loaded and prepared; `take_ready` hands it to the caller.
    Ready,
    /// The caller has it.
    Active,
    /// Asked to unload while active: the caller frees it (`take_unloading`), then calls
    /// `finished_unload`.
    Unloading,
    Failed(LevelError),
}

/// Milliseconds per stage of one load, and the file's size.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimes {
    pub read_ms: f64,
    pub parse_ms: f64,
    pub prepare_ms: f64,
    pub bytes: u64,
}

/// What happened during an update, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    Queued(String),
    Ready(String),
    Failed(String),
    Cancelled(String),
    Unloaded(String),
}

/// When a finished load becomes ready.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timing {
    /// At the first update after the worker finishes.
    AsSoonAsDone,
    /// Exactly this many updates after the request (waiting for the worker then if needed).
    Frames(u64),
}

/// A scene handed to the caller.
pub struct Loaded<P> {
    pub name: String,
    pub asset: Arc<SceneAsset>,
    pub payload: P,
    pub times: StageTimes,
}

/// The caller's work on a parsed scene, run on a worker.
pub type Prepare<P> = Arc<dyn Fn(&SceneAsset, &Scene) -> Result<P, String> + Send + Sync>;

/// What the caller adds to a parsed file before `prepare`, run on the worker with the file's
/// path: a game attaches the level's baked light (engine-bake reads `<stem>.bake.json`;
/// engine-core knows nothing of it). An error fails the load.
pub type Attach =
    Arc<dyn Fn(&mut SceneAsset, &std::path::Path) -> Result<(), String> + Send + Sync>;

type Outcome<P> = Result<(Arc<SceneAsset>, P, StageTimes), LevelError>;

struct Job {
    index: usize,
    /// Distinguishes a re-request from a cancelled earlier one.
    generation: u64,
    name: String,
    path: PathBuf,
    cancel: Arc<AtomicBool>,
    stage: Arc<AtomicU8>,
}

struct Pending<P> {
    generation: u64,
    requested: u64,
    cancel: Arc<AtomicBool>,
    stage: Arc<AtomicU8>,
    result: Option<Outcome<P>>,
}

struct Slot<P> {
    state: SceneState,
    pending: Option<Pending<P>>,
    ready: Option<(Arc<SceneAsset>, P, StageTimes)>,
}

pub struct Streamer<P: Send + 'static> {
    manifest: LevelManifest,
    slots: Vec<Slot<P>>,
    frame: u64,
    timing: Timing,
    prepare: Prepare<P>,
    attach: Option<Attach>,
    jobs: Option<Sender<Job>>,
    done: Receiver<(usize, u64, Outcome<P>)>,
    done_tx: Sender<(usize, u64, Outcome<P>)>,
    generation: u64,
    workers: Vec<std::thread::JoinHandle<()>>,
    /// Loads requested while no worker is running them yet (zero workers: run in `update`).
    inline: VecDeque<Job>,
    events: Vec<Event>,
    /// How long the last `update` waited for loads that were due but not done.
    waited: std::time::Duration,
}

fn run_job<P>(job: &Job, prepare: &Prepare<P>, attach: Option<&Attach>) -> Option<Outcome<P>> {
    let file = job.path.display().to_string();
    let err = |message: String| LevelError::Load {
        file: file.clone(),
        scene: job.name.clone(),
        message,
    };
    let cancelled = || job.cancel.load(Ordering::Relaxed);
    let mut times = StageTimes::default();
    job.stage.store(0, Ordering::Relaxed);
    let t = Instant::now();
    let bytes = match std::fs::read(&job.path) {
        Ok(b) => b,
        Err(e) => return Some(Err(err(e.to_string()))),
    };
    times.read_ms = t.elapsed().as_secs_f64() * 1e3;
    times.bytes = bytes.len() as u64;
    if cancelled() {
        return None;
    }
    job.stage.store(1, Ordering::Relaxed);
    let t = Instant::now();
    let identity = job
        .path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let base = job.path.parent().map(|p| {
        if p.as_os_str().is_empty() {
            std::path::Path::new(".")
        } else {
            p
        }
    });
    let mut asset = match crate::gltf::load_slice(&bytes, base, &identity) {
        Ok(a) => a,
        Err(e) => return Some(Err(err(e.to_string()))),
    };
    if let Some(attach) = attach {
        if let Err(e) = attach(&mut asset, &job.path) {
            return Some(Err(err(e)));
        }
    }
    times.parse_ms = t.elapsed().as_secs_f64() * 1e3;
    if asset.main_scene().is_none() {
        return Some(Err(err("the file has no scene".into())));
    }
    if cancelled() {
        return None;
    }
    job.stage.store(2, Ordering::Relaxed);
    let t = Instant::now();
    let payload = match prepare(&asset, asset.main_scene().expect("checked")) {
        Ok(p) => p,
        Err(e) => return Some(Err(err(e))),
    };
    times.prepare_ms = t.elapsed().as_secs_f64() * 1e3;
    Some(Ok((Arc::new(asset), payload, times)))
}

impl<P: Send + 'static> Streamer<P> {
    /// A streamer for `manifest`'s scenes with `workers` threads (0: loads run in `update`).
    pub fn new(
        manifest: LevelManifest,
        prepare: Prepare<P>,
        workers: usize,
        timing: Timing,
    ) -> Streamer<P> {
        Self::with_attach(manifest, None, prepare, workers, timing)
    }

    /// [`Streamer::new`] with `attach` run on each parsed file before `prepare`.
    pub fn with_attach(
        manifest: LevelManifest,
        attach: Option<Attach>,
        prepare: Prepare<P>,
        workers: usize,
        timing: Timing,
    ) -> Streamer<P> {
        let (done_tx, done) = channel();
        let mut s = Streamer {
            slots: manifest
                .scenes
                .iter()
                .map(|_| Slot {
                    state: SceneState::Unloaded,
                    pending: None,
                    ready: None,
                })
                .collect(),
            manifest,
            frame: 0,
            timing,
            prepare,
            attach,
            jobs: None,
            done,
            done_tx,
            generation: 0,
            workers: Vec::new(),
            inline: VecDeque::new(),
            events: Vec::new(),
            waited: std::time::Duration::ZERO,
        };
        if workers > 0 {
            let (tx, rx) = channel::<Job>();
            let rx = Arc::new(Mutex::new(rx));
            for _ in 0..workers {
                let rx = rx.clone();
                let done = s.done_tx.clone();
                let prepare = s.prepare.clone();
                let attach = s.attach.clone();
                s.workers.push(std::thread::spawn(move || loop {
                    let job = match rx.lock() {
                        Ok(r) => match r.recv() {
                            Ok(j) => j,
                            Err(_) => return,
                        },
                        Err(_) => return,
                    };
                    // A cancelled load sends nothing: its scene no longer waits for it.
                    if let Some(outcome) = run_job(&job, &prepare, attach.as_ref()) {
                        let _ = done.send((job.index, job.generation, outcome));
                    }
                }));
            }
            s.jobs = Some(tx);
        }
        s
    }

    pub fn manifest(&self) -> &LevelManifest {
        &self.manifest
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.manifest.scenes.iter().position(|s| s.name == name)
    }

    /// The state of scene `name` (None: the level has no such scene).
    pub fn state(&self, name: &str) -> Option<&SceneState> {
        self.index(name).map(|i| &self.slots[i].state)
    }

    /// 0 queued, 1/3 reading done, 2/3 parsed, 1 ready or active.
    pub fn progress(&self, name: &str) -> Option<f32> {
        let i = self.index(name)?;
        Some(match &self.slots[i].state {
            SceneState::Queued => 0.0,
            SceneState::Loading(_) => {
                let stage = self.slots[i]
                    .pending
                    .as_ref()
                    .map_or(0, |p| p.stage.load(Ordering::Relaxed));
                stage as f32 / 3.0
            }
            SceneState::Ready | SceneState::Active => 1.0,
            _ => 0.0,
        })
    }

    /// The updates so far.
    pub fn frame(&self) -> u64 {
        self.frame
    }

    /// Asks for scene `name` (no-op while it is queued, loading, ready or active; a failed or
    /// unloading scene is loaded again). False for a name the level does not have.
    pub fn request_load(&mut self, name: &str) -> bool {
        let Some(i) = self.index(name) else {
            return false;
        };
        match self.slots[i].state {
            SceneState::Unloaded | SceneState::Failed(_) => {}
            _ => return true,
        }
        let cancel = Arc::new(AtomicBool::new(false));
        let stage = Arc::new(AtomicU8::new(0));
        self.generation += 1;
        let job = Job {
            index: i,
            generation: self.generation,
            name: name.to_string(),
            path: self.manifest.folder.join(&self.manifest.scenes[i].file),
            cancel: cancel.clone(),
            stage: stage.clone(),
        };
        self.slots[i].pending = Some(Pending {
            generation: self.generation,
            requested: self.frame,
            cancel,
            stage,
            result: None,
        });
        self.slots[i].state = SceneState::Queued;
        match &self.jobs {
            Some(tx) => {
                let _ = tx.send(job);
            }
            None => self.inline.push_back(job),
        }
        self.events.push(Event::Queued(name.to_string()));
        true
    }

    /// No longer wants scene `name`: a queued or loading scene is cancelled, a ready one
    /// dropped, an active one becomes Unloading (the caller frees it).
    pub fn request_unload(&mut self, name: &str) -> bool {
        let Some(i) = self.index(name) else {
            return false;
        };
        let slot = &mut self.slots[i];
        match slot.state {
            SceneState::Queued | SceneState::Loading(_) => {
                if let Some(p) = slot.pending.take() {
                    p.cancel.store(true, Ordering::Relaxed);
                }
                self.inline.retain(|j| j.index != i);
                slot.state = SceneState::Unloaded;
                self.events.push(Event::Cancelled(name.to_string()));
            }
            SceneState::Ready => {
                slot.ready = None;
                slot.state = SceneState::Unloaded;
                self.events.push(Event::Unloaded(name.to_string()));
            }
            SceneState::Active => slot.state = SceneState::Unloading,
            _ => {}
        }
        true
    }

    /// One frame: collects finished loads and moves them to Ready by the timing rule. Returns
    /// what happened since the last update, in order.
    pub fn update(&mut self) -> Vec<Event> {
        self.frame += 1;
        self.waited = std::time::Duration::ZERO;
        // Zero workers: run the loads now, in request order.
        while let Some(job) = self.inline.pop_front() {
            let outcome = run_job(&job, &self.prepare, self.attach.as_ref());
            if let Some(o) = outcome {
                let _ = self.done_tx.send((job.index, job.generation, o));
            }
        }
        self.collect(false);
        for i in 0..self.slots.len() {
            let due = match (&self.slots[i].pending, self.timing) {
                (Some(p), Timing::Frames(n)) => self.frame >= p.requested + n,
                (Some(p), Timing::AsSoonAsDone) => p.result.is_some(),
                (None, _) => false,
            };
            if !due {
                if let (Some(p), SceneState::Queued | SceneState::Loading(_)) =
                    (&self.slots[i].pending, &self.slots[i].state)
                {
                    let stage = match p.stage.load(Ordering::Relaxed) {
                        0 => Stage::Read,
                        1 => Stage::Parse,
                        _ => Stage::Prepare,
                    };
                    self.slots[i].state = SceneState::Loading(stage);
                }
                continue;
            }
            // Deterministic timing: wait for this scene's worker now.
            let not_done = |s: &Slot<P>| s.pending.as_ref().is_some_and(|p| p.result.is_none());
            if not_done(&self.slots[i]) {
                let wait = Instant::now();
                while not_done(&self.slots[i]) {
                    if !self.collect(true) {
                        break;
                    }
                }
                self.waited += wait.elapsed();
            }
            let Some(p) = self.slots[i].pending.take() else {
                continue;
            };
            let name = self.manifest.scenes[i].name.clone();
            match p.result {
                Some(Ok(r)) => {
                    self.slots[i].ready = Some(r);
                    self.slots[i].state = SceneState::Ready;
                    self.events.push(Event::Ready(name));
                }
                Some(Err(e)) => {
                    self.slots[i].state = SceneState::Failed(e);
                    self.events.push(Event::Failed(name));
                }
                None => {}
            }
        }
        std::mem::take(&mut self.events)
    }

    /// How long the last [`Self::update`] waited for loads that were due (`Timing::Frames`)
    /// but not done: time the caller's thread did no work. Zero with `AsSoonAsDone`.
    pub fn waited(&self) -> std::time::Duration {
        self.waited
    }

    /// Moves finished outcomes to their slots; with `block`, waits for one. False when
    /// blocking found no sender left.
    fn collect(&mut self, block: bool) -> bool {
        let got = |i: usize, g: u64, o: Outcome<P>, slots: &mut Vec<Slot<P>>| {
            if let Some(p) = slots[i].pending.as_mut().filter(|p| p.generation == g) {
                p.result = Some(o);
            }
        };
        if block {
            match self.done.recv() {
                Ok((i, g, o)) => got(i, g, o, &mut self.slots),
                Err(_) => return false,
            }
        }
        while let Ok((i, g, o)) = self.done.try_recv() {
            got(i, g, o, &mut self.slots);
        }
        true
    }

    /// The scenes that became ready, now Active: the caller owns them.
    pub fn take_ready(&mut self) -> Vec<Loaded<P>> {
        let mut out = Vec::new();
        for (i, slot) in self.slots.iter_mut().enumerate() {
            if let Some((asset, payload, times)) = slot.ready.take() {
                slot.state = SceneState::Active;
                out.push(Loaded {
                    name: self.manifest.scenes[i].name.clone(),
                    asset,
                    payload,
                    times,
                });
            }
        }
        out
    }

    /// Active scenes asked to unload: the caller frees them, then calls `finished_unload`.
    pub fn unloading(&self) -> Vec<String> {
        self.slots
            .iter()
            .enumerate()
            .filter(|(_, s)| s.state == SceneState::Unloading)
            .map(|(i, _)| self.manifest.scenes[i].name.clone())
            .collect()
    }

    pub fn finished_unload(&mut self, name: &str) {
        if let Some(i) = self.index(name) {
            if self.slots[i].state == SceneState::Unloading {
                self.slots[i].state = SceneState::Unloaded;
                self.events.push(Event::Unloaded(name.to_string()));
            }
        }
    }
}

impl<P: Send + 'static> Drop for Streamer<P> {
    fn drop(&mut self) {
        for s in &self.slots {
            if let Some(p) = &s.pending {
                p.cancel.store(true, Ordering::Relaxed);
            }
        }
        self.jobs = None;
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}
