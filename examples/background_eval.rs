//! Figures for the motion-aware background update and the reset (README, "Background on a
//! moving ROV"): runs a synthetic scene through the engine (GPU if an adapter is there, else
//! the CPU) and reports how far the TMCSU background comes up and what it is used for.
//!
//! ```text
//! cargo run --release --example background_eval -- --scene dense-pan --seeds 1,2,3 \
//!     [--preset adaptive] [--set background.motion_aware=true ...] [--cpu]
//! ```
//!
//! Per seed: B defined (min over planes, % of pixels) at accepted frame 60 and at the end;
//! the % of accepted frames from 60 on whose FG^T uses all five planes / at least one
//! (none dropped by overshoot exclusion); the % of fish body pixels (where the clip rendered
//! without fish differs) that are in FG and in FG^T, and that are damage; tear recall and
//! false regions per 100 frames of the damage mask (all frames, and from frame 60 on); unblocked updates and resets; per plane
//! the % of frames from 60 on whose T_c was dropped.

use nettear::contract::{Backend, BackendFrame, Want};
use nettear::cpu::CpuBackend;
use nettear::eval::Evaluator;
use nettear::gpu::{GpuBackend, GpuContext};
use nettear::synth::{scene, shows, SynthClip};
use nettear::{BitMask, Config};

fn and_count(a: &BitMask, b: &BitMask) -> u64 {
    let mut n = 0;
    for y in 0..a.height {
        for x in 0..a.width {
            n += (a.get(x, y) && b.get(x, y)) as u64;
        }
    }
    n
}

#[derive(Default)]
struct Figures {
    bdef60: f64,
    bdef_end: f64,
    fgt_all: f64,
    fgt_any: f64,
    fish_fg: f64,
    fish_fgt: f64,
    fish_damage: f64,
    recall: f64,
    false_regions: f64,
    /// The same from accepted frame 60 on.
    recall60: f64,
    false_regions60: f64,
    unblocked: u64,
    resets: u64,
    /// Per plane, % of the frames from 60 on whose T_c was dropped.
    dropped: [f64; 5],
}

fn run(name: &str, seed: u64, frames: Option<usize>, config: &Config, cpu: bool) -> Figures {
    let mut params = scene(name).expect("scene");
    params.seed = seed;
    if let Some(n) = frames {
        params.frames = n;
    }
    let clip = SynthClip::new(params.clone());
    let plain = SynthClip::new(nettear::synth::SynthParams {
        fish: false,
        ..params
    });
    let mut engine: Box<dyn Backend> = if cpu {
        Box::new(CpuBackend::new(config))
    } else {
        let ctx = GpuContext::new(None).expect("GPU adapter (or pass --cpu)");
        Box::new(GpuBackend::new(&ctx.device, &ctx.queue, config, None).expect("GPU engine"))
    };
    let want = Want {
        foreground: true,
        stages: true,
    };
    let pixels = (clip.params().width * clip.params().height) as f64;
    let mut f = Figures::default();
    let (mut after, mut all, mut any) = (0u64, 0u64, 0u64);
    let (mut fish, mut fish_fg, mut fish_fgt, mut fish_damage) = (0u64, 0u64, 0u64, 0u64);
    let (mut eval, mut eval60) = (Evaluator::new(), Evaluator::new());
    let mut dropped = [0u64; 5];
    for i in 0..clip.len() {
        let (frame, truth) = clip.frame(i);
        let BackendFrame::Accepted(a) = engine.process(&frame, want).expect("frame") else {
            eval.add_missing();
            continue;
        };
        eval.add(&truth, &a.damage).expect("sizes");
        let defined = a
            .counts
            .background_zero
            .iter()
            .map(|&z| 100.0 * (1.0 - z as f64 / pixels))
            .fold(f64::MAX, f64::min);
        if a.k == 60 {
            f.bdef60 = defined;
        }
        f.bdef_end = defined;
        f.unblocked += a.counts.background_unblocked as u64;
        f.resets += a.counts.background_reset.iter().filter(|&&r| r).count() as u64;
        if a.k >= 60 {
            eval60.add(&truth, &a.damage).expect("sizes");
            after += 1;
            all += a.counts.dropped.iter().all(|&d| !d) as u64;
            any += a.counts.dropped.iter().any(|&d| !d) as u64;
            for (n, &d) in dropped.iter_mut().zip(&a.counts.dropped) {
                *n += d as u64;
            }
            // The visible fish bodies: where the fish change the frame by 16 or more.
            let body = shows(&frame, &plain.frame(i).0, 16);
            fish += body.count();
            fish_fg += and_count(&body, a.foreground.as_ref().expect("wanted"));
            let stages = a.stages.as_ref().expect("wanted");
            fish_fgt += and_count(&body, &stages.temporal_foreground);
            fish_damage += and_count(&body, &a.damage);
        }
    }
    let pct = |n: u64, d: u64| {
        if d == 0 {
            f64::NAN
        } else {
            100.0 * n as f64 / d as f64
        }
    };
    f.fgt_all = pct(all, after);
    f.fgt_any = pct(any, after);
    f.dropped = dropped.map(|n| pct(n, after));
    f.fish_fg = pct(fish_fg, fish);
    f.fish_fgt = pct(fish_fgt, fish);
    f.fish_damage = pct(fish_damage, fish);
    let r = eval.report();
    f.recall = r.tear_recall.unwrap_or(f64::NAN);
    f.false_regions = r.false_regions_per_100_frames.unwrap_or(f64::NAN);
    let r = eval60.report();
    f.recall60 = r.tear_recall.unwrap_or(f64::NAN);
    f.false_regions60 = r.false_regions_per_100_frames.unwrap_or(f64::NAN);
    f
}

fn main() {
    let (mut scene_name, mut seeds, mut sets) = ("dense-pan".to_string(), vec![1, 2, 3], vec![]);
    let (mut frames, mut cpu, mut preset) = (None, false, None);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--scene" => scene_name = args.next().expect("--scene NAME"),
            "--seeds" => {
                seeds = args
                    .next()
                    .expect("--seeds 1,2,3")
                    .split(',')
                    .map(|s| s.parse().expect("a seed"))
                    .collect()
            }
            "--frames" => frames = Some(args.next().expect("--frames N").parse().expect("N")),
            "--set" => sets.push(args.next().expect("--set KEY=VALUE")),
            "--cpu" => cpu = true,
            "--preset" => preset = Some(args.next().expect("--preset NAME")),
            other => panic!("unknown argument {other}"),
        }
    }
    let base = match &preset {
        Some(name) => Config::preset(name).expect("preset"),
        None => Config::default(),
    };
    let config = base.with_overrides(&sets).expect("config");
    println!("scene {scene_name}, {:?}", config.background);
    println!(
        "seed  Bdef@60  Bdef@end  FGT all5  FGT any  fish∈FG  fish∈FGT  fish dmg  recall  false/100  rec@60  f/100@60  unblocked  resets  dropped% r g b s v"
    );
    for seed in seeds {
        let f = run(&scene_name, seed, frames, &config, cpu);
        println!(
            "{seed:>4}  {:>7.1}  {:>8.1}  {:>8.1}  {:>7.1}  {:>7.1}  {:>8.1}  {:>8.1}  {:>6.2}  {:>9.1}  {:>6.2}  {:>8.1}  {:>9}  {:>6}  {:.0?}",
            f.bdef60,
            f.bdef_end,
            f.fgt_all,
            f.fgt_any,
            f.fish_fg,
            f.fish_fgt,
            f.fish_damage,
            f.recall,
            f.false_regions,
            f.recall60,
            f.false_regions60,
            f.unblocked,
            f.resets,
            f.dropped
        );
    }
}
