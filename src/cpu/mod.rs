//! The CPU reference implementation: one module per METHOD.md step, integer-only.
