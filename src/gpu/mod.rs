//! The GPU engine: every METHOD.md stage as a WGSL compute shader run through wgpu, with all
//! model state resident on the device.
//!
//! - [`context`]: adapter and device; [`resources`]: the frame-sized buffers; [`counts`]:
//!   the counts buffer's slots.
//! - [`shader`]: what a stage is (WGSL, bindings, typed uniforms) and its compilation;
//!   [`stages`]: one module per shader, each building its passes.
//! - [`plan`]: which passes run per frame, in which order; [`readback`]: what comes back;
//!   [`profiler`]: timestamp queries; [`engine::GpuBackend`] ties them together.
//! - [`harness`]: one stage's passes on given inputs, for its parity test.

pub mod context;
pub mod counts;
pub mod engine;
pub mod harness;
pub mod plan;
pub mod profiler;
pub mod readback;
pub mod resources;
pub mod shader;
pub mod stages;

pub use context::GpuContext;
pub use engine::GpuBackend;
