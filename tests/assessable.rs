//! The assessable area (issue 13) on frames without a resolvable net: plain water, black
//! frames and a fully blurred net give 0 % assessable, no confirmed damage, no site, no
//! assessed coverage and no error — while the thesis's damage mask flags them whole. An intact
//! net with fish in front is assessable everywhere. (Enclosed tears: `cpu::assessable`'s unit
//! tests; the scenes' figures: README.)

mod common;

use nettear::config::Config;
use nettear::cpu::CpuBackend;
use nettear::synth::{SynthClip, SynthParams};
use nettear::{Pipeline, RgbFrame, Want};

/// The stage on, with the overshoot judged inside the area as in `--preset adaptive` (an
/// empty area judges the frame).
fn config() -> Config {
    Config::default()
        .with_overrides(&[
            "assess.enabled=true",
            "assess.overshoot_inside=true",
            "damage.radius=8",
        ])
        .unwrap()
}

/// Runs the pipeline (CPU reference) with the stage on; returns per accepted frame the
/// assessable share in permille, and the pipeline.
fn run(frames: &[RgbFrame]) -> (Vec<u64>, Pipeline) {
    let cfg = config();
    let mut p = Pipeline::new(Box::new(CpuBackend::new(&cfg)), &cfg);
    let mut shares = Vec::new();
    for f in frames {
        let r = p.process(f, Want::default()).expect("no error");
        if r.skipped {
            continue;
        }
        let area = r.assessable.expect("a mask with assess.enabled");
        shares.push(1000 * area.count() / (f.width * f.height) as u64);
        let c = r.confirmation.expect("confirmation is on");
        assert_eq!(
            c.confirmed.count(),
            0,
            "frame {}: confirmed damage",
            r.index
        );
        for a in r.region_assess.expect("region marks") {
            assert!(!a.assessed, "frame {}: a region inside the area", r.index);
        }
    }
    (shares, p)
}

fn assert_nothing_assessed(what: &str, frames: &[RgbFrame]) {
    let (shares, p) = run(frames);
    assert!(!shares.is_empty(), "{what}: no accepted frame");
    assert!(shares.iter().all(|&s| s == 0), "{what}: {shares:?}");
    assert!(p.sites().is_empty(), "{what}: sites");
    let cov = p.coverage().unwrap().summary(None);
    assert_eq!(
        (cov.assessed_px, cov.assessable_percent),
        (0, 0.0),
        "{what}"
    );
}

/// Synthetic net frames (a clip with fish, and `tears` tears).
fn net_clip(frames: usize, seed: u64, tears: usize) -> Vec<RgbFrame> {
    let clip = SynthClip::new(SynthParams {
        frames,
        width: 160,
        height: 96,
        seed,
        tears,
        ..Default::default()
    });
    clip.iter().map(|(f, _)| f).collect()
}

/// A box blur of radius `r`, rows then columns (a lens far out of focus).
fn blurred(f: &RgbFrame, r: usize) -> RgbFrame {
    let (w, h) = (f.width, f.height);
    let pass = |src: &[u8], along_x: bool| {
        let mut out = vec![0u8; src.len()];
        for y in 0..h {
            for x in 0..w {
                for c in 0..3 {
                    let (mut sum, mut n) = (0u32, 0u32);
                    for d in -(r as i64)..=r as i64 {
                        let (sx, sy) = if along_x {
                            (x as i64 + d, y as i64)
                        } else {
                            (x as i64, y as i64 + d)
                        };
                        if sx >= 0 && sy >= 0 && (sx as usize) < w && (sy as usize) < h {
                            sum += src[3 * (sy as usize * w + sx as usize) + c] as u32;
                            n += 1;
                        }
                    }
                    out[3 * (y * w + x) + c] = (sum / n) as u8;
                }
            }
        }
        out
    };
    RgbFrame::new(w, h, pass(&pass(&f.data, true), false))
}

#[test]
fn plain_water_black_and_blurred_frames_are_not_assessed() {
    let (w, h) = (160, 96);
    let mut rng = common::Rng(77);
    let water: Vec<RgbFrame> = (0..8)
        .map(|_| {
            let data = (0..w * h)
                .flat_map(|_| {
                    let n = (rng.next() % 5) as u8;
                    [18 + n, 92 + n, 108 + n]
                })
                .collect();
            RgbFrame::new(w, h, data)
        })
        .collect();
    assert_nothing_assessed("plain water", &water);
    let black = vec![RgbFrame::new(w, h, vec![0; 3 * w * h]); 4];
    assert_nothing_assessed("black", &black);
    let blur: Vec<RgbFrame> = net_clip(8, 4, 2).iter().map(|f| blurred(f, 6)).collect();
    assert_nothing_assessed("blurred net", &blur);
}

#[test]
fn an_intact_net_with_fish_is_assessable_everywhere() {
    let (shares, p) = run_net(&net_clip(12, 4, 0));
    assert!(
        shares.iter().all(|&s| s >= 950),
        "assessable permille: {shares:?}"
    );
    // The pass pans: more net assessed than one frame shows.
    let cov = p.coverage().unwrap().summary(None);
    assert!(cov.assessed_px > 160 * 96, "{cov:?}");
}

/// As [`run`] without the checks that only hold where no net is seen.
fn run_net(frames: &[RgbFrame]) -> (Vec<u64>, Pipeline) {
    let cfg = config();
    let mut p = Pipeline::new(Box::new(CpuBackend::new(&cfg)), &cfg);
    let mut shares = Vec::new();
    for f in frames {
        let r = p.process(f, Want::default()).expect("no error");
        if let Some(area) = r.assessable {
            shares.push(1000 * area.count() / (f.width * f.height) as u64);
        }
    }
    (shares, p)
}
