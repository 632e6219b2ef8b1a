//! Streaming (issue 11): frames submitted several at a time ([`Pipeline::submit`] /
//! [`Pipeline::next_result`], [`Backend::submit`] / [`Backend::receive`]) give exactly the
//! one-frame-at-a-time results, in input order, on both engines; two pipelines sharing one
//! GPU device and queue, interleaved, each give what they give alone.

mod common;

use common::gpu;
use nettear::contract::{Backend, BackendFrame, Want};
use nettear::cpu::CpuBackend;
use nettear::gpu::GpuBackend;
use nettear::pipeline::{FrameResult, Pipeline};
use nettear::{Config, Error, RgbFrame};

const STAGES: Want = Want {
    foreground: true,
    stages: true,
};

/// 30 frames of the `attached` scene (objects on the net, duplicates) at 173×101, a size no
/// multiple of a tile or a mask word.
fn clip(seed: u64, dup_rate: f64) -> Vec<RgbFrame> {
    let clip = nettear::synth::SynthClip::new(nettear::synth::SynthParams {
        frames: 30,
        width: 173,
        height: 101,
        seed,
        dup_rate,
        ..nettear::synth::scene("attached").unwrap()
    });
    clip.iter().map(|(f, _)| f).collect()
}

/// The adaptive preset (every stage beyond the thesis, confirmation on) with a short
/// sampling period and ring, so that update and non-update frames and a full ring occur.
fn adaptive() -> Config {
    Config::preset("adaptive")
        .unwrap()
        .with_overrides(&["damage.radius=8", "tmcsu.sampling=2", "tmcsu.buffer_size=4"])
        .unwrap()
}

/// The thesis preset, sampling every third accepted frame.
fn thesis() -> Config {
    Config::preset("thesis")
        .unwrap()
        .with_overrides(&["damage.radius=8", "tmcsu.sampling=3", "tmcsu.buffer_size=4"])
        .unwrap()
}

/// One frame at a time with [`Pipeline::process`].
fn one_at_a_time(mut p: Pipeline, frames: &[RgbFrame], want: Want) -> Vec<FrameResult> {
    frames.iter().map(|f| p.process(f, want).unwrap()).collect()
}

/// Every frame through [`Pipeline::submit`], results taken only when `depth` are in flight
/// and at the end.
fn streamed(mut p: Pipeline, depth: usize, frames: &[RgbFrame], want: Want) -> Vec<FrameResult> {
    p.set_depth(depth);
    let mut out = Vec::new();
    for f in frames {
        if p.in_flight() >= depth {
            out.push(p.next_result().unwrap().unwrap());
        }
        p.submit(f, want).unwrap();
        assert!(p.in_flight() <= depth);
    }
    while let Some(r) = p.next_result() {
        out.push(r.unwrap());
    }
    out
}

/// The results are those of every input frame in order, and the clip exercised skips,
/// update and non-update frames.
fn assert_clip_covered(results: &[FrameResult], frames: usize) {
    let indices: Vec<u64> = results.iter().map(|r| r.index).collect();
    assert_eq!(
        indices,
        (0..frames as u64).collect::<Vec<_>>(),
        "input order"
    );
    let skipped = results.iter().filter(|r| r.skipped).count();
    let updates = results.iter().filter(|r| r.update).count();
    let accepted = results.len() - skipped;
    assert!(
        skipped > 0 && updates > 1 && accepted > updates,
        "skipped {skipped}, updates {updates}, accepted {accepted}"
    );
}

/// Equal frame by frame, naming the first that differs.
fn assert_same(a: &[FrameResult], b: &[FrameResult], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: frames");
    for (x, y) in a.iter().zip(b) {
        assert!(x == y, "{what}: frame {} differs", x.index);
    }
}

fn cpu_pipeline(config: &Config) -> Pipeline {
    Pipeline::new(Box::new(CpuBackend::new(config)), config)
}

fn gpu_pipeline(ctx: &nettear::gpu::GpuContext, config: &Config) -> Pipeline {
    let engine = GpuBackend::new(&ctx.device, &ctx.queue, config, None).expect("GPU engine");
    Pipeline::new(Box::new(engine), config)
}

#[test]
fn cpu_streamed_equals_one_at_a_time() {
    let frames = clip(3, 0.15);
    for config in [adaptive(), thesis()] {
        let want = one_at_a_time(cpu_pipeline(&config), &frames, STAGES);
        assert_clip_covered(&want, frames.len());
        assert!(want.iter().any(|r| r.confirmation.is_some()) == config.confirm.enabled);
        for depth in [1, 3] {
            let got = streamed(cpu_pipeline(&config), depth, &frames, STAGES);
            assert_same(&want, &got, &format!("cpu depth {depth}"));
        }
    }
}

#[test]
fn gpu_streamed_equals_one_at_a_time_and_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let frames = clip(3, 0.15);
    for config in [adaptive(), thesis()] {
        let cpu = one_at_a_time(cpu_pipeline(&config), &frames, STAGES);
        let want = one_at_a_time(gpu_pipeline(&ctx, &config), &frames, STAGES);
        assert_clip_covered(&want, frames.len());
        assert_same(&cpu, &want, "gpu one at a time vs cpu");
        for (depth, w) in [(3, STAGES), (3, Want::default()), (5, STAGES)] {
            let got = streamed(gpu_pipeline(&ctx, &config), depth, &frames, w);
            if w == STAGES {
                assert_same(&want, &got, &format!("gpu depth {depth}"));
            } else {
                // Without the stage images, everything else is the same.
                let bare: Vec<FrameResult> = want
                    .iter()
                    .cloned()
                    .map(|mut r| {
                        (r.stages, r.foreground) = (None, None);
                        r
                    })
                    .collect();
                assert_same(&bare, &got, &format!("gpu depth {depth}, no stages"));
            }
        }
    }
}

/// The engine alone: every frame submitted before any is received (more in flight than a
/// pipeline would keep), returned in order and equal to one at a time.
#[test]
fn gpu_engine_holds_a_whole_clip_in_flight() {
    let Some(ctx) = gpu() else { return };
    let config = adaptive();
    let frames = clip(5, 0.2);
    let engine = || GpuBackend::new(&ctx.device, &ctx.queue, &config, None).unwrap();
    let mut one = engine();
    let want: Vec<BackendFrame> = frames
        .iter()
        .map(|f| one.process(f, STAGES).unwrap())
        .collect();
    let mut all = engine();
    for (i, f) in frames.iter().enumerate() {
        all.submit(f, STAGES).unwrap();
        assert_eq!(all.in_flight(), i + 1);
    }
    assert!(matches!(
        all.process(&frames[0], STAGES),
        Err(Error::InFlight { in_flight: 30 })
    ));
    for (i, w) in want.iter().enumerate() {
        assert!(&all.receive().unwrap() == w, "frame {i}");
    }
    assert_eq!(all.in_flight(), 0);
    assert!(matches!(all.receive(), Err(Error::NothingInFlight)));
}

/// Two pipelines on one device and queue, with different configurations and clips, their
/// frames interleaved (one submitted while the other's are in flight): each equals its
/// run alone.
#[test]
fn two_gpu_pipelines_on_one_device_do_not_interfere() {
    let Some(ctx) = gpu() else { return };
    let (ca, cb) = (adaptive(), thesis());
    let (fa, fb) = (clip(3, 0.15), clip(7, 0.1));
    let alone_a = one_at_a_time(gpu_pipeline(&ctx, &ca), &fa, STAGES);
    let alone_b = one_at_a_time(gpu_pipeline(&ctx, &cb), &fb, STAGES);
    let (mut pa, mut pb) = (gpu_pipeline(&ctx, &ca), gpu_pipeline(&ctx, &cb));
    let (mut ra, mut rb) = (Vec::new(), Vec::new());
    for (a, b) in fa.iter().zip(&fb) {
        for (p, f, out) in [(&mut pa, a, &mut ra), (&mut pb, b, &mut rb)] {
            if p.in_flight() >= p.depth() {
                out.push(p.next_result().unwrap().unwrap());
            }
            p.submit(f, STAGES).unwrap();
        }
    }
    for (p, out) in [(&mut pa, &mut ra), (&mut pb, &mut rb)] {
        while let Some(r) = p.next_result() {
            out.push(r.unwrap());
        }
    }
    assert_same(&alone_a, &ra, "pipeline a interleaved");
    assert_same(&alone_b, &rb, "pipeline b interleaved");
}

/// A frame of the wrong size is refused at submit and changes nothing: the frames in flight
/// and the ones after it come out as without it; `process` refuses to run beside frames in
/// flight.
#[test]
fn submit_checks_the_size_and_process_the_frames_in_flight() {
    let config = thesis();
    let frames = clip(3, 0.15);
    let want = one_at_a_time(cpu_pipeline(&config), &frames[..8], Want::default());
    let mut p = cpu_pipeline(&config);
    let small = RgbFrame::new(8, 8, vec![0; 8 * 8 * 3]);
    let mut got = Vec::new();
    for (i, f) in frames[..8].iter().enumerate() {
        p.submit(f, Want::default()).unwrap();
        if i == 4 {
            assert!(matches!(
                p.submit(&small, Want::default()),
                Err(Error::FrameSize { index: 5, .. })
            ));
            assert!(matches!(
                p.process(f, Want::default()),
                Err(Error::InFlight { .. })
            ));
        }
        if p.in_flight() == 3 {
            got.push(p.next_result().unwrap().unwrap());
        }
    }
    while let Some(r) = p.next_result() {
        got.push(r.unwrap());
    }
    assert!(p.next_result().is_none());
    assert_same(&want, &got, "with a refused frame");
}
