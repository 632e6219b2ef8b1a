//! Disc morphology and the binary median on the device (`shaders/morphology.wgsl`, mirrored by
//! `cpu::morphology`), used by two steps: the blocking filter F_k of step 6
//! ([`BlockingFilter`], mirroring `cpu::blocking_filter`) and the damage chain of step 8,
//! NOT open(close(median(FG))) ([`Damage`], mirroring `cpu::damage`).
//!
//! A dilation is a column pass and a row pass; up to [`JOBS`] independent ones run as z-jobs
//! of the same two dispatches, each with its own distance plane. Per job the column pass reads
//! its inputs once and writes, reads and rewrites its distance plane (4 or 8 bits a pixel); the
//! row pass reads the plane twice and writes, reads and rewrites its output.
//!
//! The disc's half widths come from one table of every radius up to `config::MAX_RADIUS`
//! (binding 4), so a job's radius can be decided on the device: with `damage.radius =
//! "auto"` the damage chain's jobs take R from this frame's mesh pitch in the counts
//! (`auto_radius()` in the shader, mirroring `DamageConfig::scale`), and its first column pass
//! records R in `counts::DAMAGE_RADIUS`. The cost does not depend on R.

use wgpu::util::DeviceExt;

use crate::config::{Config, Radius, MAX_RADIUS};
use crate::disc::{disc_half_widths, disc_sum_half_widths};
use crate::gpu::counts;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::{groups, Geometry};
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

/// Dilations one dispatch can run side by side (z-jobs).
pub const JOBS: usize = 3;
/// Entries per radius in the disc table: w(g) for g = 0..=127 (`config::MAX_RADIUS`).
pub const DISC_ROW: usize = 128;
/// Where the table of D ⊕ D's half widths starts (after every disc's), and its entries per
/// radius: W(g) for g = 0..=2r.
pub const SUM_AT: usize = (MAX_RADIUS as usize + 1) * DISC_ROW;
pub const SUM_ROW: usize = 2 * DISC_ROW;
// D ⊕ D's half widths fit the table's bytes, and the table whole words.
const _: () = assert!(
    2 * MAX_RADIUS <= 255 && (SUM_AT + (MAX_RADIUS as usize + 1) * SUM_ROW).is_multiple_of(4)
);

pub const DEF: StageDef = StageDef {
    name: "morphology",
    wgsl: include_str!("../../../shaders/morphology.wgsl"),
    includes: &["common", "mask_read"],
    entry_points: &[
        "column_distance",
        "column_distance_median",
        "row_cover",
        "median",
    ],
    bindings: &[
        Bind::Uniform,
        Bind::ReadWrite,
        Bind::ReadWrite,
        Bind::ReadWrite,
        Bind::Read,
    ],
    consts: &[
        ("JOBS", JOBS as u32),
        ("DISC_ROW", DISC_ROW as u32),
        ("SUM_AT", SUM_AT as u32),
        ("SUM_ROW", SUM_ROW as u32),
    ],
    uniforms: || vec![Params::layout(), Geometry::layout(), Job::layout()],
    constants: no_constants,
    zero_workgroup_memory: true,
};

/// Rows per column invocation on a GPU: a whole column per invocation leaves a large GPU with
/// only ⌈W/8⌉ invocations per pass (160 at 1280×720), each hiding none of its memory latency;
/// 64-row chunks give it H/64 times as many for a 2(r + 1)-row halo. A CPU adapter (lavapipe)
/// already has enough invocations for its cores and sweeps whole columns.
pub const COLUMN_CHUNK_ROWS: u32 = 64;
/// Mask words (of 32 pixels) per row invocation on a GPU, likewise: a row pass otherwise has
/// only H invocations, each walking the whole row; the halo is r pixels.
pub const ROW_CHUNK_WORDS: u32 = 4;

/// Rows per column invocation and mask words per row invocation by adapter: whole columns
/// and rows on a CPU adapter, chunks on a GPU.
pub fn sweep_chunks(cpu_adapter: bool, geo: &Geometry) -> (u32, u32) {
    if cpu_adapter {
        (geo.height, geo.mask_row_words)
    } else {
        (COLUMN_CHUNK_ROWS, ROW_CHUNK_WORDS)
    }
}

uniform! {
    /// One dilation (or, for `median`, one binary median) of a dispatch.
    pub struct Job {
        /// The shape's extent: the disc's radius, or twice it for D ⊕ D (`sum`).
        pub r: u32,
        /// r + 1: distances are capped there.
        pub cap: u32,
        /// Bits per distance (4 or 8).
        pub dbits: u32,
        /// Distance words per row.
        pub dwords: u32,
        /// The distance plane's first word.
        pub dist_at: u32,
        /// Input masks ORed (1..=3).
        pub n_in: u32,
        pub invert_in: u32,
        pub in0: u32,
        pub in1: u32,
        pub in2: u32,
        pub out_offset: u32,
        pub invert_out: u32,
        /// Counts slot of the output's set pixels, or `counts::NONE`.
        pub count_slot: u32,
        pub median_size: u32,
        /// 1: r, cap, dbits and dwords come from the mesh pitch in the counts
        /// (`damage.radius = "auto"`), the plane's size is `MAX_RADIUS`'s.
        pub auto_radius: u32,
        /// 1: invocation 0 of the column pass records r (and whether it is auto) in
        /// `counts::DAMAGE_RADIUS` (the damage chain's first job).
        pub record_radius: u32,
        /// The shape's half widths: their first entry in the disc table.
        pub table: u32,
        /// 1: the shape is D ⊕ D, the disc added to itself (an auto job doubles its R).
        pub sum: u32,
        pub pad0: u32,
        pub pad1: u32,
    }
}

uniform! {
    pub struct Params {
        pub frame: Geometry,
        /// ⌈W/8⌉: column invocations per job.
        pub column_groups: u32,
        /// Rows per column invocation.
        pub chunk_rows: u32,
        /// Mask words per row invocation.
        pub row_chunk_words: u32,
        /// `damage.radius = "auto"` (`DamageConfig::scale`): R = radius_permille · pitch /
        /// 1000, at least 1 and at most `radius_most`; `radius_fallback` while the pitch's
        /// confidence is below `pitch_min_confidence` (`pitch.min_confidence`; or there is
        /// none).
        pub radius_permille: u32,
        pub radius_fallback: u32,
        pub pitch_min_confidence: u32,
        pub radius_most: u32,
        pub pad0: u32,
        pub jobs: [Job; JOBS],
    }
}

/// The disc table, one byte an entry (four to a word, the first in the low byte: 48 KiB,
/// inside the smallest storage binding a device may have): w(g) = ⌊√(r² − g²)⌋ at byte
/// `r * DISC_ROW + g` for every r ≤ `MAX_RADIUS` and g ≤ r (0 beyond), then D ⊕ D's half
/// widths (at most 2·MAX_RADIUS = 254) at byte `SUM_AT + r * SUM_ROW + g` for g ≤ 2r.
fn disc_table() -> Vec<u8> {
    let mut t = vec![0u8; SUM_AT + (MAX_RADIUS as usize + 1) * SUM_ROW];
    for r in 0..=MAX_RADIUS {
        for (g, w) in disc_half_widths(r).into_iter().enumerate() {
            t[r as usize * DISC_ROW + g] = w as u8;
        }
        for (g, w) in disc_sum_half_widths(r).into_iter().enumerate() {
            t[SUM_AT + r as usize * SUM_ROW + g] = w as u8;
        }
    }
    t
}

/// One dilation by a disc (or by D ⊕ D, `sum`): the OR of up to three input masks
/// (complemented for erosion) into `out` (optionally complemented, its set pixels added to
/// counts slot `count`).
#[derive(Clone, Copy, Debug)]
struct Dilation {
    inputs: [u32; 3],
    n_in: u32,
    invert_in: bool,
    r: u32,
    out: u32,
    invert_out: bool,
    count: u32,
    /// R from the device (`damage.radius = "auto"`); `r` is then `MAX_RADIUS` for sizing.
    auto: bool,
    record: bool,
    sum: bool,
}

impl Dilation {
    fn new(inputs: &[u32], invert_in: bool, r: u32, out: u32, invert_out: bool) -> Self {
        let mut ins = [inputs[0]; 3];
        ins[..inputs.len()].copy_from_slice(inputs);
        Self {
            inputs: ins,
            n_in: inputs.len() as u32,
            invert_in,
            r,
            out,
            invert_out,
            count: counts::NONE,
            auto: false,
            record: false,
            sum: false,
        }
    }
}

/// Bits per pixel of a distance plane: distances are capped at r + 1, so 4 bits hold them up
/// to r = 14 (the default radii) and 8 bits up to `MAX_RADIUS`.
fn dist_bits(r: u32) -> u32 {
    if r < 15 {
        4
    } else {
        8
    }
}

/// Words of a distance plane: rows of ⌈W/8⌉ column groups, one word each at 4 bits.
fn dist_words(r: u32, width: u32, height: u32) -> u32 {
    width.div_ceil(8) * dist_bits(r) / 4 * height
}

/// Words of distance planes the pass that needs the most needs (the blocking filter's inner
/// closings run together, one plane each).
pub fn distance_words(config: &Config, width: u32, height: u32) -> u32 {
    let tm = &config.tmcsu;
    let plane = |r| dist_words(r, width, height);
    let inner_words = [tm.close_previous_fg, tm.close_sd, tm.close_lspd]
        .iter()
        .filter(|&&r| r > 0)
        .map(|&r| plane(r))
        .sum();
    [
        inner_words,
        plane(tm.close_blocking),
        // The damage chain's erosion by D ⊕ D reaches twice its radius.
        plane(2 * config.damage.largest_radius()),
    ]
    .into_iter()
    .max()
    .unwrap_or(0)
}

/// Builds morphology passes over the mask arena.
struct Sweeps<'a, 'b> {
    b: &'a Builder<'b>,
    base: Params,
    discs: wgpu::Buffer,
    column_chunks: u32,
    row_chunks: u32,
}

impl<'a, 'b> Sweeps<'a, 'b> {
    fn new(b: &'a Builder<'b>) -> Self {
        let geo = b.res.geometry;
        let (h, mask_row_words) = (geo.height, geo.mask_row_words);
        let (rows, words) = b.sweep_chunks;
        let (chunk_rows, row_chunk_words) = (rows.clamp(1, h), words.clamp(1, mask_row_words));
        let dm = &b.config.damage;
        let discs = b
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("morphology discs"),
                contents: &disc_table(),
                usage: wgpu::BufferUsages::STORAGE,
            });
        Self {
            b,
            base: Params {
                frame: geo,
                column_groups: geo.width.div_ceil(8),
                chunk_rows,
                row_chunk_words,
                radius_permille: dm.radius_permille,
                radius_fallback: dm.radius_fallback,
                pitch_min_confidence: b.config.pitch.min_confidence,
                radius_most: ((geo.width.min(geo.height).max(1) - 1) / 2).min(MAX_RADIUS),
                ..bytemuck::Zeroable::zeroed()
            },
            discs,
            column_chunks: h.div_ceil(chunk_rows),
            row_chunks: mask_row_words.div_ceil(row_chunk_words),
        }
    }

    fn pass(
        &self,
        label: &'static str,
        entry: &str,
        params: &wgpu::Buffer,
        size: [u32; 3],
        bytes: u64,
    ) -> Pass {
        let res = self.b.res;
        self.b.pass(
            label,
            &DEF,
            entry,
            params,
            &[&res.masks, &res.dist, &res.counts, &self.discs],
            size,
            bytes,
        )
    }

    /// A column pass (`column`) and a row pass running `jobs` side by side.
    fn dilations(&self, label: &'static str, column: &str, jobs: &[Dilation]) -> [Pass; 2] {
        assert!((1..=JOBS).contains(&jobs.len()), "{} jobs", jobs.len());
        let geo = self.base.frame;
        let (plane, mask) = (geo.plane_traffic(), geo.mask_traffic());
        let mut params = self.base;
        let (mut next, mut col_bytes, mut row_bytes) = (0, 0, 0);
        for (i, j) in jobs.iter().enumerate() {
            let (extent, table) = match j.sum {
                false => (j.r, j.r as usize * DISC_ROW),
                true => (2 * j.r, SUM_AT + j.r as usize * SUM_ROW),
            };
            let dbits = dist_bits(extent);
            params.jobs[i] = Job {
                r: extent,
                cap: extent + 1,
                dbits,
                dwords: self.base.column_groups * dbits / 4,
                dist_at: next,
                n_in: j.n_in,
                invert_in: j.invert_in as u32,
                in0: j.inputs[0],
                in1: j.inputs[1],
                in2: j.inputs[2],
                out_offset: j.out,
                invert_out: j.invert_out as u32,
                count_slot: j.count,
                auto_radius: j.auto as u32,
                record_radius: j.record as u32,
                table: table as u32,
                sum: j.sum as u32,
                ..bytemuck::Zeroable::zeroed()
            };
            next += dist_words(extent, geo.width, geo.height);
            let dist_plane = plane * dbits as u64 / 8;
            col_bytes += j.n_in as u64 * mask + 3 * dist_plane;
            row_bytes += 2 * dist_plane + 3 * mask;
        }
        assert!(next <= self.b.res.dist_words, "distance planes");
        let z = jobs.len() as u32;
        let params = self.b.uniform("morphology params", &params);
        [
            self.pass(
                label,
                column,
                &params,
                [groups(self.base.column_groups, 64), self.column_chunks, z],
                col_bytes,
            ),
            self.pass(
                label,
                "row_cover",
                &params,
                [groups(geo.height, 64), self.row_chunks, z],
                row_bytes,
            ),
        ]
    }

    /// close(X) = NOT dil(NOT dil(X)) per job (inputs, r, out), `out` holding the
    /// intermediate dilation.
    fn closing(&self, label: &'static str, jobs: &[(&[u32], u32, u32)]) -> Vec<Pass> {
        let dil: Vec<Dilation> = jobs
            .iter()
            .map(|&(ins, r, out)| Dilation::new(ins, false, r, out, false))
            .collect();
        let ero: Vec<Dilation> = jobs
            .iter()
            .map(|&(_, r, out)| Dilation::new(&[out], true, r, out, true))
            .collect();
        let mut v = Vec::from(self.dilations(label, "column_distance", &dil));
        v.extend(self.dilations(label, "column_distance", &ero));
        v
    }
}

/// F_k = close(close(FG^T_{k−1}) ∪ close(SD_k) ∪ close(LSPD_k)): on update frames, and on
/// every frame when stage images are wanted.
pub struct BlockingFilter {
    passes: Vec<Pass>,
}

impl BlockingFilter {
    pub fn new(b: &Builder) -> Self {
        let (at, t) = (&b.res.arena, &b.config.tmcsu);
        let sweeps = Sweeps::new(b);
        // The inner closings (close₀ is the identity) run as jobs of the same four
        // dispatches, then the union's closing.
        let sources = [
            (at.fgt, t.close_previous_fg, at.tmp_m),
            (at.sd, t.close_sd, at.tmp_sd),
            (at.lspd, t.close_lspd, at.tmp_lspd),
        ];
        let inner: Vec<(&[u32], u32, u32)> = sources
            .iter()
            .filter(|s| s.1 > 0)
            .map(|(input, r, tmp)| (std::slice::from_ref(input), *r, *tmp))
            .collect();
        let union: Vec<u32> = sources
            .iter()
            .map(|&(input, r, tmp)| if r == 0 { input } else { tmp })
            .collect();
        let mut passes = Vec::new();
        if !inner.is_empty() {
            passes.extend(sweeps.closing("blocking filter", &inner));
        }
        passes.extend(sweeps.closing(
            "blocking filter",
            &[(&union, t.close_blocking, at.blocking)],
        ));
        Self { passes }
    }
}

impl Step for BlockingFilter {
    fn passes<'a>(&'a self, frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        if frame.update || frame.want.stages {
            out.extend(&self.passes);
        }
    }

    /// F_k is needed on update frames only, unless its image is asked for.
    fn update_only(&self, frame: &FrameCtx) -> bool {
        !frame.want.stages
    }
}

/// damage = NOT open(close(median(FG))), counted.
pub struct Damage {
    passes: Vec<Pass>,
}

impl Damage {
    pub fn new(b: &Builder) -> Self {
        let (at, dm) = (&b.res.arena, &b.config.damage);
        let sweeps = Sweeps::new(b);
        // The 3×3 median (the default) is computed on the fly by the closing's first column
        // pass; size 1 is the identity; larger windows keep a median pass of their own (their
        // loops would not fit the column pass's budget).
        let col = "column_distance";
        let mut passes = Vec::new();
        let (first_in, first_col) = match dm.median_size {
            1 => (at.fg, col),
            3 => (at.fg, "column_distance_median"),
            size => {
                let mut params = sweeps.base;
                params.jobs[0] = Job {
                    in0: at.fg,
                    out_offset: at.tmp_m,
                    median_size: size,
                    ..bytemuck::Zeroable::zeroed()
                };
                // FG in, the median out.
                let mask = b.res.geometry.mask_traffic();
                let params = b.uniform("damage median params", &params);
                passes.push(sweeps.pass("damage", "median", &params, b.mask_groups(1), 2 * mask));
                (at.tmp_m, col)
            }
        };
        // With "auto" every job takes R from the counts (planned at the largest R).
        let auto = dm.radius == Radius::Auto;
        let r = dm.largest_radius();
        let job = |ins: u32, invert_in, out, invert_out| Dilation {
            auto,
            ..Dilation::new(&[ins], invert_in, r, out, invert_out)
        };
        let (t_a, t_b) = (at.tmp_a, at.tmp_b);
        let first = Dilation {
            record: true,
            ..job(first_in, false, t_a, false)
        };
        // open(close(M)) = dil(ero(ero(dil(M)))), and the two erosions are one by D ⊕ D
        // (`cpu::morphology::erode_twice`): three dilations, two dispatches fewer.
        let eroded = Dilation {
            sum: true,
            ..job(t_a, true, t_b, true)
        };
        let opened = Dilation {
            count: counts::DAMAGE,
            ..job(t_b, false, at.damage, true)
        };
        for (column, job) in [(first_col, first), (col, eroded), (col, opened)] {
            passes.extend(sweeps.dilations("damage", column, &[job]));
        }
        Self { passes }
    }
}

impl Step for Damage {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.extend(&self.passes);
    }
}
