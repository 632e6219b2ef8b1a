//! End to end: small clips of a net with plates, buoys and a tether fixed to it (issue 10,
//! part 3) through the CPU reference pipeline with the measured net motion (as `detect`
//! runs). On the intact net confirmation alone confirms the objects (the failure the check
//! is for, so the test can fail) and with the appearance check nothing is; beside tears the
//! check leaves the tears confirmed sites and confirms nothing on the objects. (At this size
//! the tears' clip shows the objects beside them too little for confirmation alone to confirm
//! them; the README's figures at 640×360 show that case.)

use nettear::cpu::CpuBackend;
use nettear::eval::{SiteEvaluator, SiteRecord, SiteReport};
use nettear::regions::{labelled_regions, UNLABELLED};
use nettear::synth::{scene, shows, SynthClip, SynthParams};
use nettear::{BitMask, Config, Pipeline, Want};

/// The scene at 320×240 over `frames` frames.
fn params(name: &str, seed: u64, frames: usize) -> SynthParams {
    SynthParams {
        width: 320,
        height: 240,
        frames,
        seed,
        ..scene(name).unwrap()
    }
}

/// Per frame, the objects' pixels: where the clip differs from itself without them.
fn objects(p: &SynthParams) -> Vec<BitMask> {
    let clip = SynthClip::new(p.clone());
    let bare = SynthClip::new(SynthParams {
        plates: 0,
        buoys: 0,
        tether: false,
        ..p.clone()
    });
    (0..clip.len())
        .map(|i| shows(&clip.frame(i).0, &bare.frame(i).0, 10))
        .collect()
}

/// Confirmed regions with a quarter of their pixels or more on the objects and confirmed
/// pixels on them (a region can join an object to the tear beside it), over the clip, and
/// the sites scored against the tears.
fn run(p: &SynthParams, objects: &[BitMask], appearance: bool) -> (u64, u64, SiteReport) {
    let cfg = Config::default()
        .with_overrides(&[format!("appearance.enabled={appearance}")])
        .unwrap();
    let clip = SynthClip::new(p.clone());
    let mut pipeline = Pipeline::new(Box::new(CpuBackend::new(&cfg)), &cfg);
    let mut sites = SiteEvaluator::new();
    let (mut on_objects, mut pixels) = (0, 0);
    for (i, object) in objects.iter().enumerate() {
        let (frame, truth) = clip.frame(i);
        let r = pipeline.process(&frame, Want::default()).unwrap();
        let Some(c) = &r.confirmation else { continue };
        sites.add(i as u64, &truth, &c.confirmed).unwrap();
        let (labels, regions) = labelled_regions(&c.confirmed);
        let mut hits = vec![0u64; regions.len()];
        for (j, &l) in labels.iter().enumerate() {
            if l != UNLABELLED && object.get(j % frame.width, j / frame.width) {
                hits[l as usize] += 1;
            }
        }
        on_objects += regions
            .iter()
            .zip(&hits)
            .filter(|(r, &h)| 4 * h >= r.area)
            .count() as u64;
        pixels += hits.iter().sum::<u64>();
    }
    let json = serde_json::to_string(pipeline.sites()).unwrap();
    let records: Vec<SiteRecord> = serde_json::from_str(&json).unwrap();
    let report = sites.report(&records);
    eprintln!(
        "appearance {appearance}: {on_objects} regions, {pixels} px on objects\n{report}\n{json}"
    );
    (on_objects, pixels, report)
}

#[test]
fn tears_beside_objects_fixed_to_the_net_stay_confirmed() {
    let p = params("attached", 1, 60);
    let objects = objects(&p);
    let (regions, pixels, s) = run(&p, &objects, true);
    assert_eq!((regions, pixels), (0, 0));
    assert_eq!(s.tears, 2);
    assert_eq!(s.site_recall, Some(1.0));
    assert_eq!((s.false_sites, s.duplicate_sites), (0, 0));
    assert!(s.recall_after_confirmation.unwrap() >= 0.9);
}

#[test]
fn an_intact_net_with_objects_has_no_site() {
    let p = params("attached-intact", 1, 60);
    let objects = objects(&p);
    let (alone, _, s) = run(&p, &objects, false);
    assert!(
        alone > 0 && s.sites > 0,
        "confirmation alone confirms no object here"
    );
    let (regions, pixels, s) = run(&p, &objects, true);
    assert_eq!((regions, pixels, s.sites), (0, 0, 0));
}

/// `--preset adaptive` on the intact net of seed 2 at 640×360, its first 20 frames: while the
/// background is still undefined for most pixels, T_S (upper threshold 70) marks no thread
/// against B = 0, so the overshoot exclusion keeps it, and it marked the water there: FG then
/// covered every mesh opening, the appearance check's only "water" was a plate's own corners,
/// and the plate was confirmed at frame 3 (a false site). `tmcsu.min_defined_percent` (50 in
/// the preset) drops a plane while its background is defined for less than half the frame.
#[test]
fn the_adaptive_preset_confirms_no_object_while_its_background_comes_up() {
    let p = SynthParams {
        frames: 20,
        seed: 2,
        ..scene("attached-intact").unwrap()
    };
    let sites = |sets: &[&str]| {
        let cfg = Config::preset("adaptive")
            .unwrap()
            .with_overrides(sets)
            .unwrap();
        let clip = SynthClip::new(p.clone());
        let mut pipeline = Pipeline::new(Box::new(CpuBackend::new(&cfg)), &cfg);
        for i in 0..clip.len() {
            pipeline.process(&clip.frame(i).0, Want::default()).unwrap();
        }
        pipeline.sites().len()
    };
    assert_eq!(sites(&[]), 0);
    assert!(
        sites(&["tmcsu.min_defined_percent=0"]) > 0,
        "the plate is not confirmed without the stage: the test no longer tests it"
    );
}
