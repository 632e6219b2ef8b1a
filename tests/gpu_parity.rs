//! The GPU engine equals the CPU reference bit for bit: every stage image, mask, count and
//! skip decision of every frame, at sizes that catch packing and border bugs.

mod common;

use common::{gpu, net_frame, noise_frame, Rng};
use nettear::contract::{Backend, BackendFrame, Want};
use nettear::cpu::CpuBackend;
use nettear::gpu::GpuBackend;
use nettear::{Config, RgbFrame};

const ALL: Want = Want {
    foreground: true,
    stages: true,
};

/// Runs both engines over `frames` and asserts every frame's output is identical.
fn assert_parity(
    ctx: &nettear::gpu::GpuContext,
    config: &Config,
    frames: &[RgbFrame],
    want: Want,
) -> (usize, usize) {
    let gpu = GpuBackend::new(&ctx.device, &ctx.queue, config, None).expect("GPU engine");
    assert_parity_of(gpu, config, frames, want)
}

/// As [`assert_parity`], with a GPU engine set up by the caller.
fn assert_parity_of(
    mut gpu: GpuBackend,
    config: &Config,
    frames: &[RgbFrame],
    want: Want,
) -> (usize, usize) {
    let mut cpu = CpuBackend::new(config);
    let (mut skipped, mut damaged) = (0, 0);
    for (i, f) in frames.iter().enumerate() {
        let a = cpu.process(f, want).unwrap();
        let b = gpu.process(f, want).unwrap();
        if a != b {
            if let (BackendFrame::Accepted(x), BackendFrame::Accepted(y)) = (&a, &b) {
                // In pipeline order, so the first failure names the first stage that diverged.
                if let (Some(s), Some(t)) = (&x.stages, &y.stages) {
                    assert_eq!(s.filtered, t.filtered, "frame {i} filtered (gauss)");
                    assert_eq!(
                        s.single_difference, t.single_difference,
                        "frame {i} SD (pixel_masks)"
                    );
                    assert_eq!(s.lspd, t.lspd, "frame {i} LSPD (lspd)");
                    assert_eq!(s.blocking, t.blocking, "frame {i} blocking (morphology)");
                    assert_eq!(
                        s.background, t.background,
                        "frame {i} background (tmcsu_update)"
                    );
                    assert_eq!(s.smoothed, t.smoothed, "frame {i} smoothed (median_smooth)");
                    assert_eq!(
                        s.temporal, t.temporal,
                        "frame {i} temporal (pixel_masks, subtract_ddt)"
                    );
                    assert_eq!(
                        s.temporal_foreground, t.temporal_foreground,
                        "frame {i} FG^T (foreground)"
                    );
                }
                assert_eq!(
                    x.net_motion, y.net_motion,
                    "frame {i} net motion (net_motion)"
                );
                assert_eq!(
                    x.assessable, y.assessable,
                    "frame {i} assessable (assessable)"
                );
                assert_eq!(
                    x.mesh_pitch, y.mesh_pitch,
                    "frame {i} mesh pitch (mesh_pitch)"
                );
                assert_eq!(x.foreground, y.foreground, "frame {i} FG (foreground)");
                assert_eq!(x.damage, y.damage, "frame {i} damage (morphology)");
                assert_eq!(x.evidence, y.evidence, "frame {i} evidence (evidence)");
                assert_eq!(
                    x.counts, y.counts,
                    "frame {i} counts ({}x{})",
                    f.width, f.height
                );
            }
            panic!(
                "frame {i} differs ({}x{}): cpu {:?} gpu {:?}",
                f.width,
                f.height,
                kind(&a),
                kind(&b)
            );
        }
        match a {
            BackendFrame::Accepted(x) if x.evidence.is_some() != config.confirm.enabled => {
                panic!("frame {i}: an evidence map iff confirmation is on")
            }
            BackendFrame::Accepted(x) if x.assessable.is_some() != config.assess.enabled => {
                panic!("frame {i}: an assessable mask iff assess.enabled is on")
            }
            BackendFrame::Skipped { .. } => skipped += 1,
            BackendFrame::Accepted(x) => damaged += (x.counts.damage > 0) as usize,
        }
    }
    (skipped, damaged)
}

fn kind(f: &BackendFrame) -> &'static str {
    match f {
        BackendFrame::Skipped { .. } => "skipped",
        BackendFrame::Accepted(_) => "accepted",
    }
}

#[test]
fn noise_at_awkward_sizes() {
    let Some(ctx) = gpu() else { return };
    let config = Config::default();
    for (w, h) in [
        (1, 1),
        (3, 2),
        (31, 17),
        (33, 33),
        (65, 7),
        (100, 3),
        (641, 359),
    ] {
        let mut rng = Rng(w as u32 * 977 + h as u32);
        let n = if w * h > 100_000 { 6 } else { 12 };
        let frames: Vec<RgbFrame> = (0..n).map(|_| noise_frame(w, h, &mut rng)).collect();
        assert_parity(&ctx, &config, &frames, ALL);
    }
}

/// Every (max, min) pair of R, G, B as a flat 3×3 block, whose centre the Gaussian leaves
/// unchanged, so the filtered S and V planes hold each pair's exact conversion (the GPU
/// converts inside its Gaussian pass, with its own division).
#[test]
fn colour_conversion_of_every_value_pair() {
    let Some(ctx) = gpu() else { return };
    let data = (0..768 * 768)
        .flat_map(|i| {
            let (x, y) = ((i % 768) / 3, (i / 768) / 3);
            [x as u8, y as u8, y as u8]
        })
        .collect();
    let frame = RgbFrame::new(768, 768, data);
    let mut cpu = CpuBackend::new(&Config::default());
    let mut gpu = GpuBackend::new(&ctx.device, &ctx.queue, &Config::default(), None).unwrap();
    let stages = |f: BackendFrame| match f {
        BackendFrame::Accepted(a) => a.stages.expect("stages asked for").filtered,
        BackendFrame::Skipped { .. } => panic!("the first frame is accepted"),
    };
    let want = stages(cpu.process(&frame, ALL).unwrap());
    assert_eq!(want, stages(gpu.process(&frame, ALL).unwrap()));
    // The centre of the block (v, m) = (255, 128) has S = (255·127 + 127) / 255 = 127.
    assert_eq!(want[3].get(3 * 255 + 1, 3 * 128 + 1), 127);
}

#[test]
fn net_clip_with_duplicates_and_small_radius() {
    let Some(ctx) = gpu() else { return };
    // A radius that fits the small frame's hole; duplicates exercise the on-device skip.
    let config = Config::default()
        .with_overrides(&["damage.radius=6", "tmcsu.sampling=2", "tmcsu.buffer_size=4"])
        .unwrap();
    let (w, h) = (97, 61);
    let mut rng = Rng(7);
    let mut frames = Vec::new();
    for i in 0..24 {
        let f = net_frame(w, h, i, &mut rng);
        if i % 5 == 3 {
            frames.push(f.clone());
        }
        frames.push(f);
    }
    let (skipped, damaged) = assert_parity(&ctx, &config, &frames, ALL);
    assert!(skipped >= 4, "duplicates skipped: {skipped}");
    assert!(damaged > 0, "some frame has damage");
}

/// Whole pipeline over a synthetic clip: at least 80 frames so several background updates
/// and a full ring buffer happen, with duplicate frames; every stage of every frame equal.
fn synthetic_clip(width: usize, height: usize, frames: usize, dup_rate: f64) -> Vec<RgbFrame> {
    let clip = nettear::synth::SynthClip::new(nettear::synth::SynthParams {
        frames,
        width,
        height,
        seed: 11,
        tears: 2,
        dup_rate,
        ..Default::default()
    });
    clip.iter().map(|(f, _)| f).collect()
}

#[test]
fn synthetic_clip_160x120_every_stage() {
    let Some(ctx) = gpu() else { return };
    let frames = synthetic_clip(160, 120, 84, 0.08);
    let (skipped, _) = assert_parity(&ctx, &Config::default(), &frames, ALL);
    // ≥ 80 accepted frames: 16 updates, the ring of 10 full since the 10th.
    assert!(
        frames.len() - skipped >= 76 && skipped > 0,
        "skipped {skipped}"
    );
}

#[test]
fn synthetic_clip_640x360_every_stage() {
    let Some(ctx) = gpu() else { return };
    let frames = synthetic_clip(640, 360, 96, 0.03);
    let (skipped, damaged) = assert_parity(&ctx, &Config::default(), &frames, ALL);
    assert!(
        skipped > 0 && frames.len() - skipped >= 80,
        "skipped {skipped}"
    );
    assert!(damaged > 0, "the clip's tears are found");
}

/// Morphology sweeps split into chunks (as on GPUs: columns into rows, rows into mask words)
/// give the same images as whole columns and rows, also where the chunk is shorter than the
/// halo (r), in both distance layouts, with the damage median fused (3) or a pass of its own
/// (5).
#[test]
fn sweep_chunks_match_the_reference() {
    let Some(ctx) = gpu() else { return };
    let frames = synthetic_clip(160, 120, 24, 0.0);
    for (radius, median) in [(14, 3), (20, 5)] {
        let mut config = Config::default();
        config.damage.radius = nettear::config::Radius::Fixed(radius);
        config.damage.median_size = median;
        for (rows, words) in [(1, 1), (7, 2), (16, 3), (64, 4)] {
            let mut gpu = GpuBackend::new(&ctx.device, &ctx.queue, &config, None).unwrap();
            gpu.set_sweep_chunks(rows, words);
            let (_, damaged) = assert_parity_of(gpu, &config, &frames, ALL);
            assert!(damaged > 0, "radius {radius}, {rows} rows: damage found");
        }
    }
}

#[test]
fn only_requested_outputs_and_a_restart_match() {
    let Some(ctx) = gpu() else { return };
    // Without stages and foreground the engine reads back only counts and damage; the
    // blocking filter then runs on update frames only. Results must not change.
    let frames = synthetic_clip(97, 75, 30, 0.0);
    assert_parity(&ctx, &Config::default(), &frames, Want::default());
    assert_parity(
        &ctx,
        &Config::default(),
        &frames,
        Want {
            foreground: true,
            stages: false,
        },
    );
}

#[test]
fn other_radii_windows_and_medians() {
    let Some(ctx) = gpu() else { return };
    let mut rng = Rng(99);
    let (w, h) = (70, 45);
    let frames: Vec<RgbFrame> = (0..10).map(|i| net_frame(w, h, i, &mut rng)).collect();
    let configs: &[&[&str]] = &[
        &[
            "damage.radius=0",
            "damage.median_size=1",
            "lspd.median_size=1",
            "tmcsu.sampling=1",
        ],
        &[
            "damage.radius=1",
            "tmcsu.smoothing_window=1",
            "tmcsu.close_blocking=0",
        ],
        &[
            "damage.radius=2",
            "lspd.median_size=5",
            "tmcsu.smoothing_window=3",
        ],
        &[
            "damage.radius=5",
            "damage.median_size=5",
            "tmcsu.smoothing_window=33",
        ],
        &[
            "tmcsu.close_previous_fg=2",
            "tmcsu.close_sd=0",
            "tmcsu.close_lspd=4",
            "tmcsu.preservation=0",
        ],
        // Radii either side of 14, the largest the 4-bit distance plane holds, and the
        // largest allowed.
        &["damage.radius=15", "tmcsu.close_blocking=14"],
        &[
            "damage.radius=127",
            "tmcsu.close_sd=15",
            "tmcsu.close_blocking=40",
        ],
        &[
            "tmcsu.buffer_size=1",
            "tmcsu.sampling=3",
            "tmcsu.overshoot_limit_percent=0",
        ],
    ];
    for sets in configs {
        let config = Config::default().with_overrides(sets).unwrap();
        assert_parity(&ctx, &config, &frames, ALL);
    }
}

#[test]
fn inner_closings_batched_in_both_distance_layouts() {
    let Some(ctx) = gpu() else { return };
    // The blocking filter's three inner closings run as jobs of the same dispatches; here
    // radii 15 (8-bit distance plane) and 14 and 1 (4-bit), on a clip whose temporal
    // foreground comes up, so close(FG^T_{k−1}) has something to close.
    let config = Config::default()
        .with_overrides(&[
            "tmcsu.close_previous_fg=15",
            "tmcsu.close_sd=14",
            "tmcsu.close_lspd=1",
            "tmcsu.close_blocking=16",
            "tmcsu.sampling=1",
        ])
        .unwrap();
    let frames = synthetic_clip(160, 120, 24, 0.0);
    assert_parity(&ctx, &config, &frames, ALL);
    let mut cpu = CpuBackend::new(&config);
    let with_fgt = frames
        .iter()
        .filter(|f| match cpu.process(f, Want::default()).unwrap() {
            BackendFrame::Accepted(a) => a.counts.temporal_foreground > 0,
            BackendFrame::Skipped { .. } => false,
        })
        .count();
    assert!(with_fgt > 0, "FG^T is never set");
}

/// Net motion over fast pans (every 12th frame of a synthetic clip: about 20–30 px a frame,
/// with zoom and roll), at sizes whose masks end inside a word and whose pooled cells are
/// partial, one past the central window's cap (741×371: 10 of the half's 12 words, 180 of
/// its 185 rows), and over a slow pan with the smallest search radius: equal on every
/// frame, and found (not lost, moving) on most.
#[test]
fn net_motion_of_fast_pans_at_awkward_sizes() {
    let Some(ctx) = gpu() else { return };
    for (w, h, radius, stride) in [
        (161, 97, 40, 12),
        (330, 190, 40, 12),
        (741, 371, 40, 12),
        (257, 130, 3, 1),
    ] {
        let clip = nettear::synth::SynthClip::new(nettear::synth::SynthParams {
            frames: stride * 10,
            width: w,
            height: h,
            seed: 5,
            fish: true,
            ..Default::default()
        });
        let frames: Vec<RgbFrame> = (0..clip.len())
            .step_by(stride)
            .map(|i| clip.frame(i).0)
            .collect();
        let config = Config::default()
            .with_overrides(&[format!("motion.search_radius={radius}")])
            .unwrap();
        assert_parity(&ctx, &config, &frames, Want::default());
        let mut cpu = CpuBackend::new(&config);
        let moving = frames
            .iter()
            .filter_map(|f| match cpu.process(f, Want::default()).unwrap() {
                BackendFrame::Accepted(a) => Some(a.net_motion),
                BackendFrame::Skipped { .. } => None,
            })
            .filter(|m| !m.lost && (m.dx, m.dy) != (0, 0))
            .count();
        assert!(moving >= 6, "{w}x{h}: {moving} frames with motion");
    }
}

/// Motion off: no motion passes, every frame lost, the rest as before.
#[test]
fn net_motion_off() {
    let Some(ctx) = gpu() else { return };
    let frames = synthetic_clip(160, 120, 12, 0.0);
    let config = Config::default()
        .with_overrides(&["motion.enabled=false"])
        .unwrap();
    assert_parity(&ctx, &config, &frames, ALL);
}

/// The evidence map follows the measured motion on the device: a panning clip with tears and
/// duplicates at a shorter window, equal every frame, some history carried across a move;
/// with confirmation off no map at all (checked every frame by [`assert_parity_of`]).
#[test]
fn evidence_with_the_measured_motion_and_confirm_off() {
    let Some(ctx) = gpu() else { return };
    let frames = synthetic_clip(161, 97, 40, 0.1);
    let config = Config::default()
        .with_overrides(&["confirm.window=5", "damage.radius=6"])
        .unwrap();
    let (skipped, damaged) = assert_parity(&ctx, &config, &frames, Want::default());
    assert!(
        skipped > 0 && damaged > 0,
        "skipped {skipped}, damaged {damaged}"
    );
    let mut cpu = CpuBackend::new(&config);
    let carried = frames
        .iter()
        .filter_map(|f| match cpu.process(f, Want::default()).unwrap() {
            BackendFrame::Accepted(a) => Some(a),
            BackendFrame::Skipped { .. } => None,
        })
        .filter(|a| !a.net_motion.lost && (a.net_motion.dx, a.net_motion.dy) != (0, 0))
        .filter(|a| a.evidence.as_ref().unwrap().data.iter().any(|&v| v > 1))
        .count();
    assert!(carried > 0, "no history carried across a move");
    let off = Config::default()
        .with_overrides(&["confirm.enabled=false"])
        .unwrap();
    assert_parity(&ctx, &off, &frames, ALL);
}

/// The assessable stage (issue 13) on an oblique wall (net on one side only) and through a
/// defocus ramp: both engines' masks and gated evidence equal every frame; the mask is
/// partial on the wall and the gate keeps damage outside it out of the evidence.
#[test]
fn assessable_area_and_gated_evidence() {
    let Some(ctx) = gpu() else { return };
    // The oblique wall also with the mesh pitch on: the window then follows its pitch.
    for (scene, seed, pitch) in [
        ("oblique", 3, false),
        ("defocus", 5, false),
        ("oblique", 4, true),
    ] {
        let config = Config::default()
            .with_overrides(&["assess.enabled=true", "damage.radius=6"])
            .unwrap()
            .with_overrides(&[format!("pitch.enabled={pitch}")])
            .unwrap();
        let mut params = nettear::synth::scene(scene).unwrap();
        (params.width, params.height, params.frames, params.seed) = (161, 97, 24, seed);
        let clip = nettear::synth::SynthClip::new(params);
        let frames: Vec<RgbFrame> = clip.iter().map(|(f, _)| f).collect();
        assert_parity(&ctx, &config, &frames, ALL);
        let mut cpu = CpuBackend::new(&config);
        let (mut partial, mut gated) = (0, 0);
        for f in &frames {
            if let BackendFrame::Accepted(a) = cpu.process(f, Want::default()).unwrap() {
                let m = a.assessable.unwrap();
                let n = m.count();
                partial += (n > 0 && n < (f.width * f.height) as u64) as usize;
                let e = a.evidence.unwrap();
                let w = f.width;
                let outside_damage =
                    (0..w * f.height).any(|i| a.damage.get(i % w, i / w) && !m.get(i % w, i / w));
                assert!((0..w * f.height).all(|i| e.data[i] & 1 == 0 || m.get(i % w, i / w)));
                gated += outside_damage as usize;
            }
        }
        assert!(
            partial > 0 && gated > 0,
            "{scene}: partial {partial}, gated {gated}"
        );
    }
}

/// Overshoot exclusion judged inside the assessable area (`assess.overshoot_inside`, in the
/// adaptive preset) on a pass across the net's edge at an awkward size: equal every stage of
/// every frame; and it acted (some plane's drop differs from the frame-judged one).
#[test]
fn overshoot_judged_inside_the_area() {
    let Some(ctx) = gpu() else { return };
    let mut params = nettear::synth::scene("net-edge").unwrap();
    (params.width, params.height, params.frames, params.seed) = (161, 97, 40, 2);
    let clip = nettear::synth::SynthClip::new(params);
    let frames: Vec<RgbFrame> = clip.iter().map(|(f, _)| f).collect();
    let config = |sets: &[&str]| {
        Config::preset("adaptive")
            .unwrap()
            .with_overrides(sets)
            .unwrap()
    };
    let on = config(&["damage.radius=6"]);
    assert!(on.assess.overshoot_inside);
    assert_parity(&ctx, &on, &frames, ALL);
    let dropped = |config: &Config| {
        let mut cpu = CpuBackend::new(config);
        frames
            .iter()
            .filter_map(|f| match cpu.process(f, Want::default()).unwrap() {
                BackendFrame::Accepted(a) => Some(a.counts.dropped),
                BackendFrame::Skipped { .. } => None,
            })
            .collect::<Vec<_>>()
    };
    let off = config(&["damage.radius=6", "assess.overshoot_inside=false"]);
    assert!(
        dropped(&on) != dropped(&off),
        "judged inside, nothing changed"
    );
}

/// 30 frames of an approach (the mesh growing 2.5×) with duplicates, at an awkward size.
fn approach_clip() -> Vec<RgbFrame> {
    let params = nettear::synth::SynthParams {
        frames: 30,
        width: 161,
        height: 97,
        seed: 5,
        dup_rate: 0.25,
        ..nettear::synth::scene("approach").unwrap()
    };
    nettear::synth::SynthClip::new(params)
        .iter()
        .map(|(f, _)| f)
        .collect()
}

/// The mesh pitch over an approach (the mesh growing 2.5× over the clip) with duplicates, at
/// an awkward size and a short smoothing window: equal every frame, the smoothed pitch known
/// and changing (with the net motion on, whose pool pass writes the pitch's copies of LSPD_k,
/// and off, the pitch's own pool pass); off, no pitch at all.
#[test]
fn mesh_pitch_over_an_approach() {
    let Some(ctx) = gpu() else { return };
    let frames = approach_clip();
    let config = Config::default()
        .with_overrides(&["pitch.enabled=true", "pitch.window=3"])
        .unwrap();
    let (skipped, _) = assert_parity(&ctx, &config, &frames, Want::default());
    assert!(skipped > 0, "no duplicate");
    let still = config.with_overrides(&["motion.enabled=false"]).unwrap();
    assert_parity(&ctx, &still, &frames, Want::default());
    let mut cpu = CpuBackend::new(&config);
    let pitches: std::collections::BTreeSet<u32> = frames
        .iter()
        .filter_map(|f| match cpu.process(f, Want::default()).unwrap() {
            BackendFrame::Accepted(a) => Some(a.mesh_pitch.unwrap().pitch16),
            BackendFrame::Skipped { .. } => None,
        })
        .filter(|&p| p > 0)
        .collect();
    assert!(pitches.len() >= 3, "smoothed pitches {pitches:?}");
    let mut off = CpuBackend::new(&Config::default());
    match off.process(&frames[0], Want::default()).unwrap() {
        BackendFrame::Accepted(a) => assert_eq!(a.mesh_pitch, None),
        BackendFrame::Skipped { .. } => unreachable!("the first frame is accepted"),
    }
}

/// `damage.radius = "auto"` over an approach (the mesh growing 2.5×) with duplicates: equal
/// every stage of every frame (R decided on the device from the kept pitch, the damage chain
/// reading it from the counts), and R followed the pitch (several radii, each the rounded
/// 707 permille of the smoothed pitch, or what the frame holds).
#[test]
fn auto_radius_over_an_approach() {
    let Some(ctx) = gpu() else { return };
    let frames = approach_clip();
    let config = Config::default()
        .with_overrides(&["pitch.enabled=true", "pitch.window=3", "damage.radius=auto"])
        .unwrap();
    let (skipped, damaged) = assert_parity(&ctx, &config, &frames, ALL);
    assert!(
        skipped > 0 && damaged > 0,
        "skipped {skipped}, damaged {damaged}"
    );
    let mut cpu = CpuBackend::new(&config);
    let mut radii = std::collections::BTreeSet::new();
    for f in &frames {
        if let BackendFrame::Accepted(a) = cpu.process(f, Want::default()).unwrap() {
            let m = a.mesh_pitch.unwrap();
            if a.counts.radius_auto {
                // At most (97 − 1)/2: the disc fits the frame.
                let r = (m.pitch16 as u64 * 707 + 8000) / 16000;
                assert_eq!(a.counts.radius, r.min(48));
                radii.insert(a.counts.radius);
            }
        }
    }
    assert!(radii.len() >= 3, "radii {radii:?}");
}

/// `damage.radius = "auto"` with no net in view (smooth water: no LSPD, no pitch
/// confidence): every frame falls back to `damage.radius_fallback` on both engines, and says
/// so (radius_auto false); the damage is the fixed radius's exactly.
#[test]
fn auto_radius_falls_back_without_a_net() {
    let Some(ctx) = gpu() else { return };
    let (w, h) = (97, 61);
    let frames: Vec<RgbFrame> = (0..8)
        .map(|i| {
            let data = (0..w * h)
                .flat_map(|p| {
                    let (x, y) = (p % w, p / w);
                    let v = (40 + x / 3 + y / 4 + 2 * i) as u8;
                    [v / 2, v, v]
                })
                .collect();
            RgbFrame::new(w, h, data)
        })
        .collect();
    let sets = [
        "pitch.enabled=true",
        "damage.radius=auto",
        "damage.radius_fallback=9",
        "frame_error.duplicate_motion_percent=0",
    ];
    let auto = Config::default().with_overrides(&sets).unwrap();
    assert_parity(&ctx, &auto, &frames, ALL);
    let fixed = Config::default()
        .with_overrides(&[&sets[..1], &["damage.radius=9", sets[3]]].concat())
        .unwrap();
    let (mut a, mut b) = (CpuBackend::new(&auto), CpuBackend::new(&fixed));
    for f in &frames {
        match (
            a.process(f, Want::default()).unwrap(),
            b.process(f, Want::default()).unwrap(),
        ) {
            (BackendFrame::Accepted(x), BackendFrame::Accepted(y)) => {
                assert_eq!(x.mesh_pitch.unwrap().confidence, 0);
                assert_eq!((x.counts.radius, x.counts.radius_auto), (9, false));
                assert_eq!(x.damage, y.damage);
                assert_eq!(x.counts, y.counts);
            }
            _ => panic!("every frame is accepted"),
        }
    }
}

/// The motion-aware update and the reset (`[background]`) on a clip that hovers, then pans,
/// with duplicates: equal every frame (the unblock decision and the reset are made on the
/// device from kept counts slots). Both on, the clip has blocked and unblocked updates; the
/// reset alone (the background then stays blocked and keeps overshooting) resets planes;
/// the motion-aware update alone as well.
#[test]
fn motion_aware_update_and_reset() {
    let Some(ctx) = gpu() else { return };
    let clip = |hover| {
        let clip = nettear::synth::SynthClip::new(nettear::synth::SynthParams {
            frames: 48,
            width: 161,
            height: 97,
            seed: 3,
            hover,
            pan_speed: Some(12.0),
            dup_rate: 0.1,
            ..Default::default()
        });
        clip.iter().map(|(f, _)| f).collect::<Vec<RgbFrame>>()
    };
    let (hover, pan) = (clip(true), clip(false));
    let small = ["tmcsu.sampling=2", "tmcsu.buffer_size=4", "damage.radius=6"];
    let aware = [
        "background.motion_aware=true",
        "background.fallback_pitch=4",
        "background.unblock_motion_percent=50",
    ];
    let reset = ["background.reset_after=3"];
    // The dense net panned from the first frame keeps overshooting while blocked.
    for (frames, sets, want_unblocked, want_resets) in [
        (&hover, [&aware[..], &reset[..]].concat(), true, false),
        (&pan, reset.to_vec(), false, true),
        (&hover, aware.to_vec(), true, false),
    ] {
        let config = Config::default()
            .with_overrides(&[&small[..], &sets[..]].concat())
            .unwrap();
        let (skipped, _) = assert_parity(&ctx, &config, frames, ALL);
        assert!(skipped > 0, "no duplicate skipped");
        let mut cpu = CpuBackend::new(&config);
        let (mut blocked, mut unblocked, mut resets) = (0, 0, 0);
        for f in frames {
            if let BackendFrame::Accepted(a) = cpu.process(f, Want::default()).unwrap() {
                blocked += (a.update && !a.counts.background_unblocked) as usize;
                unblocked += a.counts.background_unblocked as usize;
                resets += a.counts.background_reset.iter().filter(|&&r| r).count();
            }
        }
        let ok = blocked > 0 && (unblocked > 0) == want_unblocked && (!want_resets || resets > 0);
        assert!(
            ok,
            "{sets:?}: blocked {blocked}, unblocked {unblocked}, resets {resets}"
        );
    }
}

/// The appearance check on (issue 10): plates, buoys and a tether on the net at a size that
/// is no multiple of a tile or a mask word, equal every frame; and the gate mattered (some
/// frame's evidence differs from the one with the check off).
#[test]
fn appearance_check_on_an_attached_clip() {
    let Some(ctx) = gpu() else { return };
    let frames = attached_clip(0.0);
    let sets = ["damage.radius=8", "appearance.enabled=true"];
    let on = Config::default().with_overrides(&sets).unwrap();
    let (_, damaged) = assert_parity(&ctx, &on, &frames, Want::default());
    assert!(damaged > 0);
    let off = Config::default().with_overrides(&sets[..1]).unwrap();
    assert!(
        cpu_evidence(&on, &frames) != cpu_evidence(&off, &frames),
        "the gate never rejected"
    );
}

/// `--preset adaptive` (every stage beyond the thesis at once: mesh pitch, motion-aware
/// update with w_b = 0, assessable area and appearance check both gating the evidence) on a
/// clip with objects on the net and duplicates, at an awkward size: equal every stage of
/// every frame; and the gates acted (the evidence differs with both off).
#[test]
fn adaptive_preset_every_stage() {
    let Some(ctx) = gpu() else { return };
    let frames = attached_clip(0.1);
    let small = ["damage.radius=8", "tmcsu.sampling=2", "tmcsu.buffer_size=4"];
    let adaptive = |more: &[&str]| {
        Config::preset("adaptive")
            .unwrap()
            .with_overrides(&[&small[..], more].concat())
            .unwrap()
    };
    let on = adaptive(&[]);
    let (skipped, damaged) = assert_parity(&ctx, &on, &frames, ALL);
    assert!(
        skipped > 0 && damaged > 0,
        "skipped {skipped}, damaged {damaged}"
    );
    // The gates alone: the overshoot judged on the net needs the area, so both sides judge
    // it on the frame.
    let frame_judged = ["assess.overshoot_inside=false"];
    let ungated = adaptive(&[
        "appearance.enabled=false",
        "assess.enabled=false",
        frame_judged[0],
    ]);
    assert!(
        cpu_evidence(&adaptive(&frame_judged), &frames) != cpu_evidence(&ungated, &frames),
        "the gates never acted"
    );
}

/// SD in net coordinates (`single_difference.follow_net`, on in the adaptive preset) on a
/// panned dense net at an awkward size: equal every stage of every frame; and it acted (FG_k
/// differs from the one with SD_k, `follow_net=false`, in some frame).
#[test]
fn net_difference_on_a_panned_net() {
    let Some(ctx) = gpu() else { return };
    let clip = nettear::synth::SynthClip::new(nettear::synth::SynthParams {
        frames: 16,
        width: 173,
        height: 101,
        seed: 2,
        ..nettear::synth::scene("dense-pan").unwrap()
    });
    let frames: Vec<RgbFrame> = clip.iter().map(|(f, _)| f).collect();
    let sets = ["damage.radius=8", "single_difference.follow_net=true"];
    let config = |sets: &[&str]| {
        Config::preset("adaptive")
            .unwrap()
            .with_overrides(sets)
            .unwrap()
    };
    let on = config(&sets);
    assert_parity(&ctx, &on, &frames, ALL);
    let foreground = |config: &Config| {
        let mut cpu = CpuBackend::new(config);
        let want = Want {
            foreground: true,
            stages: false,
        };
        frames
            .iter()
            .filter_map(|f| match cpu.process(f, want).unwrap() {
                BackendFrame::Accepted(a) => a.foreground,
                BackendFrame::Skipped { .. } => None,
            })
            .collect::<Vec<_>>()
    };
    assert!(
        foreground(&on)
            != foreground(&config(&[
                "damage.radius=8",
                "single_difference.follow_net=false"
            ])),
        "SD in net coordinates never changed FG"
    );
}

/// The CPU engine's evidence maps E_k of the accepted frames of a clip.
fn cpu_evidence(config: &Config, frames: &[RgbFrame]) -> Vec<nettear::frame::Plane> {
    let mut cpu = CpuBackend::new(config);
    frames
        .iter()
        .filter_map(|f| match cpu.process(f, Want::default()).unwrap() {
            BackendFrame::Accepted(a) => a.evidence,
            BackendFrame::Skipped { .. } => None,
        })
        .collect()
}

/// 30 frames of the `attached` scene (plates, buoys, a tether on the net) at 173×101, a size
/// that is no multiple of a tile or a mask word.
fn attached_clip(dup_rate: f64) -> Vec<RgbFrame> {
    let clip = nettear::synth::SynthClip::new(nettear::synth::SynthParams {
        frames: 30,
        width: 173,
        height: 101,
        seed: 3,
        dup_rate,
        ..nettear::synth::scene("attached").unwrap()
    });
    clip.iter().map(|(f, _)| f).collect()
}
