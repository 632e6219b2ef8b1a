//! Shared by the GPU tests: the adapter (a missing one fails under CI=true, is a reported
//! skip elsewhere) and small deterministic clips.
#![allow(dead_code)] // each test binary uses its own subset

pub mod cli;

use nettear::gpu::GpuContext;
use nettear::RgbFrame;

/// The GPU context, or `None` (with a printed SKIP) when no adapter exists outside CI.
pub fn gpu() -> Option<GpuContext> {
    match GpuContext::new(None) {
        Ok(ctx) => Some(ctx),
        Err(e) if std::env::var("CI").is_ok_and(|v| v == "true") => {
            panic!("CI=true requires a GPU adapter (lavapipe: apt-get install mesa-vulkan-drivers): {e}")
        }
        Err(e) => {
            eprintln!("SKIP: no GPU adapter, GPU test not run: {e}");
            None
        }
    }
}

/// xorshift32, deterministic noise for test frames.
pub struct Rng(pub u32);

impl Rng {
    pub fn next(&mut self) -> u32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        self.0
    }
}

/// A frame of uniform noise.
pub fn noise_frame(w: usize, h: usize, rng: &mut Rng) -> RgbFrame {
    RgbFrame::new(w, h, (0..3 * w * h).map(|_| rng.next() as u8).collect())
}

/// Frame `i` of a panning net over a gradient with a moving blob, noise and a hole: enough
/// structure that every stage (LSPD, motion, background, damage) has work to do.
pub fn net_frame(w: usize, h: usize, i: usize, rng: &mut Rng) -> RgbFrame {
    let mut data = Vec::with_capacity(3 * w * h);
    let pitch = 9;
    for y in 0..h {
        for x in 0..w {
            let nx = x + 2 * i;
            let ny = y + i / 2;
            let hole = (w / 3..w / 3 + 24).contains(&nx.wrapping_sub(2 * i))
                && (h / 4..h / 4 + 24).contains(&y);
            let thread = !hole && (nx % pitch < 2 || ny % pitch < 2);
            let blob = (x as i64 - (5 * i % w.max(1)) as i64).pow(2)
                + (y as i64 - h as i64 / 2).pow(2)
                < 64;
            let n = (rng.next() % 7) as i32 - 3;
            let (r, g, b) = if blob {
                (200, 180, 60)
            } else if thread {
                (170, 190, 150)
            } else {
                (
                    20 + (x * 60 / w.max(1)) as i32,
                    60 + (y * 40 / h.max(1)) as i32,
                    110,
                )
            };
            for v in [r, g, b] {
                data.push((v + n).clamp(0, 255) as u8);
            }
        }
    }
    RgbFrame::new(w, h, data)
}
