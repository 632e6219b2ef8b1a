//! Every GPU stage alone equals its CPU function bit for bit, in property tests: random sizes
//! (1×1 always among them, widths not divisible by 4 or 32), random contents, random
//! parameters. Each runs one stage's passes through `gpu::harness` on inputs written straight
//! into the device buffers, so a failure names the stage. A new stage's test is one more
//! `check_stage` call.

mod common;

use common::Rng;
use nettear::config::Config;
use nettear::cpu;
use nettear::frame::{BitMask, Plane, RgbFrame, PLANES};
use nettear::gpu::counts;
use nettear::gpu::harness::{Harness, HarnessFrame, Planes};
use nettear::gpu::plan::FrameCtx;
use nettear::gpu::stages::{
    appearance, foreground, frame_error, gauss, lspd, median_smooth, morphology, pixel_masks,
    tmcsu_update,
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

#[test]
fn pixel_masks_match_sharpness_single_difference_and_subtraction() {
    let config = Config::default();
    let strategy = (
        size(),
        any::<u32>(),
        0u32..=255,
        any::<bool>(),
        any::<bool>(),
        0usize..2,
    );
    check_stage(
        "pixel_masks",
        &config,
        24,
        strategy,
        |h, (wh, seed, amp, has_previous, update, cur)| {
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
            let accepted = f.counts().map_err(gpu_err)?[counts::ACCEPT as usize] == 1;
            let duplicate = cpu::frame_error::is_duplicate(motion as u64, wh.0, wh.1, percent);
            ok(
                accepted == (!has_previous || !duplicate),
                format!("accepted {accepted}, motion {motion}"),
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

#[test]
fn lspd_matches_median_or() {
    let strategy = (
        size(),
        any::<u32>(),
        0u32..=100,
        prop_oneof![Just(1u32), Just(3), Just(5), Just(7)],
    );
    check_stage(
        "lspd",
        &Config::default(),
        24,
        strategy,
        |h, (wh, seed, percent, median)| {
            let mut config = Config::default();
            config.lspd.median_size = median;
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
            f.run(lspd::Lspd::new, &FrameCtx::default())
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
            (config.damage.radius, config.damage.median_size) = (radius, median);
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
            let want = cpu::damage::damage(&fg, &config.damage);
            prop_assert_eq!(
                f.counts().map_err(gpu_err)?[counts::DAMAGE as usize] as u64,
                want.count()
            );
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
                        &blocking,
                        &mut buffers[c],
                        &mut background[c],
                        preservation,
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
    let strategy = (
        size(),
        any::<u32>(),
        [0u32..=100, 0u32..=100, 0u32..=100],
        0u32..=100,
    );
    check_stage(
        "foreground",
        &Config::default(),
        24,
        strategy,
        |h, (wh, seed, percent, limit)| {
            let mut config = Config::default();
            config.tmcsu.overshoot_limit_percent = limit;
            let f = frame(h, wh, &config);
            let mut rng = Rng(seed | 1);
            let lspd = mask(wh.0, wh.1, percent[0], &mut rng);
            let sd = mask(wh.0, wh.1, percent[1], &mut rng);
            let temporal: Vec<BitMask> = (0..PLANES)
                .map(|_| mask(wh.0, wh.1, percent[2], &mut rng))
                .collect();
            let at = f.arena();
            f.write_mask(at.lspd, &lspd);
            f.write_mask(at.sd, &sd);
            for (c, t) in temporal.iter().enumerate() {
                f.write_mask(at.temporal + c as u32 * f.res.geometry.mask_words(), t);
            }
            // T_c's counts come from the passes that made T_c.
            let mut words = [0; counts::WORDS as usize];
            for (c, t) in temporal.iter().enumerate() {
                words[counts::TEMPORAL as usize + c] = t.count() as u32;
            }
            f.write_counts(&words);
            f.run(foreground::Foreground::new, &FrameCtx::default())
                .map_err(gpu_err)?;
            let (fg, fgt, dropped) = cpu::foreground::foreground(&lspd, &sd, &temporal, limit);
            let words = f.counts().map_err(gpu_err)?;
            let got_dropped: Vec<bool> = (0..PLANES)
                .map(|c| words[counts::DROPPED as usize + c] == 1)
                .collect();
            prop_assert_eq!(got_dropped, dropped.to_vec());
            prop_assert_eq!(words[counts::FG as usize] as u64, fg.count());
            prop_assert_eq!(words[counts::FGT as usize] as u64, fgt.count());
            prop_assert_eq!(f.mask(at.fg).map_err(gpu_err)?, fg);
            prop_assert_eq!(f.mask(at.fgt).map_err(gpu_err)?, fgt);
            Ok(())
        },
    );
}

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
            let want = cpu::appearance::appearance(&config.appearance, &planes, &fg, &damage);
            prop_assert_eq!(f.mask(at.appearance).map_err(gpu_err)?, want);
            Ok(())
        },
    );
}
