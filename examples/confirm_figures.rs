//! Figures for the confirmation rule (README, "Confirmed damage and sites"): replays the thesis
//! damage masks of detect runs on synthetic clips through the evidence stage and the site
//! tracker, with the clip's true camera path as the net motion, and scores the result against
//! the ground truth next to the thesis mask's own scores.
//!
//! ```text
//! nettear synth CLIP --seed 1 --net sparse --hover
//! nettear detect CLIP/frames -o CLIP/out --save damage
//! cargo run --release --example confirm_figures -- [--set confirm.KEY=VALUE ...] CLIP ...
//! ```
//!
//! `--per-frame` rounds each frame's true motion on its own (as an estimator that matches
//! consecutive frames would), instead of rounding the accumulated path (no drift).
//! `--measured` uses instead the net motion the detect run measured (its `indicators.csv`):
//! then the replay is the detect run's own confirmation, for any `--set confirm.*`.

use std::path::Path;

use nettear::cpu::evidence::{evidence, EvidenceParams};
use nettear::eval::{Evaluator, SiteEvaluator, SiteRecord};
use nettear::frame::Plane;
use nettear::pipeline::NetMotion;
use nettear::regions::labelled_regions;
use nettear::sites::SiteTracker;
use nettear::{BitMask, Config};

fn read_mask(path: &Path) -> Option<BitMask> {
    let img = image::open(path).ok()?.into_luma8();
    Some(BitMask::from_luma(
        img.width() as usize,
        img.height() as usize,
        img.as_raw(),
    ))
}

/// True displacement of the net at the image centre from frame i−1 to i, per frame.
fn true_motion(meta: &serde_json::Value) -> Vec<[f64; 2]> {
    let cam = meta["camera"].as_array().expect("camera poses");
    let mut out = vec![[0.0, 0.0]];
    for i in 1..cam.len() {
        let c = |j: usize, k: usize| cam[j]["centre"][k].as_f64().unwrap();
        let (roll, ppu) = (
            cam[i]["roll"].as_f64().unwrap(),
            cam[i]["pixels_per_unit"].as_f64().unwrap(),
        );
        let (du, dv) = (c(i - 1, 0) - c(i, 0), c(i - 1, 1) - c(i, 1));
        let (cs, sn) = (roll.cos(), roll.sin());
        out.push([(cs * du + sn * dv) * ppu, (-sn * du + cs * dv) * ppu]);
    }
    out
}

/// The motion a detect run measured, per input frame (`None`: skipped), from its
/// `indicators.csv`.
fn measured_motion(dir: &Path) -> Vec<Option<NetMotion>> {
    let text = std::fs::read_to_string(dir.join("out/indicators.csv")).expect("indicators.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (dx, dy, conf, lost) = (
        col("motion_dx"),
        col("motion_dy"),
        col("motion_confidence"),
        col("motion_lost"),
    );
    // The roll and zoom, in the units `indicators.csv` writes them (exact to a 1/65536).
    let (roll, zoom) = (col("motion_roll_deg"), col("motion_zoom_percent"));
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            let confidence: u16 = cells[conf].parse().ok()?;
            Some(NetMotion {
                dx: cells[dx].parse().ok()?,
                dy: cells[dy].parse().ok()?,
                confidence,
                lost: cells[lost] == "1",
                rotation: (cells[roll].parse::<f64>().ok()?.to_radians() * 65536.0).round() as i32,
                scale: (cells[zoom].parse::<f64>().ok()? * 65536.0 / 100.0).round() as i32,
            })
        })
        .collect()
}

/// Per input frame, whether the thesis's model was up (FG^T in use in some plane: a
/// `dropped_<plane>` column of the detect run's `indicators.csv` below 100).
fn settled(dir: &Path) -> Vec<bool> {
    let text = std::fs::read_to_string(dir.join("out/indicators.csv")).expect("indicators.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let cols: Vec<usize> = ["r", "g", "b", "s", "v"]
        .iter()
        .map(|p| {
            let name = format!("dropped_{p}");
            header
                .iter()
                .position(|h| *h == name)
                .expect("dropped column")
        })
        .collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            cols.iter()
                .any(|&c| cells[c].parse::<f64>().is_ok_and(|v| v < 100.0))
        })
        .collect()
}

fn main() {
    let mut sets = Vec::new();
    let mut dirs = Vec::new();
    let mut per_frame = false;
    let mut measured = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--set" => sets.push(args.next().expect("--set KEY=VALUE")),
            "--per-frame" => per_frame = true,
            "--measured" => measured = true,
            _ => dirs.push(a),
        }
    }
    let config = Config::default().with_overrides(&sets).expect("config");
    let c = config.confirm;
    println!(
        "{c:?}{}",
        if measured {
            " measured motion"
        } else if per_frame {
            " per-frame rounding"
        } else {
            ""
        }
    );
    let (mut tf, mut cf, mut frames) = (0u64, 0u64, 0u64);
    let (mut after, mut covered) = (0u64, 0u64);
    let (mut tears, mut found, mut dup, mut false_sites) = (0, 0, 0, 0);
    let mut lags = Vec::new();
    for dir in &dirs {
        let dir = Path::new(dir);
        let meta: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("meta.json")).unwrap()).unwrap();
        let motion = true_motion(&meta);
        let measured_motion = measured.then(|| measured_motion(dir));
        let settled = settled(dir);
        let (mut thesis, mut confirmed_eval) = (Evaluator::new(), Evaluator::new());
        let mut sites_eval = SiteEvaluator::new();
        let mut thesis_lag = SiteEvaluator::new();
        let mut tracker = SiteTracker::new(&c);
        let mut ev: Option<Plane> = None;
        let (mut path, mut applied) = ([0.0f64; 2], [0i64; 2]);
        let (mut pending, mut skip) = ([0i32; 2], 20);
        for (i, m) in motion.iter().enumerate() {
            path = [path[0] + m[0], path[1] + m[1]];
            let step = if per_frame {
                [m[0].round() as i64, m[1].round() as i64]
            } else {
                [
                    path[0].round() as i64 - applied[0],
                    path[1].round() as i64 - applied[1],
                ]
            };
            applied = [applied[0] + step[0], applied[1] + step[1]];
            pending = [pending[0] + step[0] as i32, pending[1] + step[1] as i32];
            let name = format!("{i:06}.png");
            let Some(damage) = read_mask(&dir.join("out/damage").join(&name)) else {
                continue; // skipped duplicate
            };
            let gt = read_mask(&dir.join("gt").join(&name)).unwrap();
            let lost = ev.is_none();
            let nm = match &measured_motion {
                Some(m) => m[i].expect("an accepted frame has its motion"),
                None => NetMotion {
                    dx: pending[0],
                    dy: pending[1],
                    confidence: 1000,
                    lost,
                    ..NetMotion::default()
                },
            };
            pending = [0, 0];
            let prev = ev
                .take()
                .unwrap_or_else(|| Plane::new(damage.width, damage.height));
            let p = EvidenceParams::new(c.window, damage.width, damage.height);
            let e = evidence(&p, &damage, None, &nm, &prev);
            let (labels, regions) = labelled_regions(&damage);
            let conf = tracker.step(i as u64, nm, settled[i], &e, &regions, &labels);
            ev = Some(e);
            sites_eval.add(i as u64, &gt, &conf.confirmed).unwrap();
            thesis_lag.add(i as u64, &gt, &damage).unwrap();
            if skip > 0 {
                skip -= 1;
                continue;
            }
            thesis.add(&gt, &damage).unwrap();
            confirmed_eval.add(&gt, &conf.confirmed).unwrap();
        }
        let json = serde_json::to_string(tracker.sites()).unwrap();
        let records: Vec<SiteRecord> = serde_json::from_str(&json).unwrap();
        let s = sites_eval.report(&records);
        if std::env::var("SITES").is_ok() {
            for site in tracker.sites() {
                println!("  {}", serde_json::to_string(site).unwrap());
            }
        }
        let (t, k) = (thesis.report(), confirmed_eval.report());
        println!(
            "{}: false regions thesis {} confirmed {} ({} frames); recall after conf {:?}; tears {} found {} dup {} false sites {}; lag {:?} (thesis {:?})",
            dir.display(),
            t.false_regions,
            k.false_regions,
            t.frames,
            s.recall_after_confirmation.map(|r| (r * 1000.0).round() / 1000.0),
            s.tears,
            s.found,
            s.duplicate_sites,
            s.false_sites,
            s.latency,
            thesis_lag.report(&[]).latency
        );
        tf += t.false_regions;
        cf += k.false_regions;
        frames += t.frames;
        after += s.frames_after_confirmation;
        covered += s.covered_after_confirmation;
        tears += s.tears;
        found += s.found;
        dup += s.duplicate_sites;
        false_sites += s.false_sites;
        lags.extend(s.latency);
    }
    let per100 = |n: u64| 100.0 * n as f64 / frames.max(1) as f64;
    println!(
        "TOTAL {frames} frames: false regions/100 thesis {:.2} confirmed {:.2} (×{:.1} fewer); recall after conf {:.3}; tears {tears} found {found} dup {dup}; false sites {false_sites}; lag ≤4: {}/{} lags {:?}",
        per100(tf),
        per100(cf),
        tf as f64 / cf.max(1) as f64,
        covered as f64 / after.max(1) as f64,
        lags.iter().filter(|l| matches!(l, Some(d) if *d <= 4)).count(),
        lags.len(),
        lags
    );
}
