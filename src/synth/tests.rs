//! Tests of the whole generator: determinism, ground truth, the net's openings against the
//! method's disc, duplicates, parameters and the files written.

use std::fs;

use super::*;
use crate::frame::{BitMask, RgbFrame};

fn small(seed: u64, tears: usize) -> SynthParams {
    SynthParams {
        frames: 60,
        width: 200,
        height: 150,
        seed,
        tears,
        ..SynthParams::default()
    }
}

/// Whether a disc of radius `r` (METHOD.md's pinned disc) fits entirely inside `free`.
fn disc_fits(free: &BitMask, r: usize) -> bool {
    let (w, h) = (free.width, free.height);
    // left[i] / right[i]: free pixels in a row ending / starting at pixel i.
    let (mut left, mut right) = (vec![0usize; w * h], vec![0usize; w * h]);
    for y in 0..h {
        for x in 0..w {
            if free.get(x, y) {
                left[y * w + x] = 1 + if x > 0 { left[y * w + x - 1] } else { 0 };
            }
        }
        for x in (0..w).rev() {
            if free.get(x, y) {
                right[y * w + x] = 1 + if x + 1 < w { right[y * w + x + 1] } else { 0 };
            }
        }
    }
    let half: Vec<usize> = (0..=r)
        .map(|d| ((r * r - d * d) as f64).sqrt() as usize)
        .collect();
    (r..h.saturating_sub(r)).any(|cy| {
        (0..w).any(|cx| {
            (0..=2 * r).all(|k| {
                let i = (cy + k - r) * w + cx;
                let hw = half[k.abs_diff(r)];
                left[i] > hw && right[i] > hw
            })
        })
    })
}

#[test]
fn rasterised_tears_match_the_polygons() {
    let clip = SynthClip::new(SynthParams {
        width: 320,
        height: 240,
        ..small(4, 3)
    });
    for tear in &clip.tears {
        let view = clip.camera.view(tear.info.placed_at_frame as f64, 320, 240);
        let mut mask = BitMask::new(320, 240);
        tear.rasterise(&view, &mut mask);
        assert!(mask.count() > 1000);
        let reference = BitMask::from_fn(320, 240, |x, y| {
            tear.contains(view.to_net(x as f64, y as f64))
        });
        let differ = (0..mask.words.len())
            .map(|i| (mask.words[i] ^ reference.words[i]).count_ones())
            .sum::<u32>();
        // Only pixel centres within rounding of an edge may disagree.
        assert!(differ <= 2, "{differ} pixels differ");
    }
}

#[test]
fn disc_check_sees_the_disc() {
    // A free square of side 29 holds the radius-14 disc; side 28 does not.
    let square = |s: usize| {
        BitMask::from_fn(60, 50, |x, y| {
            (10..10 + s).contains(&x) && (5..5 + s).contains(&y)
        })
    };
    assert!(disc_fits(&square(29), 14));
    assert!(!disc_fits(&square(28), 14));
}

#[test]
fn same_seed_same_clip_other_seed_other_clip() {
    let (a, b, c) = (
        SynthClip::new(small(7, 2)),
        SynthClip::new(small(7, 2)),
        SynthClip::new(small(8, 2)),
    );
    for i in [0, 13, 41] {
        assert_eq!(a.frame(i), b.frame(i));
        assert_ne!(a.frame(i).0, c.frame(i).0);
    }
    assert_eq!(a.meta(), b.meta());
}

#[test]
fn frames_move_and_are_noisy_but_close() {
    let clip = SynthClip::new(small(3, 0));
    let (f0, f1) = (clip.frame(10).0, clip.frame(11).0);
    let changed = f0.data.iter().zip(&f1.data).filter(|(a, b)| a != b).count();
    assert!(
        changed > f0.data.len() / 2,
        "noise and motion change most samples"
    );
}

/// Centroid of the set pixels, and whether the mask touches the frame's border.
fn centroid(mask: &BitMask) -> ([f64; 2], bool) {
    let (mut sx, mut sy, mut n, mut edge) = (0.0, 0.0, 0.0, false);
    for y in 0..mask.height {
        for x in 0..mask.width {
            if mask.get(x, y) {
                (sx, sy, n) = (sx + x as f64, sy + y as f64, n + 1.0);
                edge |= x == 0 || y == 0 || x + 1 == mask.width || y + 1 == mask.height;
            }
        }
    }
    ([sx / n, sy / n], edge)
}

#[test]
fn true_motion_moves_the_ground_truth() {
    // The torn area is rasterised from the polygons, independently of `true_motion`: while a
    // tear is wholly in view its centroid moves by the true motion (within the zoom and roll
    // between two frames, and the pixel rounding of the edges).
    for seed in [2, 6] {
        let clip = SynthClip::new(SynthParams {
            fish: false,
            width: 320,
            height: 240,
            dup_rate: 0.2,
            ..small(seed, 1)
        });
        assert_eq!(clip.true_motion(0), (0.0, 0.0));
        let placed = clip.tears()[0].placed_at_frame;
        let mut checked = 0;
        for i in placed.saturating_sub(8)..(placed + 8).min(clip.len()) {
            let (a, edge_a) = centroid(&clip.frame(i - 1).1);
            let (b, edge_b) = centroid(&clip.frame(i).1);
            let (dx, dy) = clip.true_motion(i);
            if clip.duplicates().contains(&i) {
                assert_eq!((dx, dy), (0.0, 0.0));
            }
            if edge_a || edge_b || a[0].is_nan() || b[0].is_nan() {
                continue;
            }
            assert!(dx.hypot(dy) > 0.5 || clip.duplicates().contains(&i));
            let err = (b[0] - a[0] - dx).hypot(b[1] - a[1] - dy);
            assert!(err < 0.3, "seed {seed} frame {i}: off by {err:.2} px");
            checked += 1;
        }
        assert!(
            checked >= 10,
            "seed {seed}: only {checked} frames in full view"
        );
    }
}

#[test]
fn ground_truth_follows_the_tears() {
    for seed in 1..4 {
        let clip = SynthClip::new(SynthParams {
            fish: false,
            ..small(seed, 3)
        });
        let tears = clip.tears();
        assert_eq!(tears.len(), 3);
        let mut kinds: Vec<_> = tears.iter().map(|t| t.kind).collect();
        kinds.dedup();
        assert_eq!(kinds.len(), 3, "three tears show all kinds");
        for t in &tears {
            let gt = clip.frame(t.placed_at_frame).1;
            assert!(
                gt.count() > 0,
                "seed {seed}: {:?} visible when placed",
                t.kind
            );
            // Clearly larger than the disc: it fits inside the visible torn area.
            assert!(
                disc_fits(&gt, 14),
                "seed {seed}: {:?} holds the disc",
                t.kind
            );
            // Torn pixels are open water: nothing in front of them.
            let fg = clip.foreground(t.placed_at_frame);
            assert!((0..gt.words.len()).all(|i| gt.words[i] & fg.words[i] == 0));
        }
    }
    let intact = SynthClip::new(small(1, 0));
    assert!((0..intact.len())
        .step_by(5)
        .all(|i| intact.frame(i).1.count() == 0));
}

#[test]
fn intact_mesh_openings_cannot_hold_the_disc() {
    let meshes = [MeshKind::Square, MeshKind::Diamond].into_iter().cycle();
    let styles = [NetStyle::Dense, NetStyle::Sparse];
    for ((seed, mesh), net) in (1..9).zip(meshes).zip(styles.into_iter().cycle().skip(1)) {
        let params = SynthParams {
            fish: false,
            mesh: Some(mesh),
            net,
            hover: net == NetStyle::Sparse,
            frames: 250,
            width: 320,
            height: 240,
            ..small(seed, 0)
        };
        let clip = SynthClip::new(params);
        // Frames spread over the zoom cycle, the strongest zoom included.
        let zoomed = (0..clip.len())
            .max_by(|&a, &b| {
                clip.camera(a)
                    .pixels_per_unit
                    .total_cmp(&clip.camera(b).pixels_per_unit)
            })
            .unwrap();
        for i in [0, 60, 130, zoomed] {
            let what = format!("seed {seed} {mesh:?} {net:?} frame {i}");
            let fg = clip.foreground(i);
            let share = fg.count() as f64 / (320.0 * 240.0);
            assert!(
                (0.08..0.6).contains(&share),
                "{what}: net covers {share:.2}"
            );
            assert!(
                !disc_fits(&fg.not(), 14),
                "{what}: an opening holds the disc"
            );
            // With a margin: a disc of radius 13 (27 px across) does not fit either.
            assert!(!disc_fits(&fg.not(), 13), "{what}: no margin");
        }
    }
}

#[test]
fn duplicates_repeat_exactly_at_the_rate_asked() {
    let none = SynthClip::new(SynthParams {
        frames: 500,
        ..small(5, 1)
    });
    assert!(none.duplicates().is_empty());
    let many = SynthClip::new(SynthParams {
        frames: 4000,
        dup_rate: 0.25,
        ..small(5, 1)
    });
    let n = many.duplicates().len() as f64;
    // Bernoulli(0.25) over 3999 frames: mean 1000, sd ≈ 27.
    assert!((n - 999.75).abs() < 140.0, "{n} duplicates");
    let clip = SynthClip::new(SynthParams {
        dup_rate: 0.3,
        ..small(5, 1)
    });
    let dups = clip.duplicates();
    assert!(!dups.is_empty() && !dups.contains(&0));
    for i in 1..clip.len() {
        let same = clip.frame(i) == clip.frame(i - 1);
        assert_eq!(same, dups.contains(&i), "frame {i}");
    }
    // Duplicates do not disturb the scene: other frames equal the clip without them.
    let plain = SynthClip::new(small(5, 1));
    let shown = (1..clip.len())
        .find(|i| !dups.contains(i) && dups.contains(&(i - 1)))
        .unwrap();
    assert_eq!(clip.frame(shown), plain.frame(shown));
}

#[test]
fn invalid_params_are_rejected() {
    assert!(SynthParams {
        width: 0,
        ..SynthParams::default()
    }
    .validate()
    .is_err());
    assert!(SynthParams {
        dup_rate: 1.0,
        ..SynthParams::default()
    }
    .validate()
    .is_err());
    assert!(SynthParams {
        scale: 0.0,
        ..SynthParams::default()
    }
    .validate()
    .is_err());
    assert!(SynthParams::default().validate().is_ok());
}

#[test]
fn write_clip_writes_frames_truth_and_meta() {
    let out = std::env::temp_dir().join(format!("nettear-synth-{}", std::process::id()));
    let _ = fs::remove_dir_all(&out);
    let params = SynthParams {
        frames: 4,
        width: 48,
        height: 32,
        dup_rate: 0.5,
        ..SynthParams::default()
    };
    // A stale frame from a longer clip is removed.
    fs::create_dir_all(out.join("gt")).unwrap();
    fs::write(out.join("gt/000009.png"), b"old").unwrap();
    write_clip(&params, &out).unwrap();
    let clip = SynthClip::new(params);
    for i in 0..4 {
        let (rgb, gt) = clip.frame(i);
        let img = image::open(out.join(format!("frames/{i:06}.png"))).unwrap();
        assert_eq!(img.as_rgb8().unwrap().as_raw(), &rgb.data);
        let mask = image::open(out.join(format!("gt/{i:06}.png"))).unwrap();
        assert_eq!(mask.as_luma8().unwrap().as_raw(), &gt.to_luma());
    }
    let mut names: Vec<_> = fs::read_dir(out.join("gt"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["000000.png", "000001.png", "000002.png", "000003.png"]
    );
    let meta: serde_json::Value =
        serde_json::from_slice(&fs::read(out.join("meta.json")).unwrap()).unwrap();
    assert_eq!(meta["tear_count"], 2);
    assert_eq!(meta["params"]["frames"], 4);
    assert_eq!(meta["duplicates"], serde_json::json!(clip.duplicates()));
    assert_eq!(meta["camera"].as_array().unwrap().len(), 4);
    for i in 0..4 {
        let (dx, dy) = clip.true_motion(i);
        assert_eq!(meta["motion"][i], serde_json::json!([dx, dy]));
    }
    fs::remove_dir_all(&out).unwrap();
}

/// A real net frame of `shared/data/real-net/` (a clone has `shared/` beside it; a worktree
/// under `wt/` one level further up), or `None` with a SKIP message.
fn real_net(name: &str) -> Option<std::path::PathBuf> {
    let found = [
        concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/real-net/"),
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data/real-net/"),
    ]
    .iter()
    .map(|dir| std::path::Path::new(dir).join(name))
    .find(|p| p.is_file());
    if found.is_none() {
        eprintln!("SKIP: {name} not found in ../shared/data/real-net/ beside the crate");
    }
    found
}

fn real(texture: std::path::PathBuf, tears: usize) -> SynthParams {
    SynthParams {
        texture: Some(texture),
        fish: false,
        frames: 40,
        width: 320,
        height: 240,
        ..small(3, tears)
    }
}

#[test]
fn a_real_texture_moves_with_the_true_motion() {
    let Some(path) = real_net("solaqua-standoff-0.39m.png") else {
        return;
    };
    let clip = SynthClip::new(SynthParams {
        noise: 0.0,
        ..real(path, 0)
    });
    let mean_abs = |a: &RgbFrame, b: &RgbFrame, (sx, sy): (i64, i64)| {
        // Pixel (x, y) of `a` is at (x + sx, y + sy) in `b`, away from the borders.
        let (mut sum, mut n) = (0u64, 0u64);
        for y in 20..a.height as i64 - 20 {
            for x in 20..a.width as i64 - 20 {
                let (i, j) = (
                    y as usize * a.width + x as usize,
                    ((y + sy) as usize) * a.width + (x + sx) as usize,
                );
                for ch in 0..3 {
                    sum += a.data[3 * i + ch].abs_diff(b.data[3 * j + ch]) as u64;
                    n += 1;
                }
            }
        }
        sum as f64 / n as f64
    };
    let meta = clip.meta();
    let texture = meta.texture.expect("texture info");
    assert_eq!(texture.size, [472, 262]);
    assert_eq!((meta.pitch, meta.mesh), (None, None));
    for i in [1, 9, 25] {
        let (a, b) = (clip.frame(i - 1).0, clip.frame(i).0);
        let (dx, dy) = clip.true_motion(i);
        let moved = mean_abs(&a, &b, (dx.round() as i64, dy.round() as i64));
        let still = mean_abs(&a, &b, (0, 0));
        // The photograph's threads are a few pixels wide: off by the pan, they differ a lot.
        assert!(
            moved < 9.0 && still > 2.0 * moved,
            "frame {i}: {moved:.1} vs {still:.1}"
        );
        let mean = b.data.iter().map(|&v| v as f64).sum::<f64>() / b.data.len() as f64;
        let want = texture.mean.iter().sum::<f64>() / 3.0;
        assert!(
            (mean - want).abs() < 15.0,
            "frame {i}: mean {mean:.0} vs {want:.0}"
        );
    }
}

#[test]
fn tears_in_a_real_texture_show_the_water_behind_the_net() {
    for name in ["solaqua-standoff-0.39m.png", "solaqua-standoff-0.58m.png"] {
        let Some(path) = real_net(name) else {
            return;
        };
        let clip = SynthClip::new(real(path.clone(), 2));
        let redness = |c: &[u8]| c[0] as f64 - 0.5 * (c[1] as f64 + c[2] as f64);
        for t in clip.tears() {
            let (rgb, gt) = clip.frame(t.placed_at_frame);
            assert!(disc_fits(&gt, 14), "{name}: the tear holds the disc");
            let (mut torn, mut intact) = (Vec::new(), Vec::new());
            for (i, c) in rgb.data.chunks_exact(3).enumerate() {
                let set = gt.get(i % gt.width, i / gt.width);
                (if set { &mut torn } else { &mut intact }).push(redness(c));
            }
            intact.sort_by(f64::total_cmp);
            let torn_mean = torn.iter().sum::<f64>() / torn.len() as f64;
            // The water behind the net is what the openings show (about a third of the
            // intact net): among the least red pixels around it.
            let third = intact[intact.len() * 3 / 10];
            assert!(
                torn_mean <= third,
                "{name}: torn {torn_mean:.0}, 30th pct {third:.0}"
            );
        }
        // Without tears nothing is torn, and the real openings do not hold the disc.
        let intact = SynthClip::new(real(path, 0));
        for i in [0, 20, 39] {
            assert_eq!(intact.frame(i).1.count(), 0);
            assert!(
                !disc_fits(&intact.foreground(i).not(), 14),
                "{name} frame {i}"
            );
        }
    }
}

#[test]
fn a_missing_texture_is_an_error_naming_the_file() {
    let params = real("/nonexistent/net.png".into(), 1);
    let e = SynthClip::try_new(params.clone())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("/nonexistent/net.png"), "{e}");
    let out = std::env::temp_dir().join(format!("nettear-synth-tex-{}", std::process::id()));
    let e = write_clip(&params, &out).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/net.png"), "{e}");
    let _ = fs::remove_dir_all(&out);
}

#[test]
fn shows_marks_the_pixels_that_differ_by_at_least_min() {
    let base = RgbFrame::new(3, 1, vec![10; 9]);
    let mut with = base.clone();
    with.data[1] = 26; // pixel 0, G: +16
    with.data[8] = 0; // pixel 2, B: −10
    let m = super::shows(&with, &base, 16);
    assert_eq!(
        (0..3).map(|x| m.get(x, 0)).collect::<Vec<_>>(),
        [true, false, false]
    );
    assert_eq!(super::shows(&with, &base, 10).count(), 2);
    assert_eq!(super::shows(&base, &base, 1).count(), 0);
}
