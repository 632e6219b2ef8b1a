fn main() {
    use nettear::pipeline::{Backend, Want};
    let (w, h) = (640, 360);
    let cfg = nettear::Config::default();
    let frames: Vec<nettear::RgbFrame> = (0..10)
        .map(|i| {
            let mut d = vec![0u8; 3 * w * h];
            for (j, v) in d.iter_mut().enumerate() {
                *v = ((j * 7 + i * 13) % 251) as u8 ^ ((j / 3 % w + i * 3) % 9 * 20) as u8;
            }
            nettear::RgbFrame::new(w, h, d)
        })
        .collect();
    let ctx = nettear::gpu::GpuContext::new(None).unwrap();
    println!("{}", nettear::gpu::context::describe(&ctx.info));
    let mut cpu = nettear::cpu::CpuBackend::new(&cfg);
    let mut gpu = nettear::gpu::GpuBackend::new(&ctx.device, &ctx.queue, &cfg, None).unwrap();
    let mut prof = nettear::gpu::GpuBackend::new(&ctx.device, &ctx.queue, &cfg, None).unwrap();
    assert!(prof.set_profiling(true));
    let mut tot = std::collections::BTreeMap::new();
    for f in &frames {
        prof.process(f, Want::default()).unwrap();
        for (l, ms) in &prof.last_stats().stage_ms {
            *tot.entry(*l).or_insert(0.0) += ms / frames.len() as f64;
        }
    }
    for (l, ms) in &tot {
        println!("{l:20} {ms:8.2} ms");
    }
    println!(
        "dispatches {} bytes/px {}",
        prof.last_stats().dispatches,
        prof.last_stats().bytes as f64 / (w * h) as f64
    );
    for (name, b) in [
        ("cpu", &mut cpu as &mut dyn Backend),
        ("gpu", &mut gpu as &mut dyn Backend),
    ] {
        let t = std::time::Instant::now();
        for f in &frames {
            b.process(f, Want::default()).unwrap();
        }
        println!("{name}: {:.1} ms/frame", t.elapsed().as_secs_f64() * 100.0);
    }
}
