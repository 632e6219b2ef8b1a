//! One stage's passes on given inputs, for its parity test against its CPU function: the
//! test writes the inputs into the frame-sized buffers, runs the passes of one [`Step`] as
//! direct dispatches, and reads the outputs back. The frame
//! state the engine keeps on the device (`counts::STATE_*`) comes from the test's
//! [`FrameCtx`], written into the counts before the step runs; [`HarnessFrame::end_frame`]
//! runs what the engine does at the end of an accepted frame (the next frame's frame_error
//! takes the pending steps).
//! (`tests/gpu_stages.rs` runs every stage so, in property tests.)

use super::counts;
use super::plan::{Builder, FrameCtx, Pass, Step};
use super::resources::{MaskArena, Resources};
use super::shader::Shaders;
use super::stages::{assessable, evidence, frame_error, morphology};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::frame::{BitMask, Plane, RgbFrame};

/// Compiled stages on a device.
pub struct Harness {
    device: wgpu::Device,
    queue: wgpu::Queue,
    compiled_for: Config,
    shaders: Shaders,
}

/// A set of five planes in the device buffers.
#[derive(Clone, Copy, Debug)]
pub enum Planes {
    /// Filtered half 0 or 1 (which one holds I_k is `FrameCtx::cur`).
    Filtered(usize),
    Background,
    Smoothed,
}

/// Frame-sized buffers of one size, kept between runs (so state such as the sample rings
/// carries over).
pub struct HarnessFrame<'a> {
    harness: &'a Harness,
    config: Config,
    pub res: Resources,
    sweep_chunks: (u32, u32),
}

impl Harness {
    /// Compiles every stage with `config`'s pipeline constants.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, config: &Config) -> Result<Self> {
        Ok(Self {
            device: device.clone(),
            queue: queue.clone(),
            compiled_for: *config,
            shaders: Shaders::compile(device, config).map_err(Error::Gpu)?,
        })
    }

    /// Buffers for `width`×`height` frames; passes take their parameters from `config`,
    /// whose pipeline constants (the smoothing window) must be those compiled.
    pub fn frame(&self, width: usize, height: usize, config: &Config) -> Result<HarnessFrame<'_>> {
        assert_eq!(
            config.tmcsu.smoothing_window, self.compiled_for.tmcsu.smoothing_window,
            "the smoothing window is compiled in"
        );
        let res = Resources::allocate(&self.device, config, width, height)?;
        let cpu_adapter = self.device.adapter_info().device_type == wgpu::DeviceType::Cpu;
        let sweep_chunks = morphology::sweep_chunks(cpu_adapter, &res.geometry);
        Ok(HarnessFrame {
            harness: self,
            config: *config,
            res,
            sweep_chunks,
        })
    }
}

impl HarnessFrame<'_> {
    /// Splits the morphology sweeps as `GpuBackend::set_sweep_chunks` does.
    pub fn set_sweep_chunks(&mut self, rows: u32, words: u32) {
        self.sweep_chunks = (rows.max(1), words.max(1));
    }

    pub fn arena(&self) -> MaskArena {
        self.res.arena
    }

    /// The buffer holding a set of planes, and where in it.
    fn buffer(&self, planes: Planes) -> (&wgpu::Buffer, u64) {
        match planes {
            Planes::Filtered(i) => (
                &self.res.filtered,
                i as u64 * self.res.geometry.planes_bytes(),
            ),
            Planes::Background => (&self.res.background, 0),
            Planes::Smoothed => (&self.res.smoothed, 0),
        }
    }

    pub fn write_rgb(&self, frame: &RgbFrame) {
        self.res.upload_rgb(&self.harness.queue, frame);
    }

    /// Writes five planes, rows padded to whole plane words.
    pub fn write_planes(&self, which: Planes, planes: &[Plane]) {
        let geo = &self.res.geometry;
        let row_bytes = geo.plane_row_words as usize * 4;
        let mut bytes = vec![0u8; geo.planes_bytes() as usize];
        for (c, plane) in planes.iter().enumerate() {
            for y in 0..plane.height {
                let at = (c * plane.height + y) * row_bytes;
                bytes[at..at + plane.width]
                    .copy_from_slice(&plane.data[y * plane.width..(y + 1) * plane.width]);
            }
        }
        let (buffer, at) = self.buffer(which);
        self.harness.queue.write_buffer(buffer, at, &bytes);
    }

    /// Writes a mask at arena word `word`.
    pub fn write_mask(&self, word: u32, mask: &BitMask) {
        self.harness.queue.write_buffer(
            &self.res.masks,
            word as u64 * 4,
            bytemuck::cast_slice(&mask.words),
        );
    }

    /// Sets every count slot.
    pub fn write_counts(&self, words: &[u32]) {
        self.harness
            .queue
            .write_buffer(&self.res.counts, 0, bytemuck::cast_slice(words));
    }

    /// Builds a step's passes and runs them for `frame`, as direct dispatches.
    pub fn run<S: Step>(&self, step: impl FnOnce(&Builder) -> S, frame: &FrameCtx) -> Result<()> {
        self.run_step(&self.build(step), frame)
    }

    /// Builds a step on these buffers, to run it over several frames with [`Self::run_step`]
    /// (a step with state of its own, such as the net motion's history, keeps it so).
    pub fn build<S: Step>(&self, step: impl FnOnce(&Builder) -> S) -> S {
        step(&self.builder())
    }

    fn builder(&self) -> Builder<'_> {
        let h = self.harness;
        Builder {
            device: &h.device,
            config: &self.config,
            shaders: &h.shaders,
            res: &self.res,
            sweep_chunks: self.sweep_chunks,
        }
    }

    /// Runs a built step's passes for `frame`, as direct dispatches, with the frame state
    /// set from it.
    pub fn run_step<S: Step>(&self, step: &S, frame: &FrameCtx) -> Result<()> {
        self.write_state(frame, false);
        step.prepare(&self.harness.queue, frame);
        let mut passes = Vec::new();
        step.passes(frame, &mut passes);
        self.dispatch(&passes);
        Ok(())
    }

    /// The end of accepted frame `frame` as the engine has it: the next frame's frame_error
    /// `main` (its table empty), with `frame`'s state and its step pending, takes that step
    /// and, with `[background]` on, the background state's
    /// (`shaders/background_state.wgsl`), then zeroes the carried slots
    /// (`counts::CARRIED`).
    pub fn end_frame(&self, frame: &FrameCtx) -> Result<()> {
        let gate = frame_error::FrameError::new(&self.builder());
        self.write_state(frame, true);
        gate.write_table(&self.harness.queue, frame, &[]);
        let mut passes = Vec::new();
        gate.passes(frame, &mut passes);
        self.dispatch(&passes);
        Ok(())
    }

    /// Writes the frame state of `frame` into the counts, its step pending or not.
    fn write_state(&self, frame: &FrameCtx, pending: bool) {
        let slots = self.config.tmcsu.buffer_size as u64;
        let state: [u32; counts::STATE_WORDS as usize] = [
            frame.cur as u32,
            // k mod m: 0 on update frames (any other value otherwise).
            !frame.update as u32,
            (frame.pushes % slots) as u32,
            frame.pushes.min(slots) as u32,
            // Without a step pending the passes before frame_error read the state as the
            // others do.
            pending as u32,
        ];
        self.harness.queue.write_buffer(
            &self.res.counts,
            counts::STATE_CUR as u64 * 4,
            bytemuck::cast_slice(&state),
        );
    }

    /// Records `passes` as direct dispatches in one compute pass and submits them.
    fn dispatch(&self, passes: &[&Pass]) {
        let h = self.harness;
        let mut enc = h.device.create_command_encoder(&Default::default());
        {
            let mut cpass = enc.begin_compute_pass(&Default::default());
            for p in passes {
                cpass.set_pipeline(&p.pipeline);
                cpass.set_bind_group(0, &p.bind, &[]);
                cpass.dispatch_workgroups(p.groups[0], p.groups[1], p.groups[2]);
            }
        }
        h.queue.submit([enc.finish()]);
    }

    /// Bytes `offset..offset + bytes` of a buffer.
    fn read(&self, buffer: &wgpu::Buffer, offset: u64, bytes: u64) -> Result<Vec<u8>> {
        let h = self.harness;
        let staging = h.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("harness readback"),
            size: bytes.max(4),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = h.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(buffer, offset, &staging, 0, bytes);
        h.queue.submit([enc.finish()]);
        let slice = staging.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        h.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("harness readback: {e}")))?;
        let view = slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("harness readback: {e}")))?;
        Ok(view[..bytes as usize].to_vec())
    }

    /// The mask at arena word `word`.
    pub fn mask(&self, word: u32) -> Result<BitMask> {
        let geo = &self.res.geometry;
        let bytes = self.read(&self.res.masks, word as u64 * 4, geo.mask_bytes())?;
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes);
        Ok(BitMask::from_words(
            geo.width as usize,
            geo.height as usize,
            words,
        ))
    }

    /// The assessable area: the stage's assessable tiles, expanded as the readback does.
    pub fn assessable(&self) -> Result<BitMask> {
        let geo = &self.res.geometry;
        let (w, h) = (geo.width as usize, geo.height as usize);
        let tiles = self.res.assess_tiles.as_ref().expect("assess.enabled");
        let at = assessable::assessable_at(w, h);
        let words = (assessable::tile_words(w, h) - at) as u64;
        let bytes = self.read(tiles, at as u64 * 4, words * 4)?;
        Ok(assessable::expand(
            &bytemuck::pod_collect_to_vec(&bytes),
            w,
            h,
        ))
    }

    /// Evidence map half `cur` (E_k of a frame run with `FrameCtx::cur` = `cur`).
    pub fn evidence(&self, cur: usize) -> Result<Plane> {
        let geo = &self.res.geometry;
        let maps = self.res.evidence.as_ref().expect("confirm.enabled");
        let bytes = geo.plane_words() as u64 * 4;
        let words: Vec<u32> =
            bytemuck::pod_collect_to_vec(&self.read(maps, cur as u64 * bytes, bytes)?);
        Ok(evidence::unpack_plane(
            &words,
            geo.width as usize,
            geo.height as usize,
        ))
    }

    /// `count` masks one after another from arena word `word`.
    pub fn masks(&self, word: u32, count: u32) -> Result<Vec<BitMask>> {
        let mask_words = self.res.geometry.mask_words();
        (0..count)
            .map(|c| self.mask(word + c * mask_words))
            .collect()
    }

    /// Five planes.
    pub fn planes(&self, which: Planes) -> Result<Vec<Plane>> {
        let geo = &self.res.geometry;
        let (buffer, at) = self.buffer(which);
        let bytes = self.read(buffer, at, geo.planes_bytes())?;
        let (w, h) = (geo.width as usize, geo.height as usize);
        let row_bytes = geo.plane_row_words as usize * 4;
        Ok((0..crate::frame::PLANES)
            .map(|c| {
                let mut data = Vec::with_capacity(w * h);
                for y in 0..h {
                    let at = (c * h + y) * row_bytes;
                    data.extend_from_slice(&bytes[at..at + w]);
                }
                Plane::from_vec(w, h, data)
            })
            .collect())
    }

    /// Every count slot.
    pub fn counts(&self) -> Result<Vec<u32>> {
        let bytes = self.read(&self.res.counts, 0, counts::WORDS as u64 * 4)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }
}
