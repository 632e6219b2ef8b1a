//! Every GPU stage alone equals its CPU function bit for bit, in property tests: random sizes
//! (1×1 always among them, widths not divisible by 4 or 32), random contents, random
//! parameters. Each runs one stage's passes through `gpu::harness` on inputs written straight
//! into the device buffers, so a failure names the stage. A new stage's test is one more
//! `check_stage` call.

mod common;

use common::Rng;
use nettear::config::{Config, Radius};
use nettear::contract::{MeshPitch, NetMotion};
use nettear::cpu;
use nettear::cpu::net_motion::MotionParams;
use nettear::frame::{BitMask, Plane, RgbFrame, PLANES};
use nettear::gpu::counts;
use nettear::gpu::harness::{Harness, HarnessFrame, Planes};
use nettear::gpu::plan::FrameCtx;
use nettear::gpu::stages::{
    appearance, assessable, evidence, foreground, frame_error, gauss, lspd, median_smooth,
    mesh_pitch, morphology, net_motion, pixel_masks, tmcsu_update,
};
use proptest::prelude::*;
use proptest::test_runner::{Config as RunnerConfig, TestCaseError, TestRunner};

/// A frame size: 1×1 in one case of eight, else up to 100×40.
fn size() -> impl Strategy<Value = (usize, usize)> {
    prop_oneof![1 => Just((1, 1)), 7 => (1usize..=100, 1usize..=40)]
}

/// Runs `test` on `cases` random values of `strategy` with stages compiled for `config`,
/// and names the stage on failure. Without a GPU adapter it is the common SKIP.
fn check_stage<S: Strategy>(
    stage: &str,
    config: &Config,
    cases: u32,
    strategy: S,
    test: impl Fn(&Harness, S::Value) -> Result<(), TestCaseError>,
) {
    let Some(ctx) = common::gpu() else { return };
    let harness = Harness::new(&ctx.device, &ctx.queue, config).expect("stages compile");
    let mut runner = TestRunner::new(RunnerConfig {
        cases,
        failure_persistence: None,
        ..RunnerConfig::default()
    });
    if let Err(e) = runner.run(&strategy, |v| test(&harness, v)) {
        panic!("stage {stage} differs from its CPU mirror: {e}");
    }
}

/// Five planes of `w`×`h`: a smooth ramp plus noise of the given amplitude (0..=255), so
/// thresholds see both small and large differences.
fn planes(w: usize, h: usize, amplitude: u32, rng: &mut Rng) -> Vec<Plane> {
    (0..PLANES)
        .map(|c| {
            let data = (0..w * h)
                .map(|i| {
                    let ramp = ((i % w) * 3 + (i / w) * 5 + c * 40) as u32;
                    let noise = rng.next() % (amplitude + 1);
                    ((ramp + noise) % 256) as u8
                })
                .collect();
            Plane::from_vec(w, h, data)
        })
        .collect()
}

/// A mask with about `percent` % of its pixels set, in runs (so morphology sees structure).
fn mask(w: usize, h: usize, percent: u32, rng: &mut Rng) -> BitMask {
    let mut on = false;
    BitMask::from_fn(w, h, |_, _| {
        if rng.next().is_multiple_of(4) {
            on = rng.next() % 100 < percent;
        }
        on
    })
}

fn frame<'a>(h: &'a Harness, (w, hh): (usize, usize), config: &Config) -> HarnessFrame<'a> {
    h.frame(w, hh, config).expect("buffers")
}

fn gpu_err(e: nettear::Error) -> TestCaseError {
    TestCaseError::fail(e.to_string())
}

fn ok(cond: bool, what: String) -> Result<(), TestCaseError> {
    if cond {
        Ok(())
    } else {
        Err(TestCaseError::fail(what))
    }
}

#[test]
fn gauss_matches_colour_then_gauss() {
    let config = Config::default();
    check_stage(
        "gauss",
        &config,
        24,
        (size(), any::<u32>()),
        |h, (wh, seed)| {
            let f = frame(h, wh, &config);
            let mut rng = Rng(seed | 1);
            let rgb = RgbFrame::new(
                wh.0,
                wh.1,
                (0..3 * wh.0 * wh.1).map(|_| rng.next() as u8).collect(),
            );
            f.write_rgb(&rgb);
            let ctx = FrameCtx {
                cur: 1,
                ..Default::default()
            };
            f.run(gauss::Gauss::new, &ctx).map_err(gpu_err)?;
            let got = f.planes(Planes::Filtered(1)).map_err(gpu_err)?;
            prop_assert_eq!(got, cpu::filtered_planes(&rgb, &config));
            Ok(())
        },
    );
}

/// With the mesh pitch's thread mask (`pitch.thread_sign` t > 0) also the V plane's S ≤ −t
/// and S ≥ t and their counts.
#[test]
fn pixel_masks_match_sharpness_single_difference_and_subtraction() {
    let mut config = Config::default();
    config.pitch.enabled = true;
    let strategy = (
        size(),
        any::<u32>(),
        0u32..=255,
        any::<bool>(),
        any::<bool>(),
        0usize..2,
        prop_oneof![Just(0u32), 1u32..=3, 4u32..=255],
    );
    check_stage(
        "pixel_masks",
        &config,
        24,
        strategy,
        |h, (wh, seed, amp, has_previous, update, cur, thread_sign)| {
            let mut config = config;
            config.pitch.thread_sign = thread_sign;
            let f = frame(h, wh, &config);
            let mut rng = Rng(seed | 1);
            let (current, previous, smoothed) = (
                planes(wh.0, wh.1, amp, &mut rng),
                planes(wh.0, wh.1, amp, &mut rng),
                planes(wh.0, wh.1, amp, &mut rng),
            );
            f.write_planes(Planes::Filtered(cur), &current);
            f.write_planes(Planes::Filtered(1 - cur), &previous);
            f.write_planes(Planes::Smoothed, &smoothed);
            f.write_counts(&[0; counts::WORDS as usize]);
            let ctx = FrameCtx {
                cur,
                has_previous,
                update,
                ..Default::default()
            };
            f.run(pixel_masks::PixelMasks::new, &ctx).map_err(gpu_err)?;
            let want = cpu::pixel_masks::pixel_masks(
                &current,
                has_previous.then_some(&previous[..]),
                (!update).then_some(&smoothed[..]),
                &config,
            );
            let at = f.arena();
            prop_assert_eq!(
                f.masks(at.sharp, PLANES as u32).map_err(gpu_err)?,
                want.sharp
            );
            prop_assert_eq!(&f.mask(at.sd).map_err(gpu_err)?, &want.single_difference);
            let words = f.counts().map_err(gpu_err)?;
            prop_assert_eq!(
                words[counts::SD as usize] as u64,
                want.single_difference.count()
            );
            if let Some(temporal) = want.temporal {
                prop_assert_eq!(
                    f.masks(at.temporal, PLANES as u32).map_err(gpu_err)?,
                    temporal
                );
            }
            prop_assert_eq!(want.threads.is_some(), thread_sign > 0);
            if let Some(threads) = want.threads {
                prop_assert_eq!(f.masks(at.threads, 2).map_err(gpu_err)?, threads.to_vec());
                prop_assert_eq!(
                    [
                        words[counts::THREADS_DARK as usize] as u64,
                        words[counts::THREADS_BRIGHT as usize] as u64
                    ],
                    threads.map(|m| m.count())
                );
            }
            Ok(())
        },
    );
}

#[test]
fn subtract_ddt_matches_the_subtraction() {
    let config = Config::default();
    check_stage(
        "subtract_ddt",
        &config,
        16,
        (size(), any::<u32>(), 0u32..=255),
        |h, (wh, seed, amp)| {
            let f = frame(h, wh, &config);
            let mut rng = Rng(seed | 1);
            let (current, smoothed) = (
                planes(wh.0, wh.1, amp, &mut rng),
                planes(wh.0, wh.1, amp, &mut rng),
            );
            f.write_planes(Planes::Filtered(0), &current);
            f.write_planes(Planes::Smoothed, &smoothed);
            f.write_counts(&[0; counts::WORDS as usize]);
            let ctx = FrameCtx {
                update: true,
                ..Default::default()
            };
            f.run(pixel_masks::SubtractDdt::new, &ctx)
                .map_err(gpu_err)?;
            let want = cpu::subtract_ddt::subtract_ddt_planes(
                &current,
                &smoothed,
                &config.tmcsu.thresholds,
            );
            let words = f.counts().map_err(gpu_err)?;
            for (c, t) in want.iter().enumerate() {
                prop_assert_eq!(
                    words[counts::TEMPORAL as usize + c] as u64,
                    t.count(),
                    "plane {}",
                    c
                );
            }
            prop_assert_eq!(
                f.masks(f.arena().temporal, PLANES as u32)
                    .map_err(gpu_err)?,
                want
            );
            Ok(())
        },
    );
}

#[test]
fn net_difference_matches_the_moved_frame_difference() {
    let mut config = Config::default();
    config.single_difference.follow_net = true;
    let strategy = (
        size(),
        any::<u32>(),
        0u32..=80,
        (-45i32..=45, -20i32..=20),
        0u32..4,
        any::<bool>(),
        0usize..2,
    );
    check_stage(
        "net_difference",
        &config,
        32,
        strategy,
        |h, (wh, seed, amp, (dx, dy), lost, moved_net, cur)| {
            let f = frame(h, wh, &config);
            let mut rng = Rng(seed | 1);
            let current = planes(wh.0, wh.1, amp, &mut rng);
            // I_(k−1): either unrelated, or I_k moved back by the net's motion (with noise),
            // where most of SD'_k cancels.
            let previous = if moved_net {
                current
                    .iter()
                    .map(|p| {
                        let mut q = p.clone();
                        for y in 0..wh.1 {
                            for x in 0..wh.0 {
                                let v = p.get_clamped(
                                    x as isize + dx as isize,
                                    y as isize + dy as isize,
                                );
                                q.set(x, y, v.saturating_add((rng.next() % 16) as u8));
                            }
                        }
                        q
                    })
                    .collect()
            } else {
                planes(wh.0, wh.1, amp, &mut rng)
            };
            let sd = mask(wh.0, wh.1, 40, &mut rng);
            let motion = NetMotion {
                dx,
                dy,
                confidence: 700,
                lost: lost == 0,
                ..Default::default()
            };
            f.write_planes(Planes::Filtered(cur), &current);
            f.write_planes(Planes::Filtered(1 - cur), &previous);
            f.write_mask(f.arena().sd, &sd);
            let mut words = [0u32; counts::WORDS as usize];
            words[counts::MOTION_DX as usize] = dx as u32;
            words[counts::MOTION_DY as usize] = dy as u32;
            words[counts::MOTION_CONFIDENCE as usize] = 700 | (motion.lost as u32) << 16;
            f.write_counts(&words);
            let ctx = FrameCtx {
                cur,
                ..Default::default()
            };
            // The foreground pass computes SD'_k (no pass of its own).
            f.run(foreground::Foreground::new, &ctx).map_err(gpu_err)?;
            let want = cpu::net_difference::net_difference(
                &current,
                &previous,
                &sd,
                &motion,
                &config.single_difference.thresholds,
            );
            prop_assert_eq!(f.mask(f.arena().net_difference).map_err(gpu_err)?, want);
            Ok(())
        },
    );
}

#[test]
fn frame_error_matches_the_duplicate_test() {
    let config = Config::default();
    let strategy = (size(), 0u32..4000, any::<bool>(), 0u32..=20);
    check_stage(
        "frame_error",
        &config,
        24,
        strategy,
        |h, (wh, motion, has_previous, percent)| {
            let mut config = config;
            config.frame_error.duplicate_motion_percent = percent;
            let f = frame(h, wh, &config);
            let mut words = [0; counts::WORDS as usize];
            words[counts::SD as usize] = motion;
            f.write_counts(&words);
            let ctx = FrameCtx {
                has_previous,
                ..Default::default()
            };
            // frame_error is the plan's gate, not a Step: it runs alone with an empty table.
            f.run(|b| Gate(frame_error::FrameError::new(b)), &ctx)
                .map_err(gpu_err)?;
            let words = f.counts().map_err(gpu_err)?;
            let accepted = words[counts::ACCEPT as usize] == 1;
            // An accepted frame's step of the frame state waits for the next frame's pass.
            let pending = words[counts::STATE_PENDING as usize];
            let duplicate = cpu::frame_error::is_duplicate(motion as u64, wh.0, wh.1, percent);
            ok(
                accepted == (!has_previous || !duplicate) && pending == accepted as u32,
                format!("accepted {accepted}, pending {pending}, motion {motion}"),
            )
        },
    );
}

/// frame_error run as a step of its own (its table empty).
struct Gate(frame_error::FrameError);

impl nettear::gpu::plan::Step for Gate {
    fn passes<'a>(&'a self, frame: &FrameCtx, out: &mut Vec<&'a nettear::gpu::plan::Pass>) {
        self.0.passes(frame, out);
    }

    fn prepare(&self, queue: &wgpu::Queue, frame: &FrameCtx) {
        self.0.write_table(queue, frame, &[]);
    }
}

/// LSPD_k from the five sharpness masks: by the LSPD stage's pass with the net motion off,
/// and by the net motion's pool pass with it on (which leaves the history and pooled masks
/// to the net motion's tests).
#[test]
fn lspd_matches_median_or() {
    let strategy = (
        size(),
        any::<u32>(),
        0u32..=100,
        prop_oneof![Just(1u32), Just(3), Just(5), Just(7)],
        any::<bool>(),
    );
    check_stage(
        "lspd",
        &Config::default(),
        24,
        strategy,
        |h, (wh, seed, percent, median, motion)| {
            let mut config = Config::default();
            config.lspd.median_size = median;
            config.motion.enabled = motion;
            let f = frame(h, wh, &config);
            let mut rng = Rng(seed | 1);
            let sharp: Vec<BitMask> = (0..PLANES)
                .map(|_| mask(wh.0, wh.1, percent, &mut rng))
                .collect();
            let at = f.arena();
            for (c, m) in sharp.iter().enumerate() {
                f.write_mask(at.sharp + c as u32 * f.res.geometry.mask_words(), m);
            }
            f.write_counts(&[0; counts::WORDS as usize]);
            if motion {
                f.run(net_motion::NetMotionStep::new, &FrameCtx::default())
            } else {
                f.run(lspd::Lspd::new, &FrameCtx::default())
            }
            .map_err(gpu_err)?;
            let want = cpu::lspd::median_or(&sharp, median);
            prop_assert_eq!(
                f.counts().map_err(gpu_err)?[counts::LSPD as usize] as u64,
                want.count()
            );
            prop_assert_eq!(f.mask(at.lspd).map_err(gpu_err)?, want);
            Ok(())
        },
    );
}

/// A net-like LSPD mask: thread edges every `pitch` px, holes (rectangles without net) and
/// sparse noise, so every rule of the assessable stage is met somewhere and missed elsewhere.
/// With `twins`, each hole has a twin of its height a few px to its right: two tears close
/// together, whose unseeded rings join (the gaps of the stage's step 3).
fn holed_net_mask(
    w: usize,
    h: usize,
    pitch: usize,
    holes: u32,
    twins: bool,
    rng: &mut Rng,
) -> BitMask {
    let boxes: Vec<[usize; 4]> = (0..holes)
        .flat_map(|_| {
            let (x, y) = (rng.next() as usize % w, rng.next() as usize % h);
            let (bw, bh) = (rng.next() as usize % 160, rng.next() as usize % 120);
            let twin = x + bw + 4 + rng.next() as usize % 24;
            let one = [x, y, x + bw, y + bh];
            [Some(one), twins.then_some([twin, y, twin + bw, y + bh])]
        })
        .flatten()
        .collect();
    BitMask::from_fn(w, h, |x, y| {
        let hole = boxes
            .iter()
            .any(|b| x >= b[0] && x < b[2] && y >= b[1] && y < b[3]);
        let net = x % pitch < 2 || y % pitch < 2;
        (!hole && net) || rng.next().is_multiple_of(61)
    })
}

/// One case of the assessable stage: `lspd` and the five T_c in, the area's mask and the T_c
/// counts inside it (with `inside`) out, against the CPU mirror.
fn assessable_case(
    h: &Harness,
    config: &Config,
    lspd: &BitMask,
    temporal: &[BitMask],
    pitch: Option<u32>,
) -> Result<(), TestCaseError> {
    let f = frame(h, (lspd.width, lspd.height), config);
    let at = f.arena();
    f.write_mask(at.lspd, lspd);
    for (c, t) in temporal.iter().enumerate() {
        f.write_mask(at.temporal + c as u32 * f.res.geometry.mask_words(), t);
    }
    // The smoothed pitch (1/16 px) in its count slot, as the pitch stage leaves it.
    let mut words = [0; counts::WORDS as usize];
    words[counts::PITCH as usize] = pitch.unwrap_or(0);
    f.write_counts(&words);
    let slot = pitch.map(|_| counts::PITCH);
    f.run(
        |b| assessable::Assessable::with_pitch_slot(b, slot),
        &FrameCtx::default(),
    )
    .map_err(gpu_err)?;
    let p = cpu::assessable::AssessParams::new(&config.assess);
    let want = cpu::assessable::assessable(&p, lspd, pitch);
    prop_assert_eq!(f.assessable().map_err(gpu_err)?, want.clone());
    // The counts of T_c inside the area, only when the foreground judges them there.
    let words = f.counts().map_err(gpu_err)?;
    let got = cpu::assessable::InsideCounts {
        temporal: std::array::from_fn(|c| words[counts::TEMPORAL_INSIDE as usize + c] as u64),
        pixels: words[counts::ASSESSED as usize] as u64,
    };
    let want = if config.assess.overshoot_inside {
        cpu::assessable::inside_counts(temporal, &want)
    } else {
        Default::default()
    };
    prop_assert_eq!(got, want);
    Ok(())
}

#[test]
fn assessable_matches_its_tile_rules() {
    // Frames of up to 22×15 tiles, so that holes lie both within and beyond the hole rule's
    // reach of the frame's edges and of each other.
    let size = prop_oneof![
        1 => Just((1, 1)),
        2 => (1usize..=100, 1usize..=40),
        5 => (60usize..=360, 30usize..=240)
    ];
    let rules = (
        1u32..=4,
        0u32..=120,
        0u32..=80,
        0u32..=100,
        0u32..=200,
        0u32..=20,
    );
    let pitch = prop_oneof![Just(None), (0u32..=90 * 16).prop_map(Some)];
    let strategy = (
        size,
        any::<u32>(),
        4usize..=40,
        0u32..=6,
        rules,
        pitch,
        any::<bool>(),
        any::<bool>(),
    );
    check_stage(
        "assessable",
        &Config::default(),
        48,
        strategy,
        |h, (wh, seed, net_pitch, holes, rules, pitch, inside, twins)| {
            let mut config = Config::default();
            config.assess.enabled = true;
            config.assess.overshoot_inside = inside;
            let a = &mut config.assess;
            (a.window, a.density_permille, a.occupied_permille) = (rules.0, rules.1, rules.2);
            (a.occupied_percent, a.max_hole) = (rules.3, rules.4);
            a.max_hole_pitches = rules.5;
            let mut rng = Rng(seed | 1);
            let lspd = holed_net_mask(wh.0, wh.1, net_pitch, holes, twins, &mut rng);
            let temporal: Vec<BitMask> = (0..PLANES)
                .map(|c| mask(wh.0, wh.1, 20 * c as u32, &mut rng))
                .collect();
            assessable_case(h, &config, &lspd, &temporal, pitch)
        },
    );
}

#[test]
fn assessable_closes_the_gap_between_two_tears() {
    // Two 160×48 px tears 16 px apart in a net of 18 px (`cpu::assessable`'s unit test): the
    // tiles between them find seeds above and below only, and step 3 (gaps enclosed by the
    // area) takes them in; a net-free bay beside them has the area on three sides only, and
    // step 3 leaves it as step 2 does. The random cases above need not make either.
    let Some(ctx) = common::gpu() else { return };
    let mut config = Config::default();
    config.assess.enabled = true;
    config.assess.overshoot_inside = true;
    let harness = Harness::new(&ctx.device, &ctx.queue, &config).expect("stages compile");
    let lspd = BitMask::from_fn(640, 256, |x, y| {
        let tear = ((96..256).contains(&x) || (272..432).contains(&x)) && (96..144).contains(&y);
        let bay = x >= 464 && (48..208).contains(&y);
        let thread = |v: usize| matches!(v % 18, 0 | 2);
        !tear && !bay && (thread(x) || thread(y))
    });
    let p = cpu::assessable::AssessParams::new(&config.assess);
    let tiles = cpu::assessable::tiles(&p, &lspd, None);
    assert_ne!(tiles.filled, tiles.assessable, "step 3 has a gap to close");
    let mut rng = Rng(7);
    let temporal: Vec<BitMask> = (0..PLANES)
        .map(|c| mask(640, 256, 20 * c as u32, &mut rng))
        .collect();
    if let Err(e) = assessable_case(&harness, &config, &lspd, &temporal, None) {
        panic!("stage assessable differs from its CPU mirror: {e}");
    }
}

/// Sweep chunks (rows per column invocation, words per row invocation): whole, or small.
fn chunks() -> impl Strategy<Value = Option<(u32, u32)>> {
    prop_oneof![Just(None), (1u32..=9, 1u32..=3).prop_map(Some)]
}

#[test]
fn blocking_filter_matches_its_closings() {
    let radius = prop_oneof![Just(0u32), 1u32..=4, 14u32..=17];
    let strategy = (
        size(),
        any::<u32>(),
        0u32..=60,
        [radius.clone(), radius.clone(), radius.clone(), radius],
        chunks(),
    );
    check_stage(
        "morphology (blocking filter)",
        &Config::default(),
        24,
        strategy,
        |h, (wh, seed, percent, r, chunks)| {
            let mut config = Config::default();
            let t = &mut config.tmcsu;
            (
                t.close_previous_fg,
                t.close_sd,
                t.close_lspd,
                t.close_blocking,
            ) = (r[0], r[1], r[2], r[3]);
            let mut f = frame(h, wh, &config);
            if let Some((rows, words)) = chunks {
                f.set_sweep_chunks(rows, words);
            }
            let mut rng = Rng(seed | 1);
            let (fgt, sd, lspd) = (
                mask(wh.0, wh.1, percent, &mut rng),
                mask(wh.0, wh.1, percent, &mut rng),
                mask(wh.0, wh.1, percent, &mut rng),
            );
            let at = f.arena();
            f.write_mask(at.fgt, &fgt);
            f.write_mask(at.sd, &sd);
            f.write_mask(at.lspd, &lspd);
            let ctx = FrameCtx {
                update: true,
                ..Default::default()
            };
            f.run(morphology::BlockingFilter::new, &ctx)
                .map_err(gpu_err)?;
            let want = cpu::blocking_filter::blocking_filter(&fgt, &sd, &lspd, &config.tmcsu);
            prop_assert_eq!(f.mask(at.blocking).map_err(gpu_err)?, want);
            Ok(())
        },
    );
}

#[test]
fn damage_matches_not_open_close_median() {
    let radius = prop_oneof![0u32..=3, Just(14u32), Just(15u32), 20u32..=24];
    let median = prop_oneof![Just(1u32), Just(3), Just(5)];
    let strategy = (size(), any::<u32>(), 0u32..=100, radius, median, chunks());
    check_stage(
        "morphology (damage)",
        &Config::default(),
        24,
        strategy,
        |h, (wh, seed, percent, radius, median, chunks)| {
            let mut config = Config::default();
            (config.damage.radius, config.damage.median_size) = (Radius::Fixed(radius), median);
            let mut f = frame(h, wh, &config);
            if let Some((rows, words)) = chunks {
                f.set_sweep_chunks(rows, words);
            }
            let fg = mask(wh.0, wh.1, percent, &mut Rng(seed | 1));
            let at = f.arena();
            f.write_mask(at.fg, &fg);
            f.write_counts(&[0; counts::WORDS as usize]);
            f.run(morphology::Damage::new, &FrameCtx::default())
                .map_err(gpu_err)?;
            let want = cpu::damage::damage(&fg, &config.damage, radius);
            let got = f.counts().map_err(gpu_err)?;
            prop_assert_eq!(got[counts::DAMAGE as usize] as u64, want.count());
            prop_assert_eq!(
                (
                    got[counts::DAMAGE_RADIUS as usize],
                    got[counts::DAMAGE_RADIUS_AUTO as usize]
                ),
                (radius, 0)
            );
            prop_assert_eq!(f.mask(at.damage).map_err(gpu_err)?, want);
            Ok(())
        },
    );
}

/// `damage.radius = "auto"`: R decided on the device from the pitch in the counts (confident
/// or not, frames too small for it), the same as `DamageConfig::scale` and the CPU damage
/// with that R, recorded in the counts.
#[test]
fn damage_with_the_radius_from_the_pitch_matches() {
    let pitch16 = prop_oneof![Just(0u32), 16u32..=80 * 16, 1000u32..=4080];
    let strategy = (
        size(),
        any::<u32>(),
        0u32..=100,
        pitch16,
        0u32..=300,
        chunks(),
    );
    let mut config = Config::default();
    config.pitch.enabled = true;
    config.damage.radius = Radius::Auto;
    config.damage.radius_fallback = 5;
    check_stage(
        "morphology (damage, auto radius)",
        &config,
        24,
        strategy,
        |h, (wh, seed, percent, pitch16, confidence, chunks)| {
            let mut f = frame(h, wh, &config);
            if let Some((rows, words)) = chunks {
                f.set_sweep_chunks(rows, words);
            }
            let fg = mask(wh.0, wh.1, percent, &mut Rng(seed | 1));
            let at = f.arena();
            f.write_mask(at.fg, &fg);
            let mut words = [0; counts::WORDS as usize];
            words[counts::PITCH as usize] = pitch16;
            words[counts::PITCH_CONFIDENCE as usize] = confidence;
            f.write_counts(&words);
            f.run(morphology::Damage::new, &FrameCtx::default())
                .map_err(gpu_err)?;
            let scale = config.damage.scale(
                pitch16,
                confidence,
                config.pitch.min_confidence,
                wh.0 as u32,
                wh.1 as u32,
            );
            let want = cpu::damage::damage(&fg, &config.damage, scale.radius);
            let got = f.counts().map_err(gpu_err)?;
            prop_assert_eq!(
                (
                    got[counts::DAMAGE_RADIUS as usize],
                    got[counts::DAMAGE_RADIUS_AUTO as usize]
                ),
                (scale.radius, scale.auto as u32)
            );
            prop_assert_eq!(got[counts::DAMAGE as usize] as u64, want.count());
            prop_assert_eq!(f.mask(at.damage).map_err(gpu_err)?, want);
            Ok(())
        },
    );
}

#[test]
fn tmcsu_update_matches_over_several_updates() {
    let strategy = (size(), any::<u32>(), 1u32..=6, 0u32..=3, 2usize..=8);
    check_stage(
        "tmcsu_update",
        &Config::default(),
        16,
        strategy,
        |h, (wh, seed, slots, preservation, updates)| {
            let mut config = Config::default();
            (config.tmcsu.buffer_size, config.tmcsu.preservation) = (slots, preservation);
            let f = frame(h, wh, &config);
            let mut rng = Rng(seed | 1);
            let mut buffers = vec![cpu::tmcsu_update::SampleBuffer::new(slots as usize); PLANES];
            let mut background = vec![Plane::new(wh.0, wh.1); PLANES];
            f.write_planes(Planes::Background, &background);
            for pushes in 0..updates as u64 {
                let cur = pushes as usize % 2;
                let filtered = planes(wh.0, wh.1, 60, &mut rng);
                let blocking = mask(wh.0, wh.1, 30, &mut rng);
                f.write_planes(Planes::Filtered(cur), &filtered);
                f.write_mask(f.arena().blocking, &blocking);
                f.write_counts(&[0; counts::WORDS as usize]);
                let ctx = FrameCtx {
                    cur,
                    update: true,
                    pushes,
                    ..Default::default()
                };
                f.run(tmcsu_update::TmcsuUpdate::new, &ctx)
                    .map_err(gpu_err)?;
                for c in 0..PLANES {
                    cpu::tmcsu_update::tmcsu_update(
                        &filtered[c],
                        Some(&blocking),
                        &mut buffers[c],
                        &mut background[c],
                        preservation,
                        false,
                    );
                }
                let words = f.counts().map_err(gpu_err)?;
                for (c, b) in background.iter().enumerate() {
                    prop_assert_eq!(
                        words[counts::BZERO as usize + c] as u64,
                        b.count_eq(0),
                        "update {} plane {}",
                        pushes,
                        c
                    );
                }
                prop_assert_eq!(
                    &f.planes(Planes::Background).map_err(gpu_err)?,
                    &background,
                    "update {}",
                    pushes
                );
            }
            Ok(())
        },
    );
}

/// The motion-aware update and the reset (`[background]`): random net motion (sometimes
/// lost), accumulated displacement near the threshold and dropped streaks near `reset_after`
/// in the counts slots; the update's unblock and reset decisions, B and its counts, then the
/// kept slots after the end of an update frame and of a frame without one (the background
/// state's step, which the next frame's frame_error takes); with `shortest_half` (and w_b = 0)
/// the unblocked updates' shortest half, up to its 16 samples.
#[test]
fn tmcsu_update_motion_aware_and_reset_match() {
    let strategy = (
        size(),
        any::<u32>(),
        (1u32..=16, 0u32..=3, 2usize..=6),
        (any::<bool>(), 0u32..=3, any::<bool>()),
    );
    check_stage(
        "tmcsu_update",
        &Config::default(),
        16,
        strategy,
        |h,
         (
            wh,
            seed,
            (slots, preservation, updates),
            (motion_aware, reset_after, shortest_half),
        )| {
            let mut config = Config::default();
            // The shortest half takes the samples alone, from the motion-aware update.
            let preservation = if shortest_half { 0 } else { preservation };
            (config.tmcsu.buffer_size, config.tmcsu.preservation) = (slots, preservation);
            let bg = &mut config.background;
            (bg.motion_aware, bg.reset_after, bg.fallback_pitch) = (motion_aware, reset_after, 8);
            bg.shortest_half = shortest_half;
            let bg = config.background;
            let f = frame(h, wh, &config);
            let amplitude = if seed % 2 == 0 { 4 } else { 60 };
            let mut rng = Rng(seed | 1);
            let mut buffers = vec![cpu::tmcsu_update::SampleBuffer::new(slots as usize); PLANES];
            let mut background = vec![Plane::new(wh.0, wh.1); PLANES];
            f.write_planes(Planes::Background, &background);
            let mut small = |n: u32| (rng.next() % (2 * n + 1)) as i32 - n as i32;
            let mut motions = Vec::new();
            for _ in 0..2 * updates {
                let lost = small(1) == 1;
                motions.push(nettear::contract::NetMotion {
                    dx: small(5),
                    dy: small(5),
                    confidence: if lost { 0 } else { 500 },
                    lost,
                    ..Default::default()
                });
            }
            let mut rng = Rng(seed | 1);
            for pushes in 0..updates as u64 {
                let cur = pushes as usize % 2;
                // Small noise on some seeds: samples close together, so that the shortest
                // half's windows tie (the first is taken).
                let filtered = planes(wh.0, wh.1, amplitude, &mut rng);
                let blocking = mask(wh.0, wh.1, 30, &mut rng);
                f.write_planes(Planes::Filtered(cur), &filtered);
                f.write_mask(f.arena().blocking, &blocking);
                let mut state = cpu::tmcsu_update::BackgroundState {
                    accumulated: ((rng.next() % 9) as i32 - 4, (rng.next() % 9) as i32 - 4),
                    streak: std::array::from_fn(|_| rng.next() % 5),
                };
                let motion = motions[2 * pushes as usize];
                let dropped: [bool; PLANES] = std::array::from_fn(|_| rng.next().is_multiple_of(2));
                let mut words = [0u32; counts::WORDS as usize];
                let put_motion = |words: &mut [u32], m: &nettear::contract::NetMotion| {
                    words[counts::MOTION_DX as usize] = m.dx as u32;
                    words[counts::MOTION_DY as usize] = m.dy as u32;
                    words[counts::MOTION_CONFIDENCE as usize] =
                        m.confidence as u32 | (m.lost as u32) << 16;
                };
                put_motion(&mut words, &motion);
                let (ax, ay) = state.accumulated;
                words[counts::BG_MOTION as usize] = (ax as u32 & 0xffff) | (ay as u32) << 16;
                for c in 0..PLANES {
                    words[counts::BG_PLANE as usize + c] =
                        state.streak[c] | (buffers[c].len() as u32) << 16;
                    words[counts::DROPPED as usize + c] = dropped[c] as u32;
                }
                f.write_counts(&words);
                let ctx = FrameCtx {
                    cur,
                    update: true,
                    pushes,
                    ..Default::default()
                };
                f.run(tmcsu_update::TmcsuUpdate::new, &ctx)
                    .map_err(gpu_err)?;
                let unblocked = bg.motion_aware
                    && state.moving(
                        &motion,
                        cpu::tmcsu_update::unblock_hundredths(
                            bg.unblock_motion_percent,
                            bg.pitch16(),
                        ),
                    );
                let reset = state.resets(
                    &bg,
                    std::array::from_fn(|c| buffers[c].len()),
                    slots as usize,
                );
                for c in 0..PLANES {
                    if reset[c] {
                        background[c].data.fill(0);
                        buffers[c].clear();
                    }
                    cpu::tmcsu_update::tmcsu_update(
                        &filtered[c],
                        (!unblocked).then_some(&blocking),
                        &mut buffers[c],
                        &mut background[c],
                        preservation,
                        bg.shortest_half,
                    );
                }
                let got = f.counts().map_err(gpu_err)?;
                prop_assert_eq!(got[counts::BG_UNBLOCKED as usize] == 1, unblocked);
                let reset_bits = (0..PLANES).map(|c| (reset[c] as u32) << c).sum::<u32>();
                prop_assert_eq!(got[counts::BG_RESET as usize], reset_bits);
                for (c, b) in background.iter().enumerate() {
                    prop_assert_eq!(got[counts::BZERO as usize + c] as u64, b.count_eq(0));
                }
                prop_assert_eq!(
                    &f.planes(Planes::Background).map_err(gpu_err)?,
                    &background,
                    "update {}",
                    pushes
                );
                if !bg.enabled() {
                    continue;
                }
                // The end of this update frame, then of a frame without an update.
                let kept = |state: &cpu::tmcsu_update::BackgroundState, c: usize| {
                    state.streak[c] | (buffers[c].len() as u32) << 16
                };
                f.end_frame(&ctx).map_err(gpu_err)?;
                state.end_frame(true, &motion, &dropped, &reset);
                let mut got = f.counts().map_err(gpu_err)?;
                prop_assert_eq!(got[counts::BG_MOTION as usize], 0);
                for c in 0..PLANES {
                    prop_assert_eq!(got[counts::BG_PLANE as usize + c], kept(&state, c));
                }
                // frame_error zeroed the frame's motion and dropped flags after the step.
                let carried =
                    counts::CARRIED as usize..(counts::CARRIED + counts::CARRIED_WORDS) as usize;
                prop_assert!(got[carried].iter().all(|&w| w == 0));
                let still = motions[2 * pushes as usize + 1];
                put_motion(&mut got, &still);
                for c in 0..PLANES {
                    got[counts::DROPPED as usize + c] = dropped[c] as u32;
                }
                f.write_counts(&got);
                let ctx = FrameCtx {
                    update: false,
                    ..ctx
                };
                f.end_frame(&ctx).map_err(gpu_err)?;
                state.end_frame(false, &still, &dropped, &[false; PLANES]);
                let got = f.counts().map_err(gpu_err)?;
                let (ax, ay) = state.accumulated;
                prop_assert_eq!(
                    got[counts::BG_MOTION as usize],
                    (ax as u32 & 0xffff) | (ay as u32) << 16
                );
                for c in 0..PLANES {
                    prop_assert_eq!(got[counts::BG_PLANE as usize + c], kept(&state, c));
                }
            }
            Ok(())
        },
    );
}

#[test]
fn median_smooth_matches_the_window_median() {
    for window in [1, 3, 31, 33, 65] {
        let mut config = Config::default();
        config.tmcsu.smoothing_window = window;
        let strategy = ((1usize..=100, 1usize..=70), any::<u32>(), 0u32..=255);
        check_stage(
            &format!("median_smooth (window {window})"),
            &config,
            6,
            strategy,
            |h, (wh, seed, amp)| {
                let f = frame(h, wh, &config);
                let background = planes(wh.0, wh.1, amp, &mut Rng(seed | 1));
                f.write_planes(Planes::Background, &background);
                let ctx = FrameCtx {
                    update: true,
                    ..Default::default()
                };
                f.run(median_smooth::MedianSmooth::new, &ctx)
                    .map_err(gpu_err)?;
                let want: Vec<Plane> = background
                    .iter()
                    .map(|b| cpu::median_smooth::median_smooth(b, window))
                    .collect();
                prop_assert_eq!(f.planes(Planes::Smoothed).map_err(gpu_err)?, want);
                Ok(())
            },
        );
    }
}

#[test]
fn foreground_matches_union_and_overshoot_exclusion() {
    // With `assess.overshoot_inside`, an area of `area` % of the frame (0: empty, judged
    // as the frame) holding some of each T_c.
    let inside = prop_oneof![Just(None), (0u32..=100).prop_map(Some)];
    let strategy = (
        size(),
        any::<u32>(),
        [0u32..=100, 0u32..=100, 0u32..=100],
        0u32..=100,
        inside,
        (any::<bool>(), prop_oneof![Just(0u32), 0u32..=100]),
    );
    check_stage(
        "foreground",
        &Config::default(),
        24,
        strategy,
        |h, (wh, seed, percent, limit, area, (follow, min_defined))| {
            let mut config = Config::default();
            config.tmcsu.overshoot_limit_percent = limit;
            config.tmcsu.min_defined_percent = min_defined;
            config.single_difference.follow_net = follow;
            config.assess.enabled = area.is_some();
            config.assess.overshoot_inside = area.is_some();
            let f = frame(h, wh, &config);
            let mut rng = Rng(seed | 1);
            let lspd = mask(wh.0, wh.1, percent[0], &mut rng);
            let sd = mask(wh.0, wh.1, percent[1], &mut rng);
            let temporal: Vec<BitMask> = (0..PLANES)
                .map(|_| mask(wh.0, wh.1, percent[2], &mut rng))
                .collect();
            // SD'_k, which the pass computes from both frames and the net motion, taken in
            // place of SD_k once every plane is in use.
            let at = f.arena();
            let motion = NetMotion {
                dx: (rng.next() % 41) as i32 - 20,
                dy: (rng.next() % 21) as i32 - 10,
                confidence: 700,
                lost: rng.next().is_multiple_of(5),
                ..Default::default()
            };
            let net_sd = follow.then(|| {
                let current = planes(wh.0, wh.1, 60, &mut rng);
                let previous = planes(wh.0, wh.1, 60, &mut rng);
                f.write_planes(Planes::Filtered(0), &current);
                f.write_planes(Planes::Filtered(1), &previous);
                cpu::net_difference::net_difference(
                    &current,
                    &previous,
                    &sd,
                    &motion,
                    &config.single_difference.thresholds,
                )
            });
            f.write_mask(at.lspd, &lspd);
            f.write_mask(at.sd, &sd);
            for (c, t) in temporal.iter().enumerate() {
                f.write_mask(at.temporal + c as u32 * f.res.geometry.mask_words(), t);
            }
            // T_c's counts come from the passes that made T_c, the motion from net_motion.
            let mut words = [0; counts::WORDS as usize];
            for (c, t) in temporal.iter().enumerate() {
                words[counts::TEMPORAL as usize + c] = t.count() as u32;
            }
            words[counts::MOTION_DX as usize] = motion.dx as u32;
            words[counts::MOTION_DY as usize] = motion.dy as u32;
            words[counts::MOTION_CONFIDENCE as usize] = 700 | (motion.lost as u32) << 16;
            // And B_c's zeros, from tmcsu_update: anywhere from none to all.
            let pixels = (wh.0 * wh.1) as u64;
            let background_zero: [u64; PLANES] =
                std::array::from_fn(|_| rng.next() as u64 % (pixels + 1));
            for (c, &z) in background_zero.iter().enumerate() {
                words[counts::BZERO as usize + c] = z as u32;
            }
            // And the area's, from the assessable pass.
            let inside = area.map(|percent| {
                let a = mask(wh.0, wh.1, percent, &mut rng);
                cpu::assessable::inside_counts(&temporal, &a)
            });
            if let Some(a) = &inside {
                for c in 0..PLANES {
                    words[counts::TEMPORAL_INSIDE as usize + c] = a.temporal[c] as u32;
                }
                words[counts::ASSESSED as usize] = a.pixels as u32;
            }
            f.write_counts(&words);
            f.run(foreground::Foreground::new, &FrameCtx::default())
                .map_err(gpu_err)?;
            let (fg, fgt, dropped) = cpu::foreground::foreground(
                &lspd,
                &sd,
                net_sd.as_ref(),
                &temporal,
                cpu::foreground::Overshoot::new(&config.tmcsu),
                inside.as_ref(),
                &background_zero,
            );
            let words = f.counts().map_err(gpu_err)?;
            let got_dropped: Vec<bool> = (0..PLANES)
                .map(|c| words[counts::DROPPED as usize + c] == 1)
                .collect();
            prop_assert_eq!(got_dropped, dropped.to_vec());
            prop_assert_eq!(words[counts::FG as usize] as u64, fg.count());
            prop_assert_eq!(words[counts::FGT as usize] as u64, fgt.count());
            prop_assert_eq!(f.mask(at.fg).map_err(gpu_err)?, fg);
            prop_assert_eq!(f.mask(at.fgt).map_err(gpu_err)?, fgt);
            if let Some(m) = net_sd {
                prop_assert_eq!(f.mask(at.net_difference).map_err(gpu_err)?, m);
            }
            Ok(())
        },
    );
}

/// A net-like LSPD mask seen through a window at (ox, oy): threads every `pitch` px both
/// ways, with `noise` ‰ of pixels flipped (fish, algae, flicker).
/// Writes LSPD_k `lspd` as the LSPD stage leaves it and as the net motion's pool pass makes
/// it: the mask itself, and the sharpness masks it is made from under `lspd_as_written`'s
/// config (plane 0 the mask, the others empty, a median of size 1).
fn write_lspd(f: &HarnessFrame, lspd: &BitMask) {
    let at = f.arena();
    f.write_mask(at.lspd, lspd);
    let empty = BitMask::new(lspd.width, lspd.height);
    for c in 0..PLANES {
        let plane = if c == 0 { lspd } else { &empty };
        f.write_mask(at.sharp + c as u32 * f.res.geometry.mask_words(), plane);
    }
}

/// A config under which the sharpness masks `write_lspd` writes make LSPD_k as written.
fn lspd_as_written() -> Config {
    let mut config = Config::default();
    config.lspd.median_size = 1;
    config
}

fn net_mask(
    w: usize,
    h: usize,
    pitch: usize,
    (ox, oy): (i64, i64),
    noise: u32,
    rng: &mut Rng,
) -> BitMask {
    BitMask::from_fn(w, h, |x, y| {
        let (nx, ny) = (x as i64 - ox, y as i64 - oy);
        let thread = nx.rem_euclid(pitch as i64) < 2 || ny.rem_euclid(pitch as i64) < 2;
        thread != (rng.next() % 1000 < noise)
    })
}

/// The net motion's three passes over a run of frames (with the mesh pitch on or off: `pool`
/// or `pool_pitch`), with its history and prior kept on
/// the device between them, against `cpu::net_motion` with the prior kept as the CPU engine
/// keeps it (the last motion not lost).
#[test]
fn net_motion_matches_pool_coarse_refine_over_frames() {
    let strategy = (
        prop_oneof![1 => Just((1usize, 1usize)), 7 => (1usize..=160, 1usize..=96)],
        any::<u32>(),
        (1u32..=40, 1u32..=16, 0u32..=60, 0u32..=50, 0u32..=1000),
        (4usize..=24, 0u32..=300, any::<bool>(), any::<bool>()),
    );
    check_stage(
        "net_motion",
        &Config::default(),
        24,
        strategy,
        |h,
         (
            wh,
            seed,
            (radius, pool_min, tie, texture, min_conf),
            (pitch, noise, blank, with_pitch),
        )| {
            let mut config = lspd_as_written();
            // With the mesh pitch on, the pool pass writes its copies too (`pool_pitch`).
            config.pitch.enabled = with_pitch;
            config.motion.search_radius = radius;
            config.motion.pool_min = pool_min;
            config.motion.tie_permille = tie;
            config.motion.min_texture_permille = texture;
            config.motion.min_confidence = min_conf;
            let f = frame(h, wh, &config);
            let step = f.build(net_motion::NetMotionStep::new);
            let p = MotionParams::new(&config.motion, wh.0, wh.1);
            let mut rng = Rng(seed | 1);
            let (mut ox, mut oy) = (0i64, 0i64);
            let mut run = MotionRun::default();
            for k in 0..4usize {
                let step_px = 1 + radius as i64 * wh.0 as i64 / 640;
                ox += (rng.next() % (2 * step_px as u32 + 1)) as i64 - step_px;
                oy += (rng.next() % (2 * step_px as u32 + 1)) as i64 - step_px;
                // One frame in some runs shows nothing at all: the motion is lost there.
                let lspd = if blank && k == 2 {
                    BitMask::new(wh.0, wh.1)
                } else {
                    net_mask(wh.0, wh.1, pitch, (ox, oy), noise, &mut rng)
                };
                run.frame(&f, &step, &p, min_conf, lspd)?;
            }
            Ok(())
        },
    );
}

/// The net motion's similarity (`motion.similarity`: roll and zoom from the two side
/// windows) on the device: nets rotated and scaled about a point near the centre by up to
/// 1° and 2 % a frame (the net motion's targets), shifted up to 30 px, with 2 % noise, at widths from the narrowest with
/// side windows to past the central window's cap; equal to `cpu::net_motion` every frame,
/// and at 640 wide and more the roll within 0.2° and the zoom within 0.5 % of the truth
/// (outside the corner the CPU test documents).
#[test]
fn net_motion_similarity_of_rolling_and_zooming_nets() {
    let strategy = (
        prop_oneof![
            Just((289usize, 96usize)),
            Just((640, 360)),
            Just((777, 301))
        ],
        any::<u32>(),
        (-10i32..=10, -20i32..=20, -30i32..=30, 0u32..=20),
        (0u32..=3, any::<bool>()),
    );
    check_stage(
        "net_motion",
        &Config::default(),
        12,
        strategy,
        |h, (wh, seed, (roll, zoom, shift, noise), (which, diamond))| {
            let config = lspd_as_written();
            let f = frame(h, wh, &config);
            let step = f.build(net_motion::NetMotionStep::new);
            let p = MotionParams::new(&config.motion, wh.0, wh.1);
            prop_assert!(p.sides.is_some());
            let mut rng = Rng(seed | 1);
            // Frame k sees the net turned by k·roll tenths of a degree and scaled by
            // (1 + zoom/1000)^k about (cx, cy), moved by k·shift px along x or y.
            let (cx, cy) = (wh.0 as f64 / 2.0 + 7.0, wh.1 as f64 / 2.0 - 3.0);
            let net = |k: i32, rng: &mut Rng| {
                let a = (roll * k) as f64 / 10.0 * std::f64::consts::PI / 180.0;
                let sc = (1.0 + zoom as f64 / 1000.0).powi(k);
                let (tx, ty) = if which % 2 == 0 {
                    ((shift * k) as f64, 0.0)
                } else {
                    (0.0, (shift * k) as f64)
                };
                BitMask::from_fn(wh.0, wh.1, |x, y| {
                    let (u, v) = (x as f64 - cx - tx, y as f64 - cy - ty);
                    let (nx, ny) = (
                        (u * a.cos() + v * a.sin()) / sc,
                        (-u * a.sin() + v * a.cos()) / sc,
                    );
                    let (nx, ny) = if diamond {
                        (nx + ny, nx - ny)
                    } else {
                        (nx, ny)
                    };
                    let thread = nx.rem_euclid(19.0) < 2.5 || ny.rem_euclid(19.0) < 2.5;
                    thread != (rng.next() % 1000 < noise)
                })
            };
            let mut run = MotionRun::default();
            for k in 0..3i32 {
                let want = run.frame(
                    &f,
                    &step,
                    &p,
                    config.motion.min_confidence,
                    net(k, &mut rng),
                )?;
                // Within the CPU test's bounds (`similarity_measures_roll_and_zoom`: not the
                // corner of diamonds rolling and zooming fast at once).
                if k > 0 && wh.0 >= 640 && (!diamond || zoom.abs() <= 10 || roll.abs() <= 4) {
                    let roll_rad = roll as f64 / 10.0 * std::f64::consts::PI / 180.0;
                    let got_roll = want.rotation as f64 / 65536.0;
                    let got_zoom = want.scale as f64 / 65536.0;
                    prop_assert!(!want.lost, "{:?}", want);
                    prop_assert!(
                        (got_roll - roll_rad).abs() <= 0.2f64.to_radians(),
                        "roll {} vs {:?}",
                        roll,
                        want
                    );
                    prop_assert!(
                        (got_zoom - zoom as f64 / 1000.0).abs() <= 0.005,
                        "zoom {} vs {:?}",
                        zoom,
                        want
                    );
                }
            }
            Ok(())
        },
    );
}

/// The net motion's passes on one frame after another, with their history and prior kept
/// on the device, against `cpu::net_motion` with the prior kept as the CPU engine keeps it
/// (the last motion not lost).
#[derive(Default)]
struct MotionRun {
    prev: Option<(BitMask, BitMask)>,
    prior: (i32, i32),
    k: usize,
}

impl MotionRun {
    /// The next frame with LSPD_k `lspd`: GPU = CPU, the motion.
    fn frame(
        &mut self,
        f: &HarnessFrame,
        step: &net_motion::NetMotionStep,
        p: &MotionParams,
        min_confidence: u32,
        lspd: BitMask,
    ) -> Result<NetMotion, TestCaseError> {
        write_lspd(f, &lspd);
        f.write_counts(&[0; counts::WORDS as usize]);
        let ctx = FrameCtx {
            cur: self.k % 2,
            has_previous: self.k > 0,
            ..Default::default()
        };
        f.run_step(step, &ctx).map_err(gpu_err)?;
        let got = net_motion::decode(&f.counts().map_err(gpu_err)?, true);
        let (want, pooled) = cpu::net_motion::net_motion(
            self.prev.as_ref().map(|(l, q)| (l, q)),
            &lspd,
            p,
            self.prior,
            min_confidence,
        );
        prop_assert_eq!(got, want, "frame {}", self.k);
        if !want.lost {
            self.prior = (want.dx, want.dy);
        }
        self.prev = Some((lspd, pooled));
        self.k += 1;
        Ok(want)
    }
}

/// A net-like mask: a square or diamond grid of lines `thick` px wide every `pitch` px, with
/// `noise` % of its pixels flipped (so both periodic and random masks are seen).
fn grid_mask(
    w: usize,
    h: usize,
    pitch: u32,
    thick: u32,
    diamond: bool,
    noise: u32,
    rng: &mut Rng,
) -> BitMask {
    BitMask::from_fn(w, h, |x, y| {
        let (a, b) = if diamond {
            (x + y, x + 4 * h - y)
        } else {
            (x, y)
        };
        let on = (a as u32 % pitch) < thick || (b as u32 % pitch) < thick;
        on ^ (rng.next() % 100 < noise)
    })
}

/// Runs the net motion's step, with the mesh pitch's pick in its `refine_pick`, over
/// `frames` (LSPD_k's grid pitch, 0 for no net; noise %; the net motion held) with
/// `stray_frames`, checking GPU = CPU every frame; the CPU history after each frame and
/// whether it restarted there. Without a confidence floor the motion holds exactly on the
/// frames run with a previous one.
fn pitch_over_frames(
    frames: &[(u32, u32, bool)],
    stray_frames: u32,
) -> Option<Vec<(MeshPitch, cpu::mesh_pitch::PitchHistory, bool)>> {
    let ctx = common::gpu()?;
    let mut config = lspd_as_written();
    config.pitch.enabled = true;
    config.pitch.stray_frames = stray_frames;
    config.motion.min_confidence = 0;
    // LSPD_k's pitch alone (the thread mask has its own test).
    config.pitch.thread_sign = 0;
    let h = Harness::new(&ctx.device, &ctx.queue, &config).expect("stages compile");
    let wh = (320, 200);
    let f = frame(&h, wh, &config);
    let step = f.build(net_motion::NetMotionStep::new);
    let p = cpu::mesh_pitch::PitchParams::new(&config.pitch, wh.0, wh.1);
    let mut history = cpu::mesh_pitch::PitchHistory::default();
    let mut rng = Rng(99);
    let mut out = Vec::new();
    for (k, &(mesh, noise, held)) in frames.iter().enumerate() {
        let lspd = match mesh {
            0 => BitMask::new(wh.0, wh.1),
            _ => grid_mask(wh.0, wh.1, mesh, 2, false, noise, &mut rng),
        };
        write_lspd(&f, &lspd);
        f.write_counts(&[0; counts::WORDS as usize]);
        let frame = FrameCtx {
            cur: k % 2,
            has_previous: held,
            ..Default::default()
        };
        f.run_step(&step, &frame).unwrap();
        let words = f.counts().unwrap();
        let motion = net_motion::decode(&words, true);
        assert_eq!(motion.lost, !held, "frame {k}: {motion:?}");
        let got = mesh_pitch::decode(&words, true).unwrap();
        let before = (history.frames.len(), history.held_off);
        let want = cpu::mesh_pitch::mesh_pitch(&lspd, None, &p, &mut history, held);
        assert_eq!(got, want, "frame {k}");
        // The window emptied and refilled with this frame.
        let restarted =
            history.held_off == 0 && history.frames.len() == 1 && (before.0 > 1 || before.1 > 0);
        out.push((got, history.clone(), restarted));
    }
    Some(out)
}

/// The smoothing's strays on the device (`cpu::mesh_pitch::smooth`): a run of frames whose
/// net jumps from a pitch of 18 px to 40 px and back or is gone, the net motion held on some
/// frames and lost on others, strays and weak frames restarting the smoothing after 4 in a
/// row: GPU = CPU every frame, and the frames were judged (some held off, weak ones among
/// them, two restarts).
#[test]
fn mesh_pitch_strays_over_frames() {
    // (pitch, noise %, net motion held)
    let frames = [
        (18, 1, false),
        (18, 1, true),
        (18, 1, true),
        (18, 1, true),
        (18, 1, true),
        (40, 1, true),
        (40, 1, true),
        (18, 1, true),
        (40, 1, false),
        (18, 1, true),
        (40, 1, true),
        (40, 1, true),
        (40, 1, true),
        (40, 1, true),
        (40, 1, true),
        (18, 1, true),
        // No net: weak frames, held off while the motion holds, until 4 in a row start
        // over with no pitch.
        (0, 1, true),
        (0, 1, true),
        (0, 1, true),
        (0, 1, true),
        (40, 1, true),
        (0, 1, false),
        (18, 1, true),
    ];
    let Some(run) = pitch_over_frames(&frames, 4) else {
        return;
    };
    let held_off = run.iter().filter(|(_, h, _)| h.held_off > 0).count();
    let restarts = run.iter().filter(|(_, _, r)| *r).count();
    let weak_held = (frames.iter().zip(&run))
        .filter(|((mesh, _, held), (got, _, _))| *mesh == 0 && *held && got.pitch16 > 0)
        .count();
    assert!(
        held_off >= 3 && restarts >= 2 && weak_held >= 1,
        "{held_off} held off, {restarts} restarts, {weak_held} weak frames held off"
    );
}

/// A wrong first lock (a noisy 40 px net, less confident) is replaced by the next frames'
/// clean 18 px net after as many strays more confident than it as the window holds frames
/// of it (2 of a 2-frame lock, more of a longer one, at most CHALLENGER_FRAMES), long before
/// `stray_frames`; a less confident run of strays is not a challenger.
#[test]
fn mesh_pitch_challenger_replaces_a_first_lock() {
    let n = cpu::mesh_pitch::CHALLENGER_FRAMES as usize;
    for young in [2, n] {
        let mut frames = vec![(40, 4, false)];
        frames.extend(std::iter::repeat_n((40, 4, true), young - 1));
        frames.extend(std::iter::repeat_n((18, 1, true), n + 2));
        let Some(run) = pitch_over_frames(&frames, 30) else {
            return;
        };
        let restarted: Vec<usize> = (run.iter().enumerate())
            .filter(|(_, (_, _, r))| *r)
            .map(|(k, _)| k)
            .collect();
        // The lock's frames in the window (a noisy frame may be held off as a stray).
        let need = run[young - 1].1.frames.len().clamp(2, n);
        assert!(young == 2 || need > 2, "{run:?}");
        assert_eq!(restarted, [young + need - 1], "{young}: {run:?}");
        let last = run.last().unwrap().0.pitch16 as f64 / 16.0;
        assert!((last - 18.0).abs() < 1.0, "{young}: {last}");
    }
    // The other way round the strays are less confident: held off, no restart.
    let mut frames = vec![(18, 1, false), (18, 1, true)];
    frames.extend(std::iter::repeat_n((40, 4, true), n + 2));
    let Some(run) = pitch_over_frames(&frames, 30) else {
        return;
    };
    assert!(run.iter().all(|(_, _, r)| !r), "{run:?}");
    assert_eq!(run.last().unwrap().1.held_off, n as u32 + 2);
}

/// The smoothing weighs each frame's pitch by its confidence (`cpu::mesh_pitch::smooth`):
/// three noisy frames of a 20 px net alternate with two clean ones of 18 px, every frame
/// smoothed in (no net motion); the plain lower median of the window would be 20 px, the
/// weighted one is the clean net's. GPU = CPU every frame.
#[test]
fn mesh_pitch_smoothing_weighs_confidence() {
    let (noisy, clean) = ((20, 12, false), (18, 1, false));
    let frames = [noisy, clean, noisy, clean, noisy];
    let Some(run) = pitch_over_frames(&frames, 30) else {
        return;
    };
    let (last, history, _) = run.last().unwrap();
    let mut pitches: Vec<u32> = history.frames.iter().map(|&(p, _)| p).collect();
    pitches.sort_unstable();
    assert!(pitches[2] as f64 / 16.0 > 19.0, "{history:?}");
    assert!((last.pitch16 as f64 / 16.0 - 18.0).abs() < 1.0, "{run:?}");
}

/// A mesh pitch case: size, seed, LSPD_k's grid (pitch, thickness, diamond, noise %), the
/// stage's max_lag and min_confidence, and whether the net motion runs.
type GridCase = ((usize, usize), u32, u32, u32, bool, u32, u32, u32, bool);

/// GPU = CPU on random grids, with the thread mask (its two signs written as `pixel_masks`
/// leaves them, either the sparser) or without; then on grids that have a pitch to find,
/// one of them where only the thread mask shows it.
#[test]
fn mesh_pitch_matches_correlate_pick_smooth() {
    let strategy = (
        (
            prop_oneof![1 => Just((1usize, 1usize)), 7 => (1usize..=140, 1usize..=90)],
            any::<u32>(),
            4u32..=40,
            1u32..=4,
            any::<bool>(),
            prop_oneof![Just(0u32), 1u32..=30, Just(100)],
            prop_oneof![Just(4u32), 5u32..=60],
            0u32..=300,
            any::<bool>(),
        ),
        prop_oneof![
            Just(None),
            (prop_oneof![Just(100u32), Just(1000)], 4u32..=40).prop_map(Some)
        ],
    );
    let mut config = lspd_as_written();
    config.pitch.enabled = true;
    // GPU = CPU on one case; the CPU's result. `threads`: (thread_sign_below, the pitch of
    // the S ≤ −t grid); the lspd argument: LSPD_k's grid, or noise of that percent.
    let case = |h: &Harness,
                (
        (wh, seed, pitch, thick, diamond, noise, max_lag, min_confidence, motion),
        threads,
    ): (GridCase, Option<(u32, u32)>),
                lspd_noise: Option<u32>|
     -> Result<MeshPitch, TestCaseError> {
        let mut config = config;
        (config.pitch.max_lag, config.pitch.min_confidence) = (max_lag, min_confidence);
        config.motion.enabled = motion;
        config.pitch.thread_sign = threads.map_or(0, |_| 2);
        config.pitch.thread_sign_below = threads.map_or(100, |(below, _)| below);
        let f = frame(h, wh, &config);
        let mut rng = Rng(seed | 1);
        let lspd = match lspd_noise {
            Some(percent) => mask(wh.0, wh.1, percent, &mut rng),
            None => grid_mask(wh.0, wh.1, pitch, thick, diamond, noise, &mut rng),
        };
        write_lspd(&f, &lspd);
        let mut words = [0; counts::WORDS as usize];
        // S ≤ −t a thin grid at its own pitch, S ≥ t another one: either may be sparser.
        let signs = threads.map(|(_, tp)| {
            let dark = grid_mask(wh.0, wh.1, tp, 1, diamond, noise, &mut rng);
            let bright = grid_mask(wh.0, wh.1, tp + 5, 1 + tp % 3, !diamond, noise, &mut rng);
            let at = f.arena().threads;
            f.write_mask(at, &dark);
            f.write_mask(at + f.res.geometry.mask_words(), &bright);
            words[counts::THREADS_DARK as usize] = dark.count() as u32;
            words[counts::THREADS_BRIGHT as usize] = bright.count() as u32;
            [dark, bright]
        });
        f.write_counts(&words);
        // With the net motion on, its step runs the stage (the pool pass writes the copies,
        // `refine_pick` picks; the motion is lost, without a previous frame).
        if motion {
            f.run(net_motion::NetMotionStep::new, &FrameCtx::default())
                .map_err(gpu_err)?;
        }
        f.run(mesh_pitch::MeshPitchStep::new, &FrameCtx::default())
            .map_err(gpu_err)?;
        let p = cpu::mesh_pitch::PitchParams::new(&config.pitch, wh.0, wh.1);
        let thread_mask = signs
            .as_ref()
            .map(|[dark, bright]| cpu::mesh_pitch::threads(dark, bright));
        let want =
            cpu::mesh_pitch::mesh_pitch(&lspd, thread_mask, &p, &mut Default::default(), false);
        let got = mesh_pitch::decode(&f.counts().map_err(gpu_err)?, true).unwrap();
        prop_assert_eq!(got, want);
        Ok(want)
    };
    check_stage("mesh_pitch", &config, 32, strategy, |h, v| {
        case(h, v, None).map(|_| ())
    });
    // Random cases mostly have no pitch to find (tiny frames, short lag ranges, a high
    // confidence floor), so grids that have one are run too: the parity above must also
    // hold where the pick and the smoothing decide something.
    let Some(ctx) = common::gpu() else { return };
    let h = Harness::new(&ctx.device, &ctx.queue, &config).expect("stages compile");
    let differs = |e| panic!("stage mesh_pitch differs from its CPU mirror: {e}");
    for (wh, pitch, thick, diamond, noise, motion) in [
        ((140, 90), 12, 2, false, 0, true),
        ((140, 90), 16, 3, true, 10, false),
        ((97, 64), 9, 1, false, 30, true),
        ((131, 89), 20, 2, true, 0, false),
    ] {
        let v = ((wh, 7, pitch, thick, diamond, noise, 60, 0, motion), None);
        let found = case(&h, v, None).unwrap_or_else(differs);
        assert!(
            found.frame_pitch16 > 0,
            "no pitch on a {pitch} px grid at {wh:?}"
        );
    }
    // LSPD_k a speckle (as on a net under 10 px). The thread mask (the sparser side) a 9 px
    // grid: its pitch decides. The thread mask a diamond grid of lines 7.1 px apart, the
    // other sign (S ≥ t) a square 15 px grid, more than 25 % longer: the other's pitch
    // decides (cpu::mesh_pitch::DENSER_LONGER_PERCENT). Each with the net motion's pool pass
    // and with the stage's own.
    for (diamond, thread_pitch, want, what) in [
        (false, 9, 9, "the thread mask's 9 px grid"),
        (true, 10, 15, "the other sign's 15 px grid"),
    ] {
        for motion in [true, false] {
            let v = ((200, 120), 7, 9, 1, diamond, 0, 60, 0, motion);
            let got = case(&h, (v, Some((100, thread_pitch))), Some(20)).unwrap_or_else(differs);
            assert!(
                got.frame_pitch16.abs_diff(16 * want) <= 16 * want / 10,
                "{what} read as {}/16 px (motion {motion})",
                got.frame_pitch16
            );
        }
    }
    // A thread mask under the confidence floor, the other sign over it: the other may not
    // replace it (a weak sparser side is no evidence of a fraction; found by a scan of grid
    // pitches and floors with that condition left out of the shader).
    let v = ((200, 120), 7, 9, 1, true, 0, 60, 10, false);
    case(&h, (v, Some((100, 11))), Some(20)).unwrap_or_else(differs);
}

/// The appearance check's gate_k is judged inside the evidence pass and never written to a
/// mask, so the test runs the stage's `tiles` pass and then the evidence pass with damage_k
/// all set and the motion lost (net_motion off): E_k is then gate_k, pixel for pixel.
#[test]
fn appearance_matches_the_tile_rule() {
    // Sizes past a few tiles too, so that the reach and the frame's edges both matter.
    let sizes = prop_oneof![3 => size(), 1 => (90usize..=200, 40usize..=120)];
    let strategy = (
        sizes,
        any::<u32>(),
        [0u32..=100, 0u32..=100],
        prop_oneof![Just(0u32), 1u32..=40, Just(255u32)],
        1u32..=4,
        prop_oneof![Just(1u32), 1u32..=600],
        0usize..2,
    );
    let mut on = Config::default();
    on.appearance.enabled = true;
    on.motion.enabled = false;
    assert!(on.confirm.enabled, "the evidence pass judges the gate");
    check_stage(
        "appearance",
        &on,
        24,
        strategy,
        |h, (wh, seed, percent, tolerance, reach, min_reference, cur)| {
            let mut config = on;
            let a = &mut config.appearance;
            (a.tolerance, a.reach, a.min_reference) = (tolerance, reach, min_reference);
            let f = frame(h, wh, &config);
            let mut rng = Rng(seed | 1);
            let planes = planes(wh.0, wh.1, 60, &mut rng);
            let fg = mask(wh.0, wh.1, percent[0], &mut rng);
            let damage = mask(wh.0, wh.1, percent[1], &mut rng);
            let at = f.arena();
            f.write_planes(Planes::Filtered(cur), &planes);
            f.write_mask(at.fg, &fg);
            f.write_mask(at.damage, &damage);
            let ctx = FrameCtx {
                cur,
                ..FrameCtx::default()
            };
            f.run(appearance::Appearance::new, &ctx).map_err(gpu_err)?;
            // The sums are taken; every pixel now counts where the gate lets it.
            f.write_mask(at.damage, &BitMask::new(wh.0, wh.1).not());
            f.run(evidence::Evidence::new, &ctx).map_err(gpu_err)?;
            let gate = cpu::appearance::appearance(&config.appearance, &planes, &fg, &damage);
            let (w, hh) = wh;
            let want = Plane::from_vec(
                w,
                hh,
                (0..w * hh).map(|i| gate.get(i % w, i / w) as u8).collect(),
            );
            prop_assert_eq!(f.evidence(cur).map_err(gpu_err)?, want);
            Ok(())
        },
    );
}

/// The appearance rule's boundary, which random planes hardly ever hit: a net of threads
/// every 16 px, water between them and a 32×32 hole whose blue is exactly 24 above the
/// water's (flat colours, so every tile mean is exact). The tolerance is inclusive: the
/// hole passes at 24 and is rejected at 23, on the device as in the CPU reference.
#[test]
fn appearance_tolerance_is_inclusive_on_the_device() {
    let Some(ctx) = common::gpu() else { return };
    let (w, hh) = (96, 64);
    let (water, inside) = ([30u8, 100, 120], [30u8, 100, 144]);
    let hole = |x: usize, y: usize| (16..48).contains(&x) && (16..48).contains(&y);
    let thread = |x: usize, y: usize| !hole(x, y) && (x % 16 < 2 || y % 16 < 2);
    let planes: Vec<Plane> = (0..PLANES)
        .map(|c| {
            let data = (0..w * hh)
                .map(|i| match (i % w, i / w) {
                    (x, y) if hole(x, y) => inside[c.min(2)],
                    (x, y) if thread(x, y) => 200,
                    _ => water[c.min(2)],
                })
                .collect();
            Plane::from_vec(w, hh, data)
        })
        .collect();
    let (fg, damage) = (
        BitMask::from_fn(w, hh, thread),
        BitMask::from_fn(w, hh, hole),
    );
    for (tolerance, passes) in [(24, true), (23, false)] {
        let mut config = Config::default();
        config.appearance.enabled = true;
        config.appearance.tolerance = tolerance;
        config.motion.enabled = false;
        let h = Harness::new(&ctx.device, &ctx.queue, &config).expect("stages compile");
        let f = frame(&h, (w, hh), &config);
        let at = f.arena();
        f.write_planes(Planes::Filtered(0), &planes);
        f.write_mask(at.fg, &fg);
        f.write_mask(at.damage, &damage);
        let frame_ctx = FrameCtx::default();
        f.run(appearance::Appearance::new, &frame_ctx).unwrap();
        f.write_mask(at.damage, &BitMask::new(w, hh).not());
        f.run(evidence::Evidence::new, &frame_ctx).unwrap();
        let gate = cpu::appearance::appearance(&config.appearance, &planes, &fg, &damage);
        assert_eq!(gate.get(20, 20), passes, "CPU at tolerance {tolerance}");
        let want = Plane::from_vec(
            w,
            hh,
            (0..w * hh).map(|i| gate.get(i % w, i / w) as u8).collect(),
        );
        assert_eq!(f.evidence(0).unwrap(), want, "tolerance {tolerance}");
    }
}
