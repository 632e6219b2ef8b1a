//! # nettear: net-tear detection in fish-farm ROV video
//!
//! The method (`../shared/METHOD.md`, after Haugene, NTNU 2014) segments *every* foreground
//! object (threads, ropes, algae, fish) from the open water behind the net and calls a region
//! damage where background shows through an area large enough to hold a disc:
//!
//! 1. colour conversion to R, G, B, S, V planes ([`cpu::colour`]);
//! 2. a 3×3 integer Gaussian on each plane ([`cpu::gauss`]);
//! 3. LSPD, the local sharpness point detector ([`cpu::lspd`]);
//! 4. single differencing against the previous accepted frame ([`cpu::single_difference`]);
//! 5. double direct thresholding, used by 3, 4 and 6 ([`cpu::ddt`]);
//! 6. the TMCSU temporal background: blocking filter, selective median update, median
//!    smoothing, subtraction and overshoot exclusion ([`cpu::blocking_filter`],
//!    [`cpu::tmcsu_update`], [`cpu::median_smooth`], [`cpu::subtract_ddt`]);
//! 7. foreground = LSPD ∪ SD ∪ FG^T; 8. damage = NOT open(close(median(FG))) ([`cpu::damage`]);
//! 9. damage regions ([`regions`]); 10. indicators ([`indicators`]); 11. duplicate frames skipped.
//!
//! Beyond the thesis (its 6.4): the net's motion between accepted frames, by coarse-to-fine
//! binary correlation of LSPD masks ([`cpu::net_motion`]); the assessable area, where the net
//! can be seen ([`cpu::assessable`]), and the pass's [`coverage`] of the net.
//!
//! Both engines implement the per-frame [`contract`]: [`cpu::CpuBackend`], the integer
//! reference, and the GPU engine in [`gpu`], which must equal it bit for bit; [`select`]
//! chooses one and [`pipeline::Pipeline`] runs it over a frame stream.
//!
//! [`synth`] renders synthetic clips with known tears and [`eval`] scores damage masks against
//! their ground truth.

pub mod bench;
pub mod config;
pub mod contract;
pub mod coverage;
pub mod cpu;
pub mod detect;
pub mod disc;
pub mod error;
pub mod eval;
pub mod frame;
pub mod gpu;
pub mod indicators;
pub mod io;
pub mod pipeline;
pub mod regions;
pub mod select;
pub mod sites;
pub mod synth;

pub use config::Config;
pub use contract::{Backend, Want};
pub use error::{Error, Result};
pub use frame::{BitMask, Plane, RgbFrame};
pub use pipeline::{FrameResult, Pipeline};
