//! End to end: the TMCSU background on a dense net panned from the first frame (issue
//! "Beyond the thesis, 2"), through the CPU reference engine. Under `--preset adaptive`
//! (the motion-aware update with w_b = 0) the background must be defined for ≥ 90 % of the
//! pixels by accepted frame 60, every plane's T_c must be used (not dropped by the overshoot
//! exclusion) in ≥ 90 % of the frames after that, and the smooth fish bodies must be
//! foreground; under the thesis the same clip's background stays undefined (the blocking
//! filter covers the moving net), which shows the scene is the hard one.
//!
//! Seed 2 is the clip on which the preset's T_S had been dropped in every frame: the median
//! of the moving samples puts B̃_S between the threads' saturation and the water's, and the
//! thesis's upper threshold 35 marked the water (README, "Background on a moving ROV").

use nettear::contract::{Backend, BackendFrame, Want};
use nettear::cpu::CpuBackend;
use nettear::synth::{scene, shows, SynthClip, SynthParams};
use nettear::Config;

/// Accepted frames from which the background must be up.
const UP_BY: u64 = 60;

struct Figures {
    /// The least-defined plane's share of B ≠ 0 at accepted frame [`UP_BY`], %.
    defined: f64,
    /// Accepted frames from [`UP_BY`] on, and those of them in which no T_c was dropped.
    after: u64,
    all_planes: u64,
    /// Visible fish body pixels from [`UP_BY`] on, and those of them in FG_k.
    fish: u64,
    fish_in_fg: u64,
}

fn run(params: SynthParams, config: &Config) -> Figures {
    let clip = SynthClip::new(params.clone());
    let plain = SynthClip::new(SynthParams {
        fish: false,
        ..params
    });
    let mut engine = CpuBackend::new(config);
    let pixels = (clip.params().width * clip.params().height) as f64;
    let mut f = Figures {
        defined: 0.0,
        after: 0,
        all_planes: 0,
        fish: 0,
        fish_in_fg: 0,
    };
    let want = Want {
        foreground: true,
        stages: false,
    };
    for i in 0..clip.len() {
        let (frame, _) = clip.frame(i);
        let BackendFrame::Accepted(a) = engine.process(&frame, want).expect("frame") else {
            continue;
        };
        if a.k == UP_BY {
            f.defined = a
                .counts
                .background_zero
                .iter()
                .map(|&z| 100.0 * (1.0 - z as f64 / pixels))
                .fold(f64::MAX, f64::min);
        }
        if a.k >= UP_BY {
            f.after += 1;
            f.all_planes += a.counts.dropped.iter().all(|&d| !d) as u64;
            // The visible fish bodies: where the fish change the frame by 16 or more.
            let body = shows(&frame, &plain.frame(i).0, 16);
            let fg = a.foreground.as_ref().expect("wanted");
            f.fish += body.count();
            let mut in_fg = body;
            in_fg.and_assign(fg);
            f.fish_in_fg += in_fg.count();
        }
    }
    f
}

fn dense_pan(seed: u64) -> SynthParams {
    SynthParams {
        seed,
        frames: 80,
        ..scene("dense-pan").expect("scene")
    }
}

#[test]
fn a_dense_net_panned_from_frame_0_gets_its_background_under_the_adaptive_preset() {
    let adaptive = Config::preset("adaptive").unwrap();
    for seed in [1, 2] {
        let f = run(dense_pan(seed), &adaptive);
        assert!(
            f.defined >= 90.0,
            "seed {seed}: B defined for {:.1} % at frame {UP_BY}",
            f.defined
        );
        assert!(f.after >= 15 && f.fish > 0, "seed {seed}: the clip changed");
        let used = 100.0 * f.all_planes as f64 / f.after as f64;
        assert!(
            used >= 90.0,
            "seed {seed}: every plane's T_c used in {used:.1} % of the frames from {UP_BY} on"
        );
        let fish = 100.0 * f.fish_in_fg as f64 / f.fish as f64;
        assert!(
            fish >= 90.0,
            "seed {seed}: {fish:.1} % of the fish bodies in FG"
        );
    }
    // The thesis's blocked update on the same clip: the background does not come up.
    let f = run(
        SynthParams {
            frames: UP_BY as usize + 1,
            ..dense_pan(1)
        },
        &Config::preset("thesis").unwrap(),
    );
    assert!(
        f.defined < 50.0,
        "the thesis's B defined for {:.1} %: the scene no longer tests the motion-aware update",
        f.defined
    );
}
