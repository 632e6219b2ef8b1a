//! End to end: synthetic clips ([`nettear::synth`]) through the CPU reference pipeline, scored
//! with [`nettear::eval`]. The bounds are the measured numbers with a margin, so a change in
//! the method or the scene that costs detections or adds false damage shows up here.
//!
//! The scene is the sparse net with a hovering start ([`NetStyle::Sparse`],
//! [`SynthParams::hover`]): the one in which every stage, the TMCSU background included, does
//! its part. 240×180 frames: large enough for a 29-px disc inside a tear and several meshes
//! around it, small enough that two 80-frame clips run in a few seconds.

use nettear::cpu::CpuBackend;
use nettear::eval::{EvalReport, Evaluator};
use nettear::synth::{NetStyle, SynthClip, SynthParams};
use nettear::{Config, Pipeline, Want};

/// Background warm-up, in input frames: the settling camera gives the first three background
/// samples (k = 0, 5, 10) time to define the model, plus a margin.
const WARMUP: usize = 25;

struct Run {
    report: EvalReport,
    /// Input frames the pipeline skipped as duplicates.
    skipped: Vec<usize>,
    /// After warm-up: frames where the temporal foreground FG^T was in use (some plane not
    /// dropped by overshoot exclusion), and the mean share of undefined background pixels.
    temporal_frames: usize,
    undefined_share: f64,
}

fn run(params: SynthParams) -> (SynthClip, Run) {
    let cfg = Config::default();
    let clip = SynthClip::new(params);
    let mut pipeline = Pipeline::new(Box::new(CpuBackend::new(&cfg)), &cfg);
    let mut eval = Evaluator::new();
    let (mut skipped, mut temporal_frames, mut undefined, mut scored) = (vec![], 0, 0.0, 0);
    for i in 0..clip.len() {
        let (frame, truth) = clip.frame(i);
        let r = pipeline.process(&frame, Want::default()).unwrap();
        if r.skipped {
            skipped.push(i);
            if i >= WARMUP {
                eval.add_missing();
            }
            continue;
        }
        if i < WARMUP {
            continue;
        }
        let counts = r.counts.unwrap();
        if counts.dropped.iter().any(|d| !d) {
            temporal_frames += 1;
        }
        undefined += counts.background_zero[4] as f64 / (frame.width * frame.height) as f64;
        scored += 1;
        eval.add(&truth, r.damage.as_ref().unwrap()).unwrap();
    }
    let report = eval.report();
    eprintln!(
        "{:?}\nskipped {skipped:?} duplicates {:?}\n{report}",
        clip.params(),
        clip.duplicates()
    );
    let run = Run {
        report,
        skipped,
        temporal_frames,
        undefined_share: undefined / scored as f64,
    };
    (clip, run)
}

fn params(seed: u64, tears: usize, dup_rate: f64) -> SynthParams {
    SynthParams {
        frames: 80,
        width: 240,
        height: 180,
        seed,
        tears,
        fish: true,
        dup_rate,
        net: NetStyle::Sparse,
        hover: true,
        ..SynthParams::default()
    }
}

#[test]
fn tears_are_found_and_duplicates_skipped() {
    // Three tears (hole, L-tear, vertical), fish, about four duplicate frames.
    let (clip, run) = run(params(2, 3, 0.05));
    let r = &run.report;

    // Step 11 on the generator's duplicates: each is skipped; other frames only before the
    // camera cruises (while it hovers, every other frame barely differs from the last accepted).
    let dups = clip.duplicates();
    assert!(!dups.is_empty());
    assert!(
        dups.iter().all(|d| run.skipped.contains(d)),
        "every duplicate is skipped"
    );
    let settle = clip.settle_frames();
    assert!(
        run.skipped.iter().all(|i| dups.contains(i) || *i < settle),
        "{:?}",
        run.skipped
    );

    // The scene exercises the background model: after warm-up it is defined for most pixels
    // and its foreground is used in (nearly) every frame.
    assert!(
        run.undefined_share < 0.4,
        "undefined background {:.2}",
        run.undefined_share
    );
    assert!(run.temporal_frames as u64 >= r.frames * 9 / 10);

    // Measured (seed 2): recall 0.91 (50 of 55), precision 1.0, 0 false regions, IoU 0.91.
    assert!(r.gt_components >= 40, "tears in view: {}", r.gt_components);
    assert!(r.tear_recall.unwrap() >= 0.8, "{r}");
    assert!(r.region_precision.unwrap() >= 0.9, "{r}");
    assert!(r.false_regions_per_100_frames.unwrap() <= 5.0, "{r}");
    assert!(r.pixel_iou.unwrap() >= 0.75, "{r}");
}

#[test]
fn intact_net_with_fish_has_few_false_regions() {
    let (clip, run) = run(params(2, 0, 0.0));
    let r = &run.report;
    assert_eq!(r.gt_pixels, 0);
    // Only frames of the hovering start are skipped.
    let settle = clip.settle_frames();
    assert!(run.skipped.iter().all(|&i| i < settle), "{:?}", run.skipped);
    // Measured (seed 2): 0 false regions in 55 frames with fish passing.
    assert!(r.false_regions_per_100_frames.unwrap() <= 4.0, "{r}");
}
