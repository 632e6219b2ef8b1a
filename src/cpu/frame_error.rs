//! Step 11, frame error correction (METHOD.md; thesis 3.2.2): an input frame whose motion
//! indicator against the last accepted frame is below the limit (set pixels · 100 < percent ·
//! W · H) is a duplicate, skipped before any state changes. The first frame is always
//! accepted (the caller does not ask). Mirrored by `shaders/frame_error.wgsl`, which makes the
//! same decision on the device.

/// Step 11: whether a frame with `motion` set SD pixels is a duplicate of the last accepted one.
pub fn is_duplicate(motion: u64, width: usize, height: usize, percent: u32) -> bool {
    motion * 100 < percent as u64 * (width * height) as u64
}
