//! Net motion against the synthetic camera's true path (the figures in `cpu::net_motion`'s
//! docs and the README). Runs the CPU reference's LSPD and net motion over every `stride`-th
//! frame of synthetic clips (a stride of s moves the camera s times as far per step: fast
//! pans, with s times the zoom and roll per step) and prints per scene and stride the median,
//! 95th percentile and largest error in pixels, and how many steps were lost.
//!
//! `cargo run --release --example motion_eval -- [WxH] [frames] [seeds]`

use nettear::config::Config;
use nettear::cpu::{filtered_planes, lspd, net_motion};
use nettear::synth::{CameraPose, NetStyle, SynthClip, SynthParams};

/// Displacement of the net point at the image centre of pose `a` to where pose `b` shows it.
fn true_motion(a: &CameraPose, b: &CameraPose) -> (f64, f64) {
    let (du, dv) = (a.centre[0] - b.centre[0], a.centre[1] - b.centre[1]);
    let (c, s) = (b.roll.cos(), b.roll.sin());
    (
        (c * du + s * dv) * b.pixels_per_unit,
        (-s * du + c * dv) * b.pixels_per_unit,
    )
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (w, h) = args
        .first()
        .and_then(|s| s.split_once('x'))
        .map(|(a, b)| (a.parse().unwrap(), b.parse().unwrap()))
        .unwrap_or((640usize, 360usize));
    let frames: usize = args.get(1).map_or(60, |s| s.parse().unwrap());
    let seeds: u64 = args.get(2).map_or(3, |s| s.parse().unwrap());
    let overrides: Vec<String> = args.iter().skip(3).cloned().collect();
    let cfg = Config::default().with_overrides(&overrides).unwrap();
    let p = net_motion::MotionParams::new(&cfg.motion, w, h);
    let scenes: [(&str, NetStyle, bool, bool); 3] = [
        ("dense+fish", NetStyle::Dense, true, false),
        ("sparse+hover+fish", NetStyle::Sparse, true, true),
        ("dense, no fish", NetStyle::Dense, false, false),
    ];
    let mut all: Vec<f64> = Vec::new();
    for stride in std::env::var("STRIDES").map_or(vec![1usize, 6, 14], |v| {
        v.split(',').map(|x| x.parse().unwrap()).collect()
    }) {
        for (name, net, fish, hover) in scenes {
            let mut errs = Vec::new();
            let mut lost = 0;
            let mut conf = Vec::new();
            for seed in 1..=seeds {
                let clip = SynthClip::new(SynthParams {
                    frames: frames * stride,
                    width: w,
                    height: h,
                    seed,
                    fish,
                    net,
                    hover,
                    scale: w as f64 / 640.0,
                    ..Default::default()
                });
                let mut prev: Option<(nettear::BitMask, nettear::BitMask)> = None;
                let mut prior = (0, 0);
                let mut pose_prev = None;
                for i in (0..clip.len()).step_by(stride) {
                    let (rgb, _) = clip.frame(i);
                    let m = lspd::lspd(&filtered_planes(&rgb, &cfg), &cfg.lspd, &cfg.gauss);
                    let (motion, pooled) = net_motion::net_motion(
                        prev.as_ref().map(|(a, b)| (a, b)),
                        &m,
                        &p,
                        prior,
                        cfg.motion.min_confidence,
                    );
                    let pose = clip.camera(i);
                    if let Some(a) = pose_prev {
                        let t = true_motion(&a, &pose);
                        let e = ((motion.dx as f64 - t.0).powi(2)
                            + (motion.dy as f64 - t.1).powi(2))
                        .sqrt();
                        conf.push(motion.confidence);
                        if motion.lost {
                            lost += 1;
                        }
                        if std::env::var("VERBOSE").is_ok() && e > 1.5 {
                            let (pl, pp) = prev.as_ref().unwrap();
                            let sc = net_motion::coarse_scores(pp, &pooled, p.rc);
                            let n = 2 * p.rc + 1;
                            let at = |dx: i32, dy: i32| {
                                let (cx, cy) = ((dx + 2) >> 2, (dy + 2) >> 2);
                                if cx.abs() > p.rc || cy.abs() > p.rc {
                                    return 0;
                                }
                                net_motion::dice(sc[((cy + p.rc) * n + cx + p.rc) as usize])
                            };
                            let best = sc.iter().map(|&s| net_motion::dice(s)).max().unwrap();
                            let _ = pl;
                            println!(
                                "  {name} s{stride} seed {seed} i {i}: est ({}, {}) true ({:.1}, {:.1}) prior {prior:?} conf {} err {e:.2} dice est {} true {} best {best}",
                                motion.dx, motion.dy, t.0, t.1, motion.confidence,
                                at(motion.dx, motion.dy), at(t.0.round() as i32, t.1.round() as i32)
                            );
                        }
                        errs.push(e);
                    }
                    if !motion.lost {
                        prior = (motion.dx, motion.dy);
                    }
                    prev = Some((m, pooled));
                    pose_prev = Some(pose);
                }
            }
            all.extend(&errs);
            errs.sort_by(f64::total_cmp);
            conf.sort();
            println!(
                "{w}x{h} stride {stride:2} {name:18}: steps {:4} median {:.2} p95 {:.2} max {:.1} lost {lost} conf min {} median {}",
                errs.len(),
                percentile(&errs, 0.5),
                percentile(&errs, 0.95),
                errs.last().copied().unwrap_or(f64::NAN),
                conf.first().copied().unwrap_or(0),
                conf.get(conf.len() / 2).copied().unwrap_or(0),
            );
        }
    }
    all.sort_by(f64::total_cmp);
    println!(
        "all: steps {} median {:.2} p95 {:.2}",
        all.len(),
        percentile(&all, 0.5),
        percentile(&all, 0.95)
    );
}
