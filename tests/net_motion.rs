//! Net motion on bad input (issue 9): a clip of one frame, and frames with no texture at all,
//! run through the whole pipeline on both engines and report the motion as lost.

mod common;

use common::{gpu, Rng};
use nettear::contract::NetMotion;
use nettear::cpu::CpuBackend;
use nettear::gpu::GpuBackend;
use nettear::pipeline::{Backend, Pipeline, Want};
use nettear::{Config, RgbFrame};

/// Each frame's motion (None for skipped frames) through a pipeline on `backend`.
fn motions(
    backend: Box<dyn Backend>,
    config: &Config,
    frames: &[RgbFrame],
) -> Vec<Option<NetMotion>> {
    let mut p = Pipeline::new(backend, config);
    frames
        .iter()
        .map(|f| p.process(f, Want::default()).unwrap().net_motion)
        .collect()
}

/// Both engines (the GPU one where an adapter exists) over `frames`, with equal results.
fn both(config: &Config, frames: &[RgbFrame]) -> Vec<Option<NetMotion>> {
    let cpu = motions(Box::new(CpuBackend::new(config)), config, frames);
    if let Some(ctx) = gpu() {
        let engine = GpuBackend::new(&ctx.device, &ctx.queue, config, None).unwrap();
        assert_eq!(motions(Box::new(engine), config, frames), cpu);
    }
    cpu
}

#[test]
fn a_clip_of_one_frame_has_lost_motion() {
    let clip = nettear::synth::SynthClip::new(nettear::synth::SynthParams {
        frames: 1,
        width: 160,
        height: 90,
        ..Default::default()
    });
    let frames: Vec<RgbFrame> = clip.iter().map(|(f, _)| f).collect();
    assert_eq!(both(&Config::default(), &frames), [Some(NetMotion::LOST)]);
}

#[test]
fn frames_without_texture_have_lost_motion() {
    // Flat frames whose level changes (so none is a duplicate): no LSPD point anywhere. Then
    // faint noise (±1 grey level): below LSPD's thresholds, as empty.
    let mut rng = Rng(7);
    let frames: Vec<RgbFrame> = (0..6)
        .map(|i| RgbFrame::new(96, 64, vec![40 + 30 * i as u8; 3 * 96 * 64]))
        .chain((0..4).map(|i| {
            RgbFrame::new(
                96,
                64,
                (0..3 * 96 * 64)
                    .map(|_| 120 + 40 * (i % 2) as u8 + (rng.next() % 2) as u8)
                    .collect(),
            )
        }))
        .collect();
    let config = Config::default()
        .with_overrides(&["frame_error.duplicate_motion_percent=0"])
        .unwrap();
    let got = both(&config, &frames);
    assert_eq!(got.len(), frames.len());
    for (i, m) in got.iter().enumerate() {
        let m = m.expect("every frame accepted");
        assert!(m.lost && m.confidence == 0, "frame {i}: {m:?}");
    }
}
