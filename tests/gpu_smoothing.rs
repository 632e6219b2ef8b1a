//! The GPU smoothing (METHOD.md step 6, shaders/median_smooth.wgsl) equals the CPU reference
//! bit for bit, driven through the whole pipeline with B following the frames: windows from
//! 1 to 255 (below, at and above the shader's 32-column strip, the one-pass-per-32-pixel mid
//! run of wider windows, and the largest), frames narrower than the window, widths that are
//! not multiples of 4 or 32, heights over several chunks, and backgrounds of noise (several
//! coarse bins per invocation), few levels (large jumps) and steep ramps (up to all sixteen
//! bins per invocation, the worst case for llvmpipe's loop budget).

mod common;

use common::{gpu, net_frame, noise_frame, Rng};
use nettear::contract::{Backend, BackendFrame, Want};
use nettear::cpu::CpuBackend;
use nettear::frame::Plane;
use nettear::gpu::GpuBackend;
use nettear::{Config, RgbFrame};

const STAGES: Want = Want {
    foreground: false,
    stages: true,
};

/// A configuration where B is each frame's filtered planes: every frame an update frame, one
/// sample, no preservation, every DDT off (so nothing blocks, and nothing is a duplicate).
fn follow_frames(window: u32) -> Config {
    let mut sets = vec![
        "tmcsu.sampling=1".to_string(),
        "tmcsu.buffer_size=1".to_string(),
        "tmcsu.preservation=0".to_string(),
        "frame_error.duplicate_motion_percent=0".to_string(),
        format!("tmcsu.smoothing_window={window}"),
    ];
    for stage in ["lspd", "single_difference", "tmcsu"] {
        for plane in ["r", "g", "b", "s", "v"] {
            for side in ["lower", "upper"] {
                sets.push(format!("{stage}.thresholds.{plane}.{side}=0"));
            }
        }
    }
    Config::default().with_overrides(&sets).unwrap()
}

/// Runs both engines over `frames` and asserts that B is the frame's filtered planes and that
/// B̃ agrees.
fn assert_smoothing(ctx: &nettear::gpu::GpuContext, window: u32, frames: &[RgbFrame]) {
    let config = follow_frames(window);
    let mut cpu = CpuBackend::new(&config);
    let mut gpu = GpuBackend::new(&ctx.device, &ctx.queue, &config, None).expect("GPU engine");
    let mut smoothed = 0;
    for (i, f) in frames.iter().enumerate() {
        let what = format!("{}x{} window {window} frame {i}", f.width, f.height);
        let (a, b) = (
            cpu.process(f, STAGES).unwrap(),
            gpu.process(f, STAGES).unwrap(),
        );
        let (BackendFrame::Accepted(a), BackendFrame::Accepted(b)) = (&a, &b) else {
            assert_eq!(a, b, "{what}: skip decision");
            continue;
        };
        let (s, t) = (a.stages.as_ref().unwrap(), b.stages.as_ref().unwrap());
        assert_eq!(s.background, s.filtered, "{what}: B is not the frame");
        assert_eq!(s.background, t.background, "{what}: B differs");
        for (c, (p, q)) in s.smoothed.iter().zip(&t.smoothed).enumerate() {
            assert_planes(p, q, &format!("{what} plane {c}"));
        }
        smoothed += 1;
    }
    assert!(smoothed > 0, "no frame was accepted");
}

fn assert_planes(want: &Plane, got: &Plane, what: &str) {
    if want == got {
        return;
    }
    let i = (0..want.data.len())
        .find(|&i| want.data[i] != got.data[i])
        .unwrap();
    panic!(
        "{what}: B̃ differs first at ({}, {}): cpu {} gpu {}",
        i % want.width,
        i / want.width,
        want.data[i],
        got.data[i]
    );
}

/// Blocks of 4×4 pixels, each one of three colours: planes with few levels.
fn levels_frame(w: usize, h: usize, rng: &mut Rng) -> RgbFrame {
    let colours = [[0, 0, 0], [255, 128, 9], [30, 250, 140]];
    let pick: Vec<usize> = (0..w.div_ceil(4) * h.div_ceil(4))
        .map(|_| (rng.next() % 3) as usize)
        .collect();
    let mut data = Vec::with_capacity(3 * w * h);
    for y in 0..h {
        for x in 0..w {
            data.extend(colours[pick[(y / 4) * w.div_ceil(4) + x / 4]]);
        }
    }
    RgbFrame::new(w, h, data)
}

/// A ramp over all 256 levels every `period` pixels along x + 2y, with a little noise: the
/// medians cross many coarse bins within one invocation's strip and chunk.
fn ramp_frame(w: usize, h: usize, period: usize, rng: &mut Rng) -> RgbFrame {
    let mut data = Vec::with_capacity(3 * w * h);
    for y in 0..h {
        for x in 0..w {
            let v = ((x + 2 * y) % period * 255 / (period - 1).max(1)) as u32;
            let n = rng.next() % 5;
            data.extend([(v + n).min(255) as u8, (255 - v) as u8, ((v / 2) + n) as u8]);
        }
    }
    RgbFrame::new(w, h, data)
}

fn clip(w: usize, h: usize, seed: u32) -> Vec<RgbFrame> {
    let mut rng = Rng(seed);
    vec![
        noise_frame(w, h, &mut rng),
        levels_frame(w, h, &mut rng),
        ramp_frame(w, h, 64, &mut rng),
        noise_frame(w, h, &mut rng),
    ]
}

#[test]
fn windows_and_awkward_sizes() {
    let Some(ctx) = gpu() else { return };
    for window in [1, 3, 5, 31, 33, 63, 129, 255] {
        for (w, h) in [(1, 1), (3, 2), (5, 40), (31, 17), (65, 7), (97, 130)] {
            assert_smoothing(&ctx, window, &clip(w, h, (w * 131 + h * 7) as u32 + window));
        }
    }
}

#[test]
fn many_bins_per_invocation_and_chunks() {
    let Some(ctx) = gpu() else { return };
    // Steep ramps: up to all sixteen coarse bins in one 32-column strip of a chunk, over
    // three chunks (of at most 192 rows; 64 for windows over 127) and a strip that ends
    // mid-word.
    let mut rng = Rng(11);
    let frames: Vec<RgbFrame> = [16, 40, 256]
        .iter()
        .map(|&period| ramp_frame(70, 400, period, &mut rng))
        .collect();
    for window in [31, 127, 255] {
        assert_smoothing(&ctx, window, &frames);
    }
}

#[test]
fn net_clip_at_a_larger_size() {
    let Some(ctx) = gpu() else { return };
    let mut rng = Rng(5);
    let frames: Vec<RgbFrame> = (0..3).map(|i| net_frame(250, 170, i, &mut rng)).collect();
    assert_smoothing(&ctx, 31, &frames);
}
