//! Net motion against the synthetic camera's true path (the figures in `cpu::net_motion`'s
//! docs and the README). Runs the CPU reference's LSPD and net motion over the frames of
//! synthetic scenes (`nettear synth --scene`), every frame taken as accepted, and prints per
//! scene the median, 95th percentile and largest error in pixels (Euclidean, integer estimate
//! against the true displacement at the image centre), how many steps were lost, and the
//! largest zoom and roll per step; then the error of the displacement the evidence is carried
//! with at four points off the centre (±0.35 of the width and height: the corners of the
//! view, where roll and zoom move the net most against the centre), by the measured
//! similarity (translation, roll and zoom: `motion.similarity`) and by the translation alone.
//! `default` is also run at strides of 6 and 14 frames (a
//! stride of s moves the camera s times as far per step, with s times the zoom and roll).
//!
//! `cargo run --release --example motion_eval -- [WxH] [frames] [seeds] [--set k=v ...]`
//! (`SCENES=fast-pan,default:14` runs only those, `:s` a stride; `VERBOSE=1` prints every
//! step with an error over 1.5 px.)

use nettear::config::Config;
use nettear::cpu::{filtered_planes, lspd, net_motion};
use nettear::synth::{scene, CameraPose, SynthClip};

/// Displacement of the net point at the image centre of pose `a` to where pose `b` shows it.
fn displacement(a: &CameraPose, b: &CameraPose) -> (f64, f64) {
    let (du, dv) = (a.centre[0] - b.centre[0], a.centre[1] - b.centre[1]);
    let (c, s) = (b.roll.cos(), b.roll.sin());
    (
        (c * du + s * dv) * b.pixels_per_unit,
        (-s * du + c * dv) * b.pixels_per_unit,
    )
}

/// Displacement from pose `a` to pose `b` of the net point that `a` shows at image point `q`
/// (pixels from the image centre).
fn displacement_at(a: &CameraPose, b: &CameraPose, q: (f64, f64)) -> (f64, f64) {
    // Image = ppu·R(roll)·(net − centre), R = [[c, s], [−s, c]] (as `displacement`).
    let (ca, sa) = (a.roll.cos(), a.roll.sin());
    let (qu, qv) = (q.0 / a.pixels_per_unit, q.1 / a.pixels_per_unit);
    let net = (
        a.centre[0] + ca * qu - sa * qv,
        a.centre[1] + sa * qu + ca * qv,
    );
    let (du, dv) = (net.0 - b.centre[0], net.1 - b.centre[1]);
    let (cb, sb) = (b.roll.cos(), b.roll.sin());
    (
        (cb * du + sb * dv) * b.pixels_per_unit - q.0,
        (-sb * du + cb * dv) * b.pixels_per_unit - q.1,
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
    let frames: usize = args.get(1).map_or(40, |s| s.parse().unwrap());
    let seeds: u64 = args.get(2).map_or(3, |s| s.parse().unwrap());
    let sets: Vec<&String> = args.iter().skip(3).filter(|a| *a != "--set").collect();
    let cfg = Config::default().with_overrides(&sets).unwrap();
    let p = net_motion::MotionParams::new(&cfg.motion, w, h);
    let verbose = std::env::var("VERBOSE").is_ok();
    let runs: Vec<(&str, usize)> = std::env::var("SCENES")
        .map(|v| {
            v.split(',')
                .map(|s| {
                    let (name, stride) = s.split_once(':').unwrap_or((s, "1"));
                    (&*name.to_string().leak(), stride.parse().unwrap())
                })
                .collect::<Vec<_>>()
        })
        .unwrap_or_else(|_| {
            vec![
                ("default", 1),
                ("default", 6),
                ("default", 14),
                ("hover-pan", 1),
                ("dense-pan", 1),
                ("fast-pan", 1),
                ("flicker", 1),
                ("smooth-fish", 1),
                ("textured-fish", 1),
                ("fish-against", 1),
                ("fish-with", 1),
                ("many-fish", 1),
                ("approach", 1),
                ("rolling", 1),
            ]
        });
    let mut all: Vec<f64> = Vec::new();
    let mut all_lost = 0;
    let (mut all_off_sim, mut all_off_shift): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    for (name, stride) in runs {
        let (mut errs, mut lost, mut conf) = (Vec::new(), 0, Vec::new());
        let (mut off_sim, mut off_shift) = (Vec::new(), Vec::new());
        let (mut zoom, mut roll) = (0f64, 0f64);
        for seed in 1..=seeds {
            let mut params = scene(name).unwrap();
            (params.frames, params.width, params.height, params.seed) =
                (frames * stride, w, h, seed);
            params.scale *= w as f64 / 640.0;
            let clip = SynthClip::new(params);
            let mut prev: Option<(nettear::BitMask, nettear::BitMask)> = None;
            let mut prior = (0, 0);
            let mut pose_prev: Option<CameraPose> = None;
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
                    let t = displacement(&a, &pose);
                    let e = ((motion.dx as f64 - t.0).powi(2) + (motion.dy as f64 - t.1).powi(2))
                        .sqrt();
                    zoom = zoom.max((pose.pixels_per_unit / a.pixels_per_unit).ln().abs());
                    roll = roll.max((pose.roll - a.roll).abs());
                    conf.push(motion.confidence);
                    lost += motion.lost as usize;
                    if verbose && e > 1.5 {
                        let (_, pp) = prev.as_ref().unwrap();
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
                        println!(
                            "  {name} s{stride} seed {seed} i {i}: est ({}, {}) true ({:.1}, {:.1}) prior {prior:?} conf {} err {e:.2} coarse dice est {} true {} best {best}",
                            motion.dx, motion.dy, t.0, t.1, motion.confidence,
                            at(motion.dx, motion.dy), at(t.0.round() as i32, t.1.round() as i32)
                        );
                    }
                    errs.push(e);
                    if !motion.lost {
                        let c = net_motion::similarity_centre(w, h);
                        let (ic, jc) = (w as f64 / 2.0, h as f64 / 2.0);
                        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
                            let q = (0.35 * sx * w as f64, 0.35 * sy * h as f64);
                            let t = displacement_at(&a, &pose, q);
                            let (u, v) = (q.0 + ic - c.0 as f64, q.1 + jc - c.1 as f64);
                            let (m, r) = (
                                motion.scale as f64 / 65536.0,
                                motion.rotation as f64 / 65536.0,
                            );
                            let est = (
                                motion.dx as f64 + m * u - r * v,
                                motion.dy as f64 + r * u + m * v,
                            );
                            off_sim.push(((est.0 - t.0).powi(2) + (est.1 - t.1).powi(2)).sqrt());
                            let (ex, ey) = (motion.dx as f64 - t.0, motion.dy as f64 - t.1);
                            off_shift.push((ex * ex + ey * ey).sqrt());
                        }
                    }
                }
                if !motion.lost {
                    prior = (motion.dx, motion.dy);
                }
                prev = Some((m, pooled));
                pose_prev = Some(pose);
            }
        }
        all.extend(&errs);
        all_lost += lost;
        errs.sort_by(f64::total_cmp);
        conf.sort();
        off_sim.sort_by(f64::total_cmp);
        off_shift.sort_by(f64::total_cmp);
        all_off_sim.extend(&off_sim);
        all_off_shift.extend(&off_shift);
        println!(
            "| {name} | {stride} | {} | {:.2} | {:.2} | {:.1} | {lost} | {} | {:.1} % | {:.2}° | {:.2} / {:.2} | {:.2} / {:.2} |",
            errs.len(),
            percentile(&errs, 0.5),
            percentile(&errs, 0.95),
            errs.last().copied().unwrap_or(f64::NAN),
            conf.get(conf.len() / 2).copied().unwrap_or(0),
            100.0 * zoom,
            roll.to_degrees(),
            percentile(&off_sim, 0.5),
            percentile(&off_sim, 0.95),
            percentile(&off_shift, 0.5),
            percentile(&off_shift, 0.95),
        );
    }
    all.sort_by(f64::total_cmp);
    all_off_sim.sort_by(f64::total_cmp);
    all_off_shift.sort_by(f64::total_cmp);
    println!(
        "| all | | {} | {:.2} | {:.2} | {:.1} | {all_lost} | | | | {:.2} / {:.2} | {:.2} / {:.2} |",
        all.len(),
        percentile(&all, 0.5),
        percentile(&all, 0.95),
        all.last().copied().unwrap_or(f64::NAN),
        percentile(&all_off_sim, 0.5),
        percentile(&all_off_sim, 0.95),
        percentile(&all_off_shift, 0.5),
        percentile(&all_off_shift, 0.95),
    );
}
