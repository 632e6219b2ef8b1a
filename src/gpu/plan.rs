//! The per-frame plan: which passes run, in which order, with which dispatch sizes.
//!
//! Each stage module (`stages/<stage>.rs`) builds its passes once, at the first frame, as one
//! or more [`Step`]s; [`Plan::new`] lists the steps in METHOD.md order, and that list is the
//! only place that knows the order. Per frame, every step says which of its passes run
//! ([`Step::passes`], from the frame's [`FrameCtx`]) and writes its per-frame uniforms
//! ([`Step::prepare`]).
//!
//! The steps before frame_error (step 11, the duplicate test) run as direct dispatches;
//! frame_error then writes the indirect dispatch sizes of every later pass (zero for a
//! skipped frame, and for the passes of background update frames on the others), so no state
//! changes on a skipped frame and no CPU round trip sits between stages. What depends on
//! earlier frames' acceptance (which ping-pong half holds I_k, whether this frame updates the
//! background, the rings' slot) is frame state on the device (`counts::STATE_*`), read by
//! the shaders and stepped by frame_error on the frame after an accepted one, so the engine
//! records a frame without waiting for the previous one.

use wgpu::util::DeviceExt;

use super::resources::{groups, Resources};
use super::shader::{Shaders, StageDef, Uniform};
use super::stages::{
    appearance, assessable, evidence, foreground, frame_error, gauss, lspd, median_smooth,
    mesh_pitch, morphology, net_motion, pixel_masks, tmcsu_update,
};
use crate::config::Config;
use crate::contract::Want;
use crate::error::Result;

/// Most indirect passes one frame records (frame_error's table size).
pub const MAX_INDIRECT: usize = 64;

/// One recorded dispatch: a pipeline, its bind group and its size in workgroups.
pub struct Pass {
    /// The step it belongs to, for per-stage timing.
    pub label: &'static str,
    pub pipeline: wgpu::ComputePipeline,
    pub bind: wgpu::BindGroup,
    pub groups: [u32; 3],
    /// Bytes the shader reads plus writes, from its access pattern (for `nettear bench`).
    pub bytes: u64,
    /// Of those, the bytes it leaves out on background update frames.
    pub update_saves: u64,
}

/// What a step needs to know about the frame being recorded.
///
/// `cur`, `update` and `pushes` are the frame state, which the engine keeps on the device
/// (`counts::STATE_*`) and does not know when recording: it records with `update = true`
/// (every pass a frame may run) and lets frame_error zero the update-only steps'
/// ([`Step::update_only`]). The stage harness ([`super::harness`]) writes them into the
/// device state before running a step, and runs only the passes listed for them.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameCtx {
    /// Which filtered half receives this frame's I_k (the other holds I_{k−1}).
    pub cur: usize,
    /// k > 0: a previous accepted frame exists (the input frame is not the first: the first
    /// is always accepted).
    pub has_previous: bool,
    /// k mod m = 0: this frame updates the background.
    pub update: bool,
    pub want: Want,
    /// Samples pushed into the ring buffers before this frame.
    pub pushes: u64,
}

/// A stage's part of the plan.
pub trait Step {
    /// Appends the passes this step runs on this frame, in order.
    fn passes<'a>(&'a self, frame: &FrameCtx, out: &mut Vec<&'a Pass>);
    /// Writes this frame's uniforms, if any change per frame.
    fn prepare(&self, _queue: &wgpu::Queue, _frame: &FrameCtx) {}
    /// Whether the step's passes run on background update frames only (frame_error sizes
    /// them zero on the others).
    fn update_only(&self, _frame: &FrameCtx) -> bool {
        false
    }
}

/// What stage modules build their passes from.
pub struct Builder<'a> {
    pub device: &'a wgpu::Device,
    pub config: &'a Config,
    pub shaders: &'a Shaders,
    pub res: &'a Resources,
    /// Rows per morphology column invocation and mask words per row invocation.
    pub sweep_chunks: (u32, u32),
}

impl Builder<'_> {
    /// A uniform buffer holding `value`, writable per frame.
    pub fn uniform<T: Uniform>(&self, label: &str, value: &T) -> wgpu::Buffer {
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::bytes_of(value),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            })
    }

    /// A pass of `stage`'s `entry` with `params` at binding 0 and `buffers` after it.
    #[allow(clippy::too_many_arguments)]
    pub fn pass(
        &self,
        label: &'static str,
        stage: &StageDef,
        entry: &str,
        params: &wgpu::Buffer,
        buffers: &[&wgpu::Buffer],
        groups: [u32; 3],
        bytes: u64,
    ) -> Pass {
        let stage = self.shaders.get(stage);
        Pass {
            label,
            pipeline: stage.pipeline(entry).clone(),
            bind: stage.bind(self.device, &[&[params], buffers].concat()),
            groups,
            bytes,
            update_saves: 0,
        }
    }

    /// Workgroups of 8×8 over plane words and rows, `z` deep.
    pub fn plane_groups(&self, z: u32) -> [u32; 3] {
        let g = &self.res.geometry;
        [groups(g.plane_row_words, 8), groups(g.height, 8), z]
    }

    /// Workgroups of 8×8 over mask words and rows, `z` deep.
    pub fn mask_groups(&self, z: u32) -> [u32; 3] {
        let g = &self.res.geometry;
        [groups(g.mask_row_words, 8), groups(g.height, 8), z]
    }
}

/// The steps of a frame, in METHOD.md order.
pub struct Plan {
    /// Run on every frame, before the duplicate test.
    head: Vec<Box<dyn Step>>,
    gate: frame_error::FrameError,
    /// Run on accepted frames only (their indirect sizes are zero otherwise).
    gated: Vec<Box<dyn Step>>,
}

/// Dispatches and bytes of a frame's passes: (dispatches, bytes) of the head (every frame),
/// of the gated passes of every accepted frame and of those of update frames only.
#[derive(Clone, Copy, Debug, Default)]
pub struct Tally {
    pub head: (u32, u64),
    pub accepted: (u32, u64),
    pub update: (u32, u64),
    /// Bytes the head leaves out on update frames.
    pub update_saves: u64,
}

impl Tally {
    /// Dispatches and bytes that ran on a frame as it turned out (`update`: k mod m = 0 for
    /// the k the frame had or would have had).
    pub fn ran(&self, accepted: bool, update: bool) -> (u32, u64) {
        let (mut n, mut bytes) = self.head;
        if update {
            bytes -= self.update_saves;
        }
        if accepted {
            n += self.accepted.0;
            bytes += self.accepted.1;
            if update {
                n += self.update.0;
                bytes += self.update.1;
            }
        }
        (n, bytes)
    }
}

/// The passes of one frame: `head` direct dispatches, then indirect ones (slot i of the
/// indirect table each).
pub struct FramePasses<'a> {
    pub passes: Vec<&'a Pass>,
    pub head: usize,
    /// Per indirect pass, whether it runs on background update frames only.
    pub update_only: Vec<bool>,
}

impl FramePasses<'_> {
    /// The dispatches and bytes of the passes, by when they run.
    pub fn tally(&self) -> Tally {
        let mut t = Tally::default();
        for (i, p) in self.passes.iter().enumerate() {
            let group = match i.checked_sub(self.head) {
                None => {
                    t.update_saves += p.update_saves;
                    &mut t.head
                }
                Some(j) if self.update_only[j] => &mut t.update,
                Some(_) => &mut t.accepted,
            };
            group.0 += 1;
            group.1 += p.bytes;
        }
        t
    }

    /// Each pass with its indirect table offset (`None`: a direct dispatch).
    pub fn dispatches(&self) -> impl Iterator<Item = (&Pass, Option<u64>)> {
        self.passes.iter().enumerate().map(|(i, p)| {
            let slot = i.checked_sub(self.head).map(|j| j as u64 * 12);
            (*p, slot)
        })
    }
}

impl Plan {
    /// A new stage is one line here, at its place in the method.
    pub fn new(b: &Builder) -> Result<Self> {
        Ok(Self {
            head: vec![
                Box::new(gauss::Gauss::new(b)),
                Box::new(pixel_masks::PixelMasks::new(b)),
            ],
            gate: frame_error::FrameError::new(b),
            gated: vec![
                Box::new(lspd::Lspd::new(b)),
                Box::new(net_motion::NetMotionStep::new(b)),
                Box::new(mesh_pitch::MeshPitchStep::new(b)),
                Box::new(morphology::BlockingFilter::new(b)),
                Box::new(tmcsu_update::TmcsuUpdate::new(b)),
                Box::new(median_smooth::MedianSmooth::new(b)),
                Box::new(pixel_masks::SubtractDdt::new(b)),
                // After T_c is made: with `assess.overshoot_inside` it counts T_c in the area.
                Box::new(assessable::Assessable::new(b)),
                Box::new(foreground::Foreground::new(b)),
                Box::new(morphology::Damage::new(b)),
                Box::new(appearance::Appearance::new(b)),
                Box::new(evidence::Evidence::new(b)),
            ],
        })
    }

    /// This frame's passes, with every step's uniforms and frame_error's table written: every
    /// pass an accepted frame may run (`frame.update` set). The frame state's step after an
    /// accepted frame is no pass, nor is the background state's: the next frame's frame_error
    /// takes them.
    pub fn frame(&self, queue: &wgpu::Queue, frame: &FrameCtx) -> FramePasses<'_> {
        let mut passes = Vec::new();
        for step in &self.head {
            step.prepare(queue, frame);
            step.passes(frame, &mut passes);
        }
        self.gate.passes(frame, &mut passes);
        let head = passes.len();
        let mut update_only = Vec::new();
        for step in &self.gated {
            step.prepare(queue, frame);
            step.passes(frame, &mut passes);
            update_only.resize(passes.len() - head, step.update_only(frame));
        }
        let table: Vec<(&Pass, bool)> = passes[head..]
            .iter()
            .copied()
            .zip(update_only.iter().copied())
            .collect();
        self.gate.write_gated(queue, frame, &table);
        FramePasses {
            passes,
            head,
            update_only,
        }
    }
}
