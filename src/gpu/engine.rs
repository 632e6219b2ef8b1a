//! The GPU engine: every METHOD.md stage as a compute pass, all model state on the device.
//!
//! Per frame only the RGB frame goes up (one `write_buffer`) with the few per-frame uniforms,
//! one command buffer records every pass of the [`Plan`], and only the counts, the damage
//! mask, the evidence map (confirmation on) and what the caller asked for come back
//! ([`readback`]).
//!
//! Frames stream: [`Backend::submit`] records and submits a frame and requests its readback
//! (a staging buffer per frame in flight, mapped asynchronously) without waiting for the
//! frames before it, since what depends on their acceptance is frame state on the device
//! (`counts::STATE_*`, see [`super::plan`]); [`Backend::receive`] waits for the oldest. So
//! the upload and recording of frame k+1 and the readback of frame k−1 overlap the device's
//! work on frame k. With profiling on, each frame is waited for at its submit (its
//! timestamps must be read before the next frame's overwrite them).
//!
//! Device errors are attributed to the engine and frame that caused them with error scopes
//! around every call that records or submits work (error scopes are per thread, so engines
//! sharing a device on several threads each see their own); a lost device or a failed
//! mapping is reported by the frame that was waited for.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use super::plan::{Builder, FrameCtx, Plan, Tally};
use super::profiler::Profiler;
use super::readback::Readback;
use super::resources::Resources;
use super::shader::Shaders;
use super::stages::{mesh_pitch, morphology, net_motion};
use super::{counts, readback};
use crate::config::Config;
use crate::contract::{Accepted, Backend, BackendFrame, BackendInfo, Want};
use crate::error::{Error, Result};
use crate::frame::RgbFrame;

/// Per-frame statistics of the recorded passes, for benchmarks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// Dispatches that ran (skipped frames run only the first three).
    pub dispatches: u32,
    /// Bytes read plus written by the shaders that ran.
    pub bytes: u64,
    /// Per stage, GPU milliseconds from timestamp queries (empty unless profiling).
    pub stage_ms: Vec<(&'static str, f64)>,
}

/// The frame-sized part, made at the first frame.
struct Frame {
    res: Resources,
    plan: Plan,
    /// The step of each compute pass of the last frame recorded (profiling: one per run).
    plan_labels: Vec<&'static str>,
}

/// The GPU engine, bit-exact with [`crate::cpu::CpuBackend`].
pub struct GpuBackend {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: Option<String>,
    config: Config,
    shaders: Shaders,
    frame: Option<Frame>,
    /// Uncaptured device errors (validation, out of memory), reported on the next frame
    /// received. With error scopes around the engine's calls, only errors from outside them
    /// land here (the handler is the device's: the last engine made on it holds it).
    errors: Arc<Mutex<Vec<String>>>,
    lost: Arc<Mutex<Option<String>>>,
    /// Input frames submitted so far.
    submitted: u64,
    /// k of the next accepted frame read back (frames are read back in submission order).
    k: u64,
    /// Frames submitted and not yet received, oldest first.
    in_flight: VecDeque<InFlight>,
    /// Staging buffers of received frames, for the next ones.
    free: Vec<wgpu::Buffer>,
    profiler: Option<Profiler>,
    /// Rows per morphology column invocation and mask words per row invocation, when set
    /// (else by the adapter's type).
    sweep_chunks: Option<(u32, u32)>,
    /// Whether the device is a CPU adapter (lavapipe).
    cpu_adapter: bool,
    stats: FrameStats,
}

/// A submitted frame.
struct InFlight {
    index: u64,
    want: Want,
    tally: Tally,
    state: Flight,
}

enum Flight {
    /// On the device, its readback requested.
    Running(Readback),
    /// Waited for at its submit (profiling): its result, whether its k was an update
    /// frame's, and its stage timings.
    Done(Box<BackendFrame>, bool, Vec<(&'static str, f64)>),
}

impl GpuBackend {
    /// Compiles every stage on `device`. `adapter` names it in summaries.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        config: &Config,
        adapter: Option<String>,
    ) -> Result<Self> {
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock().expect("error sink").push(e.to_string());
        }));
        let lost = Arc::new(Mutex::new(None));
        let lost_sink = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            *lost_sink.lock().expect("lost sink") = Some(format!("{reason:?}: {message}"));
        });
        Ok(Self {
            device: device.clone(),
            queue: queue.clone(),
            adapter,
            config: *config,
            shaders: Shaders::compile(device, config).map_err(Error::Gpu)?,
            frame: None,
            errors,
            lost,
            submitted: 0,
            k: 0,
            in_flight: VecDeque::new(),
            free: Vec::new(),
            profiler: None,
            sweep_chunks: None,
            cpu_adapter: device.adapter_info().device_type == wgpu::DeviceType::Cpu,
            stats: FrameStats::default(),
        })
    }

    /// Times every stage with timestamp queries from now on, where the adapter offers them
    /// (`TIMESTAMP_QUERY`). Returns whether profiling is on.
    pub fn set_profiling(&mut self, on: bool) -> bool {
        self.profiler = on
            .then(|| Profiler::new(&self.device, &self.queue))
            .flatten();
        self.profiler.is_some()
    }

    /// Splits the morphology sweeps into chunks, one invocation each: columns into `rows`
    /// rows, rows into `words` mask words (32 pixels each), instead of the adapter's default
    /// ([`morphology::COLUMN_CHUNK_ROWS`] and [`morphology::ROW_CHUNK_WORDS`] on GPUs, whole
    /// columns and rows on CPU adapters). Takes effect from the first frame; the output does
    /// not depend on it.
    pub fn set_sweep_chunks(&mut self, rows: u32, words: u32) {
        self.sweep_chunks = Some((rows.max(1), words.max(1)));
    }

    /// Statistics of the last received frame.
    pub fn last_stats(&self) -> &FrameStats {
        &self.stats
    }

    /// Bytes of device memory held by the frame-sized buffers (0 before the first frame);
    /// the staging buffers (one per frame in flight, host memory) are not counted.
    pub fn device_bytes(&self) -> u64 {
        self.frame.as_ref().map_or(0, |f| f.res.device_bytes)
    }

    fn check_errors(&self) -> Result<()> {
        if let Some(reason) = self.lost.lock().expect("lost sink").clone() {
            return Err(Error::Gpu(format!("device lost ({reason})")));
        }
        let mut errors = self.errors.lock().expect("error sink");
        if !errors.is_empty() {
            let all = errors.drain(..).collect::<Vec<_>>().join("; ");
            return Err(Error::Gpu(all));
        }
        Ok(())
    }

    fn allocate(&self, width: usize, height: usize) -> Result<Frame> {
        let res = Resources::allocate(&self.device, &self.config, width, height)?;
        let geo = res.geometry;
        let sweep_chunks = self
            .sweep_chunks
            .unwrap_or_else(|| morphology::sweep_chunks(self.cpu_adapter, &geo));
        let plan = Plan::new(&Builder {
            device: &self.device,
            config: &self.config,
            shaders: &self.shaders,
            res: &res,
            sweep_chunks,
        })?;
        Ok(Frame {
            res,
            plan,
            plan_labels: Vec::new(),
        })
    }
}

impl Backend for GpuBackend {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "gpu".into(),
            adapter: self.adapter.clone(),
        }
    }

    fn submit(&mut self, frame: &RgbFrame, want: Want) -> Result<()> {
        let index = self.submitted;
        if self.profiler.is_some() {
            self.settle()?;
        }
        // Scopes pop in reverse order, whatever the work returned.
        let scopes = [
            wgpu::ErrorFilter::Validation,
            wgpu::ErrorFilter::OutOfMemory,
            wgpu::ErrorFilter::Internal,
        ]
        .map(|filter| self.device.push_error_scope(filter));
        let work = self.record_and_submit(index, frame, want);
        let errors: Vec<String> = scopes
            .into_iter()
            .rev()
            .filter_map(|scope| pollster::block_on(scope.pop()))
            .map(|e| e.to_string())
            .collect();
        let (tally, readback) = work?;
        if !errors.is_empty() {
            return Err(Error::Gpu(format!("frame {index}: {}", errors.join("; "))));
        }
        self.submitted += 1;
        let state = match &self.profiler {
            None => Flight::Running(readback),
            Some(_) => {
                // The timestamps are this frame's only until the next one is submitted.
                let done = self.finish(index, want, readback)?;
                let labels = &self.frame.as_ref().expect("allocated").plan_labels;
                let ms = match &self.profiler {
                    Some(p) => p.read(&self.device, labels)?,
                    None => Vec::new(),
                };
                Flight::Done(Box::new(done.0), done.1, ms)
            }
        };
        self.in_flight.push_back(InFlight {
            index,
            want,
            tally,
            state,
        });
        Ok(())
    }

    fn receive(&mut self) -> Result<BackendFrame> {
        let InFlight {
            index,
            want,
            tally,
            state,
        } = self.in_flight.pop_front().ok_or(Error::NothingInFlight)?;
        let (out, update, stage_ms) = match state {
            Flight::Running(readback) => {
                let (out, update) = self.finish(index, want, readback)?;
                (out, update, Vec::new())
            }
            Flight::Done(out, update, ms) => (*out, update, ms),
        };
        let accepted = matches!(out, BackendFrame::Accepted(_));
        let (dispatches, bytes) = tally.ran(accepted, update);
        self.stats = FrameStats {
            dispatches,
            bytes,
            stage_ms,
        };
        Ok(out)
    }

    fn in_flight(&self) -> usize {
        self.in_flight.len()
    }
}

impl GpuBackend {
    /// Reads back every frame in flight (in order), keeping the results for `receive`: with
    /// profiling, so that the next frame's results and timestamps come right after its submit.
    fn settle(&mut self) -> Result<()> {
        for i in 0..self.in_flight.len() {
            let f = &mut self.in_flight[i];
            let (index, want) = (f.index, f.want);
            let pending = Flight::Done(
                Box::new(BackendFrame::Skipped { motion: 0 }),
                false,
                Vec::new(),
            );
            if let Flight::Running(readback) = std::mem::replace(&mut f.state, pending) {
                match self.finish(index, want, readback) {
                    Ok((out, update)) => {
                        self.in_flight[i].state = Flight::Done(Box::new(out), update, Vec::new())
                    }
                    Err(e) => {
                        // Reported once, by this frame; the ones after it cannot be decoded.
                        self.in_flight.clear();
                        return Err(e);
                    }
                }
            }
        }
        Ok(())
    }

    /// Whether accepted frame `k` updates the background (k mod m = 0).
    fn is_update(&self, k: u64) -> bool {
        k.is_multiple_of(self.config.tmcsu.sampling as u64)
    }

    /// Uploads frame `index`, records its passes and readback and submits them.
    fn record_and_submit(
        &mut self,
        index: u64,
        frame: &RgbFrame,
        want: Want,
    ) -> Result<(Tally, Readback)> {
        if self.frame.is_none() {
            self.frame = Some(self.allocate(frame.width, frame.height)?);
        }
        let Frame { res, plan, .. } = self.frame.as_ref().expect("allocated");
        // The frame state is on the device: record every pass an accepted frame may run.
        let ctx = FrameCtx {
            cur: 0,
            has_previous: index > 0,
            update: true,
            want,
            pushes: 0,
        };
        res.upload_rgb(&self.queue, frame);
        let passes = plan.frame(&self.queue, &ctx);

        let mut enc = self.device.create_command_encoder(&Default::default());
        for (at, bytes) in counts::CLEARED {
            enc.clear_buffer(&res.counts, at, Some(bytes));
        }
        // One compute pass in all, or one per run of a step's passes when profiling.
        let dispatches: Vec<_> = passes.dispatches().collect();
        let mut runs: Vec<&[_]> = Vec::new();
        match &self.profiler {
            Some(_) => {
                let mut rest = &dispatches[..];
                while let Some(first) = rest.first() {
                    let len = rest
                        .iter()
                        .take_while(|(p, _)| p.label == first.0.label)
                        .count();
                    runs.push(&rest[..len]);
                    rest = &rest[len..];
                }
            }
            None => runs.push(&dispatches[..]),
        }
        for (g, run) in runs.iter().enumerate() {
            let mut cpass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(run[0].0.label),
                timestamp_writes: self.profiler.as_ref().map(|p| p.writes(g)),
            });
            for (p, slot) in run.iter() {
                cpass.set_pipeline(&p.pipeline);
                cpass.set_bind_group(0, &p.bind, &[]);
                match slot {
                    None => cpass.dispatch_workgroups(p.groups[0], p.groups[1], p.groups[2]),
                    Some(at) => cpass.dispatch_workgroups_indirect(&res.args, *at),
                }
            }
        }
        if let Some(p) = &self.profiler {
            p.resolve(&mut enc, runs.len());
        }
        let staging = self
            .free
            .pop()
            .unwrap_or_else(|| readback::staging(&self.device, res));
        readback::record(&mut enc, res, &staging, want);
        let tally = passes.tally();
        let labels: Vec<&'static str> = runs.iter().map(|run| run[0].0.label).collect();
        let submission = self.queue.submit([enc.finish()]);
        if let Some(f) = &mut self.frame {
            f.plan_labels = labels;
        }
        Ok((tally, Readback::start(staging, submission)))
    }

    /// Waits for a submitted frame and decodes it (every frame before it was): its result
    /// and whether its k (or, skipped, the next accepted frame's) updates the background.
    fn finish(
        &mut self,
        index: u64,
        want: Want,
        readback: Readback,
    ) -> Result<(BackendFrame, bool)> {
        let Frame { res, .. } = self.frame.as_ref().expect("allocated");
        let (k, update) = (self.k, self.is_update(self.k));
        let motion_on = self.config.motion.enabled;
        let pitch_on = self.config.pitch.enabled;
        let (result, staging) = readback
            .finish(
                &self.device,
                res,
                || self.check_errors(),
                |view| {
                    let words = view.counts();
                    if words[counts::ACCEPT as usize] != 1 {
                        return BackendFrame::Skipped {
                            motion: words[counts::SD as usize] as u64,
                        };
                    }
                    let accepted = Accepted {
                        k,
                        update,
                        counts: counts::decode(words),
                        net_motion: net_motion::decode(words, motion_on),
                        mesh_pitch: mesh_pitch::decode(words, pitch_on),
                        damage: view.mask(res.arena.damage),
                        evidence: None,
                        assessable: view.assessable(),
                        foreground: want.foreground.then(|| view.mask(res.arena.fg)),
                        stages: None,
                    };
                    view.set_k(k);
                    BackendFrame::Accepted(Box::new(Accepted {
                        evidence: view.evidence(),
                        stages: want.stages.then(|| view.stage_images()),
                        ..accepted
                    }))
                },
            )
            .map_err(|e| match e {
                Error::Gpu(why) => Error::Gpu(format!("frame {index}: {why}")),
                other => other,
            })?;
        self.free.push(staging);
        if matches!(result, BackendFrame::Accepted(_)) {
            self.k += 1;
        }
        Ok((result, update))
    }
}
