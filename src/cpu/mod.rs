//! The CPU reference implementation: one module per METHOD.md step, integer-only, as plain as
//! the definitions. Each module has the same stem as its shader in `shaders/` and takes its
//! inputs in the shader's binding order. [`CpuBackend`] runs them in METHOD.md's order and
//! keeps the state between frames; it is the oracle the GPU engine is checked against.

pub mod appearance;
pub mod assessable;
pub mod blocking_filter;
pub mod colour;
pub mod damage;
pub mod ddt;
pub mod evidence;
pub mod foreground;
pub mod frame_error;
pub mod gauss;
pub mod lspd;
pub mod median_smooth;
pub mod mesh_pitch;
pub mod morphology;
pub mod net_difference;
pub mod net_motion;
pub mod pixel_masks;
pub mod single_difference;
pub mod subtract_ddt;
pub mod tmcsu_update;

use crate::config::Config;
use crate::contract::{
    Accepted, Backend, BackendFrame, BackendInfo, Counts, NetMotion, StageImages, Want,
};
use crate::error::{Error, Result};
use crate::frame::{BitMask, Plane, RgbFrame, PLANES};
use frame_error::is_duplicate;
use tmcsu_update::{BackgroundState, SampleBuffer};

/// Model state carried between accepted frames.
struct State {
    /// k of the next accepted frame.
    k: u64,
    /// I_{k−1}: the last accepted frame's filtered planes.
    previous: Vec<Plane>,
    /// B_c per plane (0 = undefined).
    background: Vec<Plane>,
    /// B̃_c per plane.
    smoothed: Vec<Plane>,
    buffers: Vec<SampleBuffer>,
    /// FG^T_{k−1}.
    temporal_fg: BitMask,
    /// LSPD_{k−1} and its pooled mask, for the net motion (when on).
    motion_masks: Option<(BitMask, BitMask)>,
    /// The last motion that was not lost ((0, 0) until one is): the next frame's prior.
    motion_prior: (i32, i32),
    /// The mesh pitch's last measurements, oldest first (when on).
    pitch_history: mesh_pitch::PitchHistory,
    /// E_(k−1), the damage evidence (when confirmation is on; all 0 before the first frame).
    evidence: Option<Plane>,
    /// The motion-aware update's and the reset's state (used when `background` is on).
    background_state: BackgroundState,
}

/// The CPU reference engine.
pub struct CpuBackend {
    config: Config,
    state: Option<State>,
    clock: StageClock,
    /// Results of submitted frames not yet received: the CPU engine computes a frame when
    /// it is submitted.
    done: std::collections::VecDeque<BackendFrame>,
}

/// Wall-clock time of each stage of the last frame, when profiling (for `nettear bench`).
#[derive(Debug, Default)]
struct StageClock {
    on: bool,
    last: Option<std::time::Instant>,
    times: Vec<(&'static str, f64)>,
}

impl StageClock {
    fn start(&mut self) {
        self.times.clear();
        self.last = self.on.then(std::time::Instant::now);
    }

    /// Ends the stage running since the last lap.
    fn lap(&mut self, stage: &'static str) {
        if let Some(last) = self.last {
            let now = std::time::Instant::now();
            self.times.push((stage, (now - last).as_secs_f64() * 1e3));
            self.last = Some(now);
        }
    }
}

impl CpuBackend {
    pub fn new(config: &Config) -> Self {
        Self {
            config: *config,
            state: None,
            clock: StageClock::default(),
            done: std::collections::VecDeque::new(),
        }
    }

    /// Times every stage from now on (see [`CpuBackend::stage_ms`]).
    pub fn set_profiling(&mut self, on: bool) {
        self.clock.on = on;
    }

    /// Milliseconds per stage of the last frame, when profiling.
    pub fn stage_ms(&self) -> &[(&'static str, f64)] {
        &self.clock.times
    }
}

/// Steps 1–2: the five filtered planes I_k of a frame.
pub fn filtered_planes(frame: &RgbFrame, config: &Config) -> Vec<Plane> {
    colour::colour(frame)
        .iter()
        .map(|p| gauss::gauss(p, &config.gauss))
        .collect()
}

impl Backend for CpuBackend {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "cpu".into(),
            adapter: None,
        }
    }

    fn submit(&mut self, frame: &RgbFrame, want: Want) -> Result<()> {
        let out = self.run(frame, want)?;
        self.done.push_back(out);
        Ok(())
    }

    fn receive(&mut self) -> Result<BackendFrame> {
        self.done.pop_front().ok_or(Error::NothingInFlight)
    }

    fn in_flight(&self) -> usize {
        self.done.len()
    }
}

impl CpuBackend {
    /// Runs steps 1–8 and 11 on the next input frame, in order.
    fn run(&mut self, frame: &RgbFrame, want: Want) -> Result<BackendFrame> {
        let cfg = &self.config;
        let (w, h) = (frame.width, frame.height);
        let clock = &mut self.clock;
        clock.start();
        let planes = colour::colour(frame);
        clock.lap("colour");
        let filtered: Vec<Plane> = planes.iter().map(|p| gauss::gauss(p, &cfg.gauss)).collect();
        clock.lap("gauss");
        let t = &cfg.tmcsu;
        let k = self.state.as_ref().map_or(0, |s| s.k);
        let update = k.is_multiple_of(t.sampling as u64);
        // SD_0 = 0: the first frame has no previous one and is always accepted.
        let masks = pixel_masks::pixel_masks(
            &filtered,
            self.state.as_ref().map(|s| &s.previous[..]),
            self.state
                .as_ref()
                .filter(|_| !update)
                .map(|s| &s.smoothed[..]),
            cfg,
        );
        clock.lap("pixel_masks");
        let sd = masks.single_difference;
        if self.state.is_some() {
            let motion = sd.count();
            if is_duplicate(motion, w, h, cfg.frame_error.duplicate_motion_percent) {
                return Ok(BackendFrame::Skipped { motion });
            }
        }
        let s = self.state.get_or_insert_with(|| State {
            k: 0,
            previous: Vec::new(),
            background: vec![Plane::new(w, h); PLANES],
            smoothed: vec![Plane::new(w, h); PLANES],
            buffers: vec![SampleBuffer::new(t.buffer_size as usize); PLANES],
            temporal_fg: BitMask::new(w, h),
            motion_masks: None,
            motion_prior: (0, 0),
            pitch_history: mesh_pitch::PitchHistory::default(),
            evidence: cfg.confirm.enabled.then(|| Plane::new(w, h)),
            background_state: BackgroundState::default(),
        });
        let lspd = lspd::median_or(&masks.sharp, cfg.lspd.median_size);
        clock.lap("lspd");
        let net_motion = if cfg.motion.enabled {
            let p = net_motion::MotionParams::new(&cfg.motion, w, h);
            let prev = s.motion_masks.as_ref().map(|(l, p)| (l, p));
            let (motion, pooled) =
                net_motion::net_motion(prev, &lspd, &p, s.motion_prior, cfg.motion.min_confidence);
            if !motion.lost {
                s.motion_prior = (motion.dx, motion.dy);
            }
            s.motion_masks = Some((lspd.clone(), pooled));
            clock.lap("net_motion");
            motion
        } else {
            NetMotion::LOST
        };
        // SD'_k, the difference in net coordinates, for FG_k (`single_difference.follow_net`).
        let net_sd = cfg.single_difference.follow_net.then(|| {
            let d = net_difference::net_difference(
                &filtered,
                &s.previous,
                &sd,
                &net_motion,
                &cfg.single_difference.thresholds,
            );
            clock.lap("net_difference");
            d
        });
        let mesh_pitch = cfg.pitch.enabled.then(|| {
            let p = mesh_pitch::PitchParams::new(&cfg.pitch, w, h);
            // Strays are judged only while the net motion holds (the same net in view).
            let held = !net_motion.lost;
            let threads = masks
                .threads
                .as_ref()
                .map(|[d, b]| mesh_pitch::threads(d, b));
            let pitch = mesh_pitch::mesh_pitch(&lspd, threads, &p, &mut s.pitch_history, held);
            clock.lap("mesh_pitch");
            pitch
        });
        // The assessable area, its window sized by the smoothed pitch once there is one.
        let assessable = cfg.assess.enabled.then(|| {
            let p = assessable::AssessParams::new(&cfg.assess);
            let pitch16 = mesh_pitch.as_ref().map(|m| m.pitch16).filter(|&p| p > 0);
            let mask = assessable::assessable(&p, &lspd, pitch16);
            clock.lap("assessable");
            mask
        });
        let blocking = (update || want.stages)
            .then(|| blocking_filter::blocking_filter(&s.temporal_fg, &sd, &lspd, t));
        clock.lap("blocking filter");
        let bg = &cfg.background;
        let mut unblocked = false;
        let mut reset = [false; PLANES];
        if update {
            unblocked = bg.motion_aware
                && s.background_state.moving(
                    &net_motion,
                    tmcsu_update::unblock_hundredths(
                        bg.unblock_motion_percent,
                        bg.threshold_pitch16(mesh_pitch.as_ref().map_or(0, |m| m.pitch16)),
                    ),
                );
            reset = s.background_state.resets(
                bg,
                std::array::from_fn(|c| s.buffers[c].len()),
                t.buffer_size as usize,
            );
            let blocking = blocking.as_ref().expect("computed on update frames");
            let mut changed = [false; PLANES];
            for c in 0..PLANES {
                let before = s.background[c].clone();
                if reset[c] {
                    s.background[c].data.fill(0);
                    s.buffers[c].clear();
                }
                tmcsu_update::tmcsu_update(
                    &filtered[c],
                    (!unblocked).then_some(blocking),
                    &mut s.buffers[c],
                    &mut s.background[c],
                    t.preservation,
                    bg.shortest_half,
                );
                changed[c] = s.background[c] != before;
            }
            clock.lap("tmcsu_update");
            // B̃ is recomputed only when B changed.
            for c in (0..PLANES).filter(|&c| changed[c]) {
                s.smoothed[c] = median_smooth::median_smooth(&s.background[c], t.smoothing_window);
            }
            clock.lap("median_smooth");
        }
        // T_c with the background as it stands after this frame's update.
        let temporal = masks.temporal.unwrap_or_else(|| {
            let temporal = subtract_ddt::subtract_ddt_planes(&filtered, &s.smoothed, &t.thresholds);
            clock.lap("subtract_ddt");
            temporal
        });
        // Overshoot judged inside the assessable area (`assess.overshoot_inside`).
        let inside = assessable
            .as_ref()
            .filter(|_| cfg.assess.overshoot_inside)
            .map(|a| assessable::inside_counts(&temporal, a));
        let background_zero = std::array::from_fn(|c| s.background[c].count_eq(0));
        let (fg, temporal_fg, dropped) = foreground::foreground(
            &lspd,
            &sd,
            net_sd.as_ref(),
            &temporal,
            foreground::Overshoot::new(t),
            inside.as_ref(),
            &background_zero,
        );
        clock.lap("foreground");
        if bg.enabled() {
            s.background_state
                .end_frame(update, &net_motion, &dropped, &reset);
        }
        // R of this frame: fixed, or from the smoothed mesh pitch (as the device decides it).
        let m = mesh_pitch.unwrap_or_default();
        let scale = cfg.damage.scale(
            m.pitch16,
            m.confidence.into(),
            cfg.pitch.min_confidence,
            w as u32,
            h as u32,
        );
        let damage = damage::damage(&fg, &cfg.damage, scale.radius);
        clock.lap("damage");
        // E_k in place of E_(k−1), carried with this frame's net motion.
        if let Some(previous) = &mut s.evidence {
            let p = evidence::EvidenceParams::new(cfg.confirm.window, w, h);
            // The evidence counts damage_k where the appearance check lets it (and inside
            // the assessable area).
            let gated;
            let counted = if cfg.appearance.enabled {
                gated = {
                    let mut gate = appearance::appearance(&cfg.appearance, &filtered, &fg, &damage);
                    gate.and_assign(&damage);
                    gate
                };
                clock.lap("appearance");
                &gated
            } else {
                &damage
            };
            *previous = evidence::evidence(&p, counted, assessable.as_ref(), &net_motion, previous);
            clock.lap("evidence");
        }
        let counts = Counts {
            lspd: lspd.count(),
            single_difference: sd.count(),
            foreground: fg.count(),
            damage: damage.count(),
            background_zero,
            temporal: std::array::from_fn(|c| temporal[c].count()),
            dropped,
            temporal_foreground: temporal_fg.count(),
            background_unblocked: unblocked,
            background_reset: reset,
            radius: scale.radius as u64,
            radius_auto: scale.auto,
        };
        let stages = want.stages.then(|| StageImages {
            filtered: filtered.clone(),
            lspd,
            single_difference: sd,
            blocking: blocking.expect("computed when stages are wanted"),
            background: s.background.clone(),
            smoothed: s.smoothed.clone(),
            temporal,
            temporal_foreground: temporal_fg.clone(),
        });
        s.previous = filtered;
        s.temporal_fg = temporal_fg;
        s.k += 1;
        Ok(BackendFrame::Accepted(Box::new(Accepted {
            k,
            update,
            counts,
            net_motion,
            mesh_pitch,
            foreground: want.foreground.then_some(fg),
            evidence: s.evidence.clone(),
            assessable,
            damage,
            stages,
        })))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame whose pixels all change with `i` (so no frame is a duplicate of another).
    fn frame(w: usize, h: usize, i: usize) -> RgbFrame {
        let data = (0..3 * w * h)
            .map(|j| ((j * 37 + i * 101) % 256) as u8 ^ ((j / 3 % w) * 9) as u8)
            .collect();
        RgbFrame::new(w, h, data)
    }

    fn accepted(f: BackendFrame) -> Accepted {
        match f {
            BackendFrame::Accepted(a) => *a,
            BackendFrame::Skipped { .. } => panic!("expected an accepted frame"),
        }
    }

    const STAGES: Want = Want {
        foreground: true,
        stages: true,
    };

    #[test]
    fn background_changes_only_when_k_mod_m_is_zero() {
        // Flat grey frames brightening by 5 a frame: nothing sharp, no motion above the SD
        // thresholds, so nothing is blocked. With m = 3, w_b = 0 the background is, by hand:
        // k=0 median{50} = 50; k=3 lower median{50, 65} = 50; k=6 median{50, 65, 80} = 65;
        // k=9 lower median{50, 65, 80, 95} = 65; unchanged between updates.
        let cfg = Config::default()
            .with_overrides(&[
                "tmcsu.sampling=3",
                "tmcsu.preservation=0",
                "frame_error.duplicate_motion_percent=0",
            ])
            .unwrap();
        let mut b = CpuBackend::new(&cfg);
        let expect = [50, 50, 50, 50, 50, 50, 65, 65, 65, 65];
        for (i, &want) in expect.iter().enumerate() {
            let f = RgbFrame::new(6, 4, vec![50 + 5 * i as u8; 72]);
            let a = accepted(b.process(&f, STAGES).unwrap());
            assert_eq!((a.k, a.update), (i as u64, i % 3 == 0), "frame {i}");
            let s = a.stages.unwrap();
            assert_eq!(s.blocking.count(), 0);
            assert!(s.background[0].data.iter().all(|&v| v == want), "frame {i}");
        }
    }

    #[test]
    fn duplicates_are_skipped_without_any_state_change() {
        let cfg = Config::default();
        let (w, h) = (40, 30);
        let frames: Vec<RgbFrame> = (0..8).map(|i| frame(w, h, i)).collect();
        // Reference run: every frame once. Test run: frames 2 and 5 repeated.
        let mut reference = CpuBackend::new(&cfg);
        let expect: Vec<Accepted> = frames
            .iter()
            .map(|f| accepted(reference.process(f, STAGES).unwrap()))
            .collect();
        let mut b = CpuBackend::new(&cfg);
        let mut got = Vec::new();
        for (i, f) in frames.iter().enumerate() {
            got.push(accepted(b.process(f, STAGES).unwrap()));
            if i == 2 || i == 5 {
                match b.process(f, STAGES).unwrap() {
                    BackendFrame::Skipped { motion } => assert_eq!(motion, 0),
                    BackendFrame::Accepted(_) => panic!("duplicate of frame {i} accepted"),
                }
            }
        }
        assert_eq!(got, expect, "skipping changed the model state");
    }

    #[test]
    fn first_frame_is_always_accepted_and_zero_percent_never_skips() {
        let cfg = Config::default()
            .with_overrides(&["frame_error.duplicate_motion_percent=0"])
            .unwrap();
        let mut b = CpuBackend::new(&cfg);
        let f = frame(10, 10, 0);
        for _ in 0..3 {
            let a = accepted(b.process(&f, Want::default()).unwrap());
            assert_eq!(a.counts.single_difference, 0);
        }
        assert!(is_duplicate(0, 10, 10, 1) && !is_duplicate(1, 10, 10, 1));
        assert!(!is_duplicate(0, 10, 10, 0));
    }
}
