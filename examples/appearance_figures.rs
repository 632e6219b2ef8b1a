//! Figures for the appearance check (README, "Appearance check"): synthetic clips with
//! objects fixed to the net (`attached`, `attached-intact`) through the CPU reference
//! pipeline with the measured net motion (as `detect` runs): the thesis (its damage mask),
//! confirmation alone, and confirmation with the appearance check (at each `--tolerance`). Counted
//! after the background's warm-up: regions on the objects, false regions, tear recall, and
//! the sites.
//!
//! ```text
//! cargo run --release --example appearance_figures -- [--seeds N] [--frames N] [--tolerance T ...] [--set KEY=VALUE ...] SCENE ...
//! ```
//!
//! The objects' pixels are where a frame differs from the same clip rendered without them
//! (they are drawn from their own random stream, so nothing else changes). A region is "on an
//! object" when at least a quarter of its pixels are.

use nettear::cpu::CpuBackend;
use nettear::eval::{Evaluator, SiteEvaluator, SiteRecord};
use nettear::regions::labelled_regions;
use nettear::synth::{scene, shows, SynthClip};
use nettear::{BitMask, Config, Pipeline, Want};

/// Frames of background warm-up left out of the scores (as in `tests/synth_eval.rs`).
const WARMUP: usize = 25;

/// Regions of `mask` with at least a quarter of their pixels on `objects`, and its pixels on
/// them (a region can join an object to a tear beside it).
fn on_objects(mask: &BitMask, objects: &BitMask) -> (u64, u64) {
    let (labels, regions) = labelled_regions(mask);
    let mut hits = vec![0u64; regions.len()];
    for (i, &l) in labels.iter().enumerate() {
        if l != nettear::regions::UNLABELLED && objects.get(i % mask.width, i / mask.width) {
            hits[l as usize] += 1;
        }
    }
    let regions_on = regions
        .iter()
        .zip(&hits)
        .filter(|(r, &h)| 4 * h >= r.area)
        .count() as u64;
    (regions_on, hits.iter().sum())
}

#[derive(Default)]
struct Tally {
    frames: u64,
    on_objects: u64,
    object_pixels: u64,
    objects: u64,
    false_regions: u64,
    gt: u64,
    recalled: u64,
    tears: u64,
    found: u64,
    false_sites: u64,
    after: u64,
    covered: u64,
}

fn main() {
    let (mut seeds, mut frames, mut sets, mut scenes) = (3u64, None, Vec::new(), Vec::new());
    let mut tolerances = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seeds" => seeds = args.next().unwrap().parse().unwrap(),
            "--frames" => frames = Some(args.next().unwrap().parse().unwrap()),
            "--set" => sets.push(args.next().unwrap()),
            "--tolerance" => tolerances.push(args.next().unwrap()),
            _ => scenes.push(a),
        }
    }
    let base = Config::default().with_overrides(&sets).expect("config");
    let mut variants: Vec<(String, Vec<String>)> = vec![
        ("thesis".into(), vec!["confirm.enabled=false".into()]),
        ("confirmation".into(), vec!["confirm.enabled=true".into()]),
    ];
    if tolerances.is_empty() {
        tolerances.push(base.appearance.tolerance.to_string());
    }
    for t in &tolerances {
        variants.push((
            format!("+appearance {t}"),
            vec![
                "confirm.enabled=true".into(),
                "appearance.enabled=true".into(),
                format!("appearance.tolerance={t}"),
            ],
        ));
    }
    for name in &scenes {
        let mut tallies: Vec<Tally> = variants.iter().map(|_| Tally::default()).collect();
        for seed in 1..=seeds {
            let mut params = scene(name).expect("scene");
            params.seed = seed;
            if let Some(n) = frames {
                params.frames = n;
            }
            let clip = SynthClip::new(params.clone());
            (params.plates, params.buoys, params.tether) = (0, 0, false);
            let bare = SynthClip::new(params);
            let objects: Vec<BitMask> = (0..clip.len())
                .map(|i| shows(&clip.frame(i).0, &bare.frame(i).0, 10))
                .collect();
            for ((_, v), t) in variants.iter().zip(&mut tallies) {
                let cfg = base.with_overrides(v).unwrap();
                let mut pipeline = Pipeline::new(Box::new(CpuBackend::new(&cfg)), &cfg);
                let mut eval = Evaluator::new();
                let mut sites = SiteEvaluator::new();
                for (i, object) in objects.iter().enumerate() {
                    let (frame, truth) = clip.frame(i);
                    let r = pipeline.process(&frame, Want::default()).unwrap();
                    if r.skipped {
                        continue;
                    }
                    let mask = match &r.confirmation {
                        Some(c) => {
                            sites.add(i as u64, &truth, &c.confirmed).unwrap();
                            c.confirmed.clone()
                        }
                        None => r.damage.clone().unwrap(),
                    };
                    if i >= WARMUP {
                        eval.add(&truth, &mask).unwrap();
                        let (regions, pixels) = on_objects(&mask, object);
                        t.on_objects += regions;
                        t.object_pixels += pixels;
                        t.objects += object.count();
                    }
                }
                let e = eval.report();
                t.frames += e.frames;
                t.false_regions += e.false_regions;
                t.gt += e.gt_components;
                t.recalled += e.recalled_components;
                if cfg.confirm.enabled {
                    let json = serde_json::to_string(pipeline.sites()).unwrap();
                    let records: Vec<SiteRecord> = serde_json::from_str(&json).unwrap();
                    let s = sites.report(&records);
                    t.tears += s.tears;
                    t.found += s.found;
                    t.false_sites += s.false_sites;
                    t.after += s.frames_after_confirmation;
                    t.covered += s.covered_after_confirmation;
                }
            }
        }
        println!("{name}, seeds 1..={seeds} (frames ≥ {WARMUP}):");
        for ((v, _), t) in variants.iter().zip(&tallies) {
            let per100 = |n: u64| 100.0 * n as f64 / t.frames.max(1) as f64;
            let ratio = |a: u64, b: u64| {
                if b == 0 {
                    "-".to_string()
                } else {
                    format!("{:.3}", a as f64 / b as f64)
                }
            };
            println!(
                "  {v:<16} frames {:>4}  on objects/100 {:>6.2} ({:.4} of their px)  false regions/100 {:>6.2}  tear recall {} ({}/{})  sites: tears {} found {} false {}  recall after conf. {}",
                t.frames,
                per100(t.on_objects),
                t.object_pixels as f64 / t.objects.max(1) as f64,
                per100(t.false_regions),
                ratio(t.recalled, t.gt),
                t.recalled,
                t.gt,
                t.tears,
                t.found,
                t.false_sites,
                ratio(t.covered, t.after),
            );
        }
    }
}
