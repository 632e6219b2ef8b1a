//! The GPU engine: every METHOD.md stage as a compute pass, all model state on the device.
//!
//! Per frame only the RGB frame goes up (one `write_buffer`) with the few per-frame uniforms,
//! one command buffer records every pass of the [`Plan`], and only the counts, the damage
//! mask, the evidence map (confirmation on) and what the caller asked for come back
//! ([`readback`]).

use std::sync::{Arc, Mutex};

use super::plan::{Builder, FrameCtx, Plan};
use super::profiler::Profiler;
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
}

/// The GPU engine, bit-exact with [`crate::cpu::CpuBackend`].
pub struct GpuBackend {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: Option<String>,
    config: Config,
    shaders: Shaders,
    frame: Option<Frame>,
    /// Uncaptured device errors (validation, out of memory), reported on the next frame.
    errors: Arc<Mutex<Vec<String>>>,
    lost: Arc<Mutex<Option<String>>>,
    /// k of the next accepted frame.
    k: u64,
    /// Which filtered buffer receives the next frame's I_k.
    cur: usize,
    /// Samples pushed into the ring buffers so far.
    pushes: u64,
    profiler: Option<Profiler>,
    /// Rows per morphology column invocation and mask words per row invocation, when set
    /// (else by the adapter's type).
    sweep_chunks: Option<(u32, u32)>,
    /// Whether the device is a CPU adapter (lavapipe).
    cpu_adapter: bool,
    stats: FrameStats,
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
            k: 0,
            cur: 0,
            pushes: 0,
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

    /// Statistics of the last processed frame.
    pub fn last_stats(&self) -> &FrameStats {
        &self.stats
    }

    /// Bytes of device memory held by the frame-sized buffers (0 before the first frame).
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
        Ok(Frame { res, plan })
    }
}

impl Backend for GpuBackend {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "gpu".into(),
            adapter: self.adapter.clone(),
        }
    }

    fn process(&mut self, frame: &RgbFrame, want: Want) -> Result<BackendFrame> {
        if self.frame.is_none() {
            self.frame = Some(self.allocate(frame.width, frame.height)?);
        }
        let Frame { res, plan } = self.frame.as_ref().expect("allocated");
        let ctx = FrameCtx {
            cur: self.cur,
            has_previous: self.k > 0,
            update: self.k.is_multiple_of(self.config.tmcsu.sampling as u64),
            want,
            pushes: self.pushes,
        };
        res.upload_rgb(&self.queue, frame);
        let passes = plan.frame(&self.queue, &ctx);

        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.clear_buffer(&res.counts, 0, Some(counts::CLEARED_BYTES));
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
        readback::record(&mut enc, res, want, ctx.cur);
        self.queue.submit([enc.finish()]);

        let k = self.k;
        let motion_on = self.config.motion.enabled;
        let pitch_on = self.config.pitch.enabled;
        let result = readback::read(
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
                BackendFrame::Accepted(Box::new(Accepted {
                    k,
                    update: ctx.update,
                    counts: counts::decode(words),
                    net_motion: net_motion::decode(words, motion_on),
                    mesh_pitch: mesh_pitch::decode(words, pitch_on),
                    damage: view.mask(res.arena.damage),
                    evidence: view.evidence(),
                    assessable: res
                        .assess_tiles
                        .is_some()
                        .then(|| view.mask(res.arena.assessable)),
                    foreground: want.foreground.then(|| view.mask(res.arena.fg)),
                    stages: want.stages.then(|| view.stage_images()),
                }))
            },
        )?;
        let accepted = matches!(result, BackendFrame::Accepted(_));
        let ran = if accepted {
            passes.passes.len()
        } else {
            passes.head
        };
        self.stats = FrameStats {
            dispatches: ran as u32,
            bytes: passes.passes[..ran].iter().map(|p| p.bytes).sum(),
            stage_ms: Vec::new(),
        };
        if let Some(p) = &self.profiler {
            let labels: Vec<&'static str> = runs.iter().map(|run| run[0].0.label).collect();
            self.stats.stage_ms = p.read(&self.device, &labels)?;
        }
        if accepted {
            self.k += 1;
            self.cur = 1 - self.cur;
            if ctx.update {
                self.pushes += 1;
            }
        }
        Ok(result)
    }
}
