//! Times the background smoothing (METHOD.md step 6) on the GPU adapter with timestamp
//! queries: every frame is an update frame (`tmcsu.sampling=1`), and the per-frame GPU time of
//! the `median_smooth` passes is reported as the median over the frames, with min and max.
//!
//! `cargo run --release --example median_probe -- [WIDTH HEIGHT [FRAMES [KEY=VALUE ...]]]`
//! (default 640 360 12; e.g. `tmcsu.smoothing_window=63`).

fn main() {
    use nettear::contract::{Backend, Want};
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, d: usize| args.get(i).map_or(d, |s| s.parse().expect("a number"));
    let (w, h, n) = (num(0, 640), num(1, 360), num(2, 12));
    let mut sets = vec!["tmcsu.sampling=1".to_string()];
    sets.extend(args.iter().skip(3).cloned());
    let cfg = nettear::Config::default().with_overrides(&sets).unwrap();
    let ctx = nettear::gpu::GpuContext::new(None).unwrap();
    println!("{}", nettear::gpu::context::describe(&ctx.info));
    let mut gpu = nettear::gpu::GpuBackend::new(&ctx.device, &ctx.queue, &cfg, None).unwrap();
    assert!(
        gpu.set_profiling(true),
        "the adapter offers no timestamp queries"
    );
    let mut ms = Vec::new();
    for i in 0..n {
        // A smooth gradient with noise and a moving blob: a background-like plane.
        let mut d = vec![0u8; 3 * w * h];
        let mut s = 0x9e37_79b9u32 ^ i as u32;
        for y in 0..h {
            for x in 0..w {
                s ^= s << 13;
                s ^= s >> 17;
                s ^= s << 5;
                let blob =
                    (x as i64 - (7 * i % w) as i64).pow(2) + (y as i64 - h as i64 / 2).pow(2) < 900;
                for c in 0..3 {
                    let base = if blob {
                        200
                    } else {
                        40 + (x * 90 / w) + (y * 60 / h) + 20 * c
                    };
                    d[3 * (y * w + x) + c] = (base as u32 + (s >> (8 * c)) % 24) as u8;
                }
            }
        }
        gpu.process(&nettear::RgbFrame::new(w, h, d), Want::default())
            .unwrap();
        let stages = &gpu.last_stats().stage_ms;
        ms.extend(
            stages
                .iter()
                .filter(|(l, _)| *l == "median_smooth")
                .map(|(_, t)| *t),
        );
    }
    ms.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!(
        "{w}x{h} median_smooth per update frame: median {:.2} ms (min {:.2}, max {:.2}, {} frames)",
        ms[ms.len() / 2],
        ms[0],
        ms[ms.len() - 1],
        ms.len()
    );
}
