//! Mesh pitch against the synthetic generator's true pitch (the figures in the README's "Mesh
//! pitch" section). Runs the CPU reference's LSPD and mesh pitch over the frames of synthetic
//! scenes, every frame taken as accepted, and prints per run the relative error of the
//! smoothed pitch against `meta.json`'s `mesh_pitch_px` (median, 95th percentile, largest,
//! share of frames within 10 %), the share of frames with a pitch, and the median confidence;
//! the first `window` frames of each clip (the smoothing filling up) are left out.
//!
//! `cargo run --release --example pitch_eval -- [WxH] [frames] [seeds] [--set k=v ...]`
//! (`RUNS=approach,default@2.5` runs only those; `NAME@S` multiplies the scene's scale by S,
//! `NAME/diamond` or `/square` forces the mesh, `NAME/sparse` the sparse net.)
//!
//! The thread mask for small pitches is on by default (`pitch.thread_sign`); `--set
//! pitch.thread_sign=0` measures LSPD_k alone.

use nettear::config::Config;
use nettear::cpu::{filtered_planes, lspd, mesh_pitch, pixel_masks};
use nettear::synth::{scene, MeshKind, NetStyle, SynthClip};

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
    let frames: usize = args.get(1).map_or(30, |s| s.parse().unwrap());
    let seeds: u64 = args.get(2).map_or(3, |s| s.parse().unwrap());
    let sets: Vec<&String> = args.iter().skip(3).filter(|a| *a != "--set").collect();
    let mut cfg = Config::default().with_overrides(&sets).unwrap();
    cfg.pitch.enabled = true;
    let p = mesh_pitch::PitchParams::new(&cfg.pitch, w, h);
    let runs: Vec<String> = std::env::var("RUNS")
        .map(|v| v.split(',').map(str::to_string).collect())
        .unwrap_or_else(|_| {
            [
                "default",
                "default/square",
                "default/diamond",
                "default/sparse",
                "dense-pan",
                "approach",
                "recede",
                "default@0.45/square",
                "default@0.45/diamond",
                "default@0.7",
                "default@2",
                "default@3/square",
                "default@3/diamond",
                "default@4.2/square",
                "default@4.2/diamond",
            ]
            .map(str::to_string)
            .to_vec()
        });
    println!("| run | frames | true pitch px | median error | p95 error | max error | within 10 % | with a pitch | median confidence |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut all = Vec::new();
    for run in &runs {
        let (base, mesh) = run.split_once('/').unwrap_or((run, ""));
        let (name, scale) = base
            .split_once('@')
            .map_or((base, 1.0), |(n, s)| (n, s.parse().unwrap()));
        let (mut errs, mut known, mut n, mut confs) = (Vec::new(), 0, 0, Vec::new());
        let (mut lo, mut hi) = (f64::MAX, 0f64);
        for seed in 1..=seeds {
            let mut params = scene(name).unwrap();
            (params.frames, params.width, params.height, params.seed) = (frames, w, h, seed);
            params.scale *= scale * w as f64 / 640.0;
            match mesh {
                "square" => params.mesh = Some(MeshKind::Square),
                "diamond" => params.mesh = Some(MeshKind::Diamond),
                "sparse" => params.net = NetStyle::Sparse,
                _ => {}
            }
            let clip = SynthClip::new(params);
            let truth = clip.meta().mesh_pitch_px;
            let mut history = mesh_pitch::PitchHistory::default();
            for (i, t) in truth.iter().enumerate() {
                let (rgb, _) = clip.frame(i);
                let planes = filtered_planes(&rgb, &cfg);
                let masks = pixel_masks::pixel_masks(&planes, None, None, &cfg);
                let m = lspd::median_or(&masks.sharp, cfg.lspd.median_size);
                let threads = masks
                    .threads
                    .as_ref()
                    .map(|[d, b]| mesh_pitch::threads(d, b));
                // One continuous pass: the net motion would hold on every frame.
                let r = mesh_pitch::mesh_pitch(&m, threads, &p, &mut history, true);
                let t = t.unwrap();
                if std::env::var("VERBOSE").is_ok() {
                    eprintln!(
                        "{run} seed {seed} frame {i}: true {t:.2} smoothed {:?} frame {:?} conf {}",
                        r.pitch_px(),
                        r.frame_pitch_px(),
                        r.frame_confidence
                    );
                }
                if i < cfg.pitch.window as usize {
                    continue;
                }
                (lo, hi) = (lo.min(t), hi.max(t));
                n += 1;
                confs.push(r.confidence as f64);
                if let Some(px) = r.pitch_px() {
                    known += 1;
                    errs.push((px - t).abs() / t);
                } else {
                    errs.push(1.0);
                }
            }
        }
        all.extend_from_slice(&errs);
        errs.sort_by(f64::total_cmp);
        confs.sort_by(f64::total_cmp);
        let within = errs.iter().filter(|&&e| e <= 0.1).count();
        println!(
            "| {run} | {n} | {lo:.1}–{hi:.1} | {:.1} % | {:.1} % | {:.1} % | {:.3} | {:.3} | {} |",
            100.0 * percentile(&errs, 0.5),
            100.0 * percentile(&errs, 0.95),
            100.0 * errs.last().copied().unwrap_or(f64::NAN),
            within as f64 / n as f64,
            known as f64 / n as f64,
            percentile(&confs, 0.5)
        );
    }
    all.sort_by(f64::total_cmp);
    let within = all.iter().filter(|&&e| e <= 0.1).count();
    println!(
        "| all | {} | | {:.1} % | {:.1} % | {:.1} % | {:.3} | | |",
        all.len(),
        100.0 * percentile(&all, 0.5),
        100.0 * percentile(&all, 0.95),
        100.0 * all.last().copied().unwrap_or(f64::NAN),
        within as f64 / all.len() as f64
    );
}
