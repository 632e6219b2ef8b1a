//! Named scenes: parameter sets for the cases the method is known to fail on or that the
//! steps beyond the thesis must handle (issue "Beyond the thesis, 1"). Each scene is
//! [`SynthParams::default`] with a few knobs set; any knob can still be changed after.

use super::{FishLook, FishMotion, NetStyle, SynthParams};
use crate::error::{Error, Result};

/// The scenes, by name, with what each shows.
pub const SCENES: &[(&str, &str)] = &[
    (
        "default",
        "dense net, slow pan, two tears, a few plain fish crossing the frame",
    ),
    (
        "hover-pan",
        "sparse net, the camera hovers almost still, then pans (the demo's scene)",
    ),
    (
        "smooth-fish",
        "six smooth fish (no texture), against, across or with the net, 0.5-3x the pan speed",
    ),
    (
        "textured-fish",
        "six textured fish (dark back, light belly, glints), against, across or with the net",
    ),
    (
        "fish-against",
        "six fish swimming against the net's motion, 0.5-3x the pan speed",
    ),
    (
        "fish-across",
        "six fish swimming across the net's motion, 0.5-3x the pan speed",
    ),
    (
        "fish-with",
        "six fish swimming with the net's motion, overtaking it at 0.5-3x the pan speed",
    ),
    (
        "fish-over-tear",
        "one tear and a fish that swims across it while the camera is aimed at it",
    ),
    (
        "fast-pan",
        "the camera pans at 40 px per frame (at 640 px wide, scaled with the width)",
    ),
    (
        "flicker",
        "global illumination flicker of up to +-25 % per frame",
    ),
    (
        "tears-pass",
        "a faster pan (8 px per frame) over 160 frames: tears enter and leave the view",
    ),
    (
        "many-fish",
        "no tears, fifteen fish of both looks moving every way relative to the net",
    ),
];

/// The parameters of scene `name` (one of [`SCENES`]).
pub fn scene(name: &str) -> Result<SynthParams> {
    let fish = |look, motion| SynthParams {
        fish_count: Some(6),
        fish_look: look,
        fish_motion: motion,
        ..SynthParams::default()
    };
    Ok(match name {
        "default" => SynthParams::default(),
        "hover-pan" => SynthParams {
            net: NetStyle::Sparse,
            hover: true,
            ..SynthParams::default()
        },
        "smooth-fish" => fish(FishLook::Smooth, FishMotion::Mixed),
        "textured-fish" => fish(FishLook::Textured, FishMotion::Mixed),
        "fish-against" => fish(FishLook::Mixed, FishMotion::Against),
        "fish-across" => fish(FishLook::Mixed, FishMotion::Across),
        "fish-with" => fish(FishLook::Mixed, FishMotion::With),
        "fish-over-tear" => SynthParams {
            tears: 1,
            fish_count: Some(3),
            fish_over_tear: true,
            ..fish(FishLook::Mixed, FishMotion::Mixed)
        },
        "fast-pan" => SynthParams {
            pan_speed: Some(40.0),
            ..SynthParams::default()
        },
        "flicker" => SynthParams {
            flicker: 0.25,
            ..SynthParams::default()
        },
        "tears-pass" => SynthParams {
            frames: 160,
            pan_speed: Some(8.0),
            ..SynthParams::default()
        },
        "many-fish" => SynthParams {
            tears: 0,
            fish_count: Some(15),
            ..fish(FishLook::Mixed, FishMotion::Mixed)
        },
        "dense-pan" => SynthParams {
            net: NetStyle::Dense,
            hover: false,
            ..SynthParams::default()
        },
        "approach" => SynthParams {
            approach: 2.5,
            ..SynthParams::default()
        },
        "recede" => SynthParams {
            approach: 0.4,
            ..SynthParams::default()
        },
        "attached" => SynthParams {
            plates: 3,
            buoys: 2,
            tether: true,
            ..SynthParams::default()
        },
        "attached-intact" => SynthParams {
            tears: 0,
            ..scene("attached")?
        },
        "net-edge" => SynthParams {
            frames: 160,
            pan_speed: Some(6.0),
            net_edge: true,
            ..SynthParams::default()
        },
        "defocus" => SynthParams {
            defocus: 8.0,
            ..SynthParams::default()
        },
        "oblique" => SynthParams {
            oblique: 0.5,
            ..SynthParams::default()
        },
        "rolling" => SynthParams {
            roll_rate: 1.0,
            ..SynthParams::default()
        },
        other => {
            let names: Vec<&str> = SCENES.iter().map(|s| s.0).collect();
            return Err(Error::Input(format!(
                "unknown synthetic scene {other:?}; choose one of {}",
                names.join(", ")
            )));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::super::AttachmentKind;
    use super::super::SynthClip;
    use super::*;
    use crate::frame::BitMask;

    fn clip(name: &str, change: impl FnOnce(&mut SynthParams)) -> SynthClip {
        let mut p = scene(name).unwrap();
        change(&mut p);
        SynthClip::new(p)
    }

    /// Fish `j`'s body (coverage ≥ ½) in output frame `i`, drawn from its pose alone.
    fn fish_mask(c: &SynthClip, j: usize, i: usize) -> BitMask {
        let (w, h) = (c.params().width, c.params().height);
        let view = c.camera.view(i as f64, w, h);
        let pose = c.fish[j].pose(i as f64, &view);
        BitMask::from_fn(w, h, |x, y| pose.sample(x as f64, y as f64).0 >= 0.5)
    }

    /// Centroid of a mask that lies wholly inside the frame (none touching the border).
    fn inner_centroid(m: &BitMask) -> Option<[f64; 2]> {
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        for y in 0..m.height {
            for x in 0..m.width {
                if m.get(x, y) {
                    if x == 0 || y == 0 || x + 1 == m.width || y + 1 == m.height {
                        return None;
                    }
                    (sx, sy, n) = (sx + x as f64, sy + y as f64, n + 1.0);
                }
            }
        }
        (n > 0.0).then(|| [sx / n, sy / n])
    }

    #[test]
    fn every_scene_builds_and_unknown_names_are_refused() {
        for (name, _) in SCENES {
            scene(name).unwrap().validate().unwrap();
        }
        let e = scene("fish-over-tears").unwrap_err().to_string();
        assert!(e.contains("fish-over-tear,"), "{e}");
    }

    #[test]
    fn params_without_the_new_knobs_still_parse() {
        let old = r#"{"frames": 10, "width": 64, "height": 48, "seed": 3, "tears": 1,
            "fish": true, "dup_rate": 0.0, "mesh": null, "net": "sparse", "scale": 1.0,
            "noise": 1.5, "hover": true}"#;
        let p: SynthParams = serde_json::from_str(old).unwrap();
        assert_eq!(
            p,
            SynthParams {
                frames: 10,
                width: 64,
                height: 48,
                seed: 3,
                tears: 1,
                net: NetStyle::Sparse,
                hover: true,
                ..SynthParams::default()
            }
        );
    }

    #[test]
    fn fish_move_at_the_stated_speed_relative_to_the_net() {
        // From the rendered body's centroid, independently of the fish's own velocity: over a
        // few frames its displacement minus the net's displacement at the same place.
        for (name, want) in [
            ("fish-against", Some(FishMotion::Against)),
            ("fish-across", Some(FishMotion::Across)),
            ("fish-with", Some(FishMotion::With)),
            ("smooth-fish", None),
        ] {
            for seed in [1, 4] {
                let c = clip(name, |p| p.seed = seed);
                let (w, h) = (c.params().width, c.params().height);
                let mut checked = 0;
                for (j, info) in c.fish().iter().enumerate() {
                    let factor = info.speed_vs_pan.unwrap();
                    assert!((0.5..=3.0).contains(&factor), "{name}: {factor}");
                    if let Some(m) = want {
                        assert_eq!(info.motion, m, "{name}");
                    }
                    let v = c.camera.velocity();
                    let first = info.visible[0][0];
                    for i in (first..c.len().saturating_sub(4)).step_by(9).take(4) {
                        let (a, b) = (fish_mask(&c, j, i), fish_mask(&c, j, i + 4));
                        let (Some(a), Some(b)) = (inner_centroid(&a), inner_centroid(&b)) else {
                            continue;
                        };
                        let (va, vb) = (
                            c.camera.view(i as f64, w, h),
                            c.camera.view(i as f64 + 4.0, w, h),
                        );
                        let net = vb.to_image(va.to_net(a[0], a[1]));
                        let rel = [(b[0] - net[0]) / 4.0, (b[1] - net[1]) / 4.0];
                        // The net's own image motion of a pure pan: −v turned by the roll.
                        let nm = [
                            -(va.cos * v[0] + va.sin * v[1]),
                            -(-va.sin * v[0] + va.cos * v[1]),
                        ];
                        let (rs, ns) = (rel[0].hypot(rel[1]), nm[0].hypot(nm[1]) * va.ppu);
                        let ratio = rs / ns;
                        assert!(
                            (ratio / factor - 1.0).abs() < 0.05,
                            "{name} seed {seed} fish {j} frame {i}: {ratio:.3} × pan, not {factor:.3}"
                        );
                        let cos = (rel[0] * nm[0] + rel[1] * nm[1]) / (rs * nm[0].hypot(nm[1]));
                        let ok = match info.motion {
                            FishMotion::Against => cos < -0.98,
                            FishMotion::With => cos > 0.98,
                            FishMotion::Across => cos.abs() < 0.1,
                            other => panic!("{other:?}"),
                        };
                        assert!(ok, "{name} fish {j}: {:?} but cos {cos:.2}", info.motion);
                        checked += 1;
                    }
                }
                assert!(checked >= 4, "{name} seed {seed}: {checked} checks");
            }
        }
    }

    #[test]
    fn smooth_fish_are_flat_and_textured_ones_are_not() {
        for (name, look) in [
            ("smooth-fish", FishLook::Smooth),
            ("textured-fish", FishLook::Textured),
        ] {
            let c = clip(name, |_| {});
            let (w, h) = (c.params().width, c.params().height);
            let mut seen = 0;
            for (j, info) in c.fish().iter().enumerate() {
                assert_eq!(info.look, look);
                let i = info.visible[0][0] + 5;
                let view = c.camera.view(i as f64, w, h);
                let poses: Vec<_> = c.fish.iter().map(|f| f.pose(i as f64, &view)).collect();
                let rgb = c.frame(i).0;
                // Green channel of pixels wholly inside this fish and no other.
                let g: Vec<f64> = (0..h)
                    .flat_map(|y| (0..w).map(move |x| (x, y)))
                    .filter(|&(x, y)| {
                        let (xf, yf) = (x as f64, y as f64);
                        poses[j].sample(xf, yf).0 == 1.0
                            && poses
                                .iter()
                                .enumerate()
                                .all(|(k, p)| k == j || p.sample(xf, yf).0 == 0.0)
                    })
                    .map(|(x, y)| rgb.data[3 * (y * w + x) + 1] as f64)
                    .collect();
                if g.len() < 200 {
                    continue;
                }
                let mean = g.iter().sum::<f64>() / g.len() as f64;
                let sd =
                    (g.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / g.len() as f64).sqrt();
                let glints = g.iter().filter(|&&v| v >= 240.0).count();
                match look {
                    // Only the sensor noise (1.5) varies inside a smooth body.
                    FishLook::Smooth => {
                        assert!(sd < 2.5 && glints == 0, "{name} fish {j}: sd {sd:.1}")
                    }
                    _ => assert!(
                        sd > 25.0 && glints > 0,
                        "{name} fish {j}: sd {sd:.1}, {glints} glints"
                    ),
                }
                seen += 1;
            }
            assert!(seen >= 3, "{name}: {seen} fish checked");
        }
    }

    #[test]
    fn fast_pans_reach_40_px_per_frame_scaled_with_the_width() {
        for (w, h, want) in [(640, 360, 40.0), (320, 180, 20.0)] {
            let c = clip("fast-pan", |p| (p.width, p.height, p.frames) = (w, h, 40));
            let mut speeds: Vec<f64> = (1..c.len())
                .map(|i| {
                    let (dx, dy) = c.true_motion(i);
                    dx.hypot(dy)
                })
                .collect();
            speeds.sort_by(f64::total_cmp);
            let median = speeds[speeds.len() / 2];
            assert!((median / want - 1.0).abs() < 0.1, "{w}: median {median:.1}");
        }
        // The default pan is slow.
        let slow = clip("default", |p| p.frames = 10);
        assert!(slow.true_motion(5).0.hypot(slow.true_motion(5).1) < 4.0);
    }

    #[test]
    fn the_mesh_grows_as_the_camera_approaches_and_shrinks_as_it_recedes() {
        for (name, factor) in [("approach", 2.5), ("recede", 0.4), ("default", 1.0)] {
            let c = clip(name, |p| (p.width, p.height) = (160, 120));
            let pitch = c.meta().mesh_pitch_px;
            let (first, last) = (pitch[0].unwrap(), pitch[c.len() - 1].unwrap());
            // The usual slight zoom (≤ 8 %) comes on top.
            assert!(
                (last / first / factor - 1.0).abs() < 0.1,
                "{name}: {first:.1} → {last:.1}"
            );
            // The net's threads in the image follow: count thread crossings along the middle row.
            let crossings = |i: usize| {
                let fg = c.foreground(i);
                (1..fg.width)
                    .filter(|&x| fg.get(x, 60) && !fg.get(x - 1, 60))
                    .count() as f64
            };
            let ratio = crossings(0) / crossings(c.len() - 1).max(1.0);
            assert!(
                (ratio / factor - 1.0).abs() < 0.35,
                "{name}: crossings ratio {ratio:.2}"
            );
        }
    }

    #[test]
    fn a_hover_turns_into_a_pan() {
        let c = clip("hover-pan", |p| p.frames = 60);
        let speed = |i| {
            let (dx, dy): (f64, f64) = c.true_motion(i);
            dx.hypot(dy)
        };
        let settle = c.settle_frames();
        assert!((1..settle / 2).all(|i| speed(i) < 1.0));
        assert!((settle + 1..c.len()).all(|i| speed(i) > 1.2));
    }

    #[test]
    fn flicker_changes_the_light_of_whole_frames() {
        let mean = |c: &SynthClip, i| {
            let d = c.frame(i).0.data;
            d.iter().map(|&v| v as f64).sum::<f64>() / d.len() as f64
        };
        let jumps = |name| {
            let c = clip(name, |p| (p.width, p.height, p.frames) = (160, 120, 25));
            (1..c.len())
                .filter(|&i| (mean(&c, i) / mean(&c, i - 1) - 1.0).abs() > 0.04)
                .count()
        };
        assert!(jumps("flicker") >= 10, "flicker: {}", jumps("flicker"));
        assert_eq!(jumps("default"), 0);
    }

    #[test]
    fn tears_enter_and_leave_the_view() {
        let c = clip("tears-pass", |_| {});
        let tears = c.tears();
        assert_eq!(tears.len(), 2);
        for t in &tears {
            assert_eq!(t.visible.len(), 1, "{:?}", t.visible);
            let [first, last] = t.visible[0];
            assert!(first > 0 && last + 1 < c.len(), "{first}..{last}");
            let [full_first, full_last] = t.in_full_view[0];
            assert!(first < full_first && full_last < last);
            // The ground truth agrees: nothing torn shows before the tear enters or after it
            // leaves, unless the other tear is in view then.
            for i in [first - 1, last + 1] {
                let others = tears
                    .iter()
                    .any(|o| o.visible[0][0] <= i && i <= o.visible[0][1]);
                assert!(others || c.frame(i).1.count() == 0, "frame {i}");
            }
            let middle = (full_first + full_last) / 2;
            assert!(c.frame(middle).1.count() > 1000);
        }
    }

    #[test]
    fn a_fish_crosses_the_tear_and_hides_part_of_it() {
        for seed in [1, 2, 3] {
            let c = clip("fish-over-tear", |p| p.seed = seed);
            let (w, h) = (c.params().width, c.params().height);
            let tear = &c.tears()[0];
            assert_eq!(c.fish()[0].over_tear, Some(0));
            let i = tear.placed_at_frame;
            let view = c.camera.view(i as f64, w, h);
            let mut torn = BitMask::new(w, h);
            c.tears[0].rasterise(&view, &mut torn);
            let (gt, body) = (c.frame(i).1, fish_mask(&c, 0, i));
            let hidden = (0..torn.words.len())
                .map(|k| (torn.words[k] & body.words[k]).count_ones())
                .sum::<u32>();
            assert!(
                hidden > 300,
                "seed {seed}: the fish hides {hidden} px of the tear"
            );
            assert!((0..gt.words.len()).all(|k| gt.words[k] & body.words[k] == 0));
            assert!(gt.count() + hidden as u64 <= torn.count());
        }
    }

    #[test]
    fn a_tear_free_net_with_many_fish_has_empty_ground_truth() {
        let c = clip("many-fish", |p| (p.width, p.height) = (320, 180));
        assert_eq!(c.fish().len(), 15);
        let motions: Vec<_> = c.fish().iter().map(|f| f.motion).collect();
        for m in [FishMotion::Against, FishMotion::Across, FishMotion::With] {
            assert!(motions.contains(&m), "{m:?} missing");
        }
        let mut crowded = 0;
        for i in (0..c.len()).step_by(10) {
            assert_eq!(c.frame(i).1.count(), 0, "frame {i}");
            let shown = (0..15).filter(|&j| fish_mask(&c, j, i).count() > 0).count();
            crowded += (shown >= 2) as usize;
        }
        assert!(crowded >= 6, "{crowded} of 12 frames show two fish or more");
    }

    #[test]
    fn objects_fixed_to_the_net_are_smooth_foreground_but_not_damage() {
        let small = |p: &mut SynthParams| (p.width, p.height) = (320, 240);
        let c = clip("attached", small);
        let bare = clip("attached", |p| {
            small(p);
            (p.plates, p.buoys, p.tether) = (0, 0, false);
        });
        let meta = c.meta();
        assert_eq!(meta.attachments.len(), 6);
        let (w, h) = (320, 240);
        let mut seen = 0;
        for i in (0..c.len()).step_by(6) {
            let (rgb, gt) = c.frame(i);
            // Never over a tear: the ground truth is that of the clip without them.
            assert_eq!(gt, bare.frame(i).1, "frame {i}");
            let fg = c.foreground(i);
            let view = c.camera.view(i as f64, w, h);
            for a in meta
                .attachments
                .iter()
                .filter(|a| a.kind != AttachmentKind::Tether)
            {
                let [x, y] = view.to_image(a.centre).map(|v| v.round() as i64);
                if !(4..w as i64 - 4).contains(&x) || !(4..h as i64 - 4).contains(&y) {
                    continue;
                }
                let (x, y) = (x as usize, y as usize);
                assert!(fg.get(x, y), "frame {i}: {:?} is foreground", a.kind);
                // Smooth: no net texture shows through (noise and shading only).
                let g: Vec<f64> = (y - 2..=y + 2)
                    .flat_map(|yy| (x - 2..=x + 2).map(move |xx| (xx, yy)))
                    .map(|(xx, yy)| rgb.data[3 * (yy * w + xx) + 1] as f64)
                    .collect();
                let mean = g.iter().sum::<f64>() / 25.0;
                let sd = (g.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 25.0).sqrt();
                if c.fish
                    .iter()
                    .all(|f| f.pose(i as f64, &view).sample(x as f64, y as f64).0 == 0.0)
                {
                    assert!(sd < 4.0, "frame {i}: {:?} sd {sd:.1}", a.kind);
                    seen += 1;
                }
            }
        }
        assert!(seen >= 5, "{seen} objects checked");
        let intact = clip("attached-intact", small);
        assert!((0..intact.len())
            .step_by(10)
            .all(|i| intact.frame(i).1.count() == 0));
    }

    #[test]
    fn a_pass_crosses_the_net_edge_into_open_water() {
        let c = clip("net-edge", |p| {
            (p.width, p.height, p.fish) = (320, 180, false)
        });
        let (w, h) = (320, 180);
        let [u, v, nu, nv] = c.meta().net_edge.unwrap();
        let off_net = |view: &super::super::camera::View, x: usize, y: usize| {
            let p = view.to_net(x as f64, y as f64);
            (p[0] - u) * nu + (p[1] - v) * nv >= 0.0
        };
        let mut crossed = false;
        for i in (0..c.len()).step_by(8) {
            let (gt, fg) = (c.frame(i).1, c.foreground(i));
            let view = c.camera.view(i as f64, w, h);
            let (mut off, mut off_fg, mut on, mut on_fg) = (0, 0, 0, 0);
            for y in 0..h {
                for x in 0..w {
                    if off_net(&view, x, y) {
                        assert!(!gt.get(x, y), "frame {i}: torn past the net's edge");
                        let p = view.to_net(x as f64, y as f64);
                        let rope = c.rope.as_ref().map_or(0.0, |r| r.sample(p, view.ppu).0);
                        off += 1;
                        off_fg += (fg.get(x, y) && rope < 0.5) as usize;
                    } else {
                        (on, on_fg) = (on + 1, on_fg + fg.get(x, y) as usize);
                    }
                }
            }
            // Past the edge only the rope is in front of the water.
            if off > 2000 {
                assert!(
                    (off_fg as f64) < 0.04 * off as f64,
                    "frame {i}: {off_fg} of {off}"
                );
            }
            if on > 2000 {
                assert!(
                    (on_fg as f64) > 0.08 * on as f64,
                    "frame {i}: net {on_fg} of {on}"
                );
            }
            if i == 0 {
                assert_eq!(off, 0, "the pass starts on the net");
            }
            crossed |= off > w * h / 2;
        }
        assert!(crossed, "the view ends mostly past the edge");
    }

    #[test]
    fn defocus_grows_from_sharp_to_blurred() {
        let small = |p: &mut SynthParams| (p.width, p.height) = (200, 150);
        let c = clip("defocus", small);
        let sharp = clip("default", small);
        let spread = |rgb: &crate::frame::RgbFrame| {
            let g: Vec<f64> = rgb.data.chunks_exact(3).map(|p| p[1] as f64).collect();
            let mean = g.iter().sum::<f64>() / g.len() as f64;
            (g.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / g.len() as f64).sqrt()
        };
        assert_eq!(c.frame(0), sharp.frame(0), "sharp at the first frame");
        let last = c.len() - 1;
        let (blurred, focused) = (c.frame(last), sharp.frame(last));
        assert_eq!(blurred.1, focused.1, "the ground truth does not change");
        let (a, b) = (spread(&blurred.0), spread(&focused.0));
        assert!(a < 0.75 * b, "contrast {a:.1} vs {b:.1} in focus");
    }

    #[test]
    fn rolling_rocks_at_up_to_the_rate_and_leaves_the_rest_of_the_scene() {
        let small = |p: &mut SynthParams| (p.width, p.height, p.frames) = (160, 90, 60);
        let (rocking, steady) = (clip("rolling", small), clip("default", small));
        let rate = |c: &SynthClip| {
            (1..c.len())
                .map(|i| (c.camera(i).roll - c.camera(i - 1).roll).abs().to_degrees())
                .fold(0.0, f64::max)
        };
        let (r, d) = (rate(&rocking), rate(&steady));
        assert!(
            (0.95..=1.05).contains(&r),
            "rolling peaks at {r:.3} deg/frame"
        );
        assert!(d < 0.1, "the default rolls {d:.3} deg/frame");
        // The same camera path otherwise: only the roll differs.
        for i in [0, 30, 59] {
            let (a, b) = (rocking.camera(i), steady.camera(i));
            assert_eq!((a.centre, a.pixels_per_unit), (b.centre, b.pixels_per_unit));
        }
    }

    #[test]
    fn an_oblique_wall_shrinks_the_pitch_and_fades_on_the_far_side() {
        let c = clip("oblique", |p| (p.width, p.height) = (320, 180));
        let (w, h) = (320, 180);
        for i in [0, 40, 90] {
            let view = c.camera.view(i as f64, w, h);
            // Pixels per net unit along a row, at the centre and at the right edge.
            let scale = |x: f64| {
                let (a, b) = (view.to_net(x, 90.0), view.to_net(x + 1.0, 90.0));
                1.0 / (a[0] - b[0]).hypot(a[1] - b[1])
            };
            let (centre, right, left) = (scale(159.5), scale(319.0), scale(0.0));
            assert!(
                (right / centre - 0.5).abs() < 0.03,
                "frame {i}: {:.3}",
                right / centre
            );
            assert!(
                left / centre > 1.5,
                "frame {i}: near side {:.2}",
                left / centre
            );
            // The tears follow the same perspective: rasterised = point-in-polygon.
            for tear in &c.tears {
                let mut mask = BitMask::new(w, h);
                tear.rasterise(&view, &mut mask);
                let reference =
                    BitMask::from_fn(w, h, |x, y| tear.contains(view.to_net(x as f64, y as f64)));
                let differ = (0..mask.words.len())
                    .map(|k| (mask.words[k] ^ reference.words[k]).count_ones())
                    .sum::<u32>();
                assert!(differ <= 2, "frame {i}: {differ} pixels differ");
            }
        }
        // The far side is darker and blurred: its pixel-to-pixel contrast (the net's edges,
        // without the sensor noise) is lower than the near side's, although it shows more
        // threads per pixel.
        let rgb = clip("oblique", |p| {
            (p.width, p.height, p.noise) = (320, 180, 0.0)
        })
        .frame(60)
        .0;
        let stats = |xs: std::ops::Range<usize>| {
            let g = |x: usize, y: usize| rgb.data[3 * (y * w + x) + 1] as f64;
            let (mut sum, mut edges, mut n) = (0.0, 0.0, 0.0);
            for y in 0..h {
                for x in xs.clone() {
                    (sum, edges, n) = (
                        sum + g(x, y),
                        edges + (g(x + 1, y) - g(x, y)).abs(),
                        n + 1.0,
                    );
                }
            }
            (sum / n, edges / n)
        };
        let ((near_mean, near_edges), (far_mean, far_edges)) = (stats(0..80), stats(239..319));
        assert!(
            far_mean < 0.8 * near_mean,
            "{far_mean:.0} vs {near_mean:.0}"
        );
        assert!(
            far_edges < 0.6 * near_edges,
            "{far_edges:.1} vs {near_edges:.1}"
        );
    }
}
