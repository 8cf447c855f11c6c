//! The context's background pipeline compiler: one thread, started on first use, that compiles
//! shader variants (naga) and creates graphics pipelines (the driver's compile: the slow part,
//! ~0.1 s a pipeline on lavapipe) off the render thread, so that a streamed scene's first
//! frame compiles nothing.
//!
//! Lifetimes: the thread belongs to the [`GpuContext`], whose Drop closes its queue and joins
//! it before the device goes, so no pipeline is ever created on a destroyed device. Each
//! renderer sends its requests through a [`PipelineQueue`], which waits for its own requests
//! when it drops (a renderer drops it before its tracker destroys the pipeline cache those
//! requests use) and destroys the pipelines nobody took. A reply whose queue is gone (only
//! if a renderer was leaked) is destroyed by the thread itself.

use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;

use ash::vk;

use super::device::{vk_err, GpuContext, GpuError};
use super::pipeline::{create_pipeline, PipelineSpec};
use crate::material::library::{VariantJob, VariantKey};
use crate::material::shader::CompiledShader;

/// A pipeline to make in the background.
pub(crate) struct PipelineRequest {
    /// The requester's name for it, returned in the reply.
    pub tag: u64,
    /// The requester's pipeline cache.
    pub cache: vk::PipelineCache,
    pub shader: VariantJob,
    pub spec: PipelineSpec,
}

/// A made (or failed) pipeline.
pub(crate) struct PipelineDone {
    pub tag: u64,
    /// The variant the job compiled (None when it came cached), for the requester's library.
    pub compiled: Option<(VariantKey, Arc<CompiledShader>)>,
    pub result: Result<vk::Pipeline, GpuError>,
}

pub(super) struct Job {
    request: PipelineRequest,
    reply: Sender<PipelineDone>,
}

/// The thread and its queue (held by the context).
pub(super) struct Compiler {
    tx: Sender<Job>,
    thread: std::thread::JoinHandle<()>,
}

impl Compiler {
    pub(super) fn start(device: ash::Device) -> Result<Compiler, GpuError> {
        let (tx, rx) = channel::<Job>();
        let thread = std::thread::Builder::new()
            .name("pipeline-compiler".into())
            .spawn(move || {
                for job in rx {
                    let done = make(&device, job.request);
                    if let Err(std::sync::mpsc::SendError(done)) = job.reply.send(done) {
                        if let Ok(p) = done.result {
                            // SAFETY: made just now from this device, never handed to anyone
                            // (the requester is gone), so destroyed once; the GPU never used it.
                            unsafe { device.destroy_pipeline(p, None) };
                        }
                    }
                }
            })
            .map_err(|e| GpuError::Unsupported(format!("a background compile thread: {e}")))?;
        Ok(Compiler { tx, thread })
    }

    pub(super) fn send(&self, job: Job) -> Result<(), GpuError> {
        self.tx.send(job).map_err(|_| GpuError::Vulkan {
            call: "background pipeline compiler",
            result: "its thread has stopped".into(),
        })
    }

    /// Closes the queue and waits for the thread to finish what it was given.
    pub(super) fn stop(self) {
        drop(self.tx);
        let _ = self.thread.join();
    }
}

fn make(device: &ash::Device, r: PipelineRequest) -> PipelineDone {
    let tag = r.tag;
    let work = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let (compiled, shader) = match r.shader {
            VariantJob::Ready(c) => (None, c),
            VariantJob::Compile(job) => {
                let c = Arc::new(job.run()?);
                (Some((job.key, c.clone())), c)
            }
        };
        let info = vk::ShaderModuleCreateInfo::default().code(&shader.spirv);
        // SAFETY: the SPIR-V comes from naga, which wrote and validated it; the module is
        // destroyed below, once, after the pipeline that reads it is made (Vulkan allows
        // destroying a module once pipelines are created from it).
        let module = unsafe { device.create_shader_module(&info, None) }
            .map_err(vk_err("vkCreateShaderModule"))?;
        let pipeline = create_pipeline(device, r.cache, &r.spec.desc(module));
        // SAFETY: see above; no other use of `module` exists.
        unsafe { device.destroy_shader_module(module, None) };
        Ok::<_, GpuError>((compiled, pipeline?))
    }));
    match work {
        Ok(Ok((compiled, p))) => PipelineDone {
            tag,
            compiled,
            result: Ok(p),
        },
        Ok(Err(e)) => PipelineDone {
            tag,
            compiled: None,
            result: Err(e),
        },
        Err(_) => PipelineDone {
            tag,
            compiled: None,
            result: Err(GpuError::Vulkan {
                call: "background pipeline compile",
                result: "it panicked".into(),
            }),
        },
    }
}

/// One renderer's requests to the context's compiler and their replies.
pub(crate) struct PipelineQueue<'a> {
    ctx: &'a GpuContext,
    tx: Sender<PipelineDone>,
    rx: Receiver<PipelineDone>,
    in_flight: usize,
}

impl<'a> PipelineQueue<'a> {
    pub fn new(ctx: &'a GpuContext) -> Self {
        let (tx, rx) = channel();
        PipelineQueue {
            ctx,
            tx,
            rx,
            in_flight: 0,
        }
    }

    pub fn submit(&mut self, request: PipelineRequest) -> Result<(), GpuError> {
        self.ctx.background_compile(Job {
            request,
            reply: self.tx.clone(),
        })?;
        self.in_flight += 1;
        Ok(())
    }

    /// The replies that have arrived (does not block).
    pub fn poll(&mut self) -> Vec<PipelineDone> {
        let done: Vec<_> = self.rx.try_iter().collect();
        self.in_flight -= done.len();
        done
    }

    /// Every outstanding reply (blocks until the last arrives).
    pub fn wait(&mut self) -> Vec<PipelineDone> {
        let mut done = Vec::with_capacity(self.in_flight);
        while self.in_flight > 0 {
            // The compiler answers every job it was given (errors and panics included) and
            // lives as long as the context, which outlives this queue: recv cannot fail.
            match self.rx.recv() {
                Ok(d) => done.push(d),
                Err(_) => break,
            }
            self.in_flight -= 1;
        }
        done
    }
}

impl Drop for PipelineQueue<'_> {
    fn drop(&mut self) {
        for d in self.wait() {
            if let Ok(p) = d.result {
                // SAFETY: made by the compiler from this context's device and never adopted
                // by a tracker (this reply was not taken), so destroyed once, unused by the GPU.
                unsafe { self.ctx.device.destroy_pipeline(p, None) };
            }
        }
    }
}
