//! End to end: synthetic clips through the CPU reference pipeline with confirmation on (issue
//! 9), with the measured net motion (as `detect` runs) and with the clip's true camera path
//! as the motion, scored with [`nettear::eval`]: the
//! confirmed damage against the thesis mask, and the sites. The bounds are the targets of
//! issue 9; a control run with the motion's sign flipped (evidence carried the wrong way)
//! must miss them, so a broken evidence shift or rule shows up here.

use nettear::cpu::CpuBackend;
use nettear::eval::{Evaluator, SiteEvaluator, SiteRecord, SiteReport};
use nettear::pipeline::NetMotion;
use nettear::synth::{SynthClip, SynthParams};
use nettear::{Config, Pipeline, Want};

/// Frames of background warm-up left out of the pixel scores (as in `tests/synth_eval.rs`).
const WARMUP: usize = 25;

struct Scores {
    thesis_false: u64,
    confirmed_false: u64,
    sites: SiteReport,
}

/// The true motion as integers following the rounded accumulated path; `sign` −1 flips it.
fn motion(clip: &SynthClip, sign: i32) -> Vec<NetMotion> {
    let (mut path, mut applied) = ([0.0f64; 2], [0i64; 2]);
    (0..clip.len())
        .map(|i| {
            let (dx, dy) = clip.true_motion(i);
            path = [path[0] + dx, path[1] + dy];
            let now = [path[0].round() as i64, path[1].round() as i64];
            let m = NetMotion {
                dx: sign * (now[0] - applied[0]) as i32,
                dy: sign * (now[1] - applied[1]) as i32,
                confidence: 1000,
                lost: i == 0,
                ..Default::default()
            };
            applied = now;
            m
        })
        .collect()
}

/// Runs the clip with the true motion times `sign` as the oracle, or (`None`) with the
/// motion the engine measures.
fn run(params: SynthParams, sign: Option<i32>) -> Scores {
    run_with(params, sign, Config::default())
}

/// [`run`] with configuration `cfg`.
fn run_with(params: SynthParams, sign: Option<i32>, cfg: Config) -> Scores {
    let clip = SynthClip::new(params);
    let mut pipeline = Pipeline::new(Box::new(CpuBackend::new(&cfg)), &cfg);
    if let Some(sign) = sign {
        let m = motion(&clip, sign);
        pipeline.set_motion_oracle(Box::new(move |i| m[i as usize]));
    }
    let (mut thesis, mut confirmed) = (Evaluator::new(), Evaluator::new());
    let mut sites = SiteEvaluator::new();
    for i in 0..clip.len() {
        let (frame, truth) = clip.frame(i);
        let r = pipeline.process(&frame, Want::default()).unwrap();
        if r.skipped {
            continue;
        }
        let c = r
            .confirmation
            .as_ref()
            .expect("confirmation is on by default and in the adaptive preset");
        assert_eq!(c.regions.len(), r.regions.len());
        sites.add(i as u64, &truth, &c.confirmed).unwrap();
        if i >= WARMUP {
            thesis.add(&truth, r.damage.as_ref().unwrap()).unwrap();
            confirmed.add(&truth, &c.confirmed).unwrap();
        }
    }
    let json = serde_json::to_string(pipeline.sites()).unwrap();
    let records: Vec<SiteRecord> = serde_json::from_str(&json).unwrap();
    let s = Scores {
        thesis_false: thesis.report().false_regions,
        confirmed_false: confirmed.report().false_regions,
        sites: sites.report(&records),
    };
    eprintln!(
        "motion {sign:?}: false regions thesis {} confirmed {}\n{}\n{json}",
        s.thesis_false, s.confirmed_false, s.sites
    );
    s
}

/// The dense net panning from the first frame (damage rests on LSPD and SD), fish in front.
fn scene(seed: u64, tears: usize) -> SynthParams {
    SynthParams {
        frames: 80,
        width: 320,
        height: 240,
        seed,
        tears,
        ..SynthParams::default()
    }
}

/// The bounds of issue 9 for a clip with one tear.
fn assert_one_confirmed_site(s: &Scores) {
    assert!(s.sites.tears >= 1, "the tear is visible ≥ 8 frames");
    assert_eq!(s.sites.site_recall, Some(1.0));
    assert_eq!((s.sites.duplicate_sites, s.sites.false_sites), (0, 0));
    assert!(s.sites.recall_after_confirmation.unwrap() >= 0.95);
    assert!(s
        .sites
        .latency
        .iter()
        .all(|l| matches!(l, Some(d) if *d <= 4)));
    assert!(s.confirmed_false <= s.thesis_false);
}

#[test]
fn a_tear_is_one_confirmed_site_and_a_wrong_motion_is_caught() {
    assert_one_confirmed_site(&run(scene(2, 1), Some(1)));

    // Evidence carried against the net's motion: the tear smears, nothing holds still.
    let broken = run(scene(2, 1), Some(-1));
    let missed = broken.sites.site_recall != Some(1.0)
        || broken.sites.recall_after_confirmation.unwrap_or(0.0) < 0.95
        || broken
            .sites
            .latency
            .iter()
            .any(|l| !matches!(l, Some(d) if *d <= 4));
    assert!(missed, "the flipped motion should fail the bounds");
}

#[test]
fn a_tear_free_net_with_fish_has_no_site() {
    let s = run(scene(4, 0), Some(1));
    assert_eq!(s.sites.sites, 0);
    assert_eq!(s.confirmed_false, 0);
}

/// The same bounds with the motion the engine measures, as `detect` runs.
#[test]
fn measured_motion_meets_the_same_bounds() {
    assert_one_confirmed_site(&run(scene(2, 1), None));
    let s = run(scene(4, 0), None);
    assert_eq!(s.sites.sites, 0);
    assert_eq!(s.confirmed_false, 0);
}

/// A pan of 40 px a frame at 640×360 (`fast-pan` seed 1, dark threads) under `--preset
/// adaptive`, with the measured motion: both tears one site each, confirmed within 4 frames
/// of full view. Before the shortest half of the moving samples and SD in net coordinates
/// the L-shaped tear waited 7 frames (B̃ leaned to the dark threads, T_c covered the tear)
/// and the vertical one had no site (SD_k covered 43 % of it); the control without SD in net
/// coordinates still misses the vertical one.
#[test]
fn a_fast_pan_gives_both_tears_a_site_under_the_adaptive_preset() {
    let params = SynthParams {
        seed: 1,
        ..nettear::synth::scene("fast-pan").unwrap()
    };
    let adaptive = Config::preset("adaptive").unwrap();
    let s = run_with(params.clone(), None, adaptive);
    assert_eq!(s.sites.tears, 2);
    assert_eq!(s.sites.site_recall, Some(1.0));
    assert_eq!((s.sites.duplicate_sites, s.sites.false_sites), (0, 0));
    assert!(
        s.sites
            .latency
            .iter()
            .all(|l| matches!(l, Some(d) if *d <= 4)),
        "{:?}",
        s.sites.latency
    );
    assert_eq!(s.confirmed_false, 0);
    let sd_k = adaptive
        .with_overrides(&["single_difference.follow_net=false"])
        .unwrap();
    let control = run_with(params, None, sd_k);
    assert!(control.sites.site_recall < Some(1.0), "SD_k hides a tear");
}
