//! The method end to end on synthetic clips with ground truth (CPU reference; the GPU engine
//! equals it bit for bit, see gpu_parity.rs): tears are found, and a net without tears gets
//! (almost) no false regions once the background model has warmed up. The bounds sit well
//! below what the method reaches (see the README) and well above what a broken stage gives:
//! no damage at all, damage everywhere, or noise speckles counted as regions.

use nettear::cpu::CpuBackend;
use nettear::eval::{EvalReport, Evaluator};
use nettear::synth::{SynthClip, SynthParams};
use nettear::{Config, Pipeline, Want};

/// Frames left out while the background model warms up (n·m = 50 would fill the buffer; the
/// background is usable after a few updates).
const WARM_UP: usize = 25;

fn run(tears: usize, seed: u64) -> EvalReport {
    let config = Config::default();
    let clip = SynthClip::new(SynthParams {
        frames: 80,
        width: 320,
        height: 180,
        seed,
        tears,
        ..Default::default()
    });
    let mut pipeline = Pipeline::new(Box::new(CpuBackend::new(&config)), &config);
    let mut eval = Evaluator::new();
    for (i, (frame, gt)) in clip.iter().enumerate() {
        let r = pipeline.process(&frame, Want::default()).unwrap();
        if i >= WARM_UP {
            match &r.damage {
                Some(d) => eval.add(&gt, d).unwrap(),
                None => eval.add_missing(),
            }
        }
    }
    eval.report()
}

#[test]
fn tears_are_found() {
    for seed in [1, 2] {
        let r = run(2, seed);
        assert!(r.gt_components > 0, "seed {seed}: the clip shows tears");
        assert!(r.tear_recall.unwrap() >= 0.7, "seed {seed}: {r}");
        assert!(r.pixel_iou.unwrap() >= 0.5, "seed {seed}: {r}");
        assert!(r.region_precision.unwrap() >= 0.9, "seed {seed}: {r}");
    }
}

#[test]
fn an_intact_net_has_few_false_regions() {
    for seed in [1, 3] {
        let r = run(0, seed);
        assert_eq!(r.frames, 80 - WARM_UP as u64);
        assert!(
            r.false_regions_per_100_frames.unwrap() <= 5.0,
            "seed {seed}: {r}"
        );
    }
}
