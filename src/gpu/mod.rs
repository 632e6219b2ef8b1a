//! The GPU engine: every METHOD.md stage as a WGSL compute shader run through wgpu, with all
//! model state resident on the device. [`stages`] describes each shader's bindings once;
//! [`engine::GpuBackend`] records a frame's passes; [`context`] picks an adapter.

pub mod context;
pub mod engine;
pub mod evidence;
pub mod stages;

pub use context::GpuContext;
pub use engine::GpuBackend;
