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
//! skipped frame), so no state changes on a skipped frame and no CPU round trip sits between
//! stages.

use wgpu::util::DeviceExt;

use super::resources::{groups, Resources};
use super::shader::{Shaders, StageDef, Uniform};
use super::stages::{
    appearance, assessable, evidence, foreground, frame_error, gauss, lspd, median_smooth,
    mesh_pitch, morphology, net_difference, net_motion, pixel_masks, tmcsu_update,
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
}

/// What a step needs to know about the frame being recorded.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameCtx {
    /// Which filtered buffer receives this frame's I_k (the other holds I_{k−1}).
    pub cur: usize,
    /// k > 0: a previous accepted frame exists.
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

/// The passes of one frame: `head` direct dispatches, then indirect ones (slot i of the
/// indirect table each).
pub struct FramePasses<'a> {
    pub passes: Vec<&'a Pass>,
    pub head: usize,
}

impl FramePasses<'_> {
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
                Box::new(net_difference::NetDifference::new(b)),
                Box::new(mesh_pitch::MeshPitchStep::new(b)),
                Box::new(assessable::Assessable::new(b)),
                Box::new(morphology::BlockingFilter::new(b)),
                Box::new(tmcsu_update::TmcsuUpdate::new(b)),
                Box::new(median_smooth::MedianSmooth::new(b)),
                Box::new(pixel_masks::SubtractDdt::new(b)),
                Box::new(foreground::Foreground::new(b)),
                Box::new(tmcsu_update::TmcsuState::new(b)),
                Box::new(morphology::Damage::new(b)),
                Box::new(appearance::Appearance::new(b)),
                Box::new(evidence::Evidence::new(b)),
            ],
        })
    }

    /// This frame's passes, with every step's uniforms and frame_error's table written.
    pub fn frame(&self, queue: &wgpu::Queue, frame: &FrameCtx) -> FramePasses<'_> {
        let mut passes = Vec::new();
        for step in &self.head {
            step.prepare(queue, frame);
            step.passes(frame, &mut passes);
        }
        self.gate.passes(frame, &mut passes);
        let head = passes.len();
        for step in &self.gated {
            step.prepare(queue, frame);
            step.passes(frame, &mut passes);
        }
        self.gate.write_table(queue, frame, &passes[head..]);
        FramePasses { passes, head }
    }
}
